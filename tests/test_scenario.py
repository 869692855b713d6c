"""The scenario of docs/MODEL.md §11: trajectory (56)/(57) with the preparatory phase, payload
heading (58), quadrotor heading commands, disturbances (59), and their parameter validation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cable_yaw.config import DisturbanceConfig, HeadingConfig, TrajectoryConfig
from cable_yaw.control.heading import heading_command
from cable_yaw.params import ParameterError
from cable_yaw.scenario import (
    PREP_LITERAL,
    PREP_SMOOTH,
    VIEWPOINT_FROM_DESIRED,
    disturbance,
    disturbance_np,
    make_disturbance_params,
    make_heading_params,
    make_traj_params,
    payload_attitude_reference,
    payload_heading,
    payload_reference,
    sample_payload_reference,
    t_of_tau,
)

SLOW = {"period": 20.0}
FAST = {"name": "fast", "period": 10.0}
ODD = {"period": 14.0, "ascent_time": 3.0, "hover_time": 2.0, "accel_time": 8.0, "blend_time": 1.5}


def traj(prep: str = "smooth", **kw) -> object:
    return make_traj_params(TrajectoryConfig(prep=prep, **kw))


@pytest.fixture(scope="module", autouse=True)
def _compiled():
    """Compile (or load from numba's cache) every kernel once for this module."""
    for prep in ("smooth", "literal"):
        TP = traj(prep)
        for tau in (1.0, 7.0, 15.0, 21.0, 30.0, 50.0):
            payload_reference(tau, TP)
            payload_attitude_reference(tau, TP)
        sample_payload_reference(np.array([1.0, 30.0]), TP)
        t_of_tau(50.0, TP)
    payload_heading((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 0.0))
    HP = make_heading_params(HeadingConfig(), 4)
    heading_command(50.0, 42.0, 0.0, (0.0, 0.0, -1.8), 0, HP, (1.0, 0.0, 0.0))
    disturbance_np(6.0, make_disturbance_params(), 4)


def ref(tau: float, TP) -> np.ndarray:
    """(4, 3): x, v, a, j at tau."""
    return np.array(payload_reference(float(tau), TP))


def boundaries(TP) -> list[float]:
    return [TP.ascent_time, TP.tau_accel, TP.tau_lap1 - TP.T_b, TP.tau_lap1, TP.tau0]


def one_sided_limits(TP, b: float, eps: float = 1e-9) -> tuple[np.ndarray, np.ndarray]:
    """Left and right limits of (x, v, a, j) at b by linear (first-order Taylor) extrapolation from
    b -+ eps and b -+ 2 eps: the extrapolation error is O(eps^2) (~1e-16 here), so any difference
    above rounding is a jump."""
    left = 2.0 * ref(b - eps, TP) - ref(b - 2.0 * eps, TP)
    right = 2.0 * ref(b + eps, TP) - ref(b + 2.0 * eps, TP)
    return left, right


# ---- trajectory: timeline and lap entry ---------------------------------------------------------


@pytest.mark.parametrize(("kw", "tau0", "x_s"), [(SLOW, 42.0, -11.31), (FAST, 32.0, -22.62)])
def test_timeline(kw, tau0, x_s):
    TP = traj(**kw)
    assert TP.tau_lap1 == 22.0 and TP.tau0 == tau0 and TP.prep == PREP_SMOOTH
    assert traj("literal", **kw).prep == PREP_LITERAL
    assert TP.x_s == pytest.approx(x_s, abs=5e-3)
    assert t_of_tau(tau0 + 3.5, TP) == pytest.approx(3.5, abs=1e-12)


@pytest.mark.parametrize("prep", ["smooth", "literal"])
@pytest.mark.parametrize(("kw", "v_e", "a_ey"), [(SLOW, 1.885, -0.395), (FAST, 3.770, -1.579)])
def test_lap_entry_state(prep, kw, v_e, a_ey):
    """§11.2/§11.3: both variants reach p_e = (0, B, -h0) with velocity (v_e, 0, 0) at tau = 22 s,
    from the preparatory side (the largest double below 22) and on the figure-eight side."""
    TP = traj(prep, **kw)
    assert TP.v_e == pytest.approx(v_e, abs=5e-4) and TP.a_ey == pytest.approx(a_ey, abs=5e-4)
    for tau in (np.nextafter(22.0, 0.0), 22.0):
        x, v, a, j = ref(tau, TP)
        np.testing.assert_allclose(x, [0.0, 4.0, -1.0], rtol=0, atol=1e-9)
        np.testing.assert_allclose(v, [TP.v_e, 0.0, 0.0], rtol=0, atol=1e-9)
        if prep == "smooth" or tau == 22.0:
            np.testing.assert_allclose(a, [0.0, -TP.B * TP.omega2**2, 0.0], rtol=0, atol=1e-9)
            np.testing.assert_allclose(j, [-TP.A * TP.omega1**3, 0.0, 0.0], rtol=0, atol=1e-9)


def test_lap_entry_general_timeline():
    """Non-default durations and period: the straight line still ends exactly at p_e, v_e."""
    TP = traj(**ODD)
    assert TP.tau_lap1 == 13.0 and TP.tau0 == 27.0
    x, v, a, j = ref(np.nextafter(TP.tau_lap1, 0.0), TP)
    np.testing.assert_allclose(x, [0.0, 4.0, -1.0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(v, [TP.v_e, 0.0, 0.0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(a, [0.0, TP.a_ey, 0.0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(j, [TP.j_ex, 0.0, 0.0], rtol=0, atol=1e-9)


def test_phases():
    """P0 ascent from z = 0 to -h0, P1 hover at (x_s, B, -h0), P2 along +e1 at y = B until the
    blends start, z = -h0 on the figure-eight; before tau = 0 the start state at rest."""
    TP = traj(**FAST)
    np.testing.assert_array_equal(ref(0.0, TP), [[TP.x_s, 4.0, 0.0], [0, 0, 0], [0, 0, 0], [0, 0, 0]])
    np.testing.assert_array_equal(ref(-1.0, TP), ref(0.0, TP))
    x, v, _, _ = ref(2.5, TP)
    assert x[2] == pytest.approx(-0.5, abs=1e-12) and v[2] < 0  # S7(1/2) = 1/2, climbing (e3 down)
    for tau in (5.0, 7.3, np.nextafter(10.0, 0.0)):
        np.testing.assert_array_equal(ref(tau, TP), [[TP.x_s, 4.0, -1.0], [0, 0, 0], [0, 0, 0], [0, 0, 0]])
    for tau in (10.5, 15.0, 19.99):
        x, v, a, j = ref(tau, TP)
        assert x[1] == 4.0 and v[1] == a[1] == j[1] == 0.0 and x[2] == -1.0 and v[0] > 0
    X, _, _, _ = sample_payload_reference(np.linspace(22.0, 200.0, 5001), TP)
    assert np.all(X[:, 2] == -1.0)


# ---- trajectory: smoothness --------------------------------------------------------------------


@pytest.mark.parametrize("kw", [SLOW, FAST, ODD], ids=["T20", "T10", "odd"])
def test_smooth_prep_is_C3(kw):
    """Position, velocity, acceleration and jerk continuous at every phase boundary (§11.3)."""
    TP = traj("smooth", **kw)
    for b in boundaries(TP):
        left, right = one_sided_limits(TP, b)
        jump = np.abs(right - left).max(axis=1)
        assert np.all(jump < 1e-9), (b, jump)


@pytest.mark.parametrize(("kw", "dpsidot"), [(SLOW, -0.21), (FAST, -0.42)])
def test_literal_prep_is_C1(kw, dpsidot):
    """The literal variant: x, v continuous; the acceleration jumps by v_e/T_a at tau = 10 s and to
    a_e at 22 s, the jerk jumps at 22 s, psidot jumps by a_ey/v_e at the lap start (§11.3). This also
    shows that the continuity check of the smooth variant detects jumps."""
    TP = traj("literal", **kw)
    acc = TP.v_e / TP.T_a
    for b in boundaries(TP):
        left, right = one_sided_limits(TP, b)
        assert np.abs(right[:2] - left[:2]).max() < 1e-9, b
    left, right = one_sided_limits(TP, 10.0)
    np.testing.assert_allclose(right[2] - left[2], [acc, 0.0, 0.0], rtol=0, atol=1e-9)
    left, right = one_sided_limits(TP, 22.0)
    np.testing.assert_allclose(right[2] - left[2], [-acc, TP.a_ey, 0.0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(right[3] - left[3], [TP.j_ex, 0.0, 0.0], rtol=0, atol=1e-9)
    before = payload_attitude_reference(22.0 - 1e-9, TP)[1][2]
    after = payload_attitude_reference(22.0, TP)[1][2]
    assert before == pytest.approx(0.0, abs=1e-9)
    assert after - before == pytest.approx(TP.a_ey / TP.v_e, abs=1e-9)
    assert after - before == pytest.approx(dpsidot, abs=5e-3)


def phase_times(TP, rng, k: int = 6) -> np.ndarray:
    """k random times strictly inside each phase (P0, P1, P2 before and during the blends, P3, P4)."""
    edges = [0.0, *boundaries(TP), TP.tau0 + 2.0 * TP.T, TP.tau0 + 150.0]
    return np.concatenate(
        [rng.uniform(a + 1e-3, b - 1e-3, k) for a, b in zip(edges[:-1], edges[1:], strict=True)]
    )


@pytest.mark.parametrize("prep", ["smooth", "literal"])
@pytest.mark.parametrize("kw", [SLOW, FAST], ids=["T20", "T10"])
def test_derivatives_match_finite_differences(prep, kw, rng):
    """v, a, j equal central differences of x, v, a (relative 1e-6 of the derivative, or of its
    lap scale v_e omega2^(k-1) where the derivative itself is near zero)."""
    TP = traj(prep, **kw)
    h = 1e-4
    scale = [TP.v_e * TP.omega2**k for k in range(3)]
    for tau in phase_times(TP, rng):
        fd = (ref(tau + h, TP) - ref(tau - h, TP)) / (2.0 * h)
        an = ref(tau, TP)
        for k in range(3):
            err = np.linalg.norm(fd[k] - an[k + 1])
            assert err <= 1e-6 * max(np.linalg.norm(an[k + 1]), scale[k]), (tau, k, fd[k], an[k + 1])


# ---- trajectory: the numbers of §11.2 and §11.3 --------------------------------------------------


def test_fast_lap_extremes():
    """§11.2: fast max speed 4.53 m/s, max acceleration 4.87 m/s^2, extent 6 m x 8 m, lobes at
    y > 0 and y < 0 crossing at the origin, tips at (0, +-4)."""
    TP = traj(**FAST)
    X, V, Acc, _ = sample_payload_reference(np.linspace(TP.tau0, TP.tau0 + TP.T, 100001), TP)
    assert np.linalg.norm(V, axis=1).max() == pytest.approx(4.53, abs=0.01)
    assert np.linalg.norm(Acc, axis=1).max() == pytest.approx(4.87, abs=0.01)
    assert np.ptp(X[:, 0]) == pytest.approx(6.0, abs=1e-6) and np.ptp(X[:, 1]) == pytest.approx(8.0, abs=1e-6)
    np.testing.assert_allclose(ref(TP.tau0 + TP.T / 4, TP)[0], [0.0, 0.0, -1.0], atol=1e-12)
    np.testing.assert_allclose(ref(TP.tau0 + TP.T / 2, TP)[0], [0.0, -4.0, -1.0], atol=1e-12)
    np.testing.assert_allclose(ref(TP.tau0 + TP.T, TP)[0], [0.0, 4.0, -1.0], atol=1e-12)
    # lap 1 (P3) is the same figure-eight
    np.testing.assert_allclose(ref(TP.tau0 - 3.3, TP), ref(TP.tau0 + 6.7, TP), atol=1e-12)


@pytest.mark.parametrize(
    ("kw", "acc", "dev_y", "dev_x"), [(SLOW, 0.34, 0.04, 0.008), (FAST, 0.69, 0.17, 0.067)]
)
def test_straight_line_properties(kw, acc, dev_y, dev_x):
    """§11.3: peak longitudinal acceleration 0.182 v_e, xdot >= 0, maximum deviation from the
    unblended straight line in y and x."""
    TP = traj(**kw)
    taus = np.linspace(TP.tau_accel, TP.tau_lap1, 120001)[:-1]
    X, V, Acc, _ = sample_payload_reference(taus, TP)
    TP_lit = traj("literal", **kw)
    assert Acc[taus < 20.0, 0].max() == pytest.approx(0.182 * TP.v_e, abs=1e-3 * TP.v_e)
    assert Acc[taus < 20.0, 0].max() == pytest.approx(acc, abs=5e-3)
    assert V[:, 0].min() >= 0.0
    assert np.abs(X[:, 1] - TP.B).max() == pytest.approx(dev_y, abs=5e-3)
    sig = (taus - TP.tau_accel) / TP.T_a
    x_unblended = TP.x_s + TP.v_e * TP.T_a * (7 * sig**5 - 14 * sig**6 + 10 * sig**7 - 2.5 * sig**8)
    assert np.abs(X[:, 0] - x_unblended).max() == pytest.approx(dev_x, abs=5e-4)
    assert np.abs(X[taus < 20.0, 0] - x_unblended[taus < 20.0]).max() < 1e-12
    # the literal straight line is x_s + a (tau - 10)^2 / 2
    X_lit, _, A_lit, _ = sample_payload_reference(taus, TP_lit)
    np.testing.assert_allclose(X_lit[:, 0], TP.x_s + 0.5 * TP.v_e / TP.T_a * (taus - 10.0) ** 2, atol=1e-12)
    np.testing.assert_allclose(A_lit[:, 0], TP.v_e / TP.T_a, atol=1e-15)


# ---- payload heading (58) -------------------------------------------------------------------------


def psi_rates(tau: float, TP) -> tuple[float, float, float]:
    _, v, a, j = payload_reference(float(tau), TP)
    return payload_heading(v, a, j)


def wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@pytest.mark.parametrize("kw", [SLOW, FAST], ids=["T20", "T10"])
def test_heading_rates_match_finite_differences(kw, rng):
    """psidot and psiddot of (58) equal central differences of psi (unwrapped) and psidot, in the
    blends and on the laps."""
    TP = traj(**kw)
    h = 1e-4
    taus = np.concatenate([rng.uniform(20.01, 21.99, 6), rng.uniform(22.01, TP.tau0 + 3 * TP.T, 30)])
    for tau in taus:
        p_m, r_m, _ = psi_rates(tau - h, TP)
        p_0, r_0, rr_0 = psi_rates(tau, TP)
        p_p, r_p, _ = psi_rates(tau + h, TP)
        assert abs(wrap(p_p - p_m) / (2 * h) - r_0) <= 1e-6 * max(abs(r_0), 1.0), tau
        assert abs((r_p - r_m) / (2 * h) - rr_0) <= 1e-6 * max(abs(rr_0), 1.0), tau


def test_heading_degenerate_and_quadrants():
    assert payload_heading((0.0, 0.0, 0.4), (0.0, 0.0, 1.0), (0.0, 0.0, 2.0)) == (0.0, 0.0, 0.0)
    assert payload_heading((5e-7, 5e-7, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 0.0)) == (0.0, 0.0, 0.0)
    psi, psidot, _ = payload_heading((-1.0, -1.0, 0.0), (1.0, -1.0, 0.0), (0.0, 0.0, 0.0))
    assert psi == pytest.approx(-0.75 * math.pi) and psidot == pytest.approx(1.0)  # (vx ay - vy ax)/D


@pytest.mark.parametrize("prep", ["smooth", "literal"])
def test_attitude_reference_frame(prep, rng):
    """R0d is a rotation with columns [v_hat, e3 x v_hat, e3]; Omega0d = (0, 0, psidot); identity
    while not moving horizontally."""
    TP = traj(prep, **FAST)
    for tau in phase_times(TP, rng, k=4):
        R9, W, Wd = payload_attitude_reference(float(tau), TP)
        R = np.array(R9).reshape(3, 3)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-14)
        assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)
        np.testing.assert_array_equal(R[:, 2], [0.0, 0.0, 1.0])
        _, v, _, _ = ref(tau, TP)
        vh = np.hypot(v[0], v[1])
        psi, psidot, psiddot = psi_rates(tau, TP)
        if vh < 1e-6:
            np.testing.assert_array_equal(R, np.eye(3))
        else:
            np.testing.assert_allclose(R[:, 0], [v[0] / vh, v[1] / vh, 0.0], atol=1e-14)
            np.testing.assert_allclose(R[:, 1], np.cross([0.0, 0.0, 1.0], R[:, 0]), atol=1e-14)
        # the same formula compiled in another function: equal up to contraction (fastmath) rounding
        np.testing.assert_allclose([W, Wd], [(0, 0, psidot), (0, 0, psiddot)], rtol=1e-14, atol=0)


@pytest.mark.parametrize(("kw", "rate", "accel"), [(SLOW, 1.41, 1.31), (FAST, 2.81, 5.25)])
def test_peak_heading_rates(kw, rate, accel):
    """§14 item 7: fast |psidot| <= 2.81 rad/s, |psiddot| <= 5.25 rad/s^2 (slow 1.41, 1.31),
    peaks next to the lobe tips x = +-3."""
    TP = traj(**kw)
    taus = np.linspace(TP.tau0, TP.tau0 + TP.T, 40001)
    _, V, Acc, J = sample_payload_reference(taus, TP)
    rates = np.array([payload_heading(V[k], Acc[k], J[k])[1:] for k in range(taus.size)])
    assert np.abs(rates[:, 0]).max() == pytest.approx(rate, abs=0.01)
    assert np.abs(rates[:, 1]).max() == pytest.approx(accel, abs=0.01)
    x_peak = ref(taus[np.argmax(np.abs(rates[:, 0]))], TP)[0]
    assert 2.95 < abs(x_peak[0]) <= 3.0  # just before/after the tip (|x| = 3 at the tip itself)


# ---- quadrotor heading commands (§11.4) -----------------------------------------------------------

VIEWPOINTS = np.array([[-6.0, 0.0], [0.0, 2.0], [0.0, -2.0], [6.0, 0.0]])


def test_heading_before_switch_follows_payload_heading(rng):
    HP = make_heading_params(HeadingConfig(), 4)
    for psi in rng.uniform(-math.pi, math.pi, 8):
        for i in range(4):
            x = tuple(rng.normal(size=3))
            b = heading_command(41.999, 42.0, psi, x, i, HP, (0.0, 1.0, 0.0))
            assert b == (math.cos(psi), math.sin(psi), 0.0)


def test_heading_after_switch_points_to_viewpoint(rng):
    HP = make_heading_params(HeadingConfig(), 4)
    np.testing.assert_array_equal(HP.viewpoints, VIEWPOINTS)
    for _ in range(10):
        for i in range(4):
            x = (rng.uniform(-4, 4), rng.uniform(-5, 5), rng.uniform(-2.5, -1.0))
            d = VIEWPOINTS[i] - x[:2]
            if np.linalg.norm(d) < 0.2:
                continue
            for tau in (42.0, 77.0):  # the switch is at tau0 itself
                b = np.array(heading_command(tau, 42.0, 1.0, x, i, HP, (0.0, 1.0, 0.0)))
                assert b[2] == 0.0 and np.linalg.norm(b) == pytest.approx(1.0, abs=1e-15)
                np.testing.assert_allclose(b[:2], d / np.linalg.norm(d), atol=1e-15)
    # Q2 at (1, 1): its viewpoint (0, 2) lies at 135 deg
    b = heading_command(50.0, 42.0, 0.0, (1.0, 1.0, -1.8), 1, HP, (1.0, 0.0, 0.0))
    np.testing.assert_allclose(b, [-math.sqrt(0.5), math.sqrt(0.5), 0.0], atol=1e-15)


def test_heading_hold_when_too_close():
    HP = make_heading_params(HeadingConfig(min_distance=0.1), 4)
    prev = (0.6, 0.8, 0.0)
    # 0.05 m horizontally from V_2 = (0, 2), 0.8 m lower: only the horizontal distance counts
    assert heading_command(50.0, 42.0, 0.0, (0.03, 2.04, -0.2), 1, HP, prev) == prev
    b = heading_command(50.0, 42.0, 0.0, (0.0, 2.11, -0.2), 1, HP, prev)
    np.testing.assert_allclose(b, [0.0, -1.0, 0.0], atol=1e-15)


def test_heading_params():
    HP = make_heading_params(HeadingConfig(viewpoint_from="desired", viewpoints=VIEWPOINTS[:3].tolist()), 3)
    assert HP.viewpoint_from == VIEWPOINT_FROM_DESIRED and HP.viewpoints.shape == (3, 2)
    assert make_heading_params(HeadingConfig(), 4).viewpoint_from == 0


BAD_HEADING = [
    ({"viewpoints": [[-6, 0], [0, 2], [0, -2]]}, "heading.viewpoints", "n = 4 points [x, y] (m)"),
    ({"viewpoints": [[-6, 0, 0], [0, 2, 0], [0, -2, 0], [6, 0, 0]]}, "heading.viewpoints", "n = 4 points"),
    ({"viewpoints": [[-6, 0], [0, 2], [0, math.nan], [6, 0]]}, "heading.viewpoints", "finite"),
    ({"viewpoints": "left"}, "heading.viewpoints", "n = 4 points"),
    ({"viewpoint_from": "both"}, "heading.viewpoint_from", "actual, desired"),
    ({"min_distance": 0.0}, "heading.min_distance", "> 0"),
    ({"min_distance": -0.1}, "heading.min_distance", "> 0"),
]  # fmt: skip


@pytest.mark.parametrize(("change", "field", "allowed"), BAD_HEADING)
def test_bad_heading_parameters(change, field, allowed):
    with pytest.raises(ParameterError) as err:
        make_heading_params(HeadingConfig(**change), 4)
    msg = str(err.value)
    assert msg.startswith(field + " = ") and allowed in msg and "\n" not in msg, msg


# ---- disturbances (59), §11.5 ---------------------------------------------------------------------

# Independent transcription of the §11.5 table: (constant, amplitude, function, frequency) per component.
TABLE = {
    "x0": [(0.2400, +0.0240, np.sin, 2.0), (0.7200, +0.0720, np.cos, 1.0), (0.6000, -0.0480, np.sin, 3.0)],
    "R0": [(0.4800, -0.0672, np.sin, 1.0), (0.0120, +0.0024, np.cos, 2.0), (0.3600, -0.0960, np.sin, 1.5)],
    "xi": [(0.0600, +0.0096, np.sin, 4.0), (0.0240, -0.0192, np.cos, 2.0), (0.0360, +0.0120, np.sin, 1.0)],
    "Ri": [(0.0048, -0.0012, np.cos, 3.0), (0.0072, -0.0024, np.sin, 2.0), (0.0360, -0.0120, np.sin, 2.0)],
}  # fmt: skip


def expected_disturbance(tau, n, start=5.0, scale=1.0, signs=None) -> np.ndarray:
    signs = np.ones((4, 3)) if signs is None else signs
    out = np.zeros((n + 1, 6))
    if tau < start:
        return out
    tp = tau - start
    vals = [
        [scale * (s * c + amp * f(w * tp)) for (c, amp, f, w), s in zip(TABLE[key], signs[r], strict=True)]
        for r, key in enumerate(TABLE)
    ]
    out[0] = vals[0] + vals[1]
    out[1:] = vals[2] + vals[3]
    return out


def test_disturbance_zero_before_start():
    DP = make_disturbance_params()
    for tau in (0.0, 2.0, np.nextafter(5.0, 0.0)):
        out = np.full((5, 6), np.nan)
        disturbance(tau, DP, 4, out)
        np.testing.assert_array_equal(out, 0.0)


def test_disturbance_at_start_is_the_constants():
    """At tau = 5 s, tau' = 0: sin terms vanish, cos terms add their amplitude."""
    D = disturbance_np(5.0, make_disturbance_params(), 4)
    np.testing.assert_allclose(
        D[0], [0.24, 0.72 + 0.072, 0.60, 0.48, 0.012 + 0.0024, 0.36], rtol=0, atol=1e-15
    )
    for i in range(1, 5):
        np.testing.assert_allclose(D[i], [0.06, 0.024 - 0.0192, 0.036, 0.0048 - 0.0012, 0.0072, 0.036],
                                   rtol=0, atol=1e-15)  # fmt: skip
    assert D[1, 3:].argmax() == 2  # the quadrotor yaw disturbance is the largest moment (§11.5)


def test_disturbance_matches_table(rng):
    DP = make_disturbance_params()
    for tau in rng.uniform(5.0, 200.0, 20):
        np.testing.assert_allclose(
            disturbance_np(tau, DP, 4), expected_disturbance(tau, 4), rtol=0, atol=1e-15
        )
    np.testing.assert_allclose(disturbance_np(9.0, DP, 3), expected_disturbance(9.0, 3), rtol=0, atol=1e-15)


def test_disturbance_signs_scale_start_enabled(rng):
    signs = {"sign_payload_force": [-1, 1, -1], "sign_payload_moment": [1, -1, 1],
             "sign_quad_force": [-1.0, -1.0, 1.0], "sign_quad_moment": [1, 1, -1]}  # fmt: skip
    S = np.array(list(signs.values()), dtype=float)
    DP_plus = make_disturbance_params()
    DP = make_disturbance_params(DisturbanceConfig(scale=2.5, start=3.0, **signs))
    np.testing.assert_array_equal(DP.signs, S)
    for tau in rng.uniform(3.0, 50.0, 10):
        np.testing.assert_allclose(disturbance_np(tau, DP, 4), expected_disturbance(tau, 4, 3.0, 2.5, S),
                                   rtol=0, atol=1e-15)  # fmt: skip
    # flipping every sign changes only the constants: D(+) - D(-) = 2 C, D(+) + D(-) = 2 periodic part
    DP_minus = make_disturbance_params(DisturbanceConfig(**{k: [-1, -1, -1] for k in signs}))
    tau = 12.3
    d_p, d_m = disturbance_np(tau, DP_plus, 4), disturbance_np(tau, DP_minus, 4)
    np.testing.assert_allclose(0.5 * (d_p - d_m), _constants(), rtol=0, atol=1e-15)
    np.testing.assert_allclose(
        0.5 * (d_p + d_m), expected_disturbance(tau, 4) - _constants(), rtol=0, atol=1e-15
    )
    assert np.all(disturbance_np(40.0, make_disturbance_params(DisturbanceConfig(enabled=False)), 4) == 0)
    assert np.all(disturbance_np(40.0, make_disturbance_params(DisturbanceConfig(scale=0.0)), 4) == 0)


def _constants() -> np.ndarray:
    c = [[row[0] for row in TABLE[key]] for key in TABLE]
    out = np.zeros((5, 6))
    out[0] = c[0] + c[1]
    out[1:] = c[2] + c[3]
    return out


BAD_DISTURBANCE = [
    ({"sign_quad_moment": [1, 0, 1]}, "disturbance.sign_quad_moment", "-1 or +1"),
    ({"sign_payload_force": [1, 1]}, "disturbance.sign_payload_force", "3 signs"),
    ({"sign_quad_force": "+"}, "disturbance.sign_quad_force", "-1 or +1"),
    ({"sign_payload_moment": [1, 1, 0.5]}, "disturbance.sign_payload_moment", "-1 or +1"),
    ({"scale": -1.0}, "disturbance.scale", ">= 0"),
    ({"scale": math.inf}, "disturbance.scale", "finite"),
    ({"start": math.nan}, "disturbance.start", "finite"),
    ({"start": -5.0}, "disturbance.start", ">= 0"),
    ({"enabled": "yes"}, "disturbance.enabled", "true or false"),
]  # fmt: skip


@pytest.mark.parametrize(("change", "field", "allowed"), BAD_DISTURBANCE)
def test_bad_disturbance_parameters(change, field, allowed):
    with pytest.raises(ParameterError) as err:
        make_disturbance_params(DisturbanceConfig(**change))
    msg = str(err.value)
    assert msg.startswith(field + " = ") and allowed in msg and "\n" not in msg, msg


BAD_TRAJ = [
    ({"period": 0.0}, "traj.period", "> 0"),
    ({"period": -10.0}, "traj.period", "> 0"),
    ({"amplitude_x": math.nan}, "traj.amplitude_x", "finite"),
    ({"amplitude_y": 0.0}, "traj.amplitude_y", "> 0"),
    ({"altitude": -1.0}, "traj.altitude", "> 0"),
    ({"prep": "cubic"}, "traj.prep", "smooth, literal"),
    ({"ascent_time": 0.0}, "traj.ascent_time", "> 0"),
    ({"hover_time": "long"}, "traj.hover_time", "number"),
    ({"accel_time": math.inf}, "traj.accel_time", "finite"),
    ({"blend_time": 0.0}, "traj.blend_time", "> 0"),
    ({"blend_time": 13.0}, "traj.blend_time", "<= traj.accel_time"),
]  # fmt: skip


@pytest.mark.parametrize(("change", "field", "allowed"), BAD_TRAJ)
def test_bad_trajectory_parameters(change, field, allowed):
    with pytest.raises(ParameterError) as err:
        make_traj_params(TrajectoryConfig(**change))
    msg = str(err.value)
    assert msg.startswith(field + " = ") and allowed in msg and "\n" not in msg, msg
