"""Every control law pinned against its plain-numpy transcription (tests/reference/control_laws.py).

Random states, gains, plants (n = 3..5, full inertia matrices, random attachment points) and
controller readings, drawn from a seeded numpy Generator; each compiled kernel is compared with the
transcription of its equation in ``docs/MODEL.md``. Any one-term change of a law moves its output by
the size of that term, which on random states is many orders of magnitude above the tolerance.

Tolerance: |kernel - reference| <= RTOL * max|reference| per output, RTOL = 1e-12. The kernels are
float64 with fastmath "contract" (fused multiply-add) and "arcp" (x / y as x * (1 / y)), so they
agree with numpy to round-off, not bit for bit. The outputs are a few tens of operations deep on
inputs of order one: over 300 draws the worst deviation is 5e-14 of the output (F_d, M_d, u_i,
q_d, R_d, estimates: 1e-16..5e-14), so 1e-12 leaves 20x room for round-off while any term larger
than 1e-12 of the output fails. The filtered-difference feed-forwards are the exception: a dirty
derivative divides the rounding of its input by (tau_f + dt) per order (measured up to 1e-12 of
Omega_d_dot with the floor removed), so those outputs get RTOL (tau_f + dt)^-order added
(:func:`_derivative_floor`); still far below any one-term change.

The kernels are called through ONE adapter each (the ``_run_*`` functions below), so that a change
of a kernel's signature (the payload reference as an argument, state-slot names, enum options)
needs only the adapters edited.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from cable_yaw.config import (
    ControllerConfig,
    GainsConfig,
    HeadingConfig,
    PlantConfig,
    RunConfig,
    SimConfig,
    TrajectoryConfig,
)
from cable_yaw.control.attitude import attitude_update
from cable_yaw.control.cooperative import cooperative_update
from cable_yaw.control.dygc import dygc_moment
from cable_yaw.control.gc import gc_moment
from cable_yaw.control.state import make_ctrl_state
from cable_yaw.geometry import log_so3
from cable_yaw.params import load_distribution_matrix
from cable_yaw.plant.actuators import allocate
from cable_yaw.plant.state import StateView, state_size
from cable_yaw.reference import (
    REF_A,
    REF_COLS,
    REF_COS,
    REF_PSIDDOT,
    REF_PSIDOT,
    REF_SIN,
    REF_V,
    REF_X,
    ReferenceTable,
)
from cable_yaw.scenario.trajectory import payload_attitude_reference, payload_reference
from cable_yaw.sim.runner import prepare
from tests.helpers import random_state
from tests.reference import control_laws as ref

RTOL = 1e-12
N_CASES = 25  # random draws per parametrisation of the cooperative layer
N_CASES_ATT = 100  # per parametrisation of the attitude laws (cheap)
GAIN_FIELDS = [f.name for f in dataclasses.fields(GainsConfig)]


# ------------------------------------------------------------------------------------------------
# adapters: the only code that knows the kernels' signatures and the state / option layout
# ------------------------------------------------------------------------------------------------


def _payload_reference(tau, TP) -> dict:
    """The payload reference of §11 at tau as numpy arrays (x0d, v0d, a0d, R0d (3, 3), W0d, W0d_dot)."""
    x, v, a, _ = payload_reference(tau, TP)
    R0d, W0d, W0d_dot = payload_attitude_reference(tau, TP)
    return {
        "x0d": np.array(x),
        "v0d": np.array(v),
        "a0d": np.array(a),
        "R0d": np.array(R0d).reshape(3, 3),
        "W0d": np.array(W0d),
        "W0d_dot": np.array(W0d_dot),
    }


def _run_cooperative(tau, y, pp, CS, dy_last, pref) -> float:
    """One cooperative update; ``pref`` (the payload reference at tau) reaches the kernel as the
    one row of a :class:`ReferenceTable` (heading form of (58): R0d = R_z(psi))."""
    row = np.zeros(REF_COLS)
    row[REF_X : REF_X + 3], row[REF_V : REF_V + 3], row[REF_A : REF_A + 3] = (
        pref["x0d"],
        pref["v0d"],
        pref["a0d"],
    )
    row[REF_COS], row[REF_SIN] = pref["R0d"][0, 0], pref["R0d"][1, 0]
    row[REF_PSIDOT], row[REF_PSIDDOT] = pref["W0d"][2], pref["W0d_dot"][2]
    table = ReferenceTable(pp.TP.tau0, row[None, :])
    return cooperative_update(tau, y, pp.P, pp.C, table, pp.HP, CS, dy_last, 0)


def _run_attitude(y, pp, CS) -> None:
    """One attitude-layer update (rotor commands, demanded moments, integrals into CS)."""
    attitude_update(y, pp.P, pp.C, CS)


def _run_gc(R, W, J, Rd, Wd, Wd_dot, eI, C):
    M, rate = gc_moment(_t(R), _t(W), _t(J), _t(Rd), _t(Wd), _t(Wd_dot), _t(eI), C)
    return np.array(M), np.array(rate)


def _run_dygc(R, W, J, b3d, b3d_dot, b3d_ddot, b1c, Rd, Wd, Wd_dot, eI, C):
    args = (R, W, J, b3d, b3d_dot, b3d_ddot, b1c, Rd, Wd, Wd_dot, eI)
    M, rate = dygc_moment(*(_t(a) for a in args), C)
    return np.array(M), np.array(rate)


def _run_allocate(f, M, P, C):
    cmd, m3 = allocate(float(f), _t(M), P.lever, P.c_tau, P.f_max, C.allocation)
    return np.array(cmd), m3


def _run_log(R) -> np.ndarray:
    """The kernels' log map (the §8.1 increment), (3, 3) -> (3,)."""
    return np.array(log_so3(_t(R)))


