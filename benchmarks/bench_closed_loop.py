"""Closed-loop benchmark (``make bench``): simulation-loop time of full-length scenarios, the whole
``cable-yaw run`` process, and the cold first run (empty numba cache).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time

from rich.console import Console
from rich.table import Table

from cable_yaw import compose
from cable_yaw.sim.runner import prepare, simulate

CASES = [
    ("fast (57), T = 10 s", ["traj=fast"]),
    ("fast-feasible, T = 12 s, 150 s", ["traj=fast_feasible"]),
    ("slow (56), T = 20 s, 150 s", ["traj=slow"]),
]


def loop_time(overrides: list[str], repeats: int = 3) -> tuple[float, float, str]:
    """Best wall time of the compiled loop, simulated seconds, status."""
    pp = prepare(compose(overrides))
    simulate(prepare(compose([*overrides, "sim.t_end=0.1"])))  # warm
    best, res = float("inf"), None
    for _ in range(repeats):
        res = simulate(pp)
        best = min(best, res.wall_time_s)
    return best, res.status_time + pp.TP.tau0, res.status


def process_time(args: list[str], env: dict | None = None) -> float:
    with tempfile.TemporaryDirectory() as out:
        t = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "cable_yaw.cli", "run", *args, f"hydra.run.dir={out}/run"],
            check=True, capture_output=True, env=env,
        )  # fmt: skip
        return time.perf_counter() - t


def main() -> None:
    console = Console(width=130)
    table = Table(title="cable-yaw closed-loop benchmark (n = 4; 500 Hz plant, 100/500 Hz control)")
    for c in ("case", "loop wall time", "simulated", "µs / step", "status", "target"):
        table.add_column(c)
    for label, ov in CASES:
        wall, simulated, status = loop_time(ov)
        table.add_row(
            label, f"{wall:.3f} s", f"{simulated:.1f} s", f"{wall / (simulated / 0.002) * 1e6:.2f}", status,
            "≤ 1.0 s (≤ 0.4 s ambitious) for ~180 s" if "feasible" in label else "",
        )  # fmt: skip
    warm = min(process_time(["traj=fast_feasible"]) for _ in range(3))
    table.add_row("`cable-yaw run traj=fast_feasible` process, warm", f"{warm:.2f} s", "", "", "", "≤ 5 s")
    with tempfile.TemporaryDirectory() as cache:
        cold = process_time(["traj=fast_feasible"], env=dict(os.environ, NUMBA_CACHE_DIR=cache))
    table.add_row("same, cold (empty numba cache)", f"{cold:.1f} s", "", "", "", "≤ 30 s")
    console.print(table)


if __name__ == "__main__":
    main()
