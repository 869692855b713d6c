"""The registry of trajectories: config ``kind`` -> builder of a
:class:`~cable_yaw.scenario.reference.Trajectory` from its validated config.

A new trajectory: its config dataclass in :data:`cable_yaw.config.TRAJECTORY_SCHEMAS`, its module
here, one line below, and a yaml in ``conf/traj/`` (``defaults: [schema_KIND, _self_]``).
"""

from __future__ import annotations

from collections.abc import Callable

from cable_yaw.config import TRAJECTORY_SCHEMAS, TrajectoryBaseConfig
from cable_yaw.params import _fail
from cable_yaw.scenario.figure_eight import FigureEight
from cable_yaw.scenario.reference import Trajectory
from cable_yaw.scenario.step import HoverStep
from cable_yaw.scenario.waypoints import WaypointPath

TRAJECTORIES: dict[str, Callable[..., Trajectory]] = {
    "figure_eight": FigureEight.from_config,
    "waypoints": WaypointPath.from_config,
    "step": HoverStep.from_config,
}


def make_trajectory(cfg: TrajectoryBaseConfig | None = None) -> Trajectory:
    """The validated trajectory of a config (raises ParameterError naming the bad field)."""
    cfg = cfg if cfg is not None else TRAJECTORY_SCHEMAS["figure_eight"]()
    build = TRAJECTORIES.get(cfg.kind)
    if build is None:
        _fail("traj.kind", cfg.kind, f"must be one of {', '.join(TRAJECTORIES)}")
    if not isinstance(cfg, TRAJECTORY_SCHEMAS[cfg.kind]):
        _fail("traj.kind", cfg.kind, f"does not match the config type {type(cfg).__name__}")
    return build(cfg)
