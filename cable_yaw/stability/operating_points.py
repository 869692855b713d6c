"""Operating points of the closed loop and the linearisation there (``docs/STABILITY.md`` §3).

* ``hover``: the reference held at a point (:class:`~cable_yaw.scenario.steady.SteadyMotion`),
  disturbances off, the loop settled from the static hover state (§11.6) for ``settle_s``; the
  residual max |xi(F(x*)) - 0| says how stationary it is.
* ``accel``: the reference at a constant acceleration a along +x with heading 0, from rest
  (default a = v_e / T_a, the mean acceleration of the figure-eight's straight line (§11.3), which
  the literal preparation holds throughout). The error dynamics are invariant under translations
  and Galilean boosts (no term of the plant or the controller reads the absolute position or
  velocity), so once settled the one-period Jacobian is constant; its drift over 1 s is reported,
  and the residual is taken against x* moved by the reference's own displacement.
* ``lap``: the run's own trajectory (a figure-eight), disturbances off, simulated to the start of
  lap 3 (tau0 + T: one full lap after the yaw switch); the map is one lap (the monodromy matrix,
  eigenvalues = Floquet multipliers) and ``saturated_fraction`` the share of rotor commands at 0 or
  f_max over the lap (where it is not 0 the loop is not smooth there and the linearisation only
  approximates).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cable_yaw.config import DisturbanceConfig, RunConfig, plain
from cable_yaw.control.params import ATT_FF_FD, CABLE_FF_FD
from cable_yaw.params import ParameterError
from cable_yaw.plant.state import SLOT_R0, SLOT_V0, SLOT_X0, StateView, hover_state
from cable_yaw.scenario.disturbance import make_disturbance_params
from cable_yaw.scenario.figure_eight import FigureEight
from cable_yaw.scenario.reference import build_reference_table
from cable_yaw.scenario.steady import SteadyMotion
from cable_yaw.sim.closed_loop import DIVERGED, RunData, RunModel, make_log_buffers, run_chunk
from cable_yaw.sim.runner import Prepared, prepare, run_data, run_model
from cable_yaw.stability.linearise import (
    EPS,
    EPS_CHECK,
    MapDiverged,
    Spectrum,
    fd_agreement,
    fd_jacobian,
    loop_map,
    spectrum,
)
from cable_yaw.stability.modes import describe_modes
from cable_yaw.stability.state_vector import Layout, copy_data, estimator_redundancy, loop_layout

OPERATING_POINTS = ("hover", "accel", "lap")
HOVER_POINT = (0.0, 0.0, -1.0)  # m, inertial (e3 down); the error dynamics do not depend on it
SETTLE_S = {"hover": 5.0, "accel": 6.0}  # s of settling before the map; Newton steps finish it
RAMP_S = 2.0  # s: the acceleration rises over this as S7 while settling; a step would shake the loop
NEWTON_STEPS = 6  # at most, on the fixed-point residual (see refine)
NEWTON_TOL = 1e-10  # residual (local coordinates) below which the point counts as settled
NEWTON_HALVINGS = 8


@dataclass
class OperatingPoint:
    """A base point x* of the loop: the model ``M`` (reference table, disturbances off), the
    state ``base`` before the cooperative update at plant step ``s0``, the map's length in
    cooperative periods, and what was measured there (``info``)."""

    name: str
    M: RunModel
    base: RunData
    s0: int
    periods: int
    info: dict[str, Any] = field(default_factory=dict)
    traj: Any = None  # the reference (a scenario Trajectory) the table was built from

    @property
    def dt(self) -> float:
        return self.periods * self.M.C.dt_coop

    def model_for(self, steps: int) -> RunModel:
        """The model with a reference table that lasts ``steps`` plant steps beyond s0 (for a
        nonlinear run from the operating point)."""
        C = self.M.C
        return self.M._replace(
            ref=build_reference_table(self.traj, self.M.S.h, C.coop_every, self.s0 + steps + C.coop_every)
        )


@dataclass
class Linearisation:
    """The result of :func:`linearise` (what ``stability.json`` holds, plus the arrays)."""

    at: str
    J: np.ndarray
    spectrum: Spectrum
    layout: Layout
    point: OperatingPoint
    fd_agreement: float | None
    config: dict
    modes: list[dict]

    @property
    def spectral_radius(self) -> float:
        return self.spectrum.spectral_radius

    def to_dict(self) -> dict[str, Any]:
        """The JSON contract of issue 11."""
        lam = self.spectrum.eigenvalues
        growth = [None if not math.isfinite(g) else float(g) for g in self.spectrum.growth]
        return {
            "spectral_radius": self.spectral_radius,
            "stable": bool(self.spectral_radius < 1.0),
            "eigenvalues": [[float(v.real), float(v.imag)] for v in lam],
            "growth_rate_per_s": growth,
            "frequency_hz": [float(f) for f in self.spectrum.frequency],
            "modes": self.modes,
            "operating_point": {"name": self.at, "map_duration_s": self.point.dt, **self.point.info},
            "saturated_fraction": self.point.info.get("saturated_fraction", 0.0),
            "fd_step": EPS,
            "fd_agreement": self.fd_agreement,
            "coordinates": self.layout.names,
            "config": self.config,
        }


def _no_disturbance():
    return make_disturbance_params(DisturbanceConfig(enabled=False))


def _model(pp: Prepared, traj, n_steps: int, log_every: int | None = None) -> RunModel:
    ref = build_reference_table(traj, pp.S.h, pp.C.coop_every, n_steps)
    return run_model(pp, ref, _no_disturbance(), log_every)


def _fresh(pp: Prepared, x0) -> RunData:
    """The static hover state at ``x0`` (§11.6) and a zero controller state, logging nothing."""
    return run_data(pp, hover_state(pp.P, x0=np.asarray(x0, float)), 0)


def _advance(M: RunModel, D: RunData, s0: int, s1: int, what: str) -> None:
    _, _, status, reason = run_chunk(s0, s1, 0, M, D)
    if status == DIVERGED:
        raise ParameterError(
            f"stability: the loop diverged while settling the {what} operating point (reason {reason}, "
            f"tau = {s1 * M.S.h:g} s): it has no equilibrium to linearise about there"
        )


def saturated_fraction(M: RunModel, base: RunData, s0: int, steps: int) -> float:
    """Share of the rotor commands at 0 or f_max over ``steps`` plant steps from ``base`` (a copy
    runs with a log at every attitude update)."""
    C = M.C
    K = -(-steps // C.att_every)
    D = copy_data(base)
    D = D._replace(LB=make_log_buffers(K, M.P.n))
    run_chunk(s0, s0 + steps, 0, M._replace(log_every=C.att_every), D)
    cmd = D.LB.rotor_cmd
    tol = 1e-9 * M.P.f_max
    return float(np.mean((cmd <= tol) | (cmd >= M.P.f_max - tol)))


def default_acceleration(pp: Prepared) -> float:
    """v_e / T_a (m/s^2): the figure-eight's straight-line acceleration (§11.3)."""
    if not isinstance(pp.TP, FigureEight):
        raise ParameterError(
            f"stability: --accel is needed: traj = {pp.cfg.traj.name!r} has no straight-line phase"
        )
    return pp.TP.TP.v_e / pp.TP.TP.T_a


