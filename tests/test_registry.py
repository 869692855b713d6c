"""The registries of config choices (cable_yaw/registry.py): every registered option is
selectable by name, reaches the kernels as its own id, and nothing unregistered or undispatched
runs; the validation module; unknown keys of a schema group are refused."""

from __future__ import annotations

import dataclasses
import enum
import typing

import numpy as np
import pytest

from cable_yaw import config as cf
from cable_yaw import registry as R
from cable_yaw import validate
from cable_yaw.cli import main
from cable_yaw.cli.app import compose
from cable_yaw.config import RunConfig
from cable_yaw.control.attitude import DISPATCHED_CONTROLLERS, attitude_update
from cable_yaw.control.params import make_control_params
from cable_yaw.control.state import make_ctrl_state
from cable_yaw.io.runlog import yaml_load
from cable_yaw.params import ParameterError, _choice, _fail, _positive, make_plant_params
from cable_yaw.plant.state import hover_state
from cable_yaw.runs.provenance import config_yaml
from cable_yaw.scenario.wind import make_wind_params
from cable_yaw.sim.runner import prepare, simulate

# where each choice lands in the prepared parameters (None: folded into other values)
KERNEL_VALUE = {
    "delay.jitter_distribution": lambda pp: pp.E.DL.distribution,
    "plant.model": lambda pp: pp.P.model,
    "sim.integrator.method": lambda pp: pp.S.method,
    "controller.name": lambda pp: pp.C.controller,
    "controller.allocation": lambda pp: pp.C.allocation,
    "controller.yaw_antiwindup": lambda pp: int(pp.C.yaw_antiwindup),
    "controller.payload_att_gains": lambda pp: pp.C.payload_gains,
    "controller.cable_ff": lambda pp: pp.C.cable_ff,
    "controller.att_ff": lambda pp: pp.C.att_ff,
    "controller.accel_source": lambda pp: pp.C.accel_source,
    "controller.parallel_disturbance": lambda pp: int(not pp.C.parallel_projected),
    "controller.gc_integral_weight": lambda pp: int(pp.C.gc_c[2] != pp.C.gc_c[0]),
    "controller.estimator_x0_scaling": lambda pp: int(pp.C.hx0 > 0.5),
    "controller.attitude_integral": lambda pp: pp.C.attitude_integral,
    "traj.prep": lambda pp: pp.TP.TP.prep,  # the figure-eight's TrajParams
    "heading.mode": lambda pp: pp.HP.mode,
    "heading.viewpoint_from": lambda pp: pp.HP.viewpoint_from,
    "sim.log": lambda pp: pp.log_form,  # no kernel: what the runner writes
    "sim.log_dtype": lambda pp: pp.log_dtype,
    # folded into the turbulence intensities (scenario/wind.py); the validated id
    "wind.turbulence": lambda pp: make_wind_params(pp.cfg.wind).turbulence,
    # no kernel: how the controller's model is drawn (cable_yaw.model_mismatch), validated there
    "mismatch.inertia_scaling": lambda pp: R.INERTIA_SCALING.get(pp.cfg.mismatch.inertia_scaling).id,
}
OPTIONS = [(reg, opt) for reg in R.ALL.values() for opt in reg]


def _set(cfg: RunConfig, field: str, value) -> None:
    *path, last = field.split(".")
    node = cfg
    for p in path:
        node = getattr(node, p)
    setattr(node, last, value)


def _schema_type(field: str):
    cls = RunConfig
    *path, last = field.split(".")
    for p in path:
        cls = typing.get_type_hints(cls)[p]
        if hasattr(cls, "schema_for"):  # the trajectory family: the default (figure-eight) schema
            cls = cls.schema_for({})
    return typing.get_type_hints(cls)[last]


def test_every_choice_field_has_a_registry_and_is_typed_by_its_enum():
    assert set(KERNEL_VALUE) == set(R.ALL)
    for field, reg in R.ALL.items():
        assert _schema_type(field) is reg.enum, field
        assert [m.value for m in reg.enum] == list(reg.names)
        assert len(set(reg.ids)) == len(reg.ids) and all(isinstance(i, int) for i in reg.ids)


@pytest.mark.parametrize(("reg", "opt"), OPTIONS, ids=[f"{r.field}={o.name}" for r, o in OPTIONS])
def test_every_registered_option_reaches_the_kernel_as_its_id(reg, opt):
    cfg = RunConfig()
    _set(cfg, reg.field, opt.name)  # a plain string, as a user of the library would write it
    pp = prepare(cfg)
    assert KERNEL_VALUE[reg.field](pp) == opt.id
    cfg2 = RunConfig()
    _set(cfg2, reg.field, reg.enum[opt.name])  # the enum member, as Hydra gives it
    assert KERNEL_VALUE[reg.field](prepare(cfg2)) == opt.id


@pytest.mark.parametrize("field", list(R.ALL))
def test_an_unregistered_name_is_refused_in_one_line(field):
    cfg = RunConfig()
    _set(cfg, field, "no_such_option")
    with pytest.raises(ParameterError) as e:
        prepare(cfg)
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(f"{field} = 'no_such_option'")
    assert all(n in msg for n in R.ALL[field].names)


def test_every_registered_controller_has_a_kernel_branch():
    assert set(DISPATCHED_CONTROLLERS) == set(R.CONTROLLERS.ids)


