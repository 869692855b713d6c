"""The command line: ``cable-yaw run [overrides]`` (a Hydra app; ``-m`` for multirun).

Hydra lives here and in our sweeper plugin (hydra_plugins/cable_yaw_sweeper) and nowhere else. Every
job of the command (one, or each combination of a sweep) is composed and validated before anything
runs, so a bad input is refused with one line naming the field and what is allowed, exit status 2,
and no output directory: a single run here before Hydra starts, a sweep's jobs by the sweeper (which
composes each job once, for validating and running it; :func:`validate_sweep_job`). Each job then
turns the composed config into the plain :class:`~cable_yaw.config.RunConfig` and hands it to the
runner.
"""

from __future__ import annotations

import re
import shutil
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

import hydra
from hydra.core.config_store import ConfigStore
from hydra.core.hydra_config import HydraConfig
from hydra.errors import HydraException
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException, ValidationError

from cable_yaw.config import TRAJECTORY_SCHEMAS, RunConfig, TrajectoryBaseConfig, from_dict
from cable_yaw.params import ParameterError

CONF_DIR = str(Path(__file__).resolve().parent.parent / "conf")
EXPERIMENTS_DIR = str(Path(__file__).resolve().parent.parent / "experiments")
USAGE = """usage: cable-yaw COMMAND [ARGS]

commands:
  tables [OVERRIDES] [--out DIR]
                         reproduce Tables 5 and 6 (and the labelled fast-feasible table) under the
                         working and the paper-literal allocation readings; reuses finished runs.
                         Writes Markdown, CSV and LaTeX to outputs/tables/.
  figures [OVERRIDES] [--out DIR]
                         Figures 7-12 (and their T = 12 s versions) and the speed-sweep figure, as
                         PNG and PDF in outputs/figures/ (runs shared with `tables`).
  plot RUN.h5 [--out DIR]        overview and snapshot figures of any run
  animate RUN.h5 [--out FILE]    a GIF (or .mp4 with ffmpeg) of a run
  sweep-report MULTIRUN_DIR      one row per job (CSV, Markdown) and plots over the swept parameters
  run [-m] [OVERRIDES]   simulate one run (or, with -m, a Hydra multirun sweep); writes run.h5 and
                         metrics.json in the run's output directory. Examples:
                           cable-yaw run controller=dygc traj=fast
                           cable-yaw run -m controller=gc,dygc gains.ky=0.1,0.3,1
                         Hydra's own flags work too: --cfg job, --help, hydra.run.dir=DIR.
"""


def _store_schemas() -> None:
    """The run schema, with ``traj`` typed by the trajectory base schema so that any registered
    trajectory kind composes into it, and each kind's schema as ``traj/schema_KIND`` (what the
    yamls of conf/traj/ start from)."""
    cs = ConfigStore.instance()
    schema = OmegaConf.structured(RunConfig)
    schema.traj = OmegaConf.structured(TrajectoryBaseConfig)
    cs.store(name="run_schema", node=schema)
    for kind, cls in TRAJECTORY_SCHEMAS.items():
        cs.store(group="traj", name=f"schema_{kind}", node=cls)


_store_schemas()
SWEEPER = "hydra_plugins.cable_yaw_sweeper.sweeper.CableYawSweeper"  # conf/config.yaml's hydra/sweeper
EXIT_INTERRUPTED = 130  # the shell's convention for a run stopped by Ctrl-C (its log is still written)
_statuses: list[str] = []  # statuses of the jobs this process ran


class UsageError(Exception):
    """A bad command line or config, reported as one line with exit status 2."""


def _one_line(exc: BaseException) -> str:
    """One line for an error. OmegaConf's refusal of a value (a choice outside its registry's
    enum, a wrong type) is reported as ``field = value: must be one of ...``; Hydra wraps it in a
    "could not merge" message that names neither."""
    cause = exc.__cause__ or exc.__context__
    if isinstance(cause, ValidationError) and getattr(cause, "full_key", None):
        msg = str(getattr(cause, "msg", cause)).split("\n")[0]
        m = re.match(r"Invalid value '(.*)', expected one of \[(.*)\]$", msg)
        if m:
            return f"{cause.full_key} = {m.group(1)!r}: must be one of {m.group(2)}"
        return f"{cause.full_key}: {' '.join(msg.split())}"
    text = " ".join(str(exc).split())
    return text or exc.__class__.__name__


