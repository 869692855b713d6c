"""The runner: typed config -> validated parameters -> compiled closed loop -> log and metrics.

No Hydra here: :func:`prepare` takes a :class:`~cable_yaw.config.RunConfig` (a plain dataclass,
or what the CLI turned the composed Hydra config into), validates everything before anything is
simulated or written, and :func:`simulate` runs it. :func:`run` also writes ``run.h5`` and
``metrics.json`` atomically into an output directory.
"""

from __future__ import annotations

import contextlib
import dataclasses
import errno
import fcntl
import functools
import math
import os
import re
import shutil
import signal
import subprocess
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from cable_yaw import registry as R
from cable_yaw.analysis.metrics import compute_metrics
from cable_yaw.config import RunConfig, plain
from cable_yaw.control.params import ControlParams, make_control_params
from cable_yaw.control.state import make_ctrl_state
from cable_yaw.io.runlog import (
    FORM_PATHS,
    SCHEMA_BY_PATH,
    TIME_PATHS,
    available_memory,
    compute_errors,
    stores_metrics,
    summary_datasets,
    write_json_atomic,
    write_run,
    yaml_dump,
)
from cable_yaw.params import PlantParams, StepParams, make_plant_params, make_step_params
from cable_yaw.plant.state import hover_state
from cable_yaw.scenario.disturbance import make_disturbance_params
from cable_yaw.scenario.heading import make_heading_params
from cable_yaw.scenario.reference import build_reference_table, check_table_size
from cable_yaw.scenario.trajectories import make_trajectory
from cable_yaw.sim.closed_loop import (
    DIVERGED,
    LOG_FIELDS,
    REASONS,
    DivergenceLimits,
    RunData,
    RunModel,
    make_log_buffers,
    run_chunk,
)
from cable_yaw.sim.effects import effect_datasets, make_effect_data, make_effect_params, optional_log_values
from cable_yaw.sim.integrator import make_workspace
from cable_yaw.validate import choice as _choice
from cable_yaw.validate import fail as _fail
from cable_yaw.validate import positive as _positive

CHUNK_SECONDS = 4.0  # simulated seconds per compiled call (progress and Ctrl-C granularity, ~10 ms)


@dataclass
class Prepared:
    """Everything a run needs, validated: the config and the kernels' parameter tuples."""

    cfg: RunConfig
    P: PlantParams
    S: StepParams
    C: ControlParams
    TP: Any  # the trajectory: a cable_yaw.scenario.reference.Trajectory (tau0, reference, ...)
    HP: Any
    DP: Any
    limits: DivergenceLimits
    log_every: int
    n_steps: int
    window: tuple[float, float]
    log_form: int = 0  # registry.LOG_FORMS id (sim.log)
    log_dtype: int = 0  # registry.LOG_DTYPES id (sim.log_dtype)
    summary_every: int = 1  # full-rate samples per summary sample (sim.log_hz / sim.summary_hz)
    E: Any = None  # delays and sensing errors (cable_yaw.sim.effects.EffectParams)


@dataclass
class RunResult:
    """A finished (completed, diverged or interrupted) run, in memory."""

    status: str
    status_reason: str
    status_time: float  # t (s after the yaw switch) of the last simulated instant
    datasets: dict[str, np.ndarray]
    prepared: Prepared
    wall_time_s: float
    metrics: dict = field(default_factory=dict)
    attrs: dict = field(default_factory=dict)
    path: Path | None = None


