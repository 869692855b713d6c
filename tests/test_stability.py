"""The linearised loop (cable_yaw.stability): hand-computed plant frequencies, the default loop's
stability, the finite differences proved, the memory list complete, the unstable case's growth
rate against the nonlinear simulation, the CLI's contract."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import cable_yaw as cy
from cable_yaw.cli.stability import main as stability_main
from cable_yaw.config import PlantConfig
from cable_yaw.control.state import CtrlState
from cable_yaw.params import make_plant_params, make_step_params
from cable_yaw.plant.state import hover_rotor_thrusts, hover_state, hover_tensions
from cable_yaw.scenario.steady import SteadyMotion
from cable_yaw.sim.closed_loop import RunData, make_log_buffers, run_chunk
from cable_yaw.sim.integrator import make_workspace
from cable_yaw.stability.linearise import fd_jacobian, loop_map, plant_map, spectrum
from cable_yaw.stability.state_vector import copy_data, memory_fields, plant_layout

FF_OFF = ["controller.cable_ff=zero", "controller.att_ff=zero"]


@pytest.fixture(scope="session")
def hover():
    return cy.linearise(cy.compose([]), at="hover")


@pytest.fixture(scope="session")
def accel():
    return cy.linearise(cy.compose([]), at="accel")


@pytest.fixture(scope="session")
def accel_ff_off():
    return cy.linearise(cy.compose(FF_OFF), at="accel", check=False)


# ------------------------------------------------------------------------------------------------
# The plant alone, rotor thrusts held at their hover values
# ------------------------------------------------------------------------------------------------


def test_plant_alone_reproduces_hand_computed_frequencies():
    """Attachment points on the payload's centre plane (rho_z = 0), so that at linear order the
    vertical and the lateral motions decouple and the payload's tilt stays out of them:

    * axial (cable stretch) modes, massless spring-damper cables (A2): every quadrotor against
      the payload in phase, m_eff s^2 + c s + k = 0 with 1/m_eff = 1/m + n/m0; and a pattern
      with sum_i e_i = sum_i e_i rho_i = 0 that leaves the payload at rest, m s^2 + c s + k = 0;
    * the lateral swing (quadrotors against the payload, constant vertical thrust): omega^2 =
      (g / l)(1 + m0 / (n m)), l = l0 + T/k the stretched length, T = m0 g / n.

    Tolerance: the map is RKMK4 at h = 2 ms; its error in s is ~ (|s| h)^4 / 120 relative (2e-4
    for the axial mode, |s| h = 0.39; 6e-11 for the swing), so 1e-3 and 1e-6."""
    rho = [[0.1, -0.9, 0.0], [-0.1, -0.3, 0.0], [-0.1, 0.3, 0.0], [0.1, 0.9, 0.0]]
    P = make_plant_params(PlantConfig(attachment_points=rho))
    S = make_step_params(cy.IntegratorConfig())
    n, steps = P.n, 5
    base = RunData(hover_state(P), CtrlState(*[np.zeros(1)] * len(CtrlState._fields)), make_workspace(n),
                   np.zeros((n + 1, 6)), make_log_buffers(0, n), np.zeros((n, 4)), None)  # fmt: skip
    layout = plant_layout(n)
    J = fd_jacobian(plant_map(S, P, hover_rotor_thrusts(P), steps), base, layout)
    s = np.log(spectrum(J, steps * S.h).eigenvalues.astype(complex)) / (steps * S.h)
    m, m0, k, c = P.m[0], P.m0, P.k, P.c

    def damped(mass):
        return complex(-c / (2 * mass), math.sqrt(k / mass - (c / (2 * mass)) ** 2))

    axial_sym = damped(1.0 / (1.0 / m + n / m0))
    axial_still = damped(m)
    l = P.l0 + hover_tensions(P)[0] / k
    swing = 1j * math.sqrt(P.g / l * (1.0 + m0 / (n * m)))
    for target, rtol in ((axial_sym, 1e-3), (axial_still, 1e-3), (swing, 1e-6)):
        assert np.min(np.abs(s - target)) < rtol * abs(target), (target, s[np.argmin(np.abs(s - target))])
    # the swing mode is a pair (x and y)
    assert np.sum(np.abs(s - swing) < 1e-6 * abs(swing)) == 2


# ------------------------------------------------------------------------------------------------
# The default loop
# ------------------------------------------------------------------------------------------------


def test_default_loop_is_stable_at_hover_and_at_the_steady_acceleration(hover, accel):
    assert hover.spectral_radius < 1.0
    assert accel.spectral_radius < 1.0
    for lin in (hover, accel):
        assert lin.point.info["newton_residual"] < 1e-10  # a fixed point of the error dynamics
        assert lin.point.info["neutral_directions"] == 4  # the estimators' redundancy (n = 4)
        assert lin.point.info["neutral_check"] < 1e-6  # J N = N to the FD accuracy
        assert lin.point.info["saturated_fraction"] == 0.0
    # tilted cables, atan(a / g) = 0.92 deg at a = v_e / T_a: not the hover point
    assert accel.point.info["cable_tilt_deg"] == pytest.approx(
        math.degrees(math.atan(math.pi / 20 / 9.81)), rel=0.05
    )
    # translation and Galilean invariance: the Jacobian 1 s later is the same
    assert accel.point.info["jacobian_drift_1s"] < 1e-7


def test_two_step_sizes_agree_and_the_slow_modes_are_resolved(hover):
    """Central differences with eps = 1e-6 and 1e-5 agree to 1e-6 (truncation ~ eps^2, round-off
    ~ 1e-16 / eps); the slowest mode (estimator x0, time constant ~ 200 s: |lambda| = 1 - 5e-5)
    has the same growth rate from a 10-period map (its |lambda|^10 is 10 x further from 1)."""
    assert hover.fd_agreement < 1e-6
    ten = cy.linearise(cy.compose([]), at="hover", periods=10, check=False)
    g1, g10 = hover.modes[0]["growth_rate_per_s"], ten.modes[0]["growth_rate_per_s"]
    assert g1 < 0 and abs(g1 - g10) < 1e-3 * abs(g1)
    assert -0.02 < g1 < -0.001  # time constant of hundreds of seconds, not lost in round-off


def test_linear_prediction_matches_the_nonlinear_run(hover):
    """A perturbation of size 1e-5 (every coordinate) over 30 periods: the nonlinear run and J^30
    differ by the second-order terms, relative O(|delta|) times the map's curvature; bound 1e-3."""
    op, layout = hover.point, hover.layout
    K = 30
    F = loop_map(op.M, op.s0, K)
    delta = 1e-5 * np.random.default_rng(1).standard_normal(layout.dim)
    nonlinear = layout.coordinates(F(layout.perturbed(op.base, delta)), F(op.base))
    linear = np.linalg.matrix_power(hover.J, K) @ delta
    assert np.linalg.norm(nonlinear - linear) < 1e-3 * np.linalg.norm(linear)


