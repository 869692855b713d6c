"""Trajectories as a contract: every registered trajectory's derivatives against finite
differences of its own position (and heading), continuity across its phase boundaries, the
figure-eight's reference table against the compiled kernels bit for bit, the configs' validation,
the registry, and `cable-yaw run traj=waypoints|step` end to end."""

from __future__ import annotations

import ast
import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cable_yaw import compose, load_run
from cable_yaw.config import (
    TRAJECTORY_SCHEMAS,
    EvalConfig,
    RunConfig,
    SimConfig,
    TrajectoryConfig,
)
from cable_yaw.params import ParameterError
from cable_yaw.reference import REF_COLS, reference_row
from cable_yaw.scenario.figure_eight import FigureEight
from cable_yaw.scenario.reference import PreparedPath, build_reference_table
from cable_yaw.scenario.step import HoverStep, StepConfig
from cable_yaw.scenario.trajectories import TRAJECTORIES, make_trajectory
from cable_yaw.scenario.trajectory import payload_attitude_reference, payload_reference
from cable_yaw.scenario.waypoints import WaypointPath, WaypointsConfig
from cable_yaw.sim.runner import prepare, simulate

ROOT = Path(__file__).resolve().parents[1]

CONFIGS = {
    "slow": TrajectoryConfig(),
    "fast": TrajectoryConfig(name="fast", period=10.0),
    "literal": TrajectoryConfig(prep="literal"),
    "waypoints": WaypointsConfig(),
    "waypoints_velocity_yaw": WaypointsConfig(yaw_mode="velocity"),
    "waypoints_two": WaypointsConfig(points=[[1.0, -1.0, -1.2], [3.0, 2.0, -2.0]], times=[2.0, 9.0]),
    "step": StepConfig(),
    "step_diagonal_velocity_yaw": StepConfig(direction=[1.0, 1.0, -0.5], size=-0.8, yaw_mode="velocity"),
}
SMOOTH = [k for k in CONFIGS if k != "literal"]  # C^3 references (the literal prep is C^1)


def boundaries(traj) -> list[float]:
    """The phase boundaries (simulation times, s) of a trajectory."""
    if isinstance(traj, FigureEight):
        TP = traj.TP
        return [TP.ascent_time, TP.tau_accel, TP.tau_lap1 - TP.T_b, TP.tau_lap1, TP.tau0]
    out = [traj.ascent_time, traj.tau_path]
    if isinstance(traj, WaypointPath):
        out += list(traj.tau0 + traj.times[1:])
    if isinstance(traj, HoverStep):
        out.append(traj.tau0 + traj.rise_time)
    return out


def interior_times(traj, margin: float = 0.05, per_phase: int = 4) -> np.ndarray:
    """Times strictly inside every phase (at least ``margin`` s from any boundary)."""
    b = [0.0, *boundaries(traj), boundaries(traj)[-1] + 10.0]
    rng = np.random.default_rng(7)
    return np.concatenate(
        [
            rng.uniform(lo + margin, hi - margin, per_phase)
            for lo, hi in zip(b[:-1], b[1:], strict=True)
            if hi - lo > 3 * margin
        ]
    )


def bits(*parts) -> bytes:
    return np.concatenate([np.asarray(p, dtype=float).ravel() for p in parts]).tobytes()


def heading(traj, tau):
    psi, rate, acc = traj.heading(tau)
    return np.unwrap(psi), rate, acc


@pytest.fixture(scope="module")
def trajs():
    return {k: make_trajectory(c) for k, c in CONFIGS.items()}


def test_registry_is_complete_and_every_traj_yaml_composes():
    assert TRAJECTORIES.keys() == TRAJECTORY_SCHEMAS.keys()
    names = sorted(p.stem for p in (ROOT / "conf" / "traj").glob("*.yaml"))
    assert {"slow", "fast", "fast_feasible", "waypoints", "step"} <= set(names)
    for name in names:
        cfg = compose([f"traj={name}"])
        assert isinstance(cfg.traj, TRAJECTORY_SCHEMAS[cfg.traj.kind]) and cfg.traj.name == name
        pp = prepare(cfg)
        assert np.isfinite(pp.TP.tau0) and pp.TP.start_position()[2] == 0.0


def test_the_figure_eight_configs_are_unchanged():
    assert compose(["traj=slow"]).traj == TrajectoryConfig(name="slow", period=20.0)
    assert compose(["traj=fast"]).traj == TrajectoryConfig(name="fast", period=10.0)
    assert compose(["traj=fast_feasible"]).traj == TrajectoryConfig(name="fast_feasible", period=12.0)