def test_a_registered_but_undispatched_controller_is_refused(monkeypatch):
    fake = R.Option("half_registered", 99, "no kernel branch", "cable_yaw.control.dygc:make_own_params")
    monkeypatch.setitem(R.CONTROLLERS._options, fake.name, fake)
    cfg = RunConfig()
    cfg.controller.name = "half_registered"
    with pytest.raises(ParameterError, match=r"controller.name = 'half_registered': id 99 has no branch"):
        prepare(cfg)


def test_an_unknown_controller_id_never_runs_as_another():
    """The attitude kernel itself: an id without a branch gives NaN commands (not DYGC's), and
    the closed loop stops as diverged at once."""
    pp = prepare(RunConfig())
    bad = pp.C._replace(controller=max(R.CONTROLLERS.ids) + 1)
    P = make_plant_params()
    CS = make_ctrl_state(P.n)
    CS.u[:] = [0.0, 0.0, -5.0]
    CS.Rd[:] = np.eye(3).ravel()
    attitude_update(hover_state(P), P, bad, CS)
    assert np.isnan(CS.rotor_cmd).all() and np.isnan(CS.M_cmd).all()
    attitude_update(hover_state(P), P, pp.C, CS)  # the same state with the registered DYGC id
    assert np.isfinite(CS.rotor_cmd).all()
    pp.C = bad
    res = simulate(pp)
    assert res.status == "diverged" and res.status_reason == "non-finite state"
    assert res.status_time < -pp.TP.tau0 + 0.01


def test_registering_after_the_schema_was_built_fails_loudly():
    with pytest.raises(RuntimeError, match="after the schema enum"):
        R.CONTROLLERS.register("late", 42)
    r = R.Registry("x.y", "XY")
    r.register("a", 0)
    with pytest.raises(RuntimeError, match="twice"):
        r.register("b", 0)


def test_the_log_config_stores_plain_strings():
    for cfg in (RunConfig(), compose(["controller=tilt_prioritized", "heading.mode=fixed"])):
        data = yaml_load(config_yaml(cfg))
        for field in R.ALL:
            node = data
            for p in field.split("."):
                node = node[p]
            assert type(node) is str, field
        assert data["controller"]["name"] == str(cfg.controller.name)


def test_validation_module_is_the_api_and_the_old_names_still_work():
    assert _fail is validate.fail and _positive is validate.positive and _choice is validate.choice
    assert ParameterError is validate.ParameterError
    assert validate.positive("a.b", "2.5", "m") == 2.5
    with pytest.raises(ParameterError, match=r"^a.b = -1: must be a finite number > 0 \(m\)$"):
        validate.positive("a.b", -1, "m")
    assert validate.choice("c.d", "rot", R.CABLE_FF) == R.CABLE_FF.id("rot")
    assert validate.choice("c.d", "literal", ("smooth", "literal")) == 1
    assert validate.choice("c.d", cf.PrepMode.literal, ("smooth", "literal")) == 1


def test_enum_members_are_their_names():
    for reg in R.ALL.values():
        for m in reg.enum:
            assert isinstance(m, enum.StrEnum) and m == m.value and str(m) == m.value


@pytest.mark.parametrize(
    ("override", "expect"),
    [
        ("+gains.kbb=10", "gains.kbb: not a field of gains"),
        ("+plant.cable_len=1", "plant.cable_len: not a field of plant"),
        ("+sim.integrator.order=4", "sim.integrator.order: not a field of sim.integrator"),
        ("+foo=1", "foo: not a field of the config"),  # the top level: the same check (config.py)
        ("controller.allocation=clpi", "controller.allocation = 'clpi': must be one of clip, yaw_last"),
        ("controller=tilt_prioritized", None),
    ],
)
def test_cli_refuses_unknown_keys_and_options_in_one_line(override, expect, tmp_path, capsys):
    if expect is None:  # +controller.params.* of a controller is checked by its builder
        rc = main(["run", override, "+controller.params.p_xx=1", f"hydra.run.dir={tmp_path}/run"])
        expect = "controller.params.p_xx = 1: not a parameter of this controller"
    else:
        rc = main(["run", override, f"hydra.run.dir={tmp_path}/run"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "\n" not in err and expect in err
    assert not (tmp_path / "run").exists()


def test_controller_files_hold_only_their_own_settings():
    """conf/controller: the shared readings live in _readings.yaml; each controller's file
    pulls them in and sets its name (and its own parameters)."""
    from pathlib import Path

    conf = Path(__file__).resolve().parent.parent / "conf" / "controller"
    shared = set(yaml_load((conf / "_readings.yaml").read_text()))
    for name in R.CONTROLLERS.names:
        own = yaml_load((conf / f"{name}.yaml").read_text())
        assert own["defaults"] == ["_readings", "_self_"]
        assert not (set(own) - {"defaults", "name", "params"}) and own["name"] == name
        assert not shared & set(own)
    fields = {f.name for f in dataclasses.fields(cf.ControllerConfig)} - {"name", "params"}
    assert shared == fields
    for name in R.CONTROLLERS.names:
        assert make_control_params is not None and compose([f"controller={name}"]).controller.name == name


def test_configs_with_choice_enums_pickle_for_sweep_workers():
    import pickle

    cfg = compose(["controller=tilt_prioritized", "heading.mode=fixed", "controller.allocation=clip"])
    back = pickle.loads(pickle.dumps(cfg))
    assert back == cfg and back.controller.name is cf.ControllerName.tilt_prioritized
