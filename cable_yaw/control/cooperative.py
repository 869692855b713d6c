"""Cooperative layer (``docs/MODEL.md`` §5-§7): payload force and moment, minimum-norm load
distribution, cable tension and direction inputs, desired quadrotor attitudes, estimators.

Runs at the cooperative rate (100 Hz). Reads the plant state y and the references, writes the
held outputs into the :class:`~cable_yaw.control.state.CtrlState` (u_i, b3d_i, b1c_i, R_d,i and
their filtered derivatives), then advances the disturbance estimators by forward Euler.
Frames: inertial unless marked body; units SI.
"""

from __future__ import annotations

import math

from cable_yaw._jit import jit
from cable_yaw.control.feedforward import dirty_derivative3
from cable_yaw.control.heading import heading_command
from cable_yaw.control.params import (
    ACCEL_MEASURED_FD,
    ACCEL_ORACLE,
    ACCEL_PRED_DIST,
    ATT_FF_FD,
    CABLE_FF_FD,
    CABLE_FF_ROT,
    PAYLOAD_GAINS_INERTIA_SCALED,
)
from cable_yaw.geometry import (
    E3,
    add,
    axpy,
    cross,
    dot,
    hat,
    load3,
    log_so3,
    madd,
    matmul,
    matTmul,
    matTvec,
    matvec,
    norm,
    row3,
    row9,
    scale,
    store3,
    store33,
    store_row3,
    store_row9,
    sub,
    transpose,
    vee_skew,
)
from cable_yaw.plant.dynamics import attachment_acceleration
from cable_yaw.plant.state import SLOT_V0, SLOT_W0, cable_direction, cable_length, cable_state, payload_state
from cable_yaw.reference import reference_row


@jit(inline="always")
def _ew(a, b):
    """Elementwise product of two 3-tuples (a diagonal gain times a vector)."""
    return (a[0] * b[0], a[1] * b[1], a[2] * b[2])


@jit(inline="always")
def attitude_errors(R, Rd, W, Wd_body):
    """(27)/(62): e_R = vee(Rd^T R - R^T Rd)/2, e_W = W - R^T Rd Wd (body of R). 9-tuples R, Rd;
    Wd_body is the desired rate in the body of Rd. Returns (e_R, e_W, R^T Rd Wd)."""
    RtRd = matTmul(R, Rd)
    eR = vee_skew(transpose(RtRd))  # vee((Rd^T R - R^T Rd)/2) = vee_skew(Rd^T R)
    Wr = matvec(RtRd, Wd_body)
    return eR, sub(W, Wr), Wr


@jit(inline="always")
def desired_attitude(u, b1d):
    """(40)-(42): b3d = -u/|u|, b1c = -b3d x (b3d x b1d)/|b3d x b1d|, R_d = [b1c, b3d x b1c, b3d]."""
    b3d = scale(-1.0 / norm(u), u)
    c = cross(b3d, b1d)
    b1c = scale(-1.0 / norm(c), cross(b3d, c))
    b2c = cross(b3d, b1c)
    Rd = (b1c[0], b2c[0], b3d[0], b1c[1], b2c[1], b3d[1], b1c[2], b2c[2], b3d[2])
    return b3d, b1c, Rd