def _view(y, n) -> StateView:
    return StateView(y, n)


def _t(a) -> tuple:
    return tuple(float(x) for x in np.ravel(a))


# memories of CtrlState read by the cooperative layer (previous samples)
_MEM = (
    "est_x0",
    "est_R0",
    "est_xi",
    "qd",
    "qd_dot",
    "wd",
    "wd_dot",
    "b1d",
    "b3d",
    "b3d_dot",
    "b3d_ddot",
    "Rd",
    "Wd",
    "Wd_dot",
)


def _ctrl_state(n, mem, first, switched):
    CS = make_ctrl_state(n)
    for k in _MEM:
        getattr(CS, k)[...] = mem[k].reshape(getattr(CS, k).shape)
    CS.flags[:] = (0.0 if first else 1.0, 1.0 if switched else 0.0, 0.0)
    return CS


@pytest.fixture(scope="session", autouse=True)
def kernels():
    """Compile (or load from numba's cache) every kernel under test once per session: one call of
    each adapter, nothing compared here."""
    rng = np.random.default_rng(0)
    pp, _ = _random_run(rng)
    n = pp.P.n
    y = random_state(rng, pp.P)
    CS = make_ctrl_state(n)
    CS.u[:] = -pp.P.g * np.asarray(pp.P.m)[:, None] * np.array([0.0, 0.0, 1.0])
    tau = pp.TP.tau0
    _run_cooperative(tau, y, pp, CS, np.zeros(state_size(n)), _payload_reference(tau, pp.TP.TP))
    _run_attitude(y, pp, CS)
    x = _attitude_inputs(rng)
    _run_gc(x["R"], x["W"], x["J"], x["Rd"], x["Wd"], x["Wd_dot"], x["eI"], pp.C)
    keys = ("R", "W", "J", "b3d", "b3d_dot", "b3d_ddot", "b1c", "Rd", "Wd", "Wd_dot", "eI")
    _run_dygc(*(x[k] for k in keys), pp.C)
    _run_allocate(1.0, np.zeros(3), pp.P, pp.C)


# ------------------------------------------------------------------------------------------------
# random draws
# ------------------------------------------------------------------------------------------------


def _spd(rng, lo, hi):
    """A random inertia matrix (full, symmetric, triangle inequality holds for lo >= hi / 2)."""
    Q = Rotation.random(random_state=rng).as_matrix()
    J = Q @ np.diag(rng.uniform(lo, hi, 3)) @ Q.T
    return 0.5 * (J + J.T)


