"""heading.mode=fixed: every quadrotor holds one yaw throughout (the conventional practice the
paper's introduction describes), beside the viewpoint heading of §11.4 (the default)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cable_yaw import compose, simulate
from cable_yaw.config import HeadingConfig
from cable_yaw.control.heading import heading_command
from cable_yaw.params import ParameterError
from cable_yaw.scenario.heading import HEADING_FIXED, make_heading_params


def test_the_command_is_the_held_yaw_at_every_time_and_place():
    HP = make_heading_params(HeadingConfig(mode="fixed", fixed_yaw_deg=30.0), 4)
    assert HP.mode == HEADING_FIXED
    want = (math.cos(math.radians(30)), math.sin(math.radians(30)), 0.0)
    for tau, x in ((0.0, (0.0, 0.0, -1.0)), (100.0, (-6.0, 0.0, -1.0)), (1e4, (3.0, -2.0, -1.0))):
        assert heading_command(tau, 36.0, 1.2, x, 0, HP, (1.0, 0.0, 0.0)) == pytest.approx(want, abs=1e-15)


def test_without_an_angle_the_payload_heading_of_the_first_update_is_held():
    HP = make_heading_params(HeadingConfig(mode="fixed"), 4)
    first = heading_command(0.0, 36.0, 0.7, (0.0, 0.0, -1.0), 2, HP, (0.0, 0.0, 0.0))
    assert first == pytest.approx((math.cos(0.7), math.sin(0.7), 0.0))
    assert heading_command(50.0, 36.0, -2.0, (0.0, 0.0, -1.0), 2, HP, first) == first


def test_a_bad_angle_is_refused():
    with pytest.raises(ParameterError, match="^heading.fixed_yaw_deg = 'x'"):
        make_heading_params(HeadingConfig(mode="fixed", fixed_yaw_deg="x"), 4)


@pytest.mark.parametrize("controller", ["dygc", "gc"])
def test_a_fixed_heading_run_holds_the_yaw(controller):
    res = simulate(compose([f"controller={controller}", "heading.mode=fixed", "sim.t_end=20"]))
    assert res.status == "completed", res.status_reason
    b1d = res.datasets["quadrotors/heading_command"]
    assert np.all(b1d == b1d[0, 0])  # the same command for every quadrotor at every sample
    yaw = np.arctan2(
        res.datasets["quadrotors/attitude"][..., 1, 0], res.datasets["quadrotors/attitude"][..., 0, 0]
    )
    t = res.datasets["time"]
    held = math.atan2(b1d[0, 0, 1], b1d[0, 0, 0])
    err = np.angle(np.exp(1j * (yaw[t > 0] - held)))
    assert np.abs(err).max() < math.radians(5.0)