def operating_point(pp: Prepared, at: str, periods: int = 1, settle_s: float | None = None,
                    accel: float | None = None, direction=(1.0, 0.0, 0.0)) -> OperatingPoint:  # fmt: skip
    """Settle the loop at the operating point ``at`` (module docstring)."""
    if at not in OPERATING_POINTS:
        raise ParameterError(f"stability: --at = {at!r}: must be one of {', '.join(OPERATING_POINTS)}")
    if periods < 1:
        raise ParameterError(f"stability: --periods = {periods!r}: must be an integer >= 1")
    h, ce = pp.S.h, pp.C.coop_every
    if at == "lap":
        if not isinstance(pp.TP, FigureEight):
            raise ParameterError(
                f"stability: --at lap needs a figure-eight trajectory (traj = {pp.cfg.traj.name!r})"
            )
        T = pp.TP.TP.T
        s0 = ce * int(round((pp.TP.tau0 + T) / (h * ce)))
        periods = int(round(T / pp.C.dt_coop))
        M = _model(pp, pp.TP, s0 + periods * ce + ce)
        base = _fresh(pp, pp.TP.start_position())
        _advance(M, base, 0, s0, "lap")
        info = {"tau_s": s0 * h, "lap_period_s": T}
    else:
        a = 0.0 if at == "hover" else (default_acceleration(pp) if accel is None else float(accel))
        if not (math.isfinite(a) and a >= 0.0):
            raise ParameterError(
                f"stability: --accel = {accel!r}: must be a finite acceleration >= 0 (m/s^2)"
            )
        settle = SETTLE_S[at] if settle_s is None else float(settle_s)
        if not (math.isfinite(settle) and settle >= 0.0):
            raise ParameterError(f"stability: --settle = {settle_s!r}: must be a finite time >= 0 (s)")
        e = np.asarray(direction, dtype=float)
        if e.shape != (3,) or not np.all(np.isfinite(e)) or np.linalg.norm(e) < 1e-9:
            raise ParameterError(
                f"stability: --direction = {direction!r}: must be a finite nonzero vector x,y,z"
            )
        traj = SteadyMotion(HOVER_POINT, acceleration=a, direction=e, ramp_time=min(RAMP_S, settle))
        s0 = ce * max(1, int(round(settle / (h * ce))))
        extra = ce * int(round(1.0 / (h * ce)))  # room for the drift check 1 s later
        M = _model(pp, traj, s0 + extra + periods * ce + ce)
        base = _fresh(pp, HOVER_POINT)
        # settled with the finite-difference feed-forwards on: at a steady point they vanish, so
        # the equilibrium is the same, and without them the loop may not settle (refine ends it)
        _advance(M._replace(C=M.C._replace(cable_ff=CABLE_FF_FD, att_ff=ATT_FF_FD)), base, 0, s0, at)
        info = {
            "tau_s": s0 * h,
            "acceleration_m_s2": a,
            "direction": [float(v) for v in traj.direction],
            "heading_rad": 0.0,
        }
    info["payload_tilt_deg"] = float(np.degrees(np.arccos(np.clip(base.y[SLOT_R0 + 8], -1.0, 1.0))))
    q = StateView(base.y, pp.P.n).q
    info["cable_tilt_deg"] = float(np.degrees(np.arccos(np.clip(q[:, 2], -1.0, 1.0))).max())
    op = OperatingPoint(at, M, base, s0, periods, info, pp.TP if at == "lap" else traj)
    op.info["saturated_fraction"] = saturated_fraction(M, base, s0, periods * ce)
    return op


