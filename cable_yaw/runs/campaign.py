"""A set of runs with reuse, and the one reuse rule of the project (:func:`reusable_status`, also
what a resumed sweep uses).

A finished run stands for a new run of a config only if it is a *result* (status ``completed`` or
``diverged``; an ``interrupted`` run or a failed job runs again), its log and metrics agree, its
log has the form and dtype the config asks for (``sim.log``, ``sim.log_dtype``: a summary log never
stands for a full one, which the tables' figures plot), it was made from exactly this resolved
config (the YAML the log stores) and by exactly this code version (``git_commit``). A working
tree with uncommitted changes (``-dirty``) or an unknown version never reuses a run, since its
version does not identify the code.

A campaign's runs live in ``root/<name>_<key>/``, the key a hash of the resolved config and the
code version.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from cable_yaw.config import RunConfig, plain
from cable_yaw.io.runlog import RunLogError, load_run, yaml_load
from cable_yaw.io.schema import RESULT_STATUSES
from cable_yaw.runs.provenance import config_yaml, git_commit
from cable_yaw.runs.run import run
from cable_yaw.runs.size import check_prepared_size
from cable_yaw.sim.runner import prepare


@dataclass
class Job:
    name: str  # folder-safe label, e.g. "working_slow_gc"
    cfg: RunConfig
    overrides: list[str]


@dataclass
class JobResult:
    name: str
    path: Path  # run.h5
    reused: bool
    status: str


def trusted_version(commit: str) -> bool:
    """Whether a code version identifies the code (a commit of a clean tree)."""
    return bool(commit) and commit != "unknown" and not commit.endswith("-dirty")


def reusable_status(out_dir: str | Path, cfg: RunConfig, commit: str | None = None) -> str | None:
    """The status of the run in ``out_dir`` if it may stand for a run of ``cfg`` by this code
    (``commit``, default :func:`git_commit`), else None: a readable log whose status is a result
    (:data:`RESULT_STATUSES`), equal to the status in a readable ``metrics.json``, with the same
    resolved config and code version, the current version a trusted one. A damaged file (a
    sweep's jobs are written without fsync) fails the check and the run is made again."""
    commit = git_commit() if commit is None else commit
    out = Path(out_dir)
    if not trusted_version(commit) or not (out / "run.h5").is_file() or not (out / "metrics.json").is_file():
        return None
    try:
        log = load_run(out / "run.h5")
        metrics = json.loads((out / "metrics.json").read_text(encoding="utf-8"))
        status = log.attrs["status"]
        same = (
            status in RESULT_STATUSES
            and metrics["status"] == status
            and log.attrs["log_form"] == str(plain(cfg.sim.log))
            and log.attrs["log_dtype"] == str(plain(cfg.sim.log_dtype))
            and log.attrs["git_commit"] == commit
            and log.attrs["config"] == yaml_load(config_yaml(cfg))
        )
    except (RunLogError, OSError, KeyError, TypeError, ValueError):
        return None
    return status if same else None


def job_key(cfg: RunConfig, commit: str) -> str:
    return hashlib.sha256((config_yaml(cfg) + "\n" + commit).encode()).hexdigest()[:12]


def run_campaign(
    jobs: list[Job], root: str | Path, progress: Callable[[str, int, int], None] | None = None
) -> dict[str, JobResult]:
    """Run (or reuse) every job into ``root/<name>_<key>/``. All configs are validated first.
    A run interrupted by Ctrl-C stops the campaign (KeyboardInterrupt) with its log written."""
    root = Path(root)
    prepared = [prepare(job.cfg) for job in jobs]  # refuse a bad or too large job before any run
    for pp in prepared:
        check_prepared_size(pp, root)
    commit = git_commit()
    results = {}
    for k, (job, pp) in enumerate(zip(jobs, prepared, strict=True)):
        if progress is not None:
            progress(job.name, k, len(jobs))
        out = root / f"{job.name}_{job_key(job.cfg, commit)}"
        status = reusable_status(out, job.cfg, commit)
        reused = status is not None
        if not reused:
            status = run(pp, out, overrides=job.overrides, show=False).status
            if status == "interrupted":
                raise KeyboardInterrupt
        results[job.name] = JobResult(job.name, out / "run.h5", reused, status)
    if progress is not None:
        progress("done", len(jobs), len(jobs))
    return results
