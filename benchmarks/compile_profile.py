"""Where a cold compile spends its time: one short default run (``sim.t_end=0.5``, or the overrides
given) in this process with an empty numba cache, every ``numba:compile`` event recorded, and the
kernels listed by their own compile time (the time inside their compile event minus the nested
compiles of their callees), largest first::

    python benchmarks/compile_profile.py [--top 25] [override ...]

Wall time of a single-threaded compile; run it on a quiet machine, and compare kernels, not runs.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def profile(overrides: list[str]) -> list[tuple[str, float, float]]:
    """(kernel, own seconds, inclusive seconds) of every compile of one run, in compile order."""
    from numba.core import event

    from cable_yaw import compose, simulate

    cfg = compose(["sim.t_end=0.5", *overrides])
    with event.install_recorder("numba:compile") as rec:
        simulate(cfg)
    stack: list[list] = []  # [name, start, children seconds]
    out = []
    for ts, ev in rec.buffer:
        name = str(ev.data["dispatcher"].py_func.__qualname__) if ev.data else "?"
        if ev.is_start:
            stack.append([name, ts, 0.0])
        else:
            name, start, children = stack.pop()
            incl = ts - start
            out.append((name, incl - children, incl))
            if stack:
                stack[-1][2] += incl
    return out


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--top", type=int, default=25)
    ap.add_argument("overrides", nargs="*")
    args = ap.parse_args(argv)
    if os.environ.get("CABLE_YAW_PROFILE_CHILD") != "1":
        # a fresh process on an empty cache: numba reads NUMBA_CACHE_DIR at import
        with tempfile.TemporaryDirectory() as cache:
            env = {**os.environ, "NUMBA_CACHE_DIR": cache, "CABLE_YAW_PROFILE_CHILD": "1"}
            cmd = [sys.executable, __file__, *(sys.argv[1:] if argv is None else argv)]
            raise SystemExit(subprocess.run(cmd, env=env, check=False).returncode)
    sys.path.insert(0, str(ROOT))
    t0 = time.process_time()
    rows = profile(args.overrides)
    total = time.process_time() - t0
    rows.sort(key=lambda r: -r[1])
    print(f"cold run: {total:.1f} s CPU in this process, {len(rows)} compiles, "
          f"{sum(r[1] for r in rows):.1f} s inside them")  # fmt: skip
    print(f"{'own s':>7} {'incl s':>7}  kernel")
    for name, own, incl in rows[: args.top]:
        print(f"{own:7.2f} {incl:7.2f}  {name}")


if __name__ == "__main__":
    main()
