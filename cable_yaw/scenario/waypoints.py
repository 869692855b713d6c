"""A waypoint path (``traj=waypoints``): a septic spline through points at given times, at rest at
both ends, behind the generic preparatory phase (:class:`~cable_yaw.scenario.reference.PreparedPath`).

Degree 7 with zero velocity, acceleration and jerk at the first and the last point: C^6 inside,
and C^3 where it meets the hover before it and the hold after it, so the jerk that the payload
attitude feed-forward (58) uses is continuous everywhere. Inertial frame, e3 down, SI units.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from cable_yaw.config import TrajectoryBaseConfig
from cable_yaw.params import _fail
from cable_yaw.scenario.reference import Arrays, PreparedPath, prep_times, yaw_choice

# the registry entry (cable_yaw.registry.declared_trajectories reads it): traj.kind and schema
TRAJECTORY = {
    "kind": "waypoints",
    "schema": "WaypointsConfig",
    "doc": "a septic spline through points at given times",
}


@dataclass
class WaypointsConfig(TrajectoryBaseConfig):
    """A path through points at given times (``traj=waypoints``): the interpolating septic spline
    at rest (zero velocity, acceleration, jerk) at both ends, so the reference is C^3 (the jerk
    the attitude feed-forward (58) needs is continuous); held at the last point after the last
    time. Generic preparation before it: ascent to the first point, hover."""

    builder: ClassVar[str] = "cable_yaw.scenario.waypoints:WaypointPath.from_config"
    kind: str = "waypoints"
    name: str = "waypoints"
    # inertial [x, y, z] m, e3 down (z = -altitude < 0); at least 2, one per time
    points: Any = field(
        default_factory=lambda: [
            [0.0, 0.0, -1.0],
            [2.0, 1.0, -1.5],
            [0.0, 2.0, -1.0],
            [-2.0, 1.0, -1.5],
            [0.0, 0.0, -1.0],
        ]
    )
    times: Any = field(default_factory=lambda: [0.0, 6.0, 12.0, 18.0, 24.0])  # t, s, strictly increasing
    ascent_time: float = 5.0  # s
    hover_time: float = 5.0  # s (t = times[0] at its end: the yaw switch)
    yaw_mode: str = "fixed"  # payload yaw R0d: "fixed" (R_z(yaw)) | "velocity" (heading (58))
    yaw: float = 0.0  # rad, for yaw_mode = fixed


DEGREE = 7
_AT_REST = [(1, np.zeros(3)), (2, np.zeros(3)), (3, np.zeros(3))]  # v, a, jerk = 0


def _points(cfg: WaypointsConfig) -> tuple[np.ndarray, np.ndarray]:
    allowed_p = "must be a list of at least 2 finite points [x, y, z] (m, inertial, z < 0: above the ground)"
    try:
        P = np.array(cfg.points, dtype=float)
    except (TypeError, ValueError):
        _fail("traj.points", cfg.points, allowed_p)
    if P.ndim != 2 or P.shape[0] < 2 or P.shape[1] != 3 or not np.all(np.isfinite(P)) or np.any(P[:, 2] >= 0):
        _fail("traj.points", cfg.points, allowed_p)
    allowed_t = f"must be {P.shape[0]} finite, strictly increasing times (s), one per point"
    try:
        t = np.array(cfg.times, dtype=float)
    except (TypeError, ValueError):
        _fail("traj.times", cfg.times, allowed_t)
    if t.shape != (P.shape[0],) or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        _fail("traj.times", cfg.times, allowed_t)
    return P, t


class WaypointPath(PreparedPath):
    """The septic spline through ``points`` (N, 3) at ``times`` (N,), t = tau - tau0 in the
    config's time axis (tau0 = end of the hover - times[0])."""

    def __init__(
        self, points: np.ndarray, times: np.ndarray, ascent: float, hover: float, yaw_mode: str, yaw: float
    ):
        super().__init__(ascent, hover, float(times[0]), yaw_mode, yaw)
        self.points, self.times = points, times
        from scipy.interpolate import make_interp_spline  # here: scipy.interpolate costs 0.4 s to import

        self.spline = make_interp_spline(times, points, k=DEGREE, bc_type=(_AT_REST, _AT_REST))

    @classmethod
    def from_config(cls, cfg: WaypointsConfig) -> WaypointPath:
        P, t = _points(cfg)
        return cls(P, t, *prep_times("traj", cfg), *yaw_choice("traj", cfg))

    def first_point(self) -> np.ndarray:
        return self.points[0].copy()

    def path(self, t: np.ndarray) -> Arrays:
        tc = np.clip(t, self.times[0], self.times[-1])
        held = (t > self.times[-1])[:, None]  # after the last time: at rest at the last point
        x = self.spline(tc)
        v, a, j = (np.where(held, 0.0, self.spline(tc, nu)) for nu in (1, 2, 3))
        return x, v, a, j
