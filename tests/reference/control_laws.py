"""Plain-numpy transcriptions of the control laws ("test oracle" for the compiled controllers).

Written from the signed specification (``docs/MODEL.md`` §4.5 (M1), §5-§9, §11.4 and the readings
of §15/§16), independently of the kernels: this module imports nothing from ``cable_yaw``. Vectors
are numpy arrays (3,), matrices (3, 3), per-cable quantities (n, 3); the laws are written with
matrices (hat maps, projections q q^T, block-diagonal rotations) rather than the kernels'
cross-product tuples, so that a transcription error in one is unlikely to repeat in the other.

Conventions (§1): inertial frame with e3 down (gravity +g e3); R maps body -> inertial; hat(a) b =
a x b; q_i points from quadrotor i down to its attachment point; u_i = -f_i R_i e3. SI units.
Readings are passed as the config strings of ``cable_yaw.config`` (e.g. ``"inertia_scaled"``).
"""

from __future__ import annotations

import numpy as np

E3 = np.array([0.0, 0.0, 1.0])
I3 = np.eye(3)


# ------------------------------------------------------------------------------------------------
# SO(3) / S2 basics
# ------------------------------------------------------------------------------------------------


def hat(a: np.ndarray) -> np.ndarray:
    """hat(a) (3, 3) with hat(a) b = a x b."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def vee(S: np.ndarray) -> np.ndarray:
    """vee of a skew-symmetric (3, 3): vee(hat(a)) = a."""
    return np.array([S[2, 1], S[0, 2], S[1, 0]])


def log_so3(R: np.ndarray) -> np.ndarray:
    """Rotation vector theta (3,) with exp(hat(theta)) = R, |theta| < pi. The angle from atan2 of
    (sin, cos) and theta = phi / sin(phi) * vee(R - R^T) / 2 through numpy's sinc, exact at 0."""
    w = vee(R - R.T)  # = 2 sin(phi) * axis
    phi = np.arctan2(0.5 * np.linalg.norm(w), 0.5 * (np.trace(R) - 1.0))
    return 0.5 * w / np.sinc(phi / np.pi)


def proj_par(q: np.ndarray) -> np.ndarray:
    """q q^T (projection on the unit vector q)."""
    return np.outer(q, q)


def dirty_derivative(prev: np.ndarray, increment: np.ndarray, tau_f: float, dt: float) -> np.ndarray:
    """§5.6: D_k = (tau_f D_{k-1} + (x_k - x_{k-1})) / (tau_f + dt)."""
    return (tau_f * prev + increment) / (tau_f + dt)


# ------------------------------------------------------------------------------------------------
# §5.1 payload virtual inputs
# ------------------------------------------------------------------------------------------------


def parallel_disturbances(q: np.ndarray, est_xi: np.ndarray, reading: str) -> np.ndarray:
    """Delta-bar_par,xi (n, 3) = q_i q_i^T Delta-bar_xi ("projected", Q8) or Delta-bar_xi ("full")."""
    if reading == "projected":
        return np.array([proj_par(qi) @ di for qi, di in zip(q, est_xi, strict=True)])
    assert reading == "full", reading
    return np.array(est_xi, dtype=float)


def payload_position_errors(x0, v0, x0d, v0d):
    """(25): e_x0 = x0 - x0d, e_xdot0 = v0 - v0d (inertial)."""
    return np.asarray(x0) - x0d, np.asarray(v0) - v0d


def payload_force(x0, v0, x0d, v0d, a0d, est_x0, q, est_xi, m0, g, kx0, kv0, reading="projected"):
    """(26): F_d = m0 (-k_x0 e - k_xdot0 edot + xddot0d - g e3) - Delta-bar_x0 - sum Delta-bar_par,xi."""
    ex, ev = payload_position_errors(x0, v0, x0d, v0d)
    par = parallel_disturbances(q, est_xi, reading)
    return m0 * (-kx0 * ex - kv0 * ev + a0d - g * E3) - est_x0 - par.sum(axis=0)


