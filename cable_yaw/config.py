"""Typed configuration schemas (plain dataclasses).

These are the structured-config schemas the Hydra CLI registers, and they are also what the core
library takes directly: nothing here imports Hydra. Defaults are the paper's Table 3
(``equations.md`` §12) and the recommended readings of §15/§16; every field that is a reading
rather than the paper's literal text says so in its comment.
"""

from __future__ import annotations

import dataclasses
import functools
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

PLANT_MODELS = ("elastic_exact", "paper_rigid_coupled")
INTEGRATORS = ("rkmk4", "rk4_projected")


@dataclass
class PlantConfig:
    """Physical parameters of the plant (Table 3, SI units)."""

    model: str = (
        "elastic_exact"  # "elastic_exact" (Model A, §4.2; reading) | "paper_rigid_coupled" (Model B, §4.1)
    )
    cable_unilateral: bool = (
        False  # False: bilateral spring (paper-literal, §4.3); True: slack cables push nothing
    )
    payload_mass: float = 1.87  # m0, kg
    payload_inertia: Any = field(
        default_factory=lambda: [0.5111, 0.0125, 0.5111]
    )  # J0, kg m^2: diag (3) or 3x3
    quad_mass: float = 0.60  # m_i, kg (same for every quadrotor)
    quad_inertia: Any = field(default_factory=lambda: [0.00250, 0.00251, 0.00432])  # J_i, diag (3) or 3x3
    # rho_i, (n, 3), payload body, m. None: the default layout for n_quadrotors (params.py,
    # default_attachment_points): n = 4 the paper's points (§12; top face z = -0.1, x-pattern
    # (+, -, -, +)), other n spread evenly along the rod with equal hover tensions.
    attachment_points: Any = None
    n_quadrotors: int | None = None  # n >= 3; None: the number of attachment_points, else 4
    arm_length: float = 0.15  # d, m (lever arm of the X mixer is d / sqrt(2))
    torque_coefficient: float = 0.015  # c_tau_f, m (reactive torque / thrust)
    rotor_time_constant: float = 0.033  # tau_m, s (60)
    rotor_thrust_max: float = 4.0  # f_max, N per rotor (lower bound 0)
    cable_length: float = 0.8  # l0, m (natural length)
    cable_stiffness: float = 10000.0  # k, N/m
    cable_damping: float = 70.0  # c, N s/m
    gravity: float = 9.81  # g, m/s^2 (not given in the paper; assumption Q23)


@dataclass
class IntegratorConfig:
    """Fixed-step integration of the plant (§3 K2, §10)."""

    method: str = (
        "rkmk4"  # "rkmk4" (Munthe-Kaas RK4 on the groups) | "rk4_projected" (embedded RK4 + projection)
    )
    step: float = 0.002  # h, s (500 Hz)


# --------------------------------------------------------------------------------------------
# Closed loop: controller, gains, scenario, run (equations.md §5-§13; options of §15/§16)
# --------------------------------------------------------------------------------------------

CONTROLLERS = ("dygc", "gc")
ALLOCATIONS = ("clip", "yaw_last")
YAW_ANTIWINDUP = ("none", "conditional")
PAYLOAD_ATT_GAINS = ("inertia_scaled", "moment", "per_axis")
CABLE_FF = ("fd", "rot", "zero")
ATT_FF = ("fd", "zero")
ACCEL_SOURCES = ("pred", "oracle")
PARALLEL_DISTURBANCE = ("projected", "full")
GC_INTEGRAL_WEIGHT = ("scalar", "separated")
ESTIMATOR_X0_SCALING = ("over_m0", "times_m0")
PREP_MODES = ("smooth", "literal")
VIEWPOINT_FROM = ("actual", "desired")


@dataclass
class GainsConfig:
    """Table 4 (equations.md §12b). Names follow the paper: k_x0 -> kx0, k_xdot0 -> kv0, ..."""

    kx0: float = 15.0  # (26), 1/s^2
    kv0: float = 8.0  # (26), 1/s
    hx0: float = 0.5  # (43)
    cx0: float = 0.5  # (43), (45), 1/s
    kR0: Any = field(default_factory=lambda: [5.5, 5.5, 2.75])  # (28), body x, y, z (yaw halved, paper)
    kW0: Any = field(default_factory=lambda: [2.0, 2.0, 2.0])  # (28)
    hR0: float = 0.5  # (44)
    cR0: float = 1.0  # (44), (45), 1/s
    kq: float = 30.0  # (37), 1/s^2
    kw: float = 30.0  # (37), 1/s
    hxi: float = 1.0  # (45)
    cq: float = 0.5  # (45), 1/s
    kb: float = 2.5  # (50); GC k_R(1,1), (2,2), N m/rad
    kwb: float = 0.5  # (50); GC k_Omega(1,1), (2,2), N m s/rad
    kIb: float = 0.02  # (50); GC k_I(1,1), (2,2)
    cIb: float = 1.0  # (49); GC c (62), 1/s
    ky: float = 0.3  # (55); GC k_R(3,3), N m/rad
    kwy: float = 0.3  # (55); GC k_Omega(3,3), N m s/rad
    kIy: float = 5.0  # (55); GC k_I(3,3)
    cIy: float = 3.0  # (54), 1/s


