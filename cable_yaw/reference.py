"""The reference contract between a trajectory and the controller (``docs/MODEL.md`` §11.1-§11.3, (58)).

A trajectory (any object of :class:`cable_yaw.scenario.reference.Trajectory`, Python or compiled)
fills a :class:`ReferenceTable` before the closed loop starts: one row per cooperative update, at
exactly the simulation times the loop uses (tau = s h for the plant steps s with
s % coop_every == 0, so row k belongs to step s = k coop_every). The loop hands row k to the
cooperative layer, which reads it with :func:`reference_row`. So the controller knows nothing of
how a path is made, and a trajectory needs no numba.

Columns of a row (inertial frame, e3 down, SI units):

=========  ==========================  =========================================
columns    content                     frame / units
=========  ==========================  =========================================
0:3        x0d                         inertial, m
3:6        v0d                         inertial, m/s
6:9        a0d (= x0d'')               inertial, m/s^2
9, 10      cos psi0d, sin psi0d        payload heading (58), from e1 towards e2
11, 12     psi0d', psi0d''             rad/s, rad/s^2
=========  ==========================  =========================================

The payload attitude reference is a heading, as (58) makes it: R0d = R_z(psi0d), Omega0d =
(0, 0, psi0d'), Omega0d' = (0, 0, psi0d'') (desired body frame, whose third axis is e3).
:func:`reference_row` builds them with their structural zeros and ones as constants, exactly as
the compiled figure-eight kernel does: so the compiler sees the same expressions as when the
controller evaluated the kernel inline, and the run is bit-identical to it (the kernels allow
floating-point contraction, which a table of nine loaded matrix entries would change). A
trajectory whose attitude reference is not a heading needs more columns here.

This module sits beside :mod:`cable_yaw.geometry` at the bottom of the layers: ``control/`` reads
the table, ``scenario/`` fills it, ``sim/`` builds it.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from cable_yaw._jit import jit

REF_X, REF_V, REF_A, REF_COS, REF_SIN, REF_PSIDOT, REF_PSIDDOT = 0, 3, 6, 9, 10, 11, 12
REF_COLS = 13
MAX_REF_ENTRIES = 1 << 26  # 512 MiB of float64: far beyond any run (192 s at 100 Hz: 19 200 x 13)


class ReferenceTable(NamedTuple):
    """The desired payload motion on the cooperative grid.

    ``tau0`` (s): simulation time of t = 0 (the yaw switch of the heading (§11.4); the metrics'
    time axis). ``rows`` (K, :data:`REF_COLS`) float64: row k at tau = k coop_every h (layout in
    the module docstring).
    """

    tau0: float
    rows: np.ndarray


@jit(inline="always")
def reference_row(T, k):
    """Row ``k`` of the :class:`ReferenceTable` ``T`` as tuples ``(x0d, v0d, a0d, R0d, Omega0d,
    Omega0d')``: three inertial 3-tuples (m, m/s, m/s^2), R0d = R_z(psi0d) a row-major 9-tuple
    (body -> inertial) and two payload-body 3-tuples (rad/s, rad/s^2) of (58). Indexes the 2-D
    array directly (no row view)."""
    r = T.rows
    x = (r[k, 0], r[k, 1], r[k, 2])
    v = (r[k, 3], r[k, 4], r[k, 5])
    a = (r[k, 6], r[k, 7], r[k, 8])
    c = r[k, REF_COS]
    s = r[k, REF_SIN]
    R = (c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
    return x, v, a, R, (0.0, 0.0, r[k, REF_PSIDOT]), (0.0, 0.0, r[k, REF_PSIDDOT])
