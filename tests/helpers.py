"""Test helpers: random valid plant states and the map to the Cartesian reference's coordinates."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from cable_yaw.params import PlantParams
from cable_yaw.plant.state import StateView, hover_state
from tests.reference import cartesian as ref


def reference_params(P: PlantParams) -> dict:
    """The reference model's parameter dict for the same plant."""
    return {
        "m0": P.m0,
        "J0": np.array(P.J0).reshape(3, 3),
        "m": np.array(P.m),
        "J": np.array(P.J).reshape(P.n, 3, 3),
        "rho": np.array(P.rho),
        "l0": P.l0,
        "k": P.k,
        "c": P.c,
        "g": P.g,
        "d": P.lever * np.sqrt(2.0),
        "c_tau": P.c_tau,
        "tau_m": P.tau_m,
        "unilateral": P.unilateral,
    }


def to_reference(y: np.ndarray, P: PlantParams) -> dict:
    """Cartesian state of the reference (quadrotor positions and velocities from (8))."""
    s = StateView(y, P.n)
    return {
        "x0": s.x0.copy(),
        "v0": s.v0.copy(),
        "R0": s.R0.copy(),
        "W0": s.Omega0.copy(),
        "xq": s.quad_positions(P),
        "vq": s.quad_velocities(P),
        "Rq": s.R.copy(),
        "Wq": s.Omega.copy(),
        "f": s.f.copy(),
    }


def from_reference(r: dict, P: PlantParams) -> np.ndarray:
    """Manifold state from a reference state: q, l, omega, ldot from the cable vector."""
    y = np.zeros_like(hover_state(P))
    s = StateView(y, P.n)
    s.x0[:], s.v0[:], s.R0[:], s.Omega0[:] = r["x0"], r["v0"], r["R0"], r["W0"]
    pos, vel = ref.attachment_points(r, reference_params(P))
    d, dd = pos - r["xq"], vel - r["vq"]
    l = np.linalg.norm(d, axis=1)
    q = d / l[:, None]
    s.q[:], s.l[:] = q, l
    s.ldot[:] = np.einsum("ij,ij->i", q, dd)
    s.omega[:] = np.cross(q, dd) / l[:, None]  # q x qdot, with qdot = (dd - ldot q)/l
    s.R[:], s.Omega[:], s.f[:] = r["Rq"], r["Wq"], r["f"]
    return y


def random_state(
    rng: np.random.Generator,
    P: PlantParams,
    payload_rate: float = 0.5,
    swing: float = 0.3,
    swing_rate: float = 0.5,
    stretch: float = 5e-4,
    stretch_rate: float = 0.01,
    quad_tilt: float = 0.3,
    quad_rate: float = 1.0,
    rotor_thrust: float = 0.0,
) -> np.ndarray:
    """A random valid state: rotating payload, swinging and stretched cables, spinning quads.

    Angles in rad, rates in rad/s, stretch (m) about the static stretch, rotor thrusts uniform in
    [0, rotor_thrust] N.
    """
    y = hover_state(P, x0=rng.uniform(-1, 1, 3))
    s = StateView(y, P.n)
    s.R0[:] = Rotation.from_rotvec(rng.normal(size=3)).as_matrix()
    s.v0[:] = rng.normal(scale=0.3, size=3)
    s.Omega0[:] = rng.normal(scale=payload_rate, size=3)
    for i in range(P.n):
        q = Rotation.from_rotvec(np.r_[rng.normal(scale=swing, size=2), 0.0]).apply([0.0, 0.0, 1.0])
        w = rng.normal(scale=swing_rate, size=3)
        s.q[i], s.omega[i] = q, w - (w @ q) * q
        s.R[i] = Rotation.from_rotvec(
            np.r_[rng.normal(scale=quad_tilt, size=2), rng.uniform(-3, 3)]
        ).as_matrix()
    s.l[:] += rng.uniform(-stretch, stretch, P.n)
    s.ldot[:] = rng.uniform(-stretch_rate, stretch_rate, P.n)
    s.Omega[:] = rng.normal(scale=quad_rate, size=(P.n, 3))
    s.f[:] = rng.uniform(0.0, rotor_thrust, (P.n, 4))
    return y


def random_disturbance(rng: np.random.Generator, n: int, scale: float = 0.1) -> tuple[np.ndarray, dict]:
    """A constant disturbance in both formats: the plant's (n + 1, 6) array and the reference dict."""
    d = rng.normal(scale=scale, size=(n + 1, 6))
    return d, {"F0": d[0, :3], "M0": d[0, 3:], "Fq": d[1:, :3], "Mq": d[1:, 3:]}


def manifold_errors(y: np.ndarray, n: int) -> dict:
    """Largest deviations from the manifold: | |q| - 1 |, |R^T R - I|, |det R - 1|, |q . omega|."""
    s = StateView(y, n)
    Rs = np.concatenate([s.R0[None], s.R])
    return {
        "q_norm": float(np.abs(np.linalg.norm(s.q, axis=1) - 1).max()),
        "orthogonality": float(np.abs(np.einsum("nji,njk->nik", Rs, Rs) - np.eye(3)).max()),
        "det": float(np.abs(np.linalg.det(Rs) - 1).max()),
        "q_dot_omega": float(np.abs(np.einsum("ij,ij->i", s.q, s.omega)).max()),
    }
