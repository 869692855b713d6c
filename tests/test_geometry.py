"""hat/vee, Rodrigues' exponential, dexp^{-1} corrections and the projection helpers."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from cable_yaw import geometry as g


def test_hat_vee(rng):
    for _ in range(20):
        a, b = rng.normal(size=3), rng.normal(size=3)
        np.testing.assert_allclose(g.hat_np(a) @ b, np.cross(a, b), atol=1e-15)
        np.testing.assert_allclose(g.vee_np(g.hat_np(a)), a, atol=1e-15)
        np.testing.assert_allclose(np.array(g.hat(tuple(a))).reshape(3, 3), g.hat_np(a), atol=0)
        np.testing.assert_allclose(g.vee(g.hat(tuple(a))), a, atol=0)


@pytest.mark.parametrize("angle", [0.0, 1e-9, 1e-5, 9.9e-3, 1.01e-2, 0.3, 2.0, 3.1])
def test_exp_matches_scipy_on_both_sides_of_the_series_switch(rng, angle):
    axis = rng.normal(size=3)
    theta = angle * axis / np.linalg.norm(axis)
    np.testing.assert_allclose(g.exp_so3_np(theta), Rotation.from_rotvec(theta).as_matrix(), atol=2e-16 * 4)


@pytest.mark.parametrize("left", [False, True])
def test_dexpinv_series_has_third_order_residual(rng, left):
    """With theta' = dexpinv(theta, w), d/dt exp(theta) equals the intended group rate up to
    O(|theta|^3) |w| (the truncated series is what a 4th-order Munthe-Kaas method needs)."""
    w = rng.normal(size=3)
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    res = []
    for s in (0.1, 0.05):
        theta = s * axis
        thd = np.array(
            g.dexpinv_left(tuple(theta), tuple(w)) if left else g.dexpinv_right(tuple(theta), tuple(w))
        )
        eps = 1e-6
        dE = (g.exp_so3_np(theta + eps * thd) - g.exp_so3_np(theta - eps * thd)) / (2 * eps)
        E = g.exp_so3_np(theta)
        target = g.hat_np(w) @ E if left else E @ g.hat_np(w)
        res.append(np.abs(dE - target).max())
    assert res[0] / res[1] > 2**3 * 0.8, res  # the residual shrinks at least like |theta|^3
    assert res[0] < 1e-3


def test_orthonormalize_and_inverse(rng):
    R = Rotation.random(random_state=1).as_matrix()
    noisy = R + 1e-6 * rng.normal(size=(3, 3))
    Rn = np.array(g.orthonormalize(tuple(noisy.ravel()))).reshape(3, 3)
    np.testing.assert_allclose(Rn.T @ Rn, np.eye(3), atol=1e-15)
    U, _, Vt = np.linalg.svd(noisy)
    np.testing.assert_allclose(Rn, U @ Vt, atol=1e-14)  # the polar factor, as an SVD gives it
    M = rng.normal(size=(3, 3)) + 3 * np.eye(3)
    np.testing.assert_allclose(
        np.array(g.inv33(tuple(M.ravel()))).reshape(3, 3), np.linalg.inv(M), atol=1e-14
    )
