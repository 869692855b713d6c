"""cable-yaw: cooperative cable-suspended payload transport with decoupled-yaw quadrotor control.

Public API:

* closed loop: ``cfg = compose(["controller=gc", "traj=fast"])`` (Hydra's composition of
  ``conf/``, or build a :class:`RunConfig` by hand), ``result = simulate(cfg)`` (in memory:
  ``result.status``, ``result.metrics``, ``result.datasets``), ``log = load_run("run.h5")``;
* the plant alone (no Hydra): :class:`Plant` (build, initialise, step, simulate),
  :class:`PlantConfig`, :class:`IntegratorConfig`, :func:`make_plant_params`;
* Monte Carlo: ``cy.monte_carlo(["traj=fast"], sweep_dir=..., samples=100, launcher="joblib")``
  runs (or resumes) ``+experiment=monte_carlo``; ``cy.mc_report(sweep_dir)`` writes its report;
* :class:`ParameterError` for every invalid parameter.
"""

from importlib.metadata import PackageNotFoundError, version

from cable_yaw.config import IntegratorConfig, PlantConfig, RunConfig
from cable_yaw.params import ParameterError, PlantParams, make_plant_params, make_step_params
from cable_yaw.plant.state import StateView, hover_state, state_size
from cable_yaw.sim.plant_sim import OpenLoopResult, Plant

try:
    __version__ = version("cable-yaw")
except PackageNotFoundError:  # running from a source tree that was not installed
    __version__ = "0+unknown"


def compose(overrides: list[str] | None = None) -> RunConfig:
    """The typed run config that ``cable-yaw run OVERRIDES`` would use."""
    from cable_yaw.cli.app import compose as _compose

    return _compose(overrides)


def simulate(cfg: RunConfig):
    """Validate and run one closed-loop simulation in memory; returns a RunResult with the
    log's datasets, attributes and metrics (nothing is written)."""
    from cable_yaw.runs.run import finish
    from cable_yaw.sim.runner import prepare
    from cable_yaw.sim.runner import simulate as _simulate

    return finish(_simulate(prepare(cfg)))


def linearise(cfg: RunConfig, at: str = "hover", **kwargs):
    """The closed loop of ``cfg`` linearised at ``at`` = "hover" | "accel" | "lap"
    (:func:`cable_yaw.stability.operating_points.linearise`)."""
    from cable_yaw.stability.operating_points import linearise as _linearise

    return _linearise(cfg, at=at, **kwargs)


def load_run(path):
    """Open a finished ``run.h5`` (read-only); see :mod:`cable_yaw.io.runlog`."""
    from cable_yaw.io.runlog import load_run as _load_run

    return _load_run(path)


def monte_carlo(overrides=(), **kwargs):
    """Run or resume a Monte Carlo campaign; see :func:`cable_yaw.cli.monte_carlo.monte_carlo`."""
    from cable_yaw.cli.monte_carlo import monte_carlo as _monte_carlo

    return _monte_carlo(overrides, **kwargs)


def mc_report(sweep_dir, out=None):
    """Write a campaign's report (``cable-yaw mc-report``); returns (summary, paths)."""
    from cable_yaw.analysis.mc_report import mc_report as _mc_report

    return _mc_report(sweep_dir, out)


__all__ = [
    "RunConfig",
    "compose",
    "linearise",
    "load_run",
    "mc_report",
    "monte_carlo",
    "simulate",
    "IntegratorConfig",
    "OpenLoopResult",
    "ParameterError",
    "Plant",
    "PlantConfig",
    "PlantParams",
    "StateView",
    "hover_state",
    "make_plant_params",
    "make_step_params",
    "state_size",
]