def prepare(cfg: RunConfig) -> Prepared:
    """Validate the whole config and build the parameter tuples (raises ParameterError)."""
    P = make_plant_params(cfg.plant)
    S = make_step_params(cfg.sim.integrator)
    C = make_control_params(cfg.controller, cfg.gains, cfg.sim, P, S.h)
    TP = make_trajectory(cfg.traj)
    HP = make_heading_params(cfg.heading, P.n)
    DP = make_disturbance_params(cfg.disturbance)
    t_end = _positive("sim.t_end", cfg.sim.t_end, "s after the yaw switch")
    log_hz = _positive("sim.log_hz", cfg.sim.log_hz, "Hz")
    log_every = 1.0 / (log_hz * S.h)
    if abs(log_every - round(log_every)) > 1e-9 * log_every or round(log_every) < 1:
        _fail("sim.log_hz", cfg.sim.log_hz, f"must divide the plant rate {1.0 / S.h:g} Hz")
    d = cfg.sim.divergence
    max_tilt = _positive("sim.divergence.max_tilt_deg", d.max_tilt_deg, "deg")
    if max_tilt > 180:
        _fail("sim.divergence.max_tilt_deg", d.max_tilt_deg, "must lie in (0, 180] deg")
    l_min = _positive("sim.divergence.cable_length_min", d.cable_length_min, "x l0")
    l_max = _positive("sim.divergence.cable_length_max", d.cable_length_max, "x l0")
    if not l_min < 1.0 < l_max:
        _fail("sim.divergence.cable_length_min", d.cable_length_min, "the range must contain 1 (x l0)")
    limits = DivergenceLimits(
        math.cos(math.radians(max_tilt)),
        l_min * P.l0,
        l_max * P.l0,
        _positive("sim.divergence.max_payload_error", d.max_payload_error, "m"),
    )
    try:
        window = tuple(float(v) for v in cfg.eval.window)
    except (TypeError, ValueError):
        window = ()
    if len(window) != 2 or not (-TP.tau0 <= window[0] < window[1] <= t_end):
        _fail(
            "eval.window",
            cfg.eval.window,
            f"must be [t0, t1] with {-TP.tau0:g} <= t0 < t1 <= sim.t_end = {t_end:g}",
        )
    n_steps = int(round((TP.tau0 + t_end) / S.h))
    check_table_size(n_steps, C.coop_every, cfg.sim.t_end, cfg.sim.cooperative_hz)
    log_form, log_dtype, summary_every = _log_choices(cfg)
    E = make_effect_params(cfg, P.n, S.h, C.coop_every, C.att_every)
    return Prepared(
        cfg, P, S, C, TP, HP, DP, limits, int(round(log_every)), n_steps, window,
        log_form, log_dtype, summary_every, E,
    )  # fmt: skip


def _log_choices(cfg: RunConfig) -> tuple[int, int, int]:
    """The log form and dtype ids and the summary decimation (sim.log_hz / sim.summary_hz, an
    integer >= 1: a summary sample is a full-rate sample). Raises ParameterError."""
    form = _choice("sim.log", cfg.sim.log, R.LOG_FORMS)
    dtype = _choice("sim.log_dtype", cfg.sim.log_dtype, R.LOG_DTYPES)
    summary_hz = _positive("sim.summary_hz", cfg.sim.summary_hz, "Hz")
    every = 1
    if form == R.LOG_FORMS.id("summary"):
        log_hz = _positive("sim.log_hz", cfg.sim.log_hz, "Hz")
        ratio = log_hz / summary_hz
        every = int(round(ratio))
        if every < 1 or abs(ratio - every) > 1e-9 * ratio:
            _fail("sim.summary_hz", cfg.sim.summary_hz, f"must divide sim.log_hz = {log_hz:g} Hz")
    return form, dtype, every


def _option_name(reg: R.Registry, id: int) -> str:
    return next(o.name for o in reg if o.id == id)


def log_form_name(pp: Prepared) -> str:
    """``full`` or ``summary``: what the run's run.h5 holds."""
    return _option_name(R.LOG_FORMS, pp.log_form)


def log_dtype_name(pp: Prepared) -> str:
    """``float64`` or ``float32``: the storage type of its datasets (time and tau: float64)."""
    return _option_name(R.LOG_DTYPES, pp.log_dtype)


def initial_state(pp: Prepared) -> np.ndarray:
    """§11.6: the payload level at the trajectory's start position (on the ground; for the
    figure-eight below the start of the straight line), static cable stretch, level quadrotors
    at hover thrust."""
    return hover_state(pp.P, x0=np.asarray(pp.TP.start_position(), dtype=float))


