"""Sweep throughput (``make bench``): slow-scenario runs (150 s evaluated after the 42 s preparatory
phase: 192 s simulated) per minute through `cable-yaw run -m`, with the basic launcher (one
process) and the joblib launcher (2 workers). Each job writes its run.h5 and metrics.json. The time
of a one-job sweep (start-up, worker start, first loads) is subtracted; each figure is the best of
REPEATS sweeps (this VM's speed drifts).
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time

from rich.console import Console
from rich.table import Table

JOBS = 30
REPEATS = 2


def sweep_seconds(n_jobs: int, launcher: list[str]) -> float:
    values = ",".join(f"{0.1 + 0.01 * k:.2f}" for k in range(n_jobs))
    with tempfile.TemporaryDirectory() as out:
        t = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "cable_yaw.cli", "run", "-m", "traj=slow", f"gains.ky={values}", *launcher,
             f"hydra.sweep.dir={out}/sweep"],
            check=True, capture_output=True,
        )  # fmt: skip
        return time.perf_counter() - t


def campaign_seconds(n_jobs: int) -> float:
    """The same runs through the Python API in this process (no Hydra per job): run_campaign
    writes each run's log and metrics like a sweep job. The configs are composed beforehand."""
    from cable_yaw import compose
    from cable_yaw.runs.campaign import Job, run_campaign

    jobs = [
        Job(f"ky{k}", compose(["traj=slow", f"gains.ky={0.1 + 0.01 * k:.2f}"]), []) for k in range(n_jobs)
    ]
    with tempfile.TemporaryDirectory() as out:
        t = time.perf_counter()
        run_campaign(jobs, out)
        return time.perf_counter() - t


SCALING_SCRIPT = """
from cable_yaw import compose
from cable_yaw.sim.runner import prepare, simulate
pp = prepare(compose(["traj=slow", "sim.t_end=20"]))
simulate(pp)
import time
t = time.perf_counter()
for _ in range(8):
    simulate(pp)
print(time.perf_counter() - t)
"""


def machine_scaling() -> float:
    """What two processes get done on this machine relative to one: two simulation-only processes
    at once against one alone (2 t_one / t_two). No 2-worker sweep can beat it; on this VM it has
    ranged from ~1.3 to ~2 with the host's load."""

    def timed(k: int) -> float:
        procs = [
            subprocess.Popen([sys.executable, "-c", SCALING_SCRIPT], stdout=subprocess.PIPE, text=True)
            for _ in range(k)
        ]
        return max(float(p.communicate()[0]) for p in procs)

    one = min(timed(1) for _ in range(REPEATS))
    two = min(timed(2) for _ in range(REPEATS))
    return 2.0 * one / two


def main() -> None:
    console = Console(width=130)
    table = Table(
        title=f"cable-yaw sweep throughput ({JOBS} slow runs of 192 s simulated each, best of {REPEATS})"
    )
    for c in ("launcher", "wall time", "start-up (1 job)", "runs / minute", "target"):
        table.add_column(c)
    results = {}
    for label, launcher in (
        ("basic (one process)", []),
        ("joblib, 2 workers", ["hydra/launcher=joblib", "hydra.launcher.n_jobs=2"]),
    ):
        sweep_seconds(2, launcher)  # warm caches
        one = min(sweep_seconds(1, launcher) for _ in range(REPEATS))
        total = min(sweep_seconds(JOBS, launcher) for _ in range(REPEATS))
        rate = (JOBS - 1) / max(total - one, 1e-9) * 60.0
        results[label] = rate
        table.add_row(label, f"{total:.1f} s", f"{one:.1f} s", f"{rate:.0f}",
                      "≥ 100" if "basic" in label else "≥ 1.6 x basic")  # fmt: skip
    speedup = results["joblib, 2 workers"] / results["basic (one process)"]
    table.add_row("joblib / basic", "", "", f"{speedup:.2f} x", "≥ 1.6 x")
    table.add_row("machine: 2 processes / 1 (the ceiling)", "", "", f"{machine_scaling():.2f} x", "")
    campaign_seconds(1)  # warm
    total = min(campaign_seconds(JOBS) for _ in range(REPEATS))
    rate = JOBS / total * 60.0
    table.add_row("Python API (run_campaign), no Hydra", f"{total:.1f} s", "", f"{rate:.0f}", "")
    console.print(table)


if __name__ == "__main__":
    main()
