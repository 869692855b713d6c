"""Seeded random numbers for the compiled loop: one generator state per stream, held in the run's
data (never numba's process-global ``np.random``), so that a run's draws depend only on its seed,
whatever else the process (or a launcher reusing it) has drawn before.

The generator is SplitMix64 (Steele, Lea & Flood 2014; the seeder of the xoshiro family): the
state s advances by the odd constant 0x9E3779B97F4A7C15 and each output is a bijective mix of it
(period 2^64, passes BigCrush). Uniforms are the top 53 bits, u = (z >> 11 + 1/2) 2^-53, in (0, 1)
(never 0, so log u is finite); normals come in pairs by the Box-Muller transform,
n1 = r cos(2 pi u2), n2 = r sin(2 pi u2), r = sqrt(-2 ln u1), the second one kept for the next
call. State of one stream: ``state`` (uint64 (1,)) and ``spare`` (float64 (2,): [has spare, spare]).
"""

from __future__ import annotations

import math

import numpy as np

from cable_yaw._jit import jit

_GAMMA = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_S30, _S27, _S31, _S11 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(11)
_TWO_M53 = 2.0**-53


def seed_state(seed: int) -> np.ndarray:
    """The (1,) uint64 state of a stream seeded with ``seed`` (any int, taken modulo 2^64)."""
    return np.array([int(seed) % 2**64], dtype=np.uint64)


@jit(inline="always")
def next_u64(state):
    """Advance the stream ``state`` (uint64 (1,)) and return its next 64-bit output."""
    s = state[0] + _GAMMA
    state[0] = s
    z = (s ^ (s >> _S30)) * _MIX1
    z = (z ^ (z >> _S27)) * _MIX2
    return z ^ (z >> _S31)


@jit(inline="always")
def uniform(state):
    """A uniform draw in (0, 1): the top 53 bits of :func:`next_u64` plus a half ulp."""
    return (float(next_u64(state) >> _S11) + 0.5) * _TWO_M53


@jit
def standard_normal(state, spare):
    """A N(0, 1) draw (Box-Muller; ``spare`` (2,) float64 holds the pair's second value)."""
    if spare[0] != 0.0:
        spare[0] = 0.0
        return spare[1]
    r = math.sqrt(-2.0 * math.log(uniform(state)))
    a = 2.0 * math.pi * uniform(state)
    spare[0] = 1.0
    spare[1] = r * math.sin(a)
    return r * math.cos(a)


@jit
def uniform_int(state, lo, hi):
    """A uniform integer in [lo, hi] (inclusive; hi - lo < 2^53, so the bias of the floor of a
    53-bit uniform is below 2^-40)."""
    return lo + min(int(uniform(state) * (hi - lo + 1)), hi - lo)
