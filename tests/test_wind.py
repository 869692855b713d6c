"""Wind and Dryden turbulence (issue 12, effect 4; docs/MODEL.md §17): off is the plant as before,
the turbulence has the configured variance and the Dryden spectrum, the drag is pinned by a
plain-numpy transcription, and a constant wind gives the steady tilt of the force balance."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy import signal, stats

from cable_yaw.airflow import AERO_OFF, make_aero_params
from cable_yaw.config import DisturbanceConfig, DownwashConfig, RunConfig, WindConfig
from cable_yaw.io.schema import OPTIONAL_SCHEMA, schema_markdown
from cable_yaw.params import make_plant_params
from cable_yaw.plant.aero import TERM_PAYLOAD_DRAG, TERM_QUAD0, aero_terms
from cable_yaw.plant.state import StateView
from cable_yaw.scenario.step import StepConfig
from cable_yaw.scenario.wind import (
    discretise,
    dryden_psd,
    forming_filter,
    make_wind_params,
    mil_low_altitude,
    turbulence,
    wind_table,
)
from cable_yaw.sim.runner import prepare, simulate
from cable_yaw.validate import ParameterError
from tests.helpers import random_state

WIND_ON = WindConfig(enabled=True)


def _hover_cfg(wind: WindConfig, t_end: float = 2.0, hover: float = 2.0) -> RunConfig:
    cfg = RunConfig(traj=StepConfig(size=0.0, hover_time=hover, ascent_time=2.0))
    cfg.disturbance = DisturbanceConfig(enabled=False)
    cfg.wind = wind
    cfg.sim.t_end = t_end
    cfg.eval.window = [0.0, t_end]
    return cfg


def _run(cfg: RunConfig):
    return simulate(prepare(cfg)).datasets


# ---- off, and on with nothing to act --------------------------------------------------------


def test_default_is_off_and_writes_no_wind_dataset():
    pp = prepare(_hover_cfg(WindConfig(), t_end=0.2))
    assert pp.P.aero is AERO_OFF
    d = simulate(pp).datasets
    assert not any(k.startswith(("wind/", "downwash/")) for k in d)


def test_wind_on_without_drag_is_bit_identical_to_off():
    """Zero drag coefficients and a turbulent wind: the aerodynamic wrench is exact zeros, added to
    the disturbances; every dataset equals the run without the wind group, bit for bit."""
    off = _run(_hover_cfg(WindConfig()))
    w = dataclasses.replace(WIND_ON, mean=[3.0, 1.0, 0.0], turbulence="moderate", payload_cd=0.0, quad_cd=0.0)
    on = _run(_hover_cfg(w))
    assert set(on) - set(off) == {"wind/velocity", "wind/payload_drag", "wind/quadrotor_drag"}
    assert np.ptp(on["wind/velocity"][:, 0]) > 0.5  # the turbulence is there
    for k, a in off.items():
        assert np.array_equal(a, on[k]), k


def test_calm_wind_is_still_air_drag_of_the_logged_motion():
    """Zero mean wind and no turbulence is not the same as off: the bodies still move through
    still air. The logged drag is then exactly the transcription on the logged velocities."""
    d = _run(_hover_cfg(dataclasses.replace(WIND_ON, turbulence="none"), t_end=1.0))
    assert np.all(d["wind/velocity"] == 0.0)
    P, A = make_plant_params(), make_aero_params(WIND_ON)
    R0, v0 = d["payload/attitude"], d["payload/velocity"]
    axis = R0[:, :, 1]
    vn = -v0 - np.sum(-v0 * axis, axis=1, keepdims=True) * axis
    F0 = 0.5 * A.rho * A.cd0 * A.length0 * A.width0 * np.linalg.norm(vn, axis=1, keepdims=True) * vn
    np.testing.assert_allclose(d["wind/payload_drag"], F0, rtol=1e-12, atol=1e-15)
    vq = -d["quadrotors/velocity"]
    Fq = 0.5 * A.rho * A.cdq * A.areaq * np.linalg.norm(vq, axis=2, keepdims=True) * vq
    np.testing.assert_allclose(d["wind/quadrotor_drag"], Fq, rtol=1e-9, atol=1e-12)
    assert np.abs(d["wind/payload_drag"]).max() > 1e-4  # the climb moved it
    assert P.n == d["wind/quadrotor_drag"].shape[1]


# ---- the drag, pinned -------------------------------------------------------------------------


def _drag_np(y, P, A, wind):
    """(W2), (W3) in plain numpy on one state."""
    s = StateView(y, P.n)
    a = s.R0[:, 1]
    vr = wind - s.v0
    vn = vr - (vr @ a) * a
    F0 = 0.5 * A.rho * A.cd0 * (A.length0 * A.width0) * np.linalg.norm(vn) * vn
    vq = s.quad_velocities(P)
    Fq = [0.5 * A.rho * A.cdq * A.areaq * np.linalg.norm(wind - v) * (wind - v) for v in vq]
    return F0, np.array(Fq)


def test_quadratic_drag_matches_the_transcription_on_random_states():
    rng = np.random.default_rng(7)
    w = dataclasses.replace(WIND_ON, rho_air=1.1, payload_cd=1.7, payload_length=1.5, payload_width=0.15,
                            quad_cd=0.9, quad_area=0.05)  # fmt: skip
    A = make_aero_params(w)
    P = make_plant_params()._replace(aero=A)
    terms = np.zeros((P.n + 3, 3))
    for _ in range(20):
        y = random_state(rng, P, rotor_thrust=3.0)
        wind = rng.normal(scale=4.0, size=3)
        aero_terms(y, P, wind, terms)
        F0, Fq = _drag_np(y, P, A, wind)
        np.testing.assert_allclose(terms[TERM_PAYLOAD_DRAG], F0, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(terms[TERM_QUAD0:], Fq, rtol=1e-12, atol=1e-14)
        assert np.all(terms[1:3] == 0.0)  # downwash off


# ---- the turbulence -----------------------------------------------------------------------------


def test_mil_low_altitude_scales():
    """(W4), (W5) at h = 100 ft, W20 = 30 kt (MIL-F-8785C, feet): L_w = 100 ft,
    L_u = 100 / (0.177 + 0.0823)^1.2 ft, sigma_w = 3 kt, sigma_u = 3 / (0.2593)^0.4 kt."""
    ft, kt = 0.3048, 1852 / 3600
    sig, L = mil_low_altitude(100 * ft, 30 * kt)
    np.testing.assert_allclose(L, np.array([100 / 0.2593**1.2] * 2 + [100]) * ft, rtol=1e-12)
    np.testing.assert_allclose(sig, np.array([3 / 0.2593**0.4] * 2 + [3]) * kt, rtol=1e-12)


@pytest.mark.parametrize("first_order", [True, False])
def test_exact_discretisation_keeps_the_stationary_variance(first_order):
    """Phi P Phi^T + Qd = P (the exact discretisation preserves the stationary law), and the
    filter's stationary output variance is sigma^2 (its squared gain integrates to sigma^2)."""
    A, B, C = forming_filter(1.3, 7.0, 3.0, first_order)
    Phi, Qd, Pinf = discretise(A, B, 0.01)
    np.testing.assert_allclose(Phi @ Pinf @ Phi.T + Qd, Pinf, rtol=1e-10, atol=1e-14)
    assert C @ Pinf @ C == pytest.approx(1.3**2, rel=1e-10)


