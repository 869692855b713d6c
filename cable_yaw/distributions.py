"""Draw specs: fixed offsets and seeded random draws of a positive (or free) parameter (issue 12).

A spec is a mapping ``{dist, mode, value | mean, std | low, high}`` (docs/MODEL.md §18.1).
``dist`` (registry.DISTRIBUTIONS) gives the raw draw x; ``mode`` (registry.OFFSET_MODES)
how it acts on the base value b: ``relative`` b (1 + x) (``lognormal``: b exp(x)), ``absolute``
b + x. :func:`parse` validates a spec against the parameter's allowed range *before* anything is
drawn, by the rule: every value the distribution can give must keep the result inside the range;
for the unbounded normal, mean - NORMAL_SIGMAS std must (P(draw beyond) < 3.2e-5 at 4 sigma;
use truncnormal or lognormal for wider spreads). :func:`realise` checks the drawn results again.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np

from cable_yaw import registry as R
from cable_yaw.validate import fail

NORMAL_SIGMAS = 4.0
FIXED, NORMAL, UNIFORM, TRUNCNORMAL, LOGNORMAL = (
    R.DISTRIBUTIONS.id(k) for k in ("fixed", "normal", "uniform", "truncnormal", "lognormal")
)
RELATIVE, ABSOLUTE = R.OFFSET_MODES.id("relative"), R.OFFSET_MODES.id("absolute")
_KEYS = {
    FIXED: ("value",),
    NORMAL: ("mean", "std"),
    UNIFORM: ("low", "high"),
    TRUNCNORMAL: ("mean", "std", "low", "high"),
    LOGNORMAL: ("mean", "std"),
}


class Spec(NamedTuple):
    """A validated draw spec: distribution and mode ids and its numbers (unused ones 0)."""

    dist: int
    mode: int
    value: float = 0.0
    mean: float = 0.0
    std: float = 0.0
    low: float = 0.0
    high: float = 0.0


def _number(field: str, v: Any) -> float:
    try:
        x = float(v)
    except (TypeError, ValueError):
        x = math.nan
    if isinstance(v, bool) or not math.isfinite(x):
        fail(field, v, "must be a finite number")
    return x


def seed_value(field: str, value: Any) -> int:
    """A seed: an integer in [0, 2^63)."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or not 0 <= value < 2**63:
        fail(field, value, "must be an integer in [0, 2^63)")
    return int(value)


