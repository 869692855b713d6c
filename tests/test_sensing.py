"""Sensing errors (docs/MODEL.md §19.2): the generator and the discretisation against plain
transcriptions, the perturbation of every channel against a numpy transcription of its formula,
the noise's mean and variance and the bias's variance growth within statistically derived bounds,
measurements that stay on SO(3) and S^2, zero densities bit-identical, seeds, bad values."""

from __future__ import annotations

import hashlib
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import cable_yaw
from cable_yaw.config import SensingChannels, SensingConfig
from cable_yaw.geometry import exp_so3_np, hat_np, vee_np
from cable_yaw.noise import seed_state, standard_normal, uniform
from cable_yaw.params import ParameterError, make_plant_params
from cable_yaw.plant.state import StateView, hover_state
from cable_yaw.runs import run as run_mod
from cable_yaw.sim import runner
from cable_yaw.sim.sensing import (
    PAYLOAD_CHANNELS,
    QUAD_CHANNELS,
    make_sensing_data,
    make_sensing_params,
    perturb_attitude,
    perturb_cooperative,
)

BASE = ["traj=step", "traj.ascent_time=2", "traj.hover_time=2", "sim.t_end=2"]
DT_COOP, DT_ATT = 0.01, 0.002
MASK = 2**64 - 1


class RefStream:
    """Plain-Python SplitMix64 + Box-Muller (the transcription of cable_yaw.noise)."""

    def __init__(self, seed: int) -> None:
        self.s = seed % 2**64
        self.spare = None

    def u64(self) -> int:
        self.s = (self.s + 0x9E3779B97F4A7C15) & MASK
        z = self.s
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
        return z ^ (z >> 31)

    def uniform(self) -> float:
        return ((self.u64() >> 11) + 0.5) * 2.0**-53

    def normal(self) -> float:
        if self.spare is not None:
            v, self.spare = self.spare, None
            return v
        r = math.sqrt(-2.0 * math.log(self.uniform()))
        a = 2.0 * math.pi * self.uniform()
        self.spare = r * math.sin(a)
        return r * math.cos(a)


def test_generator_matches_its_transcription():
    st, ref = seed_state(12345), RefStream(12345)
    assert [uniform(st) for _ in range(200)] == [ref.uniform() for _ in range(200)]
    st, spare, ref = seed_state(7), np.zeros(2), RefStream(7)
    got = np.array([standard_normal(st, spare) for _ in range(501)])
    want = np.array([ref.normal() for _ in range(501)])
    assert np.allclose(got, want, rtol=1e-14, atol=1e-15)


def _channels(values):
    return SensingChannels(**dict(zip([c for c, _ in PAYLOAD_CHANNELS + QUAD_CHANNELS], values, strict=True)))


def test_discretisation_sigma_is_density_over_sqrt_dt_and_walk_density_times_sqrt_dt():
    rng = np.random.default_rng(0)
    N, K = rng.uniform(0.1, 1.0, 9), rng.uniform(0.1, 1.0, 9)
    SP = make_sensing_params(SensingConfig(3, _channels(N), _channels(K)), DT_COOP, DT_ATT)
    # payload and cable channels at the cooperative period, the quadrotors' at the attitude one
    dt_q = np.array([DT_ATT, DT_ATT, DT_COOP, DT_COOP, DT_COOP])
    assert np.allclose(SP.sig0, N[:4] / np.sqrt(DT_COOP), rtol=1e-15)
    assert np.allclose(SP.walk0, K[:4] * np.sqrt(DT_COOP), rtol=1e-15)
    assert np.allclose(SP.sigq, N[4:] / np.sqrt(dt_q), rtol=1e-15)
    assert np.allclose(SP.walkq, K[4:] * np.sqrt(dt_q), rtol=1e-15)
    assert SP.on and SP.seed == 3
    assert not make_sensing_params(SensingConfig(), DT_COOP, DT_ATT).on


def _random_state(P, rng):
    """A hover state with random attitudes, cable directions and rates (omega_i normal to q_i)."""
    y = hover_state(P)
    v = StateView(y, P.n)
    v.x0[:] = rng.normal(size=3)
    v.v0[:] = rng.normal(size=3)
    v.R0[:] = exp_so3_np(rng.normal(size=3))
    v.Omega0[:] = rng.normal(size=3)
    for i in range(P.n):
        q = rng.normal(size=3)
        q /= np.linalg.norm(q)
        v.q[i] = q
        w = rng.normal(size=3)
        v.omega[i] = w - q * (q @ w)
        v.l[i] = 0.8 + 0.01 * rng.normal()
        v.R[i] = exp_so3_np(rng.normal(size=3))
        v.Omega[i] = rng.normal(size=3)
    return y


