"""Plant right-hand side: payload, elastic cables, quadrotor attitudes, rotor lag (§4).

Two models behind ``PlantParams.model``:

* Model A, ``elastic_exact`` (default, §4.2): massless spring-damper cables; the payload feels
  the spring tension only, so its accelerations are explicit ((A2)-(A6)). Momentum-consistent.
* Model B, ``paper_rigid_coupled`` (§4.1): the paper's literal rigid-coupled equations (17)-(20)
  solved jointly (B1) for the payload, (20) for the cable directions (no Coriolis term) and the
  corrected length equation (24). The payload feels the rigid-constraint tension.

Inputs, held constant over a plant step (zero-order hold):
``fcmd`` (n, 4) rotor thrust commands, N (or (n, 12): commands, per-rotor thrust gains and
time constants (s) of the true rotors, :mod:`cable_yaw.plant.actuator_errors`); ``dist``
(n + 1, 6) disturbances: row 0 payload [Delta_x0 (inertial) N, Delta_R0 (payload body) N m],
row 1 + i quadrotor i [Delta_xi (inertial) N, Delta_Ri (quad body) N m] (§11.5).

The right-hand side writes the time derivatives of every *vector* part of the state into ``dy``
(same layout as ``y``, see :mod:`cable_yaw.plant.state`); the slots of the group parts (R0, q_i,
R_i) are left at zero because the integrator moves them with exponential maps of the body or
cable rates. It also writes the tensions applied at this instant into ``tension`` (n,).
"""

from __future__ import annotations

from cable_yaw._jit import jit
from cable_yaw.geometry import (
    E3,
    add,
    axpy,
    col,
    cross,
    dot,
    inv33,
    load3,
    load33,
    madd,
    mat_at,
    matmul,
    matTvec,
    matvec,
    mscale,
    outer,
    row3,
    scale,
    store3,
    sub,
    transpose,
)
from cable_yaw.params import MODEL_ELASTIC_EXACT, MODEL_PAPER_RIGID_COUPLED
from cable_yaw.plant.actuators import rotor_wrench, true_rotor_rates
from cable_yaw.plant.state import (
    CABLE_L,
    CABLE_LDOT,
    CABLE_Q,
    CABLE_W,
    QUAD_R,
    QUAD_W,
    SLOT_R0,
    SLOT_V0,
    SLOT_W0,
    SLOT_X0,
    cable_base,
    quad_base,
    rotor_base,
)


@jit(inline="always")
def cable_tension(l, ldot, k, c, l0, unilateral):
    """(A2) T = k (l - l0) + c ldot, N; ``unilateral`` (§4.3): a slack cable (l <= l0) carries
    nothing and a taut one never pushes."""
    T = k * (l - l0) + c * ldot
    if unilateral and (l <= l0 or T < 0.0):
        return 0.0
    return T


@jit(inline="always")
def attachment_acceleration(acc0, R0, W0v, Wdot0, rho):
    """(A1)/(36) a_i = xddot0 - g e3 + R0 hat(W0)^2 rho_i - R0 hat(rho_i) W0dot, with ``acc0`` =
    xddot0 - g e3 (3, inertial); R0 9-tuple; W0v, Wdot0, rho payload body."""
    return add(acc0, matvec(R0, add(cross(W0v, cross(W0v, rho)), cross(Wdot0, rho))))


@jit(inline="always")
def quad_force(y, n, i):
    """Rotor force on quad i from the actual rotor thrusts: u_i = -f_i R_i e3 (22), inertial, N."""
    r = rotor_base(n, i)
    f = y[r] + y[r + 1] + y[r + 2] + y[r + 3]
    return scale(-f, col(load33(y, quad_base(n, i) + QUAD_R), 2))


@jit
def _quadrotor_and_rotor_rates(y, P, fcmd, dist, dy):
    """(21) J_i Omega_i' = M_i + Delta_Ri - Omega_i x J_i Omega_i and (60) f' = (fcmd - f)/tau_m
    (the true rotors of an (n, 12) fcmd: plant.actuators.true_rotor_rates, called by rhs)."""
    n = P.n
    for i in range(n):
        b = quad_base(n, i)
        r = rotor_base(n, i)
        W = load3(y, b + QUAD_W)
        J = mat_at(P.J, i)
        _, M = rotor_wrench(y[r], y[r + 1], y[r + 2], y[r + 3], P.lever, P.c_tau)
        tau = sub(add(M, (dist[i + 1, 3], dist[i + 1, 4], dist[i + 1, 5])), cross(W, matvec(J, W)))
        store3(dy, b + QUAD_W, matvec(mat_at(P.Jinv, i), tau))
        for j in range(4):
            dy[r + j] = (fcmd[i, j] - y[r + j]) / P.tau_m


