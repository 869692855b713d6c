"""Actuator errors (issue 12, effect 6): per-rotor thrust gain and time constant, thrust noise.

The rotor law (60) with a true rotor's gain g and time constant tau is pinned against numpy on
random states; the thrust gain scales the produced thrust exactly (g f_cmd at steady state); the
noise enters the force and moment of (22), (23) exactly as a shift of the rotor thrusts and not
the rotor states; the noise has the configured mean, variance and no correlation from step to
step; zero errors (explicitly configured) are bit-identical to the nominal run; bad values are
refused with one line (exit 2, nothing written); the drawn values reach the log."""

from __future__ import annotations

import hashlib
import subprocess
import sys

import numpy as np
import pytest

import cable_yaw
from cable_yaw import distributions as dd
from cable_yaw import load_run
from cable_yaw.config import ActuatorsConfig
from cable_yaw.params import ParameterError, make_plant_params, make_step_params
from cable_yaw.plant.actuator_errors import (
    KEY_GAIN,
    KEY_TAU,
    make_actuator_errors,
    noise_table,
    remove_thrust_noise,
    true_rotor_inputs,
)
from cable_yaw.plant.dynamics import rhs
from cable_yaw.plant.state import hover_rotor_thrusts, hover_state, rotor_base, state_size
from cable_yaw.sim.integrator import make_workspace, step
from cable_yaw.sim.runner import prepare
from tests.helpers import random_state

SPREAD = {"dist": "uniform", "mode": "relative", "low": -0.3, "high": 0.3}


def errored_plant(seed=1, model="elastic_exact"):
    """The plant and the held-input array of its true rotors (n, 12) [commands | g | tau]."""
    P = make_plant_params(cable_yaw.PlantConfig(model=model))
    cfg = ActuatorsConfig(seed=seed, thrust_coefficient=SPREAD, time_constant=SPREAD)
    return P, make_actuator_errors(cfg, P)[0]


def gains_taus(rotors):
    return rotors[:, 4:8], rotors[:, 8:12]


def with_commands(rotors, c):
    out = rotors.copy()
    out[:, :4] = c
    return out


def rotor_slots(n):
    return np.concatenate([rotor_base(n, i) + np.arange(4) for i in range(n)])


def _rhs(y, P, fcmd):
    dy, T = np.zeros_like(y), np.zeros(P.n)
    rhs(y, P, fcmd, np.zeros((P.n + 1, 6)), dy, T)
    return dy


@pytest.mark.parametrize("model", ["elastic_exact", "paper_rigid_coupled"])
def test_rotor_law_per_rotor_gain_and_time_constant(rng, model):
    """(60) f' = (g f_cmd - f) / tau per rotor; every other derivative is the nominal plant's
    (the gain and time constant act on the rotor states only)."""
    P, rotors = errored_plant(model=model)
    g, tau = gains_taus(rotors)
    assert rotors.shape == (P.n, 12) and np.ptp(g) > 0 and np.ptp(tau) > 0
    rs = rotor_slots(P.n)
    for _ in range(20):
        y = random_state(rng, P, rotor_thrust=2.0)
        fcmd = rng.uniform(0, 4, (P.n, 4))
        dy, dy0 = _rhs(y, P, with_commands(rotors, fcmd)), _rhs(y, P, fcmd)
        want = (g * fcmd - y[rs].reshape(P.n, 4)) / tau
        np.testing.assert_allclose(dy[rs].reshape(P.n, 4), want, rtol=1e-14, atol=1e-12)
        other = np.setdiff1d(np.arange(state_size(P.n)), rs)
        assert np.array_equal(dy[other], dy0[other])


def test_thrust_gain_scales_the_produced_thrust():
    """Held commands for 40 of the slowest time constants: each rotor's thrust settles at
    g_ij f_cmd (the lag's residue e^-40 is 4e-18 of the step), and after one of its own time
    constants it has covered 1 - 1/e of the way (RK4 on the linear lag: error ~ (h/tau)^4)."""
    P, rotors = errored_plant(seed=4)
    g, tau = gains_taus(rotors)
    S = make_step_params()
    c = hover_rotor_thrusts(P) * 1.01
    y = hover_state(P, x0=np.array([0.0, 0.0, -5.0]))
    f0 = y[rotor_slots(P.n)].reshape(P.n, 4).copy()
    ws, dist = make_workspace(P.n), np.zeros((P.n + 1, 6))
    target = g * c
    hist = []
    k_end = int(np.ceil(40 * tau.max() / S.h))
    for _ in range(k_end):
        step(y, S, P, with_commands(rotors, c), dist, ws)
        hist.append(y[rotor_slots(P.n)].reshape(P.n, 4).copy())
    np.testing.assert_allclose(hist[-1], target, rtol=1e-13)
    t = S.h * np.arange(1, k_end + 1)[:, None, None]
    exact = target + (f0 - target) * np.exp(-t / tau)
    np.testing.assert_allclose(np.array(hist), exact, rtol=0, atol=1e-6)  # RK4: (h/tau)^5/120 per step


