"""Whether a set of attitude gains saturates the rotors at hover (the bound of a tuning search space).

At hover every rotor of quadrotor i carries f_h,i = (m_i g + T_i)/4 (:func:`hover_rotor_thrusts`, the
static equilibrium of §11.6). A stated *reference error* - a rotation by ``tilt_deg`` about one
body-horizontal axis with a rate ``tilt_rate`` about it, or a rotation by ``yaw_deg`` about b3 with a
rate ``yaw_rate`` - makes the PD part of the attitude law demand, per axis (the attitude error of a
rotation by theta about one axis is sin(theta) along it: e_R = vee(Rd^T R - R^T Rd)/2, (61); the
tilt error of (50) and the yaw error of (55) have the same magnitude near hover):

    M_b = k_b sin(theta) + k_wb omega     (N m, body x or y)
    M_y = k_y sin(psi)   + k_wy r         (N m, body z)

and the inverse of the mixer (23) spreads a single-axis moment as +-M_b / (4 s) (s = d/sqrt(2),
the lever) or +-M_y / (4 c_tau) over the four rotors. The gains saturate the rotors at hover when
such a change leaves [0, f_max] from f_h on some rotor of some quadrotor. The integral terms start
at zero and are left out; the feed-forward terms vanish at hover.

The demand grows with every gain (they are positive), so a box of gains saturates nowhere iff its
upper corner does not.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from cable_yaw.params import PlantParams
from cable_yaw.plant.state import hover_rotor_thrusts


class HoverReference(NamedTuple):
    """The reference error at hover: tilt (deg, rad/s) about a body-horizontal axis, yaw (deg, rad/s)."""

    tilt_deg: float = 5.0
    tilt_rate: float = 0.5
    yaw_deg: float = 5.0
    yaw_rate: float = 0.1


def rotor_changes(
    kb: float, kwb: float, ky: float, kwy: float, ref: HoverReference, lever: float, c_tau: float
) -> tuple[float, float]:
    """|Delta f| per rotor (N) for the reference tilt error and for the reference yaw error at hover:
    (k_b sin(theta) + k_wb omega) / (4 s) and (k_y sin(psi) + k_wy r) / (4 c_tau), the inverse of (23)
    applied to the PD moment of (61)/(50) and (55)."""
    m_b = kb * math.sin(math.radians(ref.tilt_deg)) + kwb * ref.tilt_rate
    m_y = ky * math.sin(math.radians(ref.yaw_deg)) + kwy * ref.yaw_rate
    return m_b / (4.0 * lever), m_y / (4.0 * c_tau)


def hover_headroom(P: PlantParams) -> float:
    """The smallest room (N) a rotor has at hover before 0 or f_max: min over rotors of
    min(f_h, f_max - f_h)."""
    f_h = hover_rotor_thrusts(P)
    return float(min(np.min(f_h), P.f_max - np.max(f_h)))


def hover_saturation(gains: object, P: PlantParams, ref: HoverReference) -> str | None:
    """None if the gains (``gains.kb``, ``kwb``, ``ky``, ``kwy``) keep every rotor in [0, f_max] under
    the reference error at hover; else one line saying which axis saturates and by how much."""
    room = hover_headroom(P)
    d_tilt, d_yaw = rotor_changes(gains.kb, gains.kwb, gains.ky, gains.kwy, ref, P.lever, P.c_tau)
    if room <= 0.0:
        return f"the rotors have no room at hover ({room:.3g} N before 0 or f_max = {P.f_max:g} N)"
    tilt = f"k_b = {gains.kb:g}, k_wb = {gains.kwb:g} at {ref.tilt_deg:g} deg, {ref.tilt_rate:g} rad/s"
    yaw = f"k_y = {gains.ky:g}, k_wy = {gains.kwy:g} at {ref.yaw_deg:g} deg, {ref.yaw_rate:g} rad/s"
    for what, d, terms in (("tilt", d_tilt, tilt), ("yaw", d_yaw, yaw)):
        if d > room:
            return (
                f"saturates the rotors at hover: the {what} gains ({terms}) change a rotor by {d:.3g} N,"
                f" more than the {room:.3g} N it has before 0 or f_max = {P.f_max:g} N"
            )
    return None


__all__ = ["HoverReference", "hover_headroom", "hover_saturation", "rotor_changes"]
