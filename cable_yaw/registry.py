"""Registries of the configuration's choices: every option a config field can select is one
registered :class:`Option` with its config name, its kernel id and (for controllers) the
builder of its own parameters.

The structured-config schemas (:mod:`cable_yaw.config`) type each choice field with the
registry's :meth:`Registry.enum`, so Hydra/OmegaConf refuse an unknown name at compose time; the
parameter builders turn a name (or enum member) into the kernel id with :meth:`Registry.get`;
the kernels dispatch on those ids and every kernel that dispatches declares the ids it handles,
so a registered option without a kernel branch is refused before anything runs (tests loop
over every registry). Ids are fixed integers, never positions: appending, reordering or
removing an option does not change the meaning of another.

No numba, no Hydra here (this module sits below :mod:`cable_yaw.config`).
"""

from __future__ import annotations

import ast
import enum
import importlib
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple

from cable_yaw.validate import ParameterError


class Option(NamedTuple):
    """One selectable option: ``name`` (the config value), ``id`` (the kernel's integer),
    ``doc`` (one line) and ``builder`` (``"module:function"``, resolved lazily; controllers)."""

    name: str
    id: int
    doc: str = ""
    builder: str = ""

    def build(self) -> Callable[..., Any]:
        """The builder function (imported on first use, so this module stays import-light)."""
        module, _, attr = self.builder.partition(":")
        return getattr(importlib.import_module(module), attr)


class Registry:
    """The options of one config field (``field`` is its dotted config path)."""

    def __init__(self, field: str, enum_name: str) -> None:
        self.field = field
        self.enum_name = enum_name
        self._options: dict[str, Option] = {}
        self._enum: type[enum.StrEnum] | None = None

    def register(self, name: str, id: int, doc: str = "", builder: str = "") -> Option:
        """Add an option; a name or id used twice, or a registration after the schema's enum
        was built, is a programming error and fails at import."""
        if self._enum is not None:
            raise RuntimeError(f"{self.field}: {name!r} registered after the schema enum was built")
        if name in self._options or id in self.ids:
            raise RuntimeError(f"{self.field}: option {name!r} or id {id} registered twice")
        opt = Option(name, int(id), doc, builder)
        self._options[name] = opt
        return opt

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self._options)

    @property
    def ids(self) -> tuple[int, ...]:
        return tuple(o.id for o in self._options.values())

    @property
    def options(self) -> tuple[Option, ...]:
        return tuple(self._options.values())

    def id(self, name: str) -> int:
        """The kernel id of a registered name (for module-level kernel constants)."""
        return self._options[name].id

    def by_id(self, id: int) -> Option:
        """The option of a kernel id."""
        return next(o for o in self._options.values() if o.id == id)

    def get(self, value: Any, field: str | None = None) -> Option:
        """The option selected by ``value`` (a name or a member of :meth:`enum`); anything else
        raises :class:`ParameterError` naming the field and the allowed names."""
        name = value.value if isinstance(value, enum.Enum) else value
        if not isinstance(name, str) or name not in self._options:
            raise ParameterError(f"{field or self.field} = {name!r}: must be one of {', '.join(self.names)}")
        return self._options[name]

    @property
    def enum(self) -> type[enum.StrEnum]:
        """The schema type: a ``StrEnum`` whose member names and values are the option names."""
        if self._enum is None:
            self._enum = enum.StrEnum(self.enum_name, {n: n for n in self._options})
            self._enum.__module__ = "cable_yaw.config"
        return self._enum

    def __iter__(self):
        return iter(self._options.values())

    def __repr__(self) -> str:
        return f"Registry({self.field}: {', '.join(f'{o.name}={o.id}' for o in self)})"


ALL: dict[str, Registry] = {}


def registry(field: str, enum_name: str, *options: tuple) -> Registry:
    """A new registry for ``field`` with ``(name, id, doc[, builder])`` options."""
    r = Registry(field, enum_name)
    for o in options:
        r.register(*o)
    ALL[field] = r
    return r


# ---- plant and integrator --------------------------------------------------------------------
PLANT_MODELS = registry(
    "plant.model", "PlantModel",
    ("elastic_exact", 0, "Model A (§4.2): massless spring-damper cables, exact (reading)"),
    ("paper_rigid_coupled", 1, "Model B (§4.1): the paper's rigid-coupled equations"),
)  # fmt: skip
INTEGRATORS = registry(
    "sim.integrator.method", "IntegratorMethod",
    ("rkmk4", 0, "Munthe-Kaas RK4 on the groups"),
    ("rk4_projected", 1, "embedded RK4 + projection"),
)  # fmt: skip