@jit
def _cable_rates(y, P, dist, acc0, R0, W0v, Wdot0, dy, coriolis):
    """(A5)/(24) and (A6)/(20) for every cable, given the payload accelerations."""
    n = P.n
    for i in range(n):
        c = cable_base(i)
        q = load3(y, c + CABLE_Q)
        w = load3(y, c + CABLE_W)
        l = y[c + CABLE_L]
        ld = y[c + CABLE_LDOT]
        rho = row3(P.rho, i)
        a = attachment_acceleration(acc0, R0, W0v, Wdot0, rho)
        F = add(quad_force(y, n, i), (dist[i + 1, 0], dist[i + 1, 1], dist[i + 1, 2]))
        T = cable_tension(l, ld, P.k, P.c, P.l0, P.unilateral)
        m = P.m[i]
        # (A5): l'' = q.a + l |w|^2 - (q.(u + Delta) + T)/m
        dy[c + CABLE_L] = ld
        dy[c + CABLE_LDOT] = dot(q, a) + l * dot(w, w) - (dot(q, F) + T) / m
        # (A6): w' = (1/l) [q x a - 2 l' w - (1/m) q x (u + Delta)]   ((20) has no 2 l' w term)
        wd = sub(cross(q, a), scale(1.0 / m, cross(q, F)))
        if coriolis:
            wd = axpy(-2.0 * ld, w, wd)
        store3(dy, c + CABLE_W, scale(1.0 / l, wd))


@jit
def _payload_elastic(y, P, dist, tension):
    """(A3), (A4): payload accelerations under the spring tensions. Returns (acc0, Wdot0) with
    acc0 = xddot0 - g e3 (inertial) and Wdot0 (payload body)."""
    R0 = load33(y, SLOT_R0)
    W0v = load3(y, SLOT_W0)
    F = (dist[0, 0], dist[0, 1], dist[0, 2])
    Mb = (dist[0, 3], dist[0, 4], dist[0, 5])
    for i in range(P.n):
        c = cable_base(i)
        T = cable_tension(y[c + CABLE_L], y[c + CABLE_LDOT], P.k, P.c, P.l0, P.unilateral)
        tension[i] = T
        fi = scale(-T, load3(y, c + CABLE_Q))  # cable force on the payload, inertial
        F = add(F, fi)
        Mb = add(Mb, cross(row3(P.rho, i), matTvec(R0, fi)))
    J0 = P.J0
    Wdot0 = matvec(P.J0inv, sub(Mb, cross(W0v, matvec(J0, W0v))))
    return scale(1.0 / P.m0, F), Wdot0


@jit
def _payload_rigid_coupled(y, P, dist, tension):
    """(B1): the 6x6 joint solve of (17)-(19) for (xddot0 - g e3, Wdot0), by block elimination.

    With s_i = rho_i x (R0^T q_i) the mass matrix is [[A, B], [B^T, C]], A = m0 I + sum m q q^T,
    B = sum m q s^T, C = J0 + sum m s s^T (symmetric positive definite). Writes the rigid-constraint
    tension T_i = m q.a_i + m l |w|^2 - q.(u_i + Delta_xi) that the payload feels into ``tension``.
    """
    n = P.n
    R0 = load33(y, SLOT_R0)
    W0v = load3(y, SLOT_W0)
    J0 = P.J0
    A = (P.m0, 0.0, 0.0, 0.0, P.m0, 0.0, 0.0, 0.0, P.m0)
    B = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    C = J0
    bx = (dist[0, 0], dist[0, 1], dist[0, 2])
    bR = sub((dist[0, 3], dist[0, 4], dist[0, 5]), cross(W0v, matvec(J0, W0v)))
    for i in range(n):
        c = cable_base(i)
        q = load3(y, c + CABLE_Q)
        w = load3(y, c + CABLE_W)
        m = P.m[i]
        rho = row3(P.rho, i)
        s = cross(rho, matTvec(R0, q))
        A = madd(A, mscale(m, outer(q, q)))
        B = madd(B, mscale(m, outer(q, s)))
        C = madd(C, mscale(m, outer(s, s)))
        F = add(quad_force(y, n, i), (dist[i + 1, 0], dist[i + 1, 1], dist[i + 1, 2]))
        # r_i = q [q.(u + Delta) - m l |w|^2 - m q.R0 hat(W0)^2 rho]  (the bracket of (17))
        ri = dot(q, F) - m * y[c + CABLE_L] * dot(w, w) - m * dot(q, matvec(R0, cross(W0v, cross(W0v, rho))))
        bx = axpy(ri, q, bx)
        bR = axpy(ri, s, bR)
    Ainv = inv33(A)
    AinvB = matmul(Ainv, B)
    schur = madd(C, mscale(-1.0, matmul(transpose(B), AinvB)))
    Wdot0 = matvec(inv33(schur), sub(bR, matTvec(B, matvec(Ainv, bx))))
    acc0 = matvec(Ainv, sub(bx, matvec(B, Wdot0)))
    for i in range(n):
        c = cable_base(i)
        q = load3(y, c + CABLE_Q)
        w = load3(y, c + CABLE_W)
        a = attachment_acceleration(acc0, R0, W0v, Wdot0, row3(P.rho, i))
        F = add(quad_force(y, n, i), (dist[i + 1, 0], dist[i + 1, 1], dist[i + 1, 2]))
        tension[i] = P.m[i] * (dot(q, a) + y[c + CABLE_L] * dot(w, w)) - dot(q, F)
    return acc0, Wdot0