def test_a_mismatched_kind_is_refused():
    cfg = WaypointsConfig()
    cfg.kind = "step"
    with pytest.raises(ParameterError, match=r"^traj\.kind"):
        make_trajectory(cfg)
    cfg.kind = "spiral"
    with pytest.raises(ParameterError, match=r"^traj\.kind = 'spiral': must be one of"):
        make_trajectory(cfg)


@pytest.mark.parametrize("key", list(CONFIGS))
def test_derivatives_agree_with_finite_differences_second_order(trajs, key):
    """v, a, jerk = d/dt of x, v, a by central differences, whose error falls by ~4 when the step
    halves (second order): a wrong derivative leaves an error that does not fall."""
    traj = trajs[key]
    t = interior_times(traj)
    x, v, a, j = traj.reference(t)
    for name, f, df in (("x->v", 0, v), ("v->a", 1, a), ("a->j", 2, j)):
        errs = []
        for d in (2e-3, 1e-3):
            hi, lo = traj.reference(t + d)[f], traj.reference(t - d)[f]
            errs.append(np.abs((hi - lo) / (2 * d) - df).max())
        assert errs[1] < 1e-4 and errs[1] <= errs[0] / 3.0 + 1e-10, (key, name, errs)


@pytest.mark.parametrize("key", list(CONFIGS))
def test_heading_rates_agree_with_finite_differences(trajs, key):
    """Omega0d = (0, 0, psi'), Omega0d' = (0, 0, psi'') of (58) against differences of psi (where
    the payload moves: (58) is undefined at rest)."""
    traj = trajs[key]
    t = interior_times(traj)
    _, v, _, _ = traj.reference(t)
    t = t[np.hypot(v[:, 0], v[:, 1]) > 0.2]
    if not len(t):
        pytest.skip("never moves horizontally")
    _, rate, acc = traj.heading(t)
    for f, df in ((0, rate), (1, acc)):
        errs = []
        for d in (2e-3, 1e-3):
            hi = heading(traj, np.column_stack([t - d, t + d]).ravel())[f].reshape(-1, 2)
            errs.append(np.abs((hi[:, 1] - hi[:, 0]) / (2 * d) - df).max())
        assert errs[1] < 1e-4 and errs[1] <= errs[0] / 3.0 + 1e-10, (key, f, errs)
    R, W, Wd = traj.attitude_reference(t)
    psi = traj.heading(t)[0]
    np.testing.assert_allclose(R[:, :2, 0], np.column_stack([np.cos(psi), np.sin(psi)]), atol=1e-15)
    np.testing.assert_array_equal(W[:, 2], rate)
    np.testing.assert_array_equal(Wd[:, 2], acc)
    assert not W[:, :2].any() and not Wd[:, :2].any()


@pytest.mark.parametrize("key", SMOOTH)
def test_continuous_to_the_jerk_across_phase_boundaries(trajs, key):
    traj = trajs[key]
    for b in boundaries(traj):
        for eps in (1e-6,):
            left = np.array(traj.reference(np.array([b - eps]))).reshape(4, 3)
            right = np.array(traj.reference(np.array([b + eps]))).reshape(4, 3)
            jump = np.abs(right - left).max(axis=1)
            assert (jump < 1e-4).all(), (key, b, jump)


def test_waypoints_pass_through_the_points_and_rest_at_both_ends(trajs):
    traj = trajs["waypoints"]
    cfg = CONFIGS["waypoints"]
    x, v, a, j = traj.reference(traj.tau0 + np.asarray(cfg.times, dtype=float))
    np.testing.assert_allclose(x, cfg.points, atol=1e-12)
    for d in (v, a, j):
        np.testing.assert_allclose(d[[0, -1]], 0.0, atol=1e-12)
    x, v, a, j = traj.reference(traj.tau0 + cfg.times[-1] + np.array([0.5, 30.0]))
    np.testing.assert_array_equal(x, [cfg.points[-1]] * 2)
    assert not (v.any() or a.any() or j.any())
    x, *_ = traj.reference(np.array([0.0, traj.ascent_time, traj.tau_path]))
    np.testing.assert_allclose(x, [[0.0, 0.0, 0.0], cfg.points[0], cfg.points[0]], atol=1e-15)


