"""The HDF5 run log (schema cable-yaw/1): contract, round trip, atomicity, determinism, corruption."""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml

from cable_yaw.analysis.errors import compute_errors
from cable_yaw.io import runlog
from cable_yaw.io.atomic import write_json_atomic
from cable_yaw.io.runlog import RunLogError, load_run, write_run
from cable_yaw.io.schema import (
    ERROR_PATHS,
    OPTIONAL_ROOT_ATTRIBUTES,
    OPTIONAL_SCHEMA,
    ROOT_ATTRIBUTES,
    SCHEMA,
    SCHEMA_ID,
    schema_markdown,
)
from tests.synthetic import make_attrs, make_datasets


def leftovers(directory: Path) -> list[str]:
    return sorted(p.name for p in directory.iterdir())


# --------------------------------------------------------------------------------------------
# The contract
# --------------------------------------------------------------------------------------------

# The dataset table of the brief, written out independently of SCHEMA: path -> (shape, units, frame).
CONTRACT = {
    "time": (("N",), "s", "none"),
    "tau": (("N",), "s", "none"),
    "payload/position": (("N", 3), "m", "inertial"),
    "payload/velocity": (("N", 3), "m/s", "inertial"),
    "payload/angular_velocity": (("N", 3), "rad/s", "body"),
    "payload/attitude": (("N", 3, 3), "1", "inertial"),
    "payload/position_desired": (("N", 3), "m", "inertial"),
    "payload/velocity_desired": (("N", 3), "m/s", "inertial"),
    "payload/attitude_desired": (("N", 3, 3), "1", "inertial"),
    "payload/force_desired": (("N", 3), "N", "inertial"),
    "payload/moment_desired": (("N", 3), "N m", "body"),
    "cables/direction": (("N", "n", 3), "1", "inertial"),
    "cables/angular_velocity": (("N", "n", 3), "rad/s", "inertial"),
    "cables/direction_desired": (("N", "n", 3), "1", "inertial"),
    "cables/length": (("N", "n"), "m", "none"),
    "cables/length_rate": (("N", "n"), "m/s", "none"),
    "cables/tension": (("N", "n"), "N", "none"),
    "quadrotors/position": (("N", "n", 3), "m", "inertial"),
    "quadrotors/velocity": (("N", "n", 3), "m/s", "inertial"),
    "quadrotors/attitude": (("N", "n", 3, 3), "1", "inertial"),
    "quadrotors/attitude_desired": (("N", "n", 3, 3), "1", "inertial"),
    "quadrotors/angular_velocity": (("N", "n", 3), "rad/s", "body"),
    "quadrotors/force_command": (("N", "n", 3), "N", "inertial"),
    "quadrotors/heading_command": (("N", "n", 3), "1", "inertial"),
    "quadrotors/thrust": (("N", "n"), "N", "none"),
    "quadrotors/moment": (("N", "n", 3), "N m", "body"),
    "quadrotors/moment_command": (("N", "n", 3), "N m", "body"),
    "quadrotors/rotor_thrust": (("N", "n", 4), "N", "none"),
    "quadrotors/rotor_thrust_command": (("N", "n", 4), "N", "none"),
    "disturbances/payload_force": (("N", 3), "N", "inertial"),
    "disturbances/payload_moment": (("N", 3), "N m", "body"),
    "disturbances/quadrotor_force": (("N", "n", 3), "N", "inertial"),
    "disturbances/quadrotor_moment": (("N", "n", 3), "N m", "body"),
    "estimates/payload_force": (("N", 3), "N", "inertial"),
    "estimates/payload_moment": (("N", 3), "N m", "body"),
    "estimates/quadrotor_force": (("N", "n", 3), "N", "inertial"),
    "errors/payload_position": (("N", 3), "m", "inertial"),
    "errors/payload_tilt": (("N",), "rad", "none"),
    "errors/payload_heading": (("N",), "rad", "none"),
    "errors/quadrotor_tilt": (("N", "n"), "rad", "none"),
    "errors/quadrotor_heading": (("N", "n"), "rad", "none"),
    "errors/cable_swing": (("N", "n"), "rad", "none"),
}
ROOT_CONTRACT = [
    "schema", "cable_yaw_version", "git_commit", "created", "config", "overrides", "controller", "traj",
    "status", "status_reason", "status_time", "n_quadrotors", "attachment_points", "masses", "inertias",
]  # fmt: skip


