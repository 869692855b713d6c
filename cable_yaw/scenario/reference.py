"""Trajectories as a contract (``docs/MODEL.md`` §11.1-§11.3, (58)): what a desired payload path
provides, a generic preparatory phase, and the reference table the closed loop reads.

A :class:`Trajectory` gives, at simulation times ``tau`` (s, a float array (K,)):

* :meth:`~Trajectory.reference`: x0d, v0d, a0d, jerk, each (K, 3), inertial, e3 down (m, m/s,
  m/s^2, m/s^3);
* :meth:`~Trajectory.heading`: the payload heading psi0d and its rates (K,) (rad, rad/s, rad/s^2),
  by default (58) from the velocity; the attitude reference is R0d = R_z(psi0d), Omega0d =
  (0, 0, psi0d'), Omega0d' = (0, 0, psi0d'') (:meth:`~Trajectory.attitude_reference`);
* :attr:`~Trajectory.tau0`: the simulation time of t = 0 (yaw switch, metrics' origin);
* :meth:`~Trajectory.start_position`: the payload position (3,) at tau = 0, on the ground (z = 0),
  where the run starts at rest (§11.6).

:class:`PreparedPath` adds the generic preparatory phase to a path that starts at rest: a
vertical ascent (septic smoothstep S7, C^3) from the ground to the path's first point, a hover,
then the path. :func:`build_reference_table` samples a trajectory on the cooperative grid into the
:class:`~cable_yaw.reference.ReferenceTable` handed to the controller.
"""

from __future__ import annotations

import math

import numpy as np

from cable_yaw.params import ParameterError, _fail, _positive
from cable_yaw.reference import (
    MAX_REF_ENTRIES,
    REF_A,
    REF_COLS,
    REF_COS,
    REF_PSIDDOT,
    REF_PSIDOT,
    REF_SIN,
    REF_V,
    REF_X,
)
from cable_yaw.reference import ReferenceTable as ReferenceTable
from cable_yaw.scenario.trajectory import _poly48, payload_heading

YAW_MODES = ("fixed", "velocity")  # payload yaw reference of a PreparedPath: constant | heading (58)

Arrays = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


