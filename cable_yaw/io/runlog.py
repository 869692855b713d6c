"""The HDF5 run log ``run.h5`` (schema ``cable-yaw/1``): a contract read by outside tools.

One file per run, sampled at the log rate. Sample k is the state at t_k together with the forces
and moments the plant applies at t_k. N = number of samples, n = number of quadrotors.
SI units and radians throughout; vectors are in the inertial frame (e3 points **down**) unless a
dataset's ``frame`` attribute says ``body`` (the body frame of the rigid body the dataset belongs
to). Attitudes R map body -> inertial; their columns are the body axes b1, b2, b3 in inertial
coordinates. Every dataset carries the string attributes ``units``, ``frame`` (``inertial``,
``body`` or ``none`` for scalars) and ``description``.

:data:`SCHEMA` (datasets) and :data:`ROOT_ATTRIBUTES` (root attributes) are the one home of the
layout: the writer, the reader, the validation and :func:`schema_markdown` (the units table of the
docs) are all driven by them.

Public API: :func:`write_run`, :func:`load_run` / :class:`RunLog`, :func:`compute_errors`,
:func:`write_json_atomic`, :class:`RunLogError`.
"""

from __future__ import annotations

import enum
import json
import math
import os
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import yaml

SCHEMA_ID = "cable-yaw/1"
STATUSES = ("completed", "diverged", "interrupted")
FRAMES = ("inertial", "body", "none")
# HDF5 >= 1.8 file-format objects: readable by every current HDF5 tool, no object timestamps.
_LIBVER = ("v108", "v108")


class RunLogError(ValueError):
    """An invalid, missing or unreadable run log (the message is one line)."""


_YAML_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml when present: ~10x faster


class _YAML_DUMPER(getattr(yaml, "CSafeDumper", yaml.SafeDumper)):  # noqa: N801
    """The safe dumper, writing a config choice (an enum member, cable_yaw.registry) as its
    plain name: the log's config stores strings."""


_YAML_DUMPER.add_multi_representer(enum.Enum, lambda d, v: d.represent_str(str(v.value)))


def yaml_load(text: str) -> Any:
    """Safe YAML parsing (the one place the project reads YAML text)."""
    return yaml.load(text, Loader=_YAML_LOADER)


def yaml_dump(obj: Any) -> str:
    """Safe YAML text, keys in insertion order (the one place the project writes YAML)."""
    return yaml.dump(obj, Dumper=_YAML_DUMPER, sort_keys=False, default_flow_style=None, allow_unicode=True)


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
    # errors (§13 (64), (65)); built by compute_errors
    _d("errors/payload_position", N3, "m", "inertial", "e_x0 = x0 - x0d"),
    _d("errors/payload_tilt", ("N",), "rad", "none", "arccos(clip(R0d e3 . R0 e3)) (64)"),
    _d("errors/payload_heading", ("N",), "rad", "none", "arccos(clip(R0d e1 . R0 e1)) (64)"),
    _d("errors/quadrotor_tilt", Nn, "rad", "none", "arccos(clip(b3d . b3)), b3d = R_d,i e3 (64)"),
    _d("errors/quadrotor_heading", Nn, "rad", "none", "arccos(clip(b1c . b1)), b1c = R_d,i e1 (64)"),
    _d("errors/cable_swing", Nn, "rad", "none", "alpha_i = arccos(clip(q_i . e3)) (65)"),
)
#: Datasets a full log holds only when an effect that is off by default was on (docs/MODEL.md §17):
#: ``measured/*`` (and ``delays/*_sensing``) with a sensing delay or sensing errors, ``received/*``
#: (and ``delays/command``) with a command delay. A summary log never holds them.
OPTIONAL_SCHEMA: tuple[DatasetSpec, ...] = (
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
)  # fmt: skip
ALL_ROOT_ATTRIBUTES = (*ROOT_ATTRIBUTES, *OPTIONAL_ROOT_ATTRIBUTES)
ROOT_ATTRIBUTES_BY_NAME: dict[str, AttrSpec] = {a.name: a for a in ALL_ROOT_ATTRIBUTES}


