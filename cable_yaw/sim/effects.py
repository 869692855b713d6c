"""The loop's effects between the plant and the controllers (``docs/MODEL.md`` §19): delays
(:mod:`cable_yaw.sim.delay`) and sensing errors (:mod:`cable_yaw.sim.sensing`), their bundle for
the compiled loop, and their optional log datasets.

Off by default: with every delay and density 0 the loop passes the true state ``y`` and the
controller state itself to the controllers and logs nothing more (every default log is
unchanged). When on, the controllers read the measured copy ``ym``: the slots each layer reads
are rebuilt at that layer's updates (the payload's and the cables' at the cooperative rate, the
quadrotors' at the attitude rate), from each link's delayed true state, then the sensing errors;
the plant integrates the truth.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from cable_yaw._jit import jit
from cable_yaw.io.schema import SCHEMA_BY_PATH
from cable_yaw.plant.state import (
    CABLE0,
    CABLE_L,
    CABLE_Q,
    CABLE_STRIDE,
    CABLE_W,
    QUAD_R,
    QUAD_W,
    SLOT_R0,
    SLOT_V0,
    SLOT_W0,
    SLOT_X0,
    cable_base,
    quad_base,
)
from cable_yaw.sim.delay import (
    DelayData,
    DelayParams,
    delayed_attitude,
    delayed_cooperative,
    make_delay_data,
    make_delay_params,
)
from cable_yaw.sim.sensing import (
    SensingData,
    SensingParams,
    make_sensing_data,
    make_sensing_params,
    perturb_attitude,
    perturb_cooperative,
)

# The optional log datasets (cable_yaw.io.runlog.OPTIONAL_SCHEMA): EffectLog field, schema path,
# and the effect that writes it ("measured": any sensing delay or error; "commands": a command delay)
EFFECT_LOG_LAYOUT: tuple[tuple[str, str, str], ...] = (
    ("x0", "measured/payload_position", "measured"),
    ("v0", "measured/payload_velocity", "measured"),
    ("W0", "measured/payload_angular_velocity", "measured"),
    ("R0", "measured/payload_attitude", "measured"),
    ("q", "measured/cable_direction", "measured"),
    ("w", "measured/cable_angular_velocity", "measured"),
    ("l", "measured/cable_length", "measured"),
    ("Rq", "measured/quadrotor_attitude", "measured"),
    ("Wq", "measured/quadrotor_angular_velocity", "measured"),
    ("d0", "delays/payload_sensing", "measured"),
    ("ds", "delays/cable_sensing", "measured"),
    ("da", "delays/attitude_sensing", "measured"),
    ("u", "received/force_command", "commands"),
    ("Rd", "received/attitude_desired", "commands"),
    ("dc", "delays/command", "commands"),
)

#: Preallocated optional log arrays (N samples when their effect is on, else 0)
EffectLog = NamedTuple("EffectLog", [(f, np.ndarray) for f, _, _ in EFFECT_LOG_LAYOUT])


class EffectParams(NamedTuple):
    """The effects' constants for the loop: ``measure`` (the controllers read ``ym``), ``DL``
    (:class:`~cable_yaw.sim.delay.DelayParams`), ``SP``
    (:class:`~cable_yaw.sim.sensing.SensingParams`), ``h`` the plant step (s)."""

    measure: bool
    DL: DelayParams
    SP: SensingParams
    h: float


class EffectData(NamedTuple):
    """The effects' mutable state: measured state ``ym`` (18 + 24n,), ``DD``
    (:class:`~cable_yaw.sim.delay.DelayData`), ``SD`` (:class:`~cable_yaw.sim.sensing.SensingData`),
    the optional log ``EL``."""

    ym: np.ndarray
    DD: DelayData
    SD: SensingData
    EL: EffectLog


def make_effect_params(cfg: Any, n: int, h: float, coop_every: int, att_every: int) -> EffectParams:
    """Validated :class:`EffectParams` from a RunConfig's ``delay`` and ``sensing`` (raises
    ParameterError naming the field)."""
    DL = make_delay_params(cfg.delay, n, h, coop_every)
    dt_coop, dt_att = coop_every * h, att_every * h
    SP = make_sensing_params(cfg.sensing, dt_coop, dt_att)
    return EffectParams(DL.sense_on or SP.on, DL, SP, float(h))


def effects_on(E: EffectParams) -> bool:
    """Whether a run has any delay or sensing error (else the loop gets no effect bundles:
    ``RunModel.E`` and ``RunData.E`` are None and the loop without effects runs)."""
    return bool(E.measure or E.DL.cmd_on)


def effect_groups(E: EffectParams) -> dict[str, bool]:
    """Which groups of :data:`EFFECT_LOG_LAYOUT` the run logs."""
    return {"measured": E.measure, "commands": E.DL.cmd_on}


def optional_log_values(cfg: Any, n: int, h: float) -> int:
    """Values per log sample of the optional datasets a run of ``cfg`` (a RunConfig) logs, for
    the size checks (raises ParameterError as :func:`make_effect_params`)."""
    on = effect_groups(make_effect_params(cfg, n, h, 1, 1))
    return sum(math.prod(SCHEMA_BY_PATH[p].expected_shape(1, n)) for _, p, g in EFFECT_LOG_LAYOUT if on[g])


def make_effect_data(E: EffectParams, n: int, y0: np.ndarray, CS: Any, N: int) -> EffectData:
    """Buffers for a run of N log samples starting from the state ``y0``."""
    on = effect_groups(E)
    EL = EffectLog(
        *(np.zeros(SCHEMA_BY_PATH[p].expected_shape(N if on[g] else 0, n)) for _, p, g in EFFECT_LOG_LAYOUT)
    )
    return EffectData(y0.copy(), make_delay_data(E.DL, n, y0.shape[0], CS), make_sensing_data(E.SP, n), EL)


@jit
def measure(s, y, n, E, ED, coop, att):
    """Build the measured state ``ED.ym`` at plant step s: with ``coop`` the slots the
    cooperative layer reads (payload, cables), with ``att`` those the attitude layer reads
    (quadrotors): the delayed truth (or the truth), then one sample of their sensing errors."""
    ym = ED.ym
    if coop:
        if E.DL.sense_on:
            delayed_cooperative(s, n, E.DL, ED.DD, ym)
        else:
            for j in range(CABLE0 + CABLE_STRIDE * n):
                ym[j] = y[j]
        if E.SP.on:
            perturb_cooperative(ym, n, E.SP, ED.SD)
    if att:
        if E.DL.sense_on:
            delayed_attitude(s, n, E.DL, ED.DD, ym)
        else:
            for j in range(quad_base(n, 0), quad_base(n, n)):
                ym[j] = y[j]
        if E.SP.on:
            perturb_attitude(ym, n, E.SP, ED.SD)


@jit
def log_effects(k, n, E, ED):
    """Sample k of the optional log: the measured state the controllers read last and its delays
    (s), the commands the quadrotors received last and their delays (s)."""
    EL, ym, h = ED.EL, ED.ym, E.h
    if E.measure:
        EL.d0[k] = ED.DD.used_sense[0] * h
        for j in range(3):
            EL.x0[k, j] = ym[SLOT_X0 + j]
            EL.v0[k, j] = ym[SLOT_V0 + j]
            EL.W0[k, j] = ym[SLOT_W0 + j]
            for c in range(3):
                EL.R0[k, j, c] = ym[SLOT_R0 + 3 * j + c]
        for i in range(n):
            cb = cable_base(i)
            b = quad_base(n, i)
            EL.l[k, i] = ym[cb + CABLE_L]
            EL.ds[k, i] = ED.DD.used_sense[1 + i] * h
            EL.da[k, i] = ED.DD.used_sense[1 + n + i] * h
            for j in range(3):
                EL.q[k, i, j] = ym[cb + CABLE_Q + j]
                EL.w[k, i, j] = ym[cb + CABLE_W + j]
                EL.Wq[k, i, j] = ym[b + QUAD_W + j]
                for c in range(3):
                    EL.Rq[k, i, j, c] = ym[b + QUAD_R + 3 * j + c]
    if E.DL.cmd_on:
        A = ED.DD.CSa
        for i in range(n):
            EL.dc[k, i] = ED.DD.used_cmd[i] * h
            for j in range(3):
                EL.u[k, i, j] = A.u[i, j]
                for c in range(3):
                    EL.Rd[k, i, j, c] = A.Rd[i, 3 * j + c]


def effect_datasets(E: EffectParams, ED: EffectData, N: int) -> dict[str, np.ndarray]:
    """The optional datasets of the effects that are on: the first N samples (copies)."""
    on = effect_groups(E)
    return {p: getattr(ED.EL, f)[:N].copy() for f, p, g in EFFECT_LOG_LAYOUT if on[g]}
