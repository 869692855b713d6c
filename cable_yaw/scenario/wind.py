"""Mean wind and Dryden turbulence, MIL-F-8785C / MIL-HDBK-1797 low-altitude form (``docs/MODEL.md``
§17.2; issue 12, effect 4), tabled before the loop at the plant rate.

The turbulence is a frozen field flown through at the airspeed V: three independent components
along the turbulence axes u (the horizontal mean-wind direction; inertial x when there is none),
v = e3 x u (horizontal) and w = e3 (down), each white noise through its forming filter

(W6)  H_u(s) = sigma_u sqrt(2 L_u / (pi V)) / (1 + (L_u / V) s),
      H_v(s) = sigma_v sqrt(L_v / (pi V)) (1 + sqrt(3) (L_v / V) s) / (1 + (L_v / V) s)^2, H_w alike,

whose squared gains are the one-sided Dryden spectra Phi(omega) (rad/s) of variance sigma^2 when
the noise has unit one-sided density (two-sided intensity pi). The filters are discretised exactly
(the state's transition and its noise covariance over one step h, Van Loan's method; no method
error: the table's samples have the continuous process's distribution) and start in their
stationary distribution. The noise is numpy's PCG64 seeded with ``wind.seed``: the table is the
same, bit for bit, in any process.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from cable_yaw import registry as R
from cable_yaw._jit import jit
from cable_yaw.airflow import make_aero_params
from cable_yaw.config import DownwashConfig, WindConfig
from cable_yaw.params import PlantParams
from cable_yaw.validate import choice, fail, positive

FT = 0.3048  # m
KNOT = 1852.0 / 3600.0  # m/s
H_LOW_MAX = 1000.0 * FT  # m: the low-altitude model's range (h < 1000 ft)
#: W20 (m/s, wind speed at 6.096 m = 20 ft) of the MIL-F-8785C low-altitude turbulence classes
W20_BY_CLASS = {"none": 0.0, "light": 15.0 * KNOT, "moderate": 30.0 * KNOT, "severe": 45.0 * KNOT}
NOISE_INTENSITY = math.pi  # two-sided white-noise intensity giving unit one-sided density (rad/s)


class WindParams(NamedTuple):
    """``mean`` (3,) inertial m/s; ``sigma`` (3,) m/s and ``L`` (3,) m of the u, v, w components;
    ``V`` m/s the airspeed of the frozen-field forms; ``axes`` (3, 3) columns u, v, w (inertial);
    ``seed``; ``enabled``; ``turbulence`` the class's registry id (``wind.turbulence``)."""

    enabled: bool
    mean: np.ndarray
    sigma: np.ndarray
    L: np.ndarray
    V: float
    axes: np.ndarray
    seed: int
    turbulence: int


def mil_low_altitude(h: float, w20: float) -> tuple[np.ndarray, np.ndarray]:
    """(W4), (W5): MIL-F-8785C (1980) and MIL-HDBK-1797 continuous turbulence, low altitude, h < 1000 ft,
    in SI with h_ft = h / 0.3048 and a = 0.177 + 0.000823 h_ft:
    L_w = h, L_u = L_v = h / a^1.2 (m); sigma_w = 0.1 W20, sigma_u = sigma_v = sigma_w / a^0.4 (m/s).
    Returns (sigma (3,), L (3,)) for u, v, w."""
    a = 0.177 + 0.000823 * (h / FT)
    L_uv = h / a**1.2
    s_w = 0.1 * w20
    s_uv = s_w / a**0.4
    return np.array([s_uv, s_uv, s_w]), np.array([L_uv, L_uv, h])


def _vector(field: str, value: Any, allowed: str, ok) -> np.ndarray:
    try:
        v = np.array(value, dtype=float)
    except (TypeError, ValueError):
        fail(field, value, allowed)
    if v.shape != (3,) or not np.all(np.isfinite(v)) or not ok(v):
        fail(field, value, allowed)
    return v