@pytest.mark.parametrize("overrides", [[], FF_OFF])
def test_memory_list_is_complete(overrides):
    """Two runs that differ only in a CtrlState entry outside the layout's list (or a flag other
    than 'initialised') give the same next state, bit for bit; one inside the list changes it."""
    lin = cy.linearise(cy.compose(overrides), at="hover", check=False)
    op, layout = lin.point, lin.layout
    F = loop_map(op.M, op.s0, 1)
    ref = F(op.base)
    listed = memory_fields(layout)
    rng = np.random.default_rng(2)
    for f in CtrlState._fields:
        D = copy_data(op.base)
        a = getattr(D.CS, f)
        if f == "flags":
            a[1:] = rng.standard_normal(2) ** 2  # yaw switched: tau0 is never reached; |e_x0|
        else:
            a += 1e-3 * rng.standard_normal(a.shape)
        out = F(D)
        same = np.array_equal(out.y, ref.y) and all(
            np.array_equal(getattr(out.CS, g), getattr(ref.CS, g)) for g in listed if g != "ws.k0"
        )
        assert same == (f not in listed), f


# ------------------------------------------------------------------------------------------------
# The unstable case: no finite-difference feed-forwards, at the steady acceleration
# ------------------------------------------------------------------------------------------------


def _rod_angle(LB, n_log):
    """Payload attitude error about body y, vee((Rd^T R0 - R0^T Rd)/2)_y, per log sample."""
    E = np.einsum("kji,kjl->kil", LB.R0d[:n_log], LB.R0[:n_log])
    return 0.5 * (E[:, 0, 2] - E[:, 2, 0])