def test_schema_is_the_contract():
    assert {s.path: (s.shape, s.units, s.frame) for s in SCHEMA} == CONTRACT
    assert len(SCHEMA) == len(CONTRACT)  # no duplicates
    assert sorted(a.name for a in ROOT_ATTRIBUTES) == sorted(ROOT_CONTRACT)
    assert [a.name for a in OPTIONAL_ROOT_ATTRIBUTES] == [
        "log_form", "log_dtype", "sample_hz", "metrics",
        "controller_model", "actuators",  # robustness effects (issue 12), absent from a default log
    ]  # fmt: skip
    assert all(s.frame in ("inertial", "body", "none") and s.description for s in SCHEMA)


def test_schema_markdown_lists_every_dataset():
    table = schema_markdown()
    for s in (*SCHEMA, *OPTIONAL_SCHEMA):
        assert f"| `/{s.path}` | {s.shape_text} | {s.units} | {s.frame} |" in table
    # two tables (header + rows each) and the 5 lines introducing the optional one
    assert table.count("\n") == len(SCHEMA) + len(OPTIONAL_SCHEMA) + 2 + 5 + 2


# --------------------------------------------------------------------------------------------
# Round trip
# --------------------------------------------------------------------------------------------


def test_round_trip_bit_exact(tmp_path):
    data, attrs = make_datasets(), make_attrs()
    path = write_run(tmp_path / "run.h5", data, attrs)
    assert path == tmp_path / "run.h5"
    assert leftovers(tmp_path) == ["run.h5"]
    log = load_run(path)
    assert log.N == 50 and log.n == 4
    assert sorted(log.keys()) == sorted(CONTRACT)
    for name, value in data.items():
        got = log[name]
        assert got.dtype == np.float64 and got.shape == value.shape, name
        assert got.tobytes() == np.ascontiguousarray(value, dtype=np.float64).tobytes(), name
        assert log["/" + name] is got
        assert (log.units(name), log.frame(name)) == CONTRACT[name][1:]
    assert log.time.tobytes() == data["time"].tobytes()
    assert log.tau.tobytes() == data["tau"].tobytes()
    with pytest.raises(ValueError):
        log["payload/position"][0, 0] = 1.0  # read-only
    with pytest.raises(KeyError):
        log["payload/nothing"]

    a = log.attrs
    assert a["schema"] == SCHEMA_ID
    assert a["config"] == attrs["config"]  # YAML text -> dict, floats exact
    assert a["overrides"] == attrs["overrides"]  # JSON text -> list
    for key in (
        "cable_yaw_version",
        "git_commit",
        "created",
        "controller",
        "traj",
        "status",
        "status_reason",
    ):
        assert a[key] == attrs[key] and type(a[key]) is str
    assert a["status_time"] == 0.39 and type(a["status_time"]) is float
    assert a["n_quadrotors"] == 4 and type(a["n_quadrotors"]) is int
    for key in ("attachment_points", "masses", "inertias"):
        assert a[key].dtype == np.float64
        assert a[key].tobytes() == np.asarray(attrs[key], dtype=np.float64).tobytes()


