"""The Hydra app behind ``cable-yaw run [overrides]`` (``-m`` for multirun): the schemas' store,
composition, the conversion to :class:`~cable_yaw.config.RunConfig`, the ``@hydra.main`` task and
the validation of every job of a sweep; and the error reporting the other front ends share.

Hydra lives in this package and in our sweeper plugin (hydra_plugins/cable_yaw_sweeper). Every
job of the command (one, or each combination of a sweep) is composed and validated before anything
runs, so a bad input is refused with one line naming the field and what is allowed, exit status 2,
and no output directory: a single run here before Hydra starts, a sweep's jobs by the sweeper (which
composes each job once, for validating and running it; :func:`validate_sweep_job`). Each job then
turns the composed config into the plain :class:`~cable_yaw.config.RunConfig` and hands it to the
runner.
"""

from __future__ import annotations

import os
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

from cable_yaw.config import RunConfig, TrajectoryBaseConfig, check_known_keys, from_dict, trajectory_schemas
from cable_yaw.params import ParameterError

CONF_DIR = str(Path(__file__).resolve().parents[2] / "conf")
EXPERIMENTS_DIR = str(Path(__file__).resolve().parents[2] / "experiments")


def _store_schemas() -> None:
    """The run schema, with ``traj`` typed by the trajectory base schema so that any registered
    trajectory kind composes into it, and each kind's schema as ``traj/schema_KIND`` (what the
    yamls of conf/traj/ start from)."""
    cs = ConfigStore.instance()
    schema = OmegaConf.structured(RunConfig)
    schema.traj = OmegaConf.structured(TrajectoryBaseConfig)
    cs.store(name="run_schema", node=schema)
    for kind, cls in trajectory_schemas().items():
        cs.store(group="traj", name=f"schema_{kind}", node=cls)


_store_schemas()
SWEEPER = "hydra_plugins.cable_yaw_sweeper.sweeper.CableYawSweeper"  # conf/config.yaml's hydra/sweeper
# hydra/sweeper=cable_yaw_optuna (conf/hydra/sweeper/): validates its search space and every trial itself
OPTUNA_SWEEPER = "hydra_plugins.cable_yaw_optuna.sweeper.CableYawOptunaSweeper"
OWN_SWEEPERS = (SWEEPER, OPTUNA_SWEEPER)
STOCK_OPTUNA = "hydra_plugins.hydra_optuna_sweeper.optuna_sweeper.OptunaSweeper"
EXIT_INTERRUPTED = 130  # the shell's convention for a run stopped by Ctrl-C (its log is still written)
EXIT_OS_ERROR = 1  # the system failed a command (a full disk, an unreadable file): one line naming the path
MAX_LINE = 400  # characters of an error line (a pasted 20 kB value is cut, its length said)
# labels that reach file and folder names: a letter or digit, then letters, digits and _ . + , = -
LABEL_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+,=-]{0,63}")
_statuses: list[str] = []  # statuses of the jobs this process ran


class UsageError(Exception):
    """A bad command line or config, reported as one line with exit status 2."""


def cut(text: str, limit: int = MAX_LINE) -> str:
    if len(text) <= limit:
        return text
    return f"{text[: limit - 40]}... ({len(text)} characters, cut)"


def one_line(exc: BaseException) -> str:
    """One line for an error, cut to :data:`MAX_LINE`. OmegaConf's refusal of a value (a choice
    outside its registry's enum, a wrong type) is reported as ``field = value: must be one of
    ...``; Hydra wraps it in a "could not merge" message that names neither. Otherwise the reason
    Hydra keeps in the cause of its 'Error merging override' (e.g. which type was expected) is
    added."""
    cause = exc.__cause__ or exc.__context__
    if isinstance(cause, ValidationError) and getattr(cause, "full_key", None):
        msg = str(getattr(cause, "msg", cause)).split("\n")[0]
        m = re.match(r"Invalid value '(.*)', expected one of \[(.*)\]$", msg)
        if m:
            return cut(f"{cause.full_key} = {m.group(1)!r}: must be one of {m.group(2)}")
        return cut(f"{cause.full_key}: {' '.join(msg.split())}")
    text = " ".join(str(exc).split()) or exc.__class__.__name__
    if cause is not None and text.startswith("Error merging override"):
        reason = " ".join(str(cause).split("\n")[0].split())
        if reason:
            text = f"{text}: {reason}"
    return cut(text)