def simulate(
    pp: Prepared,
    progress: Callable[[float, float], None] | None = None,
    after_loop: Callable[[], None] | None = None,
) -> RunResult:
    """Run the closed loop. ``progress(t_sim, t_total)`` is called between chunks (simulated
    seconds since tau = 0). Ctrl-C stops the run between chunks with status ``interrupted``.
    ``after_loop()`` is called as soon as the loop has ended (:func:`run` enters its critical
    section there, so that a Ctrl-C from then on cannot lose what was simulated)."""
    P, S = pp.P, pp.S
    ref = build_reference_table(pp.TP, S.h, pp.C.coop_every, pp.n_steps)
    M = RunModel(P, S, pp.C, ref, pp.HP, pp.DP, pp.limits, pp.log_every, pp.E)
    n_log_max = -(-pp.n_steps // pp.log_every)  # samples at the steps s % log_every == 0, s < n_steps
    LB = make_log_buffers(n_log_max, P.n)
    y0, CS = initial_state(pp), make_ctrl_state(P.n)
    ED = make_effect_data(pp.E, P.n, y0, CS, n_log_max)
    D = RunData(y0, CS, make_workspace(P.n), np.zeros((P.n + 1, 6)), LB, ED)
    chunk = max(1, int(round(CHUNK_SECONDS / S.h)))
    s, n_log, status, reason = 0, 0, 0, 0
    interrupted = False
    t0 = time.perf_counter()
    try:  # Ctrl-C is seen when a compiled chunk returns; what was simulated is kept
        while s < pp.n_steps and status != DIVERGED:
            s, n_log, status, reason = run_chunk(s, min(s + chunk, pp.n_steps), n_log, M, D)
            if progress is not None:
                progress(s * S.h, pp.n_steps * S.h)
    except KeyboardInterrupt:
        interrupted = True
    if after_loop is not None:
        after_loop()
    wall = time.perf_counter() - t0
    if interrupted:
        st, why = "interrupted", "interrupted by the user (Ctrl-C)"
    elif status == DIVERGED:
        st, why = "diverged", REASONS[reason]
    else:
        st, why = "completed", ""
    datasets = assemble_datasets(LB, n_log, pp)
    datasets.update(effect_datasets(pp.E, ED, n_log))
    return RunResult(st, why, s * S.h - pp.TP.tau0, datasets, pp, wall)


def assemble_datasets(LB, N: int, pp: Prepared) -> dict[str, np.ndarray]:
    """The log schema's datasets (without /errors/): the first N samples of the buffers. Views
    when the run filled them; copies of a shorter run's samples (a view would keep the whole
    buffer alive)."""
    take = (lambda a: a) if N == LB.tau.shape[0] else (lambda a: a[:N].copy())
    out = {"time": LB.tau[:N] - pp.TP.tau0, "tau": take(LB.tau)}
    out.update({path: take(getattr(LB, f)) for path, f in LOG_FIELDS.items()})
    return out


@functools.lru_cache(maxsize=1)
def git_commit() -> str:
    """The source commit of this package (with ``-dirty`` for uncommitted changes), or 'unknown'."""
    root = Path(__file__).resolve().parents[2]
    try:
        head = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=5,
            check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True, text=True, timeout=5, check=True,
        ).stdout.strip()  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return head + ("-dirty" if dirty else "")


def config_yaml(cfg: RunConfig) -> str:
    """The resolved run config as YAML text (what the log's ``config`` attribute stores)."""
    return yaml_dump(plain(dataclasses.asdict(cfg)))


def root_attributes(result: RunResult, overrides: list[str], cfg_yaml: str) -> dict[str, Any]:
    P = result.prepared.P
    inertias = np.concatenate([np.asarray(P.J0).reshape(1, 3, 3), P.J])
    import cable_yaw

    return {
        "cable_yaw_version": cable_yaw.__version__,
        "git_commit": git_commit(),
        "config": cfg_yaml,
        "overrides": list(overrides),
        "controller": str(plain(result.prepared.cfg.controller.name)),
        "traj": str(result.prepared.cfg.traj.name),
        "status": result.status,
        "status_reason": result.status_reason,
        "status_time": float(result.status_time),
        "n_quadrotors": P.n,
        "attachment_points": np.asarray(P.rho),
        "masses": np.concatenate([[P.m0], P.m]),
        "inertias": inertias,
        "log_form": log_form_name(result.prepared),
        "log_dtype": log_dtype_name(result.prepared),
        "sample_hz": float(result.prepared.cfg.sim.log_hz) / result.prepared.summary_every,
    }