def test_file_layout_seen_by_plain_h5py(tmp_path):
    """What an outside tool sees: groups, float64 datasets, string units/frame, root attributes."""
    path = write_run(tmp_path / "run.h5", make_datasets(), make_attrs())
    with h5py.File(path, "r") as f:
        found = []
        f.visititems(lambda name, obj: found.append(name) if isinstance(obj, h5py.Dataset) else None)
        assert sorted(found) == sorted(CONTRACT)
        for name in found:
            ds = f[name]
            assert ds.dtype == np.float64
            assert isinstance(ds.attrs["units"], str) and isinstance(ds.attrs["frame"], str)
            assert (ds.attrs["units"], ds.attrs["frame"]) == CONTRACT[name][1:]
        assert sorted(f.attrs) == sorted([*ROOT_CONTRACT, "log_form", "log_dtype"])  # the writer's defaults
        assert (f.attrs["log_form"], f.attrs["log_dtype"]) == ("full", "float64")
        assert f.attrs["schema"] == "cable-yaw/1"
        assert yaml.safe_load(f.attrs["config"])["plant"]["rotor_thrust_max"] == 4.0
        assert json.loads(f.attrs["overrides"]) == ["controller=dygc", "traj=slow", "sim.t_end=0.4"]
        assert f.attrs["n_quadrotors"] == 4
        assert f.attrs["inertias"].shape == (5, 3, 3) and f.attrs["masses"].shape == (5,)


def test_config_as_yaml_text_and_defaults(tmp_path):
    text = "plant:\n  rotor_thrust_max: 3.5\neval:\n  window: [0.0, 1.0]\n"
    attrs = make_attrs(config=text, overrides='["a=1"]')
    for key in ("cable_yaw_version", "created"):
        del attrs[key]
    log = load_run(write_run(tmp_path / "run.h5", make_datasets(), attrs))
    assert log.attrs["config"] == {"plant": {"rotor_thrust_max": 3.5}, "eval": {"window": [0.0, 1.0]}}
    assert log.attrs["overrides"] == ["a=1"]
    assert log.attrs["cable_yaw_version"] == "0.1.0"
    assert log.attrs["created"].endswith("Z")


def test_config_from_omegaconf(tmp_path):
    """The runner's resolved config (a DictConfig of the structured RunConfig) is accepted as is."""
    from omegaconf import OmegaConf

    from cable_yaw.config import RunConfig

    cfg = OmegaConf.structured(RunConfig)
    log = load_run(write_run(tmp_path / "run.h5", make_datasets(), make_attrs(config=cfg)))
    assert log.attrs["config"] == OmegaConf.to_container(cfg)
    assert log.attrs["config"]["plant"]["rotor_thrust_max"] == 4.0


def test_the_writer_takes_the_errors_from_its_caller(tmp_path):
    """io/ computes no error signal: a log without /errors/ is refused, and what the caller
    computed (analysis.errors) is stored as given."""
    data = make_datasets(errors=False)
    with pytest.raises(RunLogError, match="missing dataset"):
        write_run(tmp_path / "run.h5", data, make_attrs())
    expected = compute_errors(data)
    assert sorted(expected) == sorted(ERROR_PATHS)
    log = load_run(write_run(tmp_path / "run.h5", data | expected, make_attrs()))
    for name in ERROR_PATHS:
        assert log[name].tobytes() == expected[name].tobytes()


def test_integer_inputs_are_stored_as_float64(tmp_path):
    data = make_datasets()
    data["quadrotors/rotor_thrust_command"] = np.full((50, 4, 4), 2, dtype=np.int32)
    log = load_run(write_run(tmp_path / "run.h5", data, make_attrs()))
    got = log["quadrotors/rotor_thrust_command"]
    assert got.dtype == np.float64 and np.all(got == 2.0)


# --------------------------------------------------------------------------------------------
# Validation
# --------------------------------------------------------------------------------------------


def _drop(d: dict, key: str) -> dict:
    d = dict(d)
    del d[key]
    return d