def turbulence_axes(mean: np.ndarray) -> np.ndarray:
    """(3, 3) columns u, v, w: u the unit horizontal mean-wind direction (e1 when the horizontal
    mean wind is below 1e-9 m/s), v = e3 x u, w = e3 (inertial, e3 down)."""
    hx, hy = float(mean[0]), float(mean[1])
    s = math.hypot(hx, hy)
    u = np.array([hx / s, hy / s, 0.0]) if s > 1e-9 else np.array([1.0, 0.0, 0.0])
    return np.stack([u, np.array([-u[1], u[0], 0.0]), np.array([0.0, 0.0, 1.0])], axis=1)


def make_wind_params(cfg: WindConfig | None = None) -> WindParams:
    """Validated :class:`WindParams` from a :class:`WindConfig` (ParameterError naming the field)."""
    cfg = cfg or WindConfig()
    if not isinstance(cfg.enabled, bool | np.bool_):
        fail("wind.enabled", cfg.enabled, "must be true or false")
    mean = _vector(
        "wind.mean", cfg.mean, "must be 3 finite numbers [x, y, z] (inertial, m/s)", lambda v: True
    )
    cls = choice("wind.turbulence", cfg.turbulence, R.TURBULENCE)
    w20 = W20_BY_CLASS[next(o.name for o in R.TURBULENCE if o.id == cls)]
    if cfg.w20 is not None:
        w20 = positive("wind.w20", cfg.w20, "m/s", allow_zero=True)
    alt = positive("wind.altitude", cfg.altitude, "m")
    if alt >= H_LOW_MAX:
        fail(
            "wind.altitude",
            cfg.altitude,
            f"must lie in (0, {H_LOW_MAX:g}) m (the low-altitude model, < 1000 ft)",
        )
    h_min = positive("wind.min_altitude", cfg.min_altitude, "m")
    V = max(
        float(np.linalg.norm(mean))
        + positive("wind.vehicle_speed", cfg.vehicle_speed, "m/s", allow_zero=True),
        positive("wind.min_airspeed", cfg.min_airspeed, "m/s"),
    )
    sigma, L = mil_low_altitude(max(alt, h_min), w20)
    if cfg.sigma is not None:
        sigma = _vector(
            "wind.sigma", cfg.sigma, "must be 3 finite numbers >= 0 [u, v, w] (m/s)", lambda v: np.all(v >= 0)
        )
    if cfg.scale_lengths is not None:
        L = _vector(
            "wind.scale_lengths",
            cfg.scale_lengths,
            "must be 3 finite numbers > 0 [u, v, w] (m)",
            lambda v: np.all(v > 0),
        )
    seed = cfg.seed
    if isinstance(seed, bool | np.bool_) or not isinstance(seed, int | np.integer) or not 0 <= seed < 2**63:
        fail("wind.seed", seed, "must be an integer in [0, 2^63)")
    return WindParams(bool(cfg.enabled), mean, sigma, L, V, turbulence_axes(mean), int(seed), cls)


def dryden_psd(omega: np.ndarray, sigma: float, L: float, V: float, first_order: bool) -> np.ndarray:
    """(W7) the one-sided Dryden spectrum (m^2/s^2 per rad/s) at omega (rad/s):
    u: sigma^2 (2 L / (pi V)) / (1 + (L omega / V)^2);
    v, w: sigma^2 (L / (pi V)) (1 + 3 (L omega / V)^2) / (1 + (L omega / V)^2)^2."""
    x2 = (L * np.asarray(omega) / V) ** 2
    if first_order:
        return sigma**2 * (2.0 * L / (math.pi * V)) / (1.0 + x2)
    return sigma**2 * (L / (math.pi * V)) * (1.0 + 3.0 * x2) / (1.0 + x2) ** 2


def forming_filter(sigma: float, L: float, V: float, first_order: bool):
    """State-space (A, B, C) of H_u (first order) or H_v, H_w (second order) of (W6), driven by
    the scalar white noise; the output C x is the turbulence velocity (m/s)."""
    T = L / V
    if first_order:
        K = sigma * math.sqrt(2.0 * L / (math.pi * V))
        return np.array([[-1.0 / T]]), np.array([[1.0 / T]]), np.array([K])
    K = sigma * math.sqrt(L / (math.pi * V))
    # K (1 + sqrt3 T s) / (T s + 1)^2 in controllable canonical form
    A = np.array([[0.0, 1.0], [-1.0 / T**2, -2.0 / T]])
    return A, np.array([[0.0], [1.0]]), np.array([K / T**2, K * math.sqrt(3.0) / T])


