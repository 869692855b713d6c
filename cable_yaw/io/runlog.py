"""The HDF5 run log ``run.h5`` (schema ``cable-yaw/1``, :mod:`cable_yaw.io.schema`): its writer,
reader and their validation; a contract read by outside tools.

One file per run, sampled at the log rate. Sample k is the state at t_k together with the forces
and moments the plant applies at t_k. N = number of samples, n = number of quadrotors.
SI units and radians throughout; vectors are in the inertial frame (e3 points **down**) unless a
dataset's ``frame`` attribute says ``body`` (the body frame of the rigid body the dataset belongs
to). Attitudes R map body -> inertial; their columns are the body axes b1, b2, b3 in inertial
coordinates. Every dataset carries the string attributes ``units``, ``frame`` (``inertial``,
``body`` or ``none`` for scalars) and ``description``.

:data:`~cable_yaw.io.schema.SCHEMA` (datasets) and :data:`~cable_yaw.io.schema.ROOT_ATTRIBUTES`
(root attributes) are the one home of the layout: the writer, the reader and the validation are
driven by them. Files are written by :func:`cable_yaw.io.atomic.atomic_write`.

Public API: :func:`write_run`, :func:`load_run` / :class:`RunLog`, :class:`RunLogError`.
"""

from __future__ import annotations

import enum
import json
import math
import os
from collections.abc import Iterator, Mapping
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import yaml

from cable_yaw.io.atomic import atomic_write, jsonable, plain_data
from cable_yaw.io.schema import (
    ALL_ROOT_ATTRIBUTES,
    ALL_SCHEMA,
    FORM_PATHS,
    LOG_DTYPES,
    LOG_FORMS,
    OPTIONAL_PATHS,
    ROOT_ATTRIBUTES,
    ROOT_ATTRIBUTES_BY_NAME,
    SCHEMA_BY_PATH,
    SCHEMA_ID,
    STATUSES,
    SUMMARY_PATHS,
    TIME_PATHS,
    DatasetSpec,
    form_holds,
    stores_metrics,
)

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


# --------------------------------------------------------------------------------------------
# Validation (shared by the writer and the reader)
# --------------------------------------------------------------------------------------------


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
                cfg = plain_data(value)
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
            value = plain_data(_json_attr(a.name, value))
            if not isinstance(value, list) or not all(isinstance(s, str) for s in value):
                raise RunLogError("root attribute 'overrides' must be a list of strings")
            stored[a.name], parsed[a.name] = json.dumps(value), value
        elif a.kind == "json_dict":
            value = _json_attr(a.name, value)
            if not isinstance(value, Mapping):
                raise RunLogError(f"root attribute '{a.name}' must be a JSON object")
            value = jsonable(value)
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
    of the shapes in :data:`SCHEMA` (any real dtype; stored as float64), the ``errors/*`` ones
    included (the caller computes them: :func:`cable_yaw.analysis.errors.compute_errors`).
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

    return atomic_write(path, write, fsync)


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
                        continue  # an optional dataset of an effect that was off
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