def _complement(N: np.ndarray) -> np.ndarray:
    """An orthonormal basis (dim, dim - r) of the complement of the orthonormal N (dim, r)."""
    U, _, _ = np.linalg.svd(N, full_matrices=True)
    return U[:, N.shape[1] :]


def _target(op: OperatingPoint) -> RunData:
    """Where a fixed point of the error dynamics maps to: x* itself (hover, lap) or x* moved by
    the reference's displacement and velocity change over the map (accel)."""
    ref = op.base
    if op.name == "accel":
        rows = op.M.ref.rows
        k0, k1 = op.s0 // op.M.C.coop_every, op.s0 // op.M.C.coop_every + op.periods
        ref = copy_data(op.base)
        ref.y[SLOT_X0 : SLOT_X0 + 3] += rows[k1, 0:3] - rows[k0, 0:3]
        ref.y[SLOT_V0 : SLOT_V0 + 3] += rows[k1, 3:6] - rows[k0, 3:6]
        ref.CS.accel_fd[0] += rows[k1, 3:6] - rows[k0, 3:6]
    return ref


def residual(op: OperatingPoint, layout: Layout, image: RunData) -> float:
    """max |xi(F(x*))| relative to :func:`_target` (0 at an exact fixed point)."""
    return float(np.abs(layout.coordinates(image, _target(op))).max())


