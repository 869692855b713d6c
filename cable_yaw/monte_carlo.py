"""Monte Carlo campaigns: the random inputs of sample k, and the Python API.

A campaign is N samples x the listed conditions (e.g. ``controller=gc,dygc``). Sample k sets every
drawn config key to a value from its distribution and every listed seed key to an integer seed;
each job of the sweep is an ordinary run whose overrides carry those values explicitly (our sweeper
expands the samples, ``hydra_plugins/cable_yaw_sweeper``). The spec is ``hydra.sweeper.mc``::

    mc:
      seed: 0            # campaign seed (integer >= 0)
      samples: 100       # N
      seeds: [wind.seed] # config keys set to an integer seed in [0, 2^32) per sample
      draws:             # config key -> distribution (nested or dotted keys)
        plant:
          payload_mass: {dist: truncnormal, mean: 1.87, std: 0.187, low: 1.3, high: 2.4}

Reproducibility: the values of key K in sample k come from a generator seeded with
``SeedSequence(seed, spawn_key=(k, id(K)))`` (id: the first 4 bytes of SHA-256 of the key's name),
so they depend on (seed, k, K) only: not on N, the launcher, the order the jobs run in, or which
other keys are drawn. Every condition of sample k gets the same values (common random numbers:
the paired GC - DYGC comparison of ``cable-yaw mc-report`` rests on it).

Nothing here knows Hydra; the sweeper composes and validates the jobs (and the support's endpoints
of every distribution, :meth:`Draw.support`) before anything runs.
"""

from __future__ import annotations

import hashlib
import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from cable_yaw.validate import ParameterError

SPEC_KEY = "hydra.sweeper.mc"  # where the spec lives (error messages name its fields from here)
MANIFEST = "mc.json"  # the sweep folder's record of the campaign: spec, conditions, job -> sample
SEED_RANGE = 2**32  # seeds are integers in [0, 2^32): any numpy or stdlib generator takes them

# distribution -> (required parameters, optional parameters)
DISTRIBUTIONS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "uniform": (("low", "high"), ()),  # U[low, high)
    "normal": (("mean", "std"), ()),  # N(mean, std^2)
    "lognormal": (("mu", "sigma"), ()),  # exp(N(mu, sigma^2)): mu, sigma of the logarithm
    "truncnormal": (("mean", "std"), ("low", "high")),  # N(mean, std^2) restricted to [low, high]
    "choice": (("values",), ("p",)),  # one of values, with probabilities p (default equal)
}
_BIG = sys.float_info.max  # stands for an infinite end of a support when the config's range is probed


def _fail(field: str, value: Any, allowed: str) -> None:
    raise ParameterError(f"{field} = {value!r}: {allowed}")


def _number(field: str, value: Any, what: str = "a finite number") -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        _fail(field, value, f"must be {what}")
    return float(value)


def _positive(field: str, value: Any) -> float:
    v = _number(field, value, "a finite number > 0")
    if v <= 0:
        _fail(field, value, "must be a finite number > 0")
    return v


def key_id(key: str) -> int:
    """A stable 32-bit id of a config key (the spawn key of its generator)."""
    return int.from_bytes(hashlib.sha256(key.encode()).digest()[:4], "little")


def generator(seed: int, k: int, key: str) -> np.random.Generator:
    """The generator of key ``key`` in sample ``k`` of the campaign ``seed``."""
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(k, key_id(key)))))


