"""The registry of trajectories: config ``kind`` -> builder of a
:class:`~cable_yaw.scenario.reference.Trajectory` from its validated config.

The schemas are :data:`cable_yaw.config.TRAJECTORY_SCHEMAS`; each names its builder
(``builder = "module:Class.from_config"``, a class variable), resolved here. A new trajectory:
its module, its config dataclass in ``config.py`` (with ``kind`` and ``builder``) and a yaml in
``conf/traj/`` (``defaults: [schema_KIND, _self_]``); docs/EXTENDING.md.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable

from cable_yaw.config import TRAJECTORY_SCHEMAS, TrajectoryBaseConfig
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


TRAJECTORIES: dict[str, Callable[..., Trajectory]] = {
    k: _builder(k, s) for k, s in TRAJECTORY_SCHEMAS.items()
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