@dataclass
class ControllerConfig:
    """Attitude controller choice and every ambiguous reading of the controller (§15)."""

    name: str = "dygc"  # "dygc" (S2 x S1, §8) | "gc" (SO(3) PID, §9)
    allocation: str = "yaw_last"  # §16 reading (paper-literal: "clip"); Q13
    yaw_antiwindup: str = "conditional"  # §16 reading (paper-literal: "none"); Q26
    payload_att_gains: str = "inertia_scaled"  # Q1 reading (literal: "moment"); "per_axis": y gains / 10
    cable_ff: str = "fd"  # omega_d, omega_d' source (§5.6): filtered finite differences | "rot" | "zero"
    att_ff: str = "fd"  # b3d', b3d'', Omega_d, Omega_d' source (§8.1): filtered finite differences | "zero"
    tau_f: float = 0.1  # s, time constant of the filtered finite differences (Q3)
    accel_source: str = "pred"  # a_i (36): closed-loop prediction (Q11) | "oracle" (plant accel)
    parallel_disturbance: str = "projected"  # Q8: q q^T Delta_xi in (26), (28) | "full"
    gc_integral_weight: str = "scalar"  # Q14: c = c_Ib (literal) | "separated": diag(c_Ib, c_Ib, c_Iy)
    estimator_x0_scaling: str = "over_m0"  # Q9: h_x0 / m0 in (43) | "times_m0"


@dataclass
class TrajectoryConfig:
    """Figure-eight (56)/(57) with the preparatory phase of §11.3."""

    name: str = "slow"  # label only: "slow" (56) | "fast" (57)
    period: float = 20.0  # T, s (20 slow, 10 fast)
    amplitude_x: float = 3.0  # A, m
    amplitude_y: float = 4.0  # B, m
    altitude: float = 1.0  # h0, m (z = -h0, e3 down)
    prep: str = "smooth"  # §11.3: "smooth" (C^3, reading) | "literal" (uniform acceleration, C^1)
    ascent_time: float = 5.0  # s
    hover_time: float = 5.0  # s
    accel_time: float = 12.0  # T_a, s
    blend_time: float = 2.0  # T_b, s (smooth prep only)


@dataclass
class HeadingConfig:
    """Heading commands b1d (§11.4): along the payload heading until the yaw switch, then toward
    each quadrotor's viewpoint."""

    # V_i (x, y) in m, inertial; one per quadrotor (Q19 assumption: Figure 5 is not available)
    viewpoints: Any = field(default_factory=lambda: [[-6.0, 0.0], [0.0, 2.0], [0.0, -2.0], [6.0, 0.0]])
    viewpoint_from: str = "actual"  # Q20: quadrotor position used: "actual" | "desired"
    min_distance: float = 0.1  # m; closer than this the last b1d is held


@dataclass
class DisturbanceConfig:
    """Disturbances (59), §11.5: on at tau >= start, argument tau - start."""

    enabled: bool = True
    start: float = 5.0  # s
    scale: float = 1.0  # multiplies every disturbance (for sweeps)
    # leading sign of each constant term (Q21: unrecoverable, "+" assumed), per component x, y, z
    sign_payload_force: Any = field(default_factory=lambda: [1.0, 1.0, 1.0])
    sign_payload_moment: Any = field(default_factory=lambda: [1.0, 1.0, 1.0])
    sign_quad_force: Any = field(default_factory=lambda: [1.0, 1.0, 1.0])
    sign_quad_moment: Any = field(default_factory=lambda: [1.0, 1.0, 1.0])


@dataclass
class DivergenceConfig:
    """A run stops as diverged when any of these is exceeded (§4.3 guard and issue 3)."""

    max_tilt_deg: float = 90.0  # payload or quadrotor tilt from level
    cable_length_min: float = 0.5  # x l0
    cable_length_max: float = 1.5  # x l0
    max_payload_error: float = 5.0  # m, |x0 - x0d|


@dataclass
class SimConfig:
    t_end: float = 150.0  # s after the yaw switch (t = 0 at the start of lap 2), §11.7
    log_hz: float = 100.0  # samples per second in run.h5 (divides 1/h)
    cooperative_hz: float = 100.0  # §10 cooperative layer and estimators
    attitude_hz: float = 500.0  # Q2 reading (paper-literal: 100)
    integrator: IntegratorConfig = field(default_factory=IntegratorConfig)
    divergence: DivergenceConfig = field(default_factory=DivergenceConfig)


@dataclass
class EvalConfig:
    window: Any = field(default_factory=lambda: [0.0, 150.0])  # [t_start, t_end] s after the yaw switch


@dataclass
class RunConfig:
    """The whole resolved configuration of one run (what Hydra composes from conf/)."""

    plant: PlantConfig = field(default_factory=PlantConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    gains: GainsConfig = field(default_factory=GainsConfig)
    traj: TrajectoryConfig = field(default_factory=TrajectoryConfig)
    heading: HeadingConfig = field(default_factory=HeadingConfig)
    disturbance: DisturbanceConfig = field(default_factory=DisturbanceConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    eval: EvalConfig = field(default_factory=EvalConfig)


@functools.cache
def _nested_schemas(cls: type) -> dict[str, type]:
    """Field name -> schema dataclass, for the fields of ``cls`` that are schemas themselves."""
    hints = typing.get_type_hints(cls)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls) if dataclasses.is_dataclass(hints[f.name])}


def from_dict(cls: type, data: Mapping[str, Any]) -> Any:
    """A schema dataclass built from a plain nested mapping of already validated values (what
    ``OmegaConf.to_container(cfg, resolve=True)`` gives for a composed config): nested schemas
    recursively, fields absent from ``data`` at their defaults, and keys the schema does not have
    kept as attributes (as ``OmegaConf.to_object`` does)."""
    nested = _nested_schemas(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    obj = cls(**{k: from_dict(nested[k], v) if k in nested else v for k, v in data.items() if k in names})
    for k, v in data.items():
        if k not in names:
            setattr(obj, k, v)
    return obj
