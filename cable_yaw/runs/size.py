"""A run's size: the log's bytes, and the refusal of a run whose log cannot fit in memory or on
disk (before anything is allocated)."""

from __future__ import annotations

import dataclasses
import functools
import math
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from cable_yaw import registry as R
from cable_yaw.config import RunConfig
from cable_yaw.io.runlog import available_memory
from cable_yaw.io.schema import FORM_PATHS, SCHEMA_BY_PATH, TIME_PATHS, stores_metrics
from cable_yaw.params import make_plant_params, make_step_params
from cable_yaw.scenario.trajectories import make_trajectory
from cable_yaw.sim.effects import optional_log_values
from cable_yaw.sim.runner import Prepared, log_choices, option_name
from cable_yaw.validate import fail as _fail
from cable_yaw.validate import positive as _positive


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
    form, dtype, every = log_choices(cfg)
    form_name, dtype_name = option_name(R.LOG_FORMS, form), option_name(R.LOG_DTYPES, dtype)
    file_bytes = log_file_bytes(samples, n, form_name, dtype_name, every)
    extra = optional_log_values(cfg, n, h)  # the datasets of delays and sensing errors (§19)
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