def _acf(lag, sigma, L, V, first_order):
    """Autocorrelation R(tau) / sigma^2 of the Dryden components (u: e^{-x}; v, w: (1 - x/2) e^{-x},
    x = V tau / L)."""
    x = V * lag / L
    return np.exp(-x) if first_order else (1.0 - 0.5 * x) * np.exp(-x)


def _turbulence_sample(K=2**20, h=0.01):
    w = dataclasses.replace(
        WIND_ON, sigma=[1.5, 1.2, 0.8], scale_lengths=[6.0, 5.0, 3.0], mean=[4.0, 0, 0], seed=3
    )
    WP = make_wind_params(w)
    return WP, turbulence(WP, h, K), h


def test_turbulence_has_the_configured_variance():
    """Sample variance vs sigma^2, tolerance 5 standard deviations of the sample variance of a
    Gaussian process, var(s^2) = (2 sigma^4 / K) sum_k rho(k)^2 (rho the autocorrelation)."""
    WP, T, h = _turbulence_sample()
    K = T.shape[0]
    lags = np.arange(-20000, 20001) * h
    for c in range(3):
        rho = _acf(np.abs(lags), WP.sigma[c], WP.L[c], WP.V, c == 0)
        sd = math.sqrt(2.0 * WP.sigma[c] ** 4 / K * np.sum(rho**2))
        assert abs(T[:, c].var() - WP.sigma[c] ** 2) < 5.0 * sd, (c, T[:, c].var(), WP.sigma[c] ** 2, sd)
        assert abs(T[:, c].mean()) < 5.0 * math.sqrt(WP.sigma[c] ** 2 / K * np.sum(rho))


