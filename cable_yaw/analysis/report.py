"""Terminal output of a run: a rich progress bar in simulated seconds and the metrics table."""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table


def make_console() -> Console:
    """A rich console; when output goes to a file or pipe (80 columns by default) wide enough
    for the paper's tables."""
    return Console() if sys.stdout.isatty() else Console(width=150)


@contextmanager
def progress_bar(label: str, console: Console | None = None) -> Iterator[Callable[[float, float], None]]:
    """A progress bar over simulated time; yields ``advance(t_sim, t_total)``."""
    progress = Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        TextColumn("{task.completed:6.1f} / {task.total:.1f} s simulated"),
        TimeElapsedColumn(),
        console=console,
        transient=False,
    )
    with progress:
        task = progress.add_task(label, total=1.0)

        def advance(t_sim: float, t_total: float) -> None:
            progress.update(task, completed=t_sim, total=t_total)

        yield advance


def _fmt(v: Any, digits: int = 3) -> str:
    if v is None:
        return "—"
    if isinstance(v, list):
        return ", ".join(_fmt(x, digits) for x in v)
    if isinstance(v, float):
        return f"{v:.{digits}g}" if abs(v) < 1e-3 and v != 0 else f"{v:.{digits}f}"
    return str(v)


METRIC_ROWS = (
    ("status", "status", ""),
    ("status_reason", "reason", ""),
    ("status_time", "ended at t", "s"),
    ("eval_window", "evaluation window t", "s"),
    ("payload_position_rmse", "payload position RMSE x, y, z", "m"),
    ("payload_tilt_rmse_deg", "payload tilt RMSE", "deg"),
    ("payload_heading_rmse_deg", "payload heading RMSE", "deg"),
    ("quadrotor_tilt_rmse_deg", "quadrotor tilt RMSE Q1…Qn", "deg"),
    ("quadrotor_heading_rmse_deg", "quadrotor heading RMSE Q1…Qn", "deg"),
    ("cable_swing_rms_deg_worst", "cable swing RMS (worst cable)", "deg"),
    ("cable_swing_max_deg", "cable swing max", "deg"),
    ("min_tension", "minimum cable tension", "N"),
    ("max_rotor_saturation_fraction", "rotor saturation (worst quadrotor)", "fraction"),
    ("quadrotor_tilt_growth_deg_per_100s", "tilt-error envelope growth Q1…Qn", "deg / 100 s"),
    ("wall_time_s", "simulation wall time", "s"),
)


def print_run_summary(metrics: dict, path: Path | str, console: Console | None = None) -> None:
    """The metrics of one run as a table, and where its log is."""
    console = console or Console()
    table = Table(title="cable-yaw run")
    table.add_column("metric")
    table.add_column("value", justify="right")
    table.add_column("unit")
    for key, label, unit in METRIC_ROWS:
        if key in metrics:
            table.add_row(label, _fmt(metrics[key]), unit)
    console.print(table)
    console.print(f"log: [bold]{path}[/bold]")