def _markdown_table(specs: Sequence[DatasetSpec]) -> list[str]:
    rows = ["| dataset | shape | units | frame | meaning |", "|---|---|---|---|---|"]
    return rows + [
        f"| `/{s.path}` | {s.shape_text} | {s.units} | {s.frame} | {s.description} |" for s in specs
    ]


def schema_markdown() -> str:
    """The datasets of :data:`SCHEMA` as a Markdown table (path, shape, units, frame, meaning),
    then those of :data:`OPTIONAL_SCHEMA` as a second one."""
    rows = _markdown_table(SCHEMA)
    rows += [
        "",
        "### Optional datasets (effects, `docs/MODEL.md` §17)",
        "",
        "Present in a full log exactly when their effect was on (never in a summary log).",
        "",
    ]
    rows += _markdown_table(OPTIONAL_SCHEMA)
    return "\n".join(rows) + "\n"


def form_holds(path: str, form: str) -> bool:
    """Whether a log of the form ``form`` may hold the dataset ``path`` (the optional datasets
    only a full log, and there only when their effect was on)."""
    return path in FORM_PATHS[form] or (form == "full" and path in OPTIONAL_PATHS)


# --------------------------------------------------------------------------------------------
# Errors (§13 (64), (65))
# --------------------------------------------------------------------------------------------


def _angle_between_columns(R_des: np.ndarray, R: np.ndarray, col: int) -> np.ndarray:
    """arccos(clip(R_des[..., :, col] . R[..., :, col], -1, 1)), rad; shapes (..., 3, 3) -> (...)."""
    dot = np.einsum("...i,...i->...", R_des[..., :, col], R[..., :, col])
    return np.arccos(np.clip(dot, -1.0, 1.0))


def compute_errors(datasets: Mapping[str, Any]) -> dict[str, np.ndarray]:
    """Build the ``errors/*`` arrays of §13 from the other datasets.

    Uses ``payload/position``, ``payload/position_desired`` (N, 3) m inertial,
    ``payload/attitude``, ``payload/attitude_desired`` (N, 3, 3), ``quadrotors/attitude``,
    ``quadrotors/attitude_desired`` (N, n, 3, 3) and ``cables/direction`` (N, n, 3) inertial.
    Returns float64 arrays keyed by schema path: ``errors/payload_position`` (N, 3) m
    (x0 − x0d); ``errors/payload_tilt``, ``errors/payload_heading`` (N,) rad;
    ``errors/quadrotor_tilt``, ``errors/quadrotor_heading``, ``errors/cable_swing`` (N, n) rad.
    Tilt = arccos(clip(b3d·b3)), heading = arccos(clip(b1c·b1)) with b3d, b1c the 3rd and 1st
    columns of the desired attitude and b3, b1 those of the attitude (64); cable swing
    α_i = arccos(clip(q_i·e3)) with e3 = [0, 0, 1] pointing down (65).
    """

    def get(name: str) -> np.ndarray:
        for key in (name, "/" + name):
            if key in datasets:
                return np.asarray(datasets[key], dtype=np.float64)
        raise RunLogError(f"compute_errors: dataset '{name}' is missing")

    R0, R0d = get("payload/attitude"), get("payload/attitude_desired")
    R, Rd = get("quadrotors/attitude"), get("quadrotors/attitude_desired")
    q = get("cables/direction")
    return {
        "errors/payload_position": get("payload/position") - get("payload/position_desired"),
        "errors/payload_tilt": _angle_between_columns(R0d, R0, 2),
        "errors/payload_heading": _angle_between_columns(R0d, R0, 0),
        "errors/quadrotor_tilt": _angle_between_columns(Rd, R, 2),
        "errors/quadrotor_heading": _angle_between_columns(Rd, R, 0),
        "errors/cable_swing": np.arccos(np.clip(q[..., 2], -1.0, 1.0)),
    }


# --------------------------------------------------------------------------------------------
# Validation (shared by the writer and the reader)
# --------------------------------------------------------------------------------------------