def attitude_errors(R, Rd, W, Wd):
    """(27)/(62): e_R = vee(Rd^T R - R^T Rd)/2, e_W = W - R^T Rd Wd (body of R); also R^T Rd Wd."""
    eR = 0.5 * vee(Rd.T @ R - R.T @ Rd)
    Wr = R.T @ Rd @ Wd
    return eR, W - Wr, Wr


def payload_pd_gains(kR0, kW0, reading):
    """The diagonal PD gains of (28) under ``payload_att_gains`` (Q1, §14.2): "moment" and
    "inertia_scaled" use Table 4 as given; "per_axis" cuts the rod-axis (body y) gains 10x."""
    kR, kW = np.array(kR0, dtype=float), np.array(kW0, dtype=float)
    if reading == "per_axis":
        kR[1] /= 10.0
        kW[1] /= 10.0
    return np.diag(kR), np.diag(kW)


def payload_moment(
    R0, W0, R0d, W0d, W0d_dot, J0, kR0, kW0, est_R0, rho, q, est_xi, gains_reading, par_reading="projected"
):
    """(28), payload body: M_d = M_fb + (R0^T R0d W0d)^ J0 (R0^T R0d W0d) + J0 R0^T R0d W0d_dot
    - Delta-bar_R0 - sum hat(rho_i) R0^T Delta-bar_par,xi, with M_fb = -K_R e_R - K_W e_W
    ("moment", "per_axis") or J0 (-K_R e_R - K_W e_W) ("inertia_scaled", Q1)."""
    eR, eW, Wr = attitude_errors(R0, R0d, W0, W0d)
    KR, KW = payload_pd_gains(kR0, kW0, gains_reading)
    fb = -KR @ eR - KW @ eW
    if gains_reading == "inertia_scaled":
        fb = J0 @ fb
    else:
        assert gains_reading in ("moment", "per_axis"), gains_reading
    ff = hat(Wr) @ J0 @ Wr + J0 @ R0.T @ R0d @ W0d_dot
    par = parallel_disturbances(q, est_xi, par_reading)
    dist = sum(hat(r) @ R0.T @ d for r, d in zip(rho, par, strict=True))
    return fb + ff - est_R0 - dist


# ------------------------------------------------------------------------------------------------
# §5.2 load distribution
# ------------------------------------------------------------------------------------------------


def distribution_matrix(rho: np.ndarray) -> np.ndarray:
    """P of (30), (6, 3n): [I3 ... I3; hat(rho_1) ... hat(rho_n)]."""
    return np.vstack([np.hstack([I3] * len(rho)), np.hstack([hat(r) for r in rho])])


def load_distribution(rho, R0, Fd, Md):
    """(32): [mu_d,1; ...; mu_d,n] = blkdiag(R0, ..., R0) P^T (P P^T)^-1 [R0^T F_d; M_d], (n, 3)."""
    n = len(rho)
    P = distribution_matrix(rho)
    body = P.T @ np.linalg.solve(P @ P.T, np.concatenate([R0.T @ Fd, Md]))
    return (np.kron(np.eye(n), R0) @ body).reshape(n, 3)


def desired_cable_directions(mu_d):
    """(33): q_d,i = -mu_d,i / |mu_d,i| (n, 3)."""
    return -mu_d / np.linalg.norm(mu_d, axis=1, keepdims=True)


def actual_cable_forces(mu_d, q):
    """(34): mu_i = q_i q_i^T mu_d,i (n, 3)."""
    return np.array([proj_par(qi) @ m for qi, m in zip(q, mu_d, strict=True)])


# ------------------------------------------------------------------------------------------------
# §5.3 (36) accelerations, (35) parallel part
# ------------------------------------------------------------------------------------------------


