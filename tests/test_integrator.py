"""The manifold integrator: constraints held to round-off, fourth-order convergence, equilibrium."""

from __future__ import annotations

import numpy as np
import pytest

from cable_yaw.plant.state import StateView
from tests.helpers import manifold_errors, random_disturbance, random_state


@pytest.mark.parametrize("method", ["rkmk4", "rk4_projected"])
def test_manifold_after_1e5_steps(make_plant, rng, method):
    plant = make_plant(integrator={"method": method})
    P = plant.params
    y0 = random_state(rng, P, payload_rate=1.0, quad_rate=3.0)
    fcmd = plant.hover_rotor_thrusts() + rng.uniform(-0.05, 0.05, (P.n, 4))
    res = plant.simulate(y0, fcmd, t_end=1e5 * plant.step_params.h, log_every=10_000)
    assert res.finite and round(res.t[-1] / plant.step_params.h) == 100_000
    errs = manifold_errors(res.y[-1], P.n)
    assert errs["q_norm"] < 1e-12, errs
    assert errs["orthogonality"] < 1e-12, errs
    assert errs["det"] < 1e-12, errs
    assert errs["q_dot_omega"] < 1e-12, errs


def _final_state(plant_factory, y0, fcmd, dist, h, method):
    plant = plant_factory(integrator={"step": h, "method": method})
    return plant.simulate(y0, fcmd, dist, t_end=1.0, log_every=10**9).y[-1]


def _state_distance(a, b, n):
    """Distance between two states: vector parts plus rotation angles and cable angles."""
    sa, sb = StateView(a, n), StateView(b, n)
    d = [np.abs(a[:6] - b[:6]).max(), np.abs(sa.Omega0 - sb.Omega0).max(), np.abs(sa.R0 - sb.R0).max()]
    d += [np.abs(sa.q - sb.q).max(), np.abs(sa.omega - sb.omega).max(), np.abs(sa.l - sb.l).max()]
    d += [np.abs(sa.ldot - sb.ldot).max(), np.abs(sa.R - sb.R).max(), np.abs(sa.Omega - sb.Omega).max()]
    d += [np.abs(sa.f - sb.f).max()]
    return max(d)


@pytest.mark.parametrize("method", ["rkmk4", "rk4_projected"])
def test_fourth_order_convergence(make_plant, rng, method):
    """Error after 1 s against a reference at h/32, for h, h/2, h/4, h/8 (h = 2 ms)."""
    P = make_plant().params
    y0 = random_state(rng, P, quad_rate=2.0)
    fcmd = rng.uniform(1.5, 3.5, (P.n, 4))
    dist, _ = random_disturbance(rng, P.n)
    hs = [2e-3 / 2**k for k in range(4)]
    ref_state = _final_state(make_plant, y0, fcmd, dist, 2e-3 / 32, method)
    errs = [_state_distance(_final_state(make_plant, y0, fcmd, dist, h, method), ref_state, P.n) for h in hs]
    slope = np.polyfit(np.log(hs), np.log(errs), 1)[0]
    print(f"{method}: order slope {slope:.2f}, errors {[f'{e:.1e}' for e in errs]}")
    assert 3.7 < slope < 4.3, (slope, errs)


def test_hover_is_an_equilibrium(plant):
    P = plant.params
    y0 = plant.hover_state(x0=(1.0, 4.0, -1.0))
    dy, T = plant.derivatives(y0, plant.hover_rotor_thrusts())
    assert np.abs(dy[3:]).max() < 1e-10  # every acceleration (and rate) vanishes; dy[:3] = v0 = 0
    np.testing.assert_allclose(T, P.m0 * P.g / P.n, rtol=1e-12)
    res = plant.simulate(y0, plant.hover_rotor_thrusts(), t_end=10.0, log_every=500)
    assert np.abs(res.y - y0).max() < 1e-10


def test_hover_equilibrium_model_b(make_plant):
    plant = make_plant(plant={"model": "paper_rigid_coupled"})
    y0 = plant.hover_state(x0=(0.0, 4.0, -1.0))
    dy, T = plant.derivatives(y0, plant.hover_rotor_thrusts())
    assert np.abs(dy[3:]).max() < 1e-10
    np.testing.assert_allclose(T, plant.params.m0 * plant.params.g / plant.params.n, rtol=1e-10)


def test_zero_order_hold_of_inputs(plant, rng):
    """A sequence of inputs held for `hold` steps equals stepping with each sample by hand."""
    P = plant.params
    y0 = random_state(rng, P)
    seq = rng.uniform(2.0, 3.0, (3, P.n, 4))
    res = plant.simulate(y0, seq, t_end=6 * plant.step_params.h, hold_steps=2, log_every=100)
    y = y0.copy()
    for k in range(3):
        plant.step(y, seq[k], n_steps=2)
    np.testing.assert_array_equal(res.y[-1], y)
