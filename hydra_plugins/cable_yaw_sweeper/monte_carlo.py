"""Monte Carlo expansion for our sweeper (``hydra.sweeper.mc``; :mod:`cable_yaw.monte_carlo`).

The sweep's ordinary jobs (``hydra.sweeper.params`` and the command line) are the *conditions*;
the campaign is every sample k of the spec x every condition, each job the condition's overrides
followed by sample k's drawn values and seeds (sample-major, job number k C + c). Before any job is
composed, the spec is validated and every distribution's support is probed: for each condition,
the drawn key set to each end of the support (:meth:`cable_yaw.monte_carlo.Draw.support`) must be
a valid run, so a distribution that can draw an invalid value (a normal payload mass, which can be
negative) is refused with one line naming the key and the allowed range, exit status 2.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from cable_yaw.monte_carlo import MANIFEST, MonteCarloSpec, expand, manifest, override_value, parse_spec
from cable_yaw.validate import ParameterError


def spec_of(mc: Any) -> MonteCarloSpec | None:
    """The validated spec of the sweeper's ``mc`` node; a bad one exits 2 with one line."""
    if mc is None:
        return None
    node = OmegaConf.to_container(mc, resolve=True) if isinstance(mc, DictConfig) else mc
    try:
        return parse_spec(node)
    except ParameterError as exc:
        print(f"cable-yaw: error: {exc}", file=sys.stderr)
        raise SystemExit(2) from None


def campaign_jobs(spec: MonteCarloSpec, conditions: list[list[str]]) -> list[list[str]]:
    """Every job's overrides, sample-major (a drawn key also swept exits 2 with one line)."""
    try:
        return [job for _, _, job in expand(spec, conditions)]
    except ParameterError as exc:
        print(f"cable-yaw: error: {exc}", file=sys.stderr)
        raise SystemExit(2) from None


def check_supports(
    spec: MonteCarloSpec, conditions: list[list[str]], validate: Callable[[list[str], str], Any]
) -> None:
    """Probe every end of every distribution's support under every condition:
    ``validate(job, context)`` composes and checks a job and exits 2 with ``context`` + the
    config's own one-line refusal (which names the key and its allowed range)."""
    for cond in conditions:
        for d in spec.draws:
            for v in d.support():
                unbounded = isinstance(v, float) and abs(v) == sys.float_info.max
                shown = f"= {v!r}" if not unbounded else f"{'down to -' if v < 0 else 'up to +'}inf"
                context = (
                    f"hydra.sweeper.mc.draws.{d.key}: {d.describe()} can draw {d.key} {shown}, refused: "
                )
                validate([*cond, f"{d.key}={override_value(v)}"], context)


def batches(jobs: list[list[str]], max_batch_size: int | None) -> list[list[list[str]]]:
    """The jobs in launcher batches of at most ``max_batch_size`` (None: one batch)."""
    size = max_batch_size or max(1, len(jobs))
    return [jobs[i : i + size] for i in range(0, len(jobs), size)]


def write_manifest(sweep_dir: Path, spec: MonteCarloSpec, conditions: list[list[str]]) -> Path:
    """Write the campaign's record (:data:`~cable_yaw.monte_carlo.MANIFEST`) into the sweep folder."""
    from cable_yaw.io.atomic import write_json_atomic

    return write_json_atomic(sweep_dir / MANIFEST, manifest(spec, conditions))
