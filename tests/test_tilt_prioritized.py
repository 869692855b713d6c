"""The tilt-prioritized attitude law (cable_yaw/control/tilt_prioritized.py) against a plain
numpy transcription of Brescianini & D'Andrea (IEEE TCST 2020) in quaternion algebra, written
separately from the kernel: q_e = q^-1 (x) q_d, q_e = q_red (x) q_yaw, the moment with
separate tilt and yaw gains, the feed-forward and the gyroscopic terms."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from cable_yaw import compose, simulate
from cable_yaw.control.tilt_prioritized import quat_from_rot, tilt_prioritized_moment
from cable_yaw.sim.runner import prepare

GAINS = (1000.0, 200.0, 69.44, 69.44)  # p_xy, d_xy, p_z, d_z (conf/controller/tilt_prioritized.yaml)


def qmul(a, b):
    """Hamilton product of (w, x, y, z) quaternions."""
    aw, av, bw, bv = a[0], a[1:], b[0], b[1:]
    return np.concatenate([[aw * bw - av @ bv], aw * bv + bw * av + np.cross(av, bv)])


def qconj(a):
    return np.concatenate([[a[0]], -a[1:]])


def quat(R):
    x, y, z, w = Rotation.from_matrix(R).as_quat()  # scipy: scalar last
    return np.array([w, x, y, z])


def split(qe):
    """q_e = q_red (x) q_yaw (the paper's decomposition)."""
    w, x, y, z = qe
    s = np.hypot(w, z)
    q_red = np.array([w * w + z * z, w * x - y * z, w * y + x * z, 0.0]) / s
    q_yaw = np.array([w, 0.0, 0.0, z]) / s
    return q_red, q_yaw


def law(R, W, J, Rd, Wd, Wd_dot, gains, drop=None):
    """The moment M = J alpha + W x J W with alpha of the paper's law; ``drop`` removes one term
    (or turns one factor off) to show that the kernel's agreement pins every one of them."""
    p_xy, d_xy, p_z, d_z = gains
    qe = qmul(qconj(quat(R)), quat(Rd))  # q^-1 (x) q_d; body frame
    q_red, q_yaw = split(qe)
    Wr = R.T @ Rd @ Wd  # desired rate in the body frame
    terms = {
        "tilt": 2.0 * p_xy * np.array([q_red[1], q_red[2], 0.0]),
        "yaw": 2.0 * p_z * np.sign(qe[0]) * np.array([0.0, 0.0, q_yaw[3]]),
        "damp_xy": d_xy * np.array([1.0, 1.0, 0.0]) * (Wr - W),
        "damp_z": d_z * np.array([0.0, 0.0, 1.0]) * (Wr - W),
        "ff_acc": R.T @ Rd @ Wd_dot,
        "ff_transport": -np.cross(W, Wr),
    }
    alpha = sum(v for k, v in terms.items() if k != drop)
    M = (alpha if drop == "inertia" else J @ alpha) + (0.0 if drop == "gyro" else np.cross(W, J @ W))
    return M


def _t9(m):
    return tuple(float(v) for v in np.asarray(m).ravel())


def _t3(v):
    return tuple(float(x) for x in v)


@pytest.fixture(scope="module")
def C():
    return prepare(compose(["controller=tilt_prioritized"])).C


def _random_state(rng):
    R = Rotation.random(random_state=rng).as_matrix()
    Rd = Rotation.random(random_state=rng).as_matrix()
    A = rng.normal(size=(3, 3))
    J = 0.003 * np.eye(3) + 1e-4 * (A @ A.T)  # a full, symmetric positive-definite inertia
    W, Wd, Wd_dot = rng.normal(size=3) * 2, rng.normal(size=3) * 2, rng.normal(size=3) * 5
    return R, W, J, Rd, Wd, Wd_dot


def test_gains_reach_the_kernel(C):
    assert C.own[:4] == GAINS and C.own[4:] == (0.0,) * 4


def test_the_decomposition_recombines_and_the_reduced_part_is_a_pure_tilt():
    rng = np.random.default_rng(3)
    for _ in range(50):
        qe = quat(Rotation.random(random_state=rng).as_matrix())
        q_red, q_yaw = split(qe)
        np.testing.assert_allclose(qmul(q_red, q_yaw), qe, atol=1e-14)
        assert q_red[3] == 0.0 and q_yaw[1] == q_yaw[2] == 0.0
        # q_red turns b3 onto the desired b3 (the tilt is fully in q_red)
        Rred = Rotation.from_quat([*q_red[1:], q_red[0]]).as_matrix()
        Re = Rotation.from_quat([*qe[1:], qe[0]]).as_matrix()
        np.testing.assert_allclose(Rred[:, 2], Re[:, 2], atol=1e-12)


def test_quaternion_extraction_matches_scipy_up_to_sign():
    rng = np.random.default_rng(4)
    for _ in range(200):
        E = Rotation.random(random_state=rng).as_matrix()
        got = np.array(quat_from_rot(_t9(E)))
        want = quat(E)
        want = want if np.dot(got, want) >= 0 else -want
        np.testing.assert_allclose(got, want, atol=1e-12)


def test_moment_matches_the_papers_law_on_random_states(C):
    rng = np.random.default_rng(5)
    for _ in range(200):
        R, W, J, Rd, Wd, Wd_dot = _random_state(rng)
        M, rate = tilt_prioritized_moment(_t9(R), _t3(W), _t9(J), _t9(Rd), _t3(Wd), _t3(Wd_dot), C)
        np.testing.assert_allclose(M, law(R, W, J, Rd, Wd, Wd_dot, GAINS), rtol=1e-10, atol=1e-12)
        assert rate == (0.0, 0.0, 0.0)


@pytest.mark.parametrize(
    "drop", ["tilt", "yaw", "damp_xy", "damp_z", "ff_acc", "ff_transport", "gyro", "inertia"]
)
def test_every_term_is_pinned(C, drop):
    """Each term (or factor) removed from the transcription gives a moment the kernel does not
    produce: the agreement above would fail if any one term of the kernel changed."""
    rng = np.random.default_rng(6)
    worst = 0.0
    for _ in range(20):
        R, W, J, Rd, Wd, Wd_dot = _random_state(rng)
        M = np.array(tilt_prioritized_moment(_t9(R), _t3(W), _t9(J), _t9(Rd), _t3(Wd), _t3(Wd_dot), C)[0])
        worst = max(worst, np.abs(M - law(R, W, J, Rd, Wd, Wd_dot, GAINS, drop=drop)).max())
    assert worst > 1e-4 * (1.0 + np.abs(M).max())


def test_sign_of_q_e_does_not_matter_and_zero_error_gives_the_feed_forward(C):
    """At R = R_d and Omega = Omega_r only the feed-forward and gyroscopic terms remain."""
    rng = np.random.default_rng(7)
    R, W, J, _, Wd, Wd_dot = _random_state(rng)
    M, _ = tilt_prioritized_moment(_t9(R), _t3(Wd), _t9(J), _t9(R), _t3(Wd), _t3(Wd_dot), C)
    want = J @ (Wd_dot - np.cross(Wd, Wd)) + np.cross(Wd, J @ Wd)
    np.testing.assert_allclose(M, want, rtol=1e-12, atol=1e-12)


def test_near_hover_it_has_the_pd_poles_of_its_gains(C):
    """Linearised: a small tilt theta about body x gives M = -J (p_xy theta) (restoring), a
    small yaw psi gives -J p_z psi."""
    J = np.diag([0.0025, 0.00251, 0.00432])
    for axis, p, k in ((0, GAINS[0], 0), (2, GAINS[2], 2)):
        th = 1e-6
        R = Rotation.from_rotvec(th * np.eye(3)[axis]).as_matrix()
        M, _ = tilt_prioritized_moment(_t9(R), (0.0,) * 3, _t9(J), _t9(np.eye(3)), (0.0,) * 3, (0.0,) * 3, C)
        assert M[k] == pytest.approx(-J[k, k] * p * th, rel=1e-6)


def test_hover_and_a_short_slow_run_are_stable():
    res = simulate(compose(["controller=tilt_prioritized", "traj=slow", "sim.t_end=10"]))
    assert res.status == "completed", res.status_reason
    assert max(res.metrics["quadrotor_tilt_rmse_deg"]) < 5.0
    assert max(res.metrics["payload_position_rmse"]) < 0.05


def test_without_an_integral_the_yaw_disturbance_leaves_its_offset():
    """The paper's law is PD with feed-forward: the constant part of the quadrotor yaw disturbance
    (59), 0.036 N m, leaves a steady heading error Delta / (J_zz p_z) (6.9 deg; DYGC and GC
    integrate it away). Without the disturbances the heading error is small."""
    on = simulate(compose(["controller=tilt_prioritized", "traj=slow", "sim.t_end=10"]))
    off = simulate(compose(["controller=tilt_prioritized", "traj=slow", "sim.t_end=10", "disturbance=none"]))
    P = on.prepared.P
    offset = np.degrees(0.036 / (P.J[0][2, 2] * GAINS[2]))
    for res, lo, hi in ((on, 0.7 * offset, 1.15 * offset), (off, 0.0, 0.35 * offset)):
        t = res.datasets["time"]
        mean = np.degrees(res.datasets["errors/quadrotor_heading"][t > 5.0]).mean(0)
        assert np.all((mean > lo) & (mean < hi)), (mean, offset)
