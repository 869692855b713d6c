"""The default attachment layout for n quadrotors (params.default_attachment_points) and how a
config chooses n (plant.n_quadrotors, plant.attachment_points)."""

from __future__ import annotations

import numpy as np
import pytest

from cable_yaw import ParameterError, PlantConfig, make_plant_params
from cable_yaw.params import PAPER_ATTACHMENT_POINTS, default_attachment_points, load_distribution_matrix
from cable_yaw.plant.state import hover_tensions

M0, G = 1.87, 9.81


def hover_distribution(rho: np.ndarray) -> np.ndarray:
    """(32) at hover: mu_i (n, 3) = (P^T (P P^T)^-1 [R0^T F_d; M_d])_i with R0 = I, the payload
    force F_d = -m0 g e3 (e3 down: the cables pull up) and no moment."""
    P = load_distribution_matrix(rho)
    Pdag = P.T @ np.linalg.inv(P @ P.T)
    return (Pdag @ np.array([0.0, 0.0, -M0 * G, 0.0, 0.0, 0.0])).reshape(-1, 3)


@pytest.mark.parametrize("n", range(3, 9))
def test_the_default_layout_gives_equal_hover_tensions(n):
    rho = default_attachment_points(n)
    assert rho.shape == (n, 3)
    mu = hover_distribution(rho)
    np.testing.assert_allclose(mu, np.tile([0.0, 0.0, -M0 * G / n], (n, 1)), rtol=0, atol=1e-12 * M0 * G)
    # the plant's static equilibrium (vertical cables) agrees
    P = make_plant_params(PlantConfig(n_quadrotors=n, payload_mass=M0, gravity=G))
    np.testing.assert_allclose(hover_tensions(P), M0 * G / n, rtol=1e-12)
    np.testing.assert_array_equal(P.rho, rho)


@pytest.mark.parametrize("n", range(3, 9))
def test_the_default_layout_lies_on_the_rod_and_off_one_line(n):
    rho = default_attachment_points(n)
    assert np.all(np.abs(rho[:, 0]) <= 0.1) and np.all(rho[:, 2] == -0.1)
    np.testing.assert_allclose(rho[:, 1], np.linspace(-0.9, 0.9, n), atol=1e-12)
    assert abs(rho[:, 0].sum()) < 1e-12 and abs(rho[:, 1].sum()) < 1e-12
    s = np.linalg.svd(load_distribution_matrix(rho), compute_uv=False)
    assert s[-1] > 0.05 * s[0]  # P P^T of (32) well conditioned, not just invertible


def test_the_check_sees_an_off_centre_layout():
    """The layout the paper's pattern gives for three points, the middle one centred at x = -0.1
    and the ends at +0.1: the moment balance about the rod's axis puts twice the load on the middle
    cable (what made the n = 3 loop diverge)."""
    mu = hover_distribution(np.array([[0.1, -0.9, -0.1], [-0.1, 0.0, -0.1], [0.1, 0.9, -0.1]]))
    np.testing.assert_allclose(-mu[:, 2], M0 * G * np.array([0.25, 0.5, 0.25]), rtol=1e-12)


def test_four_quadrotors_are_the_papers_points_exactly():
    assert default_attachment_points(4).tolist() == [list(p) for p in PAPER_ATTACHMENT_POINTS]
    for cfg in (
        PlantConfig(),
        PlantConfig(n_quadrotors=4),
        PlantConfig(attachment_points=PAPER_ATTACHMENT_POINTS),
    ):
        P = make_plant_params(cfg)
        assert P.n == 4 and P.rho.tolist() == [list(p) for p in PAPER_ATTACHMENT_POINTS]


def test_explicit_points_define_n():
    pts = [[0.1, -0.9, -0.1], [-0.1, 0.0, -0.1], [0.1, 0.9, -0.1]]
    assert make_plant_params(PlantConfig(attachment_points=pts)).n == 3
    assert make_plant_params(PlantConfig(attachment_points=pts, n_quadrotors=3)).n == 3


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"n_quadrotors": 2}, "plant.n_quadrotors = 2: must be an integer >= 3"),
        ({"n_quadrotors": 3.0}, "plant.n_quadrotors = 3.0: must be an integer >= 3"),
        ({"n_quadrotors": True}, "plant.n_quadrotors = True: must be an integer >= 3"),
        (
            {"n_quadrotors": 5, "attachment_points": PAPER_ATTACHMENT_POINTS},
            "plant.n_quadrotors = 5: must equal the number of plant.attachment_points (4)",
        ),
    ],
)
def test_bad_counts_are_refused_in_one_line(changes, message):
    with pytest.raises(ParameterError) as e:
        make_plant_params(PlantConfig(**changes))
    assert str(e.value).startswith(message) and "\n" not in str(e.value)


def test_two_quadrotors_cannot_hold_the_payload_by_32():
    """Any two points are collinear: no force at them has a moment about the line joining them,
    so P P^T of (32) is singular, whatever the layout (why n >= 3)."""
    rho = np.array([[0.1, -0.9, -0.1], [-0.1, 0.9, -0.1]])
    P = load_distribution_matrix(rho)
    assert np.linalg.matrix_rank(P @ P.T) == 5