def compose(overrides: list[str] | None = None) -> RunConfig:
    """The typed run config for a list of Hydra overrides (the notebook entry point)."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir

    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        cfg = hydra_compose(config_name="config", overrides=_with_searchpath(list(overrides or [])))
    return to_run_config(cfg)


def to_run_config(cfg: DictConfig) -> RunConfig:
    """The composed Hydra config (resolved, without the hydra node) as a RunConfig dataclass.

    Equal to ``OmegaConf.to_object`` of the config without its hydra node (a test holds them
    together), at a tenth of the cost: the values were validated against the schema when the
    config was composed, so plain containers are enough to build the dataclasses from."""
    data = {
        k: OmegaConf.to_container(v, resolve=True, throw_on_missing=True) if OmegaConf.is_config(v) else v
        for k, v in cfg.items()
        if k != "hydra"
    }
    return from_dict(RunConfig, data)


def _with_searchpath(args: list[str]) -> list[str]:
    """Add experiments/ to Hydra's search path (named sweeps: ``+experiment=NAME``). The override
    goes beside the first other override: Hydra's argparse wants the overrides contiguous."""
    if any(a.startswith("hydra.searchpath") for a in args):
        return list(args)
    extra = f"hydra.searchpath=[file://{EXPERIMENTS_DIR}]"
    i = next((k for k, a in enumerate(args) if "=" in a and not a.startswith("-")), len(args))
    return [*args[:i], extra, *args[i:]]


def _expand_sweep(overrides: list[str]) -> tuple[DictConfig, list[list[str]]]:
    """The config composed with a multirun's fixed overrides (its hydra node included) and every
    job's override list, as Hydra's basic sweeper would run them: the sweeper params of the
    composed config (a named experiment's ``hydra.sweeper.params``) extended and overridden by the
    command line."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra.core.override_parser.overrides_parser import OverridesParser

    parser = OverridesParser.create()
    parsed = parser.parse_overrides(overrides)
    fixed = [o.input_line for o in parsed if not o.is_sweep_override()]
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        base = hydra_compose(config_name="config", overrides=fixed, return_hydra_config=True)
    node = base.hydra.sweeper.get("params")
    params = OmegaConf.to_container(node, resolve=False) if node is not None else {}
    given = {o.get_key_element() for o in parsed}
    from_config = [f"{k}={v}" for k, v in params.items() if k not in given]
    batches = BasicSweeper.split_arguments(parser.parse_overrides(from_config) + parsed, None)
    return base, [job for batch in batches for job in batch]


def _check_writable(run_dir: str, field: str) -> None:
    """Refuse an output directory that cannot be created: probe its nearest existing ancestor
    with a temporary directory (permission bits alone do not tell, e.g. for root or /proc)."""
    p = Path(run_dir).resolve()
    while not p.exists():
        p = p.parent
    try:
        tempfile.TemporaryDirectory(dir=p).cleanup()
    except OSError:
        raise UsageError(f"{field} = {run_dir!r}: the output directory cannot be created in {p}") from None


def _check_job(cfg: DictConfig, multirun: bool) -> None:
    """Our checks of one composed job (hydra node included): its values (the runner's
    ``prepare``) and its output directory."""
    from cable_yaw.sim.runner import prepare

    try:
        run_dir = cfg.hydra.sweep.dir if multirun else cfg.hydra.run.dir
        prepare(to_run_config(cfg))
    except (HydraException, OmegaConfBaseException, ParameterError, ValueError) as exc:
        raise UsageError(_one_line(exc)) from None
    _check_writable(str(run_dir), "hydra.sweep.dir" if multirun else "hydra.run.dir")


def validate_sweep_job(compose_job: Callable[[], DictConfig]) -> DictConfig:
    """Compose one job of a sweep and check it; the sweeper calls this for every job before it
    creates the sweep directory. A bad job stops the command with one line on stderr and exit
    status 2 (a SystemExit, which Hydra lets through and :func:`_cmd_run` returns)."""
    try:
        cfg = compose_job()
        _check_job(cfg, multirun=True)
    except (HydraException, OmegaConfBaseException, ValueError, UsageError) as exc:
        print(f"cable-yaw: error: {_one_line(exc)}", file=sys.stderr)
        raise SystemExit(2) from None
    return cfg


def validate(overrides: list[str], multirun: bool) -> int:
    """Validate the command before Hydra starts; returns the number of jobs. A single run is
    composed and checked here. A sweep's syntax, its fixed overrides (composed once) and its
    expansion are checked here; its jobs are composed and checked by our sweeper
    (:func:`validate_sweep_job`), or here if another sweeper was chosen."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir

    overrides = _with_searchpath(overrides)
    try:
        base, jobs = _expand_sweep(overrides) if multirun else (None, [overrides])
    except (HydraException, OmegaConfBaseException, ValueError) as exc:
        raise UsageError(_one_line(exc)) from None
    if base is not None and base.hydra.sweeper.get("_target_") == SWEEPER:
        return len(jobs)
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        for job in jobs:
            try:
                cfg = hydra_compose(config_name="config", overrides=job, return_hydra_config=True)
            except (HydraException, OmegaConfBaseException, ValueError) as exc:
                raise UsageError(_one_line(exc)) from None
            _check_job(cfg, multirun)
    return len(jobs)


