"""The layout of the run log ``run.h5`` (schema ``cable-yaw/1``): its datasets (:data:`SCHEMA`), its
root attributes (:data:`ROOT_ATTRIBUTES`), its forms, and the units table of the docs
(:func:`schema_markdown`). The one home of the layout: the writer, the reader and their validation
(:mod:`cable_yaw.io.runlog`) and the log buffers of the loop are all driven by it. See
docs/RUNLOG.md for the contract.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

SCHEMA_ID = "cable-yaw/1"
STATUSES = ("completed", "diverged", "interrupted")
RESULT_STATUSES = ("completed", "diverged")  # what a finished run is; anything else runs again
FRAMES = ("inertial", "body", "none")


@dataclass(frozen=True)
class DatasetSpec:
    """One dataset of the log.

    ``shape`` is a pattern: ``"N"`` (samples), ``"n"`` (quadrotors) or a fixed int per axis.
    """

    path: str
    shape: tuple[str | int, ...]
    units: str
    frame: str
    description: str

    def expected_shape(self, N: int, n: int) -> tuple[int, ...]:
        """The concrete shape for N samples and n quadrotors."""
        return tuple(N if d == "N" else n if d == "n" else int(d) for d in self.shape)

    @property
    def shape_text(self) -> str:
        """The pattern as text, e.g. ``(N, n, 3)``."""
        return "(" + ", ".join(str(d) for d in self.shape) + ("," if len(self.shape) == 1 else "") + ")"


def _d(path: str, shape: tuple[str | int, ...], units: str, frame: str, description: str) -> DatasetSpec:
    return DatasetSpec(path, shape, units, frame, description)


N3, N33, Nn, Nn3, Nn33 = ("N", 3), ("N", 3, 3), ("N", "n"), ("N", "n", 3), ("N", "n", 3, 3)

#: Every dataset of ``cable-yaw/1``, in file order.
SCHEMA: tuple[DatasetSpec, ...] = (
    _d("time", ("N",), "s", "none", "t: time from the yaw switch (t = 0 at the start of lap 2; < 0 before)"),
    _d("tau", ("N",), "s", "none", "tau: simulation time since the start of the takeoff phase"),
    # payload
    _d("payload/position", N3, "m", "inertial", "x0: payload position"),
    _d("payload/velocity", N3, "m/s", "inertial", "v0: payload velocity"),
    _d("payload/angular_velocity", N3, "rad/s", "body", "Omega0: payload angular velocity"),
    _d("payload/attitude", N33, "1", "inertial", "R0: payload attitude (body -> inertial)"),
    _d("payload/position_desired", N3, "m", "inertial", "x0d: desired payload position"),
    _d("payload/velocity_desired", N3, "m/s", "inertial", "v0d: desired payload velocity"),
    _d("payload/attitude_desired", N33, "1", "inertial", "R0d: desired payload attitude"),
    _d("payload/force_desired", N3, "N", "inertial", "F_d: desired resultant force on the payload (26)"),
    _d("payload/moment_desired", N3, "N m", "body", "M_d: desired resultant moment on the payload (28)"),
    # cables
    _d("cables/direction", Nn3, "1", "inertial", "q_i: unit vector from quadrotor i to its attachment point"),
    _d("cables/angular_velocity", Nn3, "rad/s", "inertial", "omega_i: cable angular velocity"),
    _d("cables/direction_desired", Nn3, "1", "inertial", "q_d,i: desired cable direction"),
    _d("cables/length", Nn, "m", "none", "l_i: cable length"),
    _d("cables/length_rate", Nn, "m/s", "none", "l_i dot: cable length rate"),
    _d("cables/tension", Nn, "N", "none", "T_i: cable tension (> 0 taut; force on the payload -T_i q_i)"),
    # quadrotors
    _d("quadrotors/position", Nn3, "m", "inertial", "x_i: quadrotor position"),
    _d("quadrotors/velocity", Nn3, "m/s", "inertial", "v_i: quadrotor velocity"),
    _d("quadrotors/attitude", Nn33, "1", "inertial", "R_i: quadrotor attitude (body->inertial)"),
    _d("quadrotors/attitude_desired", Nn33, "1", "inertial", "R_d,i = [b1c, b3d x b1c, b3d] (42)"),
    _d("quadrotors/angular_velocity", Nn3, "rad/s", "body", "Omega_i: quadrotor angular velocity"),
    _d("quadrotors/force_command", Nn3, "N", "inertial", "u_i: commanded thrust force vector"),
    _d("quadrotors/heading_command", Nn3, "1", "inertial", "b1d,i: heading command (unit vector)"),
    _d("quadrotors/thrust", Nn, "N", "none", "f_i: total thrust applied by the rotors (along -b3)"),
    _d("quadrotors/moment", Nn3, "N m", "body", "M_i: moment applied by the rotors"),
    _d("quadrotors/moment_command", Nn3, "N m", "body", "M_cmd,i: commanded moment (attitude layer)"),
    _d("quadrotors/rotor_thrust", ("N", "n", 4), "N", "none", "f_i,j: actual rotor thrusts"),
    _d("quadrotors/rotor_thrust_command", ("N", "n", 4), "N", "none", "f_cmd,i,j: rotor thrust commands"),
    # disturbances applied by the plant (59)
    _d("disturbances/payload_force", N3, "N", "inertial", "Delta_x0: disturbance force on the payload"),
    _d("disturbances/payload_moment", N3, "N m", "body", "Delta_R0: disturbance moment on the payload"),
    _d("disturbances/quadrotor_force", Nn3, "N", "inertial", "Delta_xi: disturbance force on quadrotor i"),
    _d("disturbances/quadrotor_moment", Nn3, "N m", "body", "Delta_Ri: disturbance moment on quadrotor i"),
    # estimator states (§7)
    _d("estimates/payload_force", N3, "N", "inertial", "bar Delta_x0: estimated payload disturbance force"),
    _d("estimates/payload_moment", N3, "N m", "body", "bar Delta_R0: estimated payload disturbance moment"),
    _d("estimates/quadrotor_force", Nn3, "N", "inertial", "bar Delta_xi: estimated quadrotor disturbance"),
    # errors (§13 (64), (65)); built by cable_yaw.analysis.errors.compute_errors
    _d("errors/payload_position", N3, "m", "inertial", "e_x0 = x0 - x0d"),
    _d("errors/payload_tilt", ("N",), "rad", "none", "arccos(clip(R0d e3 . R0 e3)) (64)"),
    _d("errors/payload_heading", ("N",), "rad", "none", "arccos(clip(R0d e1 . R0 e1)) (64)"),
    _d("errors/quadrotor_tilt", Nn, "rad", "none", "arccos(clip(b3d . b3)), b3d = R_d,i e3 (64)"),
    _d("errors/quadrotor_heading", Nn, "rad", "none", "arccos(clip(b1c . b1)), b1c = R_d,i e1 (64)"),
    _d("errors/cable_swing", Nn, "rad", "none", "alpha_i = arccos(clip(q_i . e3)) (65)"),
)
#: Datasets present only when the effect that writes them is on (issue 12; absent from default
#: logs and from every summary log); validated like the others when present. Each effect appends
#: its own block.
OPTIONAL_SCHEMA: tuple[DatasetSpec, ...] = (
    # wind (docs/MODEL.md §17): the held wind and the quadratic drag at the sample's state
    _d("wind/velocity", N3, "m/s", "inertial", "wind velocity at the payload (held over the plant step)"),
    _d("wind/payload_drag", N3, "N", "inertial", "crossflow drag of the wind on the payload (W2)"),
    _d("wind/quadrotor_drag", Nn3, "N", "inertial", "drag of the wind on quadrotor i (W3)"),
    # rotor downwash on the rod (docs/MODEL.md §17.4)
    _d("downwash/payload_force", N3, "N", "inertial", "force of the rotor jets on the payload (D6)"),
    _d(
        "downwash/payload_moment",
        N3,
        "N m",
        "body",
        "moment of the rotor jets about the payload's centre (D6)",
    ),
    # delays and sensing errors (docs/MODEL.md §19): measured/* (and delays/*_sensing) with a sensing
    # delay or sensing errors, received/* (and delays/command) with a command delay
    _d(
        "measured/payload_position",
        N3,
        "m",
        "inertial",
        "x0 as the controllers read it (delayed, with errors)",
    ),
    _d("measured/payload_velocity", N3, "m/s", "inertial", "v0 as the controllers read it"),
    _d("measured/payload_angular_velocity", N3, "rad/s", "body", "Omega0 as the controllers read it"),
    _d("measured/payload_attitude", N33, "1", "inertial", "R0 as the controllers read it (a rotation)"),
    _d("measured/cable_direction", Nn3, "1", "inertial", "q_i as the controllers read it (unit vector)"),
    _d("measured/cable_angular_velocity", Nn3, "rad/s", "inertial", "omega_i as the controllers read it"),
    _d("measured/cable_length", Nn, "m", "none", "l_i as the controllers read it"),
    _d("measured/quadrotor_attitude", Nn33, "1", "inertial", "R_i as the controllers read it (a rotation)"),
    _d("measured/quadrotor_angular_velocity", Nn3, "rad/s", "body", "Omega_i as the controllers read it"),
    _d("delays/payload_sensing", ("N",), "s", "none", "delay of the payload state read last (0 without)"),
    _d("delays/cable_sensing", Nn, "s", "none", "delay of cable i's state read last"),
    _d("delays/attitude_sensing", Nn, "s", "none", "delay of quadrotor i's R_i, Omega_i read last"),
    _d("received/force_command", Nn3, "N", "inertial", "u_i as quadrotor i received it (delayed)"),
    _d("received/attitude_desired", Nn33, "1", "inertial", "R_d,i as quadrotor i received it"),
    _d("delays/command", Nn, "s", "none", "delay of the command quadrotor i received last"),
)
OPTIONAL_PATHS: frozenset[str] = frozenset(s.path for s in OPTIONAL_SCHEMA)
ALL_SCHEMA: tuple[DatasetSpec, ...] = (*SCHEMA, *OPTIONAL_SCHEMA)
SCHEMA_BY_PATH: dict[str, DatasetSpec] = {s.path: s for s in ALL_SCHEMA}
ERROR_PATHS: tuple[str, ...] = tuple(s.path for s in SCHEMA if s.path.startswith("errors/"))

#: The log forms (``sim.log``): ``full`` holds every dataset of :data:`SCHEMA`; ``summary`` only
#: :data:`SUMMARY_PATHS` (the time axes and what cable_yaw.analysis.metrics.compute_metrics reads),
#: decimated, with the metrics of the full-rate samples as the root attribute ``metrics``.
LOG_FORMS = ("full", "summary")
#: The storage types (``sim.log_dtype``); :data:`TIME_PATHS` are float64 in every log.
LOG_DTYPES = ("float64", "float32")
TIME_PATHS = ("time", "tau")
SUMMARY_PATHS: tuple[str, ...] = (
    "time", "tau", "cables/tension", "quadrotors/rotor_thrust_command", *ERROR_PATHS,
)  # fmt: skip
FORM_PATHS: dict[str, tuple[str, ...]] = {"full": tuple(s.path for s in SCHEMA), "summary": SUMMARY_PATHS}
#: the optional datasets each form may hold (a summary log none)
FORM_OPTIONAL_PATHS: dict[str, tuple[str, ...]] = {
    "full": tuple(s.path for s in OPTIONAL_SCHEMA),
    "summary": (),
}


def form_holds(path: str, form: str) -> bool:
    """Whether a log of the form ``form`` may hold the dataset ``path`` (an optional dataset only
    a full log, and there only when its effect was on)."""
    return path in FORM_PATHS[form] or path in FORM_OPTIONAL_PATHS[form]


def stores_metrics(log_form: str, log_dtype: str) -> bool:
    """Whether a log of this form and dtype carries the root attribute ``metrics``: exactly when
    its samples cannot reproduce the run's metrics bit for bit (decimated, or cast to float32)."""
    return log_form != "full" or log_dtype != "float64"


