"""The closed loop end to end (in memory): hover with disturbances, short scenario runs,
every configuration option, determinism, and the log a run writes."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from cable_yaw import compose, load_run, simulate
from cable_yaw import registry as R
from cable_yaw.config import RunConfig
from cable_yaw.io.schema import SCHEMA
from cable_yaw.runs.run import run
from cable_yaw.sim.runner import prepare


def _parallel(q, v):
    return np.einsum("...i,...i->...", q, v)[..., None] * q


def _hover_config(accel_source: str = "pred") -> RunConfig:
    cfg = RunConfig()
    cfg.controller.accel_source = accel_source
    cfg.traj.hover_time = 600.0  # hover from tau = 5 s to 605 s, disturbances on from tau = 5 s
    cfg.sim.t_end = 1.0
    cfg.eval.window = [0.0, 1.0]
    return cfg


@pytest.fixture(scope="module")
def hover_runs():
    return {src: simulate(_hover_config(src)) for src in ("pred", "oracle", "pred_dist")}


@pytest.mark.parametrize("source", ["pred", "oracle", "pred_dist"])
def test_hover_with_disturbances_converges(hover_runs, source):
    d = hover_runs[source].datasets
    tau = d["tau"]
    e = np.linalg.norm(d["payload/position"] - d["payload/position_desired"], axis=1)
    early, late = (tau > 10) & (tau < 60), (tau > 550) & (tau < 600)
    # the estimators are slow (integral time constant ~ m0 k_x0 / (h_x0 c_x0 / m0) ~ 200 s): the
    # error keeps shrinking over the 600 s hover, from ~2 cm to a few mm
    assert e[late].mean() < 0.25 * e[early].mean()
    assert e[late].max() < 0.3 * e[early].max()


@pytest.mark.parametrize("source", ["pred", "oracle"])
def test_estimators_approach_the_true_disturbance(hover_runs, source):
    """The force that reaches the payload, Delta_x0 + sum q q^T Delta_xi, is estimated by
    Delta-bar_x0 + sum q q^T Delta-bar_xi (the split between the two is not identifiable)."""
    d = hover_runs[source].datasets
    late = (d["tau"] > 550) & (d["tau"] < 600)
    q = d["cables/direction"][late]
    est = d["estimates/payload_force"][late] + _parallel(q, d["estimates/quadrotor_force"][late]).sum(1)
    true = d["disturbances/payload_force"][late] + _parallel(q, d["disturbances/quadrotor_force"][late]).sum(
        1
    )
    horizontal = slice(0, 2)
    np.testing.assert_allclose(est.mean(0)[horizontal], true.mean(0)[horizontal], rtol=0.15)
    if source == "oracle":
        # With the plant's own accelerations in a_i (36) the vertical estimate is unbiased too. With
        # the closed-loop prediction (A-pred) the quadrotors' share of the commanded correction
        # enters u_par once more (factor 1 + sum m_i / m0 in z), so its estimate settles lower.
        np.testing.assert_allclose(est.mean(0)[2], true.mean(0)[2], rtol=0.15)
    else:
        P = hover_runs[source].prepared.P
        amplification = 1.0 + sum(P.m) / P.m0
        np.testing.assert_allclose(est.mean(0)[2] * amplification, true.mean(0)[2], rtol=0.15)


def _settled_vertical_estimate(run):
    d = run.datasets
    late = (d["tau"] > 550) & (d["tau"] < 600)
    q = d["cables/direction"][late]
    est = d["estimates/payload_force"][late] + _parallel(q, d["estimates/quadrotor_force"][late]).sum(1)
    true = d["disturbances/payload_force"][late] + _parallel(q, d["disturbances/quadrotor_force"][late]).sum(
        1
    )
    return est.mean(0)[2], true.mean(0)[2]


def test_prediction_with_the_estimates_removes_the_vertical_bias(hover_runs):
    """accel_source=pred_dist adds the disturbance estimates to the a_i prediction (36) (the
    option docs/MODEL.md §5.3 offers): the quadrotors' share of the estimated correction no
    longer enters u_par a second time, so the settled vertical estimate is near the truth,
    where A-pred settles at truth / (1 + sum m_i / m0)."""
    est_pred, true = _settled_vertical_estimate(hover_runs["pred"])
    est_dist, true_dist = _settled_vertical_estimate(hover_runs["pred_dist"])
    assert true == pytest.approx(true_dist, rel=1e-3)
    assert abs(est_dist - true) < 0.25 * abs(est_pred - true)
    np.testing.assert_allclose(est_dist, true, rtol=0.15)


@pytest.mark.parametrize("controller", R.CONTROLLERS.names)
def test_short_slow_run_stays_bounded(controller):
    cfg = compose([f"controller={controller}", "traj=slow", "sim.t_end=10"])
    res = simulate(cfg)
    assert res.status == "completed", res.status_reason
    m = res.metrics
    assert max(m["payload_position_rmse"]) < 0.05
    assert max(m["quadrotor_tilt_rmse_deg"]) < 5.0
    assert m["payload_tilt_rmse_deg"] < 5.0
    assert m["min_tension"] > 0.0
    heading = res.datasets["errors/quadrotor_heading"]
    t = res.datasets["time"]
    if controller != "tilt_prioritized":  # the law has no integral: a steady yaw offset, see
        # tests/test_tilt_prioritized.py::test_without_an_integral_the_yaw_disturbance_leaves_its_offset
        assert np.degrees(heading[t > 5.0]).max() < 10.0  # the yaw-switch transient has settled


# every registered option of every choice field other than the controller (cable_yaw.registry),
# and the non-choice settings worth a run of their own
DEFAULTS = dataclasses.asdict(RunConfig())


def _default(field):
    node = DEFAULTS
    for part in field.split("."):
        node = node[part]
    return node


OPTION_OVERRIDES = [
    f"{reg.field}={opt.name}"
    for reg in R.ALL.values()
    if reg is not R.CONTROLLERS
    for opt in reg
    if opt.name != _default(reg.field)
] + [
    "controller.tau_f=0.05",
    "plant=paper_rigid_coupled",
    "plant.cable_unilateral=true",
    "sim=literal",
    "traj=fast_feasible",
    "disturbance=none",
    "disturbance.sign_quad_moment=[1,1,-1]",
    "heading.fixed_yaw_deg=30",
    "sim.log_hz=500",
]


@pytest.mark.parametrize("override", OPTION_OVERRIDES)
@pytest.mark.parametrize("controller", R.CONTROLLERS.names)
def test_every_option_composes_and_runs(override, controller):
    """Each option composes, validates, and runs (through lap 1 and 0.5 s past the yaw switch);
    the log records the value used. A reading that destabilises the loop is a result (diverged),
    not an error."""
    cfg = compose([f"controller={controller}", override, "traj.period=10", "sim.t_end=0.5"])
    res = simulate(cfg)
    assert res.status in ("completed", "diverged")
    key, value = override.split("=")
    node = dataclasses.asdict(cfg)
    if key in ("plant", "sim", "traj", "disturbance"):
        return
    for part in key.split("."):
        node = node[part]
    assert str(node).replace(" ", "").lower() == value.lower() or node == pytest.approx(float(value))


def test_same_config_same_log_bit_for_bit(tmp_path):
    cfg = compose(["traj=fast", "sim.t_end=2"])
    a = run(prepare(cfg), tmp_path / "a", show=False)
    b = run(prepare(cfg), tmp_path / "b", show=False)
    la, lb = load_run(a.path), load_run(b.path)
    for spec in SCHEMA:
        np.testing.assert_array_equal(la[spec.path], lb[spec.path], err_msg=spec.path)
    for k in set(la.attrs) - {"created"}:
        assert str(la.attrs[k]) == str(lb.attrs[k]), k
    ma, mb = dict(a.metrics), dict(b.metrics)
    ma.pop("wall_time_s"), mb.pop("wall_time_s")
    assert ma == mb


def test_log_is_complete_and_reproduces_its_metrics(tmp_path):
    from cable_yaw.analysis.metrics import compute_metrics

    res = run(prepare(compose(["controller=gc", "sim.t_end=1"])), tmp_path, ["controller=gc"], show=False)
    log = load_run(tmp_path / "run.h5")
    N = log.time.shape[0]
    assert N == round((res.prepared.TP.tau0 + 1.0) * 100) and abs(log.time[0] + res.prepared.TP.tau0) < 1e-12
    for spec in SCHEMA:
        assert log[spec.path].shape[0] == N and log.units(spec.path) == spec.units, spec.path
    assert log.attrs["controller"] == "gc" and log.attrs["overrides"] == ["controller=gc"]
    assert log.attrs["config"]["controller"]["allocation"] == "yaw_last"
    again = compute_metrics(log)
    saved = dict(res.metrics)
    for k, v in again.items():
        assert saved[k] == v, k


def test_fast_scenario_diverges_and_is_recorded(tmp_path):
    """(57) as printed diverges in lap 1 with the default readings (docs/MODEL.md §16): the run
    stops, and its log and metrics say so with the reason and the time."""
    res = run(prepare(compose(["traj=fast"])), tmp_path, show=False)
    assert res.status == "diverged" and res.status_reason
    assert -10.0 < res.status_time < 0.0  # during lap 1 (t < 0 before the yaw switch)
    log = load_run(tmp_path / "run.h5")
    assert log.attrs["status"] == "diverged" and abs(log.time[-1] - res.status_time) < 0.02
    assert res.metrics["status"] == "diverged"


def test_log_rows_land_in_their_datasets():
    """Each controller output of a log sample reaches its own schema dataset, and the derived
    quadrotor positions, velocities and wrench are those of the logged state."""
    from cable_yaw.control.state import make_ctrl_state
    from cable_yaw.plant.actuators import rotor_wrench
    from cable_yaw.plant.state import StateView
    from cable_yaw.sim.closed_loop import _log_sample as log_sample
    from cable_yaw.sim.closed_loop import make_log_buffers
    from cable_yaw.sim.runner import assemble_datasets, initial_state

    pp = prepare(compose(["sim.t_end=0.1"]))
    n = pp.P.n
    rng = np.random.default_rng(7)
    CS = make_ctrl_state(n)
    for a in CS:
        a[...] = rng.normal(size=a.shape)
    y = initial_state(pp) + 1e-3 * rng.normal(size=initial_state(pp).shape)
    dist = rng.normal(size=(n + 1, 6))
    LB = make_log_buffers(3, n)
    log_sample(1, 0.25, y, pp.P, CS, dist, LB)
    d = assemble_datasets(LB, 2, pp)
    expected = {
        "payload/position_desired": CS.x0d, "payload/velocity_desired": CS.v0d,
        "payload/attitude_desired": CS.R0d.reshape(3, 3), "payload/force_desired": CS.Fd,
        "payload/moment_desired": CS.Md, "estimates/payload_force": CS.est_x0,
        "estimates/payload_moment": CS.est_R0, "cables/direction_desired": CS.qd,
        "quadrotors/force_command": CS.u, "quadrotors/heading_command": CS.b1d,
        "quadrotors/moment_command": CS.M_cmd, "estimates/quadrotor_force": CS.est_xi,
        "quadrotors/attitude_desired": CS.Rd.reshape(n, 3, 3),
        "quadrotors/rotor_thrust_command": CS.rotor_cmd,
        "disturbances/payload_force": dist[0, :3], "disturbances/quadrotor_moment": dist[1:, 3:],
        "payload/attitude": y[6:15].reshape(3, 3),
    }  # fmt: skip
    for path, want in expected.items():
        np.testing.assert_array_equal(d[path][1], want, err_msg=path)
    assert d["tau"][1] == 0.25 and np.all(d["quadrotors/force_command"][0] == 0.0)
    s = StateView(y, n)
    np.testing.assert_allclose(d["quadrotors/position"][1], s.quad_positions(pp.P), rtol=0, atol=1e-14)
    np.testing.assert_allclose(d["quadrotors/velocity"][1], s.quad_velocities(pp.P), rtol=0, atol=1e-14)
    for i in range(n):
        f, M = rotor_wrench(*s.f[i], pp.P.lever, pp.P.c_tau)
        assert abs(d["quadrotors/thrust"][1, i] - f) < 1e-13
        np.testing.assert_allclose(d["quadrotors/moment"][1, i], M, rtol=0, atol=1e-14)


def test_batched_state_view_matches_row_by_row():
    from cable_yaw.plant.state import StateView

    pp = prepare(compose(["sim.t_end=0.1"]))
    rng = np.random.default_rng(3)
    from cable_yaw.sim.runner import initial_state

    Y = initial_state(pp) + 0.05 * rng.normal(size=(5, initial_state(pp).size))
    batch = StateView(Y, pp.P.n)
    for k in range(5):
        row = StateView(Y[k], pp.P.n)
        np.testing.assert_allclose(
            batch.quad_positions(pp.P)[k], row.quad_positions(pp.P), rtol=0, atol=1e-15
        )
        np.testing.assert_allclose(
            batch.quad_velocities(pp.P)[k], row.quad_velocities(pp.P), rtol=0, atol=1e-15
        )
        np.testing.assert_array_equal(batch.R[k], row.R)
    batch.l[2] = 9.0  # views write through
    assert Y[2, 18 + 6] == 9.0


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_a_non_finite_state_is_caught(bad):
    from cable_yaw.sim.closed_loop import REASONS, _diverged
    from cable_yaw.sim.runner import initial_state

    pp = prepare(compose(["sim.t_end=0.1"]))
    y = initial_state(pp)
    assert _diverged(y, pp.P, pp.limits, 0.0) == 0
    for j in (0, 17, y.size - 1):
        z = y.copy()
        z[j] = bad
        assert REASONS[_diverged(z, pp.P, pp.limits, 0.0)] == "non-finite state", j
