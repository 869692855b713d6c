"""A set of runs with reuse: a run whose resolved config and code version match a finished log in
the campaign folder is not simulated again.

The key is a hash of the resolved config (the YAML the log stores) and the code version
(``git_commit``). A working tree with uncommitted changes (``-dirty``) never reuses a run, since
its code version does not identify the code.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from cable_yaw.config import RunConfig
from cable_yaw.io.runlog import RunLogError, load_run
from cable_yaw.sim.runner import config_yaml, git_commit, prepare, run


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


def job_key(cfg: RunConfig, commit: str) -> str:
    return hashlib.sha256((config_yaml(cfg) + "\n" + commit).encode()).hexdigest()[:12]


def run_campaign(
    jobs: list[Job], root: str | Path, progress: Callable[[str, int, int], None] | None = None
) -> dict[str, JobResult]:
    """Run (or reuse) every job into ``root/<name>_<key>/``. All configs are validated first."""
    root = Path(root)
    prepared = [prepare(job.cfg) for job in jobs]  # refuse a bad job before any run
    commit = git_commit()
    results = {}
    for k, (job, pp) in enumerate(zip(jobs, prepared, strict=True)):
        if progress is not None:
            progress(job.name, k, len(jobs))
        out = root / f"{job.name}_{job_key(job.cfg, commit)}"
        log_path = out / "run.h5"
        reused = False
        if not commit.endswith("-dirty") and commit != "unknown" and log_path.exists():
            try:
                log = load_run(log_path)
                reused = log.attrs.get("git_commit") == commit and (out / "metrics.json").exists()
                status = log.attrs["status"]
            except RunLogError:
                reused = False
        if not reused:
            status = run(pp, out, overrides=job.overrides, show=False).status
        results[job.name] = JobResult(job.name, log_path, reused, status)
    if progress is not None:
        progress("done", len(jobs), len(jobs))
    return results
