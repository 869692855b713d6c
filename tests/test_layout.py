"""The model and data layout: the named state slots against StateView, the log layout against
the log schema, the per-model choices of the plant, and the loop's bundles."""

from __future__ import annotations

import numpy as np
import pytest

from cable_yaw.io.schema import SCHEMA
from cable_yaw.params import make_plant_params
from cable_yaw.plant import state as st
from cable_yaw.plant.dynamics import rhs
from cable_yaw.sim.closed_loop import LOG_FIELDS, LOG_LAYOUT, LogBuffers, RunData, RunModel, make_log_buffers


def test_log_layout_covers_the_schema_once():
    """Every dataset of the schema but time and the computed /errors/ is filled by exactly one
    buffer, shaped as the schema says."""
    logged = [s.path for s in SCHEMA if s.path != "time" and not s.path.startswith("errors/")]
    assert sorted(p for _, p in LOG_LAYOUT) == sorted(logged)
    assert len({f for f, _ in LOG_LAYOUT}) == len(LOG_LAYOUT) and LogBuffers._fields == tuple(
        f for f, _ in LOG_LAYOUT
    )
    assert set(LOG_FIELDS) == set(logged) - {"tau"}
    LB = make_log_buffers(7, 3)
    by_path = {s.path: s for s in SCHEMA}
    for f, path in LOG_LAYOUT:
        assert getattr(LB, f).shape == by_path[path].expected_shape(7, 3), path


@pytest.mark.parametrize("n", [1, 4])
def test_named_slots_and_accessors_match_the_state_view(n):
    y = np.arange(st.state_size(n), dtype=float)
    v = st.StateView(y, n)
    x0, v0, R0, W0 = st.payload_state(y)
    np.testing.assert_array_equal(x0, v.x0)
    np.testing.assert_array_equal(v0, v.v0)
    np.testing.assert_array_equal(np.reshape(R0, (3, 3)), v.R0)
    np.testing.assert_array_equal(W0, v.Omega0)
    assert y[st.SLOT_R0 + st.R33] == v.R0[2, 2]
    for i in range(n):
        q, w, l, ld = st.cable_state(y, i)
        np.testing.assert_array_equal(q, v.q[i])
        np.testing.assert_array_equal(st.cable_direction(y, i), v.q[i])
        np.testing.assert_array_equal(w, v.omega[i])
        assert (l, ld, st.cable_length(y, i)) == (v.l[i], v.ldot[i], v.l[i])
        np.testing.assert_array_equal(np.reshape(st.quad_attitude(y, n, i), (3, 3)), v.R[i])
        np.testing.assert_array_equal(st.quad_rate(y, n, i), v.Omega[i])
        assert y[st.quad_base(n, i) + st.QUAD_R + st.R33] == v.R[i, 2, 2]


def test_an_unregistered_plant_model_cannot_run_as_another():
    P = make_plant_params()
    y = st.hover_state(P)
    dy, T = np.zeros_like(y), np.zeros(P.n)
    rhs(y, P, st.hover_rotor_thrusts(P), st.zero_disturbance(P.n), dy, T)  # a registered model runs
    with pytest.raises(ValueError, match="unknown plant model"):
        rhs(y, P._replace(model=7), st.hover_rotor_thrusts(P), st.zero_disturbance(P.n), dy, T)


def test_the_loop_takes_two_bundles():
    assert RunModel._fields == ("P", "S", "C", "ref", "HP", "DP", "lim", "log_every", "PC", "AN", "E")
    assert RunData._fields == ("y", "CS", "ws", "dist", "LB", "fcmd", "E")
