"""The extension points of docs/EXTENDING.md: what a new trajectory or controller has to
provide, and that a half-registered one is refused loudly."""

from dataclasses import dataclass

import pytest

from cable_yaw.config import TRAJECTORY_SCHEMAS, TrajectoryBaseConfig
from cable_yaw.scenario import trajectories as T


def test_every_trajectory_schema_names_its_builder():
    for kind, schema in TRAJECTORY_SCHEMAS.items():
        assert schema.kind == kind  # the default kind selects the schema itself
        assert T.TRAJECTORIES[kind] == T._builder(kind, schema)
        assert callable(T.TRAJECTORIES[kind])


def test_a_schema_without_builder_is_refused():
    @dataclass
    class NoBuilder(TrajectoryBaseConfig):
        kind: str = "nobuilder"

    with pytest.raises(RuntimeError, match="NoBuilder.*names no builder"):
        T._builder("nobuilder", NoBuilder)


def test_builder_resolves_a_dotted_attribute():
    @dataclass
    class Other(TrajectoryBaseConfig):
        builder = "cable_yaw.scenario.step:HoverStep.from_config"  # a ClassVar in a real schema

    from cable_yaw.scenario.step import HoverStep

    assert T._builder("x", Other) == HoverStep.from_config
