"""The control laws in isolation: error maps and their signs, DYGC decoupling, load distribution."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from cable_yaw.config import RunConfig
from cable_yaw.control.cooperative import _distributed, attitude_errors, desired_attitude
from cable_yaw.control.dygc import dygc_moment
from cable_yaw.control.gc import gc_moment
from cable_yaw.geometry import cross, exp_so3
from cable_yaw.sim.runner import prepare

I9 = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
ZERO = (0.0, 0.0, 0.0)


@pytest.fixture(scope="module")
def prepared():
    return prepare(RunConfig())


def t9(R):
    return tuple(np.asarray(R, dtype=float).ravel())


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_attitude_error_is_zero_at_target_and_signed_for_small_rotations(axis):
    """e_R (27)/(62) = +theta for R = R_d exp(theta e_axis): 'actual minus desired' in the body."""
    Rd = t9(Rotation.from_rotvec([0.3, -0.2, 1.0]).as_matrix())
    eR, eW, _ = attitude_errors(Rd, Rd, ZERO, ZERO)
    assert np.allclose(eR, 0, atol=1e-15) and np.allclose(eW, 0, atol=1e-15)
    th = np.zeros(3)
    th[axis] = 1e-3
    R = np.asarray(Rd).reshape(3, 3) @ np.asarray(exp_so3(tuple(th))).reshape(3, 3)
    eR, _, _ = attitude_errors(t9(R), Rd, ZERO, ZERO)
    np.testing.assert_allclose(eR, th, atol=1e-9)


@pytest.mark.parametrize("axis", [0, 1])
def test_thrust_direction_error_sign(axis):
    """e_b = b3d x b3 (48): tilting b3 by +theta about body axis k gives e_b = +theta b_k."""
    th = np.zeros(3)
    th[axis] = 1e-3
    R = np.asarray(exp_so3(tuple(th))).reshape(3, 3)
    eb = np.cross([0.0, 0.0, 1.0], R[:, 2])
    np.testing.assert_allclose(eb, th, atol=1e-9)


def test_yaw_error_sign_and_dygc_yaw_moment(prepared):
    """e_y = -b2 . b1c (53): with b1c = cos psi b1 + sin psi b2 the error is -sin psi, so a
    desired heading ahead (psi > 0) gives a positive restoring yaw moment M3 = +k_y sin psi."""
    C = prepared.C
    J = t9(np.diag([0.0025, 0.00251, 0.00432]))
    psi = 0.1
    b1c = (np.cos(psi), np.sin(psi), 0.0)
    Rd = t9(Rotation.from_rotvec([0, 0, psi]).as_matrix())
    M, rate = dygc_moment(I9, ZERO, J, (0.0, 0.0, 1.0), ZERO, ZERO, b1c, Rd, ZERO, ZERO, ZERO, C)
    assert np.isclose(M[2], C.ky * np.sin(psi), rtol=1e-12)
    assert np.isclose(rate[2], -C.cIy * np.sin(psi), rtol=1e-12)


def test_cable_direction_error_sign():
    """e_q = q_d x q (38) is the rotation taking q_d to q (for small angles): 'actual minus desired'."""
    qd = np.array([0.0, 0.0, 1.0])
    w = np.array([1e-3, 0.0, 0.0])
    q = qd + np.cross(w, qd)
    np.testing.assert_allclose(cross(tuple(qd), tuple(q)), w, atol=1e-12)


def _tilt_moment(controller, psi, delta, C):
    """Roll/pitch moment (inertial, M1 b1 + M2 b2) for a tilt error delta about the desired body x
    and then a heading error psi about the actual thrust axis (so b3 does not depend on psi);
    desired attitude tilted, all rates zero."""
    J = t9(np.diag([0.0025, 0.00251, 0.00432]))
    Rd = Rotation.from_rotvec([0.2, -0.1, 0.3]).as_matrix()
    R = Rd @ Rotation.from_rotvec([delta, 0, 0]).as_matrix() @ Rotation.from_rotvec([0, 0, psi]).as_matrix()
    if controller == "dygc":
        M, _ = dygc_moment(
            t9(R), ZERO, J, tuple(Rd[:, 2]), ZERO, ZERO, tuple(Rd[:, 0]), t9(Rd), ZERO, ZERO, ZERO, C
        )
    else:
        M, _ = gc_moment(t9(R), ZERO, J, t9(Rd), ZERO, ZERO, ZERO, C)
    return M[0] * R[:, 0] + M[1] * R[:, 1], M


def test_dygc_decouples_heading_from_thrust_direction(prepared):
    """With b3 = b3d and a 90 deg heading error DYGC's M1 = M2 = 0 (and so are GC's: its e_R is
    then a pure yaw error). The coupling shows with a tilt error: DYGC's roll/pitch moment
    (inertial) is the same whatever the heading error, GC's is rotated and shrunk by it."""
    C = prepared.C
    _, M = _tilt_moment("dygc", np.pi / 2, 0.0, C)
    assert abs(M[0]) < 1e-12 and abs(M[1]) < 1e-12 and abs(M[2]) > 0.1
    ref_dygc, _ = _tilt_moment("dygc", 0.0, 0.05, C)
    ref_gc, _ = _tilt_moment("gc", 0.0, 0.05, C)
    np.testing.assert_allclose(ref_dygc, ref_gc, rtol=1e-3)  # identical without heading error
    for psi in (np.pi / 4, np.pi / 2, 0.9 * np.pi):
        m_dygc, _ = _tilt_moment("dygc", psi, 0.05, C)
        m_gc, _ = _tilt_moment("gc", psi, 0.05, C)
        np.testing.assert_allclose(m_dygc, ref_dygc, rtol=1e-9, atol=1e-12)
        assert np.linalg.norm(m_gc - ref_gc) > 0.2 * np.linalg.norm(ref_gc), psi