def print_error(message: str) -> None:
    print(f"cable-yaw: error: {cut(' '.join(str(message).split()))}", file=sys.stderr)


def os_error_line(exc: OSError) -> str:
    """An OS error as one line naming the path (``cannot write /x/run.h5: No space left on device``)."""
    where = exc.filename if exc.filename is not None else ""
    what = exc.strerror or one_line(exc)
    return f"{where}: {what}" if where else what


def check_labels(cfg: RunConfig) -> None:
    """Refuse a label that would reach a file or folder name unescaped (every ``name`` field of
    the config: e.g. ``traj.name`` is part of the default run folder)."""
    import dataclasses

    def walk(obj: object, prefix: str) -> None:
        for f in dataclasses.fields(obj):
            value = getattr(obj, f.name)
            if dataclasses.is_dataclass(value):
                walk(value, f"{prefix}{f.name}.")
            elif f.name == "name" and isinstance(value, str) and not LABEL_RE.fullmatch(value):
                raise ParameterError(
                    f"{prefix}{f.name} = {cut(repr(value), 80)}: a label is used in folder names: 1 to 64"
                    " letters, digits and _ . + , = - (starting with a letter or digit)"
                )

    walk(cfg, "")


def duplicate_overrides(overrides: list[str]) -> list[str]:
    """Warnings for keys given more than once (Hydra uses the last value; the run says so)."""
    seen: dict[str, list[str]] = {}
    for o in overrides:
        key, sep, value = o.partition("=")
        if sep:
            seen.setdefault(key.lstrip("+~"), []).append(value)
    return [
        f"{k} given {len(v)} times ({', '.join(cut(x, 40) for x in v)}): the last value is used"
        for k, v in seen.items()
        if len(v) > 1
    ]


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
        try:
            base = hydra_compose(config_name="config", overrides=fixed, return_hydra_config=True)
        except (HydraException, OmegaConfBaseException) as exc:  # e.g. a tuning experiment on a grid sweeper
            if "not in 'CableYawSweeperConf'" in str(exc) or "not in 'OptunaSweeperConf'" in str(exc):
                raise UsageError(
                    f"{one_line(exc)} (a tuning study needs hydra/sweeper=cable_yaw_optuna)"
                ) from None
            raise
    if base.hydra.sweeper.get("_target_") == STOCK_OPTUNA:
        raise UsageError(
            "hydra/sweeper=optuna: the stock Optuna sweeper validates no trial and needs a numeric task"
            " result; use hydra/sweeper=cable_yaw_optuna (hydra_plugins/cable_yaw_optuna)"
        )
    if base.hydra.sweeper.get("_target_") == OPTUNA_SWEEPER:  # a search space, not a list of jobs
        return base, []
    node = base.hydra.sweeper.get("params")
    params = OmegaConf.to_container(node, resolve=False) if node is not None else {}
    given = {o.get_key_element() for o in parsed}
    from_config = [f"{k}={v}" for k, v in params.items() if k not in given]
    batches = BasicSweeper.split_arguments(parser.parse_overrides(from_config) + parsed, None)
    return base, [job for batch in batches for job in batch]