def _plain(obj: Any) -> Any:
    """Nested numpy/tuple data -> plain Python (dict, list, float, int, bool, str, None)."""
    if isinstance(obj, Mapping):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, Sequence) and not isinstance(obj, str | bytes):  # list, tuple, ListConfig
        return [_plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _plain(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    return obj


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _check_str(name: str, value: Any) -> str:
    if isinstance(value, bytes):
        value = value.decode("utf-8")
    if not isinstance(value, str):
        raise RunLogError(f"root attribute '{name}' must be a string, got {type(value).__name__}")
    return value


def _check_array_attr(name: str, value: Any, shape: tuple[int, ...]) -> np.ndarray:
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise RunLogError(f"root attribute '{name}' is not numeric: {_one_line(exc)}") from None
    if arr.shape != shape:
        raise RunLogError(f"root attribute '{name}' has shape {arr.shape}, expected {shape}")
    if not np.all(np.isfinite(arr)):
        raise RunLogError(f"root attribute '{name}' contains non-finite values")
    return arr


def _json_attr(name: str, value: Any) -> Any:
    """A JSON-valued root attribute as stored (text) or given (already a Python value)."""
    if not isinstance(value, str | bytes):
        return value
    try:
        return json.loads(_check_str(name, value))
    except json.JSONDecodeError as exc:
        raise RunLogError(f"root attribute '{name}' is not valid JSON: {_one_line(exc)}") from None


def _check_attrs(attrs: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """Validate the root attributes. Returns (stored, parsed): the values written to the file
    (config as YAML text, overrides as JSON text) and the parsed view (config dict, overrides list).
    """
    unknown = sorted(set(attrs) - set(ROOT_ATTRIBUTES_BY_NAME))
    if unknown:
        raise RunLogError(f"unknown root attribute(s): {', '.join(unknown)}")
    missing = [a.name for a in ROOT_ATTRIBUTES if a.name not in attrs]
    if missing:
        raise RunLogError(f"missing root attribute(s): {', '.join(missing)}")
    stored: dict[str, Any] = {}
    parsed: dict[str, Any] = {}

    for a in ALL_ROOT_ATTRIBUTES:
        if a.name not in attrs:
            continue
        value = attrs[a.name]
        if a.kind == "str":
            stored[a.name] = parsed[a.name] = _check_str(a.name, value)
        elif a.kind == "int":
            if isinstance(value, bool) or not isinstance(value, int | np.integer):
                raise RunLogError(f"root attribute '{a.name}' must be an integer, got {value!r}")
            stored[a.name] = parsed[a.name] = int(value)
        elif a.kind == "float":
            if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
                raise RunLogError(f"root attribute '{a.name}' must be a number, got {value!r}")
            if not math.isfinite(float(value)):
                raise RunLogError(f"root attribute '{a.name}' must be finite, got {value!r}")
            stored[a.name] = parsed[a.name] = float(value)
        elif a.kind == "yaml":
            if isinstance(value, str | bytes):
                text = _check_str(a.name, value)
                try:
                    cfg = yaml_load(text)
                except yaml.YAMLError as exc:
                    msg = f"root attribute 'config' is not valid YAML: {_one_line(exc)}"
                    raise RunLogError(msg) from None
                cfg = {} if cfg is None else cfg
            elif isinstance(value, Mapping):
                cfg = _plain(value)
                try:
                    text = yaml_dump(cfg)
                except yaml.YAMLError as exc:
                    msg = f"root attribute 'config' cannot be written as YAML: {_one_line(exc)}"
                    raise RunLogError(msg) from None
            else:
                raise RunLogError(f"root attribute 'config' must be a mapping or YAML text, got {value!r}")
            if not isinstance(cfg, dict):
                raise RunLogError("root attribute 'config' must be a YAML mapping")
            stored[a.name], parsed[a.name] = text, cfg
        elif a.kind == "json_list":
            value = _plain(_json_attr(a.name, value))
            if not isinstance(value, list) or not all(isinstance(s, str) for s in value):
                raise RunLogError("root attribute 'overrides' must be a list of strings")
            stored[a.name], parsed[a.name] = json.dumps(value), value
        elif a.kind == "json_dict":
            value = _json_attr(a.name, value)
            if not isinstance(value, Mapping):
                raise RunLogError(f"root attribute '{a.name}' must be a JSON object")
            value = _jsonable(value)
            stored[a.name], parsed[a.name] = json.dumps(value, allow_nan=False), value

    parsed.setdefault("log_form", "full")
    parsed.setdefault("log_dtype", "float64")
    if parsed["log_form"] not in LOG_FORMS:
        raise RunLogError(f"root attribute 'log_form' is {parsed['log_form']!r}, expected one of {LOG_FORMS}")
    if parsed["log_dtype"] not in LOG_DTYPES:
        got = parsed["log_dtype"]
        raise RunLogError(f"root attribute 'log_dtype' is {got!r}, expected one of {LOG_DTYPES}")
    if "sample_hz" in parsed and not parsed["sample_hz"] > 0:
        raise RunLogError(f"root attribute 'sample_hz' must be > 0, got {parsed['sample_hz']!r}")
    if ("metrics" in parsed) != stores_metrics(parsed["log_form"], parsed["log_dtype"]):
        raise RunLogError(
            "root attribute 'metrics' belongs to a summary or float32 log (whose samples cannot give"
            " the run's metrics exactly) and only there"
        )
    if parsed["schema"] != SCHEMA_ID:
        raise RunLogError(f"root attribute 'schema' is {parsed['schema']!r}, expected {SCHEMA_ID!r}")
    try:
        created = datetime.fromisoformat(parsed["created"])
    except ValueError:
        raise RunLogError(f"root attribute 'created' is not ISO 8601: {parsed['created']!r}") from None
    if created.utcoffset() is None or created.utcoffset().total_seconds() != 0:
        raise RunLogError(f"root attribute 'created' must be UTC (Z or +00:00): {parsed['created']!r}")
    if parsed["status"] not in STATUSES:
        raise RunLogError(f"root attribute 'status' is {parsed['status']!r}, expected one of {STATUSES}")
    n = parsed["n_quadrotors"]
    if n < 1:
        raise RunLogError(f"root attribute 'n_quadrotors' must be >= 1, got {n}")
    for a in ROOT_ATTRIBUTES:
        if isinstance(a.kind, tuple):
            shape = tuple(n if d == "n" else n + 1 if d == "n+1" else int(d) for d in a.kind)
            stored[a.name] = parsed[a.name] = _check_array_attr(a.name, attrs[a.name], shape)
    if np.any(parsed["masses"] <= 0.0):
        raise RunLogError("root attribute 'masses' must be positive")
    return stored, parsed


def _normalise_key(key: str) -> str:
    return key[1:] if key.startswith("/") else key


def _check_datasets(
    datasets: Mapping[str, Any], n: int, status: str, form: str = "full"
) -> dict[str, np.ndarray]:
    """Validate the datasets against SCHEMA, those of the log form ``form`` (:data:`FORM_PATHS`)
    exactly. Returns C-contiguous float64 arrays in SCHEMA order."""
    data: dict[str, Any] = {}
    for key, value in datasets.items():
        data[_normalise_key(str(key))] = value
    paths = FORM_PATHS[form]
    unknown = sorted(set(data) - set(SCHEMA_BY_PATH))
    if unknown:
        raise RunLogError(f"unknown dataset(s): {', '.join(unknown)}")
    foreign = [p for p in data if not form_holds(p, form)]
    if foreign:
        raise RunLogError(f"a {form} log holds no dataset(s) {', '.join(foreign[:6])}")
    missing = [p for p in paths if p not in data]
    if missing:
        shown = ", ".join(missing[:6]) + (f" (+{len(missing) - 6} more)" if len(missing) > 6 else "")
        raise RunLogError(f"missing dataset(s): {shown}")

    out: dict[str, np.ndarray] = {}
    N = -1
    for spec in ALL_SCHEMA:
        if spec.path not in data:
            continue
        raw = np.asarray(data[spec.path])
        if raw.dtype.kind not in "biuf":
            raise RunLogError(f"dataset '{spec.path}' has dtype {raw.dtype}, expected a real number type")
        arr = np.ascontiguousarray(raw, dtype=np.float64)
        if N < 0:  # the first entry is 'time': it fixes N
            if arr.ndim != 1 or arr.shape[0] < 1:
                raise RunLogError(f"dataset 'time' has shape {arr.shape}, expected (N,) with N >= 1")
            N = arr.shape[0]
        expected = spec.expected_shape(N, n)
        if arr.shape != expected:
            raise RunLogError(
                f"dataset '{spec.path}' has shape {arr.shape}, expected {spec.shape_text} = {expected}"
                f" (N = {N}, n = {n})"
            )
        # a finite sum means finite entries; a non-finite one (an inf or NaN entry, or an overflow)
        # sends the entries through the exact checks
        if not np.isfinite(np.add.reduce(arr, axis=None)):
            if np.isinf(arr).any():
                raise RunLogError(f"dataset '{spec.path}' contains infinite values")
            if status != "diverged" and np.isnan(arr).any():
                raise RunLogError(
                    f"dataset '{spec.path}' contains NaN but status is {status!r} (not 'diverged')"
                )
        out[spec.path] = arr
    for name in ("time", "tau"):
        t = out[name]
        if np.isnan(t).any() or np.any(np.diff(t) <= 0.0):
            raise RunLogError(f"dataset '{name}' must be finite and strictly increasing")
    return out


# --------------------------------------------------------------------------------------------
# Atomic file writes
# --------------------------------------------------------------------------------------------


def _atomic_write(path: str | os.PathLike[str], write: Callable[[Path], None], fsync: bool = True) -> Path:
    """Run ``write(tmp)`` on a temporary file next to ``path``, then rename it onto ``path``.

    On any exception (including KeyboardInterrupt) the temporary file is removed, ``path`` is not
    touched and the exception propagates.
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        write(tmp)
        if fsync:
            fd = os.open(tmp, os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    if fsync:  # make the rename itself durable (best effort: not every platform allows it)
        try:
            fd = os.open(path.parent, os.O_RDONLY)
        except OSError:
            return path
        try:
            os.fsync(fd)
        except OSError:
            pass
        finally:
            os.close(fd)
    return path


def _jsonable(obj: Any) -> Any:
    obj = _plain(obj)
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def write_json_atomic(path: str | os.PathLike[str], obj: Any, *, fsync: bool = True) -> Path:
    """Write ``obj`` as indented JSON (UTF-8, trailing newline) to ``path`` atomically.

    numpy scalars and arrays become numbers and lists; JSON has no NaN or infinity, so non-finite
    floats are written as ``null``. Returns the path. Nothing is left behind on failure.
    """
    text = json.dumps(_jsonable(obj), indent=2, allow_nan=False, ensure_ascii=False) + "\n"
    return write_text_atomic(path, text, fsync=fsync)


def write_text_atomic(path: str | os.PathLike[str], text: str, *, fsync: bool = True) -> Path:
    """Write UTF-8 text to ``path`` atomically (tables, reports). Returns the path."""
    return _atomic_write(path, lambda tmp: tmp.write_bytes(text.encode("utf-8")), fsync)


# --------------------------------------------------------------------------------------------
# Writer
# --------------------------------------------------------------------------------------------


def summary_datasets(datasets: Mapping[str, Any], every: int) -> dict[str, np.ndarray]:
    """The datasets of a summary log: :data:`SUMMARY_PATHS` of ``datasets`` (full-rate arrays
    keyed by schema path, ``errors/*`` included), every ``every``-th sample from the first
    (copies, so that the full-rate arrays can be freed)."""
    if not isinstance(every, int | np.integer) or every < 1:
        raise RunLogError(f"summary_datasets: every must be an integer >= 1, got {every!r}")
    data = {_normalise_key(str(k)): v for k, v in datasets.items()}
    missing = [p for p in SUMMARY_PATHS if p not in data]
    if missing:
        raise RunLogError(f"summary_datasets: missing dataset(s): {', '.join(missing)}")
    return {p: np.ascontiguousarray(np.asarray(data[p])[::every]) for p in SUMMARY_PATHS}


def _now_utc() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds").replace("+00:00", "Z")


def _create_group(parent: h5py.Group, name: str) -> h5py.Group:
    gcpl = h5py.h5p.create(h5py.h5p.GROUP_CREATE)
    gcpl.set_obj_track_times(False)
    return h5py.Group(h5py.h5g.create(parent.id, name.encode("utf-8"), gcpl=gcpl))


def write_run(
    path: str | os.PathLike[str],
    datasets: Mapping[str, Any],
    attrs: Mapping[str, Any],
    *,
    compression: str | None = None,
    fsync: bool = True,
) -> Path:
    """Validate and write one run log atomically; returns the path.

    ``datasets`` maps schema paths (``"payload/position"``; a leading ``/`` is accepted) to arrays
    of the shapes in :data:`SCHEMA` (any real dtype; stored as float64). If no ``errors/*`` entry
    is given they are built with :func:`compute_errors`; otherwise all of them are required.
    ``attrs`` holds the root attributes of :data:`ROOT_ATTRIBUTES`; ``schema``, ``cable_yaw_version``
    and ``created`` (now, UTC) are filled in when absent; ``config`` may be a mapping or YAML text,
    ``overrides`` a list of strings or JSON text. Values must be finite; NaN (never infinity) is
    accepted when ``status`` is ``"diverged"``.

    The optional attributes of :data:`OPTIONAL_ROOT_ATTRIBUTES` choose the form: ``log_form``
    (default ``"full"``; ``"summary"`` takes exactly :data:`SUMMARY_PATHS`, see
    :func:`summary_datasets`) and ``log_dtype`` (default ``"float64"``; ``"float32"`` stores
    every dataset but ``time`` and ``tau`` as float32, refusing a value beyond its range); both
    are written to the file. A summary or float32 log needs ``metrics`` (:func:`stores_metrics`).

    The file is written to ``.<name>.tmp-<pid>`` in the same directory and renamed onto ``path``;
    on any error the temporary file is removed and ``path`` is left as it was. ``compression`` is
    an h5py filter name (``None`` = contiguous, the default; ``"lzf"``, ``"gzip"``). The output
    is byte-for-byte deterministic given the same inputs (including ``created``).

    Raises :class:`RunLogError` (one line) for invalid input.
    """
    attrs = dict(attrs)
    attrs.setdefault("schema", SCHEMA_ID)
    if "cable_yaw_version" not in attrs:
        from cable_yaw import __version__

        attrs["cable_yaw_version"] = __version__
    attrs.setdefault("created", _now_utc())

    attrs.setdefault("log_form", "full")
    attrs.setdefault("log_dtype", "float64")
    stored, parsed = _check_attrs(attrs)

    datasets = {_normalise_key(str(k)): v for k, v in datasets.items()}
    if not any(p in datasets for p in ERROR_PATHS):
        datasets.update(compute_errors(datasets))
    data = _check_datasets(datasets, parsed["n_quadrotors"], parsed["status"], parsed["log_form"])
    if parsed["log_dtype"] == "float32":
        for key, arr in data.items():
            if key not in TIME_PATHS:
                with np.errstate(over="ignore"):
                    data[key] = arr.astype(np.float32)
                if np.isinf(data[key]).any():
                    raise RunLogError(f"dataset '{key}' holds values beyond the float32 range (log_dtype)")
    if compression not in (None, "lzf", "gzip"):
        raise RunLogError(f"compression must be None, 'lzf' or 'gzip', got {compression!r}")

    def write(tmp: Path) -> None:
        with h5py.File(tmp, "w", libver=_LIBVER) as f:
            for a in ALL_ROOT_ATTRIBUTES:
                if a.name in stored:
                    f.attrs[a.name] = stored[a.name]
            groups: dict[str, h5py.Group] = {"": f}
            for spec in ALL_SCHEMA:
                if spec.path not in data:
                    continue
                group_name, _, name = spec.path.rpartition("/")
                if group_name not in groups:
                    groups[group_name] = _create_group(f, group_name)
                kw: dict[str, Any] = {}
                if compression is not None:
                    kw = {"compression": compression, "shuffle": True}
                ds = groups[group_name].create_dataset(name, data=data[spec.path], track_times=False, **kw)
                ds.attrs["units"] = spec.units
                ds.attrs["frame"] = spec.frame
                ds.attrs["description"] = spec.description

    return _atomic_write(path, write, fsync)


# --------------------------------------------------------------------------------------------
# Reader
# --------------------------------------------------------------------------------------------


class RunLog:
    """A loaded run log (read-only).

    ``attrs``: the root attributes (``config`` parsed to a dict, ``overrides`` to a list, arrays as
    float64 ndarrays); ``time`` (N,) t [s]; ``tau`` (N,) simulation time [s];
    ``log["payload/position"]``: a read-only float64 array; ``units(name)``, ``frame(name)``.
    """

    def __init__(self, path: Path, attrs: dict[str, Any], data: dict[str, np.ndarray]):
        self.path = path
        self.attrs = attrs
        self._data = data
        for arr in data.values():
            arr.flags.writeable = False

    @property
    def time(self) -> np.ndarray:
        """(N,) t [s], time from the yaw switch."""
        return self._data["time"]

    @property
    def tau(self) -> np.ndarray:
        """(N,) simulation time [s]."""
        return self._data["tau"]

    @property
    def N(self) -> int:
        """Number of samples."""
        return int(self._data["time"].shape[0])

    @property
    def n(self) -> int:
        """Number of quadrotors."""
        return int(self.attrs["n_quadrotors"])

    def _spec(self, name: str) -> DatasetSpec:
        key = _normalise_key(name)
        if key not in SCHEMA_BY_PATH:
            raise KeyError(f"no dataset {name!r} in schema {SCHEMA_ID}")
        return SCHEMA_BY_PATH[key]

    @property
    def form(self) -> str:
        """``full`` or ``summary`` (root attribute ``log_form``)."""
        return str(self.attrs["log_form"])

    def __getitem__(self, name: str) -> np.ndarray:
        path = self._spec(name).path
        if path not in self._data:
            raise KeyError(
                f"{path!r} is not in this {self.form} log (it holds {', '.join(self._data)});"
                " run with sim.log=full"
            )
        return self._data[path]

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and _normalise_key(name) in self._data

    def __iter__(self) -> Iterator[str]:
        return iter(self._data)

    def keys(self) -> list[str]:
        """Dataset paths in schema order."""
        return list(self._data)

    def units(self, name: str) -> str:
        """The ``units`` attribute of a dataset."""
        return self._spec(name).units

    def frame(self, name: str) -> str:
        """The ``frame`` attribute of a dataset (``inertial``, ``body`` or ``none``)."""
        return self._spec(name).frame

    def datasets(self) -> dict[str, np.ndarray]:
        """All datasets as a dict keyed by schema path (the arrays themselves, read-only)."""
        return dict(self._data)

    def __repr__(self) -> str:
        return f"RunLog({str(self.path)!r}, N={self.N}, n={self.n}, status={self.attrs['status']!r})"


def _attr_value(value: Any) -> Any:
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if isinstance(value, np.ndarray) and value.dtype.kind in "OSU" and value.shape == ():
        return _attr_value(value[()])
    if isinstance(value, np.generic):
        return value.item()
    return value


def available_memory() -> int | None:
    """Bytes of memory this process may still allocate: the least of the kernel's MemAvailable,
    the cgroup (v2) limit left and RLIMIT_AS; None when none of them is known."""
    known: list[int] = []
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                known.append(int(line.split()[1]) * 1024)
    except (OSError, ValueError, IndexError):
        pass
    try:
        cg = Path("/sys/fs/cgroup")
        limit = (cg / "memory.max").read_text().strip()
        if limit != "max":
            known.append(int(limit) - int((cg / "memory.current").read_text()))
    except (OSError, ValueError):
        pass
    try:
        import resource

        soft = resource.getrlimit(resource.RLIMIT_AS)[0]
        if soft != resource.RLIM_INFINITY:
            known.append(soft)
    except (ImportError, OSError, ValueError):
        pass
    return max(0, min(known)) if known else None


def _check_declared_sizes(f: h5py.File, n: int) -> None:
    """Check the shapes the file declares (metadata only, before any data is read): each dataset
    as the schema says for the N of ``time``, and all of them together within the memory left."""
    time_ds = f.get("time")
    if not isinstance(time_ds, h5py.Dataset) or len(time_ds.shape) != 1:
        raise RunLogError("dataset 'time' is missing or not (N,)")
    N = int(time_ds.shape[0])
    total = 0
    for spec in ALL_SCHEMA:
        ds = f.get(spec.path)
        if not isinstance(ds, h5py.Dataset):
            continue  # reported as missing (or foreign to the form) by the reader
        expected = spec.expected_shape(N, n)
        if tuple(ds.shape) != expected:
            raise RunLogError(
                f"dataset '{spec.path}' has shape {tuple(ds.shape)}, expected {spec.shape_text} = {expected}"
                f" (N = {N}, n = {n})"
            )
        total += math.prod(expected) * 8
    free = available_memory()
    if free is not None and total > free:
        raise RunLogError(f"the log declares {N:,} samples = {total / 1e9:.3g} GB, more than the"
                          f" {free / 1e9:.3g} GB of memory available")  # fmt: skip


def load_run(path: str | os.PathLike[str]) -> RunLog:
    """Open and validate a ``cable-yaw/1`` run log; every dataset is read into memory.

    Raises :class:`RunLogError` (one line, naming the path) when the file is missing, is not
    HDF5, is truncated, has another schema, or does not match :data:`SCHEMA` (including the
    ``units`` and ``frame`` attribute of every dataset).
    """
    path = Path(path)
    try:
        if path.exists() and not path.is_file():  # a FIFO or a device would block or never end
            raise RunLogError("not a regular file")
        with h5py.File(path, "r") as f:
            raw_attrs = {k: _attr_value(v) for k, v in f.attrs.items()}
            schema = raw_attrs.get("schema")
            if schema != SCHEMA_ID:
                raise RunLogError(f"schema attribute is {schema!r}, expected {SCHEMA_ID!r}")
            _, parsed = _check_attrs(raw_attrs)
            _check_declared_sizes(f, parsed["n_quadrotors"])
            form, stored_dtype = parsed["log_form"], np.dtype(parsed["log_dtype"])
            raw: dict[str, np.ndarray] = {}
            for spec in ALL_SCHEMA:
                if not form_holds(spec.path, form):
                    if spec.path in f:
                        raise RunLogError(f"a {form} log holds no dataset '{spec.path}'")
                    continue
                if spec.path not in f:
                    if spec.path in OPTIONAL_PATHS:
                        continue
                    raise RunLogError(f"missing dataset '{spec.path}'")
                ds = f[spec.path]
                if not isinstance(ds, h5py.Dataset):
                    raise RunLogError(f"'{spec.path}' is not a dataset")
                want = np.dtype(np.float64) if spec.path in TIME_PATHS else stored_dtype
                if ds.dtype != want:
                    msg = f"dataset '{spec.path}' is stored as {ds.dtype}, expected {want} (log_dtype)"
                    raise RunLogError(msg)
                for attr in ("units", "frame"):
                    got = _attr_value(ds.attrs.get(attr))
                    if got != getattr(spec, attr):
                        raise RunLogError(
                            f"dataset '{spec.path}' has {attr} {got!r}, expected {getattr(spec, attr)!r}"
                        )
                raw[spec.path] = ds[()]
            extra: list[str] = []

            def _collect(name: str, obj: Any) -> None:
                if isinstance(obj, h5py.Dataset) and name not in SCHEMA_BY_PATH:
                    extra.append(name)

            f.visititems(_collect)
            if extra:
                raise RunLogError(f"unknown dataset(s): {', '.join(sorted(extra))}")
        data = _check_datasets(raw, parsed["n_quadrotors"], parsed["status"], form)
    except RunLogError as exc:
        raise RunLogError(f"{path}: invalid run log: {exc}") from None
    except FileNotFoundError:
        raise RunLogError(f"{path}: run log not found") from None
    except (OSError, KeyError, TypeError, ValueError, RuntimeError) as exc:
        raise RunLogError(f"{path}: unreadable run log ({type(exc).__name__}: {_one_line(exc)})") from None
    return RunLog(path, parsed, data)