def _reference_perturb(y, P, N, K, ref, bias0, biasq, coop, att):
    """numpy transcription of §19.2 for one sample (draw order of the kernel)."""
    v = StateView(y, P.n)
    sig0, walk0 = N[:4] / np.sqrt(DT_COOP), K[:4] * np.sqrt(DT_COOP)
    dtq = np.array([DT_ATT, DT_ATT, DT_COOP, DT_COOP, DT_COOP])
    sigq, walkq = N[4:] / np.sqrt(dtq), K[4:] * np.sqrt(dtq)

    def error(b, sig, walk, dim=3):
        b[:dim] += walk * np.array([ref.normal() for _ in range(dim)])
        e = b.copy()
        e[:dim] += sig * np.array([ref.normal() for _ in range(dim)])
        return e

    if coop:
        v.x0[:] += error(bias0[0], sig0[0], walk0[0])
        v.v0[:] += error(bias0[1], sig0[1], walk0[1])
        v.R0[:] = v.R0 @ exp_so3_np(error(bias0[2], sig0[2], walk0[2]))
        v.Omega0[:] += error(bias0[3], sig0[3], walk0[3])
        for i in range(P.n):
            q, w = v.q[i].copy(), v.omega[i].copy()
            Pq = np.eye(3) - np.outer(q, q)
            phi = Pq @ error(biasq[i, 2], sigq[2], walkq[2])
            Q = exp_so3_np(phi)
            v.q[i] = Q @ q
            v.omega[i] = Q @ (w + Pq @ error(biasq[i, 3], sigq[3], walkq[3]))
            v.l[i] += error(biasq[i, 4], sigq[4], walkq[4], dim=1)[0]
    if att:
        for i in range(P.n):
            v.R[i] = v.R[i] @ exp_so3_np(error(biasq[i, 0], sigq[0], walkq[0]))
            v.Omega[i] += error(biasq[i, 1], sigq[1], walkq[1])


def test_every_channel_is_perturbed_as_its_formula_says():
    rng = np.random.default_rng(1)
    P = make_plant_params(cable_yaw.PlantConfig())
    N, K = rng.uniform(0.01, 0.05, 9), rng.uniform(0.01, 0.05, 9)
    SP = make_sensing_params(SensingConfig(99, _channels(N), _channels(K)), DT_COOP, DT_ATT)
    SD = make_sensing_data(SP, P.n)
    y = _random_state(P, rng)
    ym, yr = y.copy(), y.copy()
    ref, bias0, biasq = RefStream(99), np.zeros((4, 3)), np.zeros((P.n, 5, 3))
    for coop, att in [(True, True), (False, True), (True, True), (False, True)]:
        if coop:
            perturb_cooperative(ym, P.n, SP, SD)
        if att:
            perturb_attitude(ym, P.n, SP, SD)
        _reference_perturb(yr, P, N, K, ref, bias0, biasq, coop, att)
        assert np.allclose(ym, yr, rtol=1e-12, atol=1e-13)
    assert np.allclose(SD.bias0[0], bias0, rtol=1e-13, atol=1e-15)
    assert np.allclose(SD.biasq, biasq, rtol=1e-13, atol=1e-15)
    assert not np.allclose(ym, y)  # every channel moved
    v, v0 = StateView(ym, P.n), StateView(y, P.n)
    for a, b in [(v.x0, v0.x0), (v.v0, v0.v0), (v.R0, v0.R0), (v.Omega0, v0.Omega0), (v.q, v0.q),
                 (v.omega, v0.omega), (v.l, v0.l), (v.R, v0.R), (v.Omega, v0.Omega)]:  # fmt: skip
        assert not np.allclose(a, b)


def _bound_mean(sigma, M):
    """5 standard errors of the mean of M iid N(0, sigma^2) draws (false alarm < 6e-7)."""
    return 5.0 * sigma / math.sqrt(M)


def _bound_var(M):
    """5 standard deviations of s^2 / sigma^2 for M iid normal draws: sqrt(2 / (M - 1))."""
    return 5.0 * math.sqrt(2.0 / (M - 1))