# ---- controller -------------------------------------------------------------------------------
CONTROL_DIR = Path(__file__).resolve().parent / "control"


def declarations(folder: Path, marker: str) -> list[tuple[Path, dict]]:
    """``(file, dict)`` of every module ``folder/*.py`` that declares, at module level,
    ``MARKER = {...}`` (a literal dict), in file order. The files are read with :mod:`ast`, not
    imported, so that the schema (cable_yaw.config) is built without importing any numba code."""
    found = []
    declares = re.compile(rf"^{marker}\s*[:=]", re.M)
    for f in sorted(folder.glob("*.py")):
        text = f.read_text(encoding="utf-8")
        if not declares.search(text):  # parse only the declaring files (import time)
            continue
        for node in ast.parse(text, str(f)).body:
            target = node.targets if isinstance(node, ast.Assign) else [getattr(node, "target", None)]
            if not any(isinstance(t, ast.Name) and t.id == marker for t in target) or node.value is None:
                continue
            try:
                d = ast.literal_eval(node.value)
            except ValueError:
                d = None
            if not isinstance(d, dict):
                raise RuntimeError(f"{f}: {marker} must be a literal dict")
            found.append((f, d))
    return found


def declared_options(folder: Path, package: str, marker: str = "CONTROLLER") -> list[tuple]:
    """``(name, id, doc, builder)`` of every module ``folder/*.py`` that declares, at module level,
    ``MARKER = {"name": ..., "id": ..., "doc": ...}`` (a literal dict), sorted by id; the builder
    is that module's ``make_own_params``."""
    found = []
    for f, d in declarations(folder, marker):
        if not isinstance(d.get("name"), str) or type(d.get("id")) is not int:
            raise RuntimeError(f"{f}: {marker} must be a literal dict with a str 'name' and an int 'id'")
        found.append((d["name"], d["id"], str(d.get("doc", "")), f"{package}.{f.stem}:make_own_params"))
    return sorted(found, key=lambda o: o[1])


# Every module of control/ that declares CONTROLLER = {"name", "id", "doc"} is one (its kernel and
# its make_own_params, which returns ControlParams.own from the config's ``params`` mapping); the
# attitude layer dispatches on the id (control/attitude.py, DISPATCHED_CONTROLLERS).
CONTROLLERS = registry(
    "controller.name", "ControllerName", *declared_options(CONTROL_DIR, "cable_yaw.control")
)
ALLOCATIONS = registry(
    "controller.allocation", "Allocation",
    ("clip", 0, "per-rotor clipping to [0, f_max] (paper-literal)"),
    ("yaw_last", 1, "f, M1, M2 first, then the largest feasible M3 (§16 reading, Q13)"),
)  # fmt: skip
YAW_ANTIWINDUP = registry(
    "controller.yaw_antiwindup", "YawAntiwindup",
    ("none", 0, "paper-literal"),
    ("conditional", 1, "freeze the yaw integral while M3 is clipped (§16 reading, Q26)"),
)  # fmt: skip
PAYLOAD_ATT_GAINS = registry(
    "controller.payload_att_gains", "PayloadAttGains",
    ("inertia_scaled", 0, "M_fb = J0 (-kR e_R - kW e_W) (Q1 reading)"),
    ("moment", 1, "gains are moments (paper-literal)"),
    ("per_axis", 2, "inertia-scaled with the rod-axis gains / 10 (§14.2)"),
)  # fmt: skip
CABLE_FF = registry(
    "controller.cable_ff", "CableFF",
    ("fd", 0, "omega_d, omega_d' by filtered finite differences (§5.6)"),
    ("rot", 1, "from the payload's rotation rate"),
    ("zero", 2, "no feed-forward"),
)  # fmt: skip
ATT_FF = registry(
    "controller.att_ff", "AttFF",
    ("fd", 0, "b3d', b3d'', Omega_d, Omega_d' by filtered finite differences (§8.1)"),
    ("zero", 1, "no feed-forward"),
)  # fmt: skip
ACCEL_SOURCES = registry(
    "controller.accel_source", "AccelSource",
    ("pred", 0, "a_i (36) from the distributed forces (Q11 reading)"),
    ("oracle", 1, "the plant's accelerations of the last step"),
    ("pred_dist", 2, "the prediction with the disturbance estimates added (Q11)"),
    ("measured_fd", 3, "filtered finite differences of the measured v0, Omega0"),
)  # fmt: skip
PARALLEL_DISTURBANCE = registry(
    "controller.parallel_disturbance", "ParallelDisturbance",
    ("projected", 0, "q q^T Delta_xi in (26), (28) (Q8 reading)"),
    ("full", 1, "the full Delta_xi"),
)  # fmt: skip
GC_INTEGRAL_WEIGHT = registry(
    "controller.gc_integral_weight", "GcIntegralWeight",
    ("scalar", 0, "c = c_Ib (literal, Q14)"),
    ("separated", 1, "diag(c_Ib, c_Ib, c_Iy)"),
)  # fmt: skip
ESTIMATOR_X0_SCALING = registry(
    "controller.estimator_x0_scaling", "EstimatorX0Scaling",
    ("over_m0", 0, "h_x0 / m0 in (43) (Q9 reading)"),
    ("times_m0", 1, "h_x0 m0"),
)  # fmt: skip
ATTITUDE_INTEGRAL = registry(
    "controller.attitude_integral", "AttitudeIntegral",
    ("euler", 0, "forward Euler of the attitude integrals (49), (54), (62)"),
    ("trapezoid", 1, "trapezoidal rule (the mean of the last and the current integrand)"),
)  # fmt: skip

