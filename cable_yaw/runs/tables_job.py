"""`cable-yaw tables`: run (or reuse) the runs behind Tables 5 and 6 and print and write them.

Every comparison names its allocation reading, because that choice decided the GC/DYGC ordering
in a prototype (docs/MODEL.md §16): the working reading (yaw-last allocation with conditional yaw
anti-windup) and the paper's literal one (per-rotor clipping, no anti-windup) are both run.
"""

from __future__ import annotations

from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from cable_yaw.analysis.paper_values import TABLE5_SLOW, TABLE6_FAST
from cable_yaw.analysis.report import make_console
from cable_yaw.analysis.tables import (
    ComparisonTable,
    comparison_from_logs,
    rich_table,
    to_markdown,
    write_table,
)
from cable_yaw.io.atomic import write_text_atomic
from cable_yaw.runs.campaign import Job, run_campaign

READINGS = {
    "working": [],
    "literal": ["controller.allocation=clip", "controller.yaw_antiwindup=none"],
}
READING_NOTES = {
    "working": "Allocation reading: yaw-last with conditional yaw anti-windup (docs/MODEL.md §16, a reading; "
    "the paper's text: per-rotor clipping).",
    "literal": "Allocation reading: the paper's literal per-rotor clipping, no anti-windup.",
}
SCENARIOS = ("slow", "fast", "fast_feasible")
# the paper's two controllers, then the columns that are ours (label of the column)
CONTROLLERS = ("gc", "dygc", "tilt_prioritized")
EXTRA_COLUMNS = {"tilt_prioritized": "Tilt-prioritized (not in the paper)"}
TITLES = {
    "slow": ("Table 5 — slow figure-eight (56), T = 20 s", TABLE5_SLOW),
    "fast": ("Table 6 — fast figure-eight (57), T = 10 s", TABLE6_FAST),
    "fast_feasible": (
        "Table 6b (NOT in the paper) — the fast path slowed to T = 12 s (fast-feasible variant); "
        "paper columns are Table 6's, for reference",
        TABLE6_FAST,
    ),
}
COMMON_NOTE = (
    "Other readings: the defaults of conf/ (Model A, inertia-scaled payload PD, 500 Hz attitude layer, "
    "C3 preparatory phase). Improvement = (GC - DYGC)/GC x 100."
)


def extra_label(extra: list[str]) -> str:
    """What the titles say of the user's extra overrides (none: the defaults of conf/)."""
    return f" [NOT the paper's configuration: {' '.join(extra)}]" if extra else ""


def build_tables(
    results: dict, readings=tuple(READINGS), extra: list[str] | None = None
) -> dict[str, ComparisonTable]:
    """All tables from the logs of a finished campaign (``results[name].path``); the titles name
    the ``extra`` overrides the runs were made with."""
    tables = {}
    for reading in readings:
        for traj in SCENARIOS:
            title, paper = TITLES[traj]
            title += extra_label(list(extra or []))
            gc, dygc = results[f"{reading}_{traj}_gc"].path, results[f"{reading}_{traj}_dygc"].path
            others = {
                label: results[f"{reading}_{traj}_{ctrl}"].path
                for ctrl, label in EXTRA_COLUMNS.items()
                if f"{reading}_{traj}_{ctrl}" in results
            }
            note = f"{READING_NOTES[reading]} {COMMON_NOTE}"
            tables[f"{traj}_{reading}"] = comparison_from_logs(gc, dygc, paper, title, note, others)
    return tables


def reproduce_tables(
    jobs: list[Job], out: Path, console: Console | None = None, extra: list[str] | None = None
) -> dict[str, ComparisonTable]:
    console = console or make_console()
    progress = Progress(
        TextColumn("[bold]runs"), BarColumn(), MofNCompleteColumn(), TextColumn("{task.description}"),
        TimeElapsedColumn(), console=console,
    )  # fmt: skip
    with progress:
        task = progress.add_task("", total=len(jobs))

        def advance(name: str, k: int, total: int) -> None:
            progress.update(task, completed=k, description=name)

        results = run_campaign(jobs, out / "runs", advance)
    reused = sum(r.reused for r in results.values())
    console.print(f"{len(results)} runs ({reused} reused from {out / 'runs'})")
    tables = build_tables(results, extra=extra)
    index = [f"# cable-yaw: Tables 5 and 6 reproduced{extra_label(list(extra or []))}", ""]
    for name, table in tables.items():
        console.print(rich_table(table))
        write_table(table, out / f"table_{name}")
        index.append(to_markdown(table))
    write_text_atomic(out / "tables.md", "\n".join(index))
    console.print(f"tables: [bold]{out}[/bold] (Markdown, CSV, LaTeX; all in {out / 'tables.md'})")
    return tables
