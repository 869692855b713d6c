"""Conservation laws of Model A (c = 0, no thrust, no disturbances) and dissipation with c > 0.

The continuous vector field conserves energy, linear momentum (up to gravity's impulse) and
angular momentum about the centre of mass exactly; a Runge-Kutta step does not. The 31 Hz cable
mode has |lambda| h ~ 0.4 at the default h = 2 ms, where RK4's numerical damping of that mode is
visible in the energy (~3e-3 of the internal energy over 10 s). So the laws are checked in two
ways: tightly at a step that resolves the cable mode, and by their convergence towards exact
conservation as h shrinks (the drift is discretisation error, not physics).
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.helpers import random_state, reference_params, to_reference
from tests.reference import cartesian as ref


def invariants(plant, y0, t_end=10.0, samples=100):
    P = plant.params
    pr = reference_params(P)
    every = max(1, int(round(t_end / samples / plant.step_params.h)))
    res = plant.simulate(y0, np.zeros((P.n, 4)), t_end=t_end, log_every=every)
    states = [to_reference(y, P) for y in res.y]
    E = np.array([ref.energy(s, pr) for s in states])
    Pm = np.array([ref.linear_momentum(s, pr) for s in states])
    L = np.array([ref.angular_momentum_about_com(s, pr) for s in states])
    M = P.m0 + sum(P.m)
    P_expected = Pm[0] + M * P.g * res.t[:, None] * np.array([0.0, 0.0, 1.0])
    # Energy of the motion relative to the falling centre of mass, plus the springs: the part
    # an integrator can corrupt (the rest is free fall), used as the scale of the energy error.
    com_z = ref.centre_of_mass(states[0], pr)[2]
    E_internal = E[0] - (0.5 * Pm[0] @ Pm[0] / M - P.g * M * com_z)
    return {
        "energy": np.abs(E - E[0]).max() / E_internal,
        "momentum": np.abs(Pm - P_expected).max() / np.abs(P_expected).max(),
        "angular_momentum": np.abs(L - L[0]).max() / np.linalg.norm(L[0]),
        "E_internal": E_internal,
        "energy_trace": E,
    }


@pytest.mark.parametrize("method", ["rkmk4", "rk4_projected"])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_conservation_at_resolving_step(make_plant, method, seed):
    plant = make_plant(plant={"cable_damping": 0.0}, integrator={"step": 2.5e-4, "method": method})
    y0 = random_state(np.random.default_rng(seed), plant.params)
    inv = invariants(plant, y0)
    assert inv["E_internal"] > 0.1  # the state really moves: rotating payload, swinging cables
    assert inv["energy"] < 1e-6, inv["energy"]
    assert inv["momentum"] < 1e-9, inv["momentum"]
    assert inv["angular_momentum"] < 1e-8, inv["angular_momentum"]


def test_conservation_errors_converge_to_zero(make_plant):
    """Halving h divides the drift of every invariant by at least 2^4: the plant conserves
    exactly and only the integrator's truncation error remains."""
    y0 = random_state(np.random.default_rng(7), make_plant().params)
    errs = [
        invariants(make_plant(plant={"cable_damping": 0.0}, integrator={"step": h}), y0)
        for h in (1e-3, 5e-4, 2.5e-4)
    ]
    for key in ("energy", "momentum", "angular_momentum"):
        for coarse, fine in zip(errs, errs[1:], strict=False):
            assert coarse[key] / fine[key] > 2**4 * 0.9, (key, coarse[key], fine[key])


def test_default_step_momentum(make_plant):
    """At the default 2 ms step linear momentum still holds to 1e-9 relative over 10 s."""
    plant = make_plant(plant={"cable_damping": 0.0})
    inv = invariants(plant, random_state(np.random.default_rng(4), plant.params))
    assert inv["momentum"] < 1e-9


@pytest.mark.parametrize("seed", [5, 6])
def test_damping_never_adds_energy(make_plant, seed):
    plant = make_plant(integrator={"step": 5e-4})
    y0 = random_state(np.random.default_rng(seed), plant.params, stretch=2e-3, stretch_rate=0.05)
    E = invariants(plant, y0, t_end=2.0, samples=400)["energy_trace"]
    assert np.all(np.diff(E) <= 1e-9 * abs(E[0]) + 1e-12)
    assert E[-1] < E[0] - 1e-3  # and it does dissipate
