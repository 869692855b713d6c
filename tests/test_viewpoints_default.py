"""The default heading viewpoints for any n (config.default_viewpoints): n = 4 exactly the
paper's points (Q19), other n spread on a circle, so ``plant.n_quadrotors=3`` needs no explicit
``heading.viewpoints``; explicit points of the wrong count are still refused."""

import math

import numpy as np
import pytest

from cable_yaw.cli.app import compose
from cable_yaw.config import HeadingConfig, PlantConfig, RunConfig, default_viewpoints
from cable_yaw.params import ParameterError
from cable_yaw.scenario.heading import make_heading_params
from cable_yaw.sim.runner import prepare

PAPER = [[-6.0, 0.0], [0.0, 2.0], [0.0, -2.0], [6.0, 0.0]]


def test_n4_default_is_the_papers_points():
    assert default_viewpoints(4) == PAPER
    assert RunConfig().heading.viewpoints == PAPER
    assert compose([]).heading.viewpoints == PAPER
    np.testing.assert_array_equal(make_heading_params(HeadingConfig(), 4).viewpoints, PAPER)


@pytest.mark.parametrize("n", [3, 5, 6, 8])
def test_other_n_spread_on_a_circle(n):
    V = np.array(default_viewpoints(n))
    assert V.shape == (n, 2)
    np.testing.assert_allclose(np.hypot(V[:, 0], V[:, 1]), 6.0, atol=1e-8)
    ang = np.sort(np.mod(np.arctan2(V[:, 1], V[:, 0]), 2 * math.pi))
    np.testing.assert_allclose(np.diff(ang), 2 * math.pi / n, atol=1e-8)  # evenly spread
    np.testing.assert_allclose(V[0], [-6.0, 0.0], atol=1e-12)  # quadrotor 1 looks towards -x
    np.testing.assert_array_equal(make_heading_params(HeadingConfig(), n).viewpoints, V)


@pytest.mark.parametrize("over, n", [(["plant.n_quadrotors=3"], 3), (["plant.n_quadrotors=6"], 6)])
def test_composed_config_gets_the_default_for_its_n(over, n):
    cfg = compose(over)
    assert cfg.heading.viewpoints == default_viewpoints(n)  # the logged config holds the points used
    pp = prepare(cfg)
    assert pp.P.n == n and pp.HP.viewpoints.shape == (n, 2)


def test_attachment_points_set_the_n():
    rho = [[0.0, y, -0.1] for y in (-0.5, 0.0, 0.5)]
    rho[1][0] = 0.1  # not collinear
    cfg = RunConfig(plant=PlantConfig(attachment_points=rho))
    assert cfg.heading.viewpoints == default_viewpoints(3)


def test_explicit_points_of_the_wrong_count_still_refused():
    with pytest.raises(ParameterError, match="heading.viewpoints"):
        prepare(compose(["plant.n_quadrotors=3", "heading.viewpoints=[[0,0],[1,1]]"]))
    with pytest.raises(ParameterError, match="heading.viewpoints"):
        make_heading_params(HeadingConfig(viewpoints=PAPER), 3)


def test_the_given_heading_config_is_not_changed():
    h = HeadingConfig()
    a = RunConfig(heading=h, plant=PlantConfig(n_quadrotors=3))
    b = RunConfig(heading=h, plant=PlantConfig(n_quadrotors=5))
    assert h.viewpoints is None
    assert a.heading.viewpoints == default_viewpoints(3) and b.heading.viewpoints == default_viewpoints(5)