def test_load_distribution_reproduces_force_and_moment(prepared, rng):
    """(29)-(32): the distributed cable forces sum to F_d and their moments to M_d exactly."""
    P, C = prepared.P, prepared.C
    rho = np.asarray(P.rho)
    for _ in range(10):
        R0 = Rotation.random(random_state=int(rng.integers(1 << 30))).as_matrix()
        Fd, Md = rng.normal(size=3) * 10, rng.normal(size=3)
        rhs6 = tuple(np.r_[R0.T @ Fd, Md])
        mu = np.array([_distributed(C.Pdag, rhs6, i, t9(R0)) for i in range(P.n)])
        np.testing.assert_allclose(mu.sum(axis=0), Fd, atol=1e-12)
        np.testing.assert_allclose(np.cross(rho, mu @ R0).sum(axis=0), Md, atol=1e-12)


def test_load_distribution_at_hover_is_equal_and_vertical(prepared):
    P, C = prepared.P, prepared.C
    Fd = (0.0, 0.0, -P.m0 * P.g)  # upward, e3 down
    mu = np.array([_distributed(C.Pdag, (*Fd, 0.0, 0.0, 0.0), i, I9) for i in range(P.n)])
    np.testing.assert_allclose(mu, np.tile(np.array(Fd) / P.n, (P.n, 1)), atol=1e-13)


def test_desired_attitude_of_hover_force():
    u = (0.0, 0.0, -10.47)
    b3d, b1c, Rd = desired_attitude(u, (1.0, 0.0, 0.0))
    np.testing.assert_allclose(b3d, (0, 0, 1), atol=1e-15)  # b3d = e3 at hover (thrust along -b3 = up)
    np.testing.assert_allclose(np.asarray(Rd).reshape(3, 3), np.eye(3), atol=1e-15)
    b3d, b1c, Rd = desired_attitude((1.0, 2.0, -10.0), (0.0, 1.0, 0.0))
    R = np.asarray(Rd).reshape(3, 3)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-14)
    assert np.isclose(np.linalg.det(R), 1.0) and abs(np.dot(b1c, b3d)) < 1e-15
