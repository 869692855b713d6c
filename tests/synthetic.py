"""Synthetic run logs: every schema dataset shape-correct, root attributes valid (for tests of
the log, the metrics and the tables)."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from cable_yaw.analysis.errors import compute_errors
from cable_yaw.io.schema import ERROR_PATHS, SCHEMA

DT = 0.01


def make_time(N: int, t_first: float = -0.1) -> tuple[np.ndarray, np.ndarray]:
    """t and tau for N samples at 100 Hz (t = 0 at tau = 42 s)."""
    t = t_first + DT * np.arange(N)
    return t, t + 42.0


def make_datasets(N: int = 50, n: int = 4, seed: int = 1, errors: bool = True) -> dict[str, np.ndarray]:
    """Every SCHEMA dataset filled with shape-correct values: rotations for (3, 3) entries, unit
    vectors for dimensionless vectors, random normals elsewhere; errors from compute_errors."""
    rng = np.random.default_rng(seed)
    out: dict[str, np.ndarray] = {}
    for spec in SCHEMA:
        if spec.path in ERROR_PATHS or spec.path in ("time", "tau"):
            continue
        shape = spec.expected_shape(N, n)
        if shape[-2:] == (3, 3):
            count = int(np.prod(shape[:-2]))
            out[spec.path] = Rotation.random(count, random_state=rng).as_matrix().reshape(shape)
        elif spec.units == "1":
            v = rng.standard_normal(shape)
            out[spec.path] = v / np.linalg.norm(v, axis=-1, keepdims=True)
        else:
            out[spec.path] = rng.standard_normal(shape)
    out["time"], out["tau"] = make_time(N)
    if errors:
        out.update(compute_errors(out))
    return out


def make_attrs(n: int = 4, **changes) -> dict:
    """A valid set of root attributes (created fixed, so writes are reproducible)."""
    rho = np.array([[0.1, -0.9, -0.1], [-0.1, -0.3, -0.1], [-0.1, 0.3, -0.1], [0.1, 0.9, -0.1]])
    rho = np.resize(rho, (n, 3))
    config = {
        "plant": {"rotor_thrust_max": 4.0, "attachment_points": rho.tolist(), "payload_mass": 1.87},
        "controller": {"name": "dygc", "tau_f": 0.1},
        "sim": {"t_end": 150.0, "log_hz": 100.0},
        "eval": {"window": [0.0, 150.0]},
        "heading": {"viewpoints": [[-6.0, 0.0], [0.0, 2.0], [0.0, -2.0], [6.0, 0.0]]},
    }
    inertias = np.concatenate(
        [np.diag([0.5111, 0.0125, 0.5111])[None], np.tile(np.diag([0.0025, 0.00251, 0.00432]), (n, 1, 1))]
    )
    attrs = {
        "cable_yaw_version": "0.1.0",
        "git_commit": "0123456789abcdef0123456789abcdef01234567",
        "created": "2026-03-01T12:00:00Z",
        "config": config,
        "overrides": ["controller=dygc", "traj=slow", "sim.t_end=0.4"],
        "controller": "dygc",
        "traj": "slow",
        "status": "completed",
        "status_reason": "t_end reached",
        "status_time": 0.39,
        "n_quadrotors": n,
        "attachment_points": rho,
        "masses": np.array([1.87] + [0.6] * n),
        "inertias": inertias,
    }
    attrs.update(changes)
    return attrs
