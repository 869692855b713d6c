"""Model mismatch (issue 12, effect 3): the controller's model, a second PlantParams bundle.

Zero mismatch (explicitly configured) is bit-identical to the nominal run; a fixed offset changes
exactly the controller's values; draws follow their distributions; the same seed gives the same
bits in two processes; a changed m0 moves F_d of (26) by exactly what (26) predicts; bad specs
are refused with one line (exit 2 from the CLI, nothing written)."""

from __future__ import annotations

import dataclasses
import hashlib
import subprocess
import sys

import numpy as np
import pytest
from scipy import stats

import cable_yaw
from cable_yaw import distributions as dd
from cable_yaw.config import EvalConfig, MismatchConfig, RunConfig, SimConfig
from cable_yaw.control.state import make_ctrl_state
from cable_yaw.model_mismatch import FIELDS, make_controller_model
from cable_yaw.params import ParameterError, make_plant_params
from cable_yaw.plant.state import CABLE_Q, SLOT_V0, SLOT_X0, cable_base
from cable_yaw.sim.runner import prepare
from tests.helpers import random_state
from tests.reference import control_laws as ref
from tests.test_control_pinning import _payload_reference, _run_cooperative

SHORT = ["sim.t_end=3"]


def fixed(value: float, mode: str = "relative") -> dict:
    return {"dist": "fixed", "mode": mode, "value": value}


def run_cfg(**mismatch) -> RunConfig:
    return RunConfig(
        mismatch=MismatchConfig(**mismatch), sim=SimConfig(t_end=1.0), eval=EvalConfig([0.0, 1.0])
    )


def digests(result) -> dict[str, str]:
    return {
        k: hashlib.sha256(np.ascontiguousarray(v).tobytes()).hexdigest() for k, v in result.datasets.items()
    }


ZERO = [
    "mismatch.inertia_scaling=independent",
    *(f"mismatch.{f}={{dist:fixed,mode:relative,value:0.0}}" for f in FIELDS if f != "attachment_points"),
    "mismatch.attachment_points={dist:fixed,mode:absolute,value:0.0}",
]


def test_zero_mismatch_is_bit_identical_to_nominal():
    """Every field of the controller's model explicitly offset by 0: a different bundle (rebuilt,
    inverses recomputed) with the same values, so the same bits in every dataset."""
    pp = prepare(cable_yaw.compose([*SHORT, *ZERO]))
    assert pp.PC is not None and pp.PC is not pp.P  # the mismatch path ran
    nominal = cable_yaw.simulate(cable_yaw.compose(SHORT))
    zero = cable_yaw.simulate(cable_yaw.compose([*SHORT, *ZERO]))
    assert zero.status == nominal.status and digests(zero) == digests(nominal)
    assert "controller_model" in zero.attrs and "controller_model" not in nominal.attrs


