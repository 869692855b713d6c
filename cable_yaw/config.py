"""Typed configuration schemas (plain dataclasses).

These are the structured-config schemas the Hydra CLI registers, and they are also what the core
library takes directly: nothing here imports Hydra. Defaults are the paper's Table 3
(``docs/MODEL.md`` §12) and the recommended readings of §15/§16; every field that is a reading
rather than the paper's literal text says so in its comment.
"""

from __future__ import annotations

import dataclasses
import enum
import functools
import importlib
import math
import typing
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

from cable_yaw import registry as R
from cable_yaw.validate import ParameterError

# Choice types: one StrEnum per registry (cable_yaw/registry.py), so that Hydra refuses an
# unknown option at compose time. The tuples of names are kept for readers of the old API.
PlantModel = R.PLANT_MODELS.enum
IntegratorMethod = R.INTEGRATORS.enum
ControllerName = R.CONTROLLERS.enum
Allocation = R.ALLOCATIONS.enum
YawAntiwindup = R.YAW_ANTIWINDUP.enum
PayloadAttGains = R.PAYLOAD_ATT_GAINS.enum
CableFF = R.CABLE_FF.enum
AttFF = R.ATT_FF.enum
AccelSource = R.ACCEL_SOURCES.enum
ParallelDisturbance = R.PARALLEL_DISTURBANCE.enum
GcIntegralWeight = R.GC_INTEGRAL_WEIGHT.enum
EstimatorX0Scaling = R.ESTIMATOR_X0_SCALING.enum
AttitudeIntegral = R.ATTITUDE_INTEGRAL.enum
PrepMode = R.PREP_MODES.enum
HeadingMode = R.HEADING_MODES.enum
ViewpointFrom = R.VIEWPOINT_FROM.enum
LogForm = R.LOG_FORMS.enum
Turbulence = R.TURBULENCE.enum
LogDtype = R.LOG_DTYPES.enum
InertiaScaling = R.INERTIA_SCALING.enum
JitterDistribution = R.JITTER_DISTRIBUTIONS.enum

PLANT_MODELS = R.PLANT_MODELS.names
INTEGRATORS = R.INTEGRATORS.names