BAD_DATASETS = {
    "missing dataset": lambda d: _drop(d, "cables/tension"),
    "missing one error": lambda d: _drop(d, "errors/cable_swing"),
    "unknown dataset": lambda d: {**d, "payload/acceleration": np.zeros((50, 3))},
    "wrong trailing shape": lambda d: {**d, "payload/position": np.zeros((50, 4))},
    "wrong N": lambda d: {**d, "cables/length": np.zeros((49, 4))},
    "wrong n": lambda d: {**d, "quadrotors/rotor_thrust": np.zeros((50, 3, 4))},
    "2-d time": lambda d: {**d, "time": d["time"][:, None]},
    "time not increasing": lambda d: {**d, "time": d["time"][::-1].copy()},
    "tau repeated": lambda d: {**d, "tau": np.concatenate([d["tau"][:1], d["tau"][:-1]])},
    "infinite value": lambda d: {**d, "payload/velocity": np.where(np.eye(50, 3) > 0, np.inf, 0.0)},
    "NaN in a completed run": lambda d: {**d, "cables/tension": np.full((50, 4), np.nan)},
    "string dtype": lambda d: {**d, "cables/length": np.full((50, 4), "x")},
    "complex dtype": lambda d: {**d, "cables/length": np.zeros((50, 4), dtype=complex)},
}
BAD_ATTRS = {
    "missing git_commit": lambda a: _drop(a, "git_commit"),
    "unknown attribute": lambda a: {**a, "seed": 3},
    "wrong schema": lambda a: {**a, "schema": "cable-yaw/0"},
    "bad status": lambda a: {**a, "status": "done"},
    "status_time NaN": lambda a: {**a, "status_time": math.nan},
    "status_time string": lambda a: {**a, "status_time": "0.3"},
    "n_quadrotors float": lambda a: {**a, "n_quadrotors": 4.0},
    "n_quadrotors mismatch": lambda a: {
        **a,
        "n_quadrotors": 3,
        "attachment_points": np.zeros((3, 3)),
        "masses": np.ones(4),
        "inertias": np.zeros((4, 3, 3)),
    },  # fmt: skip
    "attachment_points shape": lambda a: {**a, "attachment_points": np.zeros((3, 3))},
    "masses shape": lambda a: {**a, "masses": np.ones(4)},
    "masses not positive": lambda a: {**a, "masses": np.array([1.87, 0.6, 0.0, 0.6, 0.6])},
    "inertias shape": lambda a: {**a, "inertias": np.zeros((4, 3, 3))},
    "created not UTC": lambda a: {**a, "created": "2026-03-01T12:00:00+02:00"},
    "created not ISO": lambda a: {**a, "created": "yesterday"},
    "config not a mapping": lambda a: {**a, "config": "- 1\n- 2\n"},
    "config bad YAML": lambda a: {**a, "config": "a: [1, 2\n"},
    "overrides not strings": lambda a: {**a, "overrides": ["a=1", 2]},
    "overrides bad JSON": lambda a: {**a, "overrides": "[a=1"},
    "controller not str": lambda a: {**a, "controller": 1},
}


@pytest.mark.parametrize("mutate", BAD_DATASETS.values(), ids=BAD_DATASETS.keys())
def test_invalid_datasets_are_rejected(tmp_path, mutate):
    with pytest.raises(RunLogError) as info:
        write_run(tmp_path / "run.h5", mutate(make_datasets()), make_attrs())
    assert "\n" not in str(info.value)
    assert leftovers(tmp_path) == []


@pytest.mark.parametrize("mutate", BAD_ATTRS.values(), ids=BAD_ATTRS.keys())
def test_invalid_attributes_are_rejected(tmp_path, mutate):
    with pytest.raises(RunLogError) as info:
        write_run(tmp_path / "run.h5", make_datasets(), mutate(make_attrs()))
    assert "\n" not in str(info.value)
    assert leftovers(tmp_path) == []


