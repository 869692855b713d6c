"""Bit-identity guard for refactors: ``python tools/golden.py save DIR`` on the old code, then
``python tools/golden.py check DIR`` on the new (``[CASE ...]`` to pick cases).

Runs a fixed set of configurations (the defaults and every reading the config offers) through
``cable_yaw.simulate`` in memory and stores / compares a SHA-256 of every log dataset and of the
metrics. Digests depend on the machine (the kernels' FMA contraction follows the CPU), so save and
check on the same machine. Exit status 1 if any case differs."""

import hashlib
import json
import sys
from pathlib import Path

import numpy as np

import cable_yaw

CASES = {
    "slow_dygc": ["controller=dygc", "traj=slow"],
    "slow_gc": ["controller=gc", "traj=slow"],
    "fast_dygc": ["controller=dygc", "traj=fast"],
    "fast_gc": ["controller=gc", "traj=fast"],
    "ff_dygc": ["controller=dygc", "traj=fast_feasible"],
    "ff_gc": ["controller=gc", "traj=fast_feasible"],
    "lit_alloc": [
        "controller=gc",
        "controller.allocation=clip",
        "controller.yaw_antiwindup=none",
        "sim.t_end=30",
    ],
    "cable_rot": ["controller.cable_ff=rot", "sim.t_end=30"],
    "zero_ff": ["controller.cable_ff=zero", "controller.att_ff=zero", "sim.t_end=30"],
    "oracle": ["controller.accel_source=oracle", "sim.t_end=30"],
    "prep_lit": ["traj.prep=literal", "sim.t_end=30"],
    "modelB": ["plant=paper_rigid_coupled", "sim.t_end=30"],
    "sim_lit": ["sim=literal", "sim.t_end=30"],
    "vp_des": ["heading.viewpoint_from=desired", "controller=gc", "sim.t_end=30"],
    "moment": ["controller.payload_att_gains=moment", "sim.t_end=30"],
    "per_axis": ["controller.payload_att_gains=per_axis", "sim.t_end=30"],
    "gc_sep": ["controller=gc", "controller.gc_integral_weight=separated", "sim.t_end=30"],
    "nodist": ["disturbance=none", "sim.t_end=30"],
    "full_par": [
        "controller.parallel_disturbance=full",
        "controller.estimator_x0_scaling=times_m0",
        "sim.t_end=30",
    ],
    "unilat": ["plant.cable_unilateral=true", "sim.integrator.method=rk4_projected", "sim.t_end=30"],
}


def digest(overrides):
    r = cable_yaw.simulate(cable_yaw.compose(overrides))
    out = {"status": r.status, "status_time": r.status_time}
    for k, v in sorted(r.datasets.items()):
        a = np.ascontiguousarray(v)
        out[k] = hashlib.sha256(a.tobytes()).hexdigest()[:16] + str(a.shape)
    m = {k: v for k, v in r.metrics.items() if k != "wall_time_s"}
    out["metrics"] = hashlib.sha256(json.dumps(m, sort_keys=True, default=str).encode()).hexdigest()[:16]
    return out


def main():
    mode, d = sys.argv[1], Path(sys.argv[2])
    names = sys.argv[3:] or list(CASES)
    bad = 0
    for name in names:
        got = digest(CASES[name])
        f = d / f"{name}.json"
        if mode == "save":
            d.mkdir(parents=True, exist_ok=True)
            f.write_text(json.dumps(got, indent=1))
            print("saved", name, got["status"])
        else:
            ref = json.loads(f.read_text())
            diff = [k for k in ref if ref[k] != got.get(k)]
            extra = [k for k in got if k not in ref]
            print(
                name,
                "IDENTICAL" if not diff else f"DIFFERS in {diff}",
                f"(new datasets: {extra})" if extra else "",
            )
            bad += bool(diff)
    sys.exit(1 if bad else 0)


main()