def test_turbulence_has_the_dryden_spectrum():
    """Welch estimate (Hann, no overlap, M segments) vs the analytic one-sided PSD over 0.05-2 Hz.
    Per bin the estimate / truth is chi^2_{2M} / (2M); every bin must lie within the two-sided
    quantiles at 1e-4 / bins (Bonferroni), and the band mean within 5 / sqrt(M bins_eff)."""
    WP, T, h = _turbulence_sample()
    nper = 8192
    M = T.shape[0] // nper
    for c in range(3):
        f, Pxx = signal.welch(T[:, c], fs=1.0 / h, window="hann", nperseg=nper, noverlap=0, detrend=False)
        band = (f >= 0.05) & (f <= 2.0)
        truth = 2.0 * math.pi * dryden_psd(2.0 * math.pi * f[band], WP.sigma[c], WP.L[c], WP.V, c == 0)
        ratio = Pxx[band] / truth
        alpha = 1e-4 / band.sum()
        lo, hi = stats.chi2.ppf([alpha / 2, 1 - alpha / 2], 2 * M) / (2 * M)
        assert lo < ratio.min() and ratio.max() < hi, (c, ratio.min(), ratio.max(), lo, hi)
        # Hann bins overlap: ~band/1.5 independent ones
        assert abs(ratio.mean() - 1.0) < 5.0 / math.sqrt(M * band.sum() / 1.5), (c, ratio.mean())


def test_turbulence_table_is_reproducible_and_seeded():
    WP, T, h = _turbulence_sample(K=5000)
    assert np.array_equal(T, turbulence(WP, h, 5000))
    assert not np.array_equal(T, turbulence(WP._replace(seed=4), h, 5000))
    tab = wind_table(WP, h, 5000)
    np.testing.assert_array_equal(tab, WP.mean + T @ WP.axes.T)
    calm = make_wind_params(dataclasses.replace(WIND_ON, mean=[1.0, 2.0, 0.0]))
    np.testing.assert_array_equal(wind_table(calm, h, 5000), [[1.0, 2.0, 0.0]])


# ---- the closed loop in a constant wind -------------------------------------------------------------


