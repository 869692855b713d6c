"""The optional log datasets of the aerodynamic effects (``docs/RUNLOG.md``, "Optional datasets").

They are computed after the loop from the logged states: a log sample holds the whole plant state
at t_k (payload, cables, quadrotor attitudes and rates, rotor thrusts), so the aerodynamic terms
evaluated here on it, with the wind held over step k, are the ones the plant applied in the first
RK stage of that step, bit for bit; the loop itself logs nothing more.
"""

from __future__ import annotations

import numpy as np

from cable_yaw._jit import jit
from cable_yaw.params import PlantParams
from cable_yaw.plant.aero import (
    TERM_DOWNWASH_FORCE,
    TERM_DOWNWASH_MOMENT,
    TERM_PAYLOAD_DRAG,
    TERM_QUAD0,
    aero_terms,
    hold_wind,
)
from cable_yaw.plant.state import StateView, state_size

#: optional dataset -> (effect that writes it); shapes and units in cable_yaw.io.runlog.OPTIONAL_SCHEMA
WIND_PATHS = ("wind/velocity", "wind/payload_drag", "wind/quadrotor_drag")
DOWNWASH_PATHS = ("downwash/payload_force", "downwash/payload_moment")


def logged_states(datasets: dict[str, np.ndarray], n: int) -> np.ndarray:
    """The plant states (N, 18 + 24n) of the log samples, from the state datasets."""
    N = datasets["tau"].shape[0]
    Y = np.zeros((N, state_size(n)))
    s = StateView(Y, n)
    s.x0[:] = datasets["payload/position"]
    s.v0[:] = datasets["payload/velocity"]
    s.R0[:] = datasets["payload/attitude"]
    s.Omega0[:] = datasets["payload/angular_velocity"]
    s.q[:] = datasets["cables/direction"]
    s.omega[:] = datasets["cables/angular_velocity"]
    s.l[:] = datasets["cables/length"]
    s.ldot[:] = datasets["cables/length_rate"]
    s.R[:] = datasets["quadrotors/attitude"]
    s.Omega[:] = datasets["quadrotors/angular_velocity"]
    s.f[:] = datasets["quadrotors/rotor_thrust"]
    return Y


@jit
def _terms_of_samples(Y, P, log_every, wind, terms, winds):
    """terms[k] (n + 3, 3) and winds[k] (3,) at sample k (plant step k log_every)."""
    for k in range(Y.shape[0]):
        hold_wind(P.aero, k * log_every, wind)
        aero_terms(Y[k], P, wind, terms[k])
        for j in range(3):
            winds[k, j] = wind[j]


def aero_datasets(datasets: dict[str, np.ndarray], P: PlantParams, log_every: int) -> dict[str, np.ndarray]:
    """The optional datasets of the effects that are on (none when both are off)."""
    A = P.aero
    if A is None:
        return {}
    Y = logged_states(datasets, P.n)
    N = Y.shape[0]
    terms, winds = np.zeros((N, P.n + 3, 3)), np.zeros((N, 3))
    _terms_of_samples(Y, P, int(log_every), np.zeros(3), terms, winds)
    out: dict[str, np.ndarray] = {}
    if A.wind:
        out["wind/velocity"] = winds
        out["wind/payload_drag"] = terms[:, TERM_PAYLOAD_DRAG].copy()
        out["wind/quadrotor_drag"] = terms[:, TERM_QUAD0:].copy()
    if A.downwash:
        out["downwash/payload_force"] = terms[:, TERM_DOWNWASH_FORCE].copy()
        out["downwash/payload_moment"] = terms[:, TERM_DOWNWASH_MOMENT].copy()
    return out