# ---- scenario ---------------------------------------------------------------------------------
SCENARIO_DIR = Path(__file__).resolve().parent / "scenario"


def declared_trajectories(folder: Path = SCENARIO_DIR, package: str = "cable_yaw.scenario") -> dict[str, str]:
    """``kind -> "module:Schema"`` of every module ``folder/*.py`` that declares, at module level,
    ``TRAJECTORY = {"kind": ..., "schema": ..., "doc": ...}``: ``kind`` is the value of
    ``traj.kind`` that selects it, ``schema`` the name of its config dataclass in that module
    (a :class:`cable_yaw.config.TrajectoryBaseConfig` that names its builder); in file order.
    The schemas themselves are imported on first use (:func:`cable_yaw.config.trajectory_schemas`)."""
    found: dict[str, str] = {}
    for f, d in declarations(folder, "TRAJECTORY"):
        kind, schema = d.get("kind"), d.get("schema")
        if not isinstance(kind, str) or not isinstance(schema, str):
            raise RuntimeError(f"{f}: TRAJECTORY must be a literal dict with a str 'kind' and 'schema'")
        if kind in found:
            raise RuntimeError(f"{f}: trajectory kind {kind!r} declared twice")
        found[kind] = f"{package}.{f.stem}:{schema}"
    return found


PREP_MODES = registry(
    "traj.prep", "PrepMode",
    ("smooth", 0, "C^3 preparatory phase (§11.3 reading)"),
    ("literal", 1, "uniform acceleration, C^1 (paper-literal)"),
)  # fmt: skip
HEADING_MODES = registry(
    "heading.mode", "HeadingMode",
    ("viewpoint", 0, "payload heading until the yaw switch, then toward each viewpoint (§11.4)"),
    ("fixed", 1, "yaw held at heading.fixed_yaw_deg, or the payload's initial heading"),
)  # fmt: skip
VIEWPOINT_FROM = registry(
    "heading.viewpoint_from", "ViewpointFrom",
    ("actual", 0, "the actual quadrotor position (Q20 reading)"),
    ("desired", 1, "the desired quadrotor position"),
)  # fmt: skip

# ---- robustness effects (issue 12): wind and turbulence ----------------------------------------
TURBULENCE = registry(
    "wind.turbulence", "Turbulence",
    ("none", 0, "no turbulence: the mean wind only"),
    ("light", 1, "MIL-F-8785C low altitude, W20 = 15 kt (7.72 m/s)"),
    ("moderate", 2, "MIL-F-8785C low altitude, W20 = 30 kt (15.43 m/s)"),
    ("severe", 3, "MIL-F-8785C low altitude, W20 = 45 kt (23.15 m/s)"),
)  # fmt: skip
# ---- robustness: the controller's model and the true rotors (issue 12; cable_yaw/distributions.py)
# the keys of a draw spec mapping (not schema fields, so not in ALL: validated by distributions.parse)
DISTRIBUTIONS = Registry("mismatch.*.dist", "Distribution")
for _o in (
    ("fixed", 0, "a fixed offset: value"),
    ("normal", 1, "normal(mean, std); mean - 4 std must stay inside the allowed range"),
    ("uniform", 2, "uniform on [low, high]"),
    ("truncnormal", 3, "normal(mean, std) truncated to [low, high]"),
    ("lognormal", 4, "relative only: the factor exp(normal(mean, std)) (always positive)"),
):
    DISTRIBUTIONS.register(*_o)