@dataclass(frozen=True)
class Draw:
    """One drawn config key: its distribution (a :data:`DISTRIBUTIONS` name) and parameters."""

    key: str
    dist: str
    args: tuple[tuple[str, Any], ...]

    @property
    def a(self) -> dict[str, Any]:
        return dict(self.args)

    def describe(self) -> str:
        return f"{self.dist}({', '.join(f'{k}={v!r}' for k, v in self.args)})"

    def support(self) -> list[Any]:
        """The values the config must accept: the ends of the support (closed; an infinite end
        as the largest float, an open end at 0 as the smallest positive float), or every value
        of a choice."""
        a = self.a
        if self.dist == "uniform":
            return [a["low"], a["high"]]
        if self.dist == "normal":
            return [-_BIG, _BIG]
        if self.dist == "lognormal":
            return [math.ulp(0.0), _BIG]
        if self.dist == "truncnormal":
            return [a.get("low", -_BIG), a.get("high", _BIG)]
        return list(a["values"])

    def sample(self, rng: np.random.Generator) -> Any:
        """One value (a Python float, or a choice's value)."""
        a = self.a
        if self.dist == "uniform":
            return float(rng.uniform(a["low"], a["high"]))
        if self.dist == "normal":
            return float(rng.normal(a["mean"], a["std"]))
        if self.dist == "lognormal":
            return float(rng.lognormal(a["mu"], a["sigma"]))
        if self.dist == "truncnormal":
            from scipy.special import ndtr, ndtri

            lo = ndtr((a.get("low", -math.inf) - a["mean"]) / a["std"])
            hi = ndtr((a.get("high", math.inf) - a["mean"]) / a["std"])
            u = lo + (hi - lo) * rng.random()  # inverse-CDF draw from the truncated normal
            x = a["mean"] + a["std"] * float(ndtri(u))
            return min(max(x, a.get("low", -math.inf)), a.get("high", math.inf))  # the rounding at the ends
        values = list(a["values"])
        p = a.get("p")
        return values[int(rng.choice(len(values), p=None if p is None else list(p)))]


def _draw(key: str, node: Mapping[str, Any]) -> Draw:
    field = f"{SPEC_KEY}.draws.{key}"
    dist = node.get("dist")
    if dist not in DISTRIBUTIONS:
        _fail(f"{field}.dist", dist, f"must be one of {', '.join(DISTRIBUTIONS)}")
    required, optional = DISTRIBUTIONS[dist]
    for name in node:
        if name != "dist" and name not in required + optional:
            allowed = ", ".join(required + optional)
            raise ParameterError(f"{field}.{name}: not a parameter of {dist} (it has {allowed})")
    for name in required:
        if name not in node:
            raise ParameterError(f"{field}.{name}: missing ({dist} needs {', '.join(required)})")
    args = {name: node[name] for name in required + optional if name in node}
    if dist == "choice":
        values = args["values"]
        if not isinstance(values, Sequence) or isinstance(values, str) or not values:
            _fail(f"{field}.values", values, "must be a non-empty list")
        args["values"] = tuple(values)
        if "p" in args:
            p = args["p"]
            ok = isinstance(p, Sequence) and len(p) == len(values)
            if not ok or any(_number(f"{field}.p", x) < 0 for x in p) or abs(sum(p) - 1.0) > 1e-9:
                _fail(f"{field}.p", p, f"must be {len(values)} probabilities >= 0 that sum to 1")
            args["p"] = tuple(float(x) for x in p)
    else:
        for name, value in args.items():
            args[name] = _number(f"{field}.{name}", value)
        for name in ("std", "sigma"):
            if name in args:
                _positive(f"{field}.{name}", args[name])
        if "low" in args and "high" in args and not args["low"] < args["high"]:
            _fail(f"{field}.high", args["high"], f"must be > low = {args['low']!r}")
        if dist == "truncnormal":
            from scipy.special import ndtr

            lo = ndtr((args.get("low", -math.inf) - args["mean"]) / args["std"])
            hi = ndtr((args.get("high", math.inf) - args["mean"]) / args["std"])
            if not hi - lo > 1e-12:  # the inverse-CDF draw needs [low, high] to hold some probability
                _fail(f"{field}.low", args.get("low"), "[low, high] holds no probability of the normal")
    return Draw(key, dist, tuple(args.items()))


def _flat_draws(node: Mapping[str, Any], prefix: str = "") -> list[tuple[str, Mapping[str, Any]]]:
    """(dotted key, distribution node) pairs: a mapping with ``dist`` is a distribution; any
    other mapping nests keys (``plant: {payload_mass: {...}}`` or ``plant.payload_mass: {...}``)."""
    out = []
    for k, v in node.items():
        key = f"{prefix}{k}"
        if not isinstance(v, Mapping):
            raise ParameterError(
                f"{SPEC_KEY}.draws.{key} = {v!r}: must be a distribution {{dist: ..., ...}}"
                f" (one of {', '.join(DISTRIBUTIONS)})"
            )
        out += [(key, v)] if "dist" in v else _flat_draws(v, f"{key}.")
    return out


