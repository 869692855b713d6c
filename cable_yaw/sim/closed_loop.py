"""The compiled closed loop: cooperative layer, attitude layer, plant step, logging, divergence.

Per plant step k (tau_k = k h):
1. the disturbances (59) at tau_k, held over the step;
2. every ``coop_every`` steps the cooperative layer (§5-§7) from the state at tau_k;
3. every ``att_every`` steps the attitude layer and the allocation (§8-§9) -> rotor commands;
4. every ``log_every`` steps a log sample: the state at tau_k, the references and commands in
   force, the disturbances applied, and (after the step's first stage) the tensions at tau_k;
5. one RKMK4 step of the plant with the rotor commands and disturbances held;
6. the divergence checks on the new state.
The loop runs in chunks so that the caller can show progress and catch Ctrl-C between them.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from cable_yaw._jit import jit
from cable_yaw.control.attitude import attitude_update
from cable_yaw.control.cooperative import cooperative_update
from cable_yaw.plant.state import cable_base, quad_base, state_size
from cable_yaw.scenario.disturbance import disturbance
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


# The controller outputs logged with each sample, in record order: payload level (one row per
# sample) and per quadrotor (one row per quadrotor and sample). Names are CtrlState fields.
PAYLOAD_RECORD = (("x0d", 3), ("v0d", 3), ("R0d", 9), ("Fd", 3), ("Md", 3), ("est_x0", 3), ("est_R0", 3))
QUAD_RECORD = (("qd", 3), ("u", 3), ("b1d", 3), ("M_cmd", 3), ("est_xi", 3), ("Rd", 9), ("rotor_cmd", 4))


@jit(inline="always")
def _payload_record(CS):
    """The CtrlState arrays of PAYLOAD_RECORD, in its order (a tuple of 1-D arrays)."""
    return (CS.x0d, CS.v0d, CS.R0d, CS.Fd, CS.Md, CS.est_x0, CS.est_R0)


@jit(inline="always")
def _quad_record(CS):
    """The CtrlState arrays of QUAD_RECORD, in its order (a tuple of (n, k) arrays)."""
    return (CS.qd, CS.u, CS.b1d, CS.M_cmd, CS.est_xi, CS.Rd, CS.rotor_cmd)


class LogBuffers(NamedTuple):
    """Preallocated log arrays for N samples and n quadrotors: raw rows, copied contiguously in the
    loop; the runner derives the schema's datasets from them after the run."""

    tau: np.ndarray  # (N,) s
    y: np.ndarray  # (N, 18 + 24n) the plant state at tau (layout of plant/state.py)
    tension: np.ndarray  # (N, n) tensions applied at tau, N
    dist: np.ndarray  # (N, n + 1, 6) disturbances applied over the step from tau
    payload: np.ndarray  # (N, 27) PAYLOAD_RECORD
    quad: np.ndarray  # (N, n, 28) QUAD_RECORD


def record_width(record) -> int:
    return sum(w for _, w in record)


def record_slices(record) -> dict[str, slice]:
    """Field name -> slice of its columns in a record row."""
    out, c = {}, 0
    for name, w in record:
        out[name] = slice(c, c + w)
        c += w
    return out


def make_log_buffers(N: int, n: int) -> LogBuffers:
    return LogBuffers(
        np.zeros(N), np.zeros((N, state_size(n))), np.zeros((N, n)), np.zeros((N, n + 1, 6)),
        np.zeros((N, record_width(PAYLOAD_RECORD))), np.zeros((N, n, record_width(QUAD_RECORD))),
    )  # fmt: skip


@jit
def _log_sample(k, tau, y, CS, dist, LB):
    """Sample k: tau, the state, the disturbances and the controller outputs in force (contiguous
    copies only; the tensions are filled in after the step's first stage)."""
    LB.tau[k] = tau
    for j in range(y.shape[0]):
        LB.y[k, j] = y[j]
    for i in range(dist.shape[0]):
        for j in range(6):
            LB.dist[k, i, j] = dist[i, j]
    c = 0
    for a in _payload_record(CS):
        for j in range(a.shape[0]):
            LB.payload[k, c + j] = a[j]
        c += a.shape[0]
    for i in range(LB.quad.shape[1]):
        c = 0
        for a in _quad_record(CS):
            for j in range(a.shape[1]):
                LB.quad[k, i, c + j] = a[i, j]
            c += a.shape[1]


@jit
def _diverged(y, P, lim, payload_error):
    """Reason code (index into REASONS) of the first violated limit, 0 if none."""
    finite = 0.0  # 0 if every entry is finite, NaN otherwise (inf * 0 and NaN * 0 are NaN)
    for j in range(y.shape[0]):
        finite += y[j] * 0.0
    if finite != 0.0:
        return 1
    for i in range(P.n):
        if y[quad_base(P.n, i) + 8] < lim.cos_max_tilt:  # b3 . e3 = R[2, 2]
            return 2
    if y[6 + 8] < lim.cos_max_tilt:
        return 3
    for i in range(P.n):
        l = y[cable_base(i) + 6]
        if l < lim.l_min or l > lim.l_max:
            return 4
    if payload_error > lim.max_payload_error:
        return 5
    return 0


@jit
def run_chunk(s_begin, s_end, y, S, P, C, TP, HP, DP, CS, ws, dist, log_every, LB, n_log, lim):
    """Advance the closed loop over plant steps [s_begin, s_end). Returns (next step, samples
    logged so far, status RUNNING or DIVERGED, reason code)."""
    h = S.h
    for s in range(s_begin, s_end):
        tau = s * h
        disturbance(tau, DP, P.n, dist)
        if s % C.coop_every == 0:
            cooperative_update(tau, y, P, C, TP, HP, CS, ws.k[0])
        if s % C.att_every == 0:
            attitude_update(y, P, C, CS)
        logging = s % log_every == 0 and n_log < LB.tau.shape[0]
        if logging:
            _log_sample(n_log, tau, y, CS, dist, LB)
        step(y, S, P, CS.rotor_cmd, dist, ws)
        if logging:
            for i in range(P.n):
                LB.tension[n_log, i] = ws.tension[i]
            n_log += 1
        reason = _diverged(y, P, lim, CS.flags[2])
        if reason != 0:
            return s + 1, n_log, DIVERGED, reason
    return s_end, n_log, RUNNING, 0
