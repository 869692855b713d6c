"""The plant's state vector (``docs/MODEL.md`` §2, (S1)): layout, views and initial states.

The whole state is one flat float64 array ``y`` of length ``18 + 24 n``:

====================  =========================  ======================================
slice                 content                    frame / units
====================  =========================  ======================================
``[0:3]``             payload position x0        inertial, m
``[3:6]``             payload velocity v0        inertial, m/s
``[6:15]``            payload attitude R0        body -> inertial, row-major 3x3
``[15:18]``           payload body rate Omega0   payload body, rad/s
cable i (8 each)      q_i (3), omega_i (3),      inertial unit vector (quad -> payload),
from ``18 + 8 i``     l_i, ldot_i                inertial rad/s; m, m/s
quad i (12 each)      R_i (9), Omega_i (3)       body -> inertial row-major; body rad/s
from ``18 + 8n + 12i``
rotors (4 per quad)   f_i1 .. f_i4               N (actual thrusts, first-order lag (60))
from ``18 + 20n + 4i``
====================  =========================  ======================================

Quadrotor positions are not states; they follow from (8): x_i = x0 + R0 rho_i - l_i q_i.
"""

from __future__ import annotations

import numpy as np

from cable_yaw._jit import jit
from cable_yaw.geometry import load3, load33
from cable_yaw.params import PlantParams

# Slots (offsets into y). The payload's are absolute; a cable's and a quadrotor's are relative to
# cable_base(i) and quad_base(n, i). Named SLOT_* so that they never shadow the values (x0, R0, ...).
SLOT_X0, SLOT_V0, SLOT_R0, SLOT_W0 = 0, 3, 6, 15
CABLE0 = 18
CABLE_STRIDE = 8  # q (3), omega (3), l, ldot
CABLE_Q, CABLE_W, CABLE_L, CABLE_LDOT = 0, 3, 6, 7
QUAD_STRIDE = 12  # R (9), Omega (3)
QUAD_R, QUAD_W = 0, 9
ROTOR_STRIDE = 4
R33 = 8  # entry (2, 2) of a row-major 3x3 slot: b3 . e3, the cosine of the tilt from level


@jit(inline="always")
def cable_base(i):
    return CABLE0 + CABLE_STRIDE * i


@jit(inline="always")
def quad_base(n, i):
    return CABLE0 + CABLE_STRIDE * n + QUAD_STRIDE * i


@jit(inline="always")
def rotor_base(n, i):
    return CABLE0 + (CABLE_STRIDE + QUAD_STRIDE) * n + ROTOR_STRIDE * i


@jit(inline="always")
def payload_state(y):
    """(x0, v0, R0, Omega0) of the state ``y``: inertial m, m/s; row-major 9-tuple body ->
    inertial; payload body rad/s."""
    return load3(y, SLOT_X0), load3(y, SLOT_V0), load33(y, SLOT_R0), load3(y, SLOT_W0)


@jit(inline="always")
def cable_state(y, i):
    """(q_i, omega_i, l_i, ldot_i) of cable ``i``: inertial unit vector, rad/s; m, m/s."""
    c = cable_base(i)
    return load3(y, c + CABLE_Q), load3(y, c + CABLE_W), y[c + CABLE_L], y[c + CABLE_LDOT]


@jit(inline="always")
def cable_direction(y, i):
    """q_i (inertial unit vector, quadrotor -> attachment point) of cable ``i``."""
    return load3(y, cable_base(i) + CABLE_Q)


@jit(inline="always")
def cable_length(y, i):
    """l_i (m) of cable ``i``."""
    return y[cable_base(i) + CABLE_L]


@jit(inline="always")
def quad_attitude(y, n, i):
    """R_i (row-major 9-tuple, body -> inertial) of quadrotor ``i`` of ``n``."""
    return load33(y, quad_base(n, i) + QUAD_R)


@jit(inline="always")
def quad_rate(y, n, i):
    """Omega_i (body, rad/s) of quadrotor ``i`` of ``n``."""
    return load3(y, quad_base(n, i) + QUAD_W)


def state_size(n: int) -> int:
    """Length of the state vector for n quadrotors."""
    return CABLE0 + (CABLE_STRIDE + QUAD_STRIDE + ROTOR_STRIDE) * n


