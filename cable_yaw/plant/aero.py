"""Aerodynamic forces on the plant: wind drag (W1)-(W3) and rotor downwash on the rod (D1)-(D6)
(``docs/MODEL.md`` §17; issue 12, effects 4 and 5).

Both depend on the state (the bodies' velocities, the quadrotors' positions, attitudes and
thrusts), so they are evaluated in every RK stage from the stage state, with the wind velocity
held over the plant step like the disturbances (59). :func:`with_aero` is the integrator's hook:
with :data:`~cable_yaw.airflow.AERO_OFF` it returns the disturbance input untouched (the plant
is then the one of §4, bit for bit); otherwise it returns the disturbance plus the aerodynamic
wrench, in the layout of the disturbance input (n + 1, 6) of :mod:`cable_yaw.plant.dynamics`.

The terms array (n + 3, 3) holds: row 0 the wind drag on the payload (inertial, N); row 1 the
downwash force on the payload (inertial, N); row 2 the downwash moment about the payload's centre
(payload body, N m); row 3 + i the wind drag on quadrotor i (inertial, N).
"""

from __future__ import annotations

import math

from cable_yaw._jit import jit
from cable_yaw.geometry import add, col, cross, dot, load33, matTvec, matvec, norm, perp, row3, scale, sub
from cable_yaw.plant.state import QUAD_R, cable_state, payload_state, quad_base, rotor_base

TERM_PAYLOAD_DRAG, TERM_DOWNWASH_FORCE, TERM_DOWNWASH_MOMENT, TERM_QUAD0 = 0, 1, 2, 3
E2_BODY = (0.0, 1.0, 0.0)  # the rod's axis in the payload body frame


@jit(inline="always")
def quadratic_drag(rho, cd, area, v_rel):
    """(W1) F = 1/2 rho C_d A |v_rel| v_rel (N, along v_rel = air velocity - body velocity, m/s);
    rho kg/m^3, A m^2."""
    return scale(0.5 * rho * cd * area * norm(v_rel), v_rel)


@jit(inline="always")
def quad_velocity(y, P, i):
    """(8) x_i' = v0 + R0 (Omega0 x rho_i) - l_i' q_i - l_i omega_i x q_i, inertial m/s."""
    x0, v0, R0, W0v = payload_state(y)
    q, w, l, ld = cable_state(y, i)
    return sub(sub(add(v0, matvec(R0, cross(W0v, row3(P.rho, i)))), scale(ld, q)), scale(l, cross(w, q)))


@jit(inline="always")
def quad_position(y, P, i):
    """(8) x_i = x0 + R0 rho_i - l_i q_i, inertial m."""
    x0, v0, R0, W0v = payload_state(y)
    q, w, l, ld = cable_state(y, i)
    return sub(add(x0, matvec(R0, row3(P.rho, i))), scale(l, q))


@jit
def wind_drag(y, P, wind, terms):
    """(W2) payload: the crossflow drag of the rod, 1/2 rho C_d (L w) |v_n| v_n with v_n the part
    of (wind - v0) normal to the rod's axis R0 e2 (no moment: the wind is uniform and the drag
    acts at the centre); (W3) quadrotor i: 1/2 rho C_dq A_q |wind - x_i'| (wind - x_i').
    ``wind`` (3,) inertial m/s; writes rows 0 and 3.. of ``terms``."""
    A = P.aero
    x0, v0, R0, W0v = payload_state(y)
    F0 = quadratic_drag(A.rho, A.cd0, A.length0 * A.width0, perp(col(R0, 1), sub(wind, v0)))
    for j in range(3):
        terms[TERM_PAYLOAD_DRAG, j] = F0[j]
    for i in range(P.n):
        Fq = quadratic_drag(A.rho, A.cdq, A.areaq, sub(wind, quad_velocity(y, P, i)))
        for j in range(3):
            terms[TERM_QUAD0 + i, j] = Fq[j]


@jit(inline="always")
def jet(f, A, z):
    """(D1)-(D3): the top-hat jet of a quadrotor of thrust f (N) at z m below its disc plane:
    v_h = sqrt(f / (2 rho A_disc)) (momentum theory, hover), the fully contracted slipstream
    r_inf = sqrt(A_disc / (2 pi)) at 2 v_h, then r(z) = r_inf + spread z and V(z) = 2 v_h r_inf /
    r(z) (momentum flux f conserved). Returns (r m, V m/s)."""
    vh = math.sqrt(max(f, 0.0) / (2.0 * A.rho * A.disc_area))
    r_inf = math.sqrt(A.disc_area / (2.0 * math.pi))
    r = r_inf + A.spread * z
    return r, 2.0 * vh * r_inf / r


