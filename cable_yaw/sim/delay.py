"""Communication delays (``docs/MODEL.md`` §19.1): ring buffers of the true state (sensing delay)
and of the cooperative layer's held outputs (transport delay of the commands), per link.

Delays are whole plant steps d = D / h (the config gives D in s, a multiple of h). A read at
plant step s with jitter J = j_max h uses d + j steps, j drawn per read (own seeded stream) on
{-j_max, ..., j_max} (``uniform``: each with probability 1 / (2 j_max + 1), mean 0, variance
j_max (j_max + 1) / 3 steps^2); j_max <= d, so a read never needs the future. Before step 0 there
is nothing to read: a read of step s - d - j < 0 gets step 0 (the initial state, at rest; the
first command).

* Sensing: the state at plant step s is stored in slot s mod L_s of ``ybuf`` (L_s = max(d + j_max)
  + 1) before the controllers run; link 0 (the payload: x0, v0, R0, Omega0, read by the cooperative
  layer), link 1 + i (cable i: q_i, omega_i, l_i, cooperative layer) and link 1 + n + i (quadrotor
  i: R_i, Omega_i, its attitude layer) are each copied from their own delayed slot into the
  measured state.
* Commands: the cooperative update number c (at step c coop_every) stores what the attitude layer
  reads of it (:data:`COMMAND_FIELDS`) in slot c mod L_c of ``cbuf``; quadrotor i's attitude
  update at step s reads the update in force at step s - d_i - j, number
  floor((s - d_i - j) / coop_every), from L_c = max(d + j_max) // coop_every + 2 slots.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from cable_yaw import registry as R
from cable_yaw._jit import jit
from cable_yaw.config import DelayConfig
from cable_yaw.noise import seed_state, uniform_int
from cable_yaw.plant.state import CABLE_STRIDE, QUAD_STRIDE, cable_base, quad_base
from cable_yaw.sim.sensing import seed_value
from cable_yaw.validate import fail as _fail

MAX_DELAY = 10.0  # s: a longer "delay" is a lost link, not a delay (and its buffer would be large)
#: the cooperative outputs the attitude layer reads (control/attitude.py), (CtrlState field, width)
COMMAND_FIELDS = (("u", 3), ("b3d", 3), ("b3d_dot", 3), ("b3d_ddot", 3), ("b1c", 3), ("Rd", 9),
                  ("Wd", 3), ("Wd_dot", 3))  # fmt: skip
COMMAND_WIDTH = sum(w for _, w in COMMAND_FIELDS)
JITTER_UNIFORM = R.JITTER_DISTRIBUTIONS.id("uniform")
DISPATCHED_JITTER = (JITTER_UNIFORM,)  # the distributions _draw implements


class DelayParams(NamedTuple):
    """``sense_on`` / ``cmd_on``: any sensing / command delay; ``sense_steps``, ``sense_jitter``
    (n + 1,) int64 (link 0 the payload, 1 + i quadrotor i), ``cmd_steps``, ``cmd_jitter`` (n,)
    int64, in plant steps; ring lengths ``n_state`` (plant steps) and ``n_cmd`` (cooperative
    updates); ``distribution`` (registry.JITTER_DISTRIBUTIONS id); ``seed`` of the jitter stream."""

    sense_on: bool
    cmd_on: bool
    sense_steps: np.ndarray
    sense_jitter: np.ndarray
    cmd_steps: np.ndarray
    cmd_jitter: np.ndarray
    n_state: int
    n_cmd: int
    distribution: int
    seed: int


class DelayData(NamedTuple):
    """Mutable: ``ybuf`` (n_state, 18 + 24n) true states, ``cbuf`` (n_cmd, n, COMMAND_WIDTH)
    cooperative outputs, ``CSa`` the controller state the attitude layer reads (its command
    fields own arrays, the rest shared with the loop's CtrlState), ``used_sense`` (2n + 1,) and
    ``used_cmd`` (n,) int64 the delays of the last reads (steps), the jitter stream ``state``."""

    ybuf: np.ndarray
    cbuf: np.ndarray
    CSa: Any
    used_sense: np.ndarray
    used_cmd: np.ndarray
    state: np.ndarray


def _steps(field: str, value: Any, h: float, n: int, per_link: bool) -> np.ndarray:
    """Seconds (a number, or a list of n for ``per_link``) -> int64 steps (n,) or (1,); each a
    finite multiple of h in [0, MAX_DELAY]."""
    allowed = f"must be a multiple of the plant step {h:g} s in [0, {MAX_DELAY:g}] s"
    if per_link and isinstance(value, list | tuple):
        if len(value) != n:
            _fail(field, value, f"must be one number or a list of n = {n} ({allowed[8:]})")
        values = list(value)
    else:
        values = [value] * (n if per_link else 1)
    out = []
    for v in values:
        try:
            x = float(v)
        except (TypeError, ValueError):
            _fail(field, value, allowed)
        if isinstance(v, bool) or not 0.0 <= x <= MAX_DELAY:
            _fail(field, value, allowed)
        k = round(x / h)
        if abs(x / h - k) > 1e-9 * max(1.0, x / h):
            _fail(field, value, allowed)
        out.append(k)
    return np.array(out, dtype=np.int64)


def make_delay_params(cfg: DelayConfig, n: int, h: float, coop_every: int) -> DelayParams:
    """Validated :class:`DelayParams` for n quadrotors, plant step h (s), ``coop_every`` plant
    steps per cooperative update. Jitter larger than its link's delay is refused."""
    cfg = cfg or DelayConfig()
    cmd = _steps("delay.command", cfg.command, h, n, True)
    cmd_j = _steps("delay.command_jitter", cfg.command_jitter, h, n, True)
    sense, sense_j = (np.concatenate([
        _steps(f"delay.payload_sensing{jit}", getattr(cfg, f"payload_sensing{jit}"), h, n, False),
        _steps(f"delay.cable_sensing{jit}", getattr(cfg, f"cable_sensing{jit}"), h, n, True),
        _steps(f"delay.attitude_sensing{jit}", getattr(cfg, f"attitude_sensing{jit}"), h, n, True),
    ]) for jit in ("", "_jitter"))  # fmt: skip
    links = {"command": (cmd, cmd_j), "payload_sensing": (sense[:1], sense_j[:1]),
             "cable_sensing": (sense[1 : n + 1], sense_j[1 : n + 1]),
             "attitude_sensing": (sense[n + 1 :], sense_j[n + 1 :])}  # fmt: skip
    for name, (d, j) in links.items():
        bad = np.flatnonzero(j > d)
        if bad.size:
            value = getattr(cfg, f"{name}_jitter")
            limit = f"[0, delay.{name}] (= {d[bad[0]] * h:g} s)"
            _fail(f"delay.{name}_jitter", value, f"must lie in {limit}: a read cannot be of the future")
    dist = R.JITTER_DISTRIBUTIONS.get(cfg.jitter_distribution, "delay.jitter_distribution").id
    if dist not in DISPATCHED_JITTER:  # a registered option _draw has no branch for
        _fail("delay.jitter_distribution", cfg.jitter_distribution, "has no kernel (cable_yaw/sim/delay.py)")
    return DelayParams(
        sense_on=bool(np.any(sense > 0)),
        cmd_on=bool(np.any(cmd > 0)),
        sense_steps=sense, sense_jitter=sense_j, cmd_steps=cmd, cmd_jitter=cmd_j,
        n_state=int(np.max(sense + sense_j)) + 1,
        n_cmd=int(np.max(cmd + cmd_j)) // coop_every + 2,
        distribution=dist,
        seed=seed_value("delay.seed", cfg.seed),
    )  # fmt: skip


def make_delay_data(DL: DelayParams, n: int, ny: int, CS: Any) -> DelayData:
    """Zeroed ring buffers (one slot each for an effect that is off) and the attitude layer's
    view of the controller state (``CS`` itself without command delays)."""
    CSa = CS
    if DL.cmd_on:
        CSa = CS._replace(**{f: np.zeros_like(getattr(CS, f)) for f, _ in COMMAND_FIELDS})
    return DelayData(
        np.zeros((DL.n_state if DL.sense_on else 1, ny)),
        np.zeros((DL.n_cmd if DL.cmd_on else 1, n, COMMAND_WIDTH)),
        CSa,
        DL.sense_steps.copy(),
        DL.cmd_steps.copy(),
        seed_state(DL.seed),
    )


@jit(inline="always")
def _draw(base, jmax, state):
    """base + j, j uniform on {-jmax, ..., jmax} (no draw when jmax = 0)."""
    if jmax == 0:
        return base
    return base + uniform_int(state, -jmax, jmax)


@jit
def store_state(s, y, DD):
    """Keep the true state of plant step s (slot s mod n_state)."""
    row = s % DD.ybuf.shape[0]
    for j in range(y.shape[0]):
        DD.ybuf[row, j] = y[j]


@jit(inline="always")
def _copy_link(s, link, first, count, DL, DD, ym):
    """ym[first : first + count] from the true state of step s - (delay + jitter) of ``link``."""
    d = _draw(DL.sense_steps[link], DL.sense_jitter[link], DD.state)
    DD.used_sense[link] = d
    row = max(s - d, 0) % DD.ybuf.shape[0]
    for j in range(first, first + count):
        ym[j] = DD.ybuf[row, j]


@jit
def delayed_cooperative(s, n, DL, DD, ym):
    """The slots the cooperative layer reads, before the sensing errors: the payload's 18 (link
    0) and cable i's 8 (link 1 + i), each from its delayed true state."""
    _copy_link(s, 0, 0, 18, DL, DD, ym)
    for i in range(n):
        _copy_link(s, 1 + i, cable_base(i), CABLE_STRIDE, DL, DD, ym)


@jit
def delayed_attitude(s, n, DL, DD, ym):
    """The slots the attitude layer reads: quadrotor i's 12 (link 1 + n + i), delayed."""
    for i in range(n):
        _copy_link(s, 1 + n + i, quad_base(n, i), QUAD_STRIDE, DL, DD, ym)


@jit
def store_commands(k, CS, DD):
    """Keep what the attitude layer reads of cooperative update number k (slot k mod n_cmd),
    in the order of :data:`COMMAND_FIELDS`."""
    row = k % DD.cbuf.shape[0]
    for i in range(CS.u.shape[0]):
        for j in range(3):
            DD.cbuf[row, i, j] = CS.u[i, j]
            DD.cbuf[row, i, 3 + j] = CS.b3d[i, j]
            DD.cbuf[row, i, 6 + j] = CS.b3d_dot[i, j]
            DD.cbuf[row, i, 9 + j] = CS.b3d_ddot[i, j]
            DD.cbuf[row, i, 12 + j] = CS.b1c[i, j]
            DD.cbuf[row, i, 24 + j] = CS.Wd[i, j]
            DD.cbuf[row, i, 27 + j] = CS.Wd_dot[i, j]
        for j in range(9):
            DD.cbuf[row, i, 15 + j] = CS.Rd[i, j]


@jit
def received_commands(s, coop_every, DL, DD):
    """Fill the command fields of ``DD.CSa`` with what each quadrotor receives at plant step s:
    the cooperative update in force at step s - d_i - j."""
    A = DD.CSa
    for i in range(A.u.shape[0]):
        d = _draw(DL.cmd_steps[i], DL.cmd_jitter[i], DD.state)
        DD.used_cmd[i] = d
        row = (max(s - d, 0) // coop_every) % DD.cbuf.shape[0]
        for j in range(3):
            A.u[i, j] = DD.cbuf[row, i, j]
            A.b3d[i, j] = DD.cbuf[row, i, 3 + j]
            A.b3d_dot[i, j] = DD.cbuf[row, i, 6 + j]
            A.b3d_ddot[i, j] = DD.cbuf[row, i, 9 + j]
            A.b1c[i, j] = DD.cbuf[row, i, 12 + j]
            A.Wd[i, j] = DD.cbuf[row, i, 24 + j]
            A.Wd_dot[i, j] = DD.cbuf[row, i, 27 + j]
        for j in range(9):
            A.Rd[i, j] = DD.cbuf[row, i, 15 + j]
