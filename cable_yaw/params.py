"""Plain typed parameters for the compiled kernels, built and validated from the config schemas.

:class:`PlantParams` is a ``NamedTuple`` of floats and numpy arrays: numba takes it as an
argument (parameters are never module globals, which numba would freeze into its cache).
:func:`make_plant_params` is the only way to build one: it validates every field and either
returns a complete, consistent tuple or raises :class:`ParameterError` with one line naming the
field and what is allowed. Nothing half-built is returned.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from cable_yaw.airflow import AERO_OFF, AeroParams
from cable_yaw.config import IntegratorConfig, PlantConfig
from cable_yaw.geometry import hat_np
from cable_yaw.registry import INTEGRATORS, PLANT_MODELS
from cable_yaw.validate import ParameterError, choice, fail, positive

MODEL_ELASTIC_EXACT = PLANT_MODELS.id("elastic_exact")  # Model A, §4.2
MODEL_PAPER_RIGID_COUPLED = PLANT_MODELS.id("paper_rigid_coupled")  # Model B, §4.1
METHOD_RKMK4 = INTEGRATORS.id("rkmk4")
METHOD_RK4_PROJECTED = INTEGRATORS.id("rk4_projected")
# the validation helpers under their former private names (cable_yaw.validate is the API)
_fail, _positive, _choice = fail, positive, choice


class PlantParams(NamedTuple):
    """Everything the plant kernels need (SI units; n = number of quadrotors).

    The payload inertia is a row-major 9-tuple (read in registers by the tuple kernels of
    :mod:`cable_yaw.geometry`); per-quadrotor values are arrays indexed by quadrotor (a tuple
    indexed at run time would be copied on every access). Frames: ``J0``, ``rho`` payload body;
    ``J`` quadrotor body. The X mixer (23) is defined by ``lever`` (= d/sqrt(2)) and ``c_tau``.
    """

    n: int
    model: int  # MODEL_ELASTIC_EXACT | MODEL_PAPER_RIGID_COUPLED
    unilateral: bool
    m0: float
    J0: tuple  # 9 (row-major 3x3), kg m^2
    J0inv: tuple  # 9
    m: np.ndarray  # (n,), kg
    J: np.ndarray  # (n, 3, 3), kg m^2
    Jinv: np.ndarray  # (n, 3, 3)
    rho: np.ndarray  # (n, 3), m
    l0: float
    k: float
    c: float
    g: float
    lever: float
    c_tau: float
    tau_m: float
    f_max: float
    aero: AeroParams | None = AERO_OFF  # wind drag and downwash (cable_yaw.airflow; None: off)


class StepParams(NamedTuple):
    """Fixed-step integration settings (§3 K2)."""

    h: float
    method: int  # METHOD_RKMK4 | METHOD_RK4_PROJECTED
    # the method as a type: True for METHOD_RK4_PROJECTED, None for METHOD_RKMK4. integrator.step
    # branches on ``is None``, which numba decides when it compiles, so a run compiles only its step
    projected: bool | None = None


def _inertia(field: str, value: Any) -> np.ndarray:
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        _fail(field, value, "must be 3 principal moments or a 3x3 matrix (kg m^2)")
    if a.shape == (3,):
        a = np.diag(a)
    if a.shape != (3, 3) or not np.all(np.isfinite(a)):
        _fail(field, value, "must be 3 finite principal moments or a finite 3x3 matrix (kg m^2)")
    if not np.allclose(a, a.T, rtol=0, atol=1e-12 * np.abs(a).max()):
        _fail(field, value, "must be symmetric")
    eig = np.linalg.eigvalsh(a)
    if eig[0] <= 0:
        _fail(field, value, "must be positive definite (all principal moments > 0)")
    if eig[0] + eig[1] < eig[2] * (1 - 1e-9):
        _fail(field, value, "must satisfy the triangle inequality J_a + J_b >= J_c of a rigid body")
    return a


def load_distribution_matrix(rho: np.ndarray) -> np.ndarray:
    """P of (30): [I3 ... I3; hat(rho_1) ... hat(rho_n)], shape (6, 3n), payload body frame."""
    n = rho.shape[0]
    P = np.zeros((6, 3 * n))
    for i in range(n):
        P[:3, 3 * i : 3 * i + 3] = np.eye(3)
        P[3:, 3 * i : 3 * i + 3] = hat_np(rho[i])
    return P


# The paper's attachment points (§12, §16 reading), payload body frame, m: the top face z = -0.1
# (e3 down), along the rod's axis y at +-0.9 and +-0.3, x-pattern (+, -, -, +).
PAPER_ATTACHMENT_POINTS = (
    (0.10, -0.90, -0.10),
    (-0.10, -0.30, -0.10),
    (-0.10, 0.30, -0.10),
    (0.10, 0.90, -0.10),
)
ROD_HALF_LENGTH = 0.9  # m, the outermost attachment points along y
ROD_HALF_WIDTH = 0.1  # m, the largest |x| of an attachment point
ROD_TOP = -0.1  # m, z of the top face


def default_attachment_points(n: int) -> np.ndarray:
    """The default layout of n >= 3 attachment points rho_i (n, 3), payload body frame, m.

    Evenly spaced along the rod's axis, y_i = 0.9 (2 i / (n - 1) - 1), on its top face z = -0.1,
    zig-zagging across it, x_i = 0.1 c_i / max|c| with c_i = cos(pi (2 i + 1) / n); rounded to
    1e-12 m. Both sums, sum x_i and sum y_i, vanish (the c_i are the real parts of the n-th roots
    of -1), so the attachment points' centroid lies below the payload's centre of mass and the
    minimum-norm hover distribution (32) gives every cable the same tension m0 g / n. The x
    offsets keep the points off one line (P P^T of (32) invertible: a rotation about the rod's
    axis is controllable). n = 4 gives the paper's points (:data:`PAPER_ATTACHMENT_POINTS`) exactly.
    """
    i = np.arange(n)
    c = np.cos(np.pi * (2 * i + 1) / n)
    x = ROD_HALF_WIDTH * c / np.abs(c).max()
    y = ROD_HALF_LENGTH * (2.0 * i / (n - 1) - 1.0)
    rho = np.stack([x, y, np.full(n, ROD_TOP)], axis=1)
    return np.round(rho, 12) + 0.0  # + 0.0: no -0.0


def _n_quadrotors(value: Any) -> int | None:
    if value is None:
        return None
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | np.integer) or value < 3:
        _fail(
            "plant.n_quadrotors",
            value,
            "must be an integer >= 3 (or unset: from plant.attachment_points, else 4)",
        )
    return int(value)


def _attachment_points(
    value: Any, n_quadrotors: Any = None, field: str = "plant.attachment_points"
) -> np.ndarray:
    n = _n_quadrotors(n_quadrotors)
    if value is None:
        return default_attachment_points(4 if n is None else n)
    try:
        rho = np.array(value, dtype=float)
    except (TypeError, ValueError):
        _fail(field, value, "must be an (n, 3) list of points in the payload body frame (m), n >= 3")
    if rho.ndim != 2 or rho.shape[1] != 3 or rho.shape[0] < 3:
        _fail(field, value, "must be an (n, 3) list of points in the payload body frame (m), n >= 3")
    if not np.all(np.isfinite(rho)):
        _fail(field, value, "must be finite")
    if n is not None and rho.shape[0] != n:
        _fail(
            "plant.n_quadrotors",
            n,
            f"must equal the number of plant.attachment_points ({rho.shape[0]}), or be unset",
        )
    # PP^T of (32) is invertible iff the points are not collinear.
    sv = np.linalg.svd(load_distribution_matrix(rho), compute_uv=False)
    if sv[-1] < 1e-9 * sv[0]:
        _fail(field, value, "must not be collinear (the load distribution P P^T of (32) is singular)")
    return rho


def _flat(a: np.ndarray) -> tuple:
    return tuple(float(v) for v in np.asarray(a).ravel())


def make_plant_params(cfg: PlantConfig | None = None) -> PlantParams:
    """Validated :class:`PlantParams` from a :class:`PlantConfig` (defaults: the paper's Table 3)."""
    cfg = cfg or PlantConfig()
    rho = _attachment_points(cfg.attachment_points, cfg.n_quadrotors)
    n = rho.shape[0]
    J0 = _inertia("plant.payload_inertia", cfg.payload_inertia)
    Jq = _inertia("plant.quad_inertia", cfg.quad_inertia)
    if not isinstance(cfg.cable_unilateral, bool | np.bool_):
        _fail("plant.cable_unilateral", cfg.cable_unilateral, "must be true or false")
    mq = _positive("plant.quad_mass", cfg.quad_mass, "kg")
    tau_m = _positive("plant.rotor_time_constant", cfg.rotor_time_constant, "s")
    return PlantParams(
        n=n,
        model=_choice("plant.model", cfg.model, PLANT_MODELS),
        unilateral=bool(cfg.cable_unilateral),
        m0=_positive("plant.payload_mass", cfg.payload_mass, "kg"),
        J0=_flat(J0),
        J0inv=_flat(np.linalg.inv(J0)),
        m=np.full(n, mq),
        J=np.repeat(Jq[None], n, axis=0),
        Jinv=np.repeat(np.linalg.inv(Jq)[None], n, axis=0),
        rho=rho,
        l0=_positive("plant.cable_length", cfg.cable_length, "m"),
        k=_positive("plant.cable_stiffness", cfg.cable_stiffness, "N/m"),
        c=_positive("plant.cable_damping", cfg.cable_damping, "N s/m", allow_zero=True),
        g=_positive("plant.gravity", cfg.gravity, "m/s^2", allow_zero=True),
        lever=_positive("plant.arm_length", cfg.arm_length, "m") / math.sqrt(2.0),
        c_tau=_positive("plant.torque_coefficient", cfg.torque_coefficient, "m"),
        tau_m=tau_m,
        f_max=_positive("plant.rotor_thrust_max", cfg.rotor_thrust_max, "N"),
    )


def with_model(P: PlantParams, field: str, **values: Any) -> PlantParams:
    """``P`` with physical values replaced and everything derived from them recomputed: the
    builder of the controller's model (cable_yaw.model_mismatch). ``values``: any of m0 (kg),
    J0 (3, 3), m (n,), J (n, 3, 3) (kg m^2, body frames), rho (n, 3) (m, payload body), l0, k,
    c, c_tau, tau_m. Inertias must be symmetric positive definite (the triangle inequality of a
    rigid body is not required of a model), the attachment points not collinear; ``field``
    names the config group in the error."""
    allowed = {"m0", "J0", "m", "J", "rho", "l0", "k", "c", "c_tau", "tau_m"}
    bad = set(values) - allowed
    if bad:
        raise ParameterError(f"with_model: {sorted(bad)} are not model values; allowed: {sorted(allowed)}")
    out = dict(values)
    for name, key in (("J0", "payload_inertia"), ("J", "quad_inertia")):
        if name in values:
            a = np.asarray(values[name], dtype=float)
            if not np.all(np.linalg.eigvalsh(a) > 0):
                _fail(f"{field}.{key}", a.tolist(), "must stay positive definite")
            if name == "J0":
                out["J0"], out["J0inv"] = _flat(a), _flat(np.linalg.inv(a))
            else:
                out["J"], out["Jinv"] = a, np.linalg.inv(a)
    if "rho" in values:
        out["rho"] = _attachment_points(np.asarray(values["rho"]).tolist(), P.n, f"{field}.attachment_points")
    return P._replace(**out)


def make_step_params(cfg: IntegratorConfig | None = None) -> StepParams:
    """Validated :class:`StepParams` from an :class:`IntegratorConfig`."""
    cfg = cfg or IntegratorConfig()
    method = _choice("sim.integrator.method", cfg.method, INTEGRATORS)
    return StepParams(
        h=_positive("sim.integrator.step", cfg.step, "s"),
        method=method,
        projected=True if method == METHOD_RK4_PROJECTED else None,
    )


def with_changes(params: PlantParams, **changes: Any) -> PlantParams:
    """A copy of ``params`` with scalar fields replaced (for tests and studies: e.g. ``c=0``).

    Arrays derived from a changed field are not recomputed, so only scalar physical constants
    may be changed here; anything else goes through :func:`make_plant_params`.
    """
    allowed = {"model", "unilateral", "m0", "l0", "k", "c", "g", "c_tau", "lever", "tau_m", "f_max"}
    bad = set(changes) - allowed
    if bad:
        raise ParameterError(
            f"with_changes: {sorted(bad)} cannot be changed here; allowed: {sorted(allowed)}"
        )
    return params._replace(**changes)
