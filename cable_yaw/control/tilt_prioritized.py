"""Tilt-prioritized quaternion attitude control (Brescianini & D'Andrea, "Tilt-Prioritized
Quadrocopter Attitude Control", IEEE TCST 28(2), 2020, doi 10.1109/TCST.2018.2873224; the law
PX4's multicopter attitude controller follows).

The attitude error q_e = q^-1 (x) q_d (body frame; its rotation matrix is R^T R_d) is split
into q_e = q_red (x) q_yaw: q_red, a rotation about an axis in the body x-y plane, is the
smallest rotation that aligns the thrust axis b3 with b3d (the tilt error); q_yaw, about the
resulting z, is the remaining heading error. Separate tilt and yaw gains let the tilt error be
corrected at the full bandwidth and the heading more slowly, without the yaw loop disturbing
the thrust direction. With (w, x, y, z) = q_e and s = sqrt(w^2 + z^2):

    q_red = (s, (w x - y z)/s, (w y + x z)/s, 0),   q_yaw = (w, 0, 0, z)/s,
    alpha = 2 p_xy (q_red,x, q_red,y, 0) + 2 p_z sgn(w) (0, 0, q_yaw,z)
            + D (Omega_r - Omega) + R^T R_d Omega_d' - Omega x Omega_r,
    M     = J alpha + Omega x J Omega,                Omega_r = R^T R_d Omega_d,

D = diag(d_xy, d_xy, d_z). sgn(w) takes the shorter way round (the law is invariant under
q_e -> -q_e). Near hover the tilt angle theta obeys theta'' + d theta' + p theta = 0 (the factor
2 turns the quaternion's half-angle into the angle). The feed-forward R^T R_d Omega_d' - Omega
x Omega_r is the derivative of Omega_r seen in the body frame, and Omega x J Omega cancels the
gyroscopic moment: exact inversion of the rigid-body dynamics J Omega' = M - Omega x J Omega.
The law has no integral term.

Registered by ``CONTROLLER`` below (cable_yaw.registry.CONTROLLERS reads it); gains in
conf/controller/tilt_prioritized.yaml.
"""

from __future__ import annotations

import math
from typing import Any

from cable_yaw._jit import jit
from cable_yaw.control.params import own_params
from cable_yaw.geometry import add, cross, matTmul, matvec, row3, sub

# the registry entry (cable_yaw.registry.CONTROLLERS reads it from this file): config name, kernel id
CONTROLLER = {
    "name": "tilt_prioritized",
    "id": 2,
    "doc": "tilt-prioritized quaternion control (Brescianini & D'Andrea 2020)",
}

# own parameters (ControlParams.own), in this order: angular-acceleration gains, 1/s^2 and 1/s
OWN_DEFAULTS = {"p_xy": 1000.0, "d_xy": 200.0, "p_z": 69.44, "d_z": 69.44}


def make_own_params(given: dict[str, Any], gains: Any, P: Any) -> tuple:
    """``controller.params`` -> (p_xy, d_xy, p_z, d_z) (refuses unknown keys)."""
    return own_params("controller.params", given, OWN_DEFAULTS)


@jit(inline="always")
def quat_from_rot(E):
    """Unit quaternion (w, x, y, z) (Hamilton, w >= 0 up to round-off) of the rotation matrix E
    (row-major 9-tuple), by the largest-pivot (Shepperd) method."""
    tr = E[0] + E[4] + E[8]
    if tr > 0.0:
        S = 2.0 * math.sqrt(tr + 1.0)
        return (0.25 * S, (E[7] - E[5]) / S, (E[2] - E[6]) / S, (E[3] - E[1]) / S)
    if E[0] >= E[4] and E[0] >= E[8]:
        S = 2.0 * math.sqrt(1.0 + E[0] - E[4] - E[8])
        return ((E[7] - E[5]) / S, 0.25 * S, (E[1] + E[3]) / S, (E[2] + E[6]) / S)
    if E[4] >= E[8]:
        S = 2.0 * math.sqrt(1.0 + E[4] - E[0] - E[8])
        return ((E[2] - E[6]) / S, (E[1] + E[3]) / S, 0.25 * S, (E[5] + E[7]) / S)
    S = 2.0 * math.sqrt(1.0 + E[8] - E[0] - E[4])
    return ((E[3] - E[1]) / S, (E[2] + E[6]) / S, (E[5] + E[7]) / S, 0.25 * S)


@jit(inline="always")
def tilt_prioritized_moment(R, W, J, Rd, Wd, Wd_dot, C):
    """Body moment M (N m) of the tilt-prioritized law (module docstring) and a zero integrand.

    R, Rd, J: row-major 9-tuples (attitude, desired attitude (42), quadrotor inertia, body);
    W: body rate (rad/s); Wd, Wd_dot: desired rate and its derivative in the body of Rd (the
    cooperative layer's CS.Wd, CS.Wd_dot). Gains C.own = (p_xy, d_xy, p_z, d_z).
    """
    p_xy, d_xy, p_z, d_z = C.own[0], C.own[1], C.own[2], C.own[3]
    RtRd = matTmul(R, Rd)
    w, x, y, z = quat_from_rot(RtRd)
    s = math.sqrt(w * w + z * z)
    if s < 1e-12:  # tilt error of pi: every tilt axis is shortest; take body x
        red_x, red_y, yaw_z = 1.0, 0.0, 0.0
    else:
        red_x, red_y = (w * x - y * z) / s, (w * y + x * z) / s
        yaw_z = (z / s) if w >= 0.0 else (-z / s)  # sgn(w) q_yaw,z
    Wr = matvec(RtRd, Wd)
    eW = sub(Wr, W)
    ff = sub(matvec(RtRd, Wd_dot), cross(W, Wr))
    alpha = (
        2.0 * p_xy * red_x + d_xy * eW[0] + ff[0],
        2.0 * p_xy * red_y + d_xy * eW[1] + ff[1],
        2.0 * p_z * yaw_z + d_z * eW[2] + ff[2],
    )
    M = add(matvec(J, alpha), cross(W, matvec(J, W)))
    return M, (0.0, 0.0, 0.0)


@jit(inline="always")
def attitude_moment(i, R, W, J, Rd, eI, CS, C):
    """The attitude layer's call (the kernel contract of control/dispatch.py): tilt_prioritized_moment for
    quadrotor i with its references from the controller state CS. Returns (M, rate)."""
    return tilt_prioritized_moment(R, W, J, Rd, row3(CS.Wd, i), row3(CS.Wd_dot, i), C)