class Trajectory:
    """The contract (see the module docstring). Subclasses set :attr:`tau0` and implement
    :meth:`reference` and :meth:`start_position`; :meth:`heading` defaults to (58)."""

    tau0: float = 0.0

    def start_position(self) -> np.ndarray:
        """Payload position (3,) m at tau = 0, inertial, on the ground (z = 0)."""
        raise NotImplementedError

    def reference(self, tau: np.ndarray) -> Arrays:
        """x0d, v0d, a0d, jerk at the times ``tau`` (K,) s: four (K, 3) arrays, inertial."""
        raise NotImplementedError

    def heading(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(58): psi0d the heading of the desired velocity (0 below 1e-6 m/s), psi0d', psi0d''
        from v, a, jerk; three (K,) arrays (rad, rad/s, rad/s^2)."""
        _, v, a, j = self.reference(tau)
        out = np.empty((3, len(tau)))
        f = payload_heading.py_func  # the kernel's own formula, per sample (it branches on |v|)
        for k in range(len(tau)):
            out[:, k] = f(tuple(v[k]), tuple(a[k]), tuple(j[k]))
        return out[0], out[1], out[2]

    def attitude_reference(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """R0d = R_z(psi0d) (K, 3, 3), Omega0d = (0, 0, psi0d') and Omega0d' = (0, 0, psi0d'')
        (K, 3), payload body, from :meth:`heading`."""
        psi, rate, acc = self.heading(tau)
        W, Wd = np.zeros((len(psi), 3)), np.zeros((len(psi), 3))
        W[:, 2], Wd[:, 2] = rate, acc
        return yaw_matrices(psi), W, Wd

    def fill(self, tau: np.ndarray, out: np.ndarray) -> None:
        """Write the reference rows (K, REF_COLS) at ``tau`` into ``out`` (layout:
        :mod:`cable_yaw.reference`)."""
        x, v, a, _ = self.reference(tau)
        psi, rate, acc = self.heading(tau)
        out[:, REF_X : REF_X + 3] = x
        out[:, REF_V : REF_V + 3] = v
        out[:, REF_A : REF_A + 3] = a
        out[:, REF_COS] = np.cos(psi)
        out[:, REF_SIN] = np.sin(psi)
        out[:, REF_PSIDOT] = rate
        out[:, REF_PSIDDOT] = acc


def yaw_matrices(psi: np.ndarray) -> np.ndarray:
    """R_z(psi) for each angle of ``psi`` (K,) rad: (K, 3, 3), (58)'s R0d = [v_hat, e3 x v_hat, e3]
    (as :func:`~cable_yaw.scenario.trajectory.payload_attitude_reference` writes it)."""
    c, s = np.cos(psi), np.sin(psi)
    R = np.zeros((len(psi), 3, 3))
    R[:, 0, 0], R[:, 0, 1], R[:, 1, 0], R[:, 1, 1], R[:, 2, 2] = c, -s, s, c, 1.0
    return R


class PreparedPath(Trajectory):
    """A path that starts at rest, behind the generic preparatory phase of §11.3's P0/P1:

    ======  ===============================  ======================================
    phase   tau interval                     x0d(tau)
    ======  ===============================  ======================================
    ascent  [0, ascent_time)                 (p_x, p_y, p_z S7(tau / ascent_time))
    hover   [ascent_time, tau_path)          p = the path's first point
    path    [tau_path, ...)                  :meth:`path` at t = tau - tau0
    ======  ===============================  ======================================

    with tau_path = ascent_time + hover_time and tau0 = tau_path - t_first (t_first: the path's
    own start time, so t = tau - tau0 is the path's time axis). S7 and a path with zero velocity,
    acceleration and jerk at its start make the whole reference C^3. The payload yaw is
    ``yaw_mode`` "fixed" (R0d = R_z(yaw), zero rates) or "velocity" ((58); note that (58) holds
    psi = 0 at rest, so the heading steps to the direction of motion when the path starts).
    """

    def __init__(self, ascent_time: float, hover_time: float, t_first: float, yaw_mode: str, yaw: float):
        self.ascent_time, self.hover_time = ascent_time, hover_time
        self.tau_path = ascent_time + hover_time
        self.tau0 = self.tau_path - t_first
        self.yaw_mode, self.yaw = yaw_mode, yaw

    def path(self, t: np.ndarray) -> Arrays:
        """x, v, a, jerk (K, 3) of the path at its own times ``t`` >= t_first."""
        raise NotImplementedError

    def first_point(self) -> np.ndarray:
        """The path's position (3,) at t_first (it is at rest there), inertial, z < 0."""
        x, *_ = self.path(np.array([self.tau_path - self.tau0]))
        return x[0]

    def start_position(self) -> np.ndarray:
        p = self.first_point()
        return np.array([p[0], p[1], 0.0])

    def reference(self, tau: np.ndarray) -> Arrays:
        tau = np.asarray(tau, dtype=float)
        K = tau.shape[0]
        out = [np.zeros((K, 3)) for _ in range(4)]
        p = self.first_point()
        on = tau >= self.tau_path
        if on.any():
            for o, part in zip(out, self.path(tau[on] - self.tau0), strict=True):
                o[on] = part
        rest = ~on
        out[0][rest] = p
        up = tau < self.ascent_time
        ta = self.ascent_time
        s = _poly48.py_func(35.0, -84.0, 70.0, -20.0, 0.0, np.clip(tau[up], 0.0, None) / ta)  # S7
        for d in range(4):
            out[d][up, 2] = p[2] * s[d] / ta**d
        return out[0], out[1], out[2], out[3]

    def heading(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if self.yaw_mode == "velocity":
            return super().heading(tau)
        K = len(tau)
        return np.full(K, self.yaw), np.zeros(K), np.zeros(K)


def prep_times(prefix: str, cfg) -> tuple[float, float]:
    """Validated ascent and hover times (s) of a trajectory config with the generic prep."""
    return (
        _positive(f"{prefix}.ascent_time", cfg.ascent_time, "s"),
        _positive(f"{prefix}.hover_time", cfg.hover_time, "s"),
    )


def yaw_choice(prefix: str, cfg) -> tuple[str, float]:
    """Validated payload yaw mode and fixed yaw (rad) of a trajectory config."""
    if cfg.yaw_mode not in YAW_MODES:
        _fail(f"{prefix}.yaw_mode", cfg.yaw_mode, f"must be one of {', '.join(YAW_MODES)}")
    try:
        yaw = float(cfg.yaw)
    except (TypeError, ValueError):
        yaw = math.nan
    if not math.isfinite(yaw):
        _fail(f"{prefix}.yaw", cfg.yaw, "must be a finite angle (rad)")
    return cfg.yaw_mode, yaw


def reference_rows(n_steps: int, coop_every: int) -> int:
    """Rows of the reference table: one per cooperative update s % coop_every == 0, s < n_steps."""
    return -(-n_steps // coop_every)


def check_table_size(n_steps: int, coop_every: int, t_end: float, coop_hz: float) -> None:
    """Refuse a reference table beyond :data:`MAX_REF_ENTRIES` floats (one line, ParameterError)."""
    K = reference_rows(n_steps, coop_every)
    if K * REF_COLS > MAX_REF_ENTRIES:
        raise ParameterError(
            f"sim.t_end = {t_end!r}, sim.cooperative_hz = {coop_hz!r}: the reference table would hold "
            f"{K} x {REF_COLS} floats (at most {MAX_REF_ENTRIES}); shorten the run or lower the rate"
        )


def build_reference_table(traj: Trajectory, h: float, coop_every: int, n_steps: int) -> ReferenceTable:
    """The reference on the cooperative grid: row k at tau = s h, s = k coop_every (the products
    the loop forms, so the rows are the values at the loop's own times, bit for bit)."""
    s = np.arange(reference_rows(n_steps, coop_every), dtype=np.int64) * coop_every
    tau = s * h
    rows = np.zeros((len(tau), REF_COLS))
    traj.fill(tau, rows)
    bad = ~np.isfinite(rows).all(axis=1)
    if bad.any():
        raise ParameterError(f"traj: the reference is not finite at tau = {tau[bad][0]!r} s")
    return ReferenceTable(float(traj.tau0), rows)