@pytest.mark.parametrize("errors", [False, True])
@pytest.mark.parametrize("model", ["elastic_exact", "paper_rigid_coupled"])
def test_thrust_noise_acts_on_the_thrust_not_the_rotor_state(rng, model, errors):
    """Over a step with the noise w the plant sees the produced thrusts f + w (every non-rotor
    derivative is the plant's at rotor thrusts f + w, bit for bit) while the rotor law (60) is
    the noise-free one, (g c - f) / tau (to round-off: (c + w/g) - (f + w)); after the step the
    rotor states carry no noise (the noise-free step's to round-off), the body rates do."""
    P, rotors = errored_plant(model=model)
    if not errors:
        rotors = np.zeros((P.n, 4))
    S, rs = make_step_params(), rotor_slots(P.n)
    other = np.setdiff1d(np.arange(state_size(P.n)), rs)
    for _ in range(10):
        y = random_state(rng, P, rotor_thrust=2.0)
        c, w = rng.uniform(0, 4, (P.n, 4)), rng.normal(0, 0.3, (1, P.n, 4))
        y1 = y.copy()
        fc = true_rotor_inputs(y1, c, w, 0, rotors.copy())
        c_in = with_commands(rotors, c)
        shifted = y.copy()
        shifted[rs] += w[0].ravel()
        assert np.array_equal(y1, shifted)
        noisy = _rhs(y1, P, fc)
        assert np.array_equal(noisy[other], _rhs(shifted, P, c_in)[other])
        np.testing.assert_allclose(noisy[rs], _rhs(y, P, c_in)[rs], rtol=1e-12, atol=1e-12)
        assert not np.allclose(noisy[other], _rhs(y, P, c_in)[other])
        y0 = y.copy()
        step(y0, S, P, c_in, np.zeros((P.n + 1, 6)), make_workspace(P.n))
        step(y1, S, P, fc, np.zeros((P.n + 1, 6)), make_workspace(P.n))
        remove_thrust_noise(y1, w, 0)
        np.testing.assert_allclose(y1[rs], y0[rs], rtol=0, atol=1e-13)
        assert not np.allclose(y1[other], y0[other])


def test_noise_has_the_configured_mean_variance_and_is_white():
    """2.5e5 samples of sigma = 0.3 N: |mean| < 5 sigma / sqrt(N) and the sample variance within
    5 standard errors (sigma^2 sqrt(2 / N)) of sigma^2 (false alarms 6e-7 each); the lag-1
    autocorrelation from step to step of each rotor below 5 / sqrt(N) (white)."""
    sigma, n_steps = 0.3, 62500
    w = noise_table(sigma, 11, n_steps, 1)
    N = w.size
    assert w.shape == (n_steps, 1, 4)
    assert abs(w.mean()) < 5 * sigma / np.sqrt(N)
    assert abs(w.var() - sigma**2) < 5 * sigma**2 * np.sqrt(2 / N)
    for j in range(4):
        x = w[:, 0, j]
        r1 = np.dot(x[1:], x[:-1]) / np.dot(x, x)
        assert abs(r1) < 5 / np.sqrt(n_steps)
    assert np.array_equal(w, noise_table(sigma, 11, n_steps, 1))
    assert noise_table(0.0, 11, n_steps, 1).shape == (0, 1, 4)


def test_drawn_rotors_are_what_the_config_asks():
    P, rotors = errored_plant(seed=9)
    g, tau = gains_taus(rotors)
    x = dd.stream(9, KEY_GAIN).uniform(-0.3, 0.3, (P.n, 4))
    np.testing.assert_array_equal(g, 1.0 + x)
    x = dd.stream(9, KEY_TAU).uniform(-0.3, 0.3, (P.n, 4))
    np.testing.assert_array_equal(tau, P.tau_m * (1.0 + x))
    pp = prepare(cable_yaw.compose(["actuators=example"]))
    P0 = make_plant_params(pp.cfg.plant)
    for f in P0._fields:  # the plant's bundle is untouched (its nested aero bundle field by field)
        a, b = getattr(pp.P, f), getattr(P0, f)
        pairs = zip(a, b, strict=True) if hasattr(a, "_fields") else [(a, b)]
        assert all(np.array_equal(np.asarray(x), np.asarray(y)) for x, y in pairs), f


