"""Independent Cartesian Newton-Euler reference model ("test oracle").

This module models ``n >= 3`` quadrotors carrying a rigid payload through massless elastic cables, written
directly from Newton's and Euler's laws in plain numpy.  Every body has its own Cartesian position and
velocity; the cables are springs (with optional dampers) between the centre of mass of quadrotor ``i`` and
attachment point ``i`` on the payload.  The production code (package ``cable_yaw``) uses a different
formulation (cable direction on S^2 and cable length as states), and this file is what it is checked
against, so it deliberately imports nothing from ``cable_yaw``.

Conventions
-----------
* Inertial frame with ``e3 = [0, 0, 1]`` pointing **down**; gravity acceleration is ``+g e3``.
* ``R`` in SO(3) maps body -> inertial coordinates; ``Omega`` is the body angular velocity and
  ``dR/dt = R hat(Omega)`` with ``hat(a) b = a x b``.
* Cable ``i``: ``d_i = p_i - xq_i`` (quad -> attachment point), ``l_i = |d_i|``, ``q_i = d_i / l_i``, so
  ``q_i`` points from the quad down to the payload.  The tension ``T_i`` acts as ``-T_i q_i`` on the
  payload (at ``p_i``) and ``+T_i q_i`` on the quad (at its centre of mass).
* Rotor ``j`` of a quad pushes along ``-b3`` with thrust ``f_j`` [N]; actual thrusts follow the commanded
  ones with a first-order lag ``df/dt = (fcmd - f) / tau_m``.

Units are SI throughout (m, s, kg, N, N m, rad).

Data layout
-----------
Parameters ``p`` (dict):
    ``"m0"`` payload mass [kg]; ``"J0"`` (3, 3) payload inertia, body frame [kg m^2];
    ``"m"`` (n,) quad masses [kg]; ``"J"`` (n, 3, 3) quad inertias, body frame [kg m^2];
    ``"rho"`` (n, 3) attachment points in the payload body frame [m];
    ``"l0"`` cable rest length [m]; ``"k"`` cable stiffness [N/m]; ``"c"`` cable damping [N s/m];
    ``"g"`` gravity [m/s^2]; ``"d"`` quad arm length [m]; ``"c_tau"`` rotor torque/thrust ratio [m];
    ``"tau_m"`` rotor time constant [s]; ``"unilateral"`` (bool, optional, default False).
State ``s`` (dict):
    ``"x0"``, ``"v0"`` (3,) payload position / velocity, inertial [m, m/s];
    ``"R0"`` (3, 3) payload attitude; ``"W0"`` (3,) payload body rate [rad/s];
    ``"xq"``, ``"vq"`` (n, 3) quad positions / velocities, inertial;
    ``"Rq"`` (n, 3, 3) quad attitudes; ``"Wq"`` (n, 3) quad body rates [rad/s];
    ``"f"`` (n, 4) actual rotor thrusts [N].
Inputs:
    ``fcmd`` (n, 4) commanded rotor thrusts [N];
    ``dist`` (dict, constant disturbances, missing keys mean zero): ``"F0"`` (3,) inertial force on the
    payload at its centre of mass [N]; ``"M0"`` (3,) payload body moment [N m]; ``"Fq"`` (n, 3) inertial
    forces on the quads [N]; ``"Mq"`` (n, 3) quad body moments [N m].
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

E3 = np.array([0.0, 0.0, 1.0])

STATE_KEYS = ("x0", "v0", "R0", "W0", "xq", "vq", "Rq", "Wq", "f")

# Spin direction of the rotors: reaction torque is sign_j * c_tau * f_j * e3 (body frame).
# Rotors 1 and 3 give -c_tau f e3, rotors 2 and 4 give +c_tau f e3.
ROTOR_TORQUE_SIGN = np.array([-1.0, 1.0, -1.0, 1.0])


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product along the last axis (broadcasting); same result as ``np.cross`` but faster."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return np.stack(
        [
            a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
            a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
            a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0],
        ],
        axis=-1,
    )


def hat(a: np.ndarray) -> np.ndarray:
    """Skew-symmetric matrix of a 3-vector, ``hat(a) @ b == cross(a, b)``; shape (3, 3)."""
    return np.array(
        [
            [0.0, -a[2], a[1]],
            [a[2], 0.0, -a[0]],
            [-a[1], a[0], 0.0],
        ]
    )


def rotor_positions(p: dict) -> np.ndarray:
    """Rotor positions in the quad body frame, shape (4, 3) [m].

    With lever ``s = d / sqrt(2)``: rotor 1 at (+s, +s, 0), 2 at (-s, +s, 0), 3 at (-s, -s, 0),
    4 at (+s, -s, 0).
    """
    s = p["d"] / np.sqrt(2.0)
    return np.array(
        [
            [s, s, 0.0],
            [-s, s, 0.0],
            [-s, -s, 0.0],
            [s, -s, 0.0],
        ]
    )


def rotor_wrench(f: np.ndarray, p: dict) -> tuple[np.ndarray, np.ndarray]:
    """Total thrust and body moment of each quad from its rotor thrusts.

    The moment is computed geometrically (no mixer matrix):
    ``M = sum_j r_j x (-f_j e3) + sum_j sign_j c_tau f_j e3``.

    Args:
        f: (n, 4) rotor thrusts [N].
        p: parameter dict (uses ``"d"`` and ``"c_tau"``).

    Returns:
        thrust: (n,) total thrust magnitude of each quad [N] (acting along -b3).
        moment: (n, 3) body-frame moment of each quad [N m].
    """
    f = np.asarray(f, dtype=float)
    r = rotor_positions(p)  # (4, 3)
    thrust = f.sum(axis=1)
    force_body = -f[:, :, None] * E3  # (n, 4, 3): rotor j of quad i pushes with -f_ij e3
    lever_moment = cross(r[None, :, :], force_body).sum(axis=1)  # sum_j r_j x (-f_ij e3)
    drag_moment = p["c_tau"] * (f @ ROTOR_TORQUE_SIGN)[:, None] * E3  # sum_j sign_j c_tau f_ij e3
    return thrust, lever_moment + drag_moment


def attachment_points(s: dict, p: dict) -> tuple[np.ndarray, np.ndarray]:
    """Inertial position and velocity of the payload attachment points.

    Returns:
        pos: (n, 3) ``p_i = x0 + R0 rho_i`` [m].
        vel: (n, 3) ``dp_i = v0 + R0 (W0 x rho_i)`` [m/s].
    """
    rho = np.asarray(p["rho"], dtype=float)
    R0 = s["R0"]
    pos = s["x0"] + rho @ R0.T
    vel = s["v0"] + cross(s["W0"], rho) @ R0.T
    return pos, vel


def _tension(l: np.ndarray, ldot: np.ndarray, p: dict) -> np.ndarray:
    """Cable tension [N] for lengths ``l`` (n,) and length rates ``ldot`` (n,)."""
    T = p["k"] * (l - p["l0"]) + p["c"] * ldot
    if p.get("unilateral", False):
        T = np.where(l > p["l0"], np.maximum(T, 0.0), 0.0)
    return T


def cable_geometry(s: dict, p: dict) -> dict:
    """Cable directions, lengths, length rates and tensions.

    Returns a dict with
        ``"q"`` (n, 3): unit vector from quad i to attachment point i (inertial);
        ``"l"`` (n,): cable length [m];
        ``"ldot"`` (n,): cable length rate [m/s];
        ``"T"`` (n,): tension [N], ``k (l - l0) + c ldot`` (bilateral) or, if ``p["unilateral"]``,
        ``max(0, k (l - l0) + c ldot)`` where ``l > l0`` and 0 elsewhere.
    """
    pos, vel = attachment_points(s, p)
    d = pos - s["xq"]
    l = np.linalg.norm(d, axis=1)
    q = d / l[:, None]
    ldot = np.einsum("ij,ij->i", q, vel - s["vq"])
    T = _tension(l, ldot, p)
    return {"q": q, "l": l, "ldot": ldot, "T": T}


def _disturbances(dist: dict | None, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    dist = {} if dist is None else dist
    F0 = np.asarray(dist.get("F0", np.zeros(3)), dtype=float)
    M0 = np.asarray(dist.get("M0", np.zeros(3)), dtype=float)
    Fq = np.asarray(dist.get("Fq", np.zeros((n, 3))), dtype=float)
    Mq = np.asarray(dist.get("Mq", np.zeros((n, 3))), dtype=float)
    return F0, M0, Fq, Mq


def derivatives(s: dict, p: dict, fcmd: np.ndarray, dist: dict | None = None) -> dict:
    """Time derivatives of the state (Newton-Euler equations of every body).

    Payload:
        ``m0 dv0/dt = m0 g e3 + F0 + sum_i (-T_i q_i)``
        ``J0 dW0/dt = -W0 x (J0 W0) + sum_i rho_i x (R0^T (-T_i q_i)) + M0``
    Quad i:
        ``m_i dvq_i/dt = m_i g e3 + Rq_i (-sum_j f_ij e3) + Fq_i + T_i q_i``
        ``J_i dWq_i/dt = -Wq_i x (J_i Wq_i) + M_rotor_i + Mq_i``
    Kinematics: ``dx/dt = v``, ``dR/dt = R hat(W)``; rotors: ``df/dt = (fcmd - f) / tau_m``.

    Args:
        s: state dict (see module docstring).
        p: parameter dict.
        fcmd: (n, 4) commanded rotor thrusts [N].
        dist: disturbance dict (missing keys / None mean zero).

    Returns:
        dict with the same keys and shapes as the state, holding the time derivatives.
    """
    n = s["xq"].shape[0]
    g = p["g"]
    m0 = p["m0"]
    J0 = np.asarray(p["J0"], dtype=float)
    m = np.asarray(p["m"], dtype=float)
    J = np.asarray(p["J"], dtype=float)
    rho = np.asarray(p["rho"], dtype=float)
    F0, M0, Fq, Mq = _disturbances(dist, n)

    cab = cable_geometry(s, p)
    cable_on_quad = cab["T"][:, None] * cab["q"]  # (n, 3) inertial, +T_i q_i
    cable_on_payload = -cable_on_quad  # (n, 3) inertial, -T_i q_i, applied at p_i

    # --- payload -----------------------------------------------------------------------------------
    R0, W0 = s["R0"], s["W0"]
    dv0 = g * E3 + (F0 + cable_on_payload.sum(axis=0)) / m0
    cable_on_payload_body = cable_on_payload @ R0  # row i = R0^T (-T_i q_i)
    moment0 = cross(rho, cable_on_payload_body).sum(axis=0) + M0
    dW0 = np.linalg.solve(J0, moment0 - cross(W0, J0 @ W0))
    dR0 = R0 @ hat(W0)

    # --- quadrotors --------------------------------------------------------------------------------
    # Vectorised over the quads (leading axis i); row i is the equation of quad i.
    Rq, Wq = s["Rq"], s["Wq"]
    thrust, moment_rotor = rotor_wrench(s["f"], p)
    u = -thrust[:, None] * Rq[:, :, 2]  # inertial thrust force Rq_i (-thrust_i e3) = -thrust_i b3_i
    dvq = g * E3 + (u + Fq + cable_on_quad) / m[:, None]
    JW = np.einsum("ijk,ik->ij", J, Wq)  # J_i Wq_i
    dWq = np.linalg.solve(J, (moment_rotor + Mq - cross(Wq, JW))[:, :, None])[:, :, 0]
    dRq = np.array([Rq[i] @ hat(Wq[i]) for i in range(n)])

    df = (np.asarray(fcmd, dtype=float) - s["f"]) / p["tau_m"]

    return {
        "x0": s["v0"].copy(),
        "v0": dv0,
        "R0": dR0,
        "W0": dW0,
        "xq": s["vq"].copy(),
        "vq": dvq,
        "Rq": dRq,
        "Wq": dWq,
        "f": df,
    }


def pack(s: dict) -> np.ndarray:
    """Flatten a state (or derivative) dict into a 1-D array of length ``18 + 22 n``.

    Order: x0, v0, R0, W0, xq, vq, Rq, Wq, f; every array flattened row-major (C order).
    """
    return np.concatenate([np.asarray(s[key], dtype=float).ravel() for key in STATE_KEYS])


def unpack(y: np.ndarray, n: int) -> dict:
    """Inverse of :func:`pack` for ``n`` quadrotors; returns a state dict of fresh arrays."""
    shapes = {
        "x0": (3,),
        "v0": (3,),
        "R0": (3, 3),
        "W0": (3,),
        "xq": (n, 3),
        "vq": (n, 3),
        "Rq": (n, 3, 3),
        "Wq": (n, 3),
        "f": (n, 4),
    }
    y = np.asarray(y, dtype=float)
    expected = 18 + 22 * n
    if y.shape != (expected,):
        raise ValueError(f"packed state must have shape ({expected},), got {y.shape}")
    out = {}
    k = 0
    for key in STATE_KEYS:
        size = math.prod(shapes[key])
        out[key] = y[k : k + size].reshape(shapes[key]).copy()
        k += size
    return out


def _orthonormalise(R: np.ndarray) -> np.ndarray:
    """Nearest rotation matrix (polar factor via SVD) for one (3, 3) or a stack (..., 3, 3)."""
    U, _, Vt = np.linalg.svd(R)
    return U @ Vt


def _clean(s: dict) -> dict:
    s = dict(s)
    s["R0"] = _orthonormalise(s["R0"])
    s["Rq"] = _orthonormalise(s["Rq"])
    return s


def integrate(
    s: dict,
    p: dict,
    fcmd: np.ndarray,
    dist: dict | None,
    t_end: float,
    rtol: float = 1e-12,
    atol: float = 1e-12,
    t_eval: np.ndarray | None = None,
):
    """Integrate the model from ``t = 0`` to ``t_end`` [s] with constant ``fcmd`` and ``dist``.

    Uses ``scipy.integrate.solve_ivp(method="DOP853")`` on the packed state; the attitude matrices are
    integrated as unconstrained 3x3 matrices (embedded in R^9).

    Returns:
        The final state dict if ``t_eval`` is None, otherwise ``(final_state, states)`` where ``states``
        is a list of state dicts at the times ``t_eval``.
    """
    n = s["xq"].shape[0]
    fcmd = np.asarray(fcmd, dtype=float)
    t_end = float(t_end)

    def rhs(_t, y):
        return pack(derivatives(unpack(y, n), p, fcmd, dist))

    # Always evaluate at t_end as well so the final state comes from the same integration run.
    times = None
    if t_eval is not None:
        t_eval = np.asarray(t_eval, dtype=float)
        times = t_eval if (t_eval.size and t_eval[-1] == t_end) else np.append(t_eval, t_end)

    sol = solve_ivp(rhs, (0.0, t_end), pack(s), method="DOP853", rtol=rtol, atol=atol, t_eval=times)
    if not sol.success:
        raise RuntimeError(f"integration failed: {sol.message}")

    # The integration itself is on the embedded 3x3 matrices; only the *returned* states are projected
    # back onto SO(3) (SVD polar factor) to remove the tiny drift of R^T R from the identity.
    final = _clean(unpack(sol.y[:, -1], n))
    if t_eval is None:
        return final
    states = [_clean(unpack(sol.y[:, k], n)) for k in range(t_eval.size)]
    return final, states


def centre_of_mass(s: dict, p: dict) -> np.ndarray:
    """Centre of mass of payload plus all quads, inertial, shape (3,) [m]."""
    m = np.asarray(p["m"], dtype=float)
    total = p["m0"] + m.sum()
    return (p["m0"] * s["x0"] + m @ s["xq"]) / total


def linear_momentum(s: dict, p: dict) -> np.ndarray:
    """Total linear momentum of payload plus all quads, inertial, shape (3,) [kg m/s]."""
    m = np.asarray(p["m"], dtype=float)
    return p["m0"] * s["v0"] + m @ s["vq"]


def angular_momentum_about_com(s: dict, p: dict) -> np.ndarray:
    """Total angular momentum about the system centre of mass, inertial, shape (3,) [kg m^2/s].

    Sum over all bodies of the orbital part ``m (x - x_com) x v`` plus the spin part ``R J W``.
    """
    xc = centre_of_mass(s, p)
    m = np.asarray(p["m"], dtype=float)
    J = np.asarray(p["J"], dtype=float)
    L = p["m0"] * cross(s["x0"] - xc, s["v0"])
    L = L + s["R0"] @ (np.asarray(p["J0"], dtype=float) @ s["W0"])
    for i in range(len(m)):
        L = L + m[i] * cross(s["xq"][i] - xc, s["vq"][i])
        L = L + s["Rq"][i] @ (J[i] @ s["Wq"][i])
    return L


def energy(s: dict, p: dict) -> float:
    """Total mechanical energy [J]: kinetic + gravitational + cable spring energy.

    * kinetic: ``0.5 m |v|^2 + 0.5 W . (J W)`` for the payload and every quad;
    * gravity (e3 down): ``V = -g * sum(mass * z)``;
    * springs: ``sum 0.5 k (l_i - l0)^2`` (with ``p["unilateral"]`` only where ``l_i > l0``).
    """
    m = np.asarray(p["m"], dtype=float)
    J = np.asarray(p["J"], dtype=float)
    J0 = np.asarray(p["J0"], dtype=float)
    kinetic = 0.5 * p["m0"] * s["v0"] @ s["v0"] + 0.5 * s["W0"] @ (J0 @ s["W0"])
    for i in range(len(m)):
        kinetic += 0.5 * m[i] * s["vq"][i] @ s["vq"][i] + 0.5 * s["Wq"][i] @ (J[i] @ s["Wq"][i])
    potential = -p["g"] * (p["m0"] * s["x0"][2] + m @ s["xq"][:, 2])
    stretch = cable_geometry(s, p)["l"] - p["l0"]
    if p.get("unilateral", False):
        stretch = np.maximum(stretch, 0.0)
    spring = 0.5 * p["k"] * np.sum(stretch**2)
    return float(kinetic + potential + spring)