def _unit(rng, shape=()):
    v = rng.normal(size=(*shape, 3))
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _random_run(rng, controller=None, heading=None) -> tuple:
    """A prepared run (validated parameter tuples) with random plant, gains, rates, trajectory and
    viewpoints, and the raw gains the reference is given. ``controller``: ControllerConfig fields."""
    n = int(rng.integers(3, 6))
    base = np.array(
        [[0.1, -0.9, -0.1], [-0.1, -0.3, -0.1], [-0.1, 0.3, -0.1], [0.1, 0.9, -0.1], [0.0, 0.0, 0.1]]
    )
    rho = base[:n] + rng.normal(scale=0.05, size=(n, 3))
    plant = PlantConfig(
        payload_mass=rng.uniform(1.0, 3.0),
        payload_inertia=_spd(rng, 0.3, 0.6).tolist(),
        quad_mass=rng.uniform(0.4, 0.9),
        quad_inertia=_spd(rng, 0.002, 0.004).tolist(),
        attachment_points=rho.tolist(),
        arm_length=rng.uniform(0.1, 0.3),
        torque_coefficient=rng.uniform(0.01, 0.03),
        rotor_thrust_max=rng.uniform(3.0, 6.0),
        cable_length=rng.uniform(0.5, 1.2),
        gravity=rng.uniform(9.7, 9.9),
    )
    defaults = GainsConfig()
    gains = {}
    for k in GAIN_FIELDS:
        d = np.asarray(getattr(defaults, k), dtype=float)
        gains[k] = (d * rng.uniform(0.3, 3.0, d.shape)).tolist()
    coop_hz, att_hz = [(50.0, 250.0), (50.0, 500.0), (100.0, 500.0), (250.0, 500.0), (250.0, 250.0)][
        int(rng.integers(5))
    ]
    ctrl = dict(controller or {})
    ctrl.setdefault("tau_f", rng.uniform(0.02, 0.3))
    cfg = RunConfig(
        plant=plant,
        controller=ControllerConfig(**ctrl),
        gains=GainsConfig(**gains),
        traj=TrajectoryConfig(
            period=rng.uniform(12.0, 30.0),
            amplitude_x=rng.uniform(1.0, 5.0),
            amplitude_y=rng.uniform(1.0, 5.0),
            altitude=rng.uniform(0.5, 2.0),
        ),
        heading=HeadingConfig(viewpoints=rng.uniform(-8, 8, (n, 2)).tolist(), **(heading or {})),
        sim=SimConfig(cooperative_hz=coop_hz, attitude_hz=att_hz),
    )
    return prepare(cfg), gains


def _plant_dict(pp) -> dict:
    P = pp.P
    return {
        "m0": P.m0,
        "J0": np.array(P.J0).reshape(3, 3),
        "m": np.array(P.m),
        "rho": np.array(P.rho),
        "l0": P.l0,
        "g": P.g,
        "viewpoints": np.array(pp.HP.viewpoints),
        "min_distance": pp.HP.min_distance,
    }


def _readings(pp) -> dict:
    c, h = pp.cfg.controller, pp.cfg.heading
    keys = (
        "payload_att_gains",
        "parallel_disturbance",
        "accel_source",
        "cable_ff",
        "att_ff",
        "estimator_x0_scaling",
    )
    return {**{k: getattr(c, k) for k in keys}, "viewpoint_from": h.viewpoint_from}


def _state_dict(y, n) -> dict:
    s = _view(y, n)
    return {
        "x0": s.x0.copy(),
        "v0": s.v0.copy(),
        "R0": s.R0.copy(),
        "W0": s.Omega0.copy(),
        "q": s.q.copy(),
        "w": s.omega.copy(),
        "l": s.l.copy(),
    }


def _random_memories(rng, n) -> dict:
    mem = {
        k: rng.normal(scale=0.5, size=(n, 3))
        for k in ("est_xi", "qd_dot", "wd", "wd_dot", "b3d_dot", "b3d_ddot", "Wd", "Wd_dot")
    }
    mem.update(
        est_x0=rng.normal(size=3),
        est_R0=rng.normal(scale=0.3, size=3),
        qd=_unit(rng, (n,)),
        b3d=_unit(rng, (n,)),
        Rd=Rotation.random(n, random_state=rng).as_matrix(),
    )
    psi = rng.uniform(-np.pi, np.pi, n)
    mem["b1d"] = np.c_[np.cos(psi), np.sin(psi), np.zeros(n)]
    return mem


