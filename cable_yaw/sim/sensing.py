"""Sensing errors (``docs/MODEL.md`` §19.2): white noise plus a random-walk bias on what the
controllers read, applied to the measured copy of the state at every controller sample.

Per axis of a channel, at sample k = 1, 2, ... (period dt, s: that of the layer that reads the
channel, the cooperative layer's for the payload and the cables, the attitude layer's for the
quadrotors' attitudes and rates):

    b_k = b_{k-1} + K sqrt(dt) xi_k,   b_0 = 0      (bias random walk, K in unit/sqrt(s))
    e_k = b_k + (N / sqrt(dt)) eta_k               (white noise of density N in unit/sqrt(Hz))

xi, eta independent N(0, 1) (:mod:`cable_yaw.noise`, seeded by ``sensing.seed``), so
E e_k = 0, Var e_k = N^2 / dt + K^2 k dt. How e_k enters (m: measured; all on the state's own
manifold): vectors x_m = x + e (payload position, velocity, body rates, quadrotor body rates);
attitudes R_m = R exp(hat(e)) (body-frame error, payload and quadrotors); the cable direction
q_m = exp(hat(phi)) q with phi = (I - q q^T) e (a rotation about an axis normal to q by |phi|:
the exponential map of S^2); the cable rate omega_m = exp(hat(phi)) (omega + (I - q q^T) e_w) (the
error in the tangent plane of q, carried with q's perturbation so that omega_m stays normal to
q_m); the cable length l_m = l + e (one axis). The length rate and the rotor states are not read by
the controllers and are left as they are.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from cable_yaw._jit import jit
from cable_yaw.config import SensingConfig
from cable_yaw.geometry import add, load3, load33, perp, rotate_left, rotate_right, store3, store33
from cable_yaw.noise import seed_state, standard_normal
from cable_yaw.plant.state import (
    CABLE_L,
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
)
from cable_yaw.validate import fail as _fail
from cable_yaw.validate import positive as _positive

#: (channel, unit of its value) of the payload link, in kernel order
PAYLOAD_CHANNELS = (("payload_position", "m"), ("payload_velocity", "m/s"),
                    ("payload_attitude", "rad"), ("payload_rate", "rad/s"))  # fmt: skip
#: (channel, unit) of each quadrotor link (the quadrotor and its cable), in kernel order
QUAD_CHANNELS = (("quad_attitude", "rad"), ("quad_rate", "rad/s"), ("cable_direction", "rad"),
                 ("cable_rate", "rad/s"), ("cable_length", "m"))  # fmt: skip
# kernel indices of the channels
P_POS, P_VEL, P_ATT, P_RATE = 0, 1, 2, 3
Q_ATT, Q_RATE, C_DIR, C_RATE, C_LEN = 0, 1, 2, 3, 4


class SensingParams(NamedTuple):
    """``on``: any density > 0; per-sample standard deviations (per axis) of the white noise
    ``sig0`` (4,) / ``sigq`` (5,) = N / sqrt(dt) and of the bias increments ``walk0`` / ``walkq``
    = K sqrt(dt), payload / quadrotor channels (:data:`PAYLOAD_CHANNELS`, :data:`QUAD_CHANNELS`);
    ``dt_coop`` the sample period of the payload's and the cables' channels (read by the
    cooperative layer), ``dt_att`` that of the quadrotors' (attitude layer), s; ``seed``."""

    on: bool
    sig0: np.ndarray
    walk0: np.ndarray
    sigq: np.ndarray
    walkq: np.ndarray
    dt_coop: float
    dt_att: float
    seed: int


class SensingData(NamedTuple):
    """Mutable: the biases ``bias0`` (1, 4, 3) and ``biasq`` (n, 5, 3) (units of their channels) and
    the generator stream (``state`` uint64 (1,), ``spare`` (2,))."""

    bias0: np.ndarray
    biasq: np.ndarray
    state: np.ndarray
    spare: np.ndarray