def test_white_noise_has_zero_mean_and_the_configured_variance():
    """20,000 samples x 3 axes of the payload position (sigma = N / sqrt(dt_coop)) and of the
    quadrotor rates (4 quadrotors, sigma = N / sqrt(dt_att)); the attitude error is read back as
    vee(log(R^T R_m)). Bounds: 5 standard errors (_bound_mean, _bound_var)."""
    P = make_plant_params(cable_yaw.PlantConfig())
    N = np.zeros(9)
    N[0], N[2], N[5] = 2e-3, 1e-3, 3e-3  # payload position, payload attitude, quadrotor rate
    SP = make_sensing_params(SensingConfig(5, _channels(N), SensingChannels()), DT_COOP, DT_ATT)
    SD = make_sensing_data(SP, P.n)
    y = hover_state(P)
    v = StateView(y, P.n)
    M = 20000
    ex, eR, eW = np.empty((M, 3)), np.empty((M, 3)), np.empty((M, P.n, 3))
    ym = y.copy()
    vm = StateView(ym, P.n)
    for k in range(M):
        ym[:] = y
        perturb_cooperative(ym, P.n, SP, SD)
        perturb_attitude(ym, P.n, SP, SD)
        ex[k] = vm.x0 - v.x0
        eR[k] = vee_np(_log_np(v.R0.T @ vm.R0))
        eW[k] = vm.Omega - v.Omega
    for e, sigma in [(ex, N[0] / math.sqrt(DT_COOP)), (eR, N[2] / math.sqrt(DT_COOP)),
                     (eW.reshape(M, -1), N[5] / math.sqrt(DT_ATT))]:  # fmt: skip
        m = e.size
        assert abs(e.mean()) < _bound_mean(sigma, m)
        assert np.all(np.abs(e.mean(axis=0)) < _bound_mean(sigma, e.shape[0]))
        assert abs(e.var() / sigma**2 - 1.0) < _bound_var(m)


def _log_np(R):
    """hat(theta) with exp(hat(theta)) = R (|theta| < pi), plain numpy."""
    c = np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)
    phi = math.acos(c)
    k = 0.5 if phi < 1e-8 else 0.5 * phi / math.sin(phi)
    return k * (R - R.T)


def test_bias_random_walk_variance_grows_as_density_squared_times_time():
    """300 seeds x 4 quadrotors x 3 axes = 3600 independent bias paths of the quadrotor rate
    (K in (rad/s)/sqrt(s), sampled at dt_att): Var b_k = K^2 k dt_att at k = 10 and 100, within
    5 standard deviations of a sample variance (_bound_var); the mean within 5 standard errors."""
    P = make_plant_params(cable_yaw.PlantConfig())
    Kd = np.zeros(9)
    Kd[5] = 0.02
    y = hover_state(P)
    checks = (10, 100)
    b = {k: [] for k in checks}
    for seed in range(300):
        SP = make_sensing_params(SensingConfig(1_000_003 * seed, SensingChannels(), _channels(Kd)),
                                 DT_COOP, DT_ATT)  # fmt: skip
        SD = make_sensing_data(SP, P.n)
        ym = y.copy()
        for k in range(1, checks[-1] + 1):
            perturb_attitude(ym, P.n, SP, SD)
            if k in b:
                b[k].append(SD.biasq[:, 1].ravel().copy())
    for k in checks:
        a = np.concatenate(b[k])
        var = Kd[5] ** 2 * k * DT_ATT
        assert abs(a.mean()) < _bound_mean(math.sqrt(var), a.size)
        assert abs(a.var() / var - 1.0) < _bound_var(a.size), k


@pytest.fixture(scope="module")
def noisy():
    """Attitude, direction and rate noise and biases, large enough to see (a 6 s run)."""
    return _noisy_run([])


def _noisy_run(extra):
    ov = [
        "sensing.noise_density.payload_position=2e-4",
        "sensing.noise_density.payload_attitude=2e-4",
        "sensing.noise_density.quad_attitude=2e-4",
        "sensing.noise_density.cable_direction=2e-4",
        "sensing.noise_density.cable_rate=1e-4",
        "sensing.bias_walk.quad_attitude=1e-3",
        "sensing.bias_walk.cable_direction=1e-3",
    ]
    return cable_yaw.simulate(cable_yaw.compose([*BASE, *ov, *extra]))


