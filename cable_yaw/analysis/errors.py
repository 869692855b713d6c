"""The error signals of §13 ((64), (65)): what the metrics score and the log stores as /errors/.

Computed from the other datasets of a run (in memory or from its log); the log's writer takes them
from its caller (:mod:`cable_yaw.runs.run`), it does not compute them.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from cable_yaw.io.runlog import RunLogError


def _angle_between_columns(R_des: np.ndarray, R: np.ndarray, col: int) -> np.ndarray:
    """arccos(clip(R_des[..., :, col] . R[..., :, col], -1, 1)), rad; shapes (..., 3, 3) -> (...)."""
    dot = np.einsum("...i,...i->...", R_des[..., :, col], R[..., :, col])
    return np.arccos(np.clip(dot, -1.0, 1.0))


def compute_errors(datasets: Mapping[str, Any]) -> dict[str, np.ndarray]:
    """Build the ``errors/*`` arrays of §13 from the other datasets.

    Uses ``payload/position``, ``payload/position_desired`` (N, 3) m inertial,
    ``payload/attitude``, ``payload/attitude_desired`` (N, 3, 3), ``quadrotors/attitude``,
    ``quadrotors/attitude_desired`` (N, n, 3, 3) and ``cables/direction`` (N, n, 3) inertial.
    Returns float64 arrays keyed by schema path: ``errors/payload_position`` (N, 3) m
    (x0 − x0d); ``errors/payload_tilt``, ``errors/payload_heading`` (N,) rad;
    ``errors/quadrotor_tilt``, ``errors/quadrotor_heading``, ``errors/cable_swing`` (N, n) rad.
    Tilt = arccos(clip(b3d·b3)), heading = arccos(clip(b1c·b1)) with b3d, b1c the 3rd and 1st
    columns of the desired attitude and b3, b1 those of the attitude (64); cable swing
    α_i = arccos(clip(q_i·e3)) with e3 = [0, 0, 1] pointing down (65).
    """

    def get(name: str) -> np.ndarray:
        for key in (name, "/" + name):
            if key in datasets:
                return np.asarray(datasets[key], dtype=np.float64)
        raise RunLogError(f"compute_errors: dataset '{name}' is missing")

    R0, R0d = get("payload/attitude"), get("payload/attitude_desired")
    R, Rd = get("quadrotors/attitude"), get("quadrotors/attitude_desired")
    q = get("cables/direction")
    return {
        "errors/payload_position": get("payload/position") - get("payload/position_desired"),
        "errors/payload_tilt": _angle_between_columns(R0d, R0, 2),
        "errors/payload_heading": _angle_between_columns(R0d, R0, 0),
        "errors/quadrotor_tilt": _angle_between_columns(Rd, R, 2),
        "errors/quadrotor_heading": _angle_between_columns(Rd, R, 0),
        "errors/cable_swing": np.arccos(np.clip(q[..., 2], -1.0, 1.0)),
    }