SHORT = ["sim.t_end=3"]
ZERO = [
    "actuators.thrust_coefficient={dist:fixed,mode:relative,value:0.0}",
    "actuators.time_constant={dist:fixed,mode:absolute,value:0.0}",
    "actuators.thrust_noise_std=0.0",
]


def _digest(r):
    return {k: hashlib.sha256(np.ascontiguousarray(v).tobytes()).hexdigest() for k, v in r.datasets.items()}


def test_zero_actuator_errors_are_bit_identical_to_nominal():
    """Explicit zero errors: the rotors are the nominal ones (the nominal kernel path; the
    per-rotor path is pinned above), the log says so, and the bits are the nominal run's."""
    pp = prepare(cable_yaw.compose([*SHORT, *ZERO]))
    assert pp.rotors.shape == (4, 4) and pp.effect_attrs["actuators"]["thrust_noise_std"] == 0.0
    a = cable_yaw.simulate(cable_yaw.compose(SHORT))
    b = cable_yaw.simulate(cable_yaw.compose([*SHORT, *ZERO]))
    assert _digest(a) == _digest(b) and "actuators" in b.attrs and "actuators" not in a.attrs


def test_noise_changes_the_run_and_is_seeded():
    runs = [
        cable_yaw.simulate(
            cable_yaw.compose([*SHORT, "actuators.thrust_noise_std=0.05", f"actuators.seed={s}"])
        )
        for s in (1, 1, 2)
    ]
    assert _digest(runs[0]) == _digest(runs[1]) != _digest(runs[2])
    assert not np.array_equal(
        runs[0].datasets["payload/position"],
        cable_yaw.simulate(cable_yaw.compose(SHORT)).datasets["payload/position"],
    )


BAD = [
    ({"thrust_noise_std": -0.1}, "actuators.thrust_noise_std"),
    ({"thrust_noise_std": "loud"}, "actuators.thrust_noise_std"),
    (
        {"thrust_coefficient": {"dist": "fixed", "mode": "absolute", "value": 0.1}},
        "actuators.thrust_coefficient.mode",
    ),
    ({"thrust_coefficient": {"dist": "fixed", "value": -1.0}}, "actuators.thrust_coefficient.value"),
    (
        {"time_constant": {"dist": "fixed", "mode": "absolute", "value": -0.033}},
        "actuators.time_constant.value",
    ),
    ({"time_constant": {"dist": "normal", "mean": 0.0, "std": 0.3}}, "actuators.time_constant.mean"),
    ({"seed": -3}, "actuators.seed"),
    ({"seed": "x"}, "actuators.seed"),
]


@pytest.mark.parametrize(("kw", "field"), BAD)
def test_bad_values_are_refused_with_one_line(kw, field):
    with pytest.raises(ParameterError) as e:
        make_actuator_errors(ActuatorsConfig(**kw), make_plant_params())
    assert str(e.value).startswith(field) and "\n" not in str(e.value), str(e.value)


def _cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "cable_yaw.cli", "run", *args], capture_output=True, text=True, timeout=300
    )


def test_cli_refuses_negative_noise_and_logs_the_drawn_values(tmp_path):
    out = tmp_path / "never"
    p = _cli("sim.t_end=1", "actuators.thrust_noise_std=-1", f"hydra.run.dir={out}")
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert "actuators.thrust_noise_std" in p.stderr and not out.exists()
    run = tmp_path / "run"
    p = _cli("sim.t_end=0.5", "mismatch=example", "actuators=example", f"hydra.run.dir={run}")
    assert p.returncode == 0, p.stderr
    log = load_run(run / "run.h5")
    pp = prepare(cable_yaw.compose(["sim.t_end=0.5", "mismatch=example", "actuators=example"]))
    assert log.attrs["controller_model"] == pp.effect_attrs["controller_model"]
    assert log.attrs["actuators"] == pp.effect_attrs["actuators"]
    assert np.array_equal(log.attrs["actuators"]["thrust_gain"], gains_taus(pp.rotors)[0])
    assert log.attrs["controller_model"]["payload_mass"] == pp.PC.m0