class StateView:
    """Named numpy views into a state vector ``y`` (S,) or a batch of them (..., S), e.g. a log of
    states (N, S); writes go through to ``y``.

    Attributes (with the batch's leading dimensions first): ``x0, v0`` (3,); ``R0`` (3, 3);
    ``Omega0`` (3,); ``q, omega`` (n, 3); ``l, ldot`` (n,); ``R`` (n, 3, 3); ``Omega`` (n, 3);
    ``f`` (n, 4). Frames as in the module docstring.
    """

    def __init__(self, y: np.ndarray, n: int):
        if y.ndim < 1 or y.shape[-1] != state_size(n):
            raise ValueError(f"state vector has shape {y.shape}, expected (..., {state_size(n)}) for n = {n}")
        self.y, self.n = y, n
        lead = y.shape[:-1]  # splitting the last axis is always a view, batch or not
        self.x0 = y[..., SLOT_X0 : SLOT_X0 + 3]
        self.v0 = y[..., SLOT_V0 : SLOT_V0 + 3]
        self.R0 = y[..., SLOT_R0 : SLOT_R0 + 9].reshape(*lead, 3, 3)
        self.Omega0 = y[..., SLOT_W0 : SLOT_W0 + 3]
        cab = y[..., CABLE0 : CABLE0 + CABLE_STRIDE * n].reshape(*lead, n, CABLE_STRIDE)
        self.q, self.omega = cab[..., CABLE_Q : CABLE_Q + 3], cab[..., CABLE_W : CABLE_W + 3]
        self.l, self.ldot = cab[..., CABLE_L], cab[..., CABLE_LDOT]
        b = quad_base.py_func(n, 0)  # the plain function: no numba dispatch from Python
        quad = y[..., b : b + QUAD_STRIDE * n].reshape(*lead, n, QUAD_STRIDE)
        self.R = quad[..., QUAD_R : QUAD_R + 9].reshape(*lead, n, 3, 3)
        self.Omega = quad[..., QUAD_W : QUAD_W + 3]
        b = rotor_base.py_func(n, 0)
        self.f = y[..., b : b + ROTOR_STRIDE * n].reshape(*lead, n, ROTOR_STRIDE)

    def _rotated(self, v: np.ndarray) -> np.ndarray:
        """R0 v_i for body vectors v (..., n, 3) or (n, 3) -> (..., n, 3), inertial."""
        return np.einsum("...jk,...ik->...ij", self.R0, v)

    def quad_positions(self, params: PlantParams) -> np.ndarray:
        """x_i = x0 + R0 rho_i - l_i q_i (8), (..., n, 3), inertial, m."""
        return self.attachment_points(params) - self.l[..., None] * self.q

    def quad_velocities(self, params: PlantParams) -> np.ndarray:
        """dx_i/dt = v0 + R0 (Omega0 x rho_i) - ldot_i q_i - l_i omega_i x q_i (8), (..., n, 3), m/s."""
        att = self._rotated(np.cross(self.Omega0[..., None, :], np.asarray(params.rho)))
        return (
            self.v0[..., None, :] + att - self.ldot[..., None] * self.q
            - self.l[..., None] * np.cross(self.omega, self.q)
        )  # fmt: skip

    def attachment_points(self, params: PlantParams) -> np.ndarray:
        """x0 + R0 rho_i, (..., n, 3), inertial, m."""
        return self.x0[..., None, :] + self._rotated(np.asarray(params.rho))


def hover_tensions(params: PlantParams) -> np.ndarray:
    """Static cable tensions (n,) N holding the level payload with vertical cables.

    The minimum-norm solution of sum T_i = m0 g and sum T_i (rho_i x e3) = 0 (moment balance);
    equal to m0 g / n when the attachment points are centred (sum rho_x = sum rho_y = 0).
    """
    rho = np.asarray(params.rho)
    A = np.vstack([np.ones(params.n), rho[:, 0], rho[:, 1]])
    b = np.array([params.m0 * params.g, 0.0, 0.0])
    return np.linalg.lstsq(A, b, rcond=None)[0]


def hover_state(params: PlantParams, x0=(0.0, 0.0, 0.0), R0=None) -> np.ndarray:
    """The static equilibrium (§11.6): level payload at ``x0``, vertical cables stretched by T_i/k,
    level quadrotors, every rotor at its hover thrust (m_i g + T_i)/4. Returns y (18 + 24n,).

    ``R0`` (3, 3) optionally rotates the payload about the vertical (any other rotation is not an
    equilibrium); the cables stay vertical.
    """
    n = params.n
    y = np.zeros(state_size(n))
    s = StateView(y, n)
    T = hover_tensions(params)
    s.x0[:] = x0
    s.R0[:] = np.eye(3) if R0 is None else R0
    s.q[:] = (0.0, 0.0, 1.0)
    s.l[:] = params.l0 + T / params.k
    s.R[:] = np.eye(3)
    s.f[:] = ((np.asarray(params.m) * params.g + T) / 4.0)[:, None]
    return y


def hover_rotor_thrusts(params: PlantParams) -> np.ndarray:
    """Rotor thrusts (n, 4) N that hold :func:`hover_state`."""
    return np.repeat(((np.asarray(params.m) * params.g + hover_tensions(params)) / 4.0)[:, None], 4, axis=1)


def zero_disturbance(n: int) -> np.ndarray:
    """A disturbance input (n + 1, 6) of zeros: row 0 payload [force (inertial) N, moment (body)
    N m], rows 1..n quadrotor i [force (inertial) N, moment (body) N m] (§11.5)."""
    return np.zeros((n + 1, 6))
