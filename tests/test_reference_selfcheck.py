"""Self-checks of the independent Cartesian reference model (tests/reference/cartesian.py).

These tests check the oracle against physics it must satisfy by construction (hover equilibrium, rotor
moment geometry, conservation laws, dissipation), so that it can then be trusted to check the production
S^2 formulation.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.reference import cartesian as ref

N = 4


def make_params(**overrides) -> dict:
    p = {
        "m0": 1.87,
        "J0": np.diag([0.5111, 0.0125, 0.5111]),
        "m": np.full(N, 0.6),
        "J": np.array([np.diag([0.0025, 0.00251, 0.00432])] * N),
        "rho": np.array(
            [
                [0.1, -0.9, -0.1],
                [-0.1, -0.3, -0.1],
                [-0.1, 0.3, -0.1],
                [0.1, 0.9, -0.1],
            ]
        ),
        "l0": 0.8,
        "k": 10000.0,
        "c": 70.0,
        "g": 9.81,
        "d": 0.15,
        "c_tau": 0.015,
        "tau_m": 0.033,
        "unilateral": False,
    }
    p.update(overrides)
    return p


def rotation(axis, angle) -> np.ndarray:
    """Rodrigues formula."""
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    K = ref.hat(axis)
    return np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * K @ K


def hover_state(p: dict) -> tuple[dict, np.ndarray]:
    """Hover equilibrium state and the matching rotor thrust command."""
    e3 = np.array([0.0, 0.0, 1.0])
    l = p["l0"] + p["m0"] * p["g"] / (N * p["k"])
    x0 = np.array([0.3, -0.2, -1.5])
    f_hover = (p["m"] + p["m0"] / N) * p["g"] / 4.0  # (n,)
    f = np.repeat(f_hover[:, None], 4, axis=1)
    s = {
        "x0": x0,
        "v0": np.zeros(3),
        "R0": np.eye(3),
        "W0": np.zeros(3),
        "xq": x0 + p["rho"] - l * e3,
        "vq": np.zeros((N, 3)),
        "Rq": np.array([np.eye(3)] * N),
        "Wq": np.zeros((N, 3)),
        "f": f,
    }
    return s, f.copy()


def perturbed_state(p: dict, rng: np.random.Generator) -> dict:
    """Hover geometry with a spinning payload, displaced/moving quads and spinning quads, zero thrust."""
    s, _ = hover_state(p)
    s["R0"] = rotation(rng.normal(size=3), 0.1)
    w_axis = rng.normal(size=3)
    s["W0"] = 0.5 * w_axis / np.linalg.norm(w_axis)  # 0.5 rad/s about a random axis
    s["v0"] = rng.normal(scale=0.02, size=3)
    # Quads: start where the (rotated) payload's attachment points are, displaced by a few mm.
    pos, vel = ref.attachment_points(s, p)
    l = p["l0"] + p["m0"] * p["g"] / (N * p["k"])
    s["xq"] = pos - l * np.array([0.0, 0.0, 1.0]) + rng.uniform(-0.005, 0.005, size=(N, 3))
    s["vq"] = vel + rng.uniform(-0.05, 0.05, size=(N, 3))
    s["Rq"] = np.array([rotation(rng.normal(size=3), 0.2) for _ in range(N)])
    s["Wq"] = rng.normal(scale=1.0, size=(N, 3))
    s["f"] = np.zeros((N, 4))
    return s


def kinetic_plus_spring(s: dict, p: dict) -> float:
    """Energy minus its gravitational part (scale for the relative energy tolerance)."""
    m = p["m"]
    potential = -p["g"] * (p["m0"] * s["x0"][2] + m @ s["xq"][:, 2])
    return ref.energy(s, p) - potential


# -------------------------------------------------------------------------------------------------


def test_pack_unpack_roundtrip():
    rng = np.random.default_rng(1)
    p = make_params()
    s = perturbed_state(p, rng)
    s["f"] = rng.uniform(0, 5, size=(N, 4))
    y = ref.pack(s)
    assert y.shape == (18 + 22 * N,)
    s2 = ref.unpack(y, N)
    for key in ref.STATE_KEYS:
        np.testing.assert_array_equal(s2[key], s[key])
    np.testing.assert_array_equal(y[6:15], s["R0"].ravel())  # row-major


def test_hover_equilibrium():
    p = make_params()
    s, fcmd = hover_state(p)
    der = ref.derivatives(s, p, fcmd, {})
    for key in ("v0", "W0", "vq", "Wq", "f"):
        assert np.max(np.abs(der[key])) < 1e-10, (key, der[key])
    # kinematics: zero velocities give zero position/attitude rates as well
    for key in ("x0", "R0", "xq", "Rq"):
        assert np.max(np.abs(der[key])) == 0.0
    cab = ref.cable_geometry(s, p)
    np.testing.assert_allclose(cab["q"], np.tile([0.0, 0.0, 1.0], (N, 1)), atol=1e-14)
    np.testing.assert_allclose(cab["T"], p["m0"] * p["g"] / N, rtol=1e-9)
    # missing dist / None means zero disturbance
    der_none = ref.derivatives(s, p, fcmd, None)
    np.testing.assert_array_equal(ref.pack(der_none), ref.pack(der))


def test_rotor_one_moment():
    p = make_params()
    f1 = 2.7
    f = np.zeros((N, 4))
    f[:, 0] = f1
    thrust, moment = ref.rotor_wrench(f, p)
    s_lever = p["d"] / np.sqrt(2.0)
    np.testing.assert_allclose(thrust, f1, rtol=1e-15)
    expected = np.array([-s_lever * f1, s_lever * f1, -p["c_tau"] * f1])
    np.testing.assert_allclose(moment, np.tile(expected, (N, 1)), rtol=1e-14, atol=1e-15)


def test_rotor_moments_all_rotors_signs():
    p = make_params()
    sl = p["d"] / np.sqrt(2.0)
    ct = p["c_tau"]
    f = np.eye(4)  # quad i has rotor i at 1 N
    _, moment = ref.rotor_wrench(f, p)
    expected = np.array(
        [
            [-sl, sl, -ct],
            [-sl, -sl, ct],
            [sl, -sl, -ct],
            [sl, sl, ct],
        ]
    )
    np.testing.assert_allclose(moment, expected, atol=1e-15)


def test_disturbances_and_thrust_direction():
    """Disturbances enter as stated; thrust acts along -b3 in the inertial frame."""
    p = make_params()
    s, fcmd = hover_state(p)
    base = ref.derivatives(s, p, fcmd, {})
    rng = np.random.default_rng(7)
    dist = {
        "F0": rng.normal(size=3),
        "M0": rng.normal(size=3),
        "Fq": rng.normal(size=(N, 3)),
        "Mq": rng.normal(size=(N, 3)),
    }
    der = ref.derivatives(s, p, fcmd, dist)
    np.testing.assert_allclose(der["v0"] - base["v0"], dist["F0"] / p["m0"], atol=1e-12)
    np.testing.assert_allclose(der["W0"] - base["W0"], np.linalg.solve(p["J0"], dist["M0"]), atol=1e-12)
    np.testing.assert_allclose(der["vq"] - base["vq"], dist["Fq"] / p["m"][:, None], atol=1e-12)
    dWq = np.array([np.linalg.solve(p["J"][i], dist["Mq"][i]) for i in range(N)])
    np.testing.assert_allclose(der["Wq"] - base["Wq"], dWq, atol=1e-10)
    # tilt quad 0 by 90 deg about body x: b3 -> -e2 inertial, so thrust pushes along +e2
    s["Rq"][0] = rotation([1.0, 0.0, 0.0], np.pi / 2)
    der = ref.derivatives(s, p, fcmd, {})
    a_thrust = fcmd[0].sum() / p["m"][0]
    np.testing.assert_allclose(der["vq"][0] - base["vq"][0], a_thrust * np.array([0.0, 1.0, 1.0]), atol=1e-12)


def test_unilateral_tension():
    p = make_params(unilateral=True)
    s, _ = hover_state(p)
    s["xq"][0, 2] += 0.01  # quad 0 lowered by 1 cm -> slack cable
    s["vq"][1, 2] = 10.0  # quad 1 moving down fast -> k*stretch + c*ldot < 0
    cab = ref.cable_geometry(s, p)
    assert cab["l"][0] < p["l0"] and cab["T"][0] == 0.0
    assert cab["l"][1] > p["l0"] and cab["T"][1] == 0.0
    np.testing.assert_allclose(cab["T"][2:], p["m0"] * p["g"] / N, rtol=1e-9)
    # bilateral variant pushes on a slack cable
    cab_b = ref.cable_geometry(s, make_params())
    assert cab_b["T"][0] < 0.0 and cab_b["T"][1] < 0.0


def test_power_balance():
    """dE/dt (finite difference along the vector field) equals the power of the non-conservative forces.

    This checks, at one instant, that the cable moment on the payload is consistent with the velocity of
    the attachment point, that damping dissipates c * ldot^2, and that thrust, rotor moments and all
    disturbances enter with the right frames and signs.
    """
    p = make_params(c=70.0)
    rng = np.random.default_rng(99)
    s = perturbed_state(p, rng)
    s["f"] = rng.uniform(1.0, 4.0, size=(N, 4))
    fcmd = rng.uniform(1.0, 4.0, size=(N, 4))
    dist = {
        "F0": rng.normal(size=3),
        "M0": rng.normal(size=3),
        "Fq": rng.normal(size=(N, 3)),
        "Mq": 0.1 * rng.normal(size=(N, 3)),
    }
    der = ref.derivatives(s, p, fcmd, dist)
    y, dy = ref.pack(s), ref.pack(der)
    h = 1e-5
    e_plus = ref.energy(ref.unpack(y + h * dy, N), p)
    e_minus = ref.energy(ref.unpack(y - h * dy, N), p)
    dE_dt = (e_plus - e_minus) / (2 * h)

    thrust, moment = ref.rotor_wrench(s["f"], p)
    u = np.einsum("ijk,k->ij", s["Rq"], [0.0, 0.0, -1.0]) * thrust[:, None]
    cab = ref.cable_geometry(s, p)
    terms = np.array(
        [
            np.sum(u * s["vq"]),
            np.sum(dist["Fq"] * s["vq"]),
            np.sum(moment * s["Wq"]),
            np.sum(dist["Mq"] * s["Wq"]),
            dist["F0"] @ s["v0"],
            dist["M0"] @ s["W0"],
            -p["c"] * np.sum(cab["ldot"] ** 2),
        ]
    )
    assert np.all(np.abs(terms) > 1e-3), terms  # every term is active
    scale = np.sum(np.abs(terms))
    assert abs(dE_dt - terms.sum()) <= 1e-8 * scale, (dE_dt, terms)


def test_conservation_without_damping():
    p = make_params(c=0.0)
    rng = np.random.default_rng(12345)
    s0 = perturbed_state(p, rng)
    zero = np.zeros((N, 4))
    t_eval = np.linspace(0.0, 1.0, 21)
    _, states = ref.integrate(s0, p, zero, {}, 1.0, rtol=1e-12, atol=1e-12, t_eval=t_eval)

    E0 = ref.energy(s0, p)
    scale = kinetic_plus_spring(s0, p)
    P0 = ref.linear_momentum(s0, p)
    L0 = ref.angular_momentum_about_com(s0, p)
    M = p["m0"] + p["m"].sum()
    e3 = np.array([0.0, 0.0, 1.0])
    assert scale > 1e-3  # the perturbation is not trivial
    for t, s in zip(t_eval, states, strict=True):
        assert abs(ref.energy(s, p) - E0) <= 1e-8 * scale, (t, ref.energy(s, p) - E0)
        np.testing.assert_allclose(ref.linear_momentum(s, p), P0 + M * p["g"] * t * e3, rtol=0, atol=1e-9)
        L = ref.angular_momentum_about_com(s, p)
        assert np.linalg.norm(L - L0) <= 1e-8 * np.linalg.norm(L0), (t, L - L0)
    # the motion is genuinely non-trivial: cables stretch and relax during the run
    lengths = np.array([ref.cable_geometry(s, p)["l"] for s in states])
    assert np.ptp(lengths) > 1e-4


def test_energy_non_increasing_with_damping():
    p = make_params(c=70.0)
    rng = np.random.default_rng(2024)
    s0 = perturbed_state(p, rng)
    zero = np.zeros((N, 4))
    t_eval = np.linspace(0.0, 1.0, 50)
    _, states = ref.integrate(s0, p, zero, {}, 1.0, rtol=1e-12, atol=1e-12, t_eval=t_eval)
    E = np.array([ref.energy(s, p) for s in states])
    assert np.all(np.diff(E) <= 1e-9), np.diff(E).max()
    # damping actually dissipates a noticeable part of the kinetic+spring energy
    assert E[0] - E[-1] > 0.01 * kinetic_plus_spring(s0, p)


@pytest.mark.parametrize("n_quads", [3, 5])
def test_other_team_sizes_hover(n_quads):
    """n is not hard-coded to 4: a symmetric triangle / pentagon of cables also hovers."""
    angles = 2 * np.pi * np.arange(n_quads) / n_quads
    rho = np.stack([0.5 * np.cos(angles), 0.5 * np.sin(angles), np.full(n_quads, -0.1)], axis=1)
    p = make_params(
        m=np.full(n_quads, 0.6),
        J=np.array([np.diag([0.0025, 0.00251, 0.00432])] * n_quads),
        rho=rho,
    )
    l = p["l0"] + p["m0"] * p["g"] / (n_quads * p["k"])
    f = np.full((n_quads, 4), (0.6 + p["m0"] / n_quads) * p["g"] / 4.0)
    s = {
        "x0": np.zeros(3),
        "v0": np.zeros(3),
        "R0": np.eye(3),
        "W0": np.zeros(3),
        "xq": rho - l * np.array([0.0, 0.0, 1.0]),
        "vq": np.zeros((n_quads, 3)),
        "Rq": np.array([np.eye(3)] * n_quads),
        "Wq": np.zeros((n_quads, 3)),
        "f": f,
    }
    der = ref.derivatives(s, p, f, {})
    for key in ("v0", "W0", "vq", "Wq", "f"):
        assert np.max(np.abs(der[key])) < 1e-10, key