def check_writable(run_dir: str, field: str) -> None:
    """Refuse an output directory that cannot be created: an empty one (it would be the working
    directory), a name longer than the file system allows, a file in its way; then probe its
    nearest existing ancestor with a temporary directory (permission bits alone do not tell, e.g.
    for root or /proc)."""
    if not str(run_dir).strip():
        raise UsageError(f"{field} is empty: give the folder the run writes into")
    shown = cut(repr(str(run_dir)), 120)
    p = Path(run_dir).absolute()
    try:
        while not p.exists():
            p = p.parent
    except OSError as exc:
        raise UsageError(f"{field} = {shown}: {os_error_line(exc)}") from None
    if not p.is_dir():
        raise UsageError(f"{field} = {shown}: {p} is a file, not a folder")
    name_max = os.pathconf(p, "PC_NAME_MAX") if hasattr(os, "pathconf") else 255
    for part in Path(run_dir).parts:
        if len(part.encode()) > name_max:
            raise UsageError(
                f"{field} = {shown}: the folder name {cut(part, 40)!r} has {len(part.encode())} bytes,"
                f" more than the {name_max} the file system allows (a label too long?)"
            )
    try:
        tempfile.TemporaryDirectory(dir=p).cleanup()
    except OSError:
        raise UsageError(f"{field} = {shown}: the output directory cannot be created in {p}") from None


def check_config(run_cfg: RunConfig, out_dir: str | None = None):
    """Our checks of one run config, before anything is allocated or written: its labels, its
    size (:func:`~cable_yaw.runs.size.check_run_size`: memory, and disk in ``out_dir``) and its
    values (``prepare``). Returns the prepared run; raises ParameterError."""
    from cable_yaw.runs.size import check_prepared_size, check_run_size
    from cable_yaw.sim.runner import prepare

    check_known_keys(run_cfg)
    check_labels(run_cfg)
    try:
        pp = prepare(run_cfg)
    except (OverflowError, MemoryError):  # e.g. traj.ascent_time = 1e308: the step count overflows
        check_run_size(run_cfg, out_dir)  # names the field and the numbers
        raise
    check_prepared_size(pp, out_dir)
    return pp


def _check_job(cfg: DictConfig, multirun: bool) -> None:
    """Our checks of one composed job (hydra node included): its values (the runner's
    ``prepare``) and its output directory."""
    try:
        run_dir = cfg.hydra.sweep.dir if multirun else cfg.hydra.run.dir
        run_cfg = to_run_config(cfg)
    except (HydraException, OmegaConfBaseException, ParameterError, ValueError) as exc:
        raise UsageError(one_line(exc)) from None
    check_writable(str(run_dir or ""), "hydra.sweep.dir" if multirun else "hydra.run.dir")
    try:
        check_config(run_cfg, str(run_dir))
    except (ParameterError, ValueError, OverflowError) as exc:
        raise UsageError(one_line(exc)) from None
    return str(run_dir)


def check_sweep_job(compose_job: Callable[[], DictConfig]) -> tuple[DictConfig | None, str | None]:
    """Compose one job of a sweep and check it: (its config, None), or (None, the one-line reason
    it is refused)."""
    try:
        cfg = compose_job()
        _check_job(cfg, multirun=True)
    except (HydraException, OmegaConfBaseException, ValueError, UsageError) as exc:
        return None, one_line(exc)
    return cfg, None


def validate_sweep_job(compose_job: Callable[[], DictConfig], context: str = "") -> DictConfig:
    """Compose one job of a sweep and check it; the sweeper calls this for every job before it
    creates the sweep directory. A bad job stops the command with one line on stderr and exit
    status 2 (a SystemExit, which Hydra lets through and :func:`cmd_run` returns); ``context``
    starts that line (e.g. which Monte Carlo distribution the job probes)."""
    cfg, reason = check_sweep_job(compose_job)
    if cfg is None:
        print(f"cable-yaw: error: {cut(context + reason)}", file=sys.stderr)
        raise SystemExit(2)
    return cfg


