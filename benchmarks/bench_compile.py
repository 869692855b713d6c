"""Compile-time benchmark (``make bench``): the CPU time of a fresh ``cable-yaw run`` process with an
empty numba cache (cold: every kernel compiled) and of a second one on the cache it left (warm:
every kernel loaded), for one short default run (``sim.t_end=0.5``).

CPU time (user + sys of the child process, from ``resource``), not wall time: the machine may be
shared, and the compile is single-threaded. ``--repeats N`` fresh caches (median and range);
``--baseline CHECKOUT`` interleaves the same measurement of another checkout (its own ``.venv``),
A/B/A/B..., for a side-by-side comparison on a loaded machine::

    python benchmarks/bench_compile.py --repeats 3 --baseline ../other-checkout
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RUN = ["run", "sim.t_end=0.5"]


def _child_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run_cpu(checkout: Path, cache: str, out: str) -> float:
    """CPU seconds (user + sys) of one ``cable-yaw run`` of ``checkout`` with NUMBA_CACHE_DIR=cache."""
    python = checkout / ".venv" / "bin" / "python"
    env = {**os.environ, "NUMBA_CACHE_DIR": cache, "PYTHONPATH": str(checkout)}
    t0 = _child_cpu()
    subprocess.run(
        [str(python), "-m", "cable_yaw.cli", *RUN, f"hydra.run.dir={out}"],
        cwd=checkout, env=env, check=True, capture_output=True,
    )  # fmt: skip
    return _child_cpu() - t0


def cold_and_warm(checkout: Path) -> tuple[float, float]:
    """(cold, warm) CPU seconds of ``checkout``: two runs on one new, empty cache directory."""
    with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as out:
        cold = run_cpu(checkout, cache, f"{out}/cold")
        warm = run_cpu(checkout, cache, f"{out}/warm")
    return cold, warm


def _summary(xs: list[float]) -> str:
    return f"{statistics.median(xs):6.1f} s  ({min(xs):.1f}-{max(xs):.1f})"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=3, help="fresh caches per checkout (default 3)")
    ap.add_argument("--baseline", type=Path, help="another checkout to interleave with (its own .venv)")
    args = ap.parse_args(argv)
    checkouts = {"this": ROOT}
    if args.baseline is not None:
        checkouts["baseline"] = args.baseline.resolve()
    res: dict[str, list[tuple[float, float]]] = {k: [] for k in checkouts}
    for r in range(args.repeats):
        for name, path in checkouts.items():  # interleaved: A, B, A, B, ...
            res[name].append(cold_and_warm(path))
            cold, warm = res[name][-1]
            print(f"  {name:8s} #{r + 1}: cold {cold:5.1f} s CPU, warm {warm:4.1f} s CPU", flush=True)
    print(f"compile benchmark: one `cable-yaw run {' '.join(RUN[1:])}`, CPU s (user + sys), median (range)")
    for name, rows in res.items():
        cold, warm = [c for c, _ in rows], [w for _, w in rows]
        print(f"  {name:8s} cold start {_summary(cold)}   warm start {_summary(warm)}   [{checkouts[name]}]")
    if args.baseline is not None:
        this, base = ([c for c, _ in res[k]] for k in ("this", "baseline"))
        print(f"  cold compile, this / baseline: {statistics.median(this) / statistics.median(base):.3f}")


if __name__ == "__main__":
    sys.exit(main())