@hydra.main(config_path=CONF_DIR, config_name="config", version_base="1.3")
def _hydra_run(cfg: DictConfig) -> str:
    from cable_yaw.sim.runner import prepare, run

    hc = HydraConfig.get()
    out_dir = Path(hc.runtime.output_dir)
    overrides = list(hc.overrides.task)
    multirun = hc.mode is not None and str(hc.mode).endswith("MULTIRUN")
    tag = f"[{hc.job.num}] {' '.join(overrides)}" if multirun else ""
    try:
        run_cfg = to_run_config(cfg)
        pp = prepare(run_cfg)
    except ParameterError as exc:  # validated before any job ran; kept for direct Hydra use
        _remove_hydra_dir(out_dir)
        print(f"cable-yaw: error: {exc}", file=sys.stderr)
        sys.exit(2)
    if multirun and _finished_with_same_config(out_dir, run_cfg):
        print(f"{tag}: skipped, finished log with the same config in {out_dir}")
        return "skipped"
    try:
        result = run(pp, out_dir, overrides=overrides, show=not multirun, fsync=not multirun)
    except Exception as exc:  # noqa: BLE001 - a failing job is recorded and never stops a sweep
        if not multirun:
            raise
        _record_failed_job(out_dir, exc)
        print(f"{tag}: error ({_one_line(exc)}) ({out_dir})")
        return "error"
    if multirun:
        print(f"{tag}: {result.status} ({out_dir})")
    _statuses.append(result.status)
    if result.status == "interrupted":
        raise KeyboardInterrupt  # stop a sweep too; the interrupted job's log is complete
    return result.status


def _finished_with_same_config(out_dir: Path, cfg: RunConfig) -> bool:
    """True if out_dir holds a complete log and readable metrics of exactly this resolved config
    (sweep jobs are written without fsync: after a system crash this check is what catches a
    damaged file, and the job runs again)."""
    import json

    from cable_yaw.io.runlog import RunLogError, load_run, yaml_load
    from cable_yaw.sim.runner import config_yaml

    if not (out_dir / "run.h5").exists() or not (out_dir / "metrics.json").exists():
        return False
    try:
        log = load_run(out_dir / "run.h5")
        metrics = json.loads((out_dir / "metrics.json").read_text(encoding="utf-8"))
        return log.attrs["config"] == yaml_load(config_yaml(cfg)) and metrics["status"] == log.attrs["status"]
    except (RunLogError, OSError, KeyError, TypeError, ValueError):
        return False


def _record_failed_job(out_dir: Path, exc: BaseException) -> None:
    from cable_yaw.io.runlog import write_json_atomic

    write_json_atomic(out_dir / "metrics.json", {"status": "error", "status_reason": _one_line(exc)})


def _remove_hydra_dir(out_dir: Path) -> None:
    """Remove what Hydra created for a refused job (its .hydra folder, then the folder if empty)."""
    shutil.rmtree(out_dir / ".hydra", ignore_errors=True)
    try:
        out_dir.rmdir()
    except OSError:
        pass