def validate(overrides: list[str], multirun: bool) -> tuple[int, str | None]:
    """Validate the command before Hydra starts; returns the number of jobs and (a single run)
    its resolved output folder. A single run is
    composed and checked here. A sweep's syntax, its fixed overrides (composed once) and its
    expansion are checked here; its jobs are composed and checked by our sweeper
    (:func:`validate_sweep_job`), or here if another sweeper was chosen."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir

    overrides = _with_searchpath(overrides)
    try:
        base, jobs = _expand_sweep(overrides) if multirun else (None, [overrides])
    except (HydraException, OmegaConfBaseException, ValueError) as exc:
        raise UsageError(one_line(exc)) from None
    if base is not None and base.hydra.sweeper.get("_target_") in OWN_SWEEPERS:
        return len(jobs), None
    run_dir = None
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        for job in jobs:
            try:
                cfg = hydra_compose(config_name="config", overrides=job, return_hydra_config=True)
            except (HydraException, OmegaConfBaseException, ValueError) as exc:
                raise UsageError(one_line(exc)) from None
            run_dir = _check_job(cfg, multirun)
    return len(jobs), (None if multirun else run_dir)


@hydra.main(config_path=CONF_DIR, config_name="config", version_base="1.3")
def _hydra_run(cfg: DictConfig) -> str:
    from cable_yaw.runs.campaign import reusable_status
    from cable_yaw.runs.locks import RunDirBusy
    from cable_yaw.runs.run import RunInterrupted, run

    hc = HydraConfig.get()
    out_dir = Path(hc.runtime.output_dir)
    overrides = list(hc.overrides.task)
    multirun = hc.mode is not None and str(hc.mode).endswith("MULTIRUN")
    tag = f"[{hc.job.num}] {cut(' '.join(overrides), 1000)}" if multirun else ""
    try:
        run_cfg = to_run_config(cfg)
        pp = check_config(run_cfg)
    except ParameterError as exc:  # validated before any job ran; kept for direct Hydra use
        _remove_hydra_dir(out_dir)
        print_error(str(exc))
        sys.exit(2)
    warnings = duplicate_overrides(overrides)
    for w in warnings:
        print(f"cable-yaw: warning: {tag + ': ' if tag else ''}{w}", file=sys.stderr)
    if multirun and (done := reusable_status(out_dir, run_cfg)) is not None:
        print(skipped_line(tag, done, out_dir))
        return "skipped"
    try:
        result = run(
            pp, out_dir, overrides=overrides, show=not multirun, fsync=not multirun, warnings=warnings
        )
    except RunDirBusy as exc:  # another process's run: never write into its folder
        print_error(str(exc))
        sys.exit(2)
    except RunInterrupted as exc:
        if multirun:
            print(f"{tag}: {exc.result.status}, then interrupted ({out_dir})")
        _statuses.append(exc.result.status)
        raise
    except Exception as exc:  # noqa: BLE001 - a failing job is recorded and never stops a sweep
        if not multirun and isinstance(exc, OSError):  # the edge: e.g. a full disk, one line naming the path
            print_error(f"cannot write {os_error_line(exc)}")
            sys.exit(EXIT_OS_ERROR)
        if not multirun and isinstance(exc, ParameterError):  # e.g. the disk filled since the check
            print_error(str(exc))
            sys.exit(2)
        if not multirun:
            raise
        _record_failed_job(out_dir, exc)
        print(f"{tag}: error ({one_line(exc)}) ({out_dir})")
        return "error"
    if multirun:
        print(f"{tag}: {result.status} ({out_dir})")
    _statuses.append(result.status)
    if result.status == "interrupted":
        raise KeyboardInterrupt  # stop a sweep too; the interrupted job's log is complete
    return result.status


SKIPPED_MARK = ": skipped, a "  # what a reused job's line says (tools that read job output match it)


def skipped_line(tag: str, status: str, out_dir: Path | str) -> str:
    """The line a sweep job prints when its finished run is reused."""
    return f"{tag}{SKIPPED_MARK}{status} run of the same config and code is in {out_dir}"


def _record_failed_job(out_dir: Path, exc: BaseException) -> None:
    from cable_yaw.io.atomic import write_json_atomic

    reason = os_error_line(exc) if isinstance(exc, OSError) else one_line(exc)
    try:
        write_json_atomic(out_dir / "metrics.json", {"status": "error", "status_reason": reason})
    except OSError as write_exc:  # e.g. the full disk that failed the job: say so, go on
        print_error(f"cannot record the failed job: {os_error_line(write_exc)}")


def _remove_hydra_dir(out_dir: Path) -> None:
    """Remove what Hydra created for a refused job (its .hydra folder, then the folder if empty)."""
    shutil.rmtree(out_dir / ".hydra", ignore_errors=True)
    try:
        out_dir.rmdir()
    except OSError:
        pass


HYDRA_FLAGS = (
    "--help", "-h", "--hydra-help", "--version", "--cfg", "-c", "--resolve", "--package", "-p", "--run", "-r",
    "--multirun", "-m", "--shell-completion", "-sc", "--config-path", "-cp", "--config-name", "-cn",
    "--config-dir", "-cd", "--experimental-rerun", "--info", "-i",
)  # fmt: skip


def cmd_run(args: list[str]) -> int:
    unknown = [a for a in args if a.startswith("-") and a.split("=", 1)[0] not in HYDRA_FLAGS]
    if unknown:  # Hydra's parser would print its whole usage
        raise UsageError(
            f"run: unknown option {cut(unknown[0], 60)!r}; run takes overrides KEY=VALUE and Hydra's"
            " flags (cable-yaw run --help)"
        )
    multirun = "-m" in args or "--multirun" in args
    if any(a in ("--help", "-h", "--hydra-help") for a in args):
        sys.argv = ["cable-yaw run", *args]
        _hydra_run()
        return 0
    # Hydra overrides are key=value, +key=value or ~key; the rest are Hydra's flags and their values
    overrides = [a for a in args if not a.startswith("-") and ("=" in a or a.startswith("~"))]
    try:
        _, run_dir = validate(overrides, multirun)
    except UsageError as exc:
        print_error(str(exc))
        return 2
    if run_dir is not None and all(a in overrides for a in args):
        # a single run: hold its folder before Hydra writes its record there, and have Hydra use
        # exactly the folder that was checked (${now:...} resolves again otherwise)
        return _locked_single_run(args, run_dir)
    return _launch(args)


def _locked_single_run(args: list[str], run_dir: str) -> int:
    from cable_yaw.runs.locks import LOCK_NAME, RunDirBusy, lock_run_dir

    # Hydra's grammar would read quotes, backslashes and ${...} in the folder name: pass it only plain
    plain = not any(c in run_dir for c in "'\\$")
    extra = [f"hydra.run.dir='{run_dir}'"] if plain else []
    existed = Path(run_dir).exists()
    try:
        with lock_run_dir(run_dir):
            code = _launch([*args, *extra])
        if code == 2 and not existed:  # refused by Hydra itself: leave nothing behind
            (Path(run_dir) / LOCK_NAME).unlink(missing_ok=True)
            _remove_hydra_dir(Path(run_dir))
        return code
    except RunDirBusy as exc:
        print_error(str(exc))
        return 2
    except OSError as exc:
        print_error(f"cannot create the run folder: {os_error_line(exc)}")
        return EXIT_OS_ERROR


def _launch(args: list[str]) -> int:
    sys.argv = ["cable-yaw run", *_with_searchpath(args)]
    # Hydra prints its own traceback and exits 1 for an error it meets (e.g. a launcher option the
    # launcher refuses: hydra.launcher.n_jobs=0); have it raise instead, so that the lines below
    # report it as one line
    os.environ["HYDRA_FULL_ERROR"] = "1"
    try:
        _hydra_run()
    except SystemExit as exc:
        return int(exc.code or 0)
    except KeyboardInterrupt as exc:
        path = getattr(getattr(exc, "result", None), "path", None)
        print(
            f"cable-yaw: interrupted (Ctrl-C){f'; the log is complete: {path}' if path else ''}",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
    except (HydraException, OmegaConfBaseException, ValueError) as exc:
        print_error(one_line(exc))
        return 2
    except OSError as exc:  # e.g. a full disk: one line naming the path
        print_error(f"cannot write {os_error_line(exc)}")
        return EXIT_OS_ERROR
    return EXIT_INTERRUPTED if "interrupted" in _statuses else 0
