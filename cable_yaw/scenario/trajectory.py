"""Desired payload trajectory: preparatory phase and figure-eight (``docs/MODEL.md`` §11.1-§11.3).

Time axes (§11.1): ``tau`` is the simulation clock (s since the start of the ascent); ``t = tau - tau0``
is measured from the start of the second lap, ``tau0 = ascent + hover + accel + T`` (42 s slow,
32 s fast). Frames: everything here is inertial, e3 points down, so the altitude h0 is z = -h0.

Phases of §11.3 (defaults in brackets):

======================  =========================  ==============================================
phase                   tau interval               x0d(tau)
======================  =========================  ==============================================
P0 ascent               [0, ascent) [0, 5)         (x_s, B, -h0 S7(tau / ascent))
P1 hover                [ascent, tau_accel) [5,10) (x_s, B, -h0)
P2 acceleration         [tau_accel, tau_lap1)      smooth: x_s + v_e T_a I7(s) + j_ex T_b^3 B3(b),
                        [10, 22)                   B + a_ey T_b^2 B2(b), -h0;  literal: uniform accel.
P3 lap 1 / P4 laps >=2  [tau_lap1, ...)            figure-eight (56)/(57) at t = tau - tau0
======================  =========================  ==============================================

Every derivative is analytic (no finite differences): the smooth preparation is C^3, so the payload
attitude feed-forward (58), which needs the jerk, is continuous; the literal one is C^1.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from cable_yaw._jit import jit, jit_alloc
from cable_yaw.config import PREP_MODES, TrajectoryConfig
from cable_yaw.params import _choice, _fail, _positive

PREP_SMOOTH = 0  # C^3 preparatory phase (reading, default)
PREP_LITERAL = 1  # uniform acceleration, C^1 (the paper's words)

HEADING_MIN_SPEED = 1e-6  # m/s: below this horizontal speed the payload heading (58) is 0, rates 0


class TrajParams(NamedTuple):
    """Parameters of the desired payload trajectory (§11.2, §11.3). SI units (m, s, rad/s).

    Inputs: ``T`` period, ``A``/``B`` x/y amplitudes, ``h0`` altitude (z = -h0), ``prep``
    (:data:`PREP_SMOOTH` | :data:`PREP_LITERAL`), ``ascent_time``, ``hover_time``, ``T_a``
    acceleration time, ``T_b`` end-blend time. Derived: ``omega2 = 2 pi / T``, ``omega1 = 2 omega2``,
    ``v_e = A omega1`` (lap entry speed), ``a_ey = -B omega2^2`` and ``j_ex = -A omega1^3`` (lap entry
    acceleration and jerk), ``x_s = -v_e T_a / 2`` (start of the straight line), ``tau_accel`` = start
    of P2, ``tau_lap1`` = start of lap 1, ``tau0 = tau_lap1 + T`` (start of lap 2, the yaw switch).
    """

    T: float
    A: float
    B: float
    h0: float
    prep: int
    ascent_time: float
    hover_time: float
    T_a: float
    T_b: float
    omega1: float
    omega2: float
    v_e: float
    a_ey: float
    j_ex: float
    x_s: float
    tau_accel: float
    tau_lap1: float
    tau0: float


def make_traj_params(cfg: TrajectoryConfig | None = None) -> TrajParams:
    """Validated :class:`TrajParams` from a :class:`TrajectoryConfig` (defaults: slow (56))."""
    cfg = cfg or TrajectoryConfig()
    T = _positive("traj.period", cfg.period, "s")
    A = _positive("traj.amplitude_x", cfg.amplitude_x, "m")
    B = _positive("traj.amplitude_y", cfg.amplitude_y, "m")
    h0 = _positive("traj.altitude", cfg.altitude, "m")
    prep = _choice("traj.prep", cfg.prep, PREP_MODES)
    ascent = _positive("traj.ascent_time", cfg.ascent_time, "s")
    hover = _positive("traj.hover_time", cfg.hover_time, "s")
    T_a = _positive("traj.accel_time", cfg.accel_time, "s")
    T_b = _positive("traj.blend_time", cfg.blend_time, "s")
    if T_b > T_a:
        _fail("traj.blend_time", cfg.blend_time, f"must be <= traj.accel_time = {T_a!r} (s)")
    omega2 = 2.0 * math.pi / T
    omega1 = 2.0 * omega2
    v_e = A * omega1
    tau_accel = ascent + hover
    tau_lap1 = tau_accel + T_a
    return TrajParams(
        T=T,
        A=A,
        B=B,
        h0=h0,
        prep=int(prep),
        ascent_time=ascent,
        hover_time=hover,
        T_a=T_a,
        T_b=T_b,
        omega1=omega1,
        omega2=omega2,
        v_e=v_e,
        a_ey=-B * omega2 * omega2,
        j_ex=-A * omega1**3,
        x_s=-0.5 * v_e * T_a,
        tau_accel=tau_accel,
        tau_lap1=tau_lap1,
        tau0=tau_lap1 + T,
    )


@jit(inline="always")
def t_of_tau(tau, TP):
    """Lap time t = tau - tau0 (s), t = 0 at the start of the second lap (§11.1)."""
    return tau - TP.tau0


@jit(inline="always")
def _poly48(c4, c5, c6, c7, c8, s):
    """p(s) = c4 s^4 + ... + c8 s^8 and its first three derivatives in s (Horner form).

    All of S7, I7, B2, B3 of §11.3 have this form, hence zero 1st-3rd derivatives at s = 0.
    """
    p0 = s**4 * (c4 + s * (c5 + s * (c6 + s * (c7 + s * c8))))
    p1 = s**3 * (4.0 * c4 + s * (5.0 * c5 + s * (6.0 * c6 + s * (7.0 * c7 + s * 8.0 * c8))))
    p2 = s * s * (12.0 * c4 + s * (20.0 * c5 + s * (30.0 * c6 + s * (42.0 * c7 + s * 56.0 * c8))))
    p3 = s * (24.0 * c4 + s * (60.0 * c5 + s * (120.0 * c6 + s * (210.0 * c7 + s * 336.0 * c8))))
    return p0, p1, p2, p3


@jit
def payload_reference(tau, TP):
    """Desired payload position, velocity, acceleration and jerk at simulation time ``tau`` (s).

    §11.3 phase table, figure-eight (56)/(57) of §11.2: x = A sin(omega1 t), y = B cos(omega2 t),
    z = -h0 with t = tau - tau0. Inertial frame, e3 down. Returns four 3-tuples (m, m/s, m/s^2,
    m/s^3). Before tau = 0 the start state (x_s, B, 0) at rest is returned.
    """
    zero = (0.0, 0.0, 0.0)
    if tau >= TP.tau_lap1:  # P3, P4: figure-eight
        t = tau - TP.tau0
        w1 = TP.omega1
        w2 = TP.omega2
        s1 = math.sin(w1 * t)
        c1 = math.cos(w1 * t)
        s2 = math.sin(w2 * t)
        c2 = math.cos(w2 * t)
        Aw1 = TP.A * w1
        Bw2 = TP.B * w2
        x = (TP.A * s1, TP.B * c2, -TP.h0)
        v = (Aw1 * c1, -Bw2 * s2, 0.0)
        a = (-Aw1 * w1 * s1, -Bw2 * w2 * c2, 0.0)
        j = (-Aw1 * w1 * w1 * c1, Bw2 * w2 * w2 * s2, 0.0)
        return x, v, a, j
    if tau >= TP.tau_accel:  # P2: straight line along +e1 at y = B
        if TP.prep == PREP_LITERAL:
            acc = TP.v_e / TP.T_a
            s = tau - TP.tau_accel
            return (TP.x_s + 0.5 * acc * s * s, TP.B, -TP.h0), (acc * s, 0.0, 0.0), (acc, 0.0, 0.0), zero
        T_a = TP.T_a
        T_b = TP.T_b
        sig = (tau - TP.tau_accel) / T_a
        beta = max((tau - (TP.tau_lap1 - T_b)) / T_b, 0.0)  # < 1 here since tau < tau_lap1
        i0, i1, i2, i3 = _poly48(0.0, 7.0, -14.0, 10.0, -2.5, sig)  # I7
        b20, b21, b22, b23 = _poly48(2.5, -7.0, 6.5, -2.0, 0.0, beta)  # B2
        b30, b31, b32, b33 = _poly48(-1.0 / 6.0, 0.5, -0.5, 1.0 / 6.0, 0.0, beta)  # B3
        cx = TP.v_e * T_a
        cbx = TP.j_ex * T_b**3
        cby = TP.a_ey * T_b**2
        x = (TP.x_s + cx * i0 + cbx * b30, TP.B + cby * b20, -TP.h0)
        v = (cx * i1 / T_a + cbx * b31 / T_b, cby * b21 / T_b, 0.0)
        a = (cx * i2 / T_a**2 + cbx * b32 / T_b**2, cby * b22 / T_b**2, 0.0)
        j = (cx * i3 / T_a**3 + cbx * b33 / T_b**3, cby * b23 / T_b**3, 0.0)
        return x, v, a, j
    if tau >= TP.ascent_time:  # P1: hover
        return (TP.x_s, TP.B, -TP.h0), zero, zero, zero
    # P0: vertical ascent with the septic smoothstep S7
    ta = TP.ascent_time
    s0, s1, s2, s3 = _poly48(35.0, -84.0, 70.0, -20.0, 0.0, max(tau, 0.0) / ta)
    h = -TP.h0
    return (
        (TP.x_s, TP.B, h * s0),
        (0.0, 0.0, h * s1 / ta),
        (0.0, 0.0, h * s2 / ta**2),
        (0.0, 0.0, h * s3 / ta**3),
    )


@jit(inline="always")
def payload_heading(v, a, j):
    """Payload heading (58) and its analytic rates from the desired v, a, j (inertial 3-tuples).

    psi = atan2(vy, vx) (rad, from e1 towards e2), psidot = N / D (rad/s),
    psiddot = (Ndot D - N Ddot) / D^2 (rad/s^2), N = vx ay - vy ax, D = vx^2 + vy^2,
    Ndot = vx jy - vy jx, Ddot = 2 (vx ax + vy ay). Returns (0, 0, 0) when sqrt(D) < 1e-6 m/s.
    """
    D = v[0] * v[0] + v[1] * v[1]
    if math.sqrt(D) < HEADING_MIN_SPEED:
        return 0.0, 0.0, 0.0
    N = v[0] * a[1] - v[1] * a[0]
    Ndot = v[0] * j[1] - v[1] * j[0]
    Ddot = 2.0 * (v[0] * a[0] + v[1] * a[1])
    return math.atan2(v[1], v[0]), N / D, (Ndot * D - N * Ddot) / (D * D)


@jit
def payload_attitude_reference(tau, TP):
    """Desired payload attitude (58) at ``tau`` (s): ``(R0d, Omega0d, Omega0d_dot)``.

    R0d = R_z(psi) = [v_hat, e3 x v_hat, e3] (row-major 9-tuple, payload body -> inertial; identity
    while the payload is not moving horizontally); Omega0d = (0, 0, psidot) rad/s and
    Omega0d_dot = (0, 0, psiddot) rad/s^2 in the payload body frame (= desired frame, whose third
    axis is e3).
    """
    _, v, a, j = payload_reference(tau, TP)
    psi, psidot, psiddot = payload_heading(v, a, j)
    c = math.cos(psi)
    s = math.sin(psi)
    R0d = (c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
    return R0d, (0.0, 0.0, psidot), (0.0, 0.0, psiddot)


@jit_alloc
def sample_payload_reference(taus, TP):
    """:func:`payload_reference` at each time of the float array ``taus`` (K,) s, for analysis,
    plots and tests (allocates; not for the per-step path). Returns four (K, 3) arrays x, v, a, j."""
    K = taus.shape[0]
    X = np.empty((K, 3))
    V = np.empty((K, 3))
    Acc = np.empty((K, 3))
    J = np.empty((K, 3))
    for k in range(K):
        x, v, a, j = payload_reference(taus[k], TP)
        for c in range(3):
            X[k, c] = x[c]
            V[k, c] = v[c]
            Acc[k, c] = a[c]
            J[k, c] = j[c]
    return X, V, Acc, J