def refine(op: OperatingPoint, layout: Layout) -> np.ndarray:
    """Newton's method on the fixed point of the error dynamics, r(x) = xi(F(x)) relative to
    :func:`_target` (x), r(x + d) ~ r(x) + (J - I) d, solved in the complement Q of the
    estimators' neutral directions N (J - I is singular on N: d = -Q (Q^T (J - I) Q)^-1 Q^T r).
    Settling alone cannot reach an unstable equilibrium; this does. Updates ``op.base``;
    returns the Jacobian at the final point."""
    F = loop_map(op.M, op.s0, op.periods)
    res = float(np.abs(layout.coordinates(F(op.base), _target(op))).max())
    for _ in range(NEWTON_STEPS + 1):
        J = fd_jacobian(F, op.base, layout, EPS)
        if res < NEWTON_TOL:
            break
        N = estimator_redundancy(layout, op.base, np.asarray(op.M.P.rho), op.M.C.parallel_projected)
        Q = _complement(N)
        r = layout.coordinates(F(op.base), _target(op))
        d = -Q @ np.linalg.lstsq(Q.T @ (J - np.eye(layout.dim)) @ Q, Q.T @ r, rcond=1e-12)[0]
        for _ in range(NEWTON_HALVINGS):  # backtracking: a full step may leave the smooth region
            trial = dataclasses.replace(op, base=layout.perturbed(op.base, d))
            try:
                new = float(np.abs(layout.coordinates(F(trial.base), _target(trial))).max())
            except MapDiverged:
                new = math.inf
            if new < res:
                op.base, res = trial.base, new
                break
            d = 0.5 * d
        else:
            break  # no decrease: the residual is reported as it is
    op.info["newton_residual"] = res
    return J


def linearise_prepared(pp: Prepared, at: str = "hover", periods: int = 1, settle_s: float | None = None,
                       accel: float | None = None, direction=(1.0, 0.0, 0.0),
                       check: bool | None = None) -> Linearisation:  # fmt: skip
    """:func:`linearise` of a prepared run."""
    try:
        return _linearise(pp, at, periods, settle_s, accel, direction, check)
    except MapDiverged as exc:  # a perturbed run left the divergence limits: no linearisation
        raise ParameterError(f"stability: {exc}; the operating point is too close to a limit") from None


def _linearise(pp, at, periods, settle_s, accel, direction, check) -> Linearisation:
    if pp.E.measure or pp.E.DL.cmd_on or pp.thrust_noise[0] > 0:  # no smooth map to linearise
        raise ParameterError(
            "stability: delays, sensing errors and thrust noise are not linearised"
            " (delay=none, sensing=none, actuators.thrust_noise_std=0)"
        )
    op = operating_point(pp, at, periods, settle_s, accel, direction)
    layout = loop_layout(pp.P.n, pp.C, pp.HP)
    F = loop_map(op.M, op.s0, op.periods)
    J = refine(op, layout) if at != "lap" else fd_jacobian(F, op.base, layout, EPS)
    check = at != "lap" if check is None else check
    agree = fd_agreement(J, fd_jacobian(F, op.base, layout, EPS_CHECK)) if check else None
    op.info["residual"] = residual(op, layout, F(op.base))
    if at == "accel" and check:
        later = copy_data(op.base)
        s1 = op.s0 + op.M.C.coop_every * int(round(1.0 / op.M.C.dt_coop))
        _advance(op.M, later, op.s0, s1, at)
        op.info["jacobian_drift_1s"] = fd_agreement(
            J, fd_jacobian(loop_map(op.M, s1, op.periods), later, layout)
        )
    N = estimator_redundancy(layout, op.base, np.asarray(pp.P.rho), pp.C.parallel_projected)
    op.info["neutral_directions"] = N.shape[1]
    op.info["neutral_check"] = float(np.abs(J @ N - N).max()) if N.shape[1] else 0.0
    spec = spectrum(J, op.dt, N)
    cfg = plain(dataclasses.asdict(pp.cfg))
    return Linearisation(at, J, spec, layout, op, agree, cfg, describe_modes(spec, layout))


def linearise(cfg: RunConfig, at: str = "hover", **kwargs: Any) -> Linearisation:
    """Linearise the closed loop of ``cfg`` at ``at`` = "hover" | "accel" | "lap" (module
    docstring); keywords: ``periods`` (the map's length in cooperative periods, hover/accel),
    ``settle_s``, ``accel`` (m/s^2), ``direction`` (of the acceleration, inertial), ``check``
    (the second FD step size). Raises ParameterError."""
    return linearise_prepared(prepare(cfg), at, **kwargs)
