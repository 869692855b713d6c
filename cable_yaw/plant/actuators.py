"""Rotors: the X mixer (23), its inverse, and the allocation with saturation (M1), §4.5.

Rotor layout producing (23) with thrust -f_j b3: rotor 1 at (+s, +s, 0) body (front-right),
2 at (-s, +s, 0), 3 at (-s, -s, 0), 4 at (+s, -s, 0); rotors 1 and 3 react along -b3.

    [ f  ]   [  1     1     1     1   ] [ f1 ]
    [ M1 ] = [ -s    -s    +s    +s   ] [ f2 ]
    [ M2 ]   [ +s    -s    -s    +s   ] [ f3 ]
    [ M3 ]   [ -c_t  +c_t  -c_t  +c_t ] [ f4 ]

The four rows are mutually orthogonal, so the inverse is A^T diag(1/4, 1/4s^2, 1/4s^2, 1/4c_t^2):
no matrix is stored or inverted in the hot path.
"""

from __future__ import annotations

import numpy as np

from cable_yaw._jit import jit
from cable_yaw.plant.state import rotor_base

ALLOCATION_CLIP = 0  # index in config.ALLOCATIONS; per-rotor clipping to [0, f_max] (paper-literal)
ALLOCATION_YAW_LAST = 1  # f, M1, M2 first, then the largest feasible fraction of M3 (§15 Q13, §16)

# Sign pattern of the mixer rows M1, M2, M3 per rotor (the f row is all ones).
_S1 = (-1.0, -1.0, 1.0, 1.0)
_S2 = (1.0, -1.0, -1.0, 1.0)
_S3 = (-1.0, 1.0, -1.0, 1.0)


def mixer_matrix(lever: float, c_tau: float) -> np.ndarray:
    """The matrix A of (23), (4, 4): [f, M1, M2, M3] = A [f1, f2, f3, f4]."""
    return np.array([np.ones(4), lever * np.array(_S1), lever * np.array(_S2), c_tau * np.array(_S3)])


@jit(inline="always")
def rotor_wrench(f1, f2, f3, f4, lever, c_tau):
    """(23): total thrust f (N) and body moment (M1, M2, M3) (N m) of four rotor thrusts."""
    f = f1 + f2 + f3 + f4
    m1 = lever * (-f1 - f2 + f3 + f4)
    m2 = lever * (f1 - f2 - f3 + f4)
    m3 = c_tau * (-f1 + f2 - f3 + f4)
    return f, (m1, m2, m3)


@jit
def true_rotor_rates(y, n, fcmd, dy):
    """(60) per rotor for the true rotors of plant.actuator_errors: f' = (g f_cmd - f) / tau,
    with ``fcmd`` (n, 12) = [commands | thrust gains g | time constants tau (s)], into ``dy``
    over the nominal rates (rhs calls it only for such an fcmd)."""
    for i in range(n):
        r = rotor_base(n, i)
        for j in range(4):
            dy[r + j] = (fcmd[i, 4 + j] * fcmd[i, j] - y[r + j]) / fcmd[i, 8 + j]


@jit(inline="always")
def unmix(f, M, lever, c_tau, j):
    """Rotor j's thrust from the inverse of (23) (unsaturated), N."""
    return 0.25 * (f + (_S1[j] * M[0] + _S2[j] * M[1]) / lever + _S3[j] * M[2] / c_tau)


@jit(inline="always")
def allocate(f, M, lever, c_tau, f_max, mode):
    """(M1): rotor thrust commands for the demanded thrust f (N) and body moment M (3-tuple, N m).

    Returns (the four commands as a tuple, N; the body yaw moment M3 they actually produce, N m,
    so that a caller can detect yaw saturation, §15 Q26).

    * ``ALLOCATION_CLIP``: A^{-1} [f; M], each rotor clipped to [0, f_max].
    * ``ALLOCATION_YAW_LAST``: rotors for [f, M1, M2, 0] first, then the largest fraction
      alpha in [0, 1] of the M3 column of A^{-1} that keeps every rotor in [0, f_max], then clip.
    """
    yaw_only = M[2] / (4.0 * c_tau)  # rotor j gets _S3[j] * yaw_only from the M3 column
    if mode == ALLOCATION_YAW_LAST:
        base = (
            unmix(f, (M[0], M[1], 0.0), lever, c_tau, 0),
            unmix(f, (M[0], M[1], 0.0), lever, c_tau, 1),
            unmix(f, (M[0], M[1], 0.0), lever, c_tau, 2),
            unmix(f, (M[0], M[1], 0.0), lever, c_tau, 3),
        )
        alpha = 1.0
        for j in range(4):
            dj = _S3[j] * yaw_only
            if dj > 0.0 and base[j] + dj > f_max:
                alpha = min(alpha, max(0.0, (f_max - base[j]) / dj))
            elif dj < 0.0 and base[j] + dj < 0.0:
                alpha = min(alpha, max(0.0, -base[j] / dj))
        raw = (
            base[0] + alpha * _S3[0] * yaw_only,
            base[1] + alpha * _S3[1] * yaw_only,
            base[2] + alpha * _S3[2] * yaw_only,
            base[3] + alpha * _S3[3] * yaw_only,
        )
    else:
        raw = (unmix(f, M, lever, c_tau, 0), unmix(f, M, lever, c_tau, 1),
               unmix(f, M, lever, c_tau, 2), unmix(f, M, lever, c_tau, 3))  # fmt: skip
    out = (
        min(max(raw[0], 0.0), f_max),
        min(max(raw[1], 0.0), f_max),
        min(max(raw[2], 0.0), f_max),
        min(max(raw[3], 0.0), f_max),
    )
    return out, c_tau * (-out[0] + out[1] - out[2] + out[3])