def predicted_payload_accelerations(mu, rho, R0, W0, m0, J0):
    """(36), A-pred (Q11): xddot0 - g e3 := sum mu_j / m0 and
    Omegadot0 := J0^-1 (sum hat(rho_j) R0^T mu_j - W0 x J0 W0). Returns (xddot0 - g e3, Omegadot0)."""
    acc = mu.sum(axis=0) / m0
    moment = sum(hat(r) @ R0.T @ m for r, m in zip(rho, mu, strict=True))
    return acc, np.linalg.solve(J0, moment - hat(W0) @ J0 @ W0)


def attachment_acceleration(acc0, R0, W0, W0dot, rho_i):
    """(36): a_i = (xddot0 - g e3) + R0 hat(W0)^2 rho_i - R0 hat(rho_i) Omegadot0 (inertial)."""
    return acc0 + R0 @ hat(W0) @ hat(W0) @ rho_i - R0 @ hat(rho_i) @ W0dot


def parallel_part(mu_i, q, w, a, m, l0):
    """(35): u_par,i = mu_i + m_i l0 |omega_i|^2 q_i + m_i q_i q_i^T a_i."""
    return mu_i + m * l0 * (w @ w) * q + m * proj_par(q) @ a


# ------------------------------------------------------------------------------------------------
# §5.6 desired cable rate, §5.4 perpendicular part
# ------------------------------------------------------------------------------------------------


def cable_rate_feedforward(reading, qd, first, prev, R0d, W0d, W0d_dot, tau_f, dt):
    """§5.6: (qd_dot, omega_d, omega_d_dot) of one cable.

    "fd": qd_dot = D[q_d], omega_d = q_d x qd_dot, omega_d_dot = D[omega_d] (D the dirty derivative,
    zero on the first call); ``prev`` holds the previous sample: dict with qd, qd_dot, wd, wd_dot.
    "rot": q_d fixed in the desired payload frame: qd_dot = R0d hat(W0d) R0d^T q_d, omega_d =
    q_d x qd_dot, qd_ddot = R0d (hat(W0d_dot) + hat(W0d)^2) R0d^T q_d, omega_d_dot = q_d x qd_ddot.
    "zero": all zero.
    """
    z = np.zeros(3)
    if reading == "fd":
        if first:
            return z, z, z
        qd_dot = dirty_derivative(prev["qd_dot"], qd - prev["qd"], tau_f, dt)
        wd = hat(qd) @ qd_dot
        return qd_dot, wd, dirty_derivative(prev["wd_dot"], wd - prev["wd"], tau_f, dt)
    if reading == "rot":
        qd_dot = R0d @ hat(W0d) @ R0d.T @ qd
        qd_ddot = R0d @ (hat(W0d_dot) + hat(W0d) @ hat(W0d)) @ R0d.T @ qd
        return qd_dot, hat(qd) @ qd_dot, hat(qd) @ qd_ddot
    assert reading == "zero", reading
    return z, z, z


def cable_errors(q, w, qd, wd):
    """(38): e_q = q_d x q, e_omega = omega + hat(q)^2 omega_d (inertial)."""
    Q = hat(q)
    return hat(qd) @ q, w + Q @ Q @ wd


def perpendicular_part(q, w, qd, wd, wd_dot, a, est_xi_i, m, l0, kq, kw):
    """(37): u_perp = m l0 hat(q) [-k_q e_q - k_w e_w - (q . omega_d) qdot - hat(q)^2 omega_d_dot]
    - m hat(q)^2 a + hat(q)^2 Delta-bar_xi, with qdot = omega x q."""
    Q = hat(q)
    eq, ew = cable_errors(q, w, qd, wd)
    qdot = hat(w) @ q
    inner = -kq * eq - kw * ew - (q @ wd) * qdot - Q @ Q @ wd_dot
    return m * l0 * Q @ inner - m * Q @ Q @ a + Q @ Q @ est_xi_i


# ------------------------------------------------------------------------------------------------
# §11.4 heading, §6 desired attitude, §8.1 attitude feed-forward
# ------------------------------------------------------------------------------------------------


