"""The runner: typed config -> validated parameters -> compiled closed loop -> log and metrics.

No Hydra here: :func:`prepare` takes a :class:`~cable_yaw.config.RunConfig` (a plain dataclass,
or what the CLI turned the composed Hydra config into), validates everything before anything is
simulated or written, and :func:`simulate` runs it. :func:`run` also writes ``run.h5`` and
``metrics.json`` atomically into an output directory.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import subprocess
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from cable_yaw.analysis.metrics import compute_metrics
from cable_yaw.config import RunConfig, plain
from cable_yaw.control.params import ControlParams, make_control_params
from cable_yaw.control.state import make_ctrl_state
from cable_yaw.io.runlog import compute_errors, write_json_atomic, write_run, yaml_dump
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
from cable_yaw.sim.integrator import make_workspace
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
    return Prepared(cfg, P, S, C, TP, HP, DP, limits, int(round(log_every)), n_steps, window)


def initial_state(pp: Prepared) -> np.ndarray:
    """§11.6: the payload level at the trajectory's start position (on the ground; for the
    figure-eight below the start of the straight line), static cable stretch, level quadrotors
    at hover thrust."""
    return hover_state(pp.P, x0=np.asarray(pp.TP.start_position(), dtype=float))


def simulate(pp: Prepared, progress: Callable[[float, float], None] | None = None) -> RunResult:
    """Run the closed loop. ``progress(t_sim, t_total)`` is called between chunks (simulated
    seconds since tau = 0). Ctrl-C stops the run between chunks with status ``interrupted``."""
    P, S = pp.P, pp.S
    ref = build_reference_table(pp.TP, S.h, pp.C.coop_every, pp.n_steps)
    M = RunModel(P, S, pp.C, ref, pp.HP, pp.DP, pp.limits, pp.log_every)
    n_log_max = -(-pp.n_steps // pp.log_every)  # samples at the steps s % log_every == 0, s < n_steps
    LB = make_log_buffers(n_log_max, P.n)
    D = RunData(initial_state(pp), make_ctrl_state(P.n), make_workspace(P.n), np.zeros((P.n + 1, 6)), LB)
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
    wall = time.perf_counter() - t0
    if interrupted:
        st, why = "interrupted", "interrupted by the user (Ctrl-C)"
    elif status == DIVERGED:
        st, why = "diverged", REASONS[reason]
    else:
        st, why = "completed", ""
    datasets = assemble_datasets(LB, n_log, pp)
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
    }


def finish(result: RunResult, overrides: list[str] | None = None, cfg_yaml: str | None = None) -> RunResult:
    """Add the /errors/ datasets, the root attributes and the metrics to a simulated result."""
    overrides = list(overrides or [])
    cfg_yaml = cfg_yaml if cfg_yaml is not None else config_yaml(result.prepared.cfg)
    result.datasets.update(compute_errors(result.datasets))
    result.attrs = root_attributes(result, overrides, cfg_yaml)
    metrics = compute_metrics(result.datasets, result.prepared.window, attrs=result.attrs)
    metrics["status_reason"] = result.status_reason
    metrics["wall_time_s"] = result.wall_time_s
    result.metrics = metrics
    return result


def run(
    pp: Prepared,
    out_dir: str | Path,
    overrides: list[str] | None = None,
    config_yaml: str | None = None,
    show: bool = True,
    fsync: bool = True,
) -> RunResult:
    """Simulate and write ``run.h5`` and ``metrics.json`` (atomically) into ``out_dir``.

    With ``show`` a rich progress bar runs in simulated seconds and a table of the metrics is
    printed at the end. ``fsync=False`` skips flushing the files to disk before the rename (they
    are still complete or absent; a sweep re-checks every log it reuses, so it does not pay for
    durability against an operating-system crash on every job).
    """
    from cable_yaw.analysis.report import print_run_summary, progress_bar

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if show:
        with progress_bar(f"{pp.cfg.controller.name} / {pp.cfg.traj.name}") as advance:
            result = simulate(pp, advance)
    else:
        result = simulate(pp)
    finish(result, overrides, config_yaml)
    result.path = write_run(out / "run.h5", result.datasets, result.attrs, fsync=fsync)
    write_json_atomic(out / "metrics.json", result.metrics, fsync=fsync)
    if show:
        print_run_summary(result.metrics, result.path)
    return result