OFFSET_MODES = Registry("mismatch.*.mode", "OffsetMode")
for _o in (
    ("relative", 0, "value = base (1 + x) (lognormal: base exp(x))"),
    ("absolute", 1, "value = base + x, in the parameter's own unit"),
):
    OFFSET_MODES.register(*_o)
INERTIA_SCALING = registry(
    "mismatch.inertia_scaling", "InertiaScaling",
    ("together", 0, "one relative draw scales all principal moments of an inertia (shape kept)"),
    ("independent", 1, "each principal moment drawn on its own (principal axes kept)"),
)  # fmt: skip

# ---- run log (sim.log, sim.log_dtype): what run.h5 holds; no kernel sees these ----------------
LOG_FORMS = registry(
    "sim.log", "LogForm",
    ("full", 0, "every dataset of the log schema at sim.log_hz (docs/RUNLOG.md)"),
    ("summary", 1, "the metrics' inputs at sim.summary_hz and the full-rate metrics (sweeps)"),
)  # fmt: skip
LOG_DTYPES = registry(
    "sim.log_dtype", "LogDtype",
    ("float64", 0, "datasets stored as float64"),
    ("float32", 1, "datasets stored as float32 (time and tau stay float64); metrics from float64"),
)  # fmt: skip

# ---- effects (delay, sensing): docs/MODEL.md §19 ----------------------------------------------
JITTER_DISTRIBUTIONS = registry(
    "delay.jitter_distribution", "JitterDistribution",
    ("uniform", 0, "each read's extra delay uniform on the steps of [-J, J] (mean 0, variance J(J+h)/3)"),
)  # fmt: skip

# --------------------------------------------------------------------------------------------
# The attitude layer's controller dispatch, as source text (written and imported by
# cable_yaw/control/dispatch.py; hashed by cable_yaw/_jit.py)
# --------------------------------------------------------------------------------------------

KERNEL = "attitude_moment"


def has_kernel(option: Option) -> bool:
    """Whether the module of a registered controller defines :data:`KERNEL` at module level
    (read with :mod:`ast`, like the registry, without importing it)."""
    module = option.builder.partition(":")[0]
    f = CONTROL_DIR / f"{module.rpartition('.')[2]}.py"
    if not module.startswith("cable_yaw.control.") or not f.is_file():
        return False
    tree = ast.parse(f.read_text(encoding="utf-8"), str(f))
    return any(isinstance(node, ast.FunctionDef) and node.name == KERNEL for node in tree.body)


def dispatched(options: tuple[Option, ...] | None = None) -> tuple[Option, ...]:
    """The registered controllers that get a branch (they define :data:`KERNEL`), by id."""
    opts = CONTROLLERS.options if options is None else options
    return tuple(sorted((o for o in opts if has_kernel(o)), key=lambda o: o.id))


def dispatch_source(options: tuple[Option, ...] | None = None) -> str:
    """The text of the generated dispatch module: ``controller_moment(i, R, W, J, Rd, eI, CS, C)``
    -> (known, M, rate), one ``if`` per dispatched controller; an id without a branch returns
    known = False and NaN (the attitude layer then gives NaN commands, never another law)."""
    opts = dispatched(options)
    lines = [
        '"""Generated by cable_yaw/control/dispatch.py from the registered controllers; do not edit."""',
        "",
        "import math",
        "",
        "from cable_yaw._jit import jit",
    ]
    lines += [f"from {o.builder.partition(':')[0]} import {KERNEL} as _{o.name}" for o in opts]
    lines += [
        "",
        f"DISPATCHED_CONTROLLERS = ({''.join(f'{o.id}, ' for o in opts).rstrip()})",
        "",
        "",
        '@jit(inline="always")',
        "def controller_moment(i, R, W, J, Rd, eI, CS, C):",
        '    """(known, M, rate) of the controller with id C.controller for quadrotor i."""',
    ]
    for k, o in enumerate(opts):
        lines += [
            f"    {'if' if k == 0 else 'elif'} C.controller == {o.id}:  # {o.name}",
            f"        M, rate = _{o.name}(i, R, W, J, Rd, eI, CS, C)",
            "        return True, M, rate",
        ]
    lines += [
        "    nan = (math.nan, math.nan, math.nan)",
        "    return False, nan, nan",
        "",
    ]
    return "\n".join(lines)
