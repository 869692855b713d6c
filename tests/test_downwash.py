"""Rotor downwash on the rod (issue 12, effect 5; docs/MODEL.md §17.4): the jet conserves the
thrust's momentum flux, the force and moment are pinned by a plain-numpy transcription, and
they vanish when the rod is outside every jet."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from cable_yaw.airflow import make_aero_params
from cable_yaw.config import DownwashConfig, WindConfig
from cable_yaw.params import make_plant_params
from cable_yaw.plant.aero import TERM_DOWNWASH_FORCE, TERM_DOWNWASH_MOMENT, aero_terms, jet
from cable_yaw.plant.state import StateView, hover_state
from tests.helpers import random_state

ON = DownwashConfig(enabled=True)


def _params(**wind):
    A = make_aero_params(WindConfig(**wind), ON)
    return make_plant_params()._replace(aero=A), A


def _downwash_np(y, P, A):
    """(D1)-(D6) in plain numpy: closest points of the rod's axis and each jet's axis, the chord of
    the rod inside the jet clipped to the rod, drag of the jet relative to the rod's point there."""
    s = StateView(y, P.n)
    R0, x0, v0, W0 = s.R0, s.x0, s.v0, s.Omega0
    a = R0[:, 1]
    xq = s.quad_positions(P)
    F, M = np.zeros(3), np.zeros(3)
    for i in range(P.n):
        f = s.f[i].sum()
        d = s.R[i][:, 2]
        w0 = x0 - xq[i]
        # minimise |w0 + t a - z d|^2 over (t, z)
        t, z = np.linalg.solve(np.array([[1.0, -(a @ d)], [a @ d, -1.0]]), np.array([-(a @ w0), -(d @ w0)]))
        if f <= 0 or z <= 0:
            continue
        vh = math.sqrt(f / (2 * A.rho * A.disc_area))
        r_inf = math.sqrt(A.disc_area / (2 * math.pi))
        rj = r_inf + A.spread * z
        V = 2 * vh * r_inf / rj
        dist = np.linalg.norm(w0 + t * a - z * d)
        if dist >= rj:
            continue
        c = math.sqrt(rj**2 - dist**2) / np.linalg.norm(np.cross(a, d))
        t1, t2 = max(t - c, -A.length0 / 2), min(t + c, A.length0 / 2)
        if t2 <= t1:
            continue
        tm = (t1 + t2) / 2
        rb = np.array([0.0, tm, 0.0])
        vrel = V * d - (v0 + R0 @ np.cross(W0, rb))
        vn = vrel - (vrel @ a) * a
        Fi = 0.5 * A.rho * A.cd0 * A.width0 * (t2 - t1) * np.linalg.norm(vn) * vn
        F += Fi
        M += np.cross(rb, R0.T @ Fi)
    return F, M


def test_jet_conserves_the_thrust_momentum_flux():
    P, A = _params()
    for f, z in [(10.5, 0.0), (10.5, 0.9), (4.0, 3.0)]:
        r, V = jet(f, A, z)
        assert A.rho * math.pi * r * r * V * V == pytest.approx(f, rel=1e-12)
    r0, V0 = jet(10.5, A, 0.0)  # the contracted slipstream: r_inf = R_eq / sqrt 2 at 2 v_h
    assert r0 == pytest.approx(math.sqrt(A.disc_area / math.pi) / math.sqrt(2), rel=1e-12)
    assert V0 == pytest.approx(2 * math.sqrt(10.5 / (2 * A.rho * A.disc_area)), rel=1e-12)


def test_downwash_matches_the_transcription_on_random_states():
    rng = np.random.default_rng(11)
    P, A = _params(payload_cd=1.9, payload_width=0.18, rho_air=1.15)
    terms = np.zeros((P.n + 3, 3))
    hits = 0
    for _ in range(60):
        y = random_state(rng, P, swing=0.15, quad_tilt=0.2, rotor_thrust=4.0)
        aero_terms(y, P, np.zeros(3), terms)
        F, M = _downwash_np(y, P, A)
        np.testing.assert_allclose(terms[TERM_DOWNWASH_FORCE], F, rtol=1e-10, atol=1e-13)
        np.testing.assert_allclose(terms[TERM_DOWNWASH_MOMENT], M, rtol=1e-10, atol=1e-13)
        hits += np.linalg.norm(F) > 0
    assert hits > 30  # most random states put the rod in some jet


def test_downwash_at_hover_pushes_the_rod_down_with_no_moment():
    """The paper's geometry at hover (vertical cables, quadrotors above the attachment points):
    the symmetric jets push the rod straight down, without moment: 15.8 N at the hover thrusts,
    against the rod's 18.3 N weight (docs/MODEL.md §17.4)."""
    P, A = _params()
    y = hover_state(P)
    terms = np.zeros((P.n + 3, 3))
    aero_terms(y, P, np.zeros(3), terms)
    F, M = terms[TERM_DOWNWASH_FORCE], terms[TERM_DOWNWASH_MOMENT]
    Fnp, _ = _downwash_np(y, P, A)
    np.testing.assert_allclose(F, Fnp, rtol=1e-12)
    assert F[2] == pytest.approx(15.85, abs=0.01) and abs(F[0]) < 1e-12 and abs(F[1]) < 1e-12
    np.testing.assert_allclose(M, 0.0, atol=1e-12)


def test_no_force_when_the_rod_is_outside_every_jet():
    P, A = _params()
    terms = np.zeros((P.n + 3, 3))
    y = hover_state(P)
    s = StateView(y, P.n)
    # every cable swung 60 degrees across the rod (about the rod's axis y): the quadrotors stand
    # 0.7 m off to the side, their jets (0.2 m wide there) pointing straight down past the rod
    s.q[:] = Rotation.from_rotvec([0.0, math.radians(60), 0.0]).apply([0.0, 0.0, 1.0])
    aero_terms(y, P, np.zeros(3), terms)
    assert np.all(terms[TERM_DOWNWASH_FORCE] == 0.0) and np.all(terms[TERM_DOWNWASH_MOMENT] == 0.0)
    # jets pointing up (inverted quadrotors): the rod is behind every disc
    s.q[:] = (0.0, 0.0, 1.0)
    s.R[:] = Rotation.from_rotvec([math.pi, 0.0, 0.0]).as_matrix()
    aero_terms(y, P, np.zeros(3), terms)
    assert np.all(terms[TERM_DOWNWASH_FORCE] == 0.0)
    # no thrust, no jet
    s.R[:] = np.eye(3)
    s.f[:] = 0.0
    aero_terms(y, P, np.zeros(3), terms)
    assert np.all(terms[TERM_DOWNWASH_FORCE] == 0.0)


def test_bad_downwash_values_are_refused():
    from cable_yaw.validate import ParameterError

    for field, kw in [
        ("downwash.rotor_radius", {"rotor_radius": 0.0}),
        ("downwash.spread", {"spread": -0.1}),
    ]:
        with pytest.raises(ParameterError, match=field):
            make_aero_params(WindConfig(), DownwashConfig(enabled=True, **kw))