def parse(
    field: str, spec: Any, modes: tuple[int, ...], floor: float | None, strict: bool = True
) -> Spec | None:
    """A validated :class:`Spec` (None for None). ``modes``: the allowed ``mode`` ids (the first is
    the default); ``floor``: the smallest allowed *absolute* offset x (relative: x > -1 is
    implied), i.e. -b for a positive quantity of base b, None for a free one (positions);
    ``strict``: the result must exceed the bound (a mass), else it may reach it (a damping)."""
    if spec is None:
        return None
    if not isinstance(spec, Mapping):
        fail(field, spec, "must be a mapping {dist, mode, value | mean, std | low, high} or null")
    dist = R.DISTRIBUTIONS.get(spec.get("dist", "fixed"), f"{field}.dist").id
    mode = R.OFFSET_MODES.get(spec.get("mode", R.OFFSET_MODES.by_id(modes[0]).name), f"{field}.mode").id
    allowed = ", ".join(R.OFFSET_MODES.by_id(m).name for m in modes)
    if mode not in modes:
        fail(f"{field}.mode", spec.get("mode"), f"must be {allowed} for this parameter")
    if dist == LOGNORMAL and mode != RELATIVE:
        fail(f"{field}.mode", spec.get("mode"), "lognormal acts multiplicatively: must be relative")
    keys = _KEYS[dist]
    extra = sorted(set(spec) - {"dist", "mode", *keys})
    if extra:
        fail(
            f"{field}.{extra[0]}",
            spec[extra[0]],
            f"not a field of a {R.DISTRIBUTIONS.by_id(dist).name} spec ({', '.join(keys)})",
        )
    missing = [k for k in keys if k not in spec]
    if missing:
        fail(f"{field}.{missing[0]}", None, f"required by a {R.DISTRIBUTIONS.by_id(dist).name} spec")
    s = Spec(dist, mode, **{k: _number(f"{field}.{k}", spec[k]) for k in keys})
    if s.std < 0:
        fail(f"{field}.std", s.std, "must be >= 0")
    if dist in (UNIFORM, TRUNCNORMAL) and not s.low < s.high:
        fail(f"{field}.high", s.high, f"must be > low = {s.low:g}")
    if dist == TRUNCNORMAL and s.std == 0:
        fail(f"{field}.std", s.std, "must be > 0 for truncnormal")
    bound = -1.0 if mode == RELATIVE else floor
    if bound is None or dist == LOGNORMAL:
        return s
    smallest = {FIXED: ("value", s.value), NORMAL: ("mean", s.mean - NORMAL_SIGMAS * s.std),
                UNIFORM: ("low", s.low), TRUNCNORMAL: ("low", s.low)}[dist]  # fmt: skip
    if smallest[1] < bound or (strict and smallest[1] == bound):
        what = (
            f"mean - {NORMAL_SIGMAS:g} std = {smallest[1]:g}"
            if dist == NORMAL
            else f"{smallest[0]} = {smallest[1]:g}"
        )
        unit = "(-100 %)" if mode == RELATIVE else "(the value would not stay positive)"
        rel = ">" if strict else ">="
        fail(f"{field}.{smallest[0]}", spec.get(smallest[0]), f"{what} must be {rel} {bound:g} {unit}")
    return s


def draw(s: Spec, rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    """Raw draws x of ``shape`` (a fixed spec: its value everywhere)."""
    if s.dist == FIXED:
        return np.full(shape, s.value)
    if s.dist in (NORMAL, LOGNORMAL):
        return s.mean + s.std * rng.standard_normal(shape)
    if s.dist == UNIFORM:
        return rng.uniform(s.low, s.high, shape)
    from scipy.special import ndtr, ndtri  # inverse-CDF sampling of the truncated normal

    a, b = ndtr((s.low - s.mean) / s.std), ndtr((s.high - s.mean) / s.std)
    return np.clip(s.mean + s.std * ndtri(a + (b - a) * rng.uniform(size=shape)), s.low, s.high)


def apply(s: Spec, base: Any, x: np.ndarray) -> np.ndarray:
    """The drawn values: base (1 + x), base exp(x) (lognormal) or base + x (broadcast)."""
    base = np.asarray(base, dtype=float)
    if s.dist == LOGNORMAL:
        return base * np.exp(x)
    return base * (1.0 + x) if s.mode == RELATIVE else base + x


def stream(seed: int, key: int) -> np.random.Generator:
    """The independent stream ``key`` of ``seed`` (one per parameter: switching one parameter's
    draw on or off leaves every other parameter's draws unchanged)."""
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(key,))))


def realise(field: str, s: Spec | None, base: Any, shape: tuple[int, ...], seed: int, key: int,
            strict: bool | None = True) -> np.ndarray:  # fmt: skip
    """The values of a parameter of base value ``base`` (broadcast to ``shape``) under spec ``s``
    (None: ``base`` itself), drawn from stream ``key`` of ``seed``; with ``strict`` (True: > 0,
    False: >= 0, None: unbounded) a drawn value outside the range (a normal's far tail) raises
    ParameterError naming the field and the seed."""
    base = np.broadcast_to(np.asarray(base, dtype=float), shape)
    if s is None:
        return np.array(base)
    v = apply(s, base, draw(s, stream(seed, key), shape))
    out = (v <= 0) if strict else (v < 0)
    if strict is not None and np.any(out):
        rule = "> 0" if strict else ">= 0"
        fail(
            field,
            float(v[out][0]),
            f"drawn with seed {seed}: must be {rule} (another seed, or a bounded spec)",
        )
    return v
