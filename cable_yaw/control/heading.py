"""The heading (yaw) command law b1d,i of the quadrotors (``docs/MODEL.md`` §11.4), evaluated by
the cooperative layer from its :class:`~cable_yaw.scenario.heading.HeadingParams` (built and
validated by :func:`~cable_yaw.scenario.heading.make_heading_params`). Frames: inertial, e3 down,
b1d = (cos psi, sin psi, 0).
"""

from __future__ import annotations

import math

from cable_yaw._jit import jit
from cable_yaw.registry import HEADING_MODES

HEADING_FIXED = HEADING_MODES.id("fixed")


@jit(inline="always")
def heading_command(tau, tau0, psi0d, x_i, i, HP, b1d_prev):
    """Heading command b1d,i of quadrotor ``i`` (§11.4), a unit inertial 3-tuple.

    ``tau < tau0`` (s): (cos psi0d, sin psi0d, 0) with psi0d (rad) the payload heading (58).
    ``tau >= tau0``: normalise((I - e3 e3^T)(V_i - x_i)), ``x_i`` the quadrotor position (3-tuple,
    m, inertial; actual or desired according to ``HP.viewpoint_from``, chosen by the caller); if
    that horizontal distance is below ``HP.min_distance`` the previous command ``b1d_prev`` is
    returned unchanged.

    ``HP.mode == HEADING_FIXED``: (cos psi, sin psi, 0) at all times, psi = ``HP.fixed_yaw``, or
    if that is NaN the previous command, the first one being the payload heading psi0d.
    """
    if HP.mode == HEADING_FIXED:
        if not math.isnan(HP.fixed_yaw):
            return (math.cos(HP.fixed_yaw), math.sin(HP.fixed_yaw), 0.0)
        if b1d_prev[0] == 0.0 and b1d_prev[1] == 0.0:  # the first update (CS.b1d starts at zero)
            return (math.cos(psi0d), math.sin(psi0d), 0.0)
        return b1d_prev
    if tau < tau0:
        return (math.cos(psi0d), math.sin(psi0d), 0.0)
    dx = HP.viewpoints[i, 0] - x_i[0]
    dy = HP.viewpoints[i, 1] - x_i[1]
    d = math.sqrt(dx * dx + dy * dy)
    if d < HP.min_distance:
        return b1d_prev
    return (dx / d, dy / d, 0.0)
