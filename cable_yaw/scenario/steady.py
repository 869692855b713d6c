"""A steady reference for the linearisation (``cable_yaw.stability``): the payload held at a
point or moving at a constant acceleration along a straight line, with a constant heading.

x0d(tau) = p + (a tau^2 / 2) e, v0d = a tau e, a0d = a e, jerk 0 (inertial, e3 down, SI), with e a
unit direction and a >= 0 (m/s^2); a = 0 is hover at p. The heading psi0d is constant (rad) and the
yaw switch never comes (tau0 = +inf), so every quadrotor heads along psi0d throughout (§11.4).
Not a config trajectory (no conf/traj entry): the stability package builds it.
"""

from __future__ import annotations

import math

import numpy as np

from cable_yaw.scenario.reference import Arrays, Trajectory


class SteadyMotion(Trajectory):
    """Hover at ``position`` (3,) m, or constant ``acceleration`` (m/s^2) along the unit
    ``direction`` (3,) from rest there at tau = 0; heading ``yaw`` (rad)."""

    tau0 = math.inf

    def __init__(self, position, acceleration: float = 0.0, direction=(1.0, 0.0, 0.0), yaw: float = 0.0):
        self.position = np.asarray(position, dtype=float)
        e = np.asarray(direction, dtype=float)
        self.direction = e / np.linalg.norm(e)
        self.acceleration = float(acceleration)
        self.yaw = float(yaw)

    def start_position(self) -> np.ndarray:
        return np.array([self.position[0], self.position[1], 0.0])

    def reference(self, tau: np.ndarray) -> Arrays:
        tau = np.asarray(tau, dtype=float)[:, None]
        a = self.acceleration * self.direction
        return (
            self.position + 0.5 * tau**2 * a,
            tau * a,
            np.broadcast_to(a, tau.shape[:1] + (3,)).copy(),
            np.zeros((len(tau), 3)),
        )

    def heading(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        K = len(tau)
        return np.full(K, self.yaw), np.zeros(K), np.zeros(K)