def test_nan_is_accepted_only_after_a_divergence(tmp_path):
    data = make_datasets()
    data["payload/position"] = data["payload/position"].copy()
    data["payload/position"][-1] = np.nan
    data.update(compute_errors(data))
    with pytest.raises(RunLogError, match="NaN"):
        write_run(tmp_path / "run.h5", data, make_attrs())
    log = load_run(write_run(tmp_path / "run.h5", data, make_attrs(status="diverged")))
    assert np.isnan(log["payload/position"][-1]).all() and np.isnan(log["errors/payload_position"][-1]).all()
    assert np.isfinite(log["payload/position"][:-1]).all()


# --------------------------------------------------------------------------------------------
# Atomicity
# --------------------------------------------------------------------------------------------


def _fail_after(monkeypatch, calls: int, exc: BaseException) -> None:
    """Make h5py's create_dataset raise on call number `calls` (the temp file exists by then)."""
    original = h5py.Group.create_dataset
    count = {"n": 0}

    def create_dataset(self, *args, **kwargs):
        count["n"] += 1
        if count["n"] == calls:
            raise exc
        return original(self, *args, **kwargs)

    monkeypatch.setattr(h5py.Group, "create_dataset", create_dataset)


@pytest.mark.parametrize(
    "exc", [OSError("disk full"), KeyboardInterrupt()], ids=["OSError", "KeyboardInterrupt"]
)
def test_failure_midway_leaves_nothing(tmp_path, monkeypatch, exc):
    seen = []
    original = runlog._create_group

    def spy(parent, name):  # proves the temporary file was really created before the failure
        seen.append(leftovers(tmp_path))
        return original(parent, name)

    monkeypatch.setattr(runlog, "_create_group", spy)
    _fail_after(monkeypatch, 10, exc)
    with pytest.raises(type(exc)):
        write_run(tmp_path / "run.h5", make_datasets(), make_attrs())
    assert seen and seen[0][0].startswith(".run.h5.tmp-")
    assert leftovers(tmp_path) == []


def test_failed_rewrite_leaves_the_good_file_untouched(tmp_path, monkeypatch):
    path = write_run(tmp_path / "run.h5", make_datasets(seed=1), make_attrs())
    before = path.read_bytes()
    with pytest.raises(RunLogError):  # invalid input: rejected before anything is written
        write_run(path, {**make_datasets(seed=2), "cables/length": np.zeros((50, 3))}, make_attrs())
    _fail_after(monkeypatch, 20, OSError("disk full"))
    with pytest.raises(OSError, match="disk full"):
        write_run(path, make_datasets(seed=2), make_attrs())
    assert path.read_bytes() == before
    assert leftovers(tmp_path) == ["run.h5"]
    load_run(path)


def test_rewrite_replaces(tmp_path):
    path = write_run(tmp_path / "run.h5", make_datasets(seed=1), make_attrs())
    write_run(path, make_datasets(seed=2), make_attrs(status="interrupted"))
    log = load_run(path)
    assert log.attrs["status"] == "interrupted"
    assert log["payload/position"].tobytes() == make_datasets(seed=2)["payload/position"].tobytes()
    assert leftovers(tmp_path) == ["run.h5"]


# --------------------------------------------------------------------------------------------
# Determinism
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("compression", [None, "lzf"])
def test_identical_inputs_give_identical_bytes(tmp_path, compression):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    a = write_run(tmp_path / "a" / "run.h5", make_datasets(), make_attrs(), compression=compression)
    time.sleep(1.1)  # HDF5 object timestamps have a resolution of one second
    b = write_run(tmp_path / "b" / "run.h5", make_datasets(), make_attrs(), compression=compression)
    assert a.read_bytes() == b.read_bytes()
    c = write_run(
        tmp_path / "c.h5",
        make_datasets(),
        make_attrs(created="2026-03-01T12:00:01Z"),
        compression=compression,
    )
    assert c.read_bytes() != a.read_bytes()


