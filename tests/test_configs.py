"""Every shipped config composes and validates: each option of each group in conf/ and each
experiment in experiments/experiment/, composed the way the CLI composes them and checked by the
runner's prepare() (every parameter validated, nothing simulated)."""

from __future__ import annotations

from pathlib import Path

import pytest

from cable_yaw.cli.app import (
    CONF_DIR,
    EXPERIMENTS_DIR,
    _expand_sweep,
    _with_searchpath,
    compose,
    to_run_config,
)
from cable_yaw.sim.runner import prepare

CONF = Path(CONF_DIR)
ALL_EXPERIMENTS = sorted(p.stem for p in (Path(EXPERIMENTS_DIR) / "experiment").glob("*.yaml"))
# tune*: Optuna search spaces (hydra/sweeper=cable_yaw_optuna), not grids: tests/test_optuna.py runs them
EXPERIMENTS = [e for e in ALL_EXPERIMENTS if not e.startswith("tune")]
GROUP_OPTIONS = sorted(
    (f.parent.relative_to(CONF).as_posix(), f.stem)
    for f in CONF.rglob("*.yaml")
    if f.parent != CONF and not f.parent.relative_to(CONF).as_posix().startswith("hydra")
)
HYDRA_OPTIONS = sorted(
    (f.parent.relative_to(CONF).as_posix(), f.stem) for f in (CONF / "hydra").rglob("*.yaml")
)


def test_the_lists_are_complete():
    """The loops below see every group of conf/ and every experiment (none is silently skipped)."""
    groups = {g for g, _ in GROUP_OPTIONS}
    assert {"controller", "disturbance", "gains", "plant", "sim", "traj"} <= groups
    on_disk = {p.name for p in CONF.iterdir() if p.is_dir()} - {"hydra"}
    assert groups == on_disk
    assert len(EXPERIMENTS) >= 4 and HYDRA_OPTIONS


@pytest.mark.parametrize(("group", "option"), GROUP_OPTIONS, ids=[f"{g}={o}" for g, o in GROUP_OPTIONS])
def test_every_option_of_every_group_composes_and_validates(group, option):
    cfg = compose([f"{group}={option}"])
    pp = prepare(cfg)
    assert pp.n_steps > 0


@pytest.mark.parametrize(("group", "option"), HYDRA_OPTIONS, ids=[f"{g}={o}" for g, o in HYDRA_OPTIONS])
def test_every_hydra_option_composes(group, option):
    """conf/hydra/ (the launchers) holds no run parameter: composing is the whole check."""
    assert prepare(compose([f"{group}={option}"])).n_steps > 0


def _covering_jobs(jobs: list[list[str]]) -> list[list[str]]:
    """A few jobs of a sweep that between them hold every value of every swept parameter (the
    first job holding each value), and the first and last job of the full factorial."""
    chosen, seen = [jobs[0], jobs[-1]], set()
    for job in jobs:
        new = set(job) - seen
        if new:
            seen |= set(job)
            if job not in chosen:
                chosen.append(job)
    return chosen


@pytest.mark.parametrize("name", EXPERIMENTS)
def test_every_experiment_composes_and_validates(name):
    """Each named sweep as ``cable-yaw run -m +experiment=NAME`` expands it: every swept value
    composes (with the experiments search path, as the CLI adds it) and validates."""
    base, jobs = _expand_sweep(_with_searchpath([f"+experiment={name}"]))
    assert len(jobs) > 1, "the experiment sweeps nothing"
    assert base.hydra.sweeper.params
    for job in _covering_jobs(jobs):
        cfg = to_run_config(compose_hydra(job))
        pp = prepare(cfg)
        assert pp.n_steps > 0, job


def compose_hydra(job: list[str]):
    """The composed DictConfig of one job's overrides (they already hold the search path)."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir

    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        return hydra_compose(config_name="config", overrides=list(job))


def test_compose_and_the_job_path_agree():
    """compose() (the notebook entry point) and the job path above give the same config."""
    job = _with_searchpath(["controller=gc", "traj=fast"])
    assert to_run_config(compose_hydra(job)) == compose(["controller=gc", "traj=fast"])