def heading_command(tau, tau0, R0d, x_i, V_i, min_distance, b1d_prev):
    """§11.4: before tau0 b1d = (cos psi0d, sin psi0d, 0), psi0d the yaw of R0d; from tau0 on the
    horizontal unit vector from x_i to V_i (x, y), the previous command held closer than min_distance."""
    if tau < tau0:
        psi = np.arctan2(R0d[1, 0], R0d[0, 0])
        return np.array([np.cos(psi), np.sin(psi), 0.0])
    d = (I3 - np.outer(E3, E3)) @ (np.array([V_i[0], V_i[1], 0.0]) - x_i)
    if np.linalg.norm(d) < min_distance:
        return np.array(b1d_prev, dtype=float)
    return d / np.linalg.norm(d)


def desired_attitude(u, b1d):
    """(40)-(42): b3d = -u/|u|; b1c = -b3d x (b3d x b1d)/|b3d x b1d|; R_d = [b1c, b3d x b1c, b3d]."""
    b3d = -u / np.linalg.norm(u)
    B = hat(b3d)
    b1c = -B @ B @ b1d / np.linalg.norm(B @ b1d)
    return b3d, b1c, np.column_stack([b1c, B @ b1c, b3d])


def attitude_feedforward(reading, first, yaw_switch, b3d, Rd, prev, tau_f, dt):
    """§8.1: (b3d_dot, b3d_ddot, Omega_d, Omega_d_dot). "fd": b3d_dot = D[b3d], b3d_ddot = D[b3d_dot],
    Omega_d = D with the increment log(R_d,k-1^T R_d,k) (= LP[log(.)/dt]), Omega_d_dot = D[Omega_d];
    Omega_d and its derivative restart at 0 at the yaw switch; all zero on the first call and for
    "zero". ``prev``: dict with b3d, b3d_dot, b3d_ddot, Rd (3, 3), Wd, Wd_dot."""
    z = np.zeros(3)
    if reading == "zero" or first:
        assert reading in ("fd", "zero"), reading
        return z, z, z, z
    b3d_dot = dirty_derivative(prev["b3d_dot"], b3d - prev["b3d"], tau_f, dt)
    b3d_ddot = dirty_derivative(prev["b3d_ddot"], b3d_dot - prev["b3d_dot"], tau_f, dt)
    if yaw_switch:
        return b3d_dot, b3d_ddot, z, z
    Wd = dirty_derivative(prev["Wd"], log_so3(prev["Rd"].T @ Rd), tau_f, dt)
    return b3d_dot, b3d_ddot, Wd, dirty_derivative(prev["Wd_dot"], Wd - prev["Wd"], tau_f, dt)


# ------------------------------------------------------------------------------------------------
# §7 estimators (forward Euler)
# ------------------------------------------------------------------------------------------------


def estimator_rates(
    ex, ev, eR0, eW0, q, eq, ew, rho, R0, m0, m, l0, hx0, cx0, hR0, cR0, hxi, cq, x0_scaling="over_m0"
):
    """(43)-(45): d/dt of (Delta-bar_x0, Delta-bar_R0, Delta-bar_xi (n, 3)).

    (43) (h_x0/m0)(edot + c_x0 e) ("over_m0", Q9) or h_x0 m0 (...) ("times_m0"); (44) h_R0 (e_W0 +
    c_R0 e_R0); (45) h_xi q q^T [(edot + c_x0 e)/m0 - R0 hat(rho_i)(e_W0 + c_R0 e_R0)]
    + h_xi/(m_i l0) hat(q_i)(e_w,i + c_q e_q,i).
    """
    gain = hx0 / m0 if x0_scaling == "over_m0" else hx0 * m0
    assert x0_scaling in ("over_m0", "times_m0"), x0_scaling
    s_x, s_R = ev + cx0 * ex, eW0 + cR0 * eR0
    d_xi = np.array(
        [
            hxi * proj_par(q[i]) @ (s_x / m0 - R0 @ hat(rho[i]) @ s_R)
            + hxi / (m[i] * l0) * hat(q[i]) @ (ew[i] + cq * eq[i])
            for i in range(len(q))
        ]
    )
    return gain * s_x, hR0 * s_R, d_xi


