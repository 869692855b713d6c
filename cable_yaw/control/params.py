"""Controller parameters for the compiled kernels: Table 4 gains and the readings of §15/§16.

:func:`make_control_params` validates a :class:`~cable_yaw.config.ControllerConfig`,
:class:`~cable_yaw.config.GainsConfig` and the rates of :class:`~cable_yaw.config.SimConfig`
against the plant, and precomputes the constant pseudo-inverse of the load distribution (32).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from cable_yaw import config as cf
from cable_yaw.params import PlantParams, _choice, _fail, _positive, load_distribution_matrix

CONTROLLER_DYGC, CONTROLLER_GC = 0, 1
PAYLOAD_GAINS_INERTIA_SCALED, PAYLOAD_GAINS_MOMENT, PAYLOAD_GAINS_PER_AXIS = 0, 1, 2
CABLE_FF_FD, CABLE_FF_ROT, CABLE_FF_ZERO = 0, 1, 2
ATT_FF_FD, ATT_FF_ZERO = 0, 1
ACCEL_PRED, ACCEL_ORACLE = 0, 1


class ControlParams(NamedTuple):
    """Gains (Table 4), readings (§15) and timing of the cooperative and attitude layers."""

    controller: int
    allocation: int  # plant.actuators.ALLOCATION_*
    yaw_antiwindup: bool
    payload_gains: int
    cable_ff: int
    att_ff: int
    accel_source: int
    parallel_projected: bool  # Q8: q q^T Delta_xi (True) or the full Delta_xi
    tau_f: float  # s
    dt_coop: float  # s
    dt_att: float  # s
    coop_every: int  # plant steps per cooperative update
    att_every: int  # plant steps per attitude update
    kx0: float
    kv0: float
    hx0: float  # effective gain of (43): h_x0/m0 (Q9 reading) or h_x0 m0
    cx0: float
    kR0: tuple  # 3, payload body (the PD part of (28), already scaled per payload_gains)
    kW0: tuple  # 3
    hR0: float
    cR0: float
    kq: float
    kw: float
    hxi: float
    cq: float
    kb: float
    kwb: float
    kIb: float
    cIb: float
    ky: float
    kwy: float
    kIy: float
    cIy: float
    gc_c: tuple  # 3: integral weight c of (62)
    Pdag: np.ndarray  # (3n, 6) = P^T (P P^T)^{-1} of (32)


def _gain(field: str, value: Any) -> float:
    return _positive(field, value, "a gain", allow_zero=True)


def _gain3(field: str, value: Any) -> tuple:
    try:
        v = [float(x) for x in value]
    except (TypeError, ValueError):
        v = []
    if len(v) != 3:
        _fail(field, value, "must be three non-negative numbers (body x, y, z)")
    return tuple(_gain(f"{field}[{k}]", x) for k, x in enumerate(v))


def _rate_steps(field: str, hz: Any, h: float) -> int:
    """Plant steps per update of a layer running at `hz`; the rate must divide the plant rate."""
    rate = _positive(field, hz, "Hz")
    steps = 1.0 / (rate * h)
    if abs(steps - round(steps)) > 1e-9 * steps or round(steps) < 1:
        _fail(field, hz, f"must divide the plant rate {1.0 / h:g} Hz (e.g. {1.0 / h:g}, {0.2 / h:g})")
    return int(round(steps))


def make_control_params(
    controller: cf.ControllerConfig, gains: cf.GainsConfig, sim: cf.SimConfig, P: PlantParams, h: float
) -> ControlParams:
    """Validated :class:`ControlParams` (raises :class:`ParameterError` with one line)."""
    c, g = controller, gains
    kR0 = _gain3("gains.kR0", g.kR0)
    kW0 = _gain3("gains.kW0", g.kW0)
    payload_gains = _choice("controller.payload_att_gains", c.payload_att_gains, cf.PAYLOAD_ATT_GAINS)
    if payload_gains == PAYLOAD_GAINS_PER_AXIS:  # §14.2: only the rod-axis (body y) gains cut 10x
        kR0 = (kR0[0], kR0[1] / 10.0, kR0[2])
        kW0 = (kW0[0], kW0[1] / 10.0, kW0[2])
    cIb, cIy = _gain("gains.cIb", g.cIb), _gain("gains.cIy", g.cIy)
    scaling = _choice("controller.estimator_x0_scaling", c.estimator_x0_scaling, cf.ESTIMATOR_X0_SCALING)
    hx0 = _gain("gains.hx0", g.hx0)
    coop_every = _rate_steps("sim.cooperative_hz", sim.cooperative_hz, h)
    att_every = _rate_steps("sim.attitude_hz", sim.attitude_hz, h)
    if coop_every % att_every != 0:
        _fail(
            "sim.attitude_hz",
            sim.attitude_hz,
            f"must be a multiple of sim.cooperative_hz = {sim.cooperative_hz}",
        )
    PPt = load_distribution_matrix(P.rho)
    Pdag = PPt.T @ np.linalg.inv(PPt @ PPt.T)
    tau_f = _positive("controller.tau_f", c.tau_f, "s")
    return ControlParams(
        controller=_choice("controller.name", c.name, cf.CONTROLLERS),
        allocation=_choice("controller.allocation", c.allocation, cf.ALLOCATIONS),
        yaw_antiwindup=bool(_choice("controller.yaw_antiwindup", c.yaw_antiwindup, cf.YAW_ANTIWINDUP)),
        payload_gains=payload_gains,
        cable_ff=_choice("controller.cable_ff", c.cable_ff, cf.CABLE_FF),
        att_ff=_choice("controller.att_ff", c.att_ff, cf.ATT_FF),
        accel_source=_choice("controller.accel_source", c.accel_source, cf.ACCEL_SOURCES),
        parallel_projected=_choice(
            "controller.parallel_disturbance", c.parallel_disturbance, cf.PARALLEL_DISTURBANCE
        )
        == 0,
        tau_f=tau_f,
        dt_coop=coop_every * h,
        dt_att=att_every * h,
        coop_every=coop_every,
        att_every=att_every,
        kx0=_gain("gains.kx0", g.kx0),
        kv0=_gain("gains.kv0", g.kv0),
        hx0=hx0 / P.m0 if scaling == 0 else hx0 * P.m0,
        cx0=_gain("gains.cx0", g.cx0),
        kR0=kR0,
        kW0=kW0,
        hR0=_gain("gains.hR0", g.hR0),
        cR0=_gain("gains.cR0", g.cR0),
        kq=_gain("gains.kq", g.kq),
        kw=_gain("gains.kw", g.kw),
        hxi=_gain("gains.hxi", g.hxi),
        cq=_gain("gains.cq", g.cq),
        kb=_gain("gains.kb", g.kb),
        kwb=_gain("gains.kwb", g.kwb),
        kIb=_gain("gains.kIb", g.kIb),
        cIb=cIb,
        ky=_gain("gains.ky", g.ky),
        kwy=_gain("gains.kwy", g.kwy),
        kIy=_gain("gains.kIy", g.kIy),
        cIy=cIy,
        gc_c=(cIb, cIb, cIb)
        if _choice("controller.gc_integral_weight", c.gc_integral_weight, cf.GC_INTEGRAL_WEIGHT) == 0
        else (cIb, cIb, cIy),
        Pdag=Pdag,
    )
