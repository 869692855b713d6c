"""Controller parameters for the compiled kernels: Table 4 gains and the readings of §15/§16.

:func:`make_control_params` validates a :class:`~cable_yaw.config.ControllerConfig`,
:class:`~cable_yaw.config.GainsConfig` and the rates of :class:`~cable_yaw.config.SimConfig`
against the plant, and precomputes the constant pseudo-inverse of the load distribution (32).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from cable_yaw import config as cf
from cable_yaw import registry as R
from cable_yaw.params import PlantParams, load_distribution_matrix
from cable_yaw.validate import choice, fail, positive

# kernel ids (fixed integers of cable_yaw.registry, never positions in a list)
CONTROLLER_DYGC = R.CONTROLLERS.id("dygc")
CONTROLLER_GC = R.CONTROLLERS.id("gc")
PAYLOAD_GAINS_INERTIA_SCALED = R.PAYLOAD_ATT_GAINS.id("inertia_scaled")
PAYLOAD_GAINS_MOMENT = R.PAYLOAD_ATT_GAINS.id("moment")
PAYLOAD_GAINS_PER_AXIS = R.PAYLOAD_ATT_GAINS.id("per_axis")
CABLE_FF_FD, CABLE_FF_ROT, CABLE_FF_ZERO = (R.CABLE_FF.id(k) for k in ("fd", "rot", "zero"))
ATT_FF_FD, ATT_FF_ZERO = R.ATT_FF.id("fd"), R.ATT_FF.id("zero")
ACCEL_PRED, ACCEL_ORACLE, ACCEL_PRED_DIST, ACCEL_MEASURED_FD = (
    R.ACCEL_SOURCES.id(k) for k in ("pred", "oracle", "pred_dist", "measured_fd")
)
ATT_INTEGRAL_EULER = R.ATTITUDE_INTEGRAL.id("euler")
ATT_INTEGRAL_TRAPEZOID = R.ATTITUDE_INTEGRAL.id("trapezoid")
_fail, _positive, _choice = fail, positive, choice  # former names
# every controller's own parameters share one type (every kernel branch is compiled for it)
OWN_SIZE = 8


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
    attitude_integral: int  # ATT_INTEGRAL_EULER | ATT_INTEGRAL_TRAPEZOID
    own: tuple  # OWN_SIZE floats: the selected controller's own parameters (its builder), 0-padded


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
    ctrl = R.CONTROLLERS.get(c.name)
    _check_dispatched(ctrl)
    kR0 = _gain3("gains.kR0", g.kR0)
    kW0 = _gain3("gains.kW0", g.kW0)
    payload_gains = choice("controller.payload_att_gains", c.payload_att_gains, R.PAYLOAD_ATT_GAINS)
    if payload_gains == PAYLOAD_GAINS_PER_AXIS:  # §14.2: only the rod-axis (body y) gains cut 10x
        kR0 = (kR0[0], kR0[1] / 10.0, kR0[2])
        kW0 = (kW0[0], kW0[1] / 10.0, kW0[2])
    cIb, cIy = _gain("gains.cIb", g.cIb), _gain("gains.cIy", g.cIy)
    scaling = choice("controller.estimator_x0_scaling", c.estimator_x0_scaling, R.ESTIMATOR_X0_SCALING)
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
        controller=ctrl.id,
        allocation=choice("controller.allocation", c.allocation, R.ALLOCATIONS),
        yaw_antiwindup=choice("controller.yaw_antiwindup", c.yaw_antiwindup, R.YAW_ANTIWINDUP)
        == R.YAW_ANTIWINDUP.id("conditional"),
        payload_gains=payload_gains,
        cable_ff=choice("controller.cable_ff", c.cable_ff, R.CABLE_FF),
        att_ff=choice("controller.att_ff", c.att_ff, R.ATT_FF),
        accel_source=choice("controller.accel_source", c.accel_source, R.ACCEL_SOURCES),
        parallel_projected=choice(
            "controller.parallel_disturbance", c.parallel_disturbance, R.PARALLEL_DISTURBANCE
        )
        == R.PARALLEL_DISTURBANCE.id("projected"),
        tau_f=tau_f,
        dt_coop=coop_every * h,
        dt_att=att_every * h,
        coop_every=coop_every,
        att_every=att_every,
        kx0=_gain("gains.kx0", g.kx0),
        kv0=_gain("gains.kv0", g.kv0),
        hx0=hx0 / P.m0 if scaling == R.ESTIMATOR_X0_SCALING.id("over_m0") else hx0 * P.m0,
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
        if choice("controller.gc_integral_weight", c.gc_integral_weight, R.GC_INTEGRAL_WEIGHT)
        == R.GC_INTEGRAL_WEIGHT.id("scalar")
        else (cIb, cIb, cIy),
        Pdag=Pdag,
        attitude_integral=choice("controller.attitude_integral", c.attitude_integral, R.ATTITUDE_INTEGRAL),
        own=ctrl.build()(dict(c.params or {}), g, P),
    )


def _check_dispatched(ctrl: R.Option) -> None:
    """Refuse a registered controller the attitude kernel has no branch for (it would run as
    nothing, or as another controller)."""
    from cable_yaw.control.attitude import DISPATCHED_CONTROLLERS

    if ctrl.id not in DISPATCHED_CONTROLLERS:
        fail(
            "controller.name",
            ctrl.name,
            f"id {ctrl.id} has no branch in the attitude dispatch: its module defines no "
            "attitude_moment kernel (registered only; control/dispatch.py)",
        )


def own_params(field: str, given: dict[str, Any], defaults: dict[str, float]) -> tuple:
    """A controller's own parameters as a float tuple in the order of ``defaults`` (name ->
    default), padded with zeros to :data:`OWN_SIZE`, each a non-negative gain; a key not in
    ``defaults`` is refused (a misspelt gain would be silently ignored)."""
    bad = sorted(set(given) - set(defaults))
    if bad:
        fail(
            f"{field}.{bad[0]}", given[bad[0]], f"not a parameter of this controller ({', '.join(defaults)})"
        )
    if len(defaults) > OWN_SIZE:
        raise RuntimeError(f"a controller may have at most {OWN_SIZE} own parameters")
    vals = [_gain(f"{field}.{k}", given.get(k, v)) for k, v in defaults.items()]
    return tuple(vals + [0.0] * (OWN_SIZE - len(vals)))
