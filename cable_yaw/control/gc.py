"""GC: conventional geometric PID on SO(3) (``docs/MODEL.md`` §9, [GLL-PID]) with the diagonal
gains (63) built from the same Table 4 entries as DYGC."""

from __future__ import annotations

from cable_yaw._jit import jit
from cable_yaw.control.cooperative import attitude_errors
from cable_yaw.control.params import own_params
from cable_yaw.geometry import add, cross, matTmul, matvec, row3

# the registry entry (cable_yaw.registry.CONTROLLERS reads it from this file): config name, kernel id
CONTROLLER = {"name": "gc", "id": 1, "doc": "geometric PID on SO(3) (§9)"}


@jit(inline="always")
def gc_moment(R, W, J, Rd, Wd, Wd_dot, eI, C):
    """Body moment (61) and the integrand of (62).

    R, Rd, J: 9-tuples; W body rate; Wd, Wd_dot in the body of Rd; eI body (3). k_R = diag(k_b,
    k_b, k_y), k_W = diag(k_wb, k_wb, k_wy), k_I = diag(k_Ib, k_Ib, k_Iy) (63).
    Returns (M (body, N m), d(e_I)/dt).
    """
    eR, eW, Wr = attitude_errors(R, Rd, W, Wd)
    kR = (C.kb, C.kb, C.ky)
    kW = (C.kwb, C.kwb, C.kwy)
    kI = (C.kIb, C.kIb, C.kIy)
    M = (
        -kR[0] * eR[0] - kW[0] * eW[0] - kI[0] * eI[0],
        -kR[1] * eR[1] - kW[1] * eW[1] - kI[1] * eI[1],
        -kR[2] * eR[2] - kW[2] * eW[2] - kI[2] * eI[2],
    )
    M = add(M, add(cross(Wr, matvec(J, Wr)), matvec(J, matvec(matTmul(R, Rd), Wd_dot))))
    c = C.gc_c
    return M, add(eW, (c[0] * eR[0], c[1] * eR[1], c[2] * eR[2]))


@jit(inline="always")
def attitude_moment(i, R, W, J, Rd, eI, CS, C):
    """The attitude layer's call (the kernel contract of control/dispatch.py): gc_moment for
    quadrotor i with its references from the controller state CS. Returns (M, rate)."""
    return gc_moment(R, W, J, Rd, row3(CS.Wd, i), row3(CS.Wd_dot, i), eI, C)


def make_own_params(given: dict, gains: object, P: object) -> tuple:
    """GC has no parameters of its own (its gains are Table 4's, (63))."""
    return own_params("controller.params", given, {})