# ------------------------------------------------------------------------------------------------
# §8 DYGC, §9 GC
# ------------------------------------------------------------------------------------------------


def dygc_moment(R, W, J, b3d, b3d_dot, b3d_ddot, b1c, Rd, Wd, Wd_dot, eI, g):
    """(46)-(55): body moment M (3,) and the integrands d/dt (e_I1, e_I2, e_Iy).

    ``g``: dict of kb, kwb, kIb, cIb, ky, kwy, kIy, cIy. J1 = J[0, 0], J3 = J[2, 2] (Q15).
    """
    b1, b2, b3 = R[:, 0], R[:, 1], R[:, 2]
    J1, J3 = J[0, 0], J[2, 2]
    w12 = W[0] * b1 + W[1] * b2  # (46)
    w12d, w12d_dot = hat(b3d) @ b3d_dot, hat(b3d) @ b3d_ddot  # (47)
    B3 = hat(b3)
    eb, ewb = hat(b3d) @ b3, w12 + B3 @ B3 @ w12d  # (48)
    b3dot = R @ hat(W) @ E3
    tau = (
        -g["kb"] * eb
        - g["kwb"] * ewb
        - g["kIb"] * eI[0] * b1
        - g["kIb"] * eI[1] * b2
        - J1 * (b3 @ w12d) * b3dot
        - J1 * B3 @ B3 @ w12d_dot
    )  # (50)
    M1 = b1 @ tau + J3 * W[2] * W[1]  # (51)
    M2 = b2 @ tau - J3 * W[2] * W[0]
    w3d = b3 @ Rd @ Wd  # (52)
    ey, ewy = -b2 @ b1c, W[2] - w3d  # (53)
    w3d_dot = b3 @ Rd @ Wd_dot + b3dot @ Rd @ Wd
    M3 = -g["ky"] * ey - g["kwy"] * ewy - g["kIy"] * eI[2] + J3 * w3d_dot  # (55)
    s = ewb + g["cIb"] * eb  # (49), (54)
    return np.array([M1, M2, M3]), np.array([s @ b1, s @ b2, ewy + g["cIy"] * ey])


def gc_moment(R, W, J, Rd, Wd, Wd_dot, eI, g, weight="scalar"):
    """(61)-(63): M = -K_R e_R - K_W e_W - K_I e_I + (R^T Rd Wd)^ J (R^T Rd Wd) + J R^T Rd Wd_dot
    and the integrand e_W + c e_R of (62), c = c_Ib ("scalar", Q14) or diag(c_Ib, c_Ib, c_Iy)."""
    eR, eW, Wr = attitude_errors(R, Rd, W, Wd)
    KR = np.diag([g["kb"], g["kb"], g["ky"]])
    KW = np.diag([g["kwb"], g["kwb"], g["kwy"]])
    KI = np.diag([g["kIb"], g["kIb"], g["kIy"]])
    M = -KR @ eR - KW @ eW - KI @ eI + hat(Wr) @ J @ Wr + J @ R.T @ Rd @ Wd_dot
    c = np.diag([g["cIb"]] * 3) if weight == "scalar" else np.diag([g["cIb"], g["cIb"], g["cIy"]])
    assert weight in ("scalar", "separated"), weight
    return M, eW + c @ eR


# ------------------------------------------------------------------------------------------------
# §4.5 mixer and allocation (M1)
# ------------------------------------------------------------------------------------------------


def mixer(lever: float, c_tau: float) -> np.ndarray:
    """A of (23), (4, 4): [f, M1, M2, M3] = A [f1, f2, f3, f4]."""
    s, c = lever, c_tau
    return np.array([[1, 1, 1, 1], [-s, -s, s, s], [s, -s, -s, s], [-c, c, -c, c]], dtype=float)


