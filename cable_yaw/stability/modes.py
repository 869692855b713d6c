"""Modes of a linearised loop named in physical terms (``docs/STABILITY.md`` §4).

The participation of a right eigenvector v (dim,) in a named group of local coordinates
(:attr:`~cable_yaw.stability.state_vector.Layout.groups`: "payload rotation about body y",
"cable 2 swing", "Q3 yaw", "estimator x0", ...) is its energy fraction sum_{j in group} |v_j|^2 /
|v|^2. The coordinates are SI (m, rad, m/s, rad/s, N), unscaled: the fractions compare
magnitudes of one unit system, a convention and not an invariant.
"""

from __future__ import annotations

import math

import numpy as np

from cable_yaw.stability.linearise import Spectrum
from cable_yaw.stability.state_vector import Layout

MIN_SHARE = 0.05  # groups below 5 % of a mode's energy are not listed
MAX_GROUPS = 4


def participation(v: np.ndarray, layout: Layout) -> dict[str, float]:
    """Energy fraction of each group in the eigenvector ``v`` (dim,), largest first, those of at
    least :data:`MIN_SHARE` (at least one)."""
    e = np.abs(v) ** 2
    e = e / e.sum()
    shares: dict[str, float] = {}
    for g, x in zip(layout.groups, e, strict=True):
        shares[g] = shares.get(g, 0.0) + float(x)
    ranked = sorted(shares.items(), key=lambda kv: -kv[1])
    kept = [kv for kv in ranked if kv[1] >= MIN_SHARE][:MAX_GROUPS] or ranked[:1]
    return dict(kept)


def describe_modes(spec: Spectrum, layout: Layout, count: int = 8) -> list[dict]:
    """The ``count`` least stable modes (one of each complex-conjugate pair): eigenvalue [re, im],
    |lambda|, growth rate (1/s; None for lambda = 0), frequency (Hz), participation."""
    out = []
    for k, lam in enumerate(spec.eigenvalues):
        if lam.imag < -1e-12 * max(abs(lam), 1e-300):
            continue
        g = float(spec.growth[k])
        out.append({
            "eigenvalue": [float(lam.real), float(lam.imag)],
            "modulus": float(abs(lam)),
            "growth_rate_per_s": g if math.isfinite(g) else None,
            "frequency_hz": float(spec.frequency[k]),
            "participation": participation(spec.vectors[:, k], layout),
        })  # fmt: skip
        if len(out) == count:
            break
    return out


def participation_text(shares: dict[str, float]) -> str:
    """'payload rotation about body y 71 %, cable 2 swing 18 %'."""
    return ", ".join(f"{g} {100 * s:.0f} %" for g, s in shares.items())
