"""`cable-yaw figures`: the paper's Figures 7-12 from the runs behind the tables, their labelled
fast-feasible (T = 12 s) counterparts, and the speed sweep (stability margin) figure.

Every figure is drawn from HDF5 logs only. Runs are shared with `cable-yaw tables` (same folder,
same reuse rule), so after `make tables` only the speed sweep is simulated.
"""

from __future__ import annotations

from pathlib import Path

from cable_yaw.analysis.plots import (
    figure_attitude_errors,
    figure_payload_position_error,
    new_figure,
    save_figure,
)
from cable_yaw.analysis.report import make_console
from cable_yaw.analysis.scene import figure_snapshots
from cable_yaw.io.atomic import write_text_atomic
from cable_yaw.io.runlog import load_run
from cable_yaw.runs.campaign import Job, run_campaign

SPEED_PERIODS = (10.0, 10.5, 11.0, 12.0, 13.0, 14.0, 16.0, 20.0)
# instants of the paper's snapshot figures (t after the yaw switch, s)
FIG11_TIMES = (-0.5, 0.05, 3.0, 6.0)  # (a) before lap 2, (b) just after the yaw command, (c) 3 s, (d) 6 s
FIG12_TIMES = (143.0, 146.0)


def paper_figures(results: dict, out: Path, reading: str = "working") -> list[Path]:
    """Figures 7-12 (and the fast-feasible versions, suffix _T12) from a tables campaign."""
    paths: list[Path] = []
    for traj, fig_att, fig_pos, suffix in (
        ("slow", "fig07", "fig08", ""),
        ("fast", "fig09", "fig10", ""),
        ("fast_feasible", "fig09", "fig10", "_T12"),
    ):
        logs = {c.upper(): load_run(results[f"{reading}_{traj}_{c}"].path) for c in ("gc", "dygc")}
        paths += save_figure(figure_attitude_errors(logs), out / f"{fig_att}_attitude_errors_{traj}{suffix}")
        paths += save_figure(
            figure_payload_position_error(logs), out / f"{fig_pos}_payload_error_{traj}{suffix}"
        )
        if traj != "slow":
            paths += save_figure(
                figure_snapshots(logs["DYGC"], FIG11_TIMES), out / f"fig11_snapshots_dygc{suffix}"
            )
            paths += save_figure(
                figure_snapshots(logs["GC"], FIG12_TIMES), out / f"fig12_snapshots_gc{suffix}"
            )
    return paths


def speed_sweep_jobs(compose, extra: list[str]) -> list[Job]:
    from cable_yaw.runs.tables_job import READINGS

    jobs = []
    for reading, ro in READINGS.items():
        for T in SPEED_PERIODS:
            for c in ("gc", "dygc"):
                ov = [f"controller={c}", "traj=fast", f"traj.period={T:g}", *ro, *extra]
                jobs.append(Job(f"speed_{reading}_T{T:g}_{c}", compose(ov), ov))
    return jobs


def speed_sweep_figure(results: dict, out: Path, extra: list[str] | None = None) -> tuple[list[Path], str]:
    """Time each run lasted (t of divergence, or the full 150 s) against the period T, per
    controller and allocation reading; and the same as a Markdown table."""
    from cable_yaw.runs.tables_job import READINGS

    fig = new_figure((7.0, 4.2))
    ax = fig.add_subplot(1, 1, 1)
    rows = ["| reading | T [s] | GC | DYGC |", "|---|---:|---|---|"]
    styles = {"working": "-", "literal": ":"}
    colours = {"gc": "tab:blue", "dygc": "tab:red"}
    for reading in READINGS:
        ends = {c: [] for c in ("gc", "dygc")}
        for T in SPEED_PERIODS:
            cells = []
            for c in ("gc", "dygc"):
                log = load_run(results[f"speed_{reading}_T{T:g}_{c}"].path)
                st, t_end = log.attrs["status"], float(log.attrs["status_time"])
                ends[c].append(t_end)
                cells.append("completed" if st == "completed" else f"{st} at t = {t_end:.1f} s")
            rows.append(f"| {reading} | {T:g} | {cells[0]} | {cells[1]} |")
        for c in ("gc", "dygc"):
            ax.plot(SPEED_PERIODS, ends[c], styles[reading], marker="o", color=colours[c],
                    label=f"{c.upper()}, {reading} allocation")  # fmt: skip
    ax.axhline(0.0, color="k", lw=0.8, ls="--")
    ax.text(SPEED_PERIODS[-1], 2.0, "yaw switch (t = 0)", ha="right", fontsize=8)
    ax.set_xlabel("figure-eight period T [s] (paper: 10 fast, 20 slow)")
    ax.set_ylabel("run lasted until t [s] (150 = completed)")
    ax.set_title("Stability margin: the fast path at periods T" + (f"\n({' '.join(extra)})" if extra else ""))
    ax.legend(fontsize=8, loc="center right")
    paths = save_figure(fig, out / "speed_sweep")
    table = "\n".join(rows) + "\n"
    if extra:
        table = (
            f"Runs made with the extra overrides: {' '.join(extra)} (not the paper's configuration)\n\n"
            + table
        )
    paths.append(write_text_atomic(out / "speed_sweep.md", table))
    return paths, table


def reproduce_figures(
    table_jobs: list[Job], speed_jobs: list[Job], out: Path, runs: Path, extra: list[str] | None = None
) -> list[Path]:
    console = make_console()
    with console.status("runs for the figures (reused where finished)"):
        results = run_campaign(table_jobs + speed_jobs, runs)
    paths = paper_figures(results, out)
    sweep_paths, table = speed_sweep_figure(results, out, extra)
    paths += sweep_paths
    console.print(table)
    console.print(f"{len(paths)} files in [bold]{out}[/bold]")
    return paths