@jit
def downwash_on_rod(y, P, terms):
    """(D4)-(D6): each quadrotor's jet (axis from x_i along b3,i = R_i e3, downwards) on the rod
    (axis x0 + s R0 e2, |s| <= L/2). At the rod's point s* closest to the jet axis, z* below the
    disc, at distance d* from the axis: inside the jet (z* > 0, d* < r(z*)) the rod's axis
    crosses the jet's section over s* +- sqrt(r^2 - d*^2) / sin(angle(rod, jet)), clipped to the
    rod. On that segment (length ds, centre s_m) the drag 1/2 rho C_d (w ds) |v_n| v_n of the jet
    velocity V(z*) b3,i relative to the rod's point s_m, normal to the rod's axis, acts at s_m:
    force (inertial) and moment s_m e2 x R0^T F (payload body). A rod parallel to the jet (end-on)
    feels nothing. Writes rows 1 and 2 of ``terms``."""
    A = P.aero
    n = P.n
    x0, v0, R0, W0v = payload_state(y)
    a = col(R0, 1)
    half = 0.5 * A.length0
    F = (0.0, 0.0, 0.0)
    M = (0.0, 0.0, 0.0)
    for i in range(n):
        r = rotor_base(n, i)
        f = y[r] + y[r + 1] + y[r + 2] + y[r + 3]
        d = col(load33(y, quad_base(n, i) + QUAD_R), 2)
        w0 = sub(x0, quad_position(y, P, i))
        b = dot(a, d)
        sin2 = 1.0 - b * b
        if f <= 0.0 or sin2 < 1e-12:
            continue
        s = (b * dot(d, w0) - dot(a, w0)) / sin2  # closest points of the two axes
        z = dot(d, w0) + b * s
        if z <= 0.0:
            continue
        rj, V = jet(f, A, z)
        dist = norm(sub(add(w0, scale(s, a)), scale(z, d)))
        if dist >= rj:
            continue
        c = math.sqrt((rj * rj - dist * dist) / sin2)
        s1 = max(s - c, -half)
        s2 = min(s + c, half)
        if s2 <= s1:
            continue
        sm = 0.5 * (s1 + s2)
        rb = scale(sm, E2_BODY)
        v_pt = add(v0, matvec(R0, cross(W0v, rb)))
        Fi = quadratic_drag(A.rho, A.cd0, A.width0 * (s2 - s1), perp(a, sub(scale(V, d), v_pt)))
        F = add(F, Fi)
        M = add(M, cross(rb, matTvec(R0, Fi)))
    for j in range(3):
        terms[TERM_DOWNWASH_FORCE, j] = F[j]
        terms[TERM_DOWNWASH_MOMENT, j] = M[j]


@jit
def aero_terms(y, P, wind, terms):
    """Fill ``terms`` (n + 3, 3) (module docstring) at state ``y`` with the wind ``wind`` (3,)."""
    for r in range(terms.shape[0]):
        for j in range(3):
            terms[r, j] = 0.0
    if P.aero.wind:
        wind_drag(y, P, wind, terms)
    if P.aero.downwash:
        downwash_on_rod(y, P, terms)


@jit
def with_aero(y, P, aero, dist, wind, terms, out):
    """The disturbance input the plant sees at state ``y``: ``dist`` itself without aerodynamic
    effects (``aero`` = P.aero is None: numba prunes the rest at compile time, so the plant
    without them compiles none of it); else ``out`` (n + 1, 6) <- dist plus the aerodynamic
    wrench (payload: wind drag + downwash force, downwash moment; quadrotor i: its wind drag)."""
    if aero is None:
        return dist
    aero_terms(y, P, wind, terms)
    for r in range(dist.shape[0]):
        for j in range(6):
            out[r, j] = dist[r, j]
    for j in range(3):
        out[0, j] += terms[TERM_PAYLOAD_DRAG, j] + terms[TERM_DOWNWASH_FORCE, j]
        out[0, 3 + j] += terms[TERM_DOWNWASH_MOMENT, j]
        for i in range(P.n):
            out[1 + i, j] += terms[TERM_QUAD0 + i, j]
    return out


@jit
def hold_wind(A, s, wind):
    """``wind`` (3,) <- row s of the wind table (the last row after its end); nothing without
    wind (``A`` = P.aero None, pruned at compile time, or its wind off)."""
    if A is None:
        return
    if not A.wind:
        return
    k = min(s, A.table.shape[0] - 1)
    for j in range(3):
        wind[j] = A.table[k, j]
