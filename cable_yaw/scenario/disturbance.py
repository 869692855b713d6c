"""External disturbances (59) with the recovered signs (``docs/MODEL.md`` §11.5).

Active for tau >= start (5 s), zero before; the periodic terms take tau' = tau - start (rad per s
times s). The constants' leading signs are not recoverable from the paper (Q21, "+" assumed): each
is multiplied by a configurable +-1 per component; the internal signs are those of §11.5. Everything
is multiplied by ``scale``. Frames: forces inertial (N), payload moment in the payload body frame,
quadrotor moments in each quadrotor's body frame (N m). The same Delta_xi, Delta_Ri act on every
quadrotor.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from cable_yaw._jit import jit
from cable_yaw.config import DisturbanceConfig
from cable_yaw.validate import fail as _fail
from cable_yaw.validate import positive as _positive

SIGN_FIELDS = ("sign_payload_force", "sign_payload_moment", "sign_quad_force", "sign_quad_moment")


class DisturbanceParams(NamedTuple):
    """``enabled``; ``start`` (s); ``scale`` (>= 0, multiplies everything); ``signs`` (4, 3) of +-1,
    the leading signs of the constants, rows: payload force, payload moment, quad force, quad moment."""

    enabled: bool
    start: float
    scale: float
    signs: np.ndarray


def _signs(field: str, value: Any) -> np.ndarray:
    allowed = "must be 3 signs [x, y, z], each -1 or +1"
    try:
        s = np.array(value, dtype=float)
    except (TypeError, ValueError):
        _fail(field, value, allowed)
    if s.shape != (3,) or not np.all((s == 1.0) | (s == -1.0)):
        _fail(field, value, allowed)
    return s


def make_disturbance_params(cfg: DisturbanceConfig | None = None) -> DisturbanceParams:
    """Validated :class:`DisturbanceParams` from a :class:`DisturbanceConfig`."""
    cfg = cfg or DisturbanceConfig()
    if not isinstance(cfg.enabled, bool | np.bool_):
        _fail("disturbance.enabled", cfg.enabled, "must be true or false")
    signs = np.stack([_signs(f"disturbance.{f}", getattr(cfg, f)) for f in SIGN_FIELDS])
    return DisturbanceParams(
        enabled=bool(cfg.enabled),
        start=_positive("disturbance.start", cfg.start, "s", allow_zero=True),
        scale=_positive("disturbance.scale", cfg.scale, "dimensionless", allow_zero=True),
        signs=np.ascontiguousarray(signs),
    )


@jit
def disturbance(tau, DP, n, out):
    """Fill ``out`` (n + 1, 6) with the disturbances (59) at simulation time ``tau`` (s).

    Row 0: [Delta_x0 (inertial, N), Delta_R0 (payload body, N m)]; rows 1..n: [Delta_xi (inertial,
    N), Delta_Ri (quadrotor body, N m)], identical for every quadrotor. Zero for tau < start or when
    disabled. With tau' = tau - start and S = DP.signs (§11.5):

    Delta_x0 = [0.2400 S00 + 0.0240 sin 2tau', 0.7200 S01 + 0.0720 cos tau', 0.6000 S02 - 0.0480 sin 3tau']
    Delta_R0 = [0.4800 S10 - 0.0672 sin tau', 0.0120 S11 + 0.0024 cos 2tau', 0.3600 S12 - 0.0960 sin 1.5tau']
    Delta_xi = [0.0600 S20 + 0.0096 sin 4tau', 0.0240 S21 - 0.0192 cos 2tau', 0.0360 S22 + 0.0120 sin tau']
    Delta_Ri = [0.0048 S30 - 0.0012 cos 3tau', 0.0072 S31 - 0.0024 sin 2tau', 0.0360 S32 - 0.0120 sin 2tau']

    all times DP.scale.
    """
    if not DP.enabled or tau < DP.start:
        for r in range(n + 1):
            for c in range(6):
                out[r, c] = 0.0
        return
    tp = tau - DP.start
    k = DP.scale
    S = DP.signs
    sin1 = math.sin(tp)
    sin2 = math.sin(2.0 * tp)
    out[0, 0] = k * (0.2400 * S[0, 0] + 0.0240 * sin2)
    out[0, 1] = k * (0.7200 * S[0, 1] + 0.0720 * math.cos(tp))
    out[0, 2] = k * (0.6000 * S[0, 2] - 0.0480 * math.sin(3.0 * tp))
    out[0, 3] = k * (0.4800 * S[1, 0] - 0.0672 * sin1)
    out[0, 4] = k * (0.0120 * S[1, 1] + 0.0024 * math.cos(2.0 * tp))
    out[0, 5] = k * (0.3600 * S[1, 2] - 0.0960 * math.sin(1.5 * tp))
    fx = k * (0.0600 * S[2, 0] + 0.0096 * math.sin(4.0 * tp))
    fy = k * (0.0240 * S[2, 1] - 0.0192 * math.cos(2.0 * tp))
    fz = k * (0.0360 * S[2, 2] + 0.0120 * sin1)
    mx = k * (0.0048 * S[3, 0] - 0.0012 * math.cos(3.0 * tp))
    my = k * (0.0072 * S[3, 1] - 0.0024 * sin2)
    mz = k * (0.0360 * S[3, 2] - 0.0120 * sin2)
    for r in range(1, n + 1):
        out[r, 0] = fx
        out[r, 1] = fy
        out[r, 2] = fz
        out[r, 3] = mx
        out[r, 4] = my
        out[r, 5] = mz


def disturbance_np(tau: float, DP: DisturbanceParams, n: int) -> np.ndarray:
    """:func:`disturbance` into a new (n + 1, 6) array (convenience for set-up code and tests)."""
    out = np.zeros((n + 1, 6))
    disturbance(float(tau), DP, int(n), out)
    return out
