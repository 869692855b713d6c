"""Fixed-step manifold integration of the plant (``docs/MODEL.md`` §3 (K2), §10).

``rkmk4``: Runge-Kutta-Munthe-Kaas of order 4. Vector parts take classical RK4 stages; every
rotation moves by a right action R = R_k exp(hat(theta)) of its body rate, every cable
direction by a left action q = exp(hat(phi)) q_k of its inertial rate, with the dexp^{-1}-corrected
stage rates of :mod:`cable_yaw.geometry`. After each step omega_i <- (I - q_i q_i^T) omega_i
re-imposes q.omega = 0. Rotations and unit vectors stay on their manifolds to round-off.

``rk4_projected``: the accepted fallback, classical RK4 on the embedded matrices and vectors
followed by projection (polar factor for R, normalisation of q, the omega projection).

Inputs are held over each step (zero-order hold). Everything is allocation-free: the caller owns
a :class:`Workspace`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from cable_yaw._jit import jit
from cable_yaw.geometry import (
    axpy,
    dexpinv_left,
    dexpinv_right,
    dot,
    load3,
    load33,
    norm,
    orthonormalize,
    rotate_left,
    rotate_right,
    scale,
    store3,
    store33,
)
from cable_yaw.plant.aero import with_aero
from cable_yaw.plant.dynamics import group_rates, rhs
from cable_yaw.plant.state import (
    CABLE_Q,
    CABLE_W,
    QUAD_R,
    QUAD_W,
    SLOT_R0,
    SLOT_W0,
    cable_base,
    quad_base,
    state_size,
)


class Workspace(NamedTuple):
    """Scratch arrays of one integrator (N = state size, G = 2n + 1 group elements)."""

    k: np.ndarray  # (4, N) stage derivatives
    ys: np.ndarray  # (N,) stage state
    kap: np.ndarray  # (4, G, 3) stage Lie-algebra rates
    theta: np.ndarray  # (G, 3) stage increments
    tension: np.ndarray  # (n,) tensions at the start of the last step (the state at t_k)
    scratch: np.ndarray  # (n,) tensions of the later stages (discarded)
    wind: np.ndarray  # (3,) wind velocity held over the step, inertial m/s (plant/aero.py)
    aero: np.ndarray  # (n + 3, 3) aerodynamic terms of the stage state (plant/aero.py)
    dist_aero: np.ndarray  # (n + 1, 6) disturbances plus the aerodynamic wrench (aero on)


def make_workspace(n: int) -> Workspace:
    N, G = state_size(n), 2 * n + 1
    return Workspace(
        np.zeros((4, N)), np.zeros(N), np.zeros((4, G, 3)), np.zeros((G, 3)), np.zeros(n), np.zeros(n),
        np.zeros(3), np.zeros((n + 3, 3)), np.zeros((n + 1, 6)),
    )  # fmt: skip


@jit(inline="always")
def _group(n, g):
    """Slot of group element g in the state, slot of its rate, and whether it acts from the left.
    g = 0: payload R0; 1..n: cable directions q_i; n+1..2n: quadrotor attitudes R_i."""
    if g == 0:
        return SLOT_R0, SLOT_W0, False
    if g <= n:
        c = cable_base(g - 1)
        return c + CABLE_Q, c + CABLE_W, True
    b = quad_base(n, g - 1 - n)
    return b + QUAD_R, b + QUAD_W, False


@jit
def _move_groups(y, ys, theta, n):
    """ys group slots <- the group elements of y moved by the increments theta (G, 3):
    R0 and the quadrotor attitudes from the right, the cable directions from the left."""
    store33(ys, SLOT_R0, rotate_right(load33(y, SLOT_R0), (theta[0, 0], theta[0, 1], theta[0, 2])))
    for i in range(n):
        c = cable_base(i)
        store3(
            ys,
            c + CABLE_Q,
            rotate_left((theta[1 + i, 0], theta[1 + i, 1], theta[1 + i, 2]), load3(y, c + CABLE_Q)),
        )
        b = quad_base(n, i)
        g = 1 + n + i
        store33(ys, b + QUAD_R, rotate_right(load33(y, b + QUAD_R), (theta[g, 0], theta[g, 1], theta[g, 2])))


@jit
def _stage_rates(ys, theta, n, kap):
    """kap (G, 3) <- dexp^{-1}_theta of each element's rate at the stage state."""
    for g in range(2 * n + 1):
        _, rate, left = _group(n, g)
        th = (theta[g, 0], theta[g, 1], theta[g, 2])
        w = load3(ys, rate)
        v = dexpinv_left(th, w) if left else dexpinv_right(th, w)
        kap[g, 0], kap[g, 1], kap[g, 2] = v


@jit
def _project_cable_rates(y, n):
    for i in range(n):
        c = cable_base(i)
        q = load3(y, c + CABLE_Q)
        w = load3(y, c + CABLE_W)
        store3(y, c + CABLE_W, axpy(-dot(q, w), q, w))


