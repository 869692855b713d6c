"""Interval estimates and tests of a Monte Carlo campaign (``cable-yaw mc-report``).

Plain functions of counts and samples (no files): the Wilson score interval of a success
probability, the t interval of a mean, the exact two-sided sign test, and the empirical
distribution function.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy import stats

Z95 = float(stats.norm.ppf(0.975))  # 1.959964...: the two-sided 95 % normal quantile


def wilson_interval(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval (Wilson 1927) of a binomial proportion from k successes in n trials:
    (p + z²/2n ± z sqrt(p(1-p)/n + z²/4n²)) / (1 + z²/n), p = k/n; z = 1.96 for 95 %. Returns
    (nan, nan) for n = 0. Unlike the Wald interval it stays inside [0, 1] and is not empty at
    k = 0 or k = n."""
    if not 0 <= k <= n:
        raise ValueError(f"wilson_interval: need 0 <= k <= n, got k = {k}, n = {n}")
    if n == 0:
        return math.nan, math.nan
    p = k / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    # the ends are exactly 0 at k = 0 and 1 at k = n (centre - half cancels only up to rounding)
    return (0.0 if k == 0 else centre - half), (1.0 if k == n else centre + half)


def t_interval(x: Sequence[float], level: float = 0.95) -> tuple[float, float, float]:
    """Mean of x and its Student-t interval mean ± t_{n-1} s / sqrt(n) (s the sample standard
    deviation); nan bounds for fewer than 2 values, nan everything for none."""
    a = np.asarray(x, dtype=float)
    if a.size == 0:
        return math.nan, math.nan, math.nan
    mean = float(np.mean(a))
    if a.size < 2:
        return mean, math.nan, math.nan
    half = float(stats.t.ppf(0.5 + level / 2, a.size - 1)) * float(np.std(a, ddof=1)) / math.sqrt(a.size)
    return mean, mean - half, mean + half


def sign_test(d: Sequence[float]) -> tuple[int, int, float]:
    """Exact two-sided sign test of median(d) = 0: (number > 0, number < 0, p-value), zeros
    dropped; p = min(1, 2 P[Bin(m, 1/2) <= min(pos, neg)]) with m = pos + neg (p = 1 for m = 0)."""
    a = np.asarray(d, dtype=float)
    pos, neg = int(np.sum(a > 0)), int(np.sum(a < 0))
    m = pos + neg
    p = 1.0 if m == 0 else min(1.0, 2.0 * float(stats.binom.cdf(min(pos, neg), m, 0.5)))
    return pos, neg, p


def ecdf(x: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """The empirical distribution function of x: sorted values and F = (1..n)/n at each."""
    a = np.sort(np.asarray(x, dtype=float))
    return a, np.arange(1, a.size + 1) / max(a.size, 1)