def allocate(f, M, lever, c_tau, f_max, mode):
    """(M1): rotor commands (4,) and the yaw moment they produce.

    "clip": clip(A^-1 [f; M], 0, f_max). "yaw_last": base = A^-1 [f, M1, M2, 0], d = A^-1 [0, 0, 0, M3];
    alpha = the largest value in [0, 1] for which no rotor of base + alpha d leaves [0, f_max] (or
    goes further out where base already lies outside); then clip.
    """
    A = mixer(lever, c_tau)
    if mode == "clip":
        raw = np.linalg.solve(A, np.r_[f, M])
    else:
        assert mode == "yaw_last", mode
        base = np.linalg.solve(A, np.r_[f, M[0], M[1], 0.0])
        d = np.linalg.solve(A, np.r_[0.0, 0.0, 0.0, M[2]])
        alpha = 1.0
        for bj, dj in zip(base, d, strict=True):
            if dj > 0:
                alpha = min(alpha, (max(f_max, bj) - bj) / dj)
            elif dj < 0:
                alpha = min(alpha, (min(0.0, bj) - bj) / dj)
        raw = base + alpha * d
    out = np.clip(raw, 0.0, f_max)
    return out, (A @ out)[3]


# ------------------------------------------------------------------------------------------------
# One cooperative update (§5-§7, §8.1, §11.4) composed from the laws above
# ------------------------------------------------------------------------------------------------


