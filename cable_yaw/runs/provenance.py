"""Provenance of a run: the code version, the resolved config and the log's root attributes."""

from __future__ import annotations

import dataclasses
import functools
import subprocess
from pathlib import Path
from typing import Any

import numpy as np

from cable_yaw.config import RunConfig, plain
from cable_yaw.io.runlog import yaml_dump
from cable_yaw.sim.runner import RunResult, log_dtype_name, log_form_name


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
    """The log's root attributes (docs/RUNLOG.md) of a simulated result: code version and commit,
    the resolved config (YAML text) and the overrides, the status, the plant's layout, masses
    (n + 1,) kg and inertias (n + 1, 3, 3) kg m^2 (payload first), the log form and rate."""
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
        **result.prepared.effect_attrs,  # controller_model, actuators (docs/RUNLOG.md)
    }
