"""DYGC: decoupled-yaw geometric control on S2 x S1 (``docs/MODEL.md`` §8, after [FDCL-DY]).

The thrust direction b3 is steered on S2 by the roll/pitch moments, the heading on S1 by the
yaw moment alone, so a heading command never enters the thrust-direction loop.
"""

from __future__ import annotations

from cable_yaw._jit import jit
from cable_yaw.control.params import own_params
from cable_yaw.geometry import add, col, cross, dot, matvec, row3, scale, sub

# the registry entry (cable_yaw.registry.CONTROLLERS reads it from this file): config name, kernel id
CONTROLLER = {"name": "dygc", "id": 0, "doc": "decoupled-yaw geometric control on S2 x S1 (§8)"}


@jit(inline="always")
def dygc_moment(R, W, J, b3d, b3d_dot, b3d_ddot, b1c, Rd, Wd, Wd_dot, eI, C):
    """Body moment M (46)-(55) and the integrands of (49), (54).

    R, Rd, J: 9-tuples (attitude, desired attitude (42), quad inertia); W body rate (rad/s);
    b3d, b3d_dot, b3d_ddot, b1c: inertial 3-tuples; Wd, Wd_dot: desired rate and its derivative
    in the body of Rd; eI = (e_I1, e_I2, e_Iy). Returns (M (body, N m), d(eI)/dt).
    """
    b1, b2, b3 = col(R, 0), col(R, 1), col(R, 2)
    J1, J3 = J[0], J[8]  # J1 := J[0,0] as FDCL (Q15)
    w12 = add(scale(W[0], b1), scale(W[1], b2))  # (46)
    w12d = cross(b3d, b3d_dot)  # (47)
    w12d_dot = cross(b3d, b3d_ddot)
    eb = cross(b3d, b3)  # (48)
    ewb = add(w12, cross(b3, cross(b3, w12d)))
    b3dot = cross(w12, b3)
    tau = add(scale(-C.kb, eb), scale(-C.kwb, ewb))  # (50)
    tau = sub(tau, add(scale(C.kIb * eI[0], b1), scale(C.kIb * eI[1], b2)))
    tau = sub(tau, add(scale(J1 * dot(b3, w12d), b3dot), scale(J1, cross(b3, cross(b3, w12d_dot)))))
    M1 = dot(b1, tau) + J3 * W[2] * W[1]  # (51)
    M2 = dot(b2, tau) - J3 * W[2] * W[0]
    RdWd = matvec(Rd, Wd)
    w3d = dot(b3, RdWd)  # (52)
    ey = -dot(b2, b1c)  # (53): the minus is required for stability
    ewy = W[2] - w3d
    w3d_dot = dot(b3, matvec(Rd, Wd_dot)) + dot(b3dot, RdWd)
    M3 = -C.ky * ey - C.kwy * ewy - C.kIy * eI[2] + J3 * w3d_dot  # (55)
    s = add(ewb, scale(C.cIb, eb))
    return (M1, M2, M3), (dot(s, b1), dot(s, b2), ewy + C.cIy * ey)


@jit(inline="always")
def attitude_moment(i, R, W, J, Rd, eI, CS, C):
    """The attitude layer's call (the kernel contract of control/dispatch.py): dygc_moment for
    quadrotor i with its references from the controller state CS. Returns (M, rate)."""
    return dygc_moment(
        R, W, J, row3(CS.b3d, i), row3(CS.b3d_dot, i), row3(CS.b3d_ddot, i), row3(CS.b1c, i), Rd,
        row3(CS.Wd, i), row3(CS.Wd_dot, i), eI, C,
    )  # fmt: skip


def make_own_params(given: dict, gains: object, P: object) -> tuple:
    """DYGC has no parameters of its own (its gains are Table 4's)."""
    return own_params("controller.params", given, {})
