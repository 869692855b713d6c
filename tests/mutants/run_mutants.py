"""Mutation check of the control-law pinning tests (``make mutants``).

Each mutant is one edit of one line of the controllers (a file, an exact source fragment that
occurs once in it, its replacement). For each mutant the worktree is copied to a temporary
directory, the edit is applied there (never in place), and the pinning tests run in the copy; a
mutant is *killed* when a test fails, and *survives* when every test passes.

Compiled code: numba keys a cached kernel to its own source file only, so a caller in another file
would run a stale copy of an edited callee. The copy therefore keeps numba's caches only outside
the packages that hold (or call, inline) the mutated code: every cache under ``cable_yaw/control``,
``cable_yaw/plant`` and ``cable_yaw/sim`` is dropped and those kernels compile afresh in each copy.

Usage: ``python tests/mutants/run_mutants.py [-k SUBSTRING] [--keep]``. Exit status 1 if any
mutant survives (or the unmutated copy fails), 0 otherwise.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import NamedTuple

ROOT = Path(__file__).resolve().parents[2]
TESTS = ["tests/test_control_pinning.py"]
COLD_PACKAGES = ("cable_yaw/control", "cable_yaw/plant", "cable_yaw/sim")
IGNORE = shutil.ignore_patterns(
    ".venv", ".git", "outputs", ".pytest_cache", ".ruff_cache", ".hypothesis", "*.egg-info"
)


class Mutant(NamedTuple):
    name: str
    file: str
    old: str
    new: str


C = "cable_yaw/control/"
MUTANTS = [
    # GC (61)-(63)
    Mutant(
        "gc_drop_gyroscopic_61",
        C + "gc.py",
        "M = add(M, add(cross(Wr, matvec(J, Wr)), matvec(J, matvec(matTmul(R, Rd), Wd_dot))))",
        "M = add(M, matvec(J, matvec(matTmul(R, Rd), Wd_dot)))",
    ),
    Mutant("gc_kR3_is_kb_63", C + "gc.py", "kR = (C.kb, C.kb, C.ky)", "kR = (C.kb, C.kb, C.kb)"),
    Mutant("gc_integral_weight_62", C + "gc.py", "c[2] * eR[2]))", "c[0] * eR[2]))"),
    Mutant(
        "errors_eR_sign_27_62", C + "cooperative.py", "eR = vee_skew(transpose(RtRd))", "eR = vee_skew(RtRd)"
    ),
    # DYGC (46)-(55)
    Mutant(
        "dygc_drop_J1_b3dot_50",
        C + "dygc.py",
        "tau = sub(tau, add(scale(J1 * dot(b3, w12d), b3dot), scale(J1, cross(b3, cross(b3, w12d_dot)))))",
        "tau = sub(tau, scale(J1, cross(b3, cross(b3, w12d_dot))))",
    ),
    Mutant(
        "dygc_M2_gyro_sign_51",
        C + "dygc.py",
        "M2 = dot(b2, tau) - J3 * W[2] * W[0]",
        "M2 = dot(b2, tau) + J3 * W[2] * W[0]",
    ),
    Mutant("dygc_ey_sign_53", C + "dygc.py", "ey = -dot(b2, b1c)", "ey = dot(b2, b1c)"),
    Mutant(
        "dygc_drop_b3dot_term_55",
        C + "dygc.py",
        "w3d_dot = dot(b3, matvec(Rd, Wd_dot)) + dot(b3dot, RdWd)",
        "w3d_dot = dot(b3, matvec(Rd, Wd_dot))",
    ),
    Mutant("dygc_yaw_integrand_cIb_54", C + "dygc.py", "ewy + C.cIy * ey)", "ewy + C.cIb * ey)"),
    # attitude layer
    Mutant(
        "att_thrust_along_b3d_22",
        C + "attitude.py",
        "f = -dot(row3(CS.u, i), col(R, 2))",
        "f = -dot(row3(CS.u, i), row3(CS.b3d, i))",
    ),
    Mutant(
        "att_no_antiwindup_Q26",
        C + "attitude.py",
        "hold_yaw = C.yaw_antiwindup and yaw_saturated",
        "hold_yaw = C.yaw_antiwindup",
    ),
    Mutant(
        "att_integral_wrong_rate",
        C + "attitude.py",
        "CS.integ[i, 1] += dt * rate[1]",
        "CS.integ[i, 1] += dt * rate[0]",
    ),
    # allocation (M1)
    Mutant(
        "alloc_unmix_yaw_scale",
        "cable_yaw/plant/actuators.py",
        "_S3[j] * M[2] / c_tau)",
        "_S3[j] * M[2] / (2.0 * c_tau))",
    ),
    Mutant(
        "alloc_yaw_last_lower_bound",
        "cable_yaw/plant/actuators.py",
        "alpha = min(alpha, max(0.0, -base[j] / dj))",
        "alpha = min(alpha, max(0.0, base[j] / dj))",
    ),
    # (25)-(26)
    Mutant(
        "force_drop_est_x0_26",
        C + "cooperative.py",
        "Fd = sub(sub(scale(P.m0, acc_cmd), est_x0), sum_par)",
        "Fd = sub(scale(P.m0, acc_cmd), sum_par)",
    ),
    Mutant(
        "force_gravity_sign_26", C + "cooperative.py", "sub(a0d, scale(P.g, E3))", "add(a0d, scale(P.g, E3))"
    ),
    Mutant(
        "force_full_instead_of_parallel_Q8",
        C + "cooperative.py",
        "dpar = scale(dot(q, d), q) if C.parallel_projected else d",
        "dpar = d",
    ),
    # (27)-(28)
    Mutant(
        "moment_drop_gyroscopic_ff_28",
        C + "cooperative.py",
        "ff = add(cross(Wr, matvec(P.J0, Wr)), matvec(P.J0, matvec(matTmul(R0, R0d), W0d_dot)))",
        "ff = matvec(P.J0, matvec(matTmul(R0, R0d), W0d_dot))",
    ),
    Mutant(
        "moment_R0_not_R0T_28",
        C + "cooperative.py",
        "cross(row3(P.rho, i), matTvec(R0, dpar))",
        "cross(row3(P.rho, i), matvec(R0, dpar))",
    ),
    Mutant("moment_not_inertia_scaled_Q1", C + "cooperative.py", "fb = matvec(P.J0, fb)", "fb = fb"),
    Mutant(
        "moment_per_axis_kW_uncut_Q1", C + "params.py", "kW0 = (kW0[0], kW0[1] / 10.0, kW0[2])", "kW0 = kW0"
    ),
    # (29)-(34)
    Mutant(
        "qd_sign_33",
        C + "cooperative.py",
        "qd = scale(-1.0 / norm(mu_d), mu_d)",
        "qd = scale(1.0 / norm(mu_d), mu_d)",
    ),
    Mutant(
        "pred_sums_mu_d_not_mu_34",
        C + "cooperative.py",
        "sum_mu = add(sum_mu, mu)",
        "sum_mu = add(sum_mu, mu_d)",
    ),
    # (35)-(36)
    Mutant(
        "par_half_centripetal_35",
        C + "cooperative.py",
        "scale(m * P.l0 * dot(w, w), q)",
        "scale(0.5 * m * P.l0 * dot(w, w), q)",
    ),
    Mutant("par_drop_qqa_35", C + "cooperative.py", "scale(m * dot(q, a), q))", "scale(0.0, q))"),
    Mutant(
        "pred_drop_gyroscopic_36",
        C + "cooperative.py",
        "Wdot0 = matvec(P.J0inv, sub(sum_mu_moment, cross(W0v, matvec(P.J0, W0v))))",
        "Wdot0 = matvec(P.J0inv, sum_mu_moment)",
    ),
    Mutant(
        "oracle_without_gravity_36",
        C + "cooperative.py",
        "acc0 = sub(load3(dy_last, SLOT_V0), scale(P.g, E3))",
        "acc0 = load3(dy_last, SLOT_V0)",
    ),
    # (37)-(38)
    Mutant(
        "perp_drop_qwd_qdot_38",
        C + "cooperative.py",
        "inner = add(add(scale(-C.kq, eq), scale(-C.kw, ew)), scale(-dot(q, wd), qdot))",
        "inner = add(scale(-C.kq, eq), scale(-C.kw, ew))",
    ),
    Mutant(
        "perp_drop_wd_dot_37",
        C + "cooperative.py",
        "inner = sub(inner, cross(q, cross(q, wd_dot)))",
        "inner = inner",
    ),
    Mutant(
        "perp_drop_m_qhat2_a_37",
        C + "cooperative.py",
        "u_perp = sub(scale(m * P.l0, cross(q, inner)), scale(m, cross(q, cross(q, a))))",
        "u_perp = scale(m * P.l0, cross(q, inner))",
    ),
    Mutant(
        "perp_disturbance_sign_37",
        C + "cooperative.py",
        "u_perp = add(u_perp, cross(q, cross(q, d_i)))",
        "u_perp = sub(u_perp, cross(q, cross(q, d_i)))",
    ),
    Mutant(
        "perp_ew_sign_38",
        C + "cooperative.py",
        "ew = add(w, cross(q, cross(q, wd)))",
        "ew = sub(w, cross(q, cross(q, wd)))",
    ),
    # §5.6 cable-rate feed-forwards
    Mutant(
        "ff_fd_swap_tau_dt_5_6",
        C + "cooperative.py",
        "dirty_derivative3(row3(CS.qd_dot, i), sub(qd, row3(CS.qd, i)), tf, dt)",
        "dirty_derivative3(row3(CS.qd_dot, i), sub(qd, row3(CS.qd, i)), dt, tf)",
    ),
    Mutant(
        "ff_rot_drop_W0d_squared_5_6",
        C + "cooperative.py",
        "qd_ddot = matvec(R0d, matvec(madd(hat(W0d_dot), matmul(Wh, Wh)), Rq))",
        "qd_ddot = matvec(R0d, matvec(hat(W0d_dot), Rq))",
    ),
    Mutant("dirty_derivative_no_dt", C + "feedforward.py", "k = 1.0 / (tau_f + dt)", "k = 1.0 / tau_f"),
    # (40)-(42), §11.4 heading
    Mutant(
        "b1c_sign_41",
        C + "cooperative.py",
        "b1c = scale(-1.0 / norm(c), cross(b3d, c))",
        "b1c = scale(1.0 / norm(c), cross(b3d, c))",
    ),
    Mutant("Rd_b2_order_42", C + "cooperative.py", "b2c = cross(b3d, b1c)", "b2c = cross(b1c, b3d)"),
    Mutant(
        "viewpoint_uses_l0_8",
        C + "cooperative.py",
        "scale(cable_length(y, i), q))  # (8)",
        "scale(P.l0, q))  # (8)",
    ),
    # §8.1 attitude feed-forwards
    Mutant(
        "attff_no_yaw_switch_reset_8_1", C + "cooperative.py", "if yaw_switch:  # reset", "if False:  # reset"
    ),
    Mutant(
        "attff_log_transposed_8_1",
        C + "cooperative.py",
        "inc = log_so3(matTmul(row9(CS.Rd, i), Rd))",
        "inc = log_so3(matTmul(Rd, row9(CS.Rd, i)))",
    ),
    Mutant(
        "attff_b3d_ddot_memory_8_1",
        C + "cooperative.py",
        "sub(b3d_dot, row3(CS.b3d_dot, i))",
        "sub(b3d_dot, row3(CS.b3d_ddot, i))",
    ),
    # (43)-(45) estimators
    Mutant(
        "est_x0_drop_cx0_43",
        C + "cooperative.py",
        "axpy(dt * C.hx0, add(ev, scale(C.cx0, ex)), est_x0)",
        "axpy(dt * C.hx0, ev, est_x0)",
    ),
    Mutant(
        "est_x0_scaling_Q9",
        C + "params.py",
        'hx0=hx0 / P.m0 if scaling == R.ESTIMATOR_X0_SCALING.id("over_m0") else hx0 * P.m0',
        "hx0=hx0 / P.m0",
    ),
    Mutant(
        "est_R0_drop_cR0_44",
        C + "cooperative.py",
        "add(eW0, scale(C.cR0, eR0)), est_R0)",
        "add(eW0, eR0), est_R0)",
    ),
    Mutant(
        "est_xi_bracket_sign_45",
        C + "cooperative.py",
        "par = sub(s_trans, matvec(R0, cross(rho, s_rot)))",
        "par = add(s_trans, matvec(R0, cross(rho, s_rot)))",
    ),
    Mutant(
        "est_xi_drop_l0_45",
        C + "cooperative.py",
        "scale(C.hxi / (m * P.l0), cross(",
        "scale(C.hxi / m, cross(",
    ),
    Mutant("est_xi_drop_cq_45", C + "cooperative.py", "cross(q, add(ew, scale(C.cq, eq)))", "cross(q, ew)"),
]


def _copy_tree(dst: Path) -> Path:
    tree = dst / "tree"
    shutil.copytree(ROOT, tree, ignore=IGNORE)  # copy2: mtimes kept, so unmutated caches stay valid
    for pkg in COLD_PACKAGES:
        for cache in (tree / pkg).rglob("__pycache__"):
            shutil.rmtree(cache)
    return tree


def _apply(tree: Path, m: Mutant) -> None:
    path = tree / m.file
    src = path.read_text()
    count = src.count(m.old)
    if count != 1:
        raise SystemExit(f"mutant {m.name}: the fragment occurs {count} times in {m.file} (must be once)")
    path.write_text(src.replace(m.old, m.new))


def _run_tests(tree: Path) -> tuple[int, list[str], str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_CACHE")}
    env["PYTHONPATH"] = str(tree)
    cmd = [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", "-rfE", *TESTS]
    p = subprocess.run(cmd, cwd=tree, env=env, capture_output=True, text=True)
    failed = re.findall(r"^(?:FAILED|ERROR) (\S+)", p.stdout, flags=re.M)
    return p.returncode, failed, p.stdout + p.stderr


def _check_imports_copy(tree: Path) -> None:
    env = dict(os.environ, PYTHONPATH=str(tree))
    out = subprocess.run(
        [sys.executable, "-c", "import cable_yaw; print(cable_yaw.__file__)"],
        cwd=tree,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    if not Path(out).resolve().is_relative_to(tree.resolve()):
        raise SystemExit(f"the copy imports cable_yaw from {out}, not from {tree}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-k", default="", help="only mutants whose name contains this")
    ap.add_argument("--keep", action="store_true", help="keep the temporary copies")
    args = ap.parse_args(argv)
    selected = [m for m in MUTANTS if args.k in m.name]
    with tempfile.TemporaryDirectory(prefix="cable_yaw_mutants_") as tmp:
        tmp = Path(tmp)
        base = _copy_tree(tmp / "unmutated")
        _check_imports_copy(base)
        t0 = time.time()
        rc, failed, out = _run_tests(base)
        if rc != 0:
            print(out)
            print("the unmutated copy fails its pinning tests: nothing to compare against")
            return 1
        print(f"unmutated copy: all pinning tests pass ({time.time() - t0:.0f} s)")
        if not args.keep:
            shutil.rmtree(base.parent)
        survivors = []
        rows = []
        for m in selected:
            t0 = time.time()
            tree = _copy_tree(tmp / m.name)
            _apply(tree, m)
            rc, failed, out = _run_tests(tree)
            if rc == 1 and failed:
                verdict = "killed by " + failed[0].split("::", 1)[1]
            elif rc == 0:
                verdict = "SURVIVED"
                survivors.append(m.name)
            else:  # collection error, crash: the mutant did not run, which is not a kill
                verdict = f"ERROR (pytest exit {rc})"
                survivors.append(m.name)
                print(out[-3000:])
            rows.append((m.name, m.file, verdict))
            print(f"{m.name:36s} {verdict}  ({time.time() - t0:.0f} s)", flush=True)
            if not args.keep:
                shutil.rmtree(tree.parent)
        print()
        print("| mutant | file | result |")
        print("|---|---|---|")
        for name, file, verdict in rows:
            print(f"| {name} | {file} | {verdict} |")
        print()
        if survivors:
            print(f"{len(survivors)} of {len(rows)} mutants survive: {', '.join(survivors)}")
            return 1
        print(f"all {len(rows)} mutants killed")
        return 0


if __name__ == "__main__":
    sys.exit(main())