@dataclass(frozen=True)
class AttrSpec:
    """One root attribute: name, kind (``str``, ``int``, ``float``, ``yaml``, ``json_list``, or an
    array shape pattern over ``n``), units and description."""

    name: str
    kind: str | tuple[str | int, ...]
    units: str
    description: str


#: The root attributes of ``cable-yaw/1``, in file order.
ROOT_ATTRIBUTES: tuple[AttrSpec, ...] = (
    AttrSpec("schema", "str", "", f'"{SCHEMA_ID}"'),
    AttrSpec("cable_yaw_version", "str", "", "package version that wrote the file"),
    AttrSpec("git_commit", "str", "", "source commit (may carry a -dirty suffix, or 'unknown')"),
    AttrSpec("created", "str", "", "UTC creation time, ISO 8601"),
    AttrSpec("config", "yaml", "", "the resolved run configuration as YAML text (a mapping)"),
    AttrSpec("overrides", "json_list", "", "the command-line overrides as a JSON list of strings"),
    AttrSpec("controller", "str", "", "attitude controller name (e.g. dygc, gc)"),
    AttrSpec("traj", "str", "", "trajectory name (e.g. slow, fast)"),
    AttrSpec("status", "str", "", "completed | diverged | interrupted"),
    AttrSpec("status_reason", "str", "", "why the run ended (free text)"),
    AttrSpec("status_time", "float", "s", "t at which the run ended"),
    AttrSpec("n_quadrotors", "int", "", "n"),
    AttrSpec("attachment_points", ("n", 3), "m", "rho_i in the payload body frame"),
    AttrSpec("masses", ("n+1",), "kg", "[m0, m1, ..., mn]"),
    AttrSpec("inertias", ("n+1", 3, 3), "kg m^2", "[J0, J1, ..., Jn], each in its own body frame"),
)
#: Root attributes that describe the log's form (docs/RUNLOG.md, "Log forms"). Every log this
#: version writes has ``log_form``, ``log_dtype`` and ``sample_hz``; a log without them (written
#: before) is a full float64 log; ``metrics`` is present exactly in a summary log.
OPTIONAL_ROOT_ATTRIBUTES: tuple[AttrSpec, ...] = (
    AttrSpec("log_form", "str", "", "full | summary (absent: full)"),
    AttrSpec("log_dtype", "str", "", "float64 | float32: the datasets but time, tau (absent: float64)"),
    AttrSpec("sample_hz", "float", "Hz", "samples per second of the stored datasets"),
    AttrSpec("metrics", "json_dict", "",
             "summary or float32 logs: the run's metrics (JSON), from the float64 samples at sim.log_hz"),
    AttrSpec("controller_model", "json_dict", "SI",
             "runs with a model mismatch: the controller's model values (JSON; docs/MODEL.md)"),
    AttrSpec("actuators", "json_dict", "SI",
             "runs with actuator errors: per-rotor thrust gains, time constants (s), noise std (N)"),
)  # fmt: skip
ALL_ROOT_ATTRIBUTES = (*ROOT_ATTRIBUTES, *OPTIONAL_ROOT_ATTRIBUTES)
ROOT_ATTRIBUTES_BY_NAME: dict[str, AttrSpec] = {a.name: a for a in ALL_ROOT_ATTRIBUTES}


def _markdown_table(specs: Sequence[DatasetSpec]) -> list[str]:
    rows = ["| dataset | shape | units | frame | meaning |", "|---|---|---|---|---|"]
    return rows + [
        f"| `/{s.path}` | {s.shape_text} | {s.units} | {s.frame} | {s.description} |" for s in specs
    ]


def schema_markdown(specs: Sequence[DatasetSpec] | None = None) -> str:
    """The datasets of ``specs`` as a Markdown table (path, shape, units, frame, meaning); by
    default those of :data:`SCHEMA`, then those of :data:`OPTIONAL_SCHEMA` as a second one (the
    end of docs/RUNLOG.md)."""
    if specs is not None:
        return "\n".join(_markdown_table(specs)) + "\n"
    rows = _markdown_table(SCHEMA)
    rows += [
        "",
        "### Optional datasets (effects, `docs/MODEL.md` §17, §19)",
        "",
        "Present in a full log exactly when their effect was on (never in a summary log).",
        "",
    ]
    rows += _markdown_table(OPTIONAL_SCHEMA)
    return "\n".join(rows) + "\n"