def _cmd_run(args: list[str]) -> int:
    multirun = "-m" in args or "--multirun" in args
    if any(a in ("--help", "-h", "--hydra-help") for a in args):
        sys.argv = ["cable-yaw run", *args]
        _hydra_run()
        return 0
    # Hydra overrides are key=value, +key=value or ~key; the rest are Hydra's flags and their values
    overrides = [a for a in args if not a.startswith("-") and ("=" in a or a.startswith("~"))]
    try:
        validate(overrides, multirun)
    except UsageError as exc:
        print(f"cable-yaw: error: {exc}", file=sys.stderr)
        return 2
    sys.argv = ["cable-yaw run", *_with_searchpath(args)]
    try:
        _hydra_run()
    except SystemExit as exc:
        return int(exc.code or 0)
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    except (HydraException, OmegaConfBaseException, ValueError) as exc:
        print(f"cable-yaw: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    return EXIT_INTERRUPTED if "interrupted" in _statuses else 0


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


def _cmd_tables(args: list[str]) -> int:
    from cable_yaw.analysis.tables_job import reproduce_tables

    try:
        overrides, out = _split_out(args, "outputs/tables")
        _check_writable(str(out), "--out")
        jobs = tables_jobs(overrides)
    except (UsageError, HydraException, OmegaConfBaseException, ParameterError, ValueError) as exc:
        print(f"cable-yaw: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    reproduce_tables(jobs, out)
    return 0


def _cmd_figures(args: list[str]) -> int:
    from cable_yaw.analysis.figures_job import reproduce_figures, speed_sweep_jobs

    try:
        overrides, out = _split_out(args, "outputs/figures")
        _check_writable(str(out), "--out")
        jobs, speed = tables_jobs(overrides), speed_sweep_jobs(compose, overrides)
    except (UsageError, HydraException, OmegaConfBaseException, ParameterError, ValueError) as exc:
        print(f"cable-yaw: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    reproduce_figures(jobs, speed, out, Path("outputs/tables/runs"))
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
        load_run(path)
    except (RunLogError, OSError) as exc:
        raise UsageError(_one_line(exc)) from None
    return path, (out if str(out) not in ("", ".") else None)


def _cmd_plot(args: list[str]) -> int:
    from cable_yaw.analysis.plots import plot_run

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
        raise UsageError(_one_line(exc)) from None
    return 0


def _cmd_sweep_report(args: list[str]) -> int:
    from cable_yaw.analysis.sweeps import sweep_report

    rest, out = _split_out(args, "")
    if len(rest) != 1 or not Path(rest[0]).is_dir():
        raise UsageError("sweep-report takes one MULTIRUN_DIR (a Hydra sweep directory)")
    df, paths = sweep_report(rest[0], out if str(out) not in ("", ".") else None)
    counts = df["status"].value_counts().to_dict() if len(df) else {}
    print(f"{len(df)} jobs ({', '.join(f'{v} {k}' for k, v in counts.items())}); report:")
    for p in paths:
        print(f"  {p}")
    return 0


def tables_jobs(extra: list[str]):
    """The runs behind the tables: {working, literal} allocation readings x {slow, fast,
    fast_feasible} x {gc, dygc}, each composed from conf/ with the user's extra overrides."""
    from cable_yaw.analysis.tables_job import READINGS, SCENARIOS
    from cable_yaw.sim.campaign import Job

    jobs = []
    for reading, reading_overrides in READINGS.items():
        for traj in SCENARIOS:
            for ctrl in ("gc", "dygc"):
                ov = [f"controller={ctrl}", f"traj={traj}", *reading_overrides, *extra]
                jobs.append(Job(f"{reading}_{traj}_{ctrl}", compose(ov), ov))
    return jobs


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help", "help"):
        print(USAGE)
        return 0 if argv else 2
    cmd, rest = argv[0], argv[1:]
    if cmd == "run":
        return _cmd_run(rest)
    commands = {
        "tables": _cmd_tables, "figures": _cmd_figures, "plot": _cmd_plot, "animate": _cmd_animate,
        "sweep-report": _cmd_sweep_report,
    }  # fmt: skip
    if cmd in commands:
        try:
            return commands[cmd](rest)
        except UsageError as exc:
            print(f"cable-yaw: error: {exc}", file=sys.stderr)
            return 2
    allowed = ", ".join(["run", *commands])
    print(
        f"cable-yaw: error: unknown command {cmd!r}; allowed: {allowed} (see cable-yaw --help)",
        file=sys.stderr,
    )
    return 2


if __name__ == "__main__":
    sys.exit(main())