def cooperative_layer(
    s, ref, prm, gains, readings, mem, tau, tau0, first, yaw_switch, dt, tau_f, oracle=None
):
    """One cooperative update: every output the layer holds for the attitude layer, and the
    forward-Euler step of the estimators.

    ``s``: x0, v0, R0 (3, 3), W0, q, w (n, 3), l (n,). ``ref``: x0d, v0d, a0d, R0d (3, 3), W0d, W0d_dot
    (payload reference, §11). ``prm``: m0, J0 (3, 3), m (n,), rho (n, 3), l0, g, viewpoints (n, 2),
    min_distance. ``gains``: Table 4 entries by name (kR0, kW0 3-lists). ``readings``: the config
    strings payload_att_gains, parallel_disturbance, accel_source, cable_ff, att_ff,
    estimator_x0_scaling, viewpoint_from. ``mem``: the previous samples (est_x0, est_R0, est_xi,
    qd, qd_dot, wd, wd_dot, b1d, b3d, b3d_dot, b3d_ddot, Rd (n, 3, 3), Wd, Wd_dot). ``oracle``:
    (xddot0, Omegadot0) of the plant, for accel_source = "oracle". Returns a dict of the outputs
    (same names as ``mem`` for the updated values) and the intermediate quantities.
    """
    g, rd = gains, readings
    n = len(s["q"])
    R0, W0, q, w = s["R0"], s["W0"], s["q"], s["w"]
    m, rho, l0, J0, m0 = prm["m"], prm["rho"], prm["l0"], prm["J0"], prm["m0"]
    ex, ev = payload_position_errors(s["x0"], s["v0"], ref["x0d"], ref["v0d"])
    Fd = payload_force(
        s["x0"],
        s["v0"],
        ref["x0d"],
        ref["v0d"],
        ref["a0d"],
        mem["est_x0"],
        q,
        mem["est_xi"],
        m0,
        prm["g"],
        g["kx0"],
        g["kv0"],
        rd["parallel_disturbance"],
    )
    Md = payload_moment(
        R0,
        W0,
        ref["R0d"],
        ref["W0d"],
        ref["W0d_dot"],
        J0,
        g["kR0"],
        g["kW0"],
        mem["est_R0"],
        rho,
        q,
        mem["est_xi"],
        rd["payload_att_gains"],
        rd["parallel_disturbance"],
    )
    mu_d = load_distribution(rho, R0, Fd, Md)
    qd = desired_cable_directions(mu_d)
    mu = actual_cable_forces(mu_d, q)
    if rd["accel_source"] == "oracle":
        acc0, W0dot = oracle[0] - prm["g"] * E3, oracle[1]
    else:
        assert rd["accel_source"] == "pred", rd["accel_source"]
        acc0, W0dot = predicted_payload_accelerations(mu, rho, R0, W0, m0, J0)
    eR0, eW0, _ = attitude_errors(R0, ref["R0d"], W0, ref["W0d"])
    out = {
        k: []
        for k in (
            "a",
            "u_par",
            "u_perp",
            "u",
            "qd_dot",
            "wd",
            "wd_dot",
            "eq",
            "ew",
            "b1d",
            "b3d",
            "b1c",
            "Rd",
            "b3d_dot",
            "b3d_ddot",
            "Wd",
            "Wd_dot",
        )
    }
    for i in range(n):
        a = attachment_acceleration(acc0, R0, W0, W0dot, rho[i])
        u_par = parallel_part(mu[i], q[i], w[i], a, m[i], l0)
        prev = {
            k: mem[k][i]
            for k in ("qd", "qd_dot", "wd", "wd_dot", "b3d", "b3d_dot", "b3d_ddot", "Rd", "Wd", "Wd_dot")
        }
        qd_dot, wd, wd_dot = cable_rate_feedforward(
            rd["cable_ff"], qd[i], first, prev, ref["R0d"], ref["W0d"], ref["W0d_dot"], tau_f, dt
        )
        u_perp = perpendicular_part(
            q[i], w[i], qd[i], wd, wd_dot, a, mem["est_xi"][i], m[i], l0, g["kq"], g["kw"]
        )
        u = u_par + u_perp  # (39)
        eq, ew = cable_errors(q[i], w[i], qd[i], wd)
        if rd["viewpoint_from"] == "actual":  # (8): x_i = x0 + R0 rho_i - l_i q_i
            x_i = s["x0"] + R0 @ rho[i] - s["l"][i] * q[i]
        else:
            assert rd["viewpoint_from"] == "desired", rd["viewpoint_from"]
            x_i = ref["x0d"] + ref["R0d"] @ rho[i] - l0 * qd[i]
        b1d = heading_command(
            tau, tau0, ref["R0d"], x_i, prm["viewpoints"][i], prm["min_distance"], mem["b1d"][i]
        )
        b3d, b1c, Rd = desired_attitude(u, b1d)
        b3d_dot, b3d_ddot, Wd, Wd_dot = attitude_feedforward(
            rd["att_ff"], first, yaw_switch, b3d, Rd, prev, tau_f, dt
        )
        for k, v in (
            ("a", a),
            ("u_par", u_par),
            ("u_perp", u_perp),
            ("u", u),
            ("qd_dot", qd_dot),
            ("wd", wd),
            ("wd_dot", wd_dot),
            ("eq", eq),
            ("ew", ew),
            ("b1d", b1d),
            ("b3d", b3d),
            ("b1c", b1c),
            ("Rd", Rd),
            ("b3d_dot", b3d_dot),
            ("b3d_ddot", b3d_ddot),
            ("Wd", Wd),
            ("Wd_dot", Wd_dot),
        ):
            out[k].append(v)
    out = {k: np.array(v) for k, v in out.items()}
    r_x0, r_R0, r_xi = estimator_rates(
        ex,
        ev,
        eR0,
        eW0,
        q,
        out["eq"],
        out["ew"],
        rho,
        R0,
        m0,
        m,
        l0,
        g["hx0"],
        g["cx0"],
        g["hR0"],
        g["cR0"],
        g["hxi"],
        g["cq"],
        rd["estimator_x0_scaling"],
    )
    out.update(
        Fd=Fd,
        Md=Md,
        mu_d=mu_d,
        mu=mu,
        qd=qd,
        acc0=acc0,
        W0dot=W0dot,
        err=np.linalg.norm(ex),
        est_x0=mem["est_x0"] + dt * r_x0,
        est_R0=mem["est_R0"] + dt * r_R0,
        est_xi=mem["est_xi"] + dt * r_xi,
    )
    return out
