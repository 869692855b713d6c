"""Heading (yaw) commands b1d,i of the quadrotors (``docs/MODEL.md`` §11.4): their parameters.
The law itself is :func:`cable_yaw.control.heading.heading_command` (the controller's yaw input).

Until the yaw switch tau0 (start of lap 2) every quadrotor heads along the payload heading psi0d
(58); from tau0 on, quadrotor i heads horizontally from its position towards its viewpoint V_i
(the viewpoints are at the quadrotors' own altitude, so only x, y matter). The switch is a step.
Frames: inertial, e3 down, b1d = (cos psi, sin psi, 0).

``heading.mode=fixed`` (the conventional practice the paper's introduction describes): every
quadrotor holds one yaw throughout, ``heading.fixed_yaw_deg`` or, when that is unset, the
payload's heading command at the first update.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from cable_yaw.config import HeadingConfig, default_viewpoints
from cable_yaw.registry import HEADING_MODES, VIEWPOINT_FROM
from cable_yaw.validate import choice, fail, positive

_choice, _fail, _positive = choice, fail, positive
VIEWPOINT_FROM_ACTUAL = VIEWPOINT_FROM.id("actual")  # x_i is the actual quadrotor position (Q20)
VIEWPOINT_FROM_DESIRED = VIEWPOINT_FROM.id("desired")  # x_i is the desired quadrotor position
HEADING_VIEWPOINT = HEADING_MODES.id("viewpoint")
HEADING_FIXED = HEADING_MODES.id("fixed")


class HeadingParams(NamedTuple):
    """``viewpoints`` (n, 2) inertial x, y of V_i (m); ``viewpoint_from``
    (:data:`VIEWPOINT_FROM_ACTUAL` | :data:`VIEWPOINT_FROM_DESIRED`: which quadrotor position the
    caller passes); ``min_distance`` (m): closer than this to V_i the previous b1d is held;
    ``mode`` (:data:`HEADING_VIEWPOINT` | :data:`HEADING_FIXED`) and ``fixed_yaw`` (rad, NaN:
    the payload's heading command at the first update)."""

    viewpoints: np.ndarray
    viewpoint_from: int
    min_distance: float
    mode: int
    fixed_yaw: float


def _viewpoints(value: Any, n: int) -> np.ndarray:
    if value is None:  # the default for n (config.default_viewpoints; n = 4: the paper's)
        value = default_viewpoints(n)
    allowed = f"must be n = {n} points [x, y] (m), finite"
    try:
        V = np.array(value, dtype=float)
    except (TypeError, ValueError):
        _fail("heading.viewpoints", value, allowed)
    if V.shape != (n, 2) or not np.all(np.isfinite(V)):
        _fail("heading.viewpoints", value, allowed)
    return np.ascontiguousarray(V)


def make_heading_params(cfg: HeadingConfig | None = None, n: int = 4) -> HeadingParams:
    """Validated :class:`HeadingParams` for ``n`` quadrotors from a :class:`HeadingConfig`."""
    cfg = cfg or HeadingConfig()
    return HeadingParams(
        viewpoints=_viewpoints(cfg.viewpoints, n),
        viewpoint_from=int(_choice("heading.viewpoint_from", cfg.viewpoint_from, VIEWPOINT_FROM)),
        min_distance=_positive("heading.min_distance", cfg.min_distance, "m"),
        mode=choice("heading.mode", cfg.mode, HEADING_MODES),
        fixed_yaw=_fixed_yaw(cfg.fixed_yaw_deg),
    )


def _fixed_yaw(value: Any) -> float:
    if value is None:
        return math.nan
    try:
        v = float(value)
    except (TypeError, ValueError):
        v = math.nan
    if not math.isfinite(v):
        fail("heading.fixed_yaw_deg", value, "must be a finite angle (deg) or null (the payload's heading)")
    return math.radians(v)