def _cooperative_case(rng, controller=None, heading=None, first=None, when=None, near=None):
    """Run one random cooperative update through the kernel and the reference.

    ``when``: "before" / "after" the yaw switch tau0 / "switch" (the update that performs it);
    ``near``: previous R_d close to the new one (log map in its small-angle branch, increments of
    1e-5..1e-3 rad) or far (0.05..2.5 rad); increments of 3e-3..1e-2 rad are left to
    :func:`test_log_map_of_the_rate_differentiator` (the kernel's series is not exact there).
    Returns (kernel outputs, reference outputs, case info)."""
    pp, gains = _random_run(rng, controller, heading)
    P, TP, C = pp.P, pp.TP.TP, pp.C  # TP: the figure-eight's TrajParams
    n = P.n
    first = bool(rng.random() < 0.15) if first is None else first
    when = ["before", "after", "switch"][int(rng.integers(3))] if when is None else when
    if when == "before":
        tau = rng.uniform(TP.tau_lap1, TP.tau0)
    else:
        tau = rng.uniform(TP.tau0, TP.tau0 + 2 * TP.T)
    switched = when == "after"
    y = random_state(rng, P, payload_rate=1.0, swing=0.5, swing_rate=1.0, stretch=0.02)
    _view(y, n).x0[:] = payload_reference(tau, TP)[0] + rng.normal(scale=0.3, size=3)
    dy_last = rng.normal(size=state_size(n))
    mem = _random_memories(rng, n)
    pref = _payload_reference(tau, TP)
    s = _state_dict(y, n)
    oracle = (_view(dy_last, n).v0.copy(), _view(dy_last, n).Omega0.copy())
    args = (s, pref, _plant_dict(pp), gains, _readings(pp))
    tail = (tau, TP.tau0, first, when == "switch", C.dt_coop, C.tau_f, oracle)
    # the previous R_d close to (or far from) the new one, drawn around the reference's new R_d
    Rd_new = ref.cooperative_layer(*args, mem, *tail)["Rd"]
    near = bool(rng.random() < 0.5) if near is None else near
    for i in range(n):
        ang = rng.uniform(1e-5, 1e-3) if near else rng.uniform(0.05, 2.5)
        mem["Rd"][i] = Rd_new[i] @ Rotation.from_rotvec(ang * _unit(rng)).as_matrix().T
    expected = ref.cooperative_layer(*args, mem, *tail)
    CS = _ctrl_state(n, mem, first, switched)
    err = _run_cooperative(tau, y, pp, CS, dy_last, pref)
    got = {
        k: np.array(getattr(CS, k), dtype=float)
        for k in (
            "Fd",
            "Md",
            "u",
            "qd",
            "qd_dot",
            "wd",
            "wd_dot",
            "b1d",
            "b1c",
            "b3d",
            "b3d_dot",
            "b3d_ddot",
            "Wd",
            "Wd_dot",
            "est_x0",
            "est_R0",
            "est_xi",
        )
    }
    got["Rd"] = np.array(CS.Rd).reshape(n, 3, 3)
    got["err"], got["flags"] = err, np.array(CS.flags)
    q = s["q"]
    got["u_par"] = np.einsum("ij,ij->i", got["u"], q)[:, None] * q  # q q^T u: only (35) has a q part
    got["u_perp"] = got["u"] - got["u_par"]
    info = {"pp": pp, "q": q, "s": s, "first": first, "when": when}
    return got, expected, info


def assert_pinned(got, want, what, rtol=RTOL, floor=0.0):
    """max|got - want| <= rtol max|want| + floor (``floor``: the round-off a derivative filter
    amplifies, see :func:`_derivative_floor`)."""
    got, want = np.asarray(got, dtype=float), np.asarray(want, dtype=float)
    assert got.shape == want.shape, (what, got.shape, want.shape)
    scale = np.abs(want).max()
    dev = np.abs(got - want).max()
    assert dev <= rtol * scale + floor, (
        f"{what}: max deviation {dev:.3e} > {rtol:g} x {scale:.3e} + {floor:.1e}"
    )


# order of differentiation of each feed-forward output (by the dirty derivative of §5.6)
_ORDER = {"qd_dot": 1, "wd": 1, "wd_dot": 2, "b3d_dot": 1, "b3d_ddot": 2, "Wd": 1, "Wd_dot": 2}


def _derivative_floor(key, info):
    """The dirty derivative divides the round-off of its input (unit vectors and rotations,
    entries <= 1, computed to <= RTOL) by (tau_f + dt) per order of differentiation: with tau_f +
    dt = 0.03 s a second derivative carries ~1e3 x the input's rounding. An allowance of RTOL
    (tau_f + dt)^-order, not more: any one-term change of a law is orders of magnitude larger."""
    C = info["pp"].C
    return RTOL * (C.tau_f + C.dt_coop) ** -_ORDER[key]


def _cases(seed, count=N_CASES, **kw):
    rng = np.random.default_rng(seed)
    return [_cooperative_case(rng, **kw) for _ in range(count)]


# ------------------------------------------------------------------------------------------------
# cooperative layer (§5-§7)
# ------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("parallel", ["projected", "full"])
def test_payload_force_26(parallel):
    """(25)-(26) F_d, with the parallel part q q^T of the quad estimates (Q8) or the full estimates;
    and the returned |e_x0| of (25)."""
    for got, want, _ in _cases(26, controller={"parallel_disturbance": parallel}):
        assert_pinned(got["Fd"], want["Fd"], "F_d (26)")
        assert_pinned(got["err"], want["err"], "|e_x0| (25)")