def discretise(A: np.ndarray, B: np.ndarray, h: float, q: float = NOISE_INTENSITY):
    """Exact zero-order discretisation of x' = A x + B n, E[n(t) n(s)] = q delta(t - s), over h:
    x_{k+1} = Phi x_k + w_k, w_k ~ N(0, Qd), Phi = e^{A h}, Qd = int_0^h e^{A t} B q B^T e^{A^T t} dt
    (Van Loan 1978). Returns (Phi, Qd, P_inf) with P_inf the stationary covariance
    (A P + P A^T + q B B^T = 0)."""
    from scipy.linalg import expm, solve_continuous_lyapunov

    nx = A.shape[0]
    M = np.zeros((2 * nx, 2 * nx))
    M[:nx, :nx] = -A
    M[:nx, nx:] = q * B @ B.T
    M[nx:, nx:] = A.T
    E = expm(M * h)
    Phi = E[nx:, nx:].T
    Qd = Phi @ E[:nx, nx:]
    Pinf = solve_continuous_lyapunov(A, -q * B @ B.T)
    return Phi, 0.5 * (Qd + Qd.T), 0.5 * (Pinf + Pinf.T)


def _factor(Q: np.ndarray) -> np.ndarray:
    """G with G G^T = Q for a symmetric positive semi-definite Q (Cholesky, else eigenvectors)."""
    try:
        return np.linalg.cholesky(Q)
    except np.linalg.LinAlgError:
        lam, U = np.linalg.eigh(Q)
        return U * np.sqrt(np.clip(lam, 0.0, None))


@jit
def _propagate(Phi, G, C, x, eps, tmp, out):
    """out[k] = C x_k, x_{k+1} = Phi x_k + G eps_k for k < len(out); x (nx,) is advanced in place."""
    nx = x.shape[0]
    for k in range(out.shape[0]):
        acc = 0.0
        for a in range(nx):
            acc += C[a] * x[a]
        out[k] = acc
        for a in range(nx):
            v = 0.0
            for b in range(nx):
                v += Phi[a, b] * x[b] + G[a, b] * eps[k, b]
            tmp[a] = v
        for a in range(nx):
            x[a] = tmp[a]


def turbulence(WP: WindParams, h: float, K: int) -> np.ndarray:
    """(K, 3) turbulence velocities (m/s) of the u, v, w components at t = k h, k < K.

    Draws, in this order, from PCG64(seed): for u, v, w in turn the stationary initial state
    (nx normals) then K x nx step normals. A zero sigma gives exact zeros."""
    rng = np.random.Generator(np.random.PCG64(WP.seed))
    out = np.zeros((K, 3))
    for c in range(3):
        A, B, C = forming_filter(float(WP.sigma[c]), float(WP.L[c]), WP.V, first_order=c == 0)
        Phi, Qd, Pinf = discretise(A, B, h)
        x = _factor(Pinf) @ rng.standard_normal(A.shape[0])
        eps = rng.standard_normal((K, A.shape[0]))
        _propagate(Phi, np.ascontiguousarray(_factor(Qd)), C, x, eps, np.zeros(A.shape[0]), out[:, c])
    return out


def wind_table(WP: WindParams, h: float, K: int) -> np.ndarray:
    """(K, 3) the wind velocity (inertial, m/s) held over plant step k: mean + axes (u, v, w)_k.
    Without turbulence (every sigma zero) the single row ``mean`` (held to the end)."""
    if not np.any(WP.sigma > 0.0):
        return WP.mean.reshape(1, 3).copy()
    return WP.mean + turbulence(WP, h, K) @ WP.axes.T


def with_airflow(P: PlantParams, wind: WindConfig, downwash: DownwashConfig, h: float, K: int) -> PlantParams:
    """``P`` with its aerodynamic parameters (:func:`cable_yaw.airflow.make_aero_params`) and, with
    the wind on, the wind table over the K plant steps of length h (s). Validates both groups."""
    WP = make_wind_params(wind)
    A = make_aero_params(wind, downwash)
    if A is not None and A.wind:
        A = A._replace(table=np.ascontiguousarray(wind_table(WP, h, K)))
    return P._replace(aero=A)
