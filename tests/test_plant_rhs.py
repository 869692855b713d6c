"""The compiled right-hand side (S^2 x R formulation) against the Cartesian Newton-Euler reference."""

from __future__ import annotations

import numpy as np
import pytest

from cable_yaw.plant.state import StateView
from tests.helpers import random_disturbance, random_state, reference_params, to_reference
from tests.reference import cartesian as ref


def quad_accelerations(y, dy, P):
    """xddot_i from (8) differentiated twice, using the plant's derivatives (n, 3)."""
    s, d = StateView(y, P.n), StateView(dy, P.n)
    rho = np.asarray(P.rho)
    W, Wd = s.Omega0, d.Omega0
    att = (np.cross(W, np.cross(W, rho)) + np.cross(Wd, rho)) @ s.R0.T
    qd = np.cross(s.omega, s.q)
    qdd = np.cross(d.omega, s.q) + np.cross(s.omega, qd)
    return d.v0 + att - d.ldot[:, None] * s.q - 2 * s.ldot[:, None] * qd - s.l[:, None] * qdd


@pytest.mark.parametrize("unilateral", [False, True])
def test_rhs_matches_cartesian_reference(make_plant, rng, unilateral):
    plant = make_plant(plant={"cable_unilateral": unilateral})
    P = plant.params
    pref = reference_params(P)
    worst = 0.0
    for _ in range(25):
        y = random_state(rng, P, stretch=2e-3, rotor_thrust=4.0)
        fcmd = rng.uniform(0, 4, (P.n, 4))
        dist, dref = random_disturbance(rng, P.n)
        dy, T = plant.derivatives(y, fcmd, dist)
        r = ref.derivatives(to_reference(y, P), pref, fcmd, dref)
        np.testing.assert_allclose(T, ref.cable_geometry(to_reference(y, P), pref)["T"], rtol=0, atol=1e-9)
        d = StateView(dy, P.n)
        pairs = [
            (d.v0, r["v0"]),
            (d.Omega0, r["W0"]),
            (quad_accelerations(y, dy, P), r["vq"]),
            (d.Omega, r["Wq"]),
            (d.f, r["f"]),
            (d.x0, r["x0"]),
        ]
        for mine, theirs in pairs:
            scale = max(1.0, np.abs(theirs).max())
            err = np.abs(mine - theirs).max() / scale
            worst = max(worst, err)
    assert worst < 1e-12, worst


def test_unilateral_cables_go_slack(make_plant, rng):
    plant = make_plant(plant={"cable_unilateral": True})
    P = plant.params
    y = random_state(rng, P)
    s = StateView(y, P.n)
    s.l[:] = P.l0 - 1e-3  # all cables shorter than their natural length: slack
    _, T = plant.derivatives(y, np.zeros((P.n, 4)))
    assert np.all(T == 0.0)
    s.l[:] = P.l0 + 1e-3
    s.ldot[:] = -1.0  # taut but shortening fast: the damper would push, a cable cannot
    _, T = plant.derivatives(y, np.zeros((P.n, 4)))
    assert np.all(T == 0.0)
    bil = make_plant()
    _, T = bil.derivatives(y, np.zeros((P.n, 4)))
    assert np.all(T < 0.0)  # the default bilateral spring-damper does push
