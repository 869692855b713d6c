"""Metrics (§13) on constructed signals with known answers, and reproducibility from run.h5."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from cable_yaw.analysis import compute_errors, compute_metrics
from cable_yaw.io import RunLogError, load_run, write_json_atomic, write_run
from tests.synthetic import make_attrs, make_datasets, make_time

N_QUADS = 4
KEYS = [
    "status", "status_time", "eval_window", "payload_position_rmse", "payload_tilt_rmse_deg",
    "payload_heading_rmse_deg", "quadrotor_tilt_rmse_deg", "quadrotor_heading_rmse_deg",
    "cable_swing_rms_deg_worst", "cable_swing_max_deg", "min_tension", "max_rotor_saturation_fraction",
    "quadrotor_tilt_growth_deg_per_100s", "quadrotor_heading_growth_deg_per_100s", "samples_in_window",
]  # fmt: skip


def Rx(a):
    """Rotation about e1 by a (rad), built entry by entry (b1 = e1 exactly)."""
    a = np.asarray(a, dtype=float)
    c, s, z, o = np.cos(a), np.sin(a), np.zeros_like(a), np.ones_like(a)
    return np.stack([np.stack([o, z, z], -1), np.stack([z, c, -s], -1), np.stack([z, s, c], -1)], -2)


def Ry(a):
    """Rotation about e2 by a (rad): b1 = (cos a, 0, -sin a), b3 = (sin a, 0, cos a)."""
    a = np.asarray(a, dtype=float)
    c, s, z, o = np.cos(a), np.sin(a), np.zeros_like(a), np.ones_like(a)
    return np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], -2)


def Rz(a):
    """Rotation about e3 (down) by a (rad), built entry by entry (b3 = e3 exactly)."""
    a = np.asarray(a, dtype=float)
    c, s, z, o = np.cos(a), np.sin(a), np.zeros_like(a), np.ones_like(a)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


def quiet(N: int, n: int = N_QUADS, t_first: float = -0.1) -> dict[str, np.ndarray]:
    """A log with zero errors: level attitudes equal to the desired ones, vertical cables, positions
    on the reference, rotor commands mid-range (2 N), tensions 10 N. No errors/* entries."""
    d = make_datasets(N, n, errors=False)
    d["time"], d["tau"] = make_time(N, t_first)
    eye = np.eye(3)
    d["payload/attitude"] = np.tile(eye, (N, 1, 1))
    d["payload/attitude_desired"] = np.tile(eye, (N, 1, 1))
    d["quadrotors/attitude"] = np.tile(eye, (N, n, 1, 1))
    d["quadrotors/attitude_desired"] = np.tile(eye, (N, n, 1, 1))
    d["cables/direction"] = np.tile([0.0, 0.0, 1.0], (N, n, 1))
    d["payload/position"] = np.zeros((N, 3))
    d["payload/position_desired"] = np.zeros((N, 3))
    d["quadrotors/rotor_thrust_command"] = np.full((N, n, 4), 2.0)
    d["cables/tension"] = np.full((N, n), 10.0)
    return d


def metrics(d, window=None, **attrs):
    return compute_metrics(d, window, attrs=make_attrs(**attrs))


def test_quiet_log_has_zero_errors_and_all_keys():
    m = metrics(quiet(60), (0.0, 0.4))
    assert list(m) == KEYS
    assert m["payload_position_rmse"] == [0.0, 0.0, 0.0]
    assert m["payload_tilt_rmse_deg"] == 0.0 and m["payload_heading_rmse_deg"] == 0.0
    assert m["quadrotor_tilt_rmse_deg"] == [0.0] * 4 and m["quadrotor_heading_rmse_deg"] == [0.0] * 4
    assert m["cable_swing_rms_deg_worst"] == 0.0 and m["cable_swing_max_deg"] == 0.0
    assert m["min_tension"] == 10.0 and m["max_rotor_saturation_fraction"] == 0.0
    assert m["samples_in_window"] == 41
    assert m["status"] == "completed" and m["status_time"] == 0.39 and m["eval_window"] == [0.0, 0.4]


def test_constant_tilt():
    """0.1 rad of roll on every quadrotor -> tilt RMSE 5.7296 deg, heading 0 (b1 = e1 exactly);
    0.1 rad of pitch on the payload about a yawed reference -> tilt and heading both 0.1 rad (the
    unprojected b1 of (64) carries the pitch)."""
    N = 60
    d = quiet(N)
    d["quadrotors/attitude"] = np.tile(Rx(0.1), (N, N_QUADS, 1, 1))
    R0d = Rz(np.linspace(0.0, 2.0, N))
    d["payload/attitude_desired"] = R0d
    d["payload/attitude"] = R0d @ Ry(0.1)
    m = metrics(d, (0.0, 0.4))
    assert round(m["quadrotor_tilt_rmse_deg"][0], 4) == 5.7296
    assert m["quadrotor_tilt_rmse_deg"] == pytest.approx([math.degrees(0.1)] * 4, rel=1e-13)
    assert m["quadrotor_heading_rmse_deg"] == [0.0] * 4
    assert m["payload_tilt_rmse_deg"] == pytest.approx(math.degrees(0.1), rel=1e-13)
    assert m["payload_heading_rmse_deg"] == pytest.approx(math.degrees(0.1), rel=1e-13)


def test_position_sine_waves_over_whole_periods():
    """RMS of A sin over whole periods is A/sqrt(2) (exact for equally spaced samples)."""
    N, P = 400, 100  # window: samples 50 .. 349 = three periods of 100 samples
    d = quiet(N)
    k = np.arange(N) - 50
    e = np.stack(
        [
            0.03 * np.sin(2 * np.pi * k / P),
            0.01 * np.cos(2 * np.pi * 2 * k / P),
            0.02 * np.sin(2 * np.pi * 3 * k / P + 0.3),
        ],
        axis=1,
    )
    e[:50] = 5.0  # outside the window: must not count
    e[350:] = -5.0
    d["payload/position"] = e
    t = d["time"]
    m = metrics(d, (t[50], t[349]))
    assert m["samples_in_window"] == 300
    assert m["payload_position_rmse"] == pytest.approx(np.array([0.03, 0.01, 0.02]) / math.sqrt(2), rel=1e-13)
    # the same with a desired position that moves (e = x0 - x0d)
    d["payload/position_desired"] = np.stack([np.sin(t), np.cos(t), -np.ones(N)], axis=1)
    d["payload/position"] = d["payload/position_desired"] + e
    m2 = metrics(d, (t[50], t[349]))
    assert m2["payload_position_rmse"] == pytest.approx(
        np.array([0.03, 0.01, 0.02]) / math.sqrt(2), rel=1e-12
    )


def test_heading_error():
    """Yaw of a_i sin(2 pi t / 1 s) about e3 -> heading error |psi|, RMS a_i / sqrt(2); tilt 0."""
    N = 300
    d = quiet(N, t_first=0.0)
    amp = np.array([0.05, 0.2, 0.5, 1.0])
    psi = amp[None, :] * np.sin(2 * np.pi * np.arange(N)[:, None] / 100)
    d["quadrotors/attitude"] = Rz(psi)
    d["quadrotors/attitude_desired"] = np.tile(np.eye(3), (N, N_QUADS, 1, 1))
    m = metrics(d, (0.0, d["time"][-1]))
    assert m["samples_in_window"] == 300
    assert m["quadrotor_heading_rmse_deg"] == pytest.approx(np.degrees(amp) / math.sqrt(2), rel=1e-12)
    assert m["quadrotor_tilt_rmse_deg"] == [0.0] * 4
    # a desired heading that turns, followed with a constant lag of 0.3 rad on quadrotor 2
    turn = np.linspace(0.0, 6.0, N)[:, None] + np.zeros((1, N_QUADS))
    d["quadrotors/attitude_desired"] = Rz(turn)
    d["quadrotors/attitude"] = Rz(turn - np.array([0.0, 0.0, 0.3, 0.0]))
    m = metrics(d, (0.0, d["time"][-1]))
    assert m["quadrotor_heading_rmse_deg"][2] == pytest.approx(math.degrees(0.3), rel=1e-12)
    assert m["quadrotor_heading_rmse_deg"][0] < 1e-6


def test_cable_swing():
    """q_i tilted from e3 by alpha_i (any azimuth) -> swing alpha_i; worst RMS and window max."""
    N = 60
    d = quiet(N)
    alpha = np.tile([0.05, 0.1, 0.15, 0.2], (N, 1))
    alpha[30, 1] = 0.5  # t = 0.2: inside the window
    alpha[55, 0] = 0.9  # t = 0.45: outside it
    phi = np.linspace(0.0, 7.0, N)[:, None] + np.arange(4)[None, :]
    d["cables/direction"] = np.stack(
        [np.sin(alpha) * np.cos(phi), np.sin(alpha) * np.sin(phi), np.cos(alpha)], axis=-1
    )
    m = metrics(d, (0.0, 0.4))
    w = m["samples_in_window"]
    assert w == 41
    assert m["cable_swing_rms_deg_worst"] == pytest.approx(math.degrees(0.2), rel=1e-12)
    assert m["cable_swing_max_deg"] == pytest.approx(math.degrees(0.5), rel=1e-12)
    swing = compute_errors(d)["errors/cable_swing"]
    assert swing == pytest.approx(alpha, rel=1e-12)
    # make cable 1 the worst: its RMS includes the spike
    alpha[10:51, 1] = 0.25
    alpha[30, 1] = 0.5
    d["cables/direction"] = np.stack(
        [np.sin(alpha) * np.cos(phi), np.sin(alpha) * np.sin(phi), np.cos(alpha)], axis=-1
    )
    m = metrics(d, (0.0, 0.4))
    expected = math.sqrt(((w - 1) * math.degrees(0.25) ** 2 + math.degrees(0.5) ** 2) / w)
    assert m["cable_swing_rms_deg_worst"] == pytest.approx(expected, rel=1e-12)


def test_window_includes_both_endpoints():
    N = 60
    d = quiet(N)
    tilt = np.zeros(N)
    i0, i1 = 20, 40
    tilt[[i0, i1]] = 0.2
    tilt[[i0 - 1, i1 + 1]] = 1.0  # just outside
    d["payload/attitude"] = Rx(tilt)
    t = d["time"]
    expected = math.degrees(0.2) * math.sqrt(2 / (i1 - i0 + 1))
    m = metrics(d, (t[i0], t[i1]))
    assert m["samples_in_window"] == i1 - i0 + 1
    assert m["payload_tilt_rmse_deg"] == pytest.approx(expected, rel=1e-12)
    # nominal decimal bounds select the same samples although t = -0.1 + 0.01 k is rounded
    assert t[i1] != 0.3  # -0.1 + 0.4 rounds to 0.30000000000000004
    m = metrics(d, (0.1, 0.3))
    assert m["samples_in_window"] == i1 - i0 + 1
    assert m["payload_tilt_rmse_deg"] == pytest.approx(expected, rel=1e-12)
    # a window of one sample
    m = metrics(d, (t[i0], t[i0]))
    assert m["samples_in_window"] == 1 and m["payload_tilt_rmse_deg"] == pytest.approx(math.degrees(0.2))


def test_rotor_saturation_fraction():
    N = 40  # t = -0.1 .. 0.29; window [0, 0.19] = samples 10 .. 29 (20 samples)
    d = quiet(N)
    f = np.full((N, N_QUADS, 4), 2.0)
    f[:10] = 0.0  # before the window: everything saturated, must not count
    f[30:] = 4.0  # after it
    f[10:13, 0, 2] = 0.0  # quad 0: 3 of 20 samples at the lower bound
    f[15:20, 1, 0] = 4.0 - 5e-10  # quad 1: 5 samples at f_max (within 1e-9) ...
    f[15, 1, 3] = 4.0  # ... one with two rotors saturated (counted once)
    f[10:30, 2, :] = 4.0 - 1e-6  # quad 2: close to f_max but not within 1e-9
    f[10:30, 3, 1] = 2e-9  # quad 3: close to 0 but not within 1e-9
    d["quadrotors/rotor_thrust_command"] = f
    window = (0.0, d["time"][29])
    m = metrics(d, window)
    assert m["samples_in_window"] == 20
    assert m["max_rotor_saturation_fraction"] == 0.25
    # f_max from the config: with 3.0 N, quad 2 is saturated in 8 samples and quad 1 no longer is
    f2 = f.copy()
    f2[10:18, 2, :] = 3.0
    d["quadrotors/rotor_thrust_command"] = f2
    cfg = make_attrs()["config"] | {"plant": {"rotor_thrust_max": 3.0}}
    m = metrics(d, window, config=cfg)
    assert m["max_rotor_saturation_fraction"] == 8 / 20
    # no plant.rotor_thrust_max in the config: 4.0 N
    m = metrics(d, window, config={"eval": {"window": [0.0, 1.0]}})
    assert m["max_rotor_saturation_fraction"] == 0.25


def test_min_tension_is_over_the_whole_run():
    d = quiet(60)
    d["cables/tension"][3, 2] = -1.5  # t = -0.07: before the window
    d["cables/tension"][30, 1] = 0.5
    assert metrics(d, (0.0, 0.4))["min_tension"] == -1.5


def test_empty_window_gives_null(tmp_path):
    d = quiet(60)
    m = metrics(d, (10.0, 20.0))
    assert m["samples_in_window"] == 0
    for key in ("payload_tilt_rmse_deg", "payload_heading_rmse_deg", "cable_swing_rms_deg_worst"):
        assert m[key] is None
    assert m["cable_swing_max_deg"] is None and m["max_rotor_saturation_fraction"] is None
    assert m["payload_position_rmse"] == [None] * 3
    assert m["quadrotor_tilt_rmse_deg"] == [None] * 4 and m["quadrotor_heading_rmse_deg"] == [None] * 4
    assert m["min_tension"] == 10.0
    path = write_json_atomic(tmp_path / "metrics.json", m)
    assert json.loads(path.read_text()) == m
    assert '"payload_tilt_rmse_deg": null' in path.read_text()


def test_diverged_log_shorter_than_the_window(tmp_path):
    """Diverged at t = 0.19 with a NaN last row: metrics over the 19 finite samples t = 0 .. 0.18."""
    N = 30  # t = -0.1 .. 0.19
    d = quiet(N)
    d["quadrotors/attitude"] = np.tile(Rx(0.1), (N, N_QUADS, 1, 1))
    d["quadrotors/attitude"][-1] = np.nan
    d["cables/direction"][-1] = np.nan
    d["cables/tension"][-1] = np.nan
    d["cables/tension"][5, 0] = 3.0
    attrs = make_attrs(status="diverged", status_reason="quadrotor tilt > 90 deg", status_time=0.19)
    m = compute_metrics(d, (0.0, 150.0), attrs=attrs)
    assert m["status"] == "diverged" and m["status_time"] == 0.19
    assert m["eval_window"] == [0.0, 150.0]
    assert m["samples_in_window"] == 19
    assert m["quadrotor_tilt_rmse_deg"] == pytest.approx([math.degrees(0.1)] * 4, rel=1e-13)
    assert m["min_tension"] == 3.0
    log = load_run(write_run(tmp_path / "run.h5", d | compute_errors(d), attrs))  # the writer computes none
    assert compute_metrics(log, (0.0, 150.0)) == m


def test_metrics_from_the_file_equal_metrics_from_the_arrays(tmp_path):
    d = make_datasets(N=400, seed=7)
    d["time"], d["tau"] = make_time(400, t_first=-1.0)
    d["quadrotors/rotor_thrust_command"] = np.clip(d["quadrotors/rotor_thrust_command"] + 2.0, 0.0, 4.0)
    attrs = make_attrs()
    path = write_run(tmp_path / "run.h5", d, attrs)
    log = load_run(path)
    for window in [(0.0, 150.0), (0.5, 1.5), (-1.0, 2.99), (5.0, 6.0)]:
        m_file = compute_metrics(log, window)
        m_arrays = compute_metrics(d, window, attrs=attrs)
        assert m_file == m_arrays
    # default window from the config (eval.window), and the JSON file reproduces the dict exactly
    m = compute_metrics(log)
    assert m["eval_window"] == [0.0, 150.0] and m["samples_in_window"] == 300
    assert 0.0 < m["max_rotor_saturation_fraction"] < 1.0
    assert json.loads(write_json_atomic(tmp_path / "metrics.json", m).read_text()) == m
    # arrays without errors/*: they are built the same way as in the file
    no_errors = {k: v for k, v in d.items() if not k.startswith("errors/")}
    assert compute_metrics(no_errors, attrs=attrs) == m


def test_compute_errors_against_an_independent_formula():
    """Angles between columns via atan2(|a x b|, a . b), for random attitudes."""
    d = make_datasets(N=200, seed=3)
    e = compute_errors(d)

    def angle(a, b):
        return np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.sum(a * b, axis=-1))

    R, Rd = d["quadrotors/attitude"], d["quadrotors/attitude_desired"]
    R0, R0d = d["payload/attitude"], d["payload/attitude_desired"]
    assert e["errors/quadrotor_tilt"] == pytest.approx(angle(Rd[..., :, 2], R[..., :, 2]), abs=1e-12)
    assert e["errors/quadrotor_heading"] == pytest.approx(angle(Rd[..., :, 0], R[..., :, 0]), abs=1e-12)
    assert e["errors/payload_tilt"] == pytest.approx(angle(R0d[..., :, 2], R0[..., :, 2]), abs=1e-12)
    assert e["errors/payload_heading"] == pytest.approx(angle(R0d[..., :, 0], R0[..., :, 0]), abs=1e-12)
    q = d["cables/direction"]
    assert e["errors/cable_swing"] == pytest.approx(angle(q, np.array([0.0, 0.0, 1.0])), abs=1e-12)
    assert np.array_equal(e["errors/payload_position"], d["payload/position"] - d["payload/position_desired"])
    shapes = {k: v.shape for k, v in e.items()}
    assert shapes == {
        "errors/payload_position": (200, 3),
        "errors/payload_tilt": (200,),
        "errors/payload_heading": (200,),
        "errors/quadrotor_tilt": (200, 4),
        "errors/quadrotor_heading": (200, 4),
        "errors/cable_swing": (200, 4),
    }


def test_bad_calls():
    d = quiet(20)
    with pytest.raises(RunLogError, match="attrs"):
        compute_metrics(d, (0.0, 1.0))
    with pytest.raises(RunLogError, match="eval.window"):
        compute_metrics(d, attrs=make_attrs(config={"plant": {}}))
    with pytest.raises(RunLogError, match="window"):
        metrics(d, (1.0, 0.0))
    with pytest.raises(RunLogError, match="cables/tension"):
        metrics({k: v for k, v in d.items() if k != "cables/tension"}, (0.0, 1.0))


def test_envelope_growth_of_a_growing_and_a_bounded_error():
    from cable_yaw.analysis.metrics import envelope_growth

    t = np.arange(0.0, 150.0, 0.01)
    growing = (1.0 + 0.04 * t) * np.abs(np.sin(2 * np.pi * t / 7.0))  # envelope 1 + 0.04 t: 4 deg/100 s
    bounded = 3.0 * np.abs(np.sin(2 * np.pi * t / 7.0))
    g, b = envelope_growth(t, np.c_[growing, bounded])
    assert g == pytest.approx(4.0, rel=0.05) and abs(b) < 0.05
    assert envelope_growth(t[:1500], np.c_[growing[:1500]]) == [None]  # fewer than three bins
