"""Plant benchmark (``make bench``): µs per 500 Hz step, real-time factor, cold compile, warm load.

Cold compile and warm load are measured in fresh subprocesses with a private numba cache
directory, so the figures do not depend on what this process has already compiled.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from rich.console import Console
from rich.table import Table

from cable_yaw import IntegratorConfig, Plant, PlantConfig

FIRST_RUN = (
    "import time; t = time.perf_counter(); from cable_yaw import Plant; p = Plant(); "
    "p.simulate(p.hover_state(), p.hover_rotor_thrusts(), t_end=0.01); print(time.perf_counter() - t)"
)


def first_run_seconds(cache_dir: str) -> float:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    out = subprocess.run(
        [sys.executable, "-c", FIRST_RUN], env=env, capture_output=True, text=True, check=True
    )
    return float(out.stdout.strip().splitlines()[-1])


def step_time(plant: Plant, t_sim: float = 60.0, repeats: int = 5) -> float:
    """Best-of-`repeats` wall time per plant step (s), from a perturbed hover with live dynamics."""
    y0 = plant.hover_state(x0=(0.0, 4.0, -1.0))
    v = plant.view(y0)
    v.Omega0[:] = (0.1, 0.2, 0.3)
    v.Omega[:] = 0.5
    fcmd = plant.hover_rotor_thrusts() * 1.01
    plant.simulate(y0, fcmd, t_end=0.01)
    n_steps = int(round(t_sim / plant.step_params.h))
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        plant.simulate(y0, fcmd, t_end=t_sim, log_every=50)
        best = min(best, time.perf_counter() - t)
    return best / n_steps


def main() -> None:
    console = Console(width=130)
    table = Table(title="cable-yaw plant benchmark (n = 4, h = 2 ms)")
    for col in ("case", "µs / step", "simulated s / wall s", "target"):
        table.add_column(col)
    for label, plant_cfg, integ in [
        ("Model A, RKMK4", PlantConfig(), IntegratorConfig()),
        ("Model A, RK4 + projection", PlantConfig(), IntegratorConfig(method="rk4_projected")),
        ("Model B, RKMK4", PlantConfig(model="paper_rigid_coupled"), IntegratorConfig()),
    ]:
        dt = step_time(Plant(plant_cfg, integ))
        table.add_row(
            label, f"{dt * 1e6:.2f}", f"{0.002 / dt:,.0f}", "≤ 3 µs" if label == "Model A, RKMK4" else ""
        )
    with tempfile.TemporaryDirectory() as cache:
        cold = first_run_seconds(cache)
        warm = min(first_run_seconds(cache) for _ in range(3))
    table.add_row("cold compile (import + first step, empty cache)", f"{cold:.1f} s", "", "≤ 30 s")
    table.add_row("warm load (import + first step, cached)", f"{warm:.2f} s", "", "≤ 1 s")
    console.print(table)


if __name__ == "__main__":
    main()