def test_measurements_stay_on_so3_and_s2(noisy):
    d = noisy.datasets
    assert noisy.status == "completed"
    for path in ("measured/payload_attitude", "measured/quadrotor_attitude"):
        R = d[path]
        err = np.einsum("...ji,...jk->...ik", R, R) - np.eye(3)
        assert np.abs(err).max() < 1e-12 and np.abs(np.linalg.det(R) - 1.0).max() < 1e-12, path
        assert not np.allclose(R, d[path.replace("measured/", "").replace("payload_", "payload/")
                                     .replace("quadrotor_", "quadrotors/")])  # fmt: skip
    q, w = d["measured/cable_direction"], d["measured/cable_angular_velocity"]
    assert np.abs(np.linalg.norm(q, axis=-1) - 1.0).max() < 1e-12
    assert np.abs(np.einsum("...i,...i->...", q, w)).max() < 1e-10 * max(1.0, np.abs(w).max())
    # the logged position error is the configured white noise (601 samples x 3 axes, 5 sigma)
    e = d["measured/payload_position"] - d["payload/position"]
    sigma = 2e-4 / math.sqrt(DT_COOP)
    assert abs(e.mean()) < _bound_mean(sigma, e.size) and abs(e.var() / sigma**2 - 1) < _bound_var(e.size)


def test_same_seed_same_bits_other_seed_other_bits(noisy):
    again = _noisy_run([])
    assert all(np.array_equal(again.datasets[k], v) for k, v in noisy.datasets.items())
    other = _noisy_run(["sensing.seed=1"])
    assert not np.array_equal(
        other.datasets["measured/payload_position"], noisy.datasets["measured/payload_position"]
    )


def test_zero_densities_are_bit_identical_and_log_nothing_more():
    nominal = cable_yaw.simulate(cable_yaw.compose(BASE))
    zero = cable_yaw.simulate(cable_yaw.compose([*BASE, "sensing.seed=3", "sensing.noise_density.quad_rate=0",
                                                 "sensing.bias_walk.payload_position=0.0"]))  # fmt: skip
    assert zero.datasets.keys() == nominal.datasets.keys()
    assert all(np.array_equal(zero.datasets[k], v) for k, v in nominal.datasets.items())
    # the sensing path forced on with every density 0 reads the truth exactly
    pp = runner.prepare(cable_yaw.compose(BASE))
    pp.E = pp.E._replace(measure=True, SP=pp.E.SP._replace(on=True))
    forced = run_mod.finish(runner.simulate(pp))
    assert all(np.array_equal(forced.datasets[k], v) for k, v in nominal.datasets.items())


@pytest.mark.parametrize(
    ("override", "field"),
    [
        ("sensing.noise_density.payload_position=-1e-4", "sensing.noise_density.payload_position"),
        ("sensing.bias_walk.cable_rate=-1", "sensing.bias_walk.cable_rate"),
        ("sensing.noise_density.quad_rate=inf", "sensing.noise_density.quad_rate"),
        ("sensing.seed=-3", "sensing.seed"),
    ],
)
def test_bad_densities_are_refused_with_one_line(override, field):
    with pytest.raises(ParameterError, match=f"^{field} = ") as exc:
        runner.prepare(cable_yaw.compose([*BASE, override]))
    assert "\n" not in str(exc.value)


def test_bad_density_exits_2_before_writing(tmp_path):
    out = tmp_path / "never"
    p = subprocess.run(
        [sys.executable, "-m", "cable_yaw.cli", "run", "sensing.noise_density.cable_length=-0.1",
         f"hydra.run.dir={out}"],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2 and len(lines) == 1 and "sensing.noise_density.cable_length" in lines[0], (
        p.stderr
    )
    assert not out.exists()


def test_hat_of_the_reference_log_inverts_exp():
    """The test's own log (used above) inverts geometry's exp."""
    th = np.array([0.3, -0.2, 0.1])
    assert np.allclose(vee_np(_log_np(exp_so3_np(th))), th) and np.allclose(hat_np(th), -hat_np(th).T)


def test_another_process_draws_the_same_bits(noisy):
    """The generator's state lives in the run's data: a fresh process (as a launcher's worker is)
    reproduces the measured state bit for bit."""
    code = (
        "import hashlib, sys, cable_yaw\n"
        "from tests.test_sensing import _noisy_run\n"
        "r = _noisy_run([])\n"
        "print(hashlib.sha256(r.datasets['measured/quadrotor_attitude'].tobytes()).hexdigest())\n"
    )
    root = Path(__file__).resolve().parents[1]
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=root, timeout=600)
    assert p.returncode == 0, p.stderr
    want = hashlib.sha256(noisy.datasets["measured/quadrotor_attitude"].tobytes()).hexdigest()
    assert p.stdout.strip() == want