@dataclass
class PlantConfig:
    """Physical parameters of the plant (Table 3, SI units)."""

    model: PlantModel = (
        PlantModel.elastic_exact  # "elastic_exact" (Model A, §4.2; reading) | "paper_rigid_coupled" (§4.1)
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

    method: IntegratorMethod = (
        IntegratorMethod.rkmk4  # "rkmk4" (Munthe-Kaas RK4 on the groups) | "rk4_projected" (+ projection)
    )
    step: float = 0.002  # h, s (500 Hz)


# --------------------------------------------------------------------------------------------
# Closed loop: controller, gains, scenario, run (docs/MODEL.md §5-§13; options of §15/§16)
# --------------------------------------------------------------------------------------------

CONTROLLERS = R.CONTROLLERS.names
ALLOCATIONS = R.ALLOCATIONS.names
YAW_ANTIWINDUP = R.YAW_ANTIWINDUP.names
PAYLOAD_ATT_GAINS = R.PAYLOAD_ATT_GAINS.names
CABLE_FF = R.CABLE_FF.names
ATT_FF = R.ATT_FF.names
ACCEL_SOURCES = R.ACCEL_SOURCES.names
PARALLEL_DISTURBANCE = R.PARALLEL_DISTURBANCE.names
GC_INTEGRAL_WEIGHT = R.GC_INTEGRAL_WEIGHT.names
ESTIMATOR_X0_SCALING = R.ESTIMATOR_X0_SCALING.names
PREP_MODES = R.PREP_MODES.names
VIEWPOINT_FROM = R.VIEWPOINT_FROM.names


@dataclass
class GainsConfig:
    """Table 4 (docs/MODEL.md §12b). Names follow the paper: k_x0 -> kx0, k_xdot0 -> kv0, ..."""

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

    name: ControllerName = ControllerName.dygc  # "dygc" (§8) | "gc" (§9) | "tilt_prioritized"
    allocation: Allocation = Allocation.yaw_last  # §16 reading (paper-literal: "clip"); Q13
    yaw_antiwindup: YawAntiwindup = YawAntiwindup.conditional  # §16 reading (paper-literal: "none"); Q26
    payload_att_gains: PayloadAttGains = (
        PayloadAttGains.inertia_scaled
    )  # Q1 reading (literal: "moment"); "per_axis": y gains / 10
    cable_ff: CableFF = (
        CableFF.fd
    )  # omega_d, omega_d' source (§5.6): filtered finite differences | "rot" | "zero"
    att_ff: AttFF = (
        AttFF.fd
    )  # b3d', b3d'', Omega_d, Omega_d' source (§8.1): filtered finite differences | "zero"
    tau_f: float = 0.1  # s, time constant of the filtered finite differences (Q3)
    accel_source: AccelSource = (
        AccelSource.pred
    )  # a_i (36), Q11: "pred" | "oracle" | "pred_dist" | "measured_fd"
    parallel_disturbance: ParallelDisturbance = (
        ParallelDisturbance.projected
    )  # Q8: q q^T Delta_xi in (26), (28) | "full"
    gc_integral_weight: GcIntegralWeight = (
        GcIntegralWeight.scalar
    )  # Q14: c = c_Ib (literal) | "separated": diag(c_Ib, c_Ib, c_Iy)
    estimator_x0_scaling: EstimatorX0Scaling = (
        EstimatorX0Scaling.over_m0
    )  # Q9: h_x0 / m0 in (43) | "times_m0"
    attitude_integral: AttitudeIntegral = AttitudeIntegral.euler  # (49), (54), (62): "euler" | "trapezoid"
    # the selected controller's own parameters (validated by its builder, registry.CONTROLLERS)
    params: dict[str, Any] = field(default_factory=dict)


@dataclass
class TrajectoryBaseConfig:
    """What every trajectory config has: ``kind`` selects its schema and builder
    (:func:`trajectory_schemas`, and ``cable_yaw.scenario.trajectories`` for the builders);
    ``name`` labels the run. A trajectory's own schema subclasses this one in its module of
    ``scenario/`` (the figure-eight's, the run's default, is :class:`TrajectoryConfig` here)."""

    kind: str = "figure_eight"
    name: str = "slow"
    # "module:Class.method" of the builder of the Trajectory (cable_yaw.scenario.trajectories);
    # imported lazily there, so that this module stays below scenario/
    builder: ClassVar[str] = ""

    @staticmethod
    def schema_for(data: Mapping[str, Any]) -> type:
        """The schema dataclass of a plain trajectory mapping (by its ``kind``; for ``from_dict``)."""
        return trajectory_schemas().get(data.get("kind", "figure_eight"), TrajectoryConfig)


@dataclass
class TrajectoryConfig(TrajectoryBaseConfig):
    """Figure-eight (56)/(57) with the preparatory phase of §11.3 (``traj=slow|fast|fast_feasible``)."""

    builder: ClassVar[str] = "cable_yaw.scenario.figure_eight:FigureEight.from_config"
    kind: str = "figure_eight"
    name: str = "slow"  # label: "slow" (56) | "fast" (57) | "fast_feasible"
    period: float = 20.0  # T, s (20 slow, 10 fast)
    amplitude_x: float = 3.0  # A, m
    amplitude_y: float = 4.0  # B, m
    altitude: float = 1.0  # h0, m (z = -h0, e3 down)
    prep: PrepMode = PrepMode.smooth  # §11.3: "smooth" (C^3, reading) | "literal" (uniform acceleration, C^1)
    ascent_time: float = 5.0  # s
    hover_time: float = 5.0  # s
    accel_time: float = 12.0  # T_a, s
    blend_time: float = 2.0  # T_b, s (smooth prep only)


@functools.cache
def trajectory_schemas() -> dict[str, type]:
    """``traj.kind`` -> schema dataclass of every declared trajectory (a module of ``scenario/``
    with ``TRAJECTORY = {"kind", "schema", "doc"}``, :func:`cable_yaw.registry.declared_trajectories`),
    imported on first use: the schema of a trajectory lives in its own module, which imports this
    one. Each schema's ``kind`` default must be its declared kind."""
    out: dict[str, type] = {}
    for kind, ref in R.declared_trajectories().items():
        module, _, name = ref.partition(":")
        schema = getattr(importlib.import_module(module), name, None)
        if not (isinstance(schema, type) and issubclass(schema, TrajectoryBaseConfig)) or schema.kind != kind:
            raise RuntimeError(f"{ref}: TRAJECTORY names no TrajectoryBaseConfig with kind = {kind!r}")
        out[kind] = schema
    return out


def __getattr__(name: str) -> Any:
    # TRAJECTORY_SCHEMAS is built on first access: its schemas live in the modules of scenario/,
    # which import this module
    if name == "TRAJECTORY_SCHEMAS":
        return trajectory_schemas()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


PAPER_VIEWPOINTS = ((-6.0, 0.0), (0.0, 2.0), (0.0, -2.0), (6.0, 0.0))  # n = 4 (Q19 assumption)
VIEWPOINT_RADIUS = 6.0  # m: the paper's outer viewpoints' distance from the origin


def default_viewpoints(n: int) -> list[list[float]]:
    """The default heading viewpoints V_i (n, 2), inertial x, y in m: n = 4 the paper's
    :data:`PAPER_VIEWPOINTS`; any other n evenly spread on the circle of radius
    :data:`VIEWPOINT_RADIUS` about the origin, V_i = r (cos t_i, sin t_i), t_i = pi + 2 pi i / n
    (quadrotor 1 looks towards -x, as with the paper's points), rounded to 1e-9 m."""
    if n == 4:
        return [list(p) for p in PAPER_VIEWPOINTS]
    t = [math.pi + 2.0 * math.pi * i / n for i in range(n)]
    # rounded to 1e-9 m so the logged config reads cleanly (cos(pi/2) is 6e-17, not 0)
    return [
        [round(VIEWPOINT_RADIUS * math.cos(a), 9) + 0.0, round(VIEWPOINT_RADIUS * math.sin(a), 9) + 0.0]
        for a in t
    ]


def _config_n(plant: PlantConfig) -> int | None:
    """The number of quadrotors a plant config asks for (as params.make_plant_params reads it),
    or None where it is not a valid count (the validation then names the field)."""
    n, rho = plant.n_quadrotors, plant.attachment_points
    if n is None:
        if rho is None:
            return 4
        return len(rho) if isinstance(rho, list | tuple) else None
    return n if isinstance(n, int) and not isinstance(n, bool) and n >= 1 else None


@dataclass
class HeadingConfig:
    """Heading commands b1d (§11.4): along the payload heading until the yaw switch, then toward
    each quadrotor's viewpoint."""

    # V_i (x, y) in m, inertial; one per quadrotor (Q19 assumption: Figure 5 is not available).
    # None: default_viewpoints(n) for the run's n (RunConfig fills it in, so the log holds the points)
    viewpoints: Any = None
    mode: HeadingMode = HeadingMode.viewpoint  # "viewpoint" (§11.4) | "fixed" (yaw held)
    fixed_yaw_deg: Any = None  # heading.mode=fixed: yaw (deg, inertial); None: the payload's initial heading
    viewpoint_from: ViewpointFrom = ViewpointFrom.actual  # Q20: quadrotor position used: "actual" | "desired"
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


# A draw spec (cable_yaw/distributions.py, docs/MODEL.md §18.1): a mapping
# {dist: fixed | normal | uniform | truncnormal | lognormal, mode: relative | absolute,
#  value (fixed) | mean, std (normal, lognormal) | low, high (uniform) | mean, std, low, high
#  (truncnormal)}; None: no offset (the base value itself).


@dataclass
class MismatchConfig:
    """The controller's model of the plant (issue 12, effect 3): each field None (the plant's
    value) or a draw spec (above). Relative draws scale the plant's value, absolute ones add to
    it (in the field's unit). Per-quadrotor fields draw one value per quadrotor."""

    seed: int = 0  # >= 0; each field draws from its own stream of this seed
    inertia_scaling: InertiaScaling = (
        InertiaScaling.together
    )  # "together" | "independent" (principal moments)
    payload_mass: Any = None  # m0, kg
    payload_inertia: Any = None  # J0: relative only
    quad_mass: Any = None  # m_i, kg, one draw per quadrotor
    quad_inertia: Any = None  # J_i: relative only, one draw per quadrotor
    attachment_points: Any = None  # rho_i: absolute only (m), one draw per component
    cable_length: Any = None  # l0, m
    cable_stiffness: Any = None  # k, N/m
    cable_damping: Any = None  # c, N s/m
    torque_coefficient: Any = None  # c_tau, m (the allocation's M3 column)
    rotor_time_constant: Any = None  # tau_m, s


@dataclass
class ActuatorsConfig:
    """The true rotors differ from what the allocation assumes (issue 12, effect 6): per-rotor
    draws (one per rotor, n x 4) of the thrust coefficient and the time constant, and thrust
    noise. The thrust coefficient is relative to the allocation's (the controller commands N)."""

    seed: int = 0  # >= 0
    thrust_coefficient: Any = None  # draw spec, relative only: produced thrust = (1 + x) x lagged command
    time_constant: Any = None  # draw spec on plant.rotor_time_constant (s), per rotor
    thrust_noise_std: float = 0.0  # N: std of the white thrust noise per rotor, held over each plant step


@dataclass
class WindConfig:
    """Mean wind + Dryden turbulence acting through quadratic drag (docs/MODEL.md §17; issue 12,
    effect 4). Off by default (``wind=none``); the air and drag constants are shared with
    ``downwash``. Frames: inertial, e3 down."""

    enabled: bool = False
    mean: Any = field(default_factory=lambda: [0.0, 0.0, 0.0])  # mean wind velocity, inertial m/s
    turbulence: Turbulence = Turbulence.none  # MIL-F-8785C class: none | light | moderate | severe
    w20: Any = None  # m/s >= 0, wind speed at 6.096 m (20 ft); None: the turbulence class's
    altitude: float = 1.0  # h, m above ground for the scale lengths (the figure-eight's h0)
    min_altitude: float = 3.048  # m: h is floored here (10 ft; L_w = h -> 0 at the ground, assumption)
    # airspeed V of the frozen-field forms: max(|mean| + vehicle_speed, min_airspeed) (assumption)
    vehicle_speed: float = 0.0  # m/s, a typical speed of the vehicle over the ground
    min_airspeed: float = 1.0  # m/s
    sigma: Any = None  # [sigma_u, sigma_v, sigma_w] m/s >= 0 overriding the MIL values; None: MIL
    scale_lengths: Any = None  # [L_u, L_v, L_w] m > 0 overriding the MIL values; None: MIL
    seed: int = 0  # of the white noise driving the forming filters (numpy PCG64)
    rho_air: float = 1.225  # kg/m^3, ISA sea level (ICAO Doc 7488)
    payload_cd: float = 2.05  # square-section bar, broadside (Hoerner 1965, Fluid-Dynamic Drag, 3-12)
    payload_length: float = 1.8  # m, the rod (2 x the outer attachment points' |y|; J0 of Table 3)
    payload_width: float = 0.2  # m, its square section (J0 of Table 3, top face at z = -0.1)
    quad_cd: float = 1.17  # flat plate normal to the flow (Hoerner 1965, 3-16)
    quad_area: float = 0.03  # m^2, equivalent flat-plate area of a 0.6 kg quadrotor (assumption)


@dataclass
class DownwashConfig:
    """Rotor downwash on the payload: a momentum-theory jet below each quadrotor (docs/MODEL.md
    §17.4; issue 12, effect 5). Off by default; uses wind.rho_air, wind.payload_cd, the rod's
    length and width from ``wind``."""

    enabled: bool = False
    rotor_radius: float = 0.0635  # m, 5-inch propellers (assumption; d = 0.15 m leaves room for 0.106)
    spread: float = 0.16  # d r / d z of the top-hat jet radius (Pope 2000: S = 0.094, x 1.70)


@dataclass
class DelayConfig:
    """Communication delays (``docs/MODEL.md`` §19.1), off by default: each a multiple of the plant
    step ``sim.integrator.step`` (s), >= 0; per link a scalar (every quadrotor) or a list of n."""

    command: Any = 0.0  # s: cooperative layer -> quadrotor i (u_i, b3d_i, b1c_i, R_d,i and their rates)
    payload_sensing: float = 0.0  # s: the payload state (x0, v0, R0, Omega0) -> cooperative layer
    cable_sensing: Any = 0.0  # s: cable i's state (q_i, omega_i, l_i) -> cooperative layer
    attitude_sensing: Any = 0.0  # s: quadrotor i's R_i, Omega_i -> its attitude layer (onboard: usually 0)
    # jitter J (s, multiple of the step, <= the link's delay): each read uses delay + j, j drawn per
    # read from the distribution below on the steps of [-J, J]
    command_jitter: Any = 0.0
    payload_sensing_jitter: float = 0.0
    cable_sensing_jitter: Any = 0.0
    attitude_sensing_jitter: Any = 0.0
    jitter_distribution: JitterDistribution = JitterDistribution.uniform  # "uniform" (discrete, on the steps)
    seed: int = 0  # of the jitter draws (a stream of its own: the sensing noise does not depend on it)


@dataclass
class SensingChannels:
    """One density per sensed quantity (``docs/MODEL.md`` §19.2); units per the field using it."""

    payload_position: float = 0.0  # noise m/sqrt(Hz); bias walk m/sqrt(s)
    payload_velocity: float = 0.0  # (m/s)/sqrt(Hz); (m/s)/sqrt(s)
    payload_attitude: float = 0.0  # rad/sqrt(Hz); rad/sqrt(s)  (R0 exp(hat(e)), body)
    payload_rate: float = 0.0  # (rad/s)/sqrt(Hz); (rad/s)/sqrt(s)  (Omega0, body)
    quad_attitude: float = 0.0  # rad/sqrt(Hz); rad/sqrt(s)  (R_i exp(hat(e)), body)
    quad_rate: float = 0.0  # (rad/s)/sqrt(Hz); (rad/s)/sqrt(s)  (Omega_i, body)
    cable_direction: float = 0.0  # rad/sqrt(Hz); rad/sqrt(s)  (q_i on S^2, tangent)
    cable_rate: float = 0.0  # (rad/s)/sqrt(Hz); (rad/s)/sqrt(s)  (omega_i, tangent)
    cable_length: float = 0.0  # m/sqrt(Hz); m/sqrt(s)


@dataclass
class SensingConfig:
    """Sensing errors (``docs/MODEL.md`` §19.2), off by default: what the controllers read is the
    (delayed) truth perturbed by white noise plus a random-walk bias per axis, drawn at every
    controller sample (period h gcd(coop_every, att_every)); each density >= 0."""

    seed: int = 0  # of the noise and bias draws
    noise_density: SensingChannels = field(default_factory=SensingChannels)  # white noise, unit/sqrt(Hz)
    bias_walk: SensingChannels = field(default_factory=SensingChannels)  # bias random walk, unit/sqrt(s)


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
    # What run.h5 holds (docs/RUNLOG.md, "Log forms"); the simulation and the metrics (computed
    # from the float64 samples at log_hz before anything is decimated or cast) do not depend on it.
    log: LogForm = LogForm.full  # "full" (every dataset at log_hz) | "summary" (sweeps: metrics' inputs)
    log_dtype: LogDtype = LogDtype.float64  # "float64" | "float32" (time and tau stay float64)
    summary_hz: float = 10.0  # samples per second of a summary log (divides log_hz)


@dataclass
class EvalConfig:
    window: Any = field(default_factory=lambda: [0.0, 150.0])  # [t_start, t_end] s after the yaw switch


@dataclass
class RunConfig:
    """The whole resolved configuration of one run (what Hydra composes from conf/)."""

    plant: PlantConfig = field(default_factory=PlantConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    gains: GainsConfig = field(default_factory=GainsConfig)
    traj: TrajectoryBaseConfig = field(default_factory=TrajectoryConfig)  # a TRAJECTORY_SCHEMAS class
    heading: HeadingConfig = field(default_factory=HeadingConfig)
    disturbance: DisturbanceConfig = field(default_factory=DisturbanceConfig)
    wind: WindConfig = field(default_factory=WindConfig)
    downwash: DownwashConfig = field(default_factory=DownwashConfig)
    mismatch: MismatchConfig = field(default_factory=MismatchConfig)
    actuators: ActuatorsConfig = field(default_factory=ActuatorsConfig)
    delay: DelayConfig = field(default_factory=DelayConfig)
    sensing: SensingConfig = field(default_factory=SensingConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    eval: EvalConfig = field(default_factory=EvalConfig)

    def __post_init__(self) -> None:
        # the default viewpoints for this run's n (n = 4: the paper's), so that the run and its
        # logged config hold the points it uses (a copy: the given HeadingConfig is not changed)
        if isinstance(self.heading, HeadingConfig) and self.heading.viewpoints is None:
            n = _config_n(self.plant) if isinstance(self.plant, PlantConfig) else None
            if n is not None:
                self.heading = dataclasses.replace(self.heading, viewpoints=default_viewpoints(n))


@functools.cache
def _nested_schemas(cls: type) -> dict[str, type]:
    """Field name -> schema dataclass, for the fields of ``cls`` that are schemas themselves."""
    hints = typing.get_type_hints(cls)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls) if dataclasses.is_dataclass(hints[f.name])}


def from_dict(cls: type, data: Mapping[str, Any], path: str = "") -> Any:
    """A schema dataclass built from a plain nested mapping of already validated values (what
    ``OmegaConf.to_container(cfg, resolve=True)`` gives for a composed config): nested schemas
    recursively, fields absent from ``data`` at their defaults. Keys the top-level schema does not
    have are kept as attributes (as ``OmegaConf.to_object`` does); a key a nested schema group
    does not have (``+gains.kbb=10``) raises :class:`~cable_yaw.validate.ParameterError`: it
    would be silently ignored and dropped from the log. A family of schemas (the trajectories)
    picks its member from the data (``schema_for``)."""
    if hasattr(cls, "schema_for"):  # a family of schemas (trajectories): pick the member
        cls = cls.schema_for(data)
    nested = _nested_schemas(cls)
    names = [f.name for f in dataclasses.fields(cls)]
    if path:
        refuse_unknown_keys(path, data, names)
    obj = cls(**{
        k: from_dict(nested[k], v, f"{path}.{k}" if path else k) if k in nested else v
        for k, v in data.items() if k in names
    })  # fmt: skip
    for k, v in data.items():
        if k not in names:
            setattr(obj, k, v)
    return obj


def refuse_unknown_keys(path: str, keys: Iterable[str], names: Sequence[str]) -> None:
    """Refuse a key the schema at ``path`` ('' for the top level) does not have (``+gains.kbb=10``,
    ``+foo=1``): the run would ignore it and the log would not show it. Raises
    :class:`~cable_yaw.validate.ParameterError`, one line naming the key and the schema's fields.
    The one check of both :func:`from_dict` (nested groups) and :func:`check_known_keys`."""
    for k in keys:
        if k not in names:
            key = str(k) if len(str(k)) <= 60 else f"{str(k)[:40]}... ({len(str(k))} characters, cut)"
            raise ParameterError(
                f"{path + '.' if path else ''}{key}: not a field of {path or 'the config'}"
                f" (fields: {', '.join(names)})"
            )


def check_known_keys(obj: Any, path: str = "") -> None:
    """:func:`refuse_unknown_keys` over a built config and its nested schemas: the keys a
    schema does not have are kept as attributes (:func:`from_dict`, ``OmegaConf.to_object``)."""
    names = [f.name for f in dataclasses.fields(obj)]
    refuse_unknown_keys(path, vars(obj), names)
    for name in names:
        value = getattr(obj, name)
        if dataclasses.is_dataclass(value):
            check_known_keys(value, f"{path}.{name}" if path else name)


def plain(value: Any) -> Any:
    """``value`` with every choice enum member replaced by its name, recursively (for YAML)."""
    if isinstance(value, enum.Enum):
        return value.value
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    return value
