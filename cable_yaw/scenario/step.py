"""Hover and step (``traj=step``): the hover point moves by a smoothed step at t = 0, behind the
generic preparatory phase (:class:`~cable_yaw.scenario.reference.PreparedPath`).

x0d(t) = p + size S7(t / rise_time) e for t in [0, rise_time], p + size e after it, with the septic
smoothstep S7 of §11.3 (C^3: velocity, acceleration and jerk zero at both ends). e is the unit
direction; inertial frame, e3 down, SI units. For gain work: a clean transient from rest to rest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from cable_yaw.config import TrajectoryBaseConfig
from cable_yaw.params import _fail, _positive
from cable_yaw.scenario.reference import Arrays, PreparedPath, prep_times, yaw_choice
from cable_yaw.scenario.trajectory import _poly48

# the registry entry (cable_yaw.registry.declared_trajectories reads it): traj.kind and schema
TRAJECTORY = {"kind": "step", "schema": "StepConfig", "doc": "hover, then a smoothed step of the position"}


@dataclass
class StepConfig(TrajectoryBaseConfig):
    """Hover, then a smoothed step of the payload position (``traj=step``; for gain work): at
    t = 0 the hover point moves by ``size`` along ``direction`` with the septic smoothstep S7
    over ``rise_time`` (C^3). Generic preparation before it: ascent, hover."""

    builder: ClassVar[str] = "cable_yaw.scenario.step:HoverStep.from_config"
    kind: str = "step"
    name: str = "step"
    position: Any = field(default_factory=lambda: [0.0, 0.0, -1.0])  # hover point, inertial m, z < 0
    direction: Any = field(default_factory=lambda: [1.0, 0.0, 0.0])  # inertial, normalised
    size: float = 0.5  # m (may be negative)
    rise_time: float = 2.0  # s
    ascent_time: float = 5.0  # s
    hover_time: float = 10.0  # s (t = 0, the step and the yaw switch, at its end)
    yaw_mode: str = "fixed"  # payload yaw R0d: "fixed" (R_z(yaw)) | "velocity" (heading (58))
    yaw: float = 0.0  # rad, for yaw_mode = fixed


def _vector(field: str, value, allowed: str) -> np.ndarray:
    try:
        v = np.array(value, dtype=float)
    except (TypeError, ValueError):
        _fail(field, value, allowed)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        _fail(field, value, allowed)
    return v


class HoverStep(PreparedPath):
    """Step of ``size`` (m) along the unit ``direction`` from the hover point ``position`` (3,)."""

    def __init__(self, position, direction, size, rise_time, ascent, hover, yaw_mode, yaw):
        super().__init__(ascent, hover, 0.0, yaw_mode, yaw)
        self.position, self.direction, self.size, self.rise_time = position, direction, size, rise_time

    @classmethod
    def from_config(cls, cfg: StepConfig) -> HoverStep:
        p = _vector("traj.position", cfg.position, "must be a finite point [x, y, z] (m, inertial, z < 0)")
        if p[2] >= 0:
            _fail("traj.position", cfg.position, "must be above the ground: z < 0 (m, e3 down)")
        e = _vector("traj.direction", cfg.direction, "must be a finite nonzero vector [x, y, z]")
        norm = float(np.linalg.norm(e))
        if norm < 1e-9:
            _fail("traj.direction", cfg.direction, "must be a finite nonzero vector [x, y, z]")
        try:
            size = float(cfg.size)
        except (TypeError, ValueError):
            size = math.nan
        if not math.isfinite(size):
            _fail("traj.size", cfg.size, "must be a finite length (m)")
        if p[2] + size * e[2] / norm >= 0:
            _fail("traj.size", cfg.size, "the step must end above the ground (z < 0, m)")
        rise = _positive("traj.rise_time", cfg.rise_time, "s")
        return cls(p, e / norm, size, rise, *prep_times("traj", cfg), *yaw_choice("traj", cfg))

    def first_point(self) -> np.ndarray:
        return self.position.copy()

    def path(self, t: np.ndarray) -> Arrays:
        T = self.rise_time
        s = _poly48.py_func(35.0, -84.0, 70.0, -20.0, 0.0, np.clip(t / T, 0.0, 1.0))  # S7
        d = self.size * self.direction
        x = self.position + s[0][:, None] * d
        v, a, j = (s[k][:, None] * d / T**k for k in (1, 2, 3))
        return x, v, a, j
