"""Model A against the independent Cartesian Newton-Euler reference, and Model B in the rigid limit."""

from __future__ import annotations

import numpy as np
import pytest

from tests.helpers import random_disturbance, random_state, reference_params, to_reference
from tests.reference import cartesian as ref


@pytest.mark.parametrize("seed", [11, 12])
def test_model_a_matches_cartesian_reference_over_2s(make_plant, seed):
    """Positions and velocities of every body agree to 1e-8 over 2 s (random state, random
    constant rotor commands, constant disturbances). The reference runs DOP853 at rtol = atol =
    1e-12 on the embedded Cartesian state; the plant RKMK4 at h = 0.1 ms, where its own
    truncation error is ~1e-11 (from the measured 4th-order constant)."""
    rng = np.random.default_rng(seed)
    plant = make_plant(integrator={"step": 1e-4})
    P = plant.params
    y0 = random_state(rng, P, rotor_thrust=3.5)
    fcmd = rng.uniform(1.5, 3.5, (P.n, 4))
    dist, dref = random_disturbance(rng, P.n)
    t_eval = np.linspace(0.0, 2.0, 11)
    mine = plant.simulate(y0, fcmd, dist, t_end=2.0, log_every=2000)
    np.testing.assert_allclose(mine.t, t_eval, atol=1e-12)
    _, theirs = ref.integrate(to_reference(y0, P), reference_params(P), fcmd, dref, 2.0, t_eval=t_eval)
    worst = 0.0
    for y, r in zip(mine.y, theirs, strict=True):
        s = to_reference(y, P)
        for key in ("x0", "v0", "xq", "vq", "W0", "Wq"):
            worst = max(worst, np.abs(s[key] - r[key]).max())
    print(f"model A vs reference, worst position/velocity difference: {worst:.2e}")
    assert worst < 1e-8, worst
    # the run is not trivial: the system moved by metres and the cables swung
    assert np.abs(theirs[-1]["x0"] - theirs[0]["x0"]).max() > 1.0


def test_rigid_limit_model_a_approaches_model_b(make_plant, rng):
    """|Model A - Model B| over 1 s shrinks as the cable stiffness k grows (both from a state
    whose stretch is the quasi-static one, so no cable transient is started)."""
    diffs = []
    base = make_plant().params
    y0 = random_state(rng, base, stretch=0.0, stretch_rate=0.0, payload_rate=0.3, swing_rate=0.3)
    fcmd = np.full((base.n, 4), 2.617)
    for k in (1e4, 1e5, 1e6):
        h = min(2e-3, 0.05 / np.sqrt(k / 0.6))  # resolve the cable mode at every stiffness
        out = []
        for model in ("elastic_exact", "paper_rigid_coupled"):
            plant = make_plant(plant={"model": model, "cable_stiffness": k}, integrator={"step": h})
            P = plant.params
            y = y0.copy()
            # quasi-static stretch for this k: the rigid-constraint tension of Model B over k
            _, T_rigid = make_plant(plant={"model": "paper_rigid_coupled", "cable_stiffness": k}).derivatives(
                y, fcmd
            )
            plant.view(y).l[:] = P.l0 + T_rigid / k
            out.append(plant.simulate(y, fcmd, t_end=1.0, log_every=10**9).y[-1])
        diffs.append(np.abs(out[0][:18] - out[1][:18]).max())
    print("rigid limit |A - B| for k = 1e4, 1e5, 1e6:", ", ".join(f"{d:.2e}" for d in diffs))
    assert diffs[0] > diffs[1] > diffs[2], diffs
    assert diffs[2] < 0.1 * diffs[0], diffs
