"""The compiled closed loop: cooperative layer, attitude layer, plant step, logging, divergence.

Per plant step k (tau_k = k h):
1. the disturbances (59) at tau_k, held over the step;
2. every ``coop_every`` steps the cooperative layer (§5-§7) from the state at tau_k and row
   k / coop_every of the reference table (:mod:`cable_yaw.reference`, filled by the trajectory
   before the loop);
3. every ``att_every`` steps the attitude layer and the allocation (§8-§9) -> rotor commands;
   with delays or sensing errors on (§19, :mod:`cable_yaw.sim.effects`), both layers read the
   measured state built at that step, and the attitude layer the commands as received;
4. every ``log_every`` steps a log sample: the state at tau_k, the references and commands in
   force, the disturbances applied, and (after the step's first stage) the tensions at tau_k;
5. one RKMK4 step of the plant with the rotor commands and disturbances held;
6. the divergence checks on the new state.
The loop runs in chunks so that the caller can show progress and catch Ctrl-C between them. It
takes two bundles: :class:`RunModel` (constant parameters) and :class:`RunData` (mutable state).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from cable_yaw._jit import jit
from cable_yaw.control.attitude import attitude_update
from cable_yaw.control.cooperative import cooperative_update
from cable_yaw.geometry import add, cross, matvec, row3, scale, sub
from cable_yaw.io.schema import SCHEMA_BY_PATH
from cable_yaw.plant.actuator_errors import remove_thrust_noise, true_rotor_inputs
from cable_yaw.plant.actuators import rotor_wrench
from cable_yaw.plant.aero import hold_wind
from cable_yaw.plant.state import (
    QUAD_R,
    QUAD_W,
    R33,
    SLOT_R0,
    cable_length,
    cable_state,
    payload_state,
    quad_base,
    rotor_base,
)
from cable_yaw.scenario.disturbance import disturbance
from cable_yaw.sim.delay import received_commands, store_commands, store_state
from cable_yaw.sim.effects import log_effects, measure
from cable_yaw.sim.integrator import step

RUNNING, DIVERGED = 0, 1
REASONS = (
    "",
    "non-finite state",
    "quadrotor tilt beyond the limit",
    "payload tilt beyond the limit",
    "cable length outside the allowed range",
    "payload position error beyond the limit",
)


class DivergenceLimits(NamedTuple):
    cos_max_tilt: float  # cos of the largest allowed tilt from level
    l_min: float  # m
    l_max: float  # m
    max_payload_error: float  # m


# The log layout, defined once: each LogBuffers field and the dataset of the log schema it fills
# (cable_yaw.io.schema.SCHEMA gives that dataset's shape pattern, units and frame). The buffer
# tuple, the buffers' shapes and the runner's field map all derive from this table; _log_sample
# (compiled, by field name) fills them. The /errors/ datasets are computed after the run.
LOG_LAYOUT: tuple[tuple[str, str], ...] = (
    ("tau", "tau"),
    ("x0", "payload/position"),
    ("v0", "payload/velocity"),
    ("W0", "payload/angular_velocity"),
    ("R0", "payload/attitude"),
    ("x0d", "payload/position_desired"),
    ("v0d", "payload/velocity_desired"),
    ("R0d", "payload/attitude_desired"),
    ("Fd", "payload/force_desired"),
    ("Md", "payload/moment_desired"),
    ("q", "cables/direction"),
    ("w", "cables/angular_velocity"),
    ("qd", "cables/direction_desired"),
    ("l", "cables/length"),
    ("ld", "cables/length_rate"),
    ("T", "cables/tension"),  # applied at tau: filled in after the step's first stage
    ("xq", "quadrotors/position"),
    ("vq", "quadrotors/velocity"),
    ("Rq", "quadrotors/attitude"),
    ("Rd", "quadrotors/attitude_desired"),
    ("Wq", "quadrotors/angular_velocity"),
    ("u", "quadrotors/force_command"),
    ("b1d", "quadrotors/heading_command"),
    ("thrust", "quadrotors/thrust"),
    ("moment", "quadrotors/moment"),  # produced by the actual rotor thrusts
    ("M_cmd", "quadrotors/moment_command"),
    ("rotor", "quadrotors/rotor_thrust"),
    ("rotor_cmd", "quadrotors/rotor_thrust_command"),
    ("dist_x0", "disturbances/payload_force"),
    ("dist_R0", "disturbances/payload_moment"),
    ("dist_xi", "disturbances/quadrotor_force"),
    ("dist_Ri", "disturbances/quadrotor_moment"),
    ("est_x0", "estimates/payload_force"),
    ("est_R0", "estimates/payload_moment"),
    ("est_xi", "estimates/quadrotor_force"),
)

#: Preallocated log arrays, one per entry of :data:`LOG_LAYOUT` (N samples, n quadrotors), so that
#: a finished run's datasets are views of them.
LogBuffers = NamedTuple("LogBuffers", [(f, np.ndarray) for f, _ in LOG_LAYOUT])

#: log schema path -> LogBuffers field (what the runner assembles the datasets from)
LOG_FIELDS: dict[str, str] = {path: f for f, path in LOG_LAYOUT if path != "tau"}


def make_log_buffers(N: int, n: int) -> LogBuffers:
    """Zeroed buffers for N samples of n quadrotors, shaped as the log schema says."""
    return LogBuffers(*(np.zeros(SCHEMA_BY_PATH[path].expected_shape(N, n)) for _, path in LOG_LAYOUT))


@jit
def _log_sample(k, tau, y, P, CS, dist, LB):
    """Sample k: tau, the state, the disturbances, the controller outputs in force, and the
    quadrotor positions and velocities (8) and rotor wrench (23) that follow from the state."""
    n = P.n
    LB.tau[k] = tau
    x0, v0, R0, W0v = payload_state(y)
    for j in range(3):
        LB.x0[k, j] = x0[j]
        LB.v0[k, j] = v0[j]
        LB.W0[k, j] = W0v[j]
        LB.x0d[k, j] = CS.x0d[j]
        LB.v0d[k, j] = CS.v0d[j]
        LB.Fd[k, j] = CS.Fd[j]
        LB.Md[k, j] = CS.Md[j]
        LB.est_x0[k, j] = CS.est_x0[j]
        LB.est_R0[k, j] = CS.est_R0[j]
        LB.dist_x0[k, j] = dist[0, j]
        LB.dist_R0[k, j] = dist[0, 3 + j]
        for c in range(3):
            LB.R0[k, j, c] = R0[3 * j + c]
            LB.R0d[k, j, c] = CS.R0d[3 * j + c]
    for i in range(n):
        b = quad_base(n, i)
        r = rotor_base(n, i)
        q, w, l, ld = cable_state(y, i)
        rho = row3(P.rho, i)
        xq = sub(add(x0, matvec(R0, rho)), scale(l, q))  # (8)
        vq = sub(sub(add(v0, matvec(R0, cross(W0v, rho))), scale(ld, q)), scale(l, cross(w, q)))
        f, M = rotor_wrench(y[r], y[r + 1], y[r + 2], y[r + 3], P.lever, P.c_tau)  # (23)
        for j in range(3):
            LB.q[k, i, j] = q[j]
            LB.w[k, i, j] = w[j]
            LB.qd[k, i, j] = CS.qd[i, j]
            LB.xq[k, i, j] = xq[j]
            LB.vq[k, i, j] = vq[j]
            LB.Wq[k, i, j] = y[b + QUAD_W + j]
            LB.u[k, i, j] = CS.u[i, j]
            LB.b1d[k, i, j] = CS.b1d[i, j]
            LB.moment[k, i, j] = M[j]
            LB.M_cmd[k, i, j] = CS.M_cmd[i, j]
            LB.dist_xi[k, i, j] = dist[1 + i, j]
            LB.dist_Ri[k, i, j] = dist[1 + i, 3 + j]
            LB.est_xi[k, i, j] = CS.est_xi[i, j]
            for c in range(3):
                LB.Rq[k, i, j, c] = y[b + QUAD_R + 3 * j + c]
                LB.Rd[k, i, j, c] = CS.Rd[i, 3 * j + c]
        for j in range(4):
            LB.rotor[k, i, j] = y[r + j]
            LB.rotor_cmd[k, i, j] = CS.rotor_cmd[i, j]
        LB.l[k, i] = l
        LB.ld[k, i] = ld
        LB.thrust[k, i] = f


@jit
def _diverged(y, P, lim, payload_error):
    """Reason code (index into REASONS) of the first violated limit, 0 if none."""
    finite = 0.0  # 0 if every entry is finite, NaN otherwise (inf * 0 and NaN * 0 are NaN)
    for j in range(y.shape[0]):
        finite += y[j] * 0.0
    if finite != 0.0:
        return 1
    for i in range(P.n):
        if y[quad_base(P.n, i) + QUAD_R + R33] < lim.cos_max_tilt:  # b3 . e3 = R[2, 2]
            return 2
    if y[SLOT_R0 + R33] < lim.cos_max_tilt:
        return 3
    for i in range(P.n):
        l = cable_length(y, i)
        if l < lim.l_min or l > lim.l_max:
            return 4
    if payload_error > lim.max_payload_error:
        return 5
    return 0


class RunModel(NamedTuple):
    """The constant parameters of a run, one bundle for the loop: plant ``P``, integrator ``S``,
    controller ``C``, reference table ``ref`` (:class:`~cable_yaw.reference.ReferenceTable`),
    heading ``HP``, disturbances ``DP``, divergence ``lim``, the log period ``log_every``
    (plant steps per sample), the controller's model ``PC`` (the bundle the cooperative and
    attitude layers read; ``P`` itself without mismatch, cable_yaw.model_mismatch), the thrust
    noise ``AN`` (n_steps, n, 4) N (empty without, plant.actuator_errors) and the delays and
    sensing errors ``E`` (None without any)."""

    P: object
    S: object
    C: object
    ref: object
    HP: object
    DP: object
    lim: DivergenceLimits
    log_every: int
    PC: object
    AN: np.ndarray
    E: object  # the delays and sensing errors (cable_yaw.sim.effects.EffectParams), §19, or None


class RunData(NamedTuple):
    """The mutable state of a run, written in place by the loop: plant state ``y`` (18 + 24n,),
    controller state ``CS``, integrator workspace ``ws``, held disturbances ``dist`` (n + 1, 6),
    the log buffers ``LB``, the held inputs of the true rotors ``fcmd`` (n, 4), or (n, 12) with
    per-rotor gains and time constants (plant.actuator_errors), and the effects' buffers ``E``
    (None without effects)."""

    y: np.ndarray
    CS: object
    ws: object
    dist: np.ndarray
    LB: LogBuffers
    fcmd: np.ndarray
    E: object  # the effects' buffers (cable_yaw.sim.effects.EffectData), or None


@jit(inline="always")
def _plant_step(s, logging, n_log, M, D):
    """One RKMK4 step of the plant from plant step s with the held rotor commands, through the
    true rotors and their thrust noise when there are any (plant.actuator_errors); with
    ``logging`` the tensions of the step's first stage complete sample ``n_log``. Returns the
    samples logged so far."""
    y, CS = D.y, D.CS
    noisy = M.AN.shape[0] > 0
    fcmd = (
        true_rotor_inputs(y, CS.rotor_cmd, M.AN, s, D.fcmd) if noisy or D.fcmd.shape[1] > 4 else CS.rotor_cmd
    )
    step(y, M.S, M.P, fcmd, D.dist, D.ws)
    if noisy:
        remove_thrust_noise(y, M.AN, s)
    if logging:
        for i in range(M.P.n):
            D.LB.T[n_log, i] = D.ws.tension[i]
        n_log += 1
    return n_log


def run_chunk(s_begin: int, s_end: int, n_log: int, M: RunModel, D: RunData) -> tuple[int, int, int, int]:
    """Advance the closed loop of :class:`RunModel` ``M`` on :class:`RunData` ``D`` over plant
    steps [s_begin, s_end), ``n_log`` samples logged before. Returns (next step, samples logged
    so far, status RUNNING or DIVERGED, reason code). Chooses the compiled loop in Python, so
    that a run compiles only the loop it uses: the one with delays or sensing errors (§19) is
    compiled only by a run that has them."""
    loop = _run_chunk_plain if M.E is None else _run_chunk_effects
    return loop(s_begin, s_end, n_log, M, D)


@jit
def _run_chunk_plain(s_begin, s_end, n_log, M, D):
    """:func:`run_chunk` without delays and sensing errors: the controllers read the true state."""
    P, PC, C, y, CS, LB = M.P, M.PC, M.C, D.y, D.CS, D.LB
    h = M.S.h
    for s in range(s_begin, s_end):
        tau = s * h
        disturbance(tau, M.DP, P.n, D.dist)
        hold_wind(P.aero, s, D.ws.wind)  # the wind of step s, held over it (plant/aero.py)
        if s % C.coop_every == 0:
            cooperative_update(tau, y, PC, C, M.ref, M.HP, CS, D.ws.k[0], s // C.coop_every)
        if s % C.att_every == 0:
            attitude_update(y, PC, C, CS)
        logging = s % M.log_every == 0 and n_log < LB.tau.shape[0]
        if logging:
            _log_sample(n_log, tau, y, P, CS, D.dist, LB)
        n_log = _plant_step(s, logging, n_log, M, D)
        reason = _diverged(y, P, M.lim, CS.flags[2])
        if reason != 0:
            return s + 1, n_log, DIVERGED, reason
    return s_end, n_log, RUNNING, 0


@jit
def _run_chunk_effects(s_begin, s_end, n_log, M, D):
    """:func:`run_chunk` with the delays and sensing errors of ``M.E`` (§19): the state is kept
    for the sensing delays, both layers read the measured copy ``ym`` built at their updates, the
    attitude layer the commands as received, and the optional log is sampled. A loop of its own,
    so that the default loop above is compiled as it was (no slower, the same bits)."""
    P, PC, C, y, CS, LB, E = M.P, M.PC, M.C, D.y, D.CS, D.LB, M.E
    h = M.S.h
    ym = D.E.ym if E.measure else y
    CSa = D.E.DD.CSa  # CS itself without command delays
    for s in range(s_begin, s_end):
        tau = s * h
        disturbance(tau, M.DP, P.n, D.dist)
        hold_wind(P.aero, s, D.ws.wind)
        if E.DL.sense_on:
            store_state(s, y, D.E.DD)
        coop, att = s % C.coop_every == 0, s % C.att_every == 0
        if E.measure and (coop or att):
            measure(s, y, P.n, E, D.E, coop, att)
        if coop:
            cooperative_update(tau, ym, PC, C, M.ref, M.HP, CS, D.ws.k[0], s // C.coop_every)
            if E.DL.cmd_on:
                store_commands(s // C.coop_every, CS, D.E.DD)
        if att:
            if E.DL.cmd_on:
                received_commands(s, C.coop_every, E.DL, D.E.DD)
            attitude_update(ym, PC, C, CSa)
        logging = s % M.log_every == 0 and n_log < LB.tau.shape[0]
        if logging:
            _log_sample(n_log, tau, y, P, CS, D.dist, LB)
            log_effects(n_log, P.n, E, D.E)
        n_log = _plant_step(s, logging, n_log, M, D)
        reason = _diverged(y, P, M.lim, CS.flags[2])
        if reason != 0:
            return s + 1, n_log, DIVERGED, reason
    return s_end, n_log, RUNNING, 0