@jit
def rkmk4_step(y, h, P, fcmd, dist, ws):
    """One RKMK4 step of length h (s) in place on y (18 + 24n,), inputs held (K2).

    Stage s starts from y moved by a_s (h times the previous stage's rates), a = (0, 1/2, 1/2, 1);
    one call site per kernel keeps the inlined code small."""
    n = P.n
    N = y.shape[0]
    G = 2 * n + 1
    k, ys, kap, theta = ws.k, ws.ys, ws.kap, ws.theta
    for s in range(4):
        if s == 0:
            for j in range(N):
                ys[j] = y[j]
            theta[:] = 0.0
        else:
            a = (0.5 if s < 3 else 1.0) * h
            for j in range(N):
                ys[j] = y[j] + a * k[s - 1, j]
            for g in range(G):
                for d in range(3):
                    theta[g, d] = a * kap[s - 1, g, d]
            _move_groups(y, ys, theta, n)
        d = with_aero(ys, P, P.aero, dist, ws.wind, ws.aero, ws.dist_aero)  # dist without aero
        rhs(ys, P, fcmd, d, k[s], ws.tension if s == 0 else ws.scratch)
        _stage_rates(ys, theta, n, kap[s])
    w = h / 6.0
    for g in range(G):
        for d in range(3):
            theta[g, d] = w * (kap[0, g, d] + 2.0 * kap[1, g, d] + 2.0 * kap[2, g, d] + kap[3, g, d])
    _move_groups(y, y, theta, n)  # reads each element before overwriting it
    for j in range(N):
        y[j] += w * (k[0, j] + 2.0 * k[1, j] + 2.0 * k[2, j] + k[3, j])
    _project_cable_rates(y, n)


@jit
def rk4_projected_step(y, h, P, fcmd, dist, ws):
    """One classical RK4 step on the embedded state, then projection back to the manifold."""
    n = P.n
    N = y.shape[0]
    k, ys = ws.k, ws.ys
    for s in range(4):
        if s == 0:
            for j in range(N):
                ys[j] = y[j]
        else:
            a = (0.5 if s < 3 else 1.0) * h
            for j in range(N):
                ys[j] = y[j] + a * k[s - 1, j]
        d = with_aero(ys, P, P.aero, dist, ws.wind, ws.aero, ws.dist_aero)  # dist without aero
        rhs(ys, P, fcmd, d, k[s], ws.tension if s == 0 else ws.scratch)
        group_rates(ys, n, k[s])
    w = h / 6.0
    for j in range(N):
        y[j] += w * (k[0, j] + 2.0 * k[1, j] + 2.0 * k[2, j] + k[3, j])
    store33(y, SLOT_R0, orthonormalize(load33(y, SLOT_R0)))
    for i in range(n):
        c = cable_base(i)
        q = load3(y, c + CABLE_Q)
        store3(y, c + CABLE_Q, scale(1.0 / norm(q), q))
        b = quad_base(n, i)
        store33(y, b + QUAD_R, orthonormalize(load33(y, b + QUAD_R)))
    _project_cable_rates(y, n)


@jit
def step(y, S, P, fcmd, dist, ws):
    """One plant step with the method of ``S`` (:class:`StepParams`)."""
    _step(S.projected, y, S.h, P, fcmd, dist, ws)


@jit
def _step(projected, y, h, P, fcmd, dist, ws):
    """``projected`` (StepParams.projected) None: RKMK4; True: RK4 and projection. The test is
    on the argument's type (numba prunes the other branch), so only one method is compiled."""
    if projected is None:
        rkmk4_step(y, h, P, fcmd, dist, ws)
    else:
        rk4_projected_step(y, h, P, fcmd, dist, ws)


@jit
def _state_finite(y):
    for j in range(y.shape[0]):
        if not np.isfinite(y[j]):
            return False
    return True


@jit
def run_held_inputs(y, S, P, fcmd_seq, dist_seq, hold, n_steps, log_every, ws, log_y, log_tension):
    """The compiled loop over plant steps with zero-order-held inputs.

    Input sample k (``fcmd_seq`` (K, n, 4), ``dist_seq`` (K', n + 1, 6)) is held for plant
    steps [k hold, (k + 1) hold); the last sample of each sequence is held to the end. Every
    ``log_every`` steps the state at t_k and the tensions applied at t_k go to ``log_y`` (L, N)
    and ``log_tension`` (L, n). ``ws`` is a :class:`Workspace`. Advances ``y`` in place.
    Returns (steps done, minimum tension at the step starts (N), whether y stayed finite).
    """

    t_min = np.inf
    n_log = 0
    for s in range(n_steps):
        kin = s // hold
        if s % log_every == 0 and n_log < log_y.shape[0]:
            for j in range(y.shape[0]):
                log_y[n_log, j] = y[j]
        step(
            y, S, P, fcmd_seq[min(kin, fcmd_seq.shape[0] - 1)], dist_seq[min(kin, dist_seq.shape[0] - 1)], ws
        )
        for i in range(P.n):
            t_min = min(t_min, ws.tension[i])
        if s % log_every == 0 and n_log < log_y.shape[0]:
            for i in range(P.n):
                log_tension[n_log, i] = ws.tension[i]
            n_log += 1
        if not _state_finite(y):
            return s + 1, t_min, False
    return n_steps, t_min, True
