"""The front ends of the subcommands other than ``run``: ``tables``, ``figures``, ``plot``,
``animate`` and ``sweep-report`` (argument parsing and checks; the work is in :mod:`cable_yaw.runs`
and :mod:`cable_yaw.analysis`)."""

from __future__ import annotations

from pathlib import Path

from hydra.errors import HydraException
from omegaconf.errors import OmegaConfBaseException

from cable_yaw.cli.app import UsageError, check_config, check_writable, compose, cut, one_line, print_error
from cable_yaw.params import ParameterError

# what a table means: the runs behind Tables 5 and 6 choose these; an override of them is refused
TABLE_KEYS = ("controller", "traj", "controller.name", "controller.allocation", "controller.yaw_antiwindup")


def _split_out(args: list[str], default: str) -> tuple[list[str], Path]:
    out = default
    rest = []
    it = iter(args)
    for a in it:
        if a == "--out":
            out = next(it, None)
            if out is None:
                raise UsageError("--out needs a directory")
        elif a.startswith("--out="):
            out = a.split("=", 1)[1]
        else:
            rest.append(a)
    return rest, Path(out)


def _table_overrides(overrides: list[str]) -> list[str]:
    """Refuse an override that would change what a table means (which controller, which
    trajectory, which allocation reading: the tables choose those); return the others, which
    label the output."""
    for o in overrides:
        key = o.partition("=")[0].lstrip("+~")
        if key in TABLE_KEYS or key.startswith("traj.") or key.startswith("hydra"):
            raise UsageError(
                f"{cut(o, 80)}: the tables choose {key} themselves (Table 5 is the slow path, Table 6"
                " the fast one, GC against DYGC under both allocation readings); for other runs use"
                " `cable-yaw run`"
            )
    return list(overrides)


def _campaign_jobs(jobs: list) -> list:
    """Validate every job of a campaign like `run` does (labels, size, values)."""
    for job in jobs:
        check_config(job.cfg)
    return jobs


def _cmd_tables(args: list[str]) -> int:
    from cable_yaw.runs.tables_job import reproduce_tables

    try:
        overrides, out = _split_out(args, "outputs/tables")
        check_writable(str(out), "--out")
        extra = _table_overrides(overrides)
        jobs = _campaign_jobs(tables_jobs(extra))
    except (UsageError, HydraException, OmegaConfBaseException, ParameterError, ValueError) as exc:
        print_error(one_line(exc))
        return 2
    reproduce_tables(jobs, out, extra=extra)
    return 0


def _cmd_figures(args: list[str]) -> int:
    from cable_yaw.runs.figures_job import reproduce_figures, speed_sweep_jobs

    try:
        overrides, out = _split_out(args, "outputs/figures")
        check_writable(str(out), "--out")
        extra = _table_overrides(overrides)
        for o in extra:  # the figures plot time series: every dataset at the full rate
            key, _, value = o.partition("=")
            if key.lstrip("+~") == "sim.log" and value != "full":
                raise UsageError(f"{cut(o, 80)}: the figures plot time series and need sim.log=full")
        jobs, speed = _campaign_jobs(tables_jobs(extra)), _campaign_jobs(speed_sweep_jobs(compose, extra))
    except (UsageError, HydraException, OmegaConfBaseException, ParameterError, ValueError) as exc:
        print_error(one_line(exc))
        return 2
    reproduce_figures(jobs, speed, out, Path("outputs/tables/runs"), extra=extra)
    return 0


def _run_file(args: list[str], what: str) -> tuple[Path, Path | None]:
    rest, out = _split_out(args, "")
    if len(rest) != 1:
        raise UsageError(f"{what} takes one RUN.h5 (got {len(rest)} arguments)")
    path = Path(rest[0])
    if path.is_dir():
        path = path / "run.h5"
    from cable_yaw.io.runlog import RunLogError, load_run

    try:
        log = load_run(path)
    except (RunLogError, OSError) as exc:
        raise UsageError(one_line(exc)) from None
    if log.form != "full":  # the overview and the snapshots need every dataset at the full rate
        raise UsageError(
            f"{cut(str(path), 200)}: a {log.form} log (sim.log={log.form}) holds only the metrics' inputs at"
            f" {log.attrs.get('sample_hz', 0):g} Hz; {what} needs a full log (run again with sim.log=full)"
        )
    out_path = out if str(out) not in ("", ".") else None
    if out_path is not None:
        check_writable(str(out_path if what == "plot" else out_path.parent), "--out")
    return path, out_path


def _cmd_plot(args: list[str]) -> int:
    from cable_yaw.analysis.scene import plot_run

    path, out = _run_file(args, "plot")
    for p in plot_run(path, out):
        print(p)
    return 0


def _cmd_animate(args: list[str]) -> int:
    from cable_yaw.analysis.animate import animate_run

    path, out = _run_file(args, "animate")
    try:
        print(animate_run(path, out))
    except (ValueError, RuntimeError) as exc:
        raise UsageError(one_line(exc)) from None
    return 0


def _cmd_sweep_report(args: list[str]) -> int:
    from cable_yaw.analysis.sweeps import SWEEP_FOLDER, collect, sweep_report

    rest, out = _split_out(args, "")
    if len(rest) != 1 or not Path(rest[0]).is_dir():
        raise UsageError(f"sweep-report takes one MULTIRUN_DIR ({SWEEP_FOLDER})")
    if not len(collect(rest[0])):
        raise UsageError(f"{cut(rest[0], 200)} holds no sweep job: {SWEEP_FOLDER}")
    if str(out) not in ("", "."):
        check_writable(str(out), "--out")
    df, paths = sweep_report(rest[0], out if str(out) not in ("", ".") else None)
    counts = df["status"].value_counts().to_dict() if len(df) else {}
    print(f"{len(df)} jobs ({', '.join(f'{v} {k}' for k, v in counts.items())}); report:")
    for p in paths:
        print(f"  {p}")
    return 0


def tables_jobs(extra: list[str]):
    """The runs behind the tables: {working, literal} allocation readings x {slow, fast,
    fast_feasible} x {gc, dygc, tilt_prioritized}, each composed from conf/ with the user's extra
    overrides."""
    from cable_yaw.runs.campaign import Job
    from cable_yaw.runs.tables_job import CONTROLLERS, READINGS, SCENARIOS

    jobs = []
    for reading, reading_overrides in READINGS.items():
        for traj in SCENARIOS:
            for ctrl in CONTROLLERS:
                ov = [f"controller={ctrl}", f"traj={traj}", *reading_overrides, *extra]
                jobs.append(Job(f"{reading}_{traj}_{ctrl}", compose(ov), ov))
    return jobs
