"""A small public API around the compiled plant: build, initialise, step, simulate, read.

>>> from cable_yaw import Plant
>>> plant = Plant()                       # Table 3 parameters, Model A, RKMK4 at 500 Hz
>>> y = plant.hover_state(x0=(0, 4, -1))  # static equilibrium, (18 + 24 n,)
>>> res = plant.simulate(y, plant.hover_rotor_thrusts(), t_end=1.0)
>>> res.view(-1).quad_positions(plant.params)   # (n, 3), inertial, m

Units SI; e3 points down; frames as in :mod:`cable_yaw.plant.state`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cable_yaw.config import IntegratorConfig, PlantConfig
from cable_yaw.params import PlantParams, StepParams, make_plant_params, make_step_params
from cable_yaw.plant import state as st
from cable_yaw.plant.dynamics import rhs
from cable_yaw.sim.integrator import make_workspace, run_held_inputs, step


@dataclass
class OpenLoopResult:
    """Logged samples of an open-loop run: ``t`` (L,) s, ``y`` (L, N) states at t, ``tension``
    (L, n) N applied at t, ``min_tension`` N over every step, ``finite`` False if it blew up."""

    t: np.ndarray
    y: np.ndarray
    tension: np.ndarray
    min_tension: float
    finite: bool
    n: int

    def view(self, k: int) -> st.StateView:
        """Named views of logged sample k."""
        return st.StateView(self.y[k], self.n)


class Plant:
    """The plant with its integrator. Parameters are validated on construction."""

    def __init__(
        self,
        plant: PlantConfig | PlantParams | None = None,
        integrator: IntegratorConfig | StepParams | None = None,
    ):
        self.params = plant if isinstance(plant, PlantParams) else make_plant_params(plant)
        self.step_params = integrator if isinstance(integrator, StepParams) else make_step_params(integrator)
        self.n = self.params.n
        self._ws = make_workspace(self.n)

    # ---- states -------------------------------------------------------------------------
    def hover_state(self, x0=(0.0, 0.0, 0.0), R0=None) -> np.ndarray:
        return st.hover_state(self.params, x0, R0)

    def hover_rotor_thrusts(self) -> np.ndarray:
        return st.hover_rotor_thrusts(self.params)

    def view(self, y: np.ndarray) -> st.StateView:
        return st.StateView(y, self.n)

    def _inputs(self, fcmd, dist) -> tuple[np.ndarray, np.ndarray]:
        fcmd = np.ascontiguousarray(np.broadcast_to(np.asarray(fcmd, dtype=float), (self.n, 4)))
        dist = st.zero_disturbance(self.n) if dist is None else np.asarray(dist, dtype=float)
        if dist.shape != (self.n + 1, 6):
            raise ValueError(f"dist has shape {dist.shape}, expected ({self.n + 1}, 6)")
        return fcmd, np.ascontiguousarray(dist)

    # ---- evaluation ---------------------------------------------------------------------
    def derivatives(self, y: np.ndarray, fcmd, dist=None) -> tuple[np.ndarray, np.ndarray]:
        """The vector field at y: (dy (N,) with group slots zero, tensions (n,))."""
        fcmd, dist = self._inputs(fcmd, dist)
        dy, T = np.zeros_like(y), np.zeros(self.n)
        rhs(y, self.params, fcmd, dist, dy, T)
        return dy, T

    def step(self, y: np.ndarray, fcmd, dist=None, n_steps: int = 1) -> np.ndarray:
        """Advance y in place by n_steps plant steps with held inputs; returns y."""
        fcmd, dist = self._inputs(fcmd, dist)
        for _ in range(n_steps):
            step(y, self.step_params, self.params, fcmd, dist, self._ws)
        return y

    def simulate(
        self,
        y0: np.ndarray,
        fcmd,
        dist=None,
        t_end: float = 1.0,
        log_every: int = 1,
        hold_steps: int = 1,
    ) -> OpenLoopResult:
        """Simulate from y0 (not modified) for t_end seconds inside the compiled loop.

        ``fcmd`` is (n, 4) held throughout, or a sequence (K, n, 4) of samples each held for
        ``hold_steps`` plant steps (zero-order hold); ``dist`` likewise (n + 1, 6) or
        (K, n + 1, 6). The result logs every ``log_every``-th step and the final state.
        """
        n, h = self.n, self.step_params.h
        n_steps = int(round(t_end / h))
        fseq = np.asarray(fcmd, dtype=float)
        fseq = np.ascontiguousarray(fseq[None] if fseq.ndim == 2 else fseq)
        dseq = st.zero_disturbance(n)[None] if dist is None else np.asarray(dist, dtype=float)
        dseq = np.ascontiguousarray(dseq[None] if dseq.ndim == 2 else dseq)
        if fseq.shape[1:] != (n, 4) or dseq.shape[1:] != (n + 1, 6):
            raise ValueError(f"fcmd {fseq.shape} / dist {dseq.shape} do not fit n = {n}")
        y = np.array(y0, dtype=float)
        L = n_steps // log_every + 1
        log_y, log_T = np.zeros((L + 1, y.size)), np.zeros((L + 1, n))
        done, t_min, finite = run_held_inputs(
            y,
            self.step_params,
            self.params,
            fseq,
            dseq,
            hold_steps,
            n_steps,
            log_every,
            self._ws,
            log_y,
            log_T,
        )
        n_logged = -(-done // log_every)  # samples at steps 0, log_every, ... below `done`
        # the final state closes the log (on the regular grid when log_every divides `done`)
        k_in = min(done // hold_steps, len(fseq) - 1)
        log_y[n_logged] = y
        _, log_T[n_logged] = self.derivatives(y, fseq[k_in], dseq[min(k_in, len(dseq) - 1)])
        t = np.append(np.arange(n_logged) * log_every * h, done * h)
        L = n_logged + 1
        return OpenLoopResult(t, log_y[:L], log_T[:L], float(t_min), bool(finite), n)
