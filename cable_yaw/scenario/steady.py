"""A steady reference for the linearisation (``cable_yaw.stability``): the payload held at a
point or moving at a constant acceleration along a straight line, with a constant heading.

The acceleration rises from 0 to a (m/s^2, >= 0) along the unit direction e over ``ramp_time``
t_r as the septic smoothstep S7 of §11.3 (C^3, as the figure-eight's preparation), then stays:
a0d = a S7(tau / t_r) e, v0d and x0d its integrals from rest at p (closed form), jerk
a S7'(tau / t_r) / t_r e (inertial, e3 down, SI); t_r = 0 is a step; a = 0 is hover at p.
The heading psi0d is constant (rad) and the yaw switch never comes (tau0 = +inf), so every
quadrotor heads along psi0d throughout (§11.4).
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

    def __init__(self, position, acceleration: float = 0.0, direction=(1.0, 0.0, 0.0), yaw: float = 0.0,
                 ramp_time: float = 0.0):  # fmt: skip
        self.position = np.asarray(position, dtype=float)
        self.ramp_time = float(ramp_time)
        e = np.asarray(direction, dtype=float)
        self.direction = e / np.linalg.norm(e)
        self.acceleration = float(acceleration)
        self.yaw = float(yaw)

    def start_position(self) -> np.ndarray:
        return np.array([self.position[0], self.position[1], 0.0])

    def reference(self, tau: np.ndarray) -> Arrays:
        tau = np.asarray(tau, dtype=float)
        tr = self.ramp_time
        if tr > 0.0:
            u = np.clip(tau / tr, 0.0, 1.0)
            acc = 35 * u**4 - 84 * u**5 + 70 * u**6 - 20 * u**7  # S7
            jerk = (140 * u**3 - 420 * u**4 + 420 * u**5 - 140 * u**6) / tr
            i1 = 7 * u**5 - 14 * u**6 + 10 * u**7 - 2.5 * u**8  # int_0^u S7
            i2 = 7 * u**6 / 6 - 2 * u**7 + 1.25 * u**8 - 2.5 * u**9 / 9  # its integral
            after = np.maximum(tau - tr, 0.0)
            vel = tr * i1 + after
            pos = tr * tr * i2 + tr * i1 * after + 0.5 * after**2
        else:
            acc, jerk, vel, pos = np.ones_like(tau), np.zeros_like(tau), tau, 0.5 * tau**2
        a = self.acceleration * self.direction
        return self.position + pos[:, None] * a, vel[:, None] * a, acc[:, None] * a, jerk[:, None] * a

    def heading(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        K = len(tau)
        return np.full(K, self.yaw), np.zeros(K), np.zeros(K)