def test_step_goes_from_rest_to_rest_by_size_along_direction(trajs):
    traj = trajs["step_diagonal_velocity_yaw"]
    e = np.array([1.0, 1.0, -0.5]) / np.linalg.norm([1.0, 1.0, -0.5])
    x, v, a, j = traj.reference(traj.tau0 + np.array([-1.0, 0.0, traj.rise_time, traj.rise_time + 5.0]))
    np.testing.assert_allclose(x[:2], [[0.0, 0.0, -1.0]] * 2, atol=1e-15)
    np.testing.assert_allclose(x[2:], [[0.0, 0.0, -1.0] - 0.8 * e] * 2, atol=1e-12)
    for d in (v, a, j):
        np.testing.assert_allclose(d, 0.0, atol=1e-12)
    _, vm, _, _ = traj.reference(np.array([traj.tau0 + 0.5 * traj.rise_time]))
    np.testing.assert_allclose(vm[0] / np.linalg.norm(vm[0]), -e, atol=1e-12)


@pytest.mark.parametrize("prep", ["smooth", "literal"])
def test_figure_eight_table_is_the_kernels_bit_for_bit(prep):
    """Row k of the table = payload_reference / payload_attitude_reference at tau = s h,
    s = k coop_every (the loop's own float products), and reference_row rebuilds the kernel's
    R0d, Omega0d, Omega0d' exactly."""
    pp = prepare(
        dataclasses.replace(
            RunConfig(),
            traj=TrajectoryConfig(prep=prep),
            sim=SimConfig(t_end=20.0),
            eval=EvalConfig([0.0, 20.0]),
        )
    )
    ref = build_reference_table(pp.TP, pp.S.h, pp.C.coop_every, pp.n_steps)
    assert ref.tau0 == pp.TP.tau0 and ref.rows.shape == (-(-pp.n_steps // pp.C.coop_every), REF_COLS)
    TP = pp.TP.TP
    for k in range(0, ref.rows.shape[0], 7):
        tau = (k * pp.C.coop_every) * pp.S.h
        x, v, a, _ = payload_reference(tau, TP)
        got = reference_row(ref, k)
        assert bits(*got) == bits(x, v, a, *payload_attitude_reference(tau, TP)), (k, tau)


def test_table_size_is_bounded():
    cfg = dataclasses.replace(RunConfig(), sim=SimConfig(t_end=1e9))
    with pytest.raises(
        ParameterError, match=r"^sim\.t_end = 1000000000\.0, sim\.cooperative_hz = 100\.0: "
    ) as e:
        prepare(cfg)
    assert "\n" not in str(e.value)


BAD = [
    (WaypointsConfig(points=[[0.0, 0.0, -1.0]], times=[0.0]), "traj.points"),
    (WaypointsConfig(points=[[0.0, 0.0, -1.0], [1.0, float("nan"), -1.0]], times=[0.0, 1.0]), "traj.points"),
    (WaypointsConfig(points=[[0.0, 0.0, -1.0], [1.0, 0.0, 0.0]], times=[0.0, 1.0]), "traj.points"),
    (WaypointsConfig(points=[[0.0, 0.0], [1.0, 0.0]], times=[0.0, 1.0]), "traj.points"),
    (WaypointsConfig(points="abc", times=[0.0, 1.0]), "traj.points"),
    (WaypointsConfig(times=[0.0, 6.0, 6.0, 18.0, 24.0]), "traj.times"),
    (WaypointsConfig(times=[0.0, 6.0, 12.0, 18.0]), "traj.times"),
    (WaypointsConfig(times=[0.0, 6.0, 12.0, 18.0, float("inf")]), "traj.times"),
    (WaypointsConfig(ascent_time=0.0), "traj.ascent_time"),
    (WaypointsConfig(hover_time=-1.0), "traj.hover_time"),
    (WaypointsConfig(yaw_mode="spin"), "traj.yaw_mode"),
    (WaypointsConfig(yaw=float("nan")), "traj.yaw"),
    (StepConfig(direction=[0.0, 0.0, 0.0]), "traj.direction"),
    (StepConfig(direction=[1.0, 0.0]), "traj.direction"),
    (StepConfig(position=[0.0, 0.0, 0.5]), "traj.position"),
    (StepConfig(size=2.0, direction=[0.0, 0.0, 1.0]), "traj.size"),
    (StepConfig(size=float("inf")), "traj.size"),
    (StepConfig(rise_time=0.0), "traj.rise_time"),
    (StepConfig(yaw_mode="velocity", yaw="north"), "traj.yaw"),
]


@pytest.mark.parametrize(("cfg", "field"), BAD)
def test_bad_trajectory_configs_are_refused_in_one_line(cfg, field):
    with pytest.raises(ParameterError) as e:
        make_trajectory(cfg)
    msg = str(e.value)
    assert msg.startswith(f"{field} = ") and "\n" not in msg, msg


def test_control_does_not_import_the_trajectories():
    """The controller reads the reference table (cable_yaw.reference); it imports no scenario
    code at all (the heading law lives in control/heading.py; tests/test_layers.py checks
    every layer)."""
    for path in (ROOT / "cable_yaw" / "control").glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if (
                isinstance(node, ast.ImportFrom)
                and node.module
                and node.module.startswith("cable_yaw.scenario")
            ):
                raise AssertionError((path.name, node.module))


class Bob(PreparedPath):
    """A trajectory in plain numpy: after the generic prep, z = -1 - 0.1 (1 - cos t)^2 (at rest
    at t = 0 to the jerk)."""

    def __init__(self):
        super().__init__(2.0, 1.0, 0.0, "fixed", 0.3)

    def first_point(self):
        return np.array([1.0, 0.0, -1.0])

    def path(self, t):
        c, s = np.cos(t), np.sin(t)
        zero = np.zeros_like(t)
        z = (
            -1.0 - 0.1 * (1 - c) ** 2,
            -0.2 * (1 - c) * s,
            -0.2 * (s * s + c - c * c),
            -0.2 * (4 * s * c - s),
        )
        x = np.column_stack([zero + 1.0, zero, z[0]])
        return (x, *(np.column_stack([zero, zero, d]) for d in z[1:]))


def test_a_plain_python_trajectory_runs_in_the_loop():
    """The contract is a class and the table is filled by numpy: no numba, no registry needed
    to run one from Python; its derivatives pass the same finite-difference check."""
    traj = Bob()
    t = interior_times(traj)
    for f in range(3):
        d = 1e-4
        fd = (traj.reference(t + d)[f] - traj.reference(t - d)[f]) / (2 * d)
        np.testing.assert_allclose(fd, traj.reference(t)[f + 1], atol=1e-6)
    pp = prepare(
        dataclasses.replace(RunConfig(), sim=SimConfig(t_end=3.0), eval=EvalConfig(window=[0.0, 3.0]))
    )
    pp.TP = traj
    pp.n_steps = int(round((traj.tau0 + 3.0) / pp.S.h))
    res = simulate(pp)
    assert res.status == "completed"
    xd = res.datasets["payload/position_desired"]
    np.testing.assert_allclose(xd[-1], traj.reference(np.array([res.datasets["tau"][-1]]))[0][0], atol=1e-15)
    np.testing.assert_allclose(
        res.datasets["payload/attitude_desired"][-1][:2, 0], [np.cos(0.3), np.sin(0.3)]
    )
    assert np.abs(res.datasets["payload/position"][-1] - xd[-1]).max() < 0.05


def test_step_run_settles_at_the_new_point():
    res = simulate(prepare(compose(["traj=step", "sim.t_end=12", "eval.window=[0,12]"])))
    assert res.status == "completed"
    x = res.datasets["payload/position"]
    assert np.linalg.norm(x[-1] - [0.5, 0.0, -1.0]) < 0.05
    assert x[:, 0].max() > 0.45  # it did move


@pytest.mark.parametrize("traj", ["waypoints", "step"])
def test_run_and_plot_end_to_end(tmp_path, traj):
    out = tmp_path / "run"
    p = subprocess.run(
        [sys.executable, "-m", "cable_yaw.cli", "run", f"traj={traj}", "sim.t_end=2", f"hydra.run.dir={out}"],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert p.returncode == 0, p.stderr
    log = load_run(out / "run.h5")
    assert log.attrs["traj"] == traj and log.attrs["status"] == "completed"
    assert (out / "metrics.json").exists()
    p = subprocess.run(
        [sys.executable, "-m", "cable_yaw.cli", "plot", str(out / "run.h5"), "--out", str(tmp_path / "pl")],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert p.returncode == 0, p.stderr
    assert (tmp_path / "pl" / "overview.png").exists()


def test_bad_waypoints_on_the_command_line_exit_2(tmp_path):
    p = subprocess.run(
        [sys.executable, "-m", "cable_yaw.cli", "run", "traj=waypoints", "traj.times=[0,1,1,2,3]",
         f"hydra.run.dir={tmp_path / 'run'}"],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert p.returncode == 2 and "traj.times" in p.stderr, p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and not (tmp_path / "run").exists()