def test_constant_wind_gives_the_force_balance_tilt():
    """A 2 m/s wind along x on the hovering system: at rest, the payload's force balance
    sum T_i q_i = m0 g e3 + F_d tilts the cables' resultant by atan(|F_d| / (m0 g)), and each
    quadrotor's thrust balances u_i = -(m_i g e3 + T_i q_i + F_q,i)."""
    d = _run(_hover_cfg(dataclasses.replace(WIND_ON, mean=[2.0, 0.0, 0.0]), t_end=10.0))
    P = make_plant_params()
    assert np.abs(d["payload/velocity"][-1]).max() < 1e-3  # at rest
    Fd = d["wind/payload_drag"][-1]
    assert Fd[0] > 1.5  # 1/2 1.225 2.05 0.36 2^2 = 1.81 N
    T, q = d["cables/tension"][-1], d["cables/direction"][-1]
    resultant = (T[:, None] * q).sum(0)
    expect = P.m0 * P.g * np.array([0.0, 0.0, 1.0]) + Fd
    np.testing.assert_allclose(resultant, expect, atol=2e-3 * P.m0 * P.g)
    tilt = math.atan2(math.hypot(*resultant[:2]), resultant[2])
    assert tilt == pytest.approx(math.atan2(Fd[0], P.m0 * P.g), abs=2e-3)
    f, b3 = d["quadrotors/thrust"][-1], d["quadrotors/attitude"][-1][:, :, 2]
    u = -f[:, None] * b3
    u_expect = -(
        P.m[:, None] * P.g * np.array([0.0, 0.0, 1.0]) + T[:, None] * q + d["wind/quadrotor_drag"][-1]
    )
    np.testing.assert_allclose(u, u_expect, atol=5e-3 * P.m[0] * P.g)


# ---- validation, registry, docs ---------------------------------------------------------------------

BAD = [
    ({"sigma": [1.0, -0.1, 1.0]}, "wind.sigma"),
    ({"scale_lengths": [1.0, 0.0, 1.0]}, "wind.scale_lengths"),
    ({"w20": -1.0}, "wind.w20"),
    ({"payload_cd": -1.0}, "wind.payload_cd"),
    ({"quad_cd": -0.1}, "wind.quad_cd"),
    ({"quad_area": -0.1}, "wind.quad_area"),
    ({"payload_width": -0.2}, "wind.payload_width"),
    ({"rho_air": 0.0}, "wind.rho_air"),
    ({"turbulence": "hurricane"}, "wind.turbulence"),
    ({"altitude": 400.0}, "wind.altitude"),
    ({"min_airspeed": 0.0}, "wind.min_airspeed"),
    ({"mean": [1.0, 2.0]}, "wind.mean"),
    ({"seed": -1}, "wind.seed"),
]


@pytest.mark.parametrize(("change", "field"), BAD)
def test_bad_wind_values_are_refused_in_one_line(change, field):
    cfg = _hover_cfg(dataclasses.replace(WIND_ON, **change))
    with pytest.raises(ParameterError) as e:
        prepare(cfg)
    assert str(e.value).startswith(field) and "\n" not in str(e.value)


def test_cli_refuses_a_negative_intensity_with_exit_2(tmp_path):
    from tests.test_cli import cli

    out = tmp_path / "never"
    p = cli("run", "wind=light", "wind.sigma=[1,1,-1]", f"hydra.run.dir={out}")
    assert p.returncode == 2, (p.stdout, p.stderr)
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "wind.sigma" in lines[0] and not out.exists()


def test_runlog_doc_lists_the_optional_datasets():
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "RUNLOG.md").read_text()
    assert schema_markdown(OPTIONAL_SCHEMA) in text


def test_optional_datasets_round_trip_and_are_not_in_summaries(tmp_path):
    from cable_yaw.io.runlog import load_run
    from cable_yaw.runs.run import run

    cfg = _hover_cfg(dataclasses.replace(WIND_ON, mean=[1.0, 0, 0], turbulence="light"), t_end=0.5)
    cfg.downwash = DownwashConfig(enabled=True)
    r = run(prepare(cfg), tmp_path / "full", show=False, fsync=False)
    log = load_run(r.path)
    for spec in OPTIONAL_SCHEMA:
        if not spec.path.startswith(("wind/", "downwash/")):
            continue  # the datasets of other effects (off here)
        np.testing.assert_array_equal(log[spec.path], r.datasets[spec.path])
        assert log.units(spec.path) == spec.units
    cfg.sim.log = "summary"
    r = run(prepare(cfg), tmp_path / "summary", show=False, fsync=False)
    assert not any(k.startswith(("wind/", "downwash/")) for k in load_run(r.path).keys())