def finish(result: RunResult, overrides: list[str] | None = None, cfg_yaml: str | None = None) -> RunResult:
    """Add the /errors/ datasets, the root attributes and the metrics to a simulated result."""
    overrides = list(overrides or [])
    cfg_yaml = cfg_yaml if cfg_yaml is not None else config_yaml(result.prepared.cfg)
    result.datasets.update(compute_errors(result.datasets))
    result.attrs = root_attributes(result, overrides, cfg_yaml)
    metrics = compute_metrics(result.datasets, result.prepared.window, attrs=result.attrs)
    if stores_metrics(result.attrs["log_form"], result.attrs["log_dtype"]):  # what the log gives
        result.attrs["metrics"] = dict(metrics)
    metrics["status_reason"] = result.status_reason
    metrics["wall_time_s"] = result.wall_time_s
    result.metrics = metrics
    return result


def log_datasets(result: RunResult) -> dict[str, np.ndarray]:
    """What the run's run.h5 stores (before the cast to sim.log_dtype, which the writer does):
    every dataset (sim.log=full), or the summary's decimated metric inputs."""
    if result.attrs.get("log_form", "full") == "summary":
        return summary_datasets(result.datasets, result.prepared.summary_every)
    return result.datasets


# --------------------------------------------------------------------------------------------
# The edges of a run: its size, its folder, and Ctrl-C while its log is written
# --------------------------------------------------------------------------------------------

LOCK_NAME = ".run.lock"  # the lock file a run holds in its folder while it runs
_TMP_RE = re.compile(r"^\..+\.tmp-(\d+)$")  # runlog's temporary files: .<name>.tmp-<pid>
_held_locks: dict[str, int] = {}  # folders this process holds (resolved path -> lock file fd)


class RunDirBusy(RuntimeError):
    """Another process holds the run folder's lock (the message is one line)."""


class RunInterrupted(KeyboardInterrupt):
    """Ctrl-C arrived while the log was written: the log was finished first (``result.path``)."""

    def __init__(self, result: RunResult) -> None:
        super().__init__(f"interrupted after the log was written: {result.path}")
        self.result = result


@functools.lru_cache(maxsize=8)
def log_values_per_sample(n: int, form: str = "full", time_axes: bool = True) -> int:
    """Values per log sample for n quadrotors in the datasets of the log form ``full`` or
    ``summary`` (with or without the time axes ``time``, ``tau``)."""
    paths = [p for p in FORM_PATHS[form] if time_axes or p not in TIME_PATHS]
    return sum(math.prod(SCHEMA_BY_PATH[p].expected_shape(1, n)) for p in paths)


