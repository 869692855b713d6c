"""Interval estimates and tests of a Monte Carlo campaign (``cable-yaw mc-report``).

Plain functions of counts and samples (no files): the Wilson score interval of a success
probability, Newcombe's interval of the difference of two paired success probabilities, the t
interval of a mean, the exact two-sided sign test, and the empirical distribution function.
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


def paired_difference_interval(
    both: int, only_a: int, only_b: int, neither: int, z: float = Z95
) -> tuple[float, float, float]:
    """Difference p_a - p_b of two success probabilities measured on the same n samples (paired:
    common random numbers) and its 95 % interval by Newcombe's hybrid score method for paired data
    (Newcombe 1998, Stat. Med. 17:2635, method 10): with the Wilson intervals (l_a, u_a), (l_b, u_b)
    of p_a = (both + only_a)/n and p_b = (both + only_b)/n and the corrected phi coefficient of the
    2x2 table phi = A' / sqrt((both + only_a)(only_b + neither)(both + only_b)(only_a + neither)),
    A = both neither - only_a only_b, A' = A - n/2 for A > n/2, 0 for 0 <= A <= n/2, A for A < 0
    (phi = 0 when a margin is empty), the ends are D - sqrt(dla² - 2 phi dla dub + dub²) and
    D + sqrt(dua² - 2 phi dua dlb + dlb²), dla = p_a - l_a, dub = u_b - p_b, dua = u_a - p_a,
    dlb = p_b - l_b. Returns (D, low, high); nan everything for n = 0. The interval stays inside
    [-1, 1] and is not empty when every sample is concordant (only_a = only_b = 0)."""
    counts = (both, only_a, only_b, neither)
    if min(counts) < 0:
        raise ValueError(f"paired_difference_interval: counts must be >= 0, got {counts}")
    n = sum(counts)
    if n == 0:
        return math.nan, math.nan, math.nan
    ka, kb = both + only_a, both + only_b
    pa, pb = ka / n, kb / n
    la, ua = wilson_interval(ka, n, z)
    lb, ub = wilson_interval(kb, n, z)
    margins = (both + only_a) * (only_b + neither) * (both + only_b) * (only_a + neither)
    a = both * neither - only_a * only_b
    # Newcombe's corrected phi: a positive association is shrunk by n/2 (to 0 at most)
    a = a - n / 2 if a > n / 2 else (0.0 if a >= 0 else a)
    phi = a / math.sqrt(margins) if margins > 0 else 0.0
    dla, dub, dua, dlb = pa - la, ub - pb, ua - pa, pb - lb
    d = pa - pb
    low = d - math.sqrt(max(dla * dla - 2.0 * phi * dla * dub + dub * dub, 0.0))
    high = d + math.sqrt(max(dua * dua - 2.0 * phi * dua * dlb + dlb * dlb, 0.0))
    return d, max(low, -1.0), min(high, 1.0)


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
