"""Controller state: estimates, integrals, filter memories and the held outputs of each layer.

Updated in discrete time by the cooperative layer (100 Hz) and the attitude layer (500 Hz);
never integrated by the plant's RK4. All arrays are preallocated once per run.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class CtrlState(NamedTuple):
    """Shapes with n quadrotors; frames: inertial unless marked body."""

    est_x0: np.ndarray  # (3,) Delta-bar_x0, N
    est_R0: np.ndarray  # (3,) Delta-bar_R0, body, N m
    est_xi: np.ndarray  # (n, 3) Delta-bar_xi, N
    integ: np.ndarray  # (n, 3) DYGC [e_I1, e_I2, e_Iy] or GC e_I (body)
    integ_rate: np.ndarray  # (n, 4) last integrand of integ (trapezoid rule), [:, 3] = 1 once set
    accel_fd: np.ndarray  # (4, 3) accel_source=measured_fd: last v0, Omega0 (body), their derivatives
    # held outputs of the cooperative layer, per quadrotor / cable
    u: np.ndarray  # (n, 3) desired force u_i (39), N
    b1d: np.ndarray  # (n, 3) heading command
    b3d: np.ndarray  # (n, 3) (40)
    b1c: np.ndarray  # (n, 3) (41)
    Rd: np.ndarray  # (n, 9) (42), row-major
    b3d_dot: np.ndarray  # (n, 3)
    b3d_ddot: np.ndarray  # (n, 3)
    Wd: np.ndarray  # (n, 3) Omega_d (52), body of R_d
    Wd_dot: np.ndarray  # (n, 3)
    qd: np.ndarray  # (n, 3) desired cable directions (33)
    qd_dot: np.ndarray  # (n, 3)
    wd: np.ndarray  # (n, 3) omega_d
    wd_dot: np.ndarray  # (n, 3)
    # payload reference and virtual inputs of the last cooperative update (for the log)
    x0d: np.ndarray  # (3,)
    v0d: np.ndarray  # (3,)
    R0d: np.ndarray  # (9,)
    Fd: np.ndarray  # (3,) (26)
    Md: np.ndarray  # (3,) (28), body
    # attitude layer outputs
    M_cmd: np.ndarray  # (n, 3) demanded body moment
    rotor_cmd: np.ndarray  # (n, 4) rotor thrust commands after allocation, N
    # flags and scalars: [initialised, yaw switched, |e_x0| of the last update]
    flags: np.ndarray  # (3,)


def make_ctrl_state(n: int) -> CtrlState:
    """All zeros (§11.6: estimates, integrals and differentiator memories start at zero)."""
    shapes = {
        "est_x0": (3,), "est_R0": (3,), "x0d": (3,), "v0d": (3,), "R0d": (9,), "Fd": (3,), "Md": (3,),
        "Rd": (n, 9), "rotor_cmd": (n, 4), "flags": (3,), "integ_rate": (n, 4), "accel_fd": (4, 3),
    }  # fmt: skip
    return CtrlState(**{f: np.zeros(shapes.get(f, (n, 3))) for f in CtrlState._fields})
