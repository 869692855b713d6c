"""One run on disk: simulate, score (the /errors/ datasets and the metrics), and write ``run.h5``
and ``metrics.json`` atomically into a locked output folder."""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from pathlib import Path

import numpy as np

from cable_yaw import registry as R
from cable_yaw.analysis.errors import compute_errors
from cable_yaw.analysis.metrics import compute_metrics
from cable_yaw.io.atomic import write_json_atomic
from cable_yaw.io.runlog import summary_datasets, write_run
from cable_yaw.io.schema import TIME_PATHS, stores_metrics
from cable_yaw.runs.locks import deferred_sigint, lock_run_dir, remove_stale_temporaries
from cable_yaw.runs.provenance import config_yaml, root_attributes
from cable_yaw.runs.size import check_prepared_size
from cable_yaw.sim.runner import Prepared, RunResult, simulate


class RunInterrupted(KeyboardInterrupt):
    """Ctrl-C arrived while the log was written: the log was finished first (``result.path``)."""

    def __init__(self, result: RunResult) -> None:
        super().__init__(f"interrupted after the log was written: {result.path}")
        self.result = result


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