def _same(a, b) -> bool:
    if isinstance(a, tuple) and hasattr(a, "_fields"):  # a nested bundle (PlantParams.aero)
        return type(a) is type(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    return np.array_equal(np.asarray(a), np.asarray(b))


CASES = [  # field, spec, PlantParams name, expected controller value from the plant's P
    ("payload_mass", fixed(0.1), "m0", lambda P: P.m0 * 1.1),
    ("payload_mass", fixed(-0.5, "absolute"), "m0", lambda P: P.m0 - 0.5),
    ("quad_mass", fixed(-0.2), "m", lambda P: P.m * 0.8),
    ("cable_length", fixed(0.05, "absolute"), "l0", lambda P: P.l0 + 0.05),
    ("cable_stiffness", fixed(0.3), "k", lambda P: P.k * 1.3),
    ("cable_damping", fixed(-0.3), "c", lambda P: P.c * 0.7),
    ("torque_coefficient", fixed(0.1), "c_tau", lambda P: P.c_tau * 1.1),
    ("rotor_time_constant", fixed(0.01, "absolute"), "tau_m", lambda P: P.tau_m + 0.01),
    ("attachment_points", fixed(0.01, "absolute"), "rho", lambda P: P.rho + 0.01),
]


@pytest.mark.parametrize(("field", "spec", "name", "expected"), CASES)
def test_fixed_offset_changes_exactly_the_controllers_value(field, spec, name, expected):
    pp = prepare(run_cfg(**{field: spec}))
    P0 = make_plant_params(pp.cfg.plant)
    for f in P0._fields:  # the plant is untouched
        assert _same(getattr(pp.P, f), getattr(P0, f)), f
    np.testing.assert_array_equal(getattr(pp.PC, name), expected(P0))
    derived = {"J0inv", "Jinv"}
    for f in set(P0._fields) - {name} - derived:  # and nothing else of the model moved
        assert _same(getattr(pp.PC, f), getattr(P0, f)), f
    record = pp.effect_attrs["controller_model"]
    key = {"m": "quad_masses", "rho": "attachment_points"}.get(name, field)
    np.testing.assert_array_equal(record[key], expected(P0))


def test_payload_mass_reaches_the_control_parameters():
    """h_x0 / m0 of (43) (Q9 reading) uses the controller's m0; P^dagger (32) its rho."""
    pp0 = prepare(run_cfg())
    pp = prepare(run_cfg(payload_mass=fixed(0.25), attachment_points=fixed(0.02, "absolute")))
    assert pp.C.hx0 == pytest.approx(pp0.C.hx0 / 1.25, rel=1e-15)
    PPt = ref.distribution_matrix(pp.P.rho + 0.02)
    np.testing.assert_allclose(pp.C.Pdag, PPt.T @ np.linalg.inv(PPt @ PPt.T), rtol=1e-13, atol=1e-15)
    assert not np.allclose(pp.C.Pdag, pp0.C.Pdag)


@pytest.mark.parametrize("scaling", ["together", "independent"])
def test_inertia_scaling(scaling):
    """together: J0' = (1 + x) J0 (one draw); independent: each principal moment its own draw."""
    spec = {"dist": "uniform", "mode": "relative", "low": -0.2, "high": 0.2}
    pp = prepare(run_cfg(seed=7, inertia_scaling=scaling, payload_inertia=spec, quad_inertia=spec))
    J0, J0c = np.asarray(pp.P.J0).reshape(3, 3), np.asarray(pp.PC.J0).reshape(3, 3)
    k = FIELDS["payload_inertia"][1]
    x = dd.stream(7, k).uniform(-0.2, 0.2, (3,) if scaling == "independent" else (1,))
    np.testing.assert_allclose(np.diag(J0c), np.diag(J0) * (1 + x), rtol=1e-15)
    np.testing.assert_allclose(np.asarray(pp.PC.J0inv).reshape(3, 3) @ J0c, np.eye(3), atol=1e-13)
    f = np.diagonal(pp.PC.J, axis1=1, axis2=2) / np.diagonal(pp.P.J, axis1=1, axis2=2)
    if scaling == "together":
        np.testing.assert_allclose(f, f[:, :1] * np.ones(3), rtol=1e-14)
    else:
        assert np.ptp(f, axis=1).min() > 0
    assert np.all(np.abs(f - 1) <= 0.2) and np.all(np.linalg.eigvalsh(pp.PC.J) > 0)
    np.testing.assert_allclose(
        np.einsum("nij,njk->nik", pp.PC.Jinv, pp.PC.J), np.tile(np.eye(3), (4, 1, 1)), atol=1e-12
    )


def test_full_inertia_scaled_in_its_principal_axes():
    P = make_plant_params(
        dataclasses.replace(RunConfig().plant, payload_inertia=[[0.5, 0.01, 0], [0.01, 0.02, 0], [0, 0, 0.5]])
    )
    spec = {"dist": "fixed", "mode": "relative", "value": 0.1}
    cfg = MismatchConfig(inertia_scaling="independent", payload_inertia=spec)
    PC, _ = make_controller_model(cfg, P)
    J0, J0c = np.asarray(P.J0).reshape(3, 3), np.asarray(PC.J0).reshape(3, 3)
    np.testing.assert_allclose(J0c, 1.1 * J0, rtol=1e-13, atol=1e-16)


N_DRAWS = 40000


@pytest.mark.parametrize(
    ("spec", "law"),
    [
        ({"dist": "normal", "mean": 0.05, "std": 0.1}, stats.norm(0.05, 0.1)),
        ({"dist": "uniform", "low": -0.2, "high": 0.3}, stats.uniform(-0.2, 0.5)),
        (
            {"dist": "truncnormal", "mean": 0.0, "std": 0.2, "low": -0.1, "high": 0.3},
            stats.truncnorm(-0.5, 1.5, 0.0, 0.2),
        ),
        ({"dist": "lognormal", "mean": 0.0, "std": 0.3}, stats.norm(0.0, 0.3)),  # of ln(value / base)
    ],
)
def test_draws_follow_the_configured_distribution(spec, law):
    """40000 seeded draws of the relative factor of m_i (n = 40000 quadrotors' worth, by
    :func:`dd.realise` as make_controller_model calls it). Bounds: sample mean within 5
    standard errors of the law's mean (false alarm 6e-7), sample std within 5 % of the law's
    (its standard error is < 0.5 % here), and the Kolmogorov-Smirnov test does not reject at
    p < 1e-4; bounded laws never leave their support."""
    s = dd.parse("mismatch.quad_mass", {**spec, "mode": "relative"}, (dd.RELATIVE,), -0.6)
    v = dd.realise("mismatch.quad_mass", s, 0.6, (N_DRAWS,), 3, FIELDS["quad_mass"][1])
    x = np.log(v / 0.6) if spec["dist"] == "lognormal" else v / 0.6 - 1.0
    assert abs(x.mean() - law.mean()) < 5 * law.std() / np.sqrt(N_DRAWS)
    assert abs(x.std() / law.std() - 1) < 0.05
    assert stats.kstest(x, law.cdf).pvalue > 1e-4
    if "low" in spec:
        assert x.min() >= spec["low"] - 1e-12 and x.max() <= spec["high"] + 1e-12
    v2 = dd.realise("mismatch.quad_mass", s, 0.6, (N_DRAWS,), 3, FIELDS["quad_mass"][1])
    assert np.array_equal(v, v2)  # seeded


def test_streams_are_independent_per_field():
    """Switching another field's draw on leaves a field's draw unchanged (one stream each)."""
    spec = {"dist": "normal", "mode": "relative", "mean": 0.0, "std": 0.05}
    P = make_plant_params()
    a, _ = make_controller_model(MismatchConfig(seed=5, quad_mass=spec), P)
    b, _ = make_controller_model(MismatchConfig(seed=5, quad_mass=spec, payload_mass=spec), P)
    c, _ = make_controller_model(MismatchConfig(seed=6, quad_mass=spec), P)
    assert np.array_equal(a.m, b.m) and not np.array_equal(a.m, c.m)
    assert a.m0 == P.m0 != b.m0


_PROBE = """
import hashlib, numpy as np, cable_yaw
r = cable_yaw.simulate(cable_yaw.compose(["sim.t_end=0.5", "mismatch=example", "actuators=example"]))
h = hashlib.sha256()
for k in sorted(r.datasets):
    h.update(np.ascontiguousarray(r.datasets[k]).tobytes())
h.update(repr(sorted(r.prepared.effect_attrs.items())).encode())
print(h.hexdigest())
"""


def test_same_seed_same_bits_in_two_processes():
    procs = [
        subprocess.Popen([sys.executable, "-c", _PROBE], stdout=subprocess.PIPE, text=True) for _ in range(2)
    ]
    out = [p.communicate(timeout=600)[0].strip() for p in procs]
    assert all(p.returncode == 0 for p in procs)
    assert len(out[0]) == 64 and out[0] == out[1]


def test_changed_m0_moves_Fd_by_what_26_predicts(rng):
    """(26) F_d = m0 (-k_x0 e_x0 - k_v0 e_v0 + a0d - g e3) - Delta_x0 - sum q q^T Delta_xi on a
    random state: the plant's m0 against the controller's m0' = 1.3 m0 changes F_d by exactly
    (m0' - m0) times the bracket, and each F_d is the numpy transcription of (26)."""
    pp = prepare(run_cfg(payload_mass=fixed(0.3)))
    nominal = dataclasses.replace(pp, P=make_plant_params(pp.cfg.plant))
    model = dataclasses.replace(pp, P=pp.PC)  # the bundle the loop passes to the cooperative layer
    for _ in range(10):
        y = random_state(rng, nominal.P)
        tau = float(rng.uniform(0, 40))
        pref = _payload_reference(tau, pp.TP.TP)
        est_x0, est_xi = rng.normal(size=3), rng.normal(size=(4, 3))
        Fd = []
        for p in (nominal, model):
            CS = make_ctrl_state(4)
            CS.est_x0[:], CS.est_xi[:] = est_x0, est_xi
            _run_cooperative(tau, y, p, CS, np.zeros_like(y), pref)
            Fd.append(CS.Fd.copy())
        x0, v0 = y[SLOT_X0 : SLOT_X0 + 3], y[SLOT_V0 : SLOT_V0 + 3]
        q = np.stack([y[cable_base(i) + CABLE_Q : cable_base(i) + CABLE_Q + 3] for i in range(4)])
        bracket = (
            -pp.C.kx0 * (x0 - pref["x0d"])
            - pp.C.kv0 * (v0 - pref["v0d"])
            + pref["a0d"]
            - pp.P.g * np.array([0, 0, 1.0])
        )
        np.testing.assert_allclose(Fd[1] - Fd[0], (pp.PC.m0 - nominal.P.m0) * bracket, rtol=1e-11, atol=1e-11)
        for p, F in zip((nominal, model), Fd, strict=True):
            want = ref.payload_force(
                x0,
                v0,
                pref["x0d"],
                pref["v0d"],
                pref["a0d"],
                est_x0,
                q,
                est_xi,
                p.P.m0,
                p.P.g,
                pp.C.kx0,
                pp.C.kv0,
            )
            np.testing.assert_allclose(F, want, rtol=1e-12, atol=1e-12)


BAD = [
    (
        {"payload_mass": {"dist": "normal", "mode": "relative", "mean": 0.0, "std": 0.3}},
        "mismatch.payload_mass.mean",
    ),
    ({"payload_mass": fixed(-1.0)}, "mismatch.payload_mass.value"),
    ({"payload_mass": fixed(-1.87, "absolute")}, "mismatch.payload_mass.value"),
    ({"quad_mass": {"dist": "uniform", "low": -1.2, "high": 0.1}}, "mismatch.quad_mass.low"),
    (
        {"cable_length": {"dist": "truncnormal", "mean": 0, "std": 0.1, "low": 0.2, "high": 0.1}},
        "mismatch.cable_length.high",
    ),
    ({"cable_stiffness": {"dist": "normal", "mean": 0, "std": -0.1}}, "mismatch.cable_stiffness.std"),
    ({"payload_inertia": fixed(0.1, "absolute")}, "mismatch.payload_inertia.mode"),
    ({"attachment_points": fixed(0.1, "relative")}, "mismatch.attachment_points.mode"),
    (
        {"rotor_time_constant": {"dist": "lognormal", "mode": "absolute", "mean": 0, "std": 0.1}},
        "mismatch.rotor_time_constant.mode",
    ),
    ({"cable_damping": {"dist": "gamma"}}, "mismatch.cable_damping.dist"),
    ({"cable_damping": {"dist": "fixed", "value": 0.1, "std": 1}}, "mismatch.cable_damping.std"),
    ({"cable_damping": {"dist": "uniform", "low": 0.1}}, "mismatch.cable_damping.high"),
    ({"cable_damping": "10%"}, "mismatch.cable_damping"),
    ({"seed": -1}, "mismatch.seed"),
    ({"seed": 1.5}, "mismatch.seed"),
    ({"seed": True}, "mismatch.seed"),
    ({"inertia_scaling": "some"}, "mismatch.inertia_scaling"),
]


@pytest.mark.parametrize(("kw", "field"), BAD)
def test_bad_specs_are_refused_with_one_line(kw, field):
    with pytest.raises(ParameterError) as e:
        make_controller_model(MismatchConfig(**kw), make_plant_params())
    msg = str(e.value)
    assert msg.startswith(field) and "\n" not in msg, msg


def test_allowed_edges():
    """A relative offset above -100 %, an absolute one leaving a damping at exactly 0, a normal
    with mean - 4 std just above the bound, and an unbounded lognormal are accepted."""
    P = make_plant_params()
    PC, _ = make_controller_model(
        MismatchConfig(payload_mass=fixed(-0.99), cable_damping=fixed(-70.0, "absolute")), P
    )
    assert PC.m0 == pytest.approx(0.0187) and PC.c == 0.0
    make_controller_model(MismatchConfig(payload_mass={"dist": "normal", "mean": 0, "std": 0.249}), P)
    PC, _ = make_controller_model(
        MismatchConfig(payload_mass={"dist": "lognormal", "mean": 0, "std": 2.0}), P
    )
    assert PC.m0 > 0


def test_a_drawn_value_out_of_range_is_refused():
    """A normal whose tail is allowed by the 4-sigma rule can still (rarely) draw past the
    bound: that draw is refused naming the field and the seed, never run."""
    s = dd.parse("f", {"dist": "normal", "mean": 0.0, "std": 0.24}, (dd.RELATIVE,), None)
    with pytest.raises(ParameterError, match=r"^f = .*seed 0"):
        dd.realise("f", s, 1.0, (10**6,), 0, 0)


def test_cli_refuses_a_negative_mass_distribution(tmp_path):
    out = tmp_path / "never"
    p = subprocess.run(
        [sys.executable, "-m", "cable_yaw.cli", "run", "sim.t_end=1",
         "mismatch.payload_mass={dist:normal,mean:0,std:0.5}", f"hydra.run.dir={out}"],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "mismatch.payload_mass.mean" in lines[0], p.stderr
    assert not out.exists()