def test_compressed_round_trip(tmp_path):
    data = make_datasets()
    log = load_run(write_run(tmp_path / "run.h5", data, make_attrs(), compression="lzf"))
    for name, value in data.items():
        assert log[name].tobytes() == value.tobytes(), name
    with pytest.raises(RunLogError):
        write_run(tmp_path / "x.h5", data, make_attrs(), compression="szip")


# --------------------------------------------------------------------------------------------
# Corrupt, missing or foreign files
# --------------------------------------------------------------------------------------------


def _truncate(p: Path) -> None:
    p.write_bytes(p.read_bytes()[: p.stat().st_size // 2])


def _random_bytes(p: Path) -> None:
    p.write_bytes(np.random.default_rng(0).integers(0, 256, 100_000, dtype=np.uint8).tobytes())


def _set_attr(name, value):
    def edit(p: Path) -> None:
        with h5py.File(p, "r+") as f:
            f.attrs[name] = value

    return edit


def _edit(fn):
    def edit(p: Path) -> None:
        with h5py.File(p, "r+") as f:
            fn(f)

    return edit


CORRUPTIONS = {
    "truncated": _truncate,
    "random bytes": _random_bytes,
    "empty": lambda p: p.write_bytes(b""),
    "wrong schema": _set_attr("schema", "something-else/2"),
    "no schema": _edit(lambda f: f.attrs.__delitem__("schema")),
    "missing dataset": _edit(lambda f: f.__delitem__("cables/tension")),
    "extra dataset": _edit(lambda f: f.create_dataset("payload/extra", data=np.zeros(3))),
    "wrong units": _edit(lambda f: f["payload/position"].attrs.__setitem__("units", "mm")),
    "no frame": _edit(lambda f: f["payload/position"].attrs.__delitem__("frame")),
    "wrong shape": _edit(
        lambda f: (f.__delitem__("cables/length"), f.create_dataset("cables/length", data=np.zeros((50, 3))))
    ),
    "bad status": _set_attr("status", "finished"),
}


@pytest.mark.parametrize("corrupt", CORRUPTIONS.values(), ids=CORRUPTIONS.keys())
def test_corrupt_file_raises_naming_the_path(tmp_path, corrupt):
    path = write_run(tmp_path / "run.h5", make_datasets(), make_attrs())
    corrupt(path)
    with pytest.raises(RunLogError) as info:
        load_run(path)
    message = str(info.value)
    assert str(path) in message and "\n" not in message


@pytest.mark.parametrize("name", ["missing.h5", "."], ids=["missing", "directory"])
def test_missing_file_raises_naming_the_path(tmp_path, name):
    path = tmp_path / name
    with pytest.raises(RunLogError) as info:
        load_run(path)
    assert str(path) in str(info.value) and "\n" not in str(info.value)


# --------------------------------------------------------------------------------------------
# JSON
# --------------------------------------------------------------------------------------------


def test_write_json_atomic(tmp_path):
    obj = {"a": np.float64(0.1), "b": np.arange(3), "c": [np.nan, np.inf, 1.5], "d": (1, "x"), "e": None}
    path = write_json_atomic(tmp_path / "metrics.json", obj)
    assert leftovers(tmp_path) == ["metrics.json"]
    assert json.loads(path.read_text()) == {
        "a": 0.1,
        "b": [0, 1, 2],
        "c": [None, None, 1.5],
        "d": [1, "x"],
        "e": None,
    }
    before = path.read_bytes()
    with pytest.raises(TypeError):
        write_json_atomic(path, {"bad": object()})
    assert path.read_bytes() == before and leftovers(tmp_path) == ["metrics.json"]


def test_docs_runlog_is_the_schema():
    """docs/RUNLOG.md is generated from SCHEMA; regenerate it when the schema changes."""
    doc = (Path(__file__).resolve().parents[1] / "docs" / "RUNLOG.md").read_text()
    assert doc.endswith(schema_markdown())