@jit
def cooperative_update(tau, y, P, C, TP, HP, CS, dy_last, k):
    """One cooperative update at simulation time ``tau`` (s) from plant state ``y``.

    ``TP`` is the :class:`~cable_yaw.reference.ReferenceTable` (``TP.tau0``: the yaw switch) and
    ``k`` its row at ``tau``: x0d, v0d, a0d, R0d, Omega0d, Omega0d' of the trajectory (§11, (58)).

    ``dy_last`` (18 + 24n,) is the plant's derivative at the start of the last step: its
    xddot0 and Omegadot0 slots are the accelerations used with ``accel_source = oracle``.
    Returns |e_x0| (m) for the divergence check.
    """
    n = P.n
    first = CS.flags[0] == 0.0
    x0, v0, R0, W0v = payload_state(y)

    # references (§11), evaluated by the trajectory before the loop
    x0d, v0d, a0d, R0d, W0d, W0d_dot = reference_row(TP, k)
    store3(CS.x0d, 0, x0d)
    store3(CS.v0d, 0, v0d)
    store33(CS.R0d, 0, R0d)

    # (25)-(26): payload force
    ex = sub(x0, x0d)
    ev = sub(v0, v0d)
    est_x0 = load3(CS.est_x0, 0)
    est_R0 = load3(CS.est_R0, 0)
    sum_par = (0.0, 0.0, 0.0)  # sum of the parallel parts of the quad disturbance estimates
    sum_par_moment = (0.0, 0.0, 0.0)  # sum rho_i x R0^T (those), body
    for i in range(n):
        q = cable_direction(y, i)
        d = row3(CS.est_xi, i)
        dpar = scale(dot(q, d), q) if C.parallel_projected else d
        sum_par = add(sum_par, dpar)
        sum_par_moment = add(sum_par_moment, cross(row3(P.rho, i), matTvec(R0, dpar)))
    acc_cmd = add(add(scale(-C.kx0, ex), scale(-C.kv0, ev)), sub(a0d, scale(P.g, E3)))
    Fd = sub(sub(scale(P.m0, acc_cmd), est_x0), sum_par)

    # (27)-(28): payload moment (body)
    eR0, eW0, Wr = attitude_errors(R0, R0d, W0v, W0d)
    fb = add(scale(-1.0, _ew(C.kR0, eR0)), scale(-1.0, _ew(C.kW0, eW0)))
    if C.payload_gains == PAYLOAD_GAINS_INERTIA_SCALED:  # Q1 reading: M_fb = J0 (-kR e_R - kW e_W)
        fb = matvec(P.J0, fb)
    ff = add(cross(Wr, matvec(P.J0, Wr)), matvec(P.J0, matvec(matTmul(R0, R0d), W0d_dot)))
    Md = sub(sub(add(fb, ff), est_R0), sum_par_moment)
    store3(CS.Fd, 0, Fd)
    store3(CS.Md, 0, Md)

    # (29)-(32): minimum-norm load distribution in the payload body frame
    Fb = matTvec(R0, Fd)
    rhs6 = (Fb[0], Fb[1], Fb[2], Md[0], Md[1], Md[2])

    # (36): a_i needs the payload accelerations; A-pred (default) from the distributed forces
    sum_mu = (0.0, 0.0, 0.0)
    sum_mu_moment = (0.0, 0.0, 0.0)
    for i in range(n):
        mu_d = _distributed(C.Pdag, rhs6, i, R0)
        q = cable_direction(y, i)
        mu = scale(dot(mu_d, q), q)  # (34)
        sum_mu = add(sum_mu, mu)
        sum_mu_moment = add(sum_mu_moment, cross(row3(P.rho, i), matTvec(R0, mu)))
    if C.accel_source == ACCEL_ORACLE:
        acc0 = sub(load3(dy_last, SLOT_V0), scale(P.g, E3))
        Wdot0 = load3(dy_last, SLOT_W0)
    elif C.accel_source == ACCEL_PRED_DIST:  # Q11 option: the estimates added to the prediction
        acc0 = scale(1.0 / P.m0, add(add(sum_mu, est_x0), sum_par))
        Wdot0 = matvec(
            P.J0inv, sub(add(add(sum_mu_moment, est_R0), sum_par_moment), cross(W0v, matvec(P.J0, W0v)))
        )
    elif C.accel_source == ACCEL_MEASURED_FD:  # A-fd: filtered differences of the measured v0, W0
        if first:
            xdd0 = (0.0, 0.0, 0.0)
            Wdot0 = (0.0, 0.0, 0.0)
        else:
            xdd0 = dirty_derivative3(row3(CS.accel_fd, 2), sub(v0, row3(CS.accel_fd, 0)), C.tau_f, C.dt_coop)
            Wdot0 = dirty_derivative3(
                row3(CS.accel_fd, 3), sub(W0v, row3(CS.accel_fd, 1)), C.tau_f, C.dt_coop
            )
        store_row3(CS.accel_fd, 0, v0)
        store_row3(CS.accel_fd, 1, W0v)
        store_row3(CS.accel_fd, 2, xdd0)
        store_row3(CS.accel_fd, 3, Wdot0)
        acc0 = sub(xdd0, scale(P.g, E3))
    else:  # ACCEL_PRED (A-pred, Lee's closed-loop values)
        acc0 = scale(1.0 / P.m0, sum_mu)
        Wdot0 = matvec(P.J0inv, sub(sum_mu_moment, cross(W0v, matvec(P.J0, W0v))))

    yaw_switch = tau >= TP.tau0 and CS.flags[1] == 0.0
    if yaw_switch:
        CS.flags[1] = 1.0
    psi0d = math.atan2(R0d[3], R0d[0])
    dt, tf = C.dt_coop, C.tau_f

    for i in range(n):
        q, w, _, _ = cable_state(y, i)
        m = P.m[i]
        rho = row3(P.rho, i)
        mu_d = _distributed(C.Pdag, rhs6, i, R0)
        qd = scale(-1.0 / norm(mu_d), mu_d)  # (33)
        mu = scale(dot(mu_d, q), q)  # (34)
        a = attachment_acceleration(acc0, R0, W0v, Wdot0, rho)  # (36)
        # (35): parallel (tension) part
        u_par = add(add(mu, scale(m * P.l0 * dot(w, w), q)), scale(m * dot(q, a), q))

        # §5.6: desired cable rate and its derivative (CS.qd, CS.b3d and CS.Rd still hold the
        # previous sample here: the differentiators' memories; they are overwritten below)
        if C.cable_ff == CABLE_FF_FD:
            if first:
                qd_dot = (0.0, 0.0, 0.0)
            else:
                qd_dot = dirty_derivative3(row3(CS.qd_dot, i), sub(qd, row3(CS.qd, i)), tf, dt)
            wd = cross(qd, qd_dot)
            wd_dot = (
                (0.0, 0.0, 0.0)
                if first
                else dirty_derivative3(row3(CS.wd_dot, i), sub(wd, row3(CS.wd, i)), tf, dt)
            )
        elif C.cable_ff == CABLE_FF_ROT:
            Wh = hat(W0d)
            Rq = matTvec(R0d, qd)
            qd_dot = matvec(R0d, matvec(Wh, Rq))
            wd = cross(qd, qd_dot)
            qd_ddot = matvec(R0d, matvec(madd(hat(W0d_dot), matmul(Wh, Wh)), Rq))
            wd_dot = cross(qd, qd_ddot)
        else:
            qd_dot = (0.0, 0.0, 0.0)
            wd = (0.0, 0.0, 0.0)
            wd_dot = (0.0, 0.0, 0.0)
        store_row3(CS.qd, i, qd)
        store_row3(CS.qd_dot, i, qd_dot)
        store_row3(CS.wd, i, wd)
        store_row3(CS.wd_dot, i, wd_dot)

        # (37)-(38): perpendicular (direction) part
        eq = cross(qd, q)
        ew = add(w, cross(q, cross(q, wd)))
        qdot = cross(w, q)
        inner = add(add(scale(-C.kq, eq), scale(-C.kw, ew)), scale(-dot(q, wd), qdot))
        inner = sub(inner, cross(q, cross(q, wd_dot)))
        d_i = row3(CS.est_xi, i)
        u_perp = sub(scale(m * P.l0, cross(q, inner)), scale(m, cross(q, cross(q, a))))
        u_perp = add(u_perp, cross(q, cross(q, d_i)))
        u = add(u_par, u_perp)  # (39)
        store_row3(CS.u, i, u)

        # §11.4 heading, (40)-(42) desired attitude
        if HP.viewpoint_from == 0:
            xi = sub(add(x0, matvec(R0, rho)), scale(cable_length(y, i), q))  # (8)
        else:
            xi = sub(add(x0d, matvec(R0d, rho)), scale(P.l0, qd))
        b1d = heading_command(tau, TP.tau0, psi0d, xi, i, HP, row3(CS.b1d, i))
        b3d, b1c, Rd = desired_attitude(u, b1d)
        store_row3(CS.b1d, i, b1d)
        store_row3(CS.b1c, i, b1c)

        # §8.1: derivatives of b3d and R_d by filtered finite differences
        if C.att_ff == ATT_FF_FD and not first:
            b3d_dot = dirty_derivative3(row3(CS.b3d_dot, i), sub(b3d, row3(CS.b3d, i)), tf, dt)
            b3d_ddot = dirty_derivative3(row3(CS.b3d_ddot, i), sub(b3d_dot, row3(CS.b3d_dot, i)), tf, dt)
            if yaw_switch:  # reset the R_d differentiator at the heading step (§8.1)
                Wd = (0.0, 0.0, 0.0)
                Wd_dot = (0.0, 0.0, 0.0)
            else:
                inc = log_so3(matTmul(row9(CS.Rd, i), Rd))
                Wd = dirty_derivative3(row3(CS.Wd, i), inc, tf, dt)
                Wd_dot = dirty_derivative3(row3(CS.Wd_dot, i), sub(Wd, row3(CS.Wd, i)), tf, dt)
        else:
            b3d_dot = (0.0, 0.0, 0.0)
            b3d_ddot = (0.0, 0.0, 0.0)
            Wd = (0.0, 0.0, 0.0)
            Wd_dot = (0.0, 0.0, 0.0)
        store_row3(CS.b3d, i, b3d)
        store_row3(CS.b3d_dot, i, b3d_dot)
        store_row3(CS.b3d_ddot, i, b3d_ddot)
        store_row3(CS.Wd, i, Wd)
        store_row3(CS.Wd_dot, i, Wd_dot)
        store_row9(CS.Rd, i, Rd)

        # (45): quadrotor disturbance estimate, forward Euler
        s_trans = scale(1.0 / P.m0, add(ev, scale(C.cx0, ex)))
        s_rot = add(eW0, scale(C.cR0, eR0))
        par = sub(s_trans, matvec(R0, cross(rho, s_rot)))
        rate = add(
            scale(C.hxi * dot(q, par), q), scale(C.hxi / (m * P.l0), cross(q, add(ew, scale(C.cq, eq))))
        )
        store_row3(CS.est_xi, i, axpy(dt, rate, d_i))

    # (43), (44): payload disturbance estimates
    store3(CS.est_x0, 0, axpy(dt * C.hx0, add(ev, scale(C.cx0, ex)), est_x0))
    store3(CS.est_R0, 0, axpy(dt * C.hR0, add(eW0, scale(C.cR0, eR0)), est_R0))
    CS.flags[0] = 1.0
    err = norm(ex)
    CS.flags[2] = err
    return err


@jit(inline="always")
def _distributed(Pdag, rhs6, i, R0):
    """(32): mu_d,i = R0 (P^dagger [R0^T F_d; M_d])_i, inertial."""
    r = 3 * i
    mb = (
        Pdag[r, 0] * rhs6[0] + Pdag[r, 1] * rhs6[1] + Pdag[r, 2] * rhs6[2]
        + Pdag[r, 3] * rhs6[3] + Pdag[r, 4] * rhs6[4] + Pdag[r, 5] * rhs6[5],
        Pdag[r + 1, 0] * rhs6[0] + Pdag[r + 1, 1] * rhs6[1] + Pdag[r + 1, 2] * rhs6[2]
        + Pdag[r + 1, 3] * rhs6[3] + Pdag[r + 1, 4] * rhs6[4] + Pdag[r + 1, 5] * rhs6[5],
        Pdag[r + 2, 0] * rhs6[0] + Pdag[r + 2, 1] * rhs6[1] + Pdag[r + 2, 2] * rhs6[2]
        + Pdag[r + 2, 3] * rhs6[3] + Pdag[r + 2, 4] * rhs6[4] + Pdag[r + 2, 5] * rhs6[5],
    )  # fmt: skip
    return matvec(R0, mb)