@jit
def rhs(y, P, fcmd, dist, dy, tension):
    """Plant vector field at state ``y`` (18 + 24n,) for held inputs ``fcmd`` (n, 4), ``dist``
    (n + 1, 6). Writes ``dy`` (vector parts; group slots zero) and ``tension`` (n,), N."""
    R0 = load33(y, SLOT_R0)
    W0v = load3(y, SLOT_W0)
    # every model states its choices (no defaults): payload equations and the cable Coriolis term
    if P.model == MODEL_PAPER_RIGID_COUPLED:
        acc0, Wdot0 = _payload_rigid_coupled(y, P, dist, tension)  # (B1)
        coriolis = False  # (20) has no -2 l' omega term
    elif P.model == MODEL_ELASTIC_EXACT:
        acc0, Wdot0 = _payload_elastic(y, P, dist, tension)  # (A3), (A4)
        coriolis = True  # (A6)
    else:
        raise ValueError("rhs: unknown plant model id (not registered in plant/dynamics.py)")
    store3(dy, SLOT_X0, load3(y, SLOT_V0))
    store3(dy, SLOT_V0, axpy(P.g, E3, acc0))
    for j in range(SLOT_R0, SLOT_R0 + 9):
        dy[j] = 0.0
    store3(dy, SLOT_W0, Wdot0)
    _cable_rates(y, P, dist, acc0, R0, W0v, Wdot0, dy, coriolis)
    for i in range(P.n):
        c = cable_base(i)
        for j in range(3):
            dy[c + CABLE_Q + j] = 0.0
        b = quad_base(P.n, i)
        for j in range(9):
            dy[b + QUAD_R + j] = 0.0
    _quadrotor_and_rotor_rates(y, P, fcmd, dist, dy)
    if fcmd.shape[1] > 4:  # the true rotors (plant.actuator_errors): their rates over the nominal
        true_rotor_rates(y, P.n, fcmd, dy)


@jit
def group_rates(y, n, dy):
    """Fill the group slots of ``dy`` with the embedded derivatives R' = R hat(Omega) (9) and
    q' = omega x q (13), for integrators that treat R and q as plain vectors."""
    R0 = load33(y, SLOT_R0)
    W = load3(y, SLOT_W0)
    _store_R_hat(dy, SLOT_R0, R0, W)
    for i in range(n):
        c = cable_base(i)
        store3(dy, c + CABLE_Q, cross(load3(y, c + CABLE_W), load3(y, c + CABLE_Q)))
        b = quad_base(n, i)
        _store_R_hat(dy, b + QUAD_R, load33(y, b + QUAD_R), load3(y, b + QUAD_W))


@jit(inline="always")
def _store_R_hat(dy, k, R, W):
    """dy[k:k+9] = R hat(W) (row-major): row r of R hat(W) is (row r of R) x W."""
    for r in range(3):
        a0, a1, a2 = R[3 * r], R[3 * r + 1], R[3 * r + 2]
        dy[k + 3 * r + 0] = a1 * W[2] - a2 * W[1]
        dy[k + 3 * r + 1] = a2 * W[0] - a0 * W[2]
        dy[k + 3 * r + 2] = a0 * W[1] - a1 * W[0]
