"""The paper's figure-eight (56)/(57) with its own preparatory phase (§11.3) as a
:class:`~cable_yaw.scenario.reference.Trajectory`.

The formulas are the compiled kernels of :mod:`cable_yaw.scenario.trajectory`; the reference
table is filled by them at the loop's own times, so a run's log is bit-identical to the one of the
loop that evaluated them inline.
"""

from __future__ import annotations

import numpy as np

from cable_yaw._jit import jit
from cable_yaw.config import TrajectoryConfig
from cable_yaw.reference import REF_A, REF_COLS, REF_COS, REF_PSIDDOT, REF_PSIDOT, REF_SIN, REF_V, REF_X
from cable_yaw.scenario.reference import Arrays, Trajectory
from cable_yaw.scenario.trajectory import (
    TrajParams,
    make_traj_params,
    payload_attitude_reference,
    payload_reference,
    sample_payload_reference,
)

# the registry entry (cable_yaw.registry.declared_trajectories reads it): traj.kind and schema
# (the figure-eight's schema is the run's default, so it lives in cable_yaw.config)
TRAJECTORY = {
    "kind": "figure_eight",
    "schema": "TrajectoryConfig",
    "doc": "the paper's figure-eight (56)/(57)",
}


@jit
def fill_reference_rows(taus, TP, out):
    """Rows (K, REF_COLS) of the reference table at ``taus`` (K,) s: payload_reference and
    payload_attitude_reference (58) (R0d = R_z(psi): cos psi = R0d[0, 0], sin psi = R0d[1, 0]),
    laid out as :mod:`cable_yaw.reference` says."""
    for k in range(taus.shape[0]):
        x, v, a, _ = payload_reference(taus[k], TP)
        R, W, Wd = payload_attitude_reference(taus[k], TP)
        for c in range(3):
            out[k, REF_X + c] = x[c]
            out[k, REF_V + c] = v[c]
            out[k, REF_A + c] = a[c]
        out[k, REF_COS] = R[0]
        out[k, REF_SIN] = R[3]
        out[k, REF_PSIDOT] = W[2]
        out[k, REF_PSIDDOT] = Wd[2]


class FigureEight(Trajectory):
    """(56)/(57) behind the §11.3 preparation; ``TP`` its :class:`TrajParams`, tau0 the start of
    lap 2, the start position (x_s, B, 0) below the start of the straight line."""

    def __init__(self, TP: TrajParams):
        self.TP = TP
        self.tau0 = TP.tau0

    @classmethod
    def from_config(cls, cfg: TrajectoryConfig) -> FigureEight:
        return cls(make_traj_params(cfg))

    def start_position(self) -> np.ndarray:
        return np.array([self.TP.x_s, self.TP.B, 0.0])

    def reference(self, tau: np.ndarray) -> Arrays:
        return sample_payload_reference(np.ascontiguousarray(tau, dtype=float), self.TP)

    def heading(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        rows = np.zeros((len(tau), REF_COLS))
        self.fill(np.asarray(tau, dtype=float), rows)
        return np.arctan2(rows[:, REF_SIN], rows[:, REF_COS]), rows[:, REF_PSIDOT], rows[:, REF_PSIDDOT]

    def fill(self, tau: np.ndarray, out: np.ndarray) -> None:
        fill_reference_rows(np.ascontiguousarray(tau, dtype=float), self.TP, out)
