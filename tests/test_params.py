"""Invalid plant parameters raise one clear error naming the field and what is allowed."""

from __future__ import annotations

import math

import pytest

from cable_yaw import (
    IntegratorConfig,
    ParameterError,
    Plant,
    PlantConfig,
    make_plant_params,
    make_step_params,
)

BAD_PLANT = [
    ({"payload_mass": -1.0}, "plant.payload_mass", "> 0"),
    ({"payload_mass": 0.0}, "plant.payload_mass", "> 0"),
    ({"quad_mass": math.nan}, "plant.quad_mass", "finite"),
    ({"payload_inertia": [0.5, -0.01, 0.5]}, "plant.payload_inertia", "positive definite"),
    ({"payload_inertia": [[0.5, 0.1, 0], [0.0, 0.5, 0], [0, 0, 0.5]]}, "plant.payload_inertia", "symmetric"),
    ({"quad_inertia": [0.001, 0.001, 0.01]}, "plant.quad_inertia", "triangle inequality"),
    ({"quad_inertia": [0.001, math.nan, 0.01]}, "plant.quad_inertia", "finite"),
    ({"attachment_points": [[0.1, -0.9, -0.1], [0.1, 0.0, -0.1], [0.1, 0.9, -0.1]]}, "attachment_points",
     "collinear"),
    ({"attachment_points": [[0.1, -0.9, -0.1], [0.1, 0.9, -0.1]]}, "attachment_points", "n >= 3"),
    ({"attachment_points": [[0.1, -0.9, -0.1], [0.1, math.nan, 0], [-0.1, 0.9, -0.1]]}, "attachment_points",
     "finite"),
    ({"cable_stiffness": 0.0}, "plant.cable_stiffness", "> 0"),
    ({"cable_damping": -1.0}, "plant.cable_damping", ">= 0"),
    ({"cable_length": "long"}, "plant.cable_length", "number"),
    ({"rotor_thrust_max": math.inf}, "plant.rotor_thrust_max", "finite"),
    ({"model": "rigid"}, "plant.model", "elastic_exact, paper_rigid_coupled"),
    ({"cable_unilateral": "yes"}, "plant.cable_unilateral", "true or false"),
]  # fmt: skip


@pytest.mark.parametrize(("change", "field", "allowed"), BAD_PLANT)
def test_bad_plant_parameters(change, field, allowed):
    with pytest.raises(ParameterError) as err:
        make_plant_params(PlantConfig(**change))
    msg = str(err.value)
    assert field in msg and allowed in msg and "\n" not in msg, msg
    with pytest.raises(ParameterError):
        Plant(PlantConfig(**change))  # nothing half-built escapes the constructor either


@pytest.mark.parametrize(
    ("change", "field"),
    [({"step": 0.0}, "sim.integrator.step"), ({"step": -0.002}, "sim.integrator.step"),
     ({"step": math.nan}, "sim.integrator.step"), ({"method": "euler"}, "sim.integrator.method")],
)  # fmt: skip
def test_bad_integrator_parameters(change, field):
    with pytest.raises(ParameterError, match=field):
        make_step_params(IntegratorConfig(**change))


def test_defaults_are_table_3():
    P = make_plant_params()
    assert P.n == 4 and P.m0 == 1.87 and list(P.m) == [0.6] * 4
    assert P.J0 == (0.5111, 0, 0, 0, 0.0125, 0, 0, 0, 0.5111)
    assert math.isclose(P.lever, 0.15 / math.sqrt(2)) and P.c_tau == 0.015 and P.f_max == 4.0
    assert (P.l0, P.k, P.c, P.tau_m, P.g) == (0.8, 10000.0, 70.0, 0.033, 9.81)


@pytest.mark.parametrize("n", [3, 5])
def test_any_number_of_quadrotors(n):
    """n >= 3 non-collinear attachment points on a circle: hover is an equilibrium."""
    pts = [[0.5 * math.cos(2 * math.pi * i / n), 0.5 * math.sin(2 * math.pi * i / n), -0.1] for i in range(n)]
    plant = Plant(PlantConfig(attachment_points=pts))
    y = plant.hover_state()
    dy, _ = plant.derivatives(y, plant.hover_rotor_thrusts())
    assert plant.n == n and abs(dy[3:]).max() < 1e-10