def log_file_bytes(samples: int, n: int, form: str = "full", dtype: str = "float64", every: int = 1) -> int:
    """The data bytes of a run.h5 of ``samples`` full-rate samples (n quadrotors): the samples
    the form keeps (every ``every``-th for a summary), time and tau as float64, the other
    datasets in ``dtype``. HDF5 metadata and the attributes add some kB."""
    kept = -(-samples // every) if form == "summary" else samples
    other = log_values_per_sample(n, form, time_axes=False)
    return kept * (8 * len(TIME_PATHS) + other * np.dtype(dtype).itemsize)


def _gb(nbytes: float) -> str:
    return f"{nbytes / 1e9:.3g} GB"


def check_run_size(cfg: RunConfig, out_dir: str | Path | None = None) -> int:
    """Refuse a run whose duration cannot be simulated or whose log cannot fit, before anything
    is allocated: the log buffers hold samples x values float64 (tau0 + sim.t_end s at sim.log_hz,
    whatever the log form: the metrics are computed from them) and need that much memory; the log
    file, of the form and dtype chosen (:func:`log_file_bytes`), needs its size of disk space in
    ``out_dir`` (its nearest existing ancestor). Returns the file's data size in bytes; raises
    ParameterError naming the field and the numbers. Values that :func:`prepare` refuses are
    refused here with the same message."""
    S = make_step_params(cfg.sim.integrator)
    TP = make_trajectory(cfg.traj)
    n = make_plant_params(cfg.plant).n
    return _check_size(cfg, S.h, TP, n, out_dir)


def check_prepared_size(pp: Prepared, out_dir: str | Path | None = None) -> int:
    """:func:`check_run_size` of a prepared run (without building its parameters again)."""
    return _check_size(pp.cfg, pp.S.h, pp.TP, pp.P.n, out_dir)


def _check_size(cfg: RunConfig, h: float, TP: Any, n: int, out_dir: str | Path | None) -> int:
    """:func:`check_run_size` for the step h (s), the trajectory and n quadrotors."""
    t_end = _positive("sim.t_end", cfg.sim.t_end, "s after the yaw switch")
    log_hz = _positive("sim.log_hz", cfg.sim.log_hz, "Hz")
    duration = TP.tau0 + t_end
    steps = duration / h
    if not math.isfinite(steps) or steps > 2.0**53:
        # the longest of the durations the run adds up: sim.t_end and the trajectory's times
        times = {"sim.t_end": t_end}
        for f in dataclasses.fields(cfg.traj):
            value = getattr(cfg.traj, f.name)
            if isinstance(value, int | float) and not isinstance(value, bool):
                times[f"traj.{f.name}"] = abs(float(value))
        name = max(times, key=lambda k: times[k])
        _fail(name, times[name], f"the run would last {duration:g} s ({steps:g} steps): too long to simulate")
    samples = math.ceil(duration * log_hz) + 1
    form, dtype, every = _log_choices(cfg)
    form_name, dtype_name = _option_name(R.LOG_FORMS, form), _option_name(R.LOG_DTYPES, dtype)
    file_bytes = log_file_bytes(samples, n, form_name, dtype_name, every)
    extra = optional_log_values(cfg, n, h)  # the datasets of delays and sensing errors (§17)
    if form_name == "full":
        file_bytes += samples * extra * np.dtype(dtype_name).itemsize
    per_sample = (log_values_per_sample(n) + extra) * 8  # the full-rate float64 buffers
    # + what is written, when it is a copy (decimated or cast) rather than the buffers themselves
    copy = file_bytes if stores_metrics(form_name, dtype_name) else 0
    need = samples * per_sample + copy
    what = f"{samples:,} samples x {per_sample} B{f' + {_gb(copy)} to write' if copy else ''} = {_gb(need)}"
    free = available_memory()
    if free is not None and need > free:
        _fail("sim.t_end", cfg.sim.t_end, f"the log needs {what} of memory, {_gb(free)} available; "
              "lower sim.t_end or sim.log_hz")  # fmt: skip
    what = f"{_gb(file_bytes)} (sim.log={form_name}, sim.log_dtype={dtype_name})"
    if out_dir is not None:
        try:  # the nearest existing ancestor's file system
            p = Path(out_dir).absolute()
            while not p.exists() and p != p.parent:
                p = p.parent
            disk = shutil.disk_usage(p).free
        except OSError:  # e.g. a name too long: the caller's check of the folder says so
            disk = None
        if disk is not None and file_bytes > disk:
            _fail("sim.t_end", cfg.sim.t_end, f"the log needs {what} of disk, {_gb(disk)} free in {p}; "
                  "lower sim.t_end or sim.log_hz, or use sim.log=summary")  # fmt: skip
    return file_bytes


@contextmanager
def lock_run_dir(out_dir: str | Path, lock_name: str = LOCK_NAME) -> Iterator[Path]:
    """Hold an exclusive lock on a run folder (``flock`` on its lock file, created with the folder)
    for the duration of the block; re-entrant within this process. A folder another process holds
    raises :class:`RunDirBusy`: two runs never write into one folder."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    key = str((out / lock_name).resolve())
    if key in _held_locks:
        yield out
        return
    fd = os.open(out / lock_name, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:
        os.close(fd)
        if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            raise RunDirBusy(
                f"{out}: another cable-yaw process is running in this folder (it holds {out / lock_name});"
                " choose another output folder or wait for it"
            ) from None
        raise
    _held_locks[key] = fd
    try:
        yield out
    finally:
        del _held_locks[key]
        os.close(fd)


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # e.g. EPERM: it exists
        return True
    return True


def remove_stale_temporaries(out_dir: Path) -> list[Path]:
    """Remove the temporary files (``.<name>.tmp-<pid>``) a killed process left in a run folder:
    those of a process that no longer exists (call with the folder's lock held). Returns them."""
    removed = []
    for f in out_dir.iterdir():
        m = _TMP_RE.match(f.name)
        if m and int(m.group(1)) != os.getpid() and not _pid_alive(int(m.group(1))):
            try:
                f.unlink()
                removed.append(f)
            except OSError:
                pass
    return removed


@contextmanager
def deferred_sigint() -> Iterator[Callable[[], bool]]:
    """A critical section: SIGINT (Ctrl-C) is held back until the block ends. Yields a function
    telling whether one arrived; the caller honours it afterwards. Outside the main thread (where
    Python cannot install signal handlers) the block runs as is."""
    if threading.current_thread() is not threading.main_thread():
        yield lambda: False
        return
    got: list[int] = []
    old = signal.signal(signal.SIGINT, lambda signum, frame: got.append(signum))
    try:
        yield lambda: bool(got)
    finally:
        signal.signal(signal.SIGINT, old)


def _infinities_as_nan(result: RunResult) -> None:
    """A diverged run's state may overflow to +-inf; the log schema allows NaN (never inf) in a
    diverged run, so infinities are stored as NaN and the reason says so. With
    sim.log_dtype=float32 the values beyond its range (which it would store as inf) too."""
    limit = np.finfo(np.float32).max if result.prepared.log_dtype == R.LOG_DTYPES.id("float32") else np.inf
    hit = False
    for path, arr in result.datasets.items():
        bad = np.isinf(arr) if path in TIME_PATHS or limit == np.inf else np.abs(arr) > limit
        if bad.any():
            arr[bad] = np.nan
            hit = True
    if hit:
        what = "infinite values" if limit == np.inf else "values beyond the float32 range"
        result.status_reason += f" ({what} stored as NaN)"


def run(
    pp: Prepared,
    out_dir: str | Path,
    overrides: list[str] | None = None,
    config_yaml: str | None = None,
    show: bool = True,
    fsync: bool = True,
    warnings: list[str] | None = None,
) -> RunResult:
    """Simulate and write ``run.h5`` and ``metrics.json`` (atomically) into ``out_dir``.

    The folder is locked for the whole run (:func:`lock_run_dir`; another process's run there
    raises :class:`RunDirBusy`), the temporaries a killed process left there are removed, and the
    run is refused before anything is allocated if its log cannot fit (:func:`check_run_size`).
    From the end of the loop until both files are written is a critical section: Ctrl-C there
    is held back until both files are written, then raised as :class:`RunInterrupted` (the log
    keeps the status of what was simulated: a finished run stays a result). ``warnings`` (e.g.
    an override given twice) are stored in the metrics.

    With ``show`` a rich progress bar runs in simulated seconds and a table of the metrics is
    printed at the end. ``fsync=False`` skips flushing the files to disk before the rename (they
    are still complete or absent; a sweep re-checks every log it reuses, so it does not pay for
    durability against an operating-system crash on every job).
    """
    from cable_yaw.analysis.report import print_run_summary, progress_bar

    with lock_run_dir(out_dir) as out, contextlib.ExitStack() as critical:
        remove_stale_temporaries(out)
        check_prepared_size(pp, out)  # the disk may have filled since the command was checked
        held: list[Callable[[], bool]] = []  # the critical section's "did Ctrl-C arrive?"

        def enter_critical() -> None:  # from the end of the loop until both files are written
            held.append(critical.enter_context(deferred_sigint()))

        if show:
            with progress_bar(f"{pp.cfg.controller.name} / {pp.cfg.traj.name}") as advance:
                result = simulate(pp, advance, after_loop=enter_critical)
        else:
            result = simulate(pp, after_loop=enter_critical)
        if result.status == "interrupted" and result.datasets["time"].shape[0] == 0:
            raise KeyboardInterrupt  # Ctrl-C before the first sample: nothing to log, nothing written
        if result.status == "diverged":
            _infinities_as_nan(result)
        finish(result, overrides, config_yaml)
        if warnings:
            result.metrics["warnings"] = list(warnings)
        result.path = write_run(out / "run.h5", log_datasets(result), result.attrs, fsync=fsync)
        write_json_atomic(out / "metrics.json", result.metrics, fsync=fsync)
        critical.close()  # Ctrl-C is honoured again
        if show:
            print_run_summary(result.metrics, result.path)
        if held and held[0]():
            raise RunInterrupted(result)
    return result
