"""The registry of trajectories: config ``kind`` -> builder of a
:class:`~cable_yaw.scenario.reference.Trajectory` from its validated config.

The schemas are :func:`cable_yaw.config.trajectory_schemas`; each names its builder
(``builder = "module:Class.from_config"``, a class variable), resolved here. A new trajectory is
two files: its module in ``scenario/`` (the path, its config dataclass with ``kind`` and
``builder``, and ``TRAJECTORY = {"kind", "schema", "doc"}``) and a yaml in ``conf/traj/``
(``defaults: [schema_KIND, _self_]``); docs/EXTENDING.md.
"""

from __future__ import annotations

import functools
import importlib
from collections.abc import Callable
from typing import Any

from cable_yaw.config import TrajectoryBaseConfig, trajectory_schemas
from cable_yaw.params import _fail
from cable_yaw.scenario.reference import Trajectory


def _builder(kind: str, schema: type) -> Callable[..., Trajectory]:
    """The builder named by ``schema.builder`` ("module:Class.from_config")."""
    module, _, attr = schema.builder.partition(":")
    if not module or not attr:
        raise RuntimeError(f"trajectory schema {schema.__name__} ({kind!r}) names no builder")
    obj = importlib.import_module(module)
    for part in attr.split("."):
        obj = getattr(obj, part)
    return obj


@functools.cache
def trajectory_builders() -> dict[str, Callable[..., Trajectory]]:
    """``traj.kind`` -> builder of every declared trajectory (imported on first use)."""
    return {k: _builder(k, s) for k, s in trajectory_schemas().items()}


def __getattr__(name: str) -> Any:
    # TRAJECTORIES is built on first access (the trajectory modules import this package)
    if name == "TRAJECTORIES":
        return trajectory_builders()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def make_trajectory(cfg: TrajectoryBaseConfig | None = None) -> Trajectory:
    """The validated trajectory of a config (raises ParameterError naming the bad field)."""
    schemas, builders = trajectory_schemas(), trajectory_builders()
    cfg = cfg if cfg is not None else schemas["figure_eight"]()
    build = builders.get(cfg.kind)
    if build is None:
        _fail("traj.kind", cfg.kind, f"must be one of {', '.join(builders)}")
    if not isinstance(cfg, schemas[cfg.kind]):
        _fail("traj.kind", cfg.kind, f"does not match the config type {type(cfg).__name__}")
    return build(cfg)
