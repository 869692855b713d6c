"""Pure compute of a run: typed config -> validated parameters -> compiled closed loop -> datasets.

No Hydra, no files, no metrics here: :func:`prepare` takes a :class:`~cable_yaw.config.RunConfig`
(a plain dataclass, or what the CLI turned the composed Hydra config into) and validates everything
before anything is simulated; :func:`simulate` runs it in memory. Scoring, provenance and writing
the log live above, in :mod:`cable_yaw.runs`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from cable_yaw import registry as R
from cable_yaw.airflow import AERO_OFF
from cable_yaw.config import RunConfig
from cable_yaw.control.params import ControlParams, make_control_params
from cable_yaw.control.state import make_ctrl_state
from cable_yaw.model_mismatch import make_controller_model
from cable_yaw.params import PlantParams, StepParams, make_plant_params, make_step_params
from cable_yaw.plant.actuator_errors import make_actuator_errors, noise_table
from cable_yaw.plant.state import hover_state
from cable_yaw.scenario.disturbance import make_disturbance_params
from cable_yaw.scenario.heading import make_heading_params
from cable_yaw.scenario.reference import build_reference_table, check_table_size
from cable_yaw.scenario.trajectories import make_trajectory
from cable_yaw.scenario.wind import with_airflow
from cable_yaw.sim.aero_log import aero_datasets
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
from cable_yaw.sim.effects import effect_datasets, effects_on, make_effect_data, make_effect_params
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
    PC: PlantParams | None = None  # the controller's model (None: P; cable_yaw.model_mismatch)
    thrust_noise: tuple[float, int] = (0.0, 0)  # (std N, seed) of the thrust noise (plant.actuator_errors)
    rotors: np.ndarray | None = None  # held inputs of the true rotors, (n, 4) or (n, 12) (same place)
    effect_attrs: dict = field(default_factory=dict)  # optional root attributes of the effects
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
    PC, model_record = make_controller_model(cfg.mismatch, P)  # what the controller believes
    rotors, noise_std, noise_seed, rotor_record = make_actuator_errors(cfg.actuators, P)  # the true rotors
    S = make_step_params(cfg.sim.integrator)
    C = make_control_params(cfg.controller, cfg.gains, cfg.sim, PC, S.h)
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
    P = with_airflow(P, cfg.wind, cfg.downwash, S.h, n_steps)  # wind drag, downwash (off: P as is)
    log_form, log_dtype, summary_every = log_choices(cfg)
    effect_attrs = {k: v for k, v in (("controller_model", model_record), ("actuators", rotor_record)) if v}
    E = make_effect_params(cfg, P.n, S.h, C.coop_every, C.att_every)
    return Prepared(
        cfg, P, S, C, TP, HP, DP, limits, int(round(log_every)), n_steps, window,
        log_form, log_dtype, summary_every, None if PC is P else PC, (noise_std, noise_seed), rotors,
        effect_attrs, E,
    )  # fmt: skip


def log_choices(cfg: RunConfig) -> tuple[int, int, int]:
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


def option_name(reg: R.Registry, id: int) -> str:
    return next(o.name for o in reg if o.id == id)


def log_form_name(pp: Prepared) -> str:
    """``full`` or ``summary``: what the run's run.h5 holds."""
    return option_name(R.LOG_FORMS, pp.log_form)


def log_dtype_name(pp: Prepared) -> str:
    """``float64`` or ``float32``: the storage type of its datasets (time and tau: float64)."""
    return option_name(R.LOG_DTYPES, pp.log_dtype)


def initial_state(pp: Prepared) -> np.ndarray:
    """§11.6: the payload level at the trajectory's start position (on the ground; for the
    figure-eight below the start of the straight line), static cable stretch, level quadrotors
    at hover thrust."""
    return hover_state(pp.P, x0=np.asarray(pp.TP.start_position(), dtype=float))


def run_model(pp: Prepared, ref: Any, DP: Any = None, log_every: int | None = None) -> RunModel:
    """The loop's constant bundle of a prepared run with the reference table ``ref`` (and, when
    given, other disturbances or another log period: the stability analysis drives the loop so)."""
    P = pp.P
    AN = noise_table(*pp.thrust_noise, pp.n_steps, P.n)
    # the controllers model no aerodynamics: their bundle has none, so that a run with wind or
    # downwash compiles only the plant's kernels anew, not the controllers' (their types hold P's)
    PC = (P if pp.PC is None else pp.PC)._replace(aero=AERO_OFF)
    DP = pp.DP if DP is None else DP
    E = pp.E if effects_on(pp.E) else None  # None: the loop without effects (closed_loop.run_chunk)
    return RunModel(P, pp.S, pp.C, ref, pp.HP, DP, pp.limits, log_every or pp.log_every, PC, AN, E)


def run_data(pp: Prepared, y0: np.ndarray, n_log_max: int) -> RunData:
    """The loop's mutable bundle of a prepared run from the plant state ``y0`` (18 + 24n,), a zero
    controller state (§11.6) and room for ``n_log_max`` log samples."""
    n = pp.P.n
    CS = make_ctrl_state(n)
    ED = make_effect_data(pp.E, n, y0, CS, n_log_max) if effects_on(pp.E) else None
    fcmd = np.zeros((n, 4)) if pp.rotors is None else pp.rotors.copy()
    return RunData(y0, CS, make_workspace(n), np.zeros((n + 1, 6)), make_log_buffers(n_log_max, n), fcmd, ED)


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
    M = run_model(pp, ref)
    n_log_max = -(-pp.n_steps // pp.log_every)  # samples at the steps s % log_every == 0, s < n_steps
    D = run_data(pp, initial_state(pp), n_log_max)
    LB, ED = D.LB, D.E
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
    datasets.update(aero_datasets(datasets, P, pp.log_every))  # optional: the effects that are on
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
