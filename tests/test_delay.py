"""Delays (docs/MODEL.md §19.1): zero delays leave every log bit-identical, a delay of k plant
steps shifts what is read by exactly k steps (per link), jitter stays in its bounds with the
documented distribution and its seed, bad values are refused with one line (exit 2)."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

import cable_yaw
from cable_yaw.params import ParameterError
from cable_yaw.runs import run as run_mod
from cable_yaw.runs import size
from cable_yaw.sim import runner

H = 0.002  # the default plant step, s
# a short hover-and-step run (6 s) logged at every plant step
BASE = ["traj=step", "traj.ascent_time=2", "traj.hover_time=2", "sim.t_end=2"]
FAST_LOG = [*BASE, "sim.log_hz=500"]
OPTIONAL_GROUPS = ("measured", "received", "delays")


def _run(overrides):
    return cable_yaw.simulate(cable_yaw.compose(overrides))


def _same(a, b) -> bool:
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k], equal_nan=True) for k in a)


@pytest.fixture(scope="module")
def nominal():
    return _run(BASE)


def test_zero_delays_are_bit_identical_and_log_nothing_more(nominal):
    zero = ["delay.command=[0, 0, 0, 0]", "delay.cable_sensing=0.0", "delay.payload_sensing=0",
            "delay.attitude_sensing=0.0", "delay.seed=7"]  # fmt: skip
    r = _run([*BASE, *zero])
    assert _same(r.datasets, nominal.datasets)
    assert not [k for k in r.datasets if k.split("/")[0] in OPTIONAL_GROUPS]


def test_the_delay_path_with_zero_delays_is_bit_identical(nominal):
    """The ring buffers and the measured copy, forced on with zero delays, give the nominal bits
    (they copy exactly what the controllers read without them)."""
    pp = runner.prepare(cable_yaw.compose(BASE))
    pp.E = pp.E._replace(measure=True, DL=pp.E.DL._replace(sense_on=True, cmd_on=True))
    r = run_mod.finish(runner.simulate(pp))
    core = {k: v for k, v in r.datasets.items() if k.split("/")[0] not in OPTIONAL_GROUPS}
    assert _same(core, nominal.datasets)
    assert np.array_equal(r.datasets["received/force_command"], r.datasets["quadrotors/force_command"])
    assert np.array_equal(r.datasets["measured/payload_position"], r.datasets["payload/position"])
    assert not r.datasets["delays/command"].any()


@pytest.mark.parametrize("k", [1, 3, 5, 12])
def test_a_command_delay_of_k_steps_shifts_the_commands_by_k_steps(k):
    r = _run([*FAST_LOG, f"delay.command={k * H}"])
    u, ur = r.datasets["quadrotors/force_command"], r.datasets["received/force_command"]
    Rd, Rdr = r.datasets["quadrotors/attitude_desired"], r.datasets["received/attitude_desired"]
    assert np.array_equal(ur[k:], u[:-k]) and np.array_equal(Rdr[k:], Rd[:-k])
    assert np.array_equal(ur[:k], np.broadcast_to(u[0], ur[:k].shape))  # before: the first command
    assert np.all(r.datasets["delays/command"] == k * H)
    assert not np.array_equal(ur[k + 1 :], u[: -k - 1])  # not also a shift by k + 1


def test_command_delays_are_per_link():
    ks = [0, 2, 5, 7]
    r = _run([*FAST_LOG, f"delay.command=[{', '.join(str(k * H) for k in ks)}]"])
    u, ur = r.datasets["quadrotors/force_command"], r.datasets["received/force_command"]
    for i, k in enumerate(ks):
        assert np.array_equal(ur[k:, i], u[: len(u) - k, i]), i


@pytest.mark.parametrize(
    ("field", "paths"),
    [
        ("payload_sensing", [("measured/payload_position", "payload/position"),
                             ("measured/payload_attitude", "payload/attitude")]),
        ("cable_sensing", [("measured/cable_direction", "cables/direction"),
                           ("measured/cable_length", "cables/length")]),
        ("attitude_sensing", [("measured/quadrotor_attitude", "quadrotors/attitude"),
                              ("measured/quadrotor_angular_velocity", "quadrotors/angular_velocity")]),
    ],
)  # fmt: skip
def test_a_sensing_delay_of_k_steps_shifts_the_measured_state_by_k_steps(field, paths):
    """Sample s (every step logged) holds what was read at the last update of the layer that
    reads it (every 5 steps the cooperative layer, every step the attitude layer): the truth of
    that step minus k (step 0 before)."""
    k = 4
    r = _run([*FAST_LOG, f"delay.{field}={k * H}"])
    every = 1 if field == "attitude_sensing" else 5
    s = np.arange(r.datasets["tau"].shape[0])
    src = np.maximum(s - s % every - k, 0)
    for measured, truth in paths:
        m, t = r.datasets[measured], r.datasets[truth]
        assert np.array_equal(m, t[src]), measured
        assert not np.array_equal(m, t[np.maximum(s - s % every - k + 1, 0)]), measured
    # the links that are not delayed read the truth of the step
    others = {"payload_sensing": ("measured/cable_direction", "cables/direction"),
              "cable_sensing": ("measured/payload_velocity", "payload/velocity"),
              "attitude_sensing": ("measured/payload_position", "payload/position")}  # fmt: skip
    m, t = others[field]
    every = 1 if m.startswith("measured/quadrotor") else 5
    assert np.array_equal(r.datasets[m], r.datasets[t][s - s % every])


JITTER = ["delay.command=0.02", "delay.command_jitter=0.008", "delay.payload_sensing=0.004",
          "delay.payload_sensing_jitter=0.004"]  # fmt: skip


@pytest.fixture(scope="module")
def jittered():
    return _run([*FAST_LOG, *JITTER])


def test_jitter_is_bounded_uniform_on_the_steps_and_read_exactly(jittered):
    """The command delays (d = 10, J = 4 steps) take each of the 2J + 1 values with probability
    1/9: over M = 4 links x 3000 samples each count lies within 5 binomial standard deviations
    of M/9 (a false alarm below 1e-5 per count), and the mean within 5 sigma of d, sigma =
    sqrt(J (J + 1) / 3 / M) steps. Each received command is the one of the logged delay."""
    r = jittered
    steps = np.rint(r.datasets["delays/command"] / H).astype(int)
    assert np.allclose(steps * H, r.datasets["delays/command"], rtol=0, atol=1e-12)
    assert steps.min() >= 6 and steps.max() <= 14
    M = steps.size
    counts = np.bincount(steps.ravel() - 6, minlength=9)
    p = 1.0 / 9.0
    assert np.all(np.abs(counts - M * p) < 5.0 * np.sqrt(M * p * (1 - p))), counts
    assert abs(steps.mean() - 10.0) < 5.0 * np.sqrt(4 * 5 / 3 / M)
    u, ur = r.datasets["quadrotors/force_command"], r.datasets["received/force_command"]
    for s in range(20, len(u), 97):
        for i in range(4):
            assert np.array_equal(ur[s, i], u[s - steps[s, i], i])
    d0 = np.rint(r.datasets["delays/payload_sensing"] / H).astype(int)
    assert d0.min() == 0 and d0.max() == 4
    x, xm = r.datasets["payload/position"], r.datasets["measured/payload_position"]
    for s in range(20, len(x), 85):  # cooperative steps (multiples of 5)
        assert np.array_equal(xm[s], x[s - d0[s]])


def test_jitter_seed_reproduces_bits_and_another_seed_differs(jittered):
    again = _run([*FAST_LOG, *JITTER])
    assert _same(again.datasets, jittered.datasets)
    other = _run([*FAST_LOG, *JITTER, "delay.seed=1"])
    assert not np.array_equal(other.datasets["delays/command"], jittered.datasets["delays/command"])


@pytest.mark.parametrize(
    ("override", "field"),
    [
        ("delay.command=-0.002", "delay.command"),
        ("delay.command=0.003", "delay.command"),  # not a multiple of the 2 ms step
        ("delay.cable_sensing=[0.002, 0.004]", "delay.cable_sensing"),  # n = 4 values needed
        ("delay.attitude_sensing=20.0", "delay.attitude_sensing"),  # beyond MAX_DELAY
        ("delay.payload_sensing=nan", "delay.payload_sensing"),
        ("delay.command_jitter=0.004", "delay.command_jitter"),  # larger than its delay, 0
        ("delay.seed=-1", "delay.seed"),
    ],
)
def test_bad_delays_are_refused_with_one_line(override, field):
    with pytest.raises(ParameterError, match=f"^{field} = ") as exc:
        runner.prepare(cable_yaw.compose([*BASE, override]))
    assert "\n" not in str(exc.value)


def test_bad_delay_exits_2_before_writing(tmp_path):
    out = tmp_path / "never"
    p = subprocess.run(
        [sys.executable, "-m", "cable_yaw.cli", "run", "delay.cable_sensing=0.004",
         "delay.cable_sensing_jitter=0.006", f"hydra.run.dir={out}"],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2 and len(lines) == 1 and "delay.cable_sensing_jitter" in lines[0], p.stderr
    assert not out.exists()


def test_the_optional_datasets_round_trip_through_run_h5_and_a_summary_drops_them(tmp_path):
    effects = ["delay.command=0.004", "sensing.noise_density.payload_position=1e-4"]
    pp = runner.prepare(cable_yaw.compose([*BASE, *effects]))
    r = run_mod.run(pp, tmp_path / "full", show=False, fsync=False)
    log = cable_yaw.load_run(r.path)
    for path in ("measured/payload_position", "received/force_command", "delays/command"):
        assert np.array_equal(log[path], r.datasets[path]) and log.units(path)
    pp = runner.prepare(cable_yaw.compose([*BASE, *effects, "sim.log=summary"]))
    log = cable_yaw.load_run(run_mod.run(pp, tmp_path / "summary", show=False, fsync=False).path)
    assert not [k for k in log.keys() if k.split("/")[0] in OPTIONAL_GROUPS]


def test_the_size_check_counts_the_optional_datasets():
    """A command delay adds received/force_command (n x 3), received/attitude_desired (n x 9) and
    delays/command (n) float64 values per sample to the file (and the buffers)."""
    cfg = cable_yaw.compose(BASE)
    pp = runner.prepare(cfg)
    samples = math.ceil((pp.TP.tau0 + cfg.sim.t_end) * cfg.sim.log_hz) + 1  # as the check counts
    extra = size.check_run_size(cable_yaw.compose([*BASE, "delay.command=0.004"])) - size.check_run_size(cfg)
    assert extra == samples * pp.P.n * (3 + 9 + 1) * 8
