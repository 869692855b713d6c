"""Attitude layer (500 Hz by default, §10): thrust magnitude, the selected controller's moment,
allocation.

f_i = -u_i . b3_i (22) with the current b3 and the held u_i; the moment from the selected
controller (registry.CONTROLLERS; one explicit branch per id, and an unknown id yields NaN
commands, never another controller's); rotor commands from the allocation (M1) with per-rotor
clipping or yaw-last; the integrals by forward Euler or the trapezoidal rule
(``controller.attitude_integral``), with the conditional yaw anti-windup of Q26 as an option
(the yaw integral is frozen on updates where the allocation could not deliver the demanded M3).
"""

from __future__ import annotations

import math

from cable_yaw._jit import jit
from cable_yaw.control.dispatch import load_dispatch
from cable_yaw.control.params import ATT_INTEGRAL_TRAPEZOID
from cable_yaw.geometry import col, dot, load3, load33, mat_at, row3, row9
from cable_yaw.plant.actuators import allocate
from cable_yaw.plant.state import quad_base

_DISPATCH = load_dispatch()
controller_moment = _DISPATCH.controller_moment
# the controller ids the generated dispatch has a branch for (make_control_params refuses any other)
DISPATCHED_CONTROLLERS = _DISPATCH.DISPATCHED_CONTROLLERS


@jit
def attitude_update(y, P, C, CS):
    """Rotor commands for every quadrotor into ``CS.rotor_cmd`` (n, 4), the demanded moments into
    ``CS.M_cmd`` (n, 3), and one step of the attitude integrals ``CS.integ`` (the last
    integrand is kept in ``CS.integ_rate[:, :3]`` for the trapezoidal rule, column 3 = 1 once
    it holds one)."""
    n = P.n
    dt = C.dt_att
    for i in range(n):
        b = quad_base(n, i)
        R = load33(y, b)
        W = load3(y, b + 9)
        J = mat_at(P.J, i)
        f = -dot(row3(CS.u, i), col(R, 2))
        eI = row3(CS.integ, i)
        Rd = row9(CS.Rd, i)
        known, M, rate = controller_moment(i, R, W, J, Rd, eI, CS, C)
        if not known:  # an id without a branch: NaN commands (the loop stops as diverged)
            for j in range(4):
                CS.rotor_cmd[i, j] = math.nan
            for k in range(3):
                CS.M_cmd[i, k] = math.nan
            continue
        cmd, m3 = allocate(f, M, P.lever, P.c_tau, P.f_max, C.allocation)
        for j in range(4):
            CS.rotor_cmd[i, j] = cmd[j]
        for k in range(3):
            CS.M_cmd[i, k] = M[k]
        yaw_saturated = abs(m3 - M[2]) > 1e-12 * (1.0 + abs(M[2]))
        hold_yaw = C.yaw_antiwindup and yaw_saturated
        if C.attitude_integral == ATT_INTEGRAL_TRAPEZOID:
            # the mean of the last and the current integrand (Euler on the first update)
            h2 = 0.5 * dt
            for k in range(3):
                prev = CS.integ_rate[i, k] if CS.integ_rate[i, 3] != 0.0 else rate[k]
                if k < 2 or not hold_yaw:
                    CS.integ[i, k] += h2 * (rate[k] + prev)
                CS.integ_rate[i, k] = rate[k]
            CS.integ_rate[i, 3] = 1.0
        else:  # forward Euler (written as before, so that the compiled arithmetic is unchanged)
            CS.integ[i, 0] += dt * rate[0]
            CS.integ[i, 1] += dt * rate[1]
            if not hold_yaw:
                CS.integ[i, 2] += dt * rate[2]