def seed_value(field: str, value: object) -> int:
    """A seed: an integer in [0, 2^63) (one line naming ``field`` otherwise)."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or not 0 <= int(value) < 2**63:
        _fail(field, value, "must be an integer in [0, 2^63)")
    return int(value)


def make_sensing_params(cfg: SensingConfig, dt_coop: float, dt_att: float) -> SensingParams:
    """Validated :class:`SensingParams` for the cooperative and attitude periods (s): every
    density >= 0, noise in unit/sqrt(Hz), bias random walk in unit/sqrt(s)."""
    cfg = cfg or SensingConfig()

    def densities(channels, group: str, per: str) -> np.ndarray:
        block = getattr(cfg, group)
        return np.array([
            _positive(f"sensing.{group}.{c}", getattr(block, c), f"{u}/sqrt({per})", allow_zero=True)
            for c, u in channels
        ])  # fmt: skip

    n0 = densities(PAYLOAD_CHANNELS, "noise_density", "Hz")
    k0 = densities(PAYLOAD_CHANNELS, "bias_walk", "s")
    nq = densities(QUAD_CHANNELS, "noise_density", "Hz")
    kq = densities(QUAD_CHANNELS, "bias_walk", "s")
    seed = seed_value("sensing.seed", cfg.seed)
    on = bool(np.any(n0 > 0) or np.any(k0 > 0) or np.any(nq > 0) or np.any(kq > 0))
    # each channel sampled at the rate of the layer that reads it
    dtq = np.array([dt_att, dt_att, dt_coop, dt_coop, dt_coop])
    r0, rq = math.sqrt(dt_coop), np.sqrt(dtq)
    return SensingParams(on, n0 / r0, k0 * r0, nq / rq, kq * rq, float(dt_coop), float(dt_att), seed)


def make_sensing_data(SP: SensingParams, n: int) -> SensingData:
    """Zero biases and the stream seeded with ``SP.seed``."""
    return SensingData(np.zeros((1, 4, 3)), np.zeros((n, 5, 3)), seed_state(SP.seed), np.zeros(2))


@jit(inline="always")
def _error(bias, r, c, sig, walk, dim, state, spare):
    """One sample's error e_k = b_k + sig eta_k on ``dim`` (1 or 3) axes of channel ``c`` of
    link ``r``; its bias ``bias[r, c]`` is advanced in place by walk xi_k first (draws only for
    nonzero terms: the bias random walk's three, then the noise's three)."""
    if walk != 0.0:
        for j in range(dim):
            bias[r, c, j] += walk * standard_normal(state, spare)
    e0, e1, e2 = 0.0, 0.0, 0.0
    if sig != 0.0:
        e0 = sig * standard_normal(state, spare)
        if dim == 3:
            e1 = sig * standard_normal(state, spare)
            e2 = sig * standard_normal(state, spare)
    return (bias[r, c, 0] + e0, bias[r, c, 1] + e1, bias[r, c, 2] + e2)


@jit(inline="always")
def _on(sig, walk, c):
    return sig[c] != 0.0 or walk[c] != 0.0


@jit
def perturb_cooperative(ym, n, SP, SD):
    """One sample of the errors of what the cooperative layer reads (the payload's, then cable
    0..n-1's channels), applied to the measured state ``ym`` (18 + 24n,) in place; a channel whose
    densities are both 0 is left exact and draws nothing."""
    for c in range(4):
        if not _on(SP.sig0, SP.walk0, c):
            continue
        e = _error(SD.bias0, 0, c, SP.sig0[c], SP.walk0[c], 3, SD.state, SD.spare)
        if c == P_ATT:
            store33(ym, SLOT_R0, rotate_right(load33(ym, SLOT_R0), e))
        else:
            off = SLOT_X0 if c == P_POS else SLOT_V0 if c == P_VEL else SLOT_W0
            for j in range(3):
                ym[off + j] += e[j]
    sig, walk, B = SP.sigq, SP.walkq, SD.biasq
    for i in range(n):
        cb = cable_base(i)
        q = load3(ym, cb + CABLE_Q)
        w = load3(ym, cb + CABLE_W)
        dir_on = _on(sig, walk, C_DIR)
        phi = (0.0, 0.0, 0.0)
        if dir_on:
            phi = perp(q, _error(B, i, C_DIR, sig[C_DIR], walk[C_DIR], 3, SD.state, SD.spare))
            store3(ym, cb + CABLE_Q, rotate_left(phi, q))
        if _on(sig, walk, C_RATE):
            w = add(w, perp(q, _error(B, i, C_RATE, sig[C_RATE], walk[C_RATE], 3, SD.state, SD.spare)))
        if dir_on:  # carried with q's perturbation: omega_m stays normal to q_m
            w = rotate_left(phi, w)
        store3(ym, cb + CABLE_W, w)
        if _on(sig, walk, C_LEN):
            ym[cb + CABLE_L] += _error(B, i, C_LEN, sig[C_LEN], walk[C_LEN], 1, SD.state, SD.spare)[0]


@jit
def perturb_attitude(ym, n, SP, SD):
    """One sample of the errors of what the attitude layer reads (quadrotor 0..n-1's R_i,
    Omega_i), applied to ``ym`` in place."""
    sig, walk, B = SP.sigq, SP.walkq, SD.biasq
    for i in range(n):
        b = quad_base(n, i)
        if _on(sig, walk, Q_ATT):
            e = _error(B, i, Q_ATT, sig[Q_ATT], walk[Q_ATT], 3, SD.state, SD.spare)
            store33(ym, b + QUAD_R, rotate_right(load33(ym, b + QUAD_R), e))
        if _on(sig, walk, Q_RATE):
            e = _error(B, i, Q_RATE, sig[Q_RATE], walk[Q_RATE], 3, SD.state, SD.spare)
            for j in range(3):
                ym[b + QUAD_W + j] += e[j]