@pytest.mark.parametrize("gains", ["inertia_scaled", "moment", "per_axis"])
@pytest.mark.parametrize("parallel", ["projected", "full"])
def test_payload_moment_27_28(gains, parallel):
    """(27)-(28) M_d under each payload_att_gains reading (Q1) and each parallel reading (Q8)."""
    for got, want, _ in _cases(28, controller={"payload_att_gains": gains, "parallel_disturbance": parallel}):
        assert_pinned(got["Md"], want["Md"], f"M_d (28) {gains}")


def test_load_distribution_29_34():
    """(29)-(33): q_d,i = -mu_d,i/|mu_d,i| of the minimum-norm distribution; the reference's mu_d
    itself reproduces (29) (self-check of the transcription)."""
    for got, want, info in _cases(32):
        assert_pinned(got["qd"], want["qd"], "q_d (33)")
        P, R0 = info["pp"].P, info["s"]["R0"]
        mu_d = want["mu_d"]
        np.testing.assert_allclose(mu_d.sum(axis=0), want["Fd"], rtol=1e-12, atol=1e-12)
        moment = sum(ref.hat(r) @ R0.T @ m for r, m in zip(np.asarray(P.rho), mu_d, strict=True))
        np.testing.assert_allclose(moment, want["Md"], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("accel", ["pred", "oracle"])
def test_parallel_part_35(accel):
    """(34)-(36): u_par,i = mu_i + m_i l0 |omega_i|^2 q_i + m_i q_i q_i^T a_i (the q-component of u_i:
    u_perp is orthogonal to q_i), with a_i from the predicted (A-pred) or the plant's accelerations."""
    for got, want, _ in _cases(35, controller={"accel_source": accel}):
        assert_pinned(got["u_par"], want["u_par"], f"u_par (35) {accel}")


@pytest.mark.parametrize("accel", ["pred", "oracle"])
def test_attachment_acceleration_36(accel):
    """(36) a_i, isolated: q_i . a_i = (q_i . u_i - q_i . mu_i - m_i l0 |omega_i|^2) / m_i from the
    kernel's u_i, against the reference a_i (A-pred sums the actual cable forces mu_j (34))."""
    for got, want, info in _cases(36, controller={"accel_source": accel}):
        P, s = info["pp"].P, info["s"]
        q, w, m = s["q"], s["w"], np.asarray(P.m)
        qu = np.einsum("ij,ij->i", got["u"], q)
        qmu = np.einsum("ij,ij->i", want["mu"], q)
        qa = (qu - qmu - m * P.l0 * np.einsum("ij,ij->i", w, w)) / m
        # the tolerance is relative to the terms that were subtracted
        scale = np.abs(qu / m).max()
        assert np.abs(qa - np.einsum("ij,ij->i", want["a"], q)).max() <= 1e-11 * scale


@pytest.mark.parametrize("cable_ff", ["fd", "rot", "zero"])
@pytest.mark.parametrize("accel", ["pred", "oracle"])
def test_perpendicular_part_37_38(cable_ff, accel):
    """(37)-(38) u_perp,i = (I - q q^T) u_i, with omega_d from each cable_ff reading (§5.6)."""
    for got, want, _ in _cases(37, controller={"cable_ff": cable_ff, "accel_source": accel}):
        assert_pinned(got["u_perp"], want["u_perp"], f"u_perp (37) {cable_ff}")


def test_desired_force_39():
    """(39) u_i = u_par,i + u_perp,i over every reading drawn at random."""
    rng = np.random.default_rng(39)
    for _ in range(N_CASES):
        ctrl = {
            "cable_ff": ["fd", "rot", "zero"][int(rng.integers(3))],
            "accel_source": ["pred", "oracle"][int(rng.integers(2))],
            "payload_att_gains": ["inertia_scaled", "moment", "per_axis"][int(rng.integers(3))],
            "parallel_disturbance": ["projected", "full"][int(rng.integers(2))],
        }
        got, want, _ = _cooperative_case(rng, controller=ctrl)
        assert_pinned(got["u"], want["u"], f"u (39) {ctrl}")


@pytest.mark.parametrize("cable_ff", ["fd", "rot", "zero"])
@pytest.mark.parametrize("first", [False, True])
def test_cable_rate_feedforward_5_6(cable_ff, first):
    """§5.6: qd_dot, omega_d, omega_d_dot for cable_ff = fd (dirty derivatives, zero on the first
    update), rot (q_d fixed in the desired payload frame), zero."""
    for got, want, info in _cases(56, controller={"cable_ff": cable_ff}, first=first):
        for k in ("qd_dot", "wd", "wd_dot"):
            if np.abs(want[k]).max() == 0.0:
                assert np.all(got[k] == 0.0), k
            else:
                assert_pinned(got[k], want[k], f"{k} {cable_ff}", floor=_derivative_floor(k, info))
    if cable_ff != "zero" and not (first and cable_ff == "fd"):
        assert np.abs(want["wd_dot"]).max() > 0  # the case is not vacuous


@pytest.mark.parametrize("when", ["before", "after", "switch"])
@pytest.mark.parametrize("viewpoint_from", ["actual", "desired"])
def test_desired_attitude_40_42(when, viewpoint_from):
    """(40)-(42) b3d, b1c, R_d from u_i and the heading command b1d of §11.4 (payload heading before
    the yaw switch, towards the viewpoint from the actual or desired quadrotor position after)."""
    for got, want, _ in _cases(40, when=when, heading={"viewpoint_from": viewpoint_from}):
        for k in ("b1d", "b3d", "b1c", "Rd"):
            assert_pinned(got[k], want[k], f"{k} (40)-(42)")


@pytest.mark.parametrize("when", ["before", "after", "switch"])
@pytest.mark.parametrize("near", [False, True])
@pytest.mark.parametrize("first", [False, True])
def test_attitude_feedforward_8_1(when, near, first):
    """§8.1: b3d_dot = D[b3d], b3d_ddot = D[b3d_dot], Omega_d = D with the increment
    log(R_d,k-1^T R_d,k), Omega_d_dot = D[Omega_d]; Omega_d restarts at 0 at the yaw switch; all
    zero on the first update. ``near``: the log map's small-angle branch."""
    for got, want, info in _cases(81, count=N_CASES // 2, when=when, near=near, first=first):
        for k in ("b3d_dot", "b3d_ddot", "Wd", "Wd_dot"):
            if np.abs(want[k]).max() == 0.0:
                assert np.all(got[k] == 0.0), k
            else:
                assert_pinned(got[k], want[k], f"{k} (8.1)", floor=_derivative_floor(k, info))


def test_attitude_feedforward_zero_reading():
    for got, _, _ in _cases(82, count=5, controller={"att_ff": "zero"}, first=False):
        for k in ("b3d_dot", "b3d_ddot", "Wd", "Wd_dot"):
            assert np.all(got[k] == 0.0), k


@pytest.mark.parametrize("scaling", ["over_m0", "times_m0"])
@pytest.mark.parametrize("cable_ff", ["fd", "rot"])
def test_estimators_43_45(scaling, cable_ff):
    """(43)-(45) one forward-Euler step of the three estimators (h_x0/m0 or h_x0 m0, Q9)."""
    for got, want, _ in _cases(43, controller={"estimator_x0_scaling": scaling, "cable_ff": cable_ff}):
        for k in ("est_x0", "est_R0", "est_xi"):
            assert_pinned(got[k], want[k], f"{k} (43)-(45)")
        assert got["flags"][0] == 1.0


def test_yaw_switch_flag():
    """The yaw-switch update sets the switched flag; later updates find it set."""
    for got, _, info in _cases(11, count=6):
        assert got["flags"][1] == (0.0 if info["when"] == "before" else 1.0)


# ------------------------------------------------------------------------------------------------
# attitude laws (§8, §9), allocation (M1), attitude layer
# ------------------------------------------------------------------------------------------------


def _gain_dict(g) -> dict:
    return {k: g[k] for k in ("kb", "kwb", "kIb", "cIb", "ky", "kwy", "kIy", "cIy")}


def _attitude_inputs(rng, small=1.0):
    """Random inputs of the attitude laws; ``small`` < 1 shrinks the attitude error and the rates
    (so that the allocation is not always saturated)."""
    Rd = Rotation.random(random_state=rng).as_matrix()
    if small < 1.0:
        R = Rd @ Rotation.from_rotvec(rng.normal(scale=small, size=3)).as_matrix()
    else:
        R = Rotation.random(random_state=rng).as_matrix()
    return {
        "R": R,
        "W": rng.normal(scale=2.0 * small, size=3),
        "J": _spd(rng, 0.002, 0.004),
        "Rd": Rd,
        "b3d": Rd[:, 2],
        "b1c": Rd[:, 0],
        "b3d_dot": rng.normal(scale=small, size=3),
        "b3d_ddot": rng.normal(scale=3 * small, size=3),
        "Wd": rng.normal(scale=2.0 * small, size=3),
        "Wd_dot": rng.normal(scale=5.0 * small, size=3),
        "eI": rng.normal(scale=0.5 * small, size=3),
    }


@pytest.mark.parametrize("weight", ["scalar", "separated"])
def test_gc_moment_61_62(weight):
    """(61)-(63) GC body moment and the integrand of (62) with c scalar or diag(c_Ib, c_Ib, c_Iy)."""
    rng = np.random.default_rng(61)
    for _ in range(N_CASES_ATT // 5):
        pp, gains = _random_run(rng, {"name": "gc", "gc_integral_weight": weight})
        for _ in range(5):
            x = _attitude_inputs(rng)
            M, rate = _run_gc(x["R"], x["W"], x["J"], x["Rd"], x["Wd"], x["Wd_dot"], x["eI"], pp.C)
            M_ref, rate_ref = ref.gc_moment(
                x["R"], x["W"], x["J"], x["Rd"], x["Wd"], x["Wd_dot"], x["eI"], _gain_dict(gains), weight
            )
            assert_pinned(M, M_ref, "GC M (61)")
            assert_pinned(rate, rate_ref, "GC de_I/dt (62)")


def test_dygc_moment_46_55():
    """(46)-(55) DYGC body moment and the integrands of (49), (54)."""
    rng = np.random.default_rng(46)
    for _ in range(N_CASES_ATT // 5):
        pp, gains = _random_run(rng)
        for _ in range(5):
            x = _attitude_inputs(rng)
            keys = ("R", "W", "J", "b3d", "b3d_dot", "b3d_ddot", "b1c", "Rd", "Wd", "Wd_dot", "eI")
            M, rate = _run_dygc(*(x[k] for k in keys), pp.C)
            M_ref, rate_ref = ref.dygc_moment(*(x[k] for k in keys), _gain_dict(gains))
            assert_pinned(M, M_ref, "DYGC M (51), (55)")
            assert_pinned(rate, rate_ref, "DYGC integrands (49), (54)")


@pytest.mark.parametrize("mode", ["clip", "yaw_last"])
def test_allocation_m1(mode):
    """(M1) rotor commands and the yaw moment they produce, against A^-1 of (23) built here; the
    draws cover feasible, yaw-saturated and thrust-saturated demands."""
    rng = np.random.default_rng(23)
    saturated = 0
    for _ in range(N_CASES_ATT // 10):
        pp, _ = _random_run(rng, {"allocation": mode})
        P = pp.P
        for _ in range(10):
            f = rng.uniform(0.0, 4.5 * P.f_max)
            M = rng.normal(size=3) * np.array([P.lever, P.lever, P.c_tau]) * P.f_max * rng.uniform(0, 2)
            cmd, m3 = _run_allocate(f, M, P, pp.C)
            cmd_ref, m3_ref = ref.allocate(f, M, P.lever, P.c_tau, P.f_max, mode)
            np.testing.assert_allclose(cmd, cmd_ref, rtol=0, atol=RTOL * P.f_max)
            np.testing.assert_allclose(m3, m3_ref, rtol=0, atol=RTOL * P.c_tau * P.f_max)
            saturated += abs(m3_ref - M[2]) > 1e-6 * P.c_tau
    assert 0 < saturated < N_CASES_ATT  # both regimes drawn


def _attitude_layer_case(rng, controller):
    pp, gains = _random_run(rng, controller)
    P, C = pp.P, pp.C
    n = P.n
    y = random_state(rng, P)
    s = _view(y, n)
    CS = make_ctrl_state(n)
    for i in range(n):
        x = _attitude_inputs(rng, small=rng.uniform(0.01, 0.5))
        s.R[i], s.Omega[i] = x["R"], x["W"]
        CS.b3d[i], CS.b1c[i], CS.Rd[i] = x["b3d"], x["b1c"], x["Rd"].ravel()
        CS.b3d_dot[i], CS.b3d_ddot[i], CS.Wd[i], CS.Wd_dot[i] = (
            x["b3d_dot"],
            x["b3d_ddot"],
            x["Wd"],
            x["Wd_dot"],
        )
        CS.integ[i] = x["eI"]
        # a thrust vector about hover size, roughly along -b3d, so that most allocations are feasible
        CS.u[i] = (
            -(P.m[i] + P.m0 / n) * P.g * rng.uniform(0.5, 1.5) * (x["b3d"] + rng.normal(scale=0.2, size=3))
        )
    before = {
        k: np.array(getattr(CS, k))
        for k in ("u", "b3d", "b3d_dot", "b3d_ddot", "b1c", "Rd", "Wd", "Wd_dot", "integ")
    }
    _run_attitude(y, pp, CS)
    g = _gain_dict(gains)
    name, mode = pp.cfg.controller.name, pp.cfg.controller.allocation
    antiwindup = pp.cfg.controller.yaw_antiwindup == "conditional"
    weight = pp.cfg.controller.gc_integral_weight
    sat = []
    for i in range(n):
        R, W, J = s.R[i], s.Omega[i], np.array(P.J[i])
        f = -before["u"][i] @ R @ ref.E3  # (22)
        Rd = before["Rd"][i].reshape(3, 3)
        if name == "gc":
            M, rate = ref.gc_moment(
                R, W, J, Rd, before["Wd"][i], before["Wd_dot"][i], before["integ"][i], g, weight
            )
        else:
            M, rate = ref.dygc_moment(
                R,
                W,
                J,
                *(before[k][i] for k in ("b3d", "b3d_dot", "b3d_ddot", "b1c")),
                Rd,
                before["Wd"][i],
                before["Wd_dot"][i],
                before["integ"][i],
                g,
            )
        cmd, m3 = ref.allocate(f, M, P.lever, P.c_tau, P.f_max, mode)
        gap = abs(m3 - M[2]) / (1.0 + abs(M[2]))
        assert not 1e-13 < gap < 1e-9, "yaw saturation too close to call"
        sat.append(gap > 1e-9)
        integ = before["integ"][i] + C.dt_att * rate  # forward Euler
        if antiwindup and sat[-1]:  # Q26: the yaw integral is frozen while M3 is not delivered
            integ[2] = before["integ"][i][2]
        assert_pinned(CS.M_cmd[i], M, f"{name} M")
        np.testing.assert_allclose(CS.rotor_cmd[i], cmd, rtol=0, atol=RTOL * P.f_max)
        assert_pinned(CS.integ[i], integ, f"{name} integrals, antiwindup={antiwindup}")
    return sat


@pytest.mark.parametrize("name", ["dygc", "gc"])
@pytest.mark.parametrize("antiwindup", ["none", "conditional"])
@pytest.mark.parametrize("allocation", ["clip", "yaw_last"])
def test_attitude_layer_integrals_and_antiwindup(name, antiwindup, allocation):
    """The attitude layer: f = -u . b3 (22), the selected moment law, the allocation (M1), one Euler
    step of the integrals with the yaw component frozen on yaw-saturated updates (Q26, conditional)."""
    rng = np.random.default_rng(26)
    ctrl = {"name": name, "yaw_antiwindup": antiwindup, "allocation": allocation}
    sat = sum((_attitude_layer_case(rng, ctrl) for _ in range(N_CASES)), [])
    assert 0 < sum(sat) < len(sat)  # saturated and unsaturated yaw both drawn


def test_distribution_matrix_of_the_plant_matches_the_reference():
    """The kernels' precomputed P^dagger (32) comes from params.load_distribution_matrix; the
    reference builds its own P (30): both agree."""
    rng = np.random.default_rng(30)
    for _ in range(5):
        pp, _ = _random_run(rng)
        rho = np.asarray(pp.P.rho)
        np.testing.assert_array_equal(load_distribution_matrix(rho), ref.distribution_matrix(rho))


@pytest.mark.xfail(
    strict=True,
    reason="geometry.log_so3 truncates its small-angle series (phi < 1e-2) after the phi^2 term: "
    "relative error 7 phi^4 / 360, 1.5e-10 at phi = 9.9e-3, not round-off (reported, not fixed here)",
)
def test_log_map_of_the_rate_differentiator():
    """§8.1 takes Omega_d from the increment log(R_d,k-1^T R_d,k); typical increments |Omega_d| dt
    are 1e-3..3e-2 rad. The kernels' log map against the exact one (reference.log_so3) on angles
    across both branches; outside 1e-3..1e-2 it agrees to round-off (the cooperative-layer tests
    above draw their increments there)."""
    rng = np.random.default_rng(813)
    for phi in np.geomspace(1e-5, 3.0, 60):
        theta = phi * _unit(rng)
        R = Rotation.from_rotvec(theta).as_matrix()
        assert_pinned(_run_log(R), ref.log_so3(R), f"log at phi = {phi:.2e}")
