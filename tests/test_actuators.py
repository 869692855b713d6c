"""Mixer (23) and allocation (M1): geometry, inverse, saturation."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from cable_yaw.plant.actuators import (
    ALLOCATION_CLIP,
    ALLOCATION_YAW_LAST,
    allocate,
    mixer_matrix,
    rotor_wrench,
)
from tests.helpers import reference_params
from tests.reference import cartesian as ref

finite = st.floats(-50, 50, allow_nan=False)


def test_mixer_matches_rotor_geometry(plant, rng):
    """The matrix of (23) equals the wrench computed from rotor positions and spin directions."""
    P = plant.params
    A = mixer_matrix(P.lever, P.c_tau)
    f = rng.uniform(0, 4, (P.n, 4))
    thrust, moment = ref.rotor_wrench(f, reference_params(P))
    np.testing.assert_allclose(f @ A.T, np.c_[thrust, moment], rtol=1e-14, atol=1e-15)
    for j in range(P.n):
        tot, M = rotor_wrench(*f[j], P.lever, P.c_tau)
        np.testing.assert_allclose([tot, *M], A @ f[j], rtol=1e-14, atol=1e-15)


@given(f=st.floats(0, 16), m1=st.floats(-0.4, 0.4), m2=st.floats(-0.4, 0.4), m3=st.floats(-0.1, 0.1))
@settings(max_examples=200, deadline=None)
def test_allocation_inverts_the_mixer_when_feasible(plant, f, m1, m2, m3):
    P = plant.params
    A = mixer_matrix(P.lever, P.c_tau)
    exact = np.linalg.solve(A, [f, m1, m2, m3])
    for mode in (ALLOCATION_CLIP, ALLOCATION_YAW_LAST):
        cmd, m3_done = allocate(f, (m1, m2, m3), P.lever, P.c_tau, P.f_max, mode)
        out = np.array(cmd)
        if np.all((exact >= 0) & (exact <= P.f_max)):
            np.testing.assert_allclose(out, exact, rtol=1e-12, atol=1e-12)
            assert abs(m3_done - m3) < 1e-12
        assert np.all((out >= 0.0) & (out <= P.f_max))
        np.testing.assert_allclose(m3_done, (A @ out)[3], atol=1e-14)


@given(f=finite, m1=finite, m2=finite, m3=finite)
@settings(max_examples=300, deadline=None)
def test_allocation_never_leaves_the_thrust_range(plant, f, m1, m2, m3):
    P = plant.params
    for mode in (ALLOCATION_CLIP, ALLOCATION_YAW_LAST):
        out = np.array(allocate(f, (m1, m2, m3), P.lever, P.c_tau, P.f_max, mode)[0])
        assert np.all((out >= 0.0) & (out <= P.f_max))


@given(f=st.floats(4, 12), m1=st.floats(-0.1, 0.1), m2=st.floats(-0.1, 0.1), m3=st.floats(-1, 1))
@settings(max_examples=200, deadline=None)
def test_yaw_last_keeps_thrust_and_tilt_moments(plant, f, m1, m2, m3):
    """When [f, M1, M2, 0] is feasible, yaw-last keeps f, M1, M2 exactly and gives up yaw only,
    scaling it by the largest feasible fraction."""
    P = plant.params
    A = mixer_matrix(P.lever, P.c_tau)
    base = np.linalg.solve(A, [f, m1, m2, 0.0])
    if not np.all((base >= 0) & (base <= P.f_max)):
        return
    cmd, m3_done = allocate(f, (m1, m2, m3), P.lever, P.c_tau, P.f_max, ALLOCATION_YAW_LAST)
    out = np.array(cmd)
    np.testing.assert_allclose((A @ out)[:3], [f, m1, m2], atol=1e-12)
    assert abs(m3_done) <= abs(m3) + 1e-15 and m3_done * np.sign(m3) >= -1e-15  # same sign, not larger
    if abs(m3_done) < abs(m3) - 1e-12:  # yaw was cut: some rotor sits at a bound
        assert np.isclose(out, 0.0, atol=1e-12).any() or np.isclose(out, P.f_max, atol=1e-12).any()
