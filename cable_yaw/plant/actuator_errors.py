"""The true rotors (issue 12, effect 6; docs/MODEL.md §18.2).

The allocation (M1) assumes four identical rotors of time constant tau_m whose thrust is the
command. The true rotor j of quad i has its own thrust gain g_ij (the ratio of its thrust
coefficient to the one the allocation uses: the controller commands thrust in N, so a wrong
thrust coefficient is a thrust gain) and time constant tau_ij, and its thrust carries noise:

    f_ij' = (g_ij f_cmd,ij - f_ij) / tau_ij           (60) per rotor, the lag acting on omega^2
    produced thrust = f_ij + w_ij                       w_ij ~ N(0, sigma^2), white

w is drawn once per plant step of length h and held over it (zero-order hold): a band-limited
white noise of variance sigma^2 N^2, one-sided PSD 2 sigma^2 h N^2/Hz up to 1 / (2 h). It acts
on the force and moment of (22), (23) but not on the rotor state (60), so the logged
``quadrotors/rotor_thrust`` (and the thrust and moment computed from it) are the noise-free
rotor thrusts. The plant's right-hand side does not know of it (no cost without noise): the
loop shifts the rotor states by w over each step (:func:`true_rotor_inputs`).
The draws: :mod:`cable_yaw.distributions` (``actuators.thrust_coefficient`` relative only;
``actuators.time_constant`` relative or absolute on ``plant.rotor_time_constant``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from cable_yaw import distributions as dd
from cable_yaw._jit import jit
from cable_yaw.config import ActuatorsConfig
from cable_yaw.params import PlantParams
from cable_yaw.plant.state import rotor_base
from cable_yaw.validate import positive

KEY_GAIN, KEY_TAU, KEY_NOISE = 0, 1, 2  # streams of actuators.seed


def make_actuator_errors(
    cfg: ActuatorsConfig, P: PlantParams
) -> tuple[np.ndarray, float, int, dict[str, Any] | None]:
    """(the held-input array of the true rotors, noise std sigma (N), seed, the record for the log,
    None when every rotor is nominal and noise-free). The array is (n, 12) = [commands (filled
    per step) | thrust gains g | time constants tau (s)] when some rotor differs from the
    nominal one, else (n, 4): nominal rotors keep the nominal kernel path (its compiled
    arithmetic, so zero errors are bit-identical to none). Raises ParameterError (one line)."""
    seed = dd.seed_value("actuators.seed", cfg.seed)
    sigma = positive("actuators.thrust_noise_std", cfg.thrust_noise_std, "N", allow_zero=True)
    gain = dd.parse("actuators.thrust_coefficient", cfg.thrust_coefficient, (dd.RELATIVE,), None)
    tau = dd.parse("actuators.time_constant", cfg.time_constant, (dd.RELATIVE, dd.ABSOLUTE), -P.tau_m)
    if gain is None and tau is None and sigma == 0.0:
        return np.zeros((P.n, 4)), 0.0, seed, None
    shape = (P.n, 4)
    g = dd.realise("actuators.thrust_coefficient", gain, 1.0, shape, seed, KEY_GAIN)
    t = dd.realise("actuators.time_constant", tau, P.tau_m, shape, seed, KEY_TAU)
    nominal = bool(np.all(g == 1.0) and np.all(t == P.tau_m))
    inputs = np.zeros((P.n, 4)) if nominal else np.hstack([np.zeros(shape), g, t])
    record = {"seed": seed, "thrust_gain": g.tolist(), "time_constant": t.tolist(), "thrust_noise_std": sigma}
    return inputs, sigma, seed, record


def noise_table(sigma: float, seed: int, n_steps: int, n: int) -> np.ndarray:
    """The thrust noise w (n_steps, n, 4), N, one row per plant step (empty for sigma = 0)."""
    if sigma == 0.0:
        return np.zeros((0, n, 4))
    return sigma * dd.stream(seed, KEY_NOISE).standard_normal((n_steps, n, 4))


@jit
def true_rotor_inputs(y, cmd, noise, s, out):
    """The held inputs of plant step s for the true rotors: ``out[:, :4]`` <- the commands cmd
    (n, 4) (``out[:, 4:]``, if any, holds the gains g and time constants). With thrust noise
    (``noise`` (n_steps, n, 4), N, not empty) the rotor states in y (18 + 24n,) are shifted by
    that step's w and the commands by w / g: over the step the integrator then sees the produced
    thrusts f + w in (22), (23) while the rotor law (60) is unchanged, (g (c + w/g) - (f + w)) /
    tau = (g c - f) / tau (w is held over the step); :func:`remove_thrust_noise` undoes the
    shift after it. Returns ``out``."""
    n = cmd.shape[0]
    noisy = noise.shape[0] > 0
    for i in range(n):
        r = rotor_base(n, i)
        for j in range(4):
            if noisy:
                w = noise[s, i, j]
                y[r + j] += w
                out[i, j] = cmd[i, j] + (w / out[i, 4 + j] if out.shape[1] > 4 else w)
            else:
                out[i, j] = cmd[i, j]
    return out


@jit
def remove_thrust_noise(y, noise, s):
    """After plant step s: the rotor states back to the noise-free f (see true_rotor_inputs)."""
    n = noise.shape[1]
    for i in range(n):
        r = rotor_base(n, i)
        for j in range(4):
            y[r + j] -= noise[s, i, j]