def _quad_tilt(LB, n_log):
    """|horizontal part of b3| of all quadrotors together (~ their tilt, rad), per log sample."""
    Rq = LB.Rq[:n_log]
    return np.sqrt((Rq[:, :, 0, 2] ** 2 + Rq[:, :, 1, 2] ** 2).sum(axis=1))


def _growth_from_log(lin, kick: np.ndarray, seconds: float = 8.0, signal=None, skip: float = 1.0) -> float:
    """Run the nonlinear loop from the operating point moved by ``kick`` (local coordinates),
    and fit the log of the peaks of |signal| (default: the rod-axis angle) after ``skip`` s (1/s)."""
    op = lin.point
    steps = int(round(seconds / op.M.S.h))
    D = lin.layout.perturbed(op.base, kick)._replace(
        LB=make_log_buffers(steps // op.M.log_every + 1, op.M.P.n)
    )
    _, n_log, status, _ = run_chunk(op.s0, op.s0 + steps, 0, op.model_for(steps), D)
    assert status == 0
    t = D.LB.tau[:n_log]
    a = np.abs((signal or _rod_angle)(D.LB, n_log))
    peaks = [k for k in range(1, n_log - 1) if a[k] >= a[k - 1] and a[k] > a[k + 1] and t[k] > t[0] + skip]
    assert len(peaks) >= 4
    return float(np.polyfit(t[peaks], np.log(a[peaks]), 1)[0])


def test_feedforward_off_growth_rate_matches_the_simulation(accel_ff_off):
    """rho > 1 at the steady acceleration, the least stable mode the payload's rotation about
    its rod axis (body y). The nonlinear loop grows at the predicted rate: started 1e-6 rad off
    about body y (which excites the other two unstable modes too), within 25 %; started along
    the mode's eigenvector (a pure mode, amplitude 1e-6: nonlinear terms ~1e-6 relative; the
    fit's error from sampling the peaks at 100 Hz ~ 1 %), within 2 %."""
    lin = accel_ff_off
    assert lin.spectral_radius > 1.0
    mode = lin.modes[0]
    g = mode["growth_rate_per_s"]
    assert next(iter(mode["participation"])) == "payload rotation about body y"
    assert 0.3 < mode["frequency_hz"] < 0.6
    about_y = 1e-6 * (np.array(lin.layout.names) == "payload angle about body y")
    assert abs(_growth_from_log(lin, about_y) - g) < 0.25 * g
    v = lin.spectrum.vectors[:, 0].real
    assert abs(_growth_from_log(lin, 1e-6 * v / np.abs(v).max()) - g) < 0.02 * g


def test_short_filter_time_constant_growth_rate_matches_the_simulation():
    """tau_f = 0.01 s: the hover loop is linearly unstable (the attitude differentiator of the
    quadrotors, ~10 Hz); the nonlinear loop kicked by 1e-6 rad of Q2 tilt grows at the predicted
    rate (fit of the peaks of the quadrotors' tilt over 3 s, within 25 %; along the eigenvector
    within 2 %). tau_f = 0.05 s, which diverges in every simulation, is linearly stable at hover and
    at the steady acceleration: its losses come with rotor saturation (docs/REPRODUCTION.md §7)."""
    lin = cy.linearise(cy.compose(["controller.tau_f=0.01"]), at="hover", check=False)
    assert lin.spectral_radius > 1.0
    mode = lin.modes[0]
    g = mode["growth_rate_per_s"]
    assert next(iter(mode["participation"])).startswith("attitude filter")
    kick = 1e-6 * (np.array(lin.layout.names) == "Q2 angle about body x")
    assert abs(_growth_from_log(lin, kick, 3.0, _quad_tilt, 0.5) - g) < 0.25 * g
    v = lin.spectrum.vectors[:, 0].real
    assert abs(_growth_from_log(lin, 1e-6 * v / np.abs(v).max(), 3.0, _quad_tilt, 0.5) - g) < 0.02 * g
    for at in ("hover", "accel"):
        assert cy.linearise(cy.compose(["controller.tau_f=0.05"]), at=at, check=False).spectral_radius < 1.0


@pytest.mark.parametrize("disturbance", ["paper", "none"])
def test_short_filter_loss_is_the_rotor_limit(disturbance):
    """tau_f = 0.05 s is linearly stable (above), diverges with the paper's rotors (f_max = 4 N)
    and completes the whole slow path once the rotors may give 40 N: the loss is the saturation,
    not an eigenvalue crossing (docs/REPRODUCTION.md §7)."""
    from cable_yaw.sim.runner import prepare, simulate

    base = ["controller.tau_f=0.05", f"disturbance={disturbance}", "sim.t_end=150"]
    assert simulate(prepare(cy.compose([*base, "plant.rotor_thrust_max=4.0"]))).status == "diverged"
    assert simulate(prepare(cy.compose([*base, "plant.rotor_thrust_max=40.0"]))).status == "completed"


def test_steady_motion_reference_is_consistent():
    """SteadyMotion's x0d, v0d, a0d, jerk are each other's derivatives (central differences,
    error ~ dt^2 x the next derivative: 1e-6 at dt = 1e-4 s), the ramp ends at a, from rest."""
    m = SteadyMotion((0.0, 0.0, -1.0), 2.0, (1.0, 1.0, 0.0), ramp_time=2.0)
    t = np.linspace(0.0, 5.0, 50001)
    x, v, a, j = m.reference(t)
    dt = t[1] - t[0]
    for f, df in ((x, v), (v, a), (a, j)):
        assert np.abs(np.gradient(f, dt, axis=0)[1:-1] - df[1:-1]).max() < 1e-6
    assert np.allclose(a[-1], 2.0 * np.array([1.0, 1.0, 0.0]) / math.sqrt(2.0)) and not v[0].any()


# ------------------------------------------------------------------------------------------------
# The CLI
# ------------------------------------------------------------------------------------------------


def test_cli_writes_the_contract(tmp_path, capsys):
    assert stability_main(["--out", str(tmp_path), *FF_OFF]) == 0
    data = json.loads((tmp_path / "stability.json").read_text())
    for key in ("spectral_radius", "eigenvalues", "growth_rate_per_s", "frequency_hz", "modes",
                "operating_point", "saturated_fraction", "config"):  # fmt: skip
        assert key in data, key
    assert data["spectral_radius"] > 1.0 and data["operating_point"]["name"] == "hover"
    assert (tmp_path / "eigenvalues.png").stat().st_size > 0
    assert "payload rotation about body y" in capsys.readouterr().out


@pytest.mark.parametrize(
    "args",
    [["--at", "nowhere"], ["gains.kb=-1"], ["--accel", "x"], ["--frobnicate"], ["no.such.key=1"],
     ["sweep", "gains.kb=1:2"], ["sweep", "gains.kb=1:2:1"]],
)  # fmt: skip
def test_cli_bad_input_exits_2_with_one_line(args, tmp_path, capsys):
    assert stability_main([*args, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("cable-yaw: error:") and "\n" not in err
    assert not (tmp_path / "o").exists()


def test_sweep_locates_the_crossing():
    """Bisection on a synthetic spectral radius rho(v) = 0.9 + 0.05 v (crossing at v = 2): the
    bracket shrinks by 2^6 and the interpolated value is exact for a linear rho."""
    from types import SimpleNamespace

    from cable_yaw.stability.sweep import parse_range, sweep

    key, values = parse_range("gains.kb=0:5:6")
    assert key == "gains.kb" and np.allclose(values, [0, 1, 2, 3, 4, 5])
    calls = []

    def fake(v):
        calls.append(v)
        lam = np.array([0.9 + 0.05 * v + 0j])
        mode = {"growth_rate_per_s": 0.0, "frequency_hz": 0.0, "participation": {"x": 1.0}}
        return SimpleNamespace(
            spectral_radius=float(lam[0].real), modes=[mode], spectrum=SimpleNamespace(eigenvalues=lam)
        )

    res = sweep(key, np.array([0.0, 1.5, 3.0]), "hover", fake)
    (c,) = res["crossings"]
    assert abs(c["value"] - 2.0) < 1e-12 and c["stable_side"] == "below"
    assert c["bracket"][1] - c["bracket"][0] == pytest.approx(1.5 / 64)
    assert len(calls) == 3 + 6