@dataclass(frozen=True)
class MonteCarloSpec:
    """A validated ``hydra.sweeper.mc``: the campaign seed, N, the draws and the seed keys."""

    seed: int
    samples: int
    draws: tuple[Draw, ...]
    seeds: tuple[str, ...]

    def values(self, k: int) -> dict[str, Any]:
        """Sample k's config values: every drawn key, then every seed key (Python scalars)."""
        out = {d.key: d.sample(generator(self.seed, k, d.key)) for d in self.draws}
        for key in self.seeds:
            out[key] = int(np.random.SeedSequence(self.seed, spawn_key=(k, key_id(key))).generate_state(1)[0])
        return out

    def overrides(self, k: int) -> list[str]:
        """Sample k's values as Hydra overrides ``key=value`` (floats as their shortest repr,
        which Hydra reads back to the same double)."""
        return [f"{key}={override_value(v)}" for key, v in self.values(k).items()]

    def keys(self) -> list[str]:
        return [d.key for d in self.draws] + list(self.seeds)

    def as_dict(self) -> dict[str, Any]:
        return {
            "seed": self.seed,
            "samples": self.samples,
            "seeds": list(self.seeds),
            "draws": {d.key: {"dist": d.dist, **{k: list(v) if isinstance(v, tuple) else v
                                                 for k, v in d.args}} for d in self.draws},
        }  # fmt: skip


def override_value(v: Any) -> str:
    """A value in Hydra's override grammar: numbers as repr (exact for floats), strings quoted."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int | float):
        return repr(v)
    return "'" + str(v).replace("\\", "\\\\").replace("'", "\\'") + "'"


def parse_spec(node: Mapping[str, Any] | None) -> MonteCarloSpec | None:
    """The validated spec of a plain mapping (``hydra.sweeper.mc``), None when there is none.
    Raises :class:`ParameterError` naming the field."""
    if node is None:
        return None
    known = ("seed", "samples", "seeds", "draws")
    for name in node:
        if name not in known:
            raise ParameterError(f"{SPEC_KEY}.{name}: no such setting; {SPEC_KEY} has {', '.join(known)}")
    seed, samples = node.get("seed", 0), node.get("samples")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        _fail(f"{SPEC_KEY}.seed", seed, "must be an integer >= 0")
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        _fail(f"{SPEC_KEY}.samples", samples, "must be an integer >= 1")
    seeds = node.get("seeds") or []
    if (
        isinstance(seeds, str)
        or not isinstance(seeds, Sequence)
        or not all(isinstance(s, str) for s in seeds)
    ):
        _fail(f"{SPEC_KEY}.seeds", seeds, "must be a list of config keys")
    draws = [_draw(k, v) for k, v in _flat_draws(node.get("draws") or {})]
    keys = [d.key for d in draws] + list(seeds)
    dup = next((k for k in keys if keys.count(k) > 1), None)
    if dup is not None:
        raise ParameterError(f"{SPEC_KEY}: {dup} is drawn or seeded twice")
    if not keys:
        raise ParameterError(f"{SPEC_KEY}: draws nothing and seeds nothing (give draws or seeds)")
    return MonteCarloSpec(seed, samples, tuple(draws), tuple(seeds))


def expand(spec: MonteCarloSpec, conditions: list[list[str]]) -> list[tuple[int, int, list[str]]]:
    """The campaign's jobs, sample-major: (sample k, condition c, overrides) for k < N, c < C,
    job number k C + c (a larger N keeps the numbers of the first samples, so that a campaign
    extended into the same folder reuses them). A condition that sets a drawn key is refused."""
    keys = set(spec.keys())
    for cond in conditions:
        for o in cond:
            key = o.partition("=")[0].lstrip("+~")
            if key in keys:
                raise ParameterError(f"{SPEC_KEY}: {key} is both drawn and swept ({o}); choose one")
    return [
        (k, c, [*cond, *spec.overrides(k)]) for k in range(spec.samples) for c, cond in enumerate(conditions)
    ]


def manifest(spec: MonteCarloSpec, conditions: list[list[str]]) -> dict[str, Any]:
    """What the sweep folder's :data:`MANIFEST` holds (``cable-yaw mc-report`` reads it)."""
    return {
        "spec": spec.as_dict(),
        "conditions": [list(c) for c in conditions],
        "jobs": {
            str(k * len(conditions) + c): [k, c] for k in range(spec.samples) for c in range(len(conditions))
        },
    }
