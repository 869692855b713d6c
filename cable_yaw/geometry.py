"""Geometry on SO(3) and S2: the one home of hat, vee, exponential maps and projections.

Two flavours of the same math live here, and nowhere else:

* Compiled kernels (``@njit``) on *tuples*: a 3-vector is ``(a0, a1, a2)`` and a 3x3 matrix is a
  9-tuple in row-major order. Tuples are values, so the hot path (plant right-hand side, RKMK4
  step, controllers) runs without a single heap allocation. Use ``load3``/``store3``,
  ``load33``/``store33`` to move them in and out of flat arrays.
* Plain numpy functions (suffix ``_np``) for set-up code, analysis and tests.

Conventions (``docs/MODEL.md`` §1): ``hat(a) @ b == a x b``; ``vee(hat(a)) == a``; a rotation
``R`` maps body to inertial coordinates; ``exp`` is Rodrigues' formula (K1).
"""

from __future__ import annotations

import math

import numpy as np

from cable_yaw._jit import jit

# Below this angle the Rodrigues coefficients are evaluated by their Taylor series (K1), to the
# t^6 term: the truncation error is below t^8/9! < 3e-22. Per-step rotations (|Omega| h) are almost
# always this small, and the series is several times cheaper than sin and cos.
SMALL_ANGLE = 1e-2

E3 = (0.0, 0.0, 1.0)  # e3, pointing down (gravity is +g e3)

# --------------------------------------------------------------------------------------------
# 3-vectors as tuples
# --------------------------------------------------------------------------------------------


@jit
def load3(a, i):
    """Read the 3-vector ``a[i:i+3]`` of a flat array as a tuple."""
    return (a[i], a[i + 1], a[i + 2])


@jit
def store3(a, i, v):
    """Write the 3-tuple ``v`` into ``a[i:i+3]``."""
    a[i] = v[0]
    a[i + 1] = v[1]
    a[i + 2] = v[2]


@jit
def row3(a, i):
    """Row i of an (m, 3) array as a tuple."""
    return (a[i, 0], a[i, 1], a[i, 2])


@jit
def store_row3(a, i, v):
    """a[i, 0:3] = v for an (m, 3) array (indexing the 2-D array directly: no row view)."""
    a[i, 0] = v[0]
    a[i, 1] = v[1]
    a[i, 2] = v[2]


@jit
def add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@jit
def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@jit
def scale(s, a):
    return (s * a[0], s * a[1], s * a[2])


@jit
def axpy(s, a, b):
    """``s * a + b``."""
    return (s * a[0] + b[0], s * a[1] + b[1], s * a[2] + b[2])


@jit
def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@jit
def cross(a, b):
    """``a x b`` (= hat(a) b)."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@jit
def norm(a):
    return math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


@jit
def perp(q, a):
    """Projection of ``a`` on the plane normal to the unit vector ``q``: (I - q q^T) a = -hat(q)^2 a."""
    return axpy(-dot(q, a), q, a)


@jit
def normalize(a):
    """a / |a| (the caller guarantees a != 0)."""
    return scale(1.0 / norm(a), a)


@jit
def log_so3(m):
    """vee(log R) of a rotation 9-tuple: the rotation vector theta with exp(hat(theta)) = R, for
    |theta| < pi. theta = phi / (2 sin phi) vee(R - R^T), cos phi = (tr R - 1)/2 (series near 0)."""
    c = min(1.0, max(-1.0, 0.5 * (m[0] + m[4] + m[8] - 1.0)))
    phi = math.acos(c)
    w = (m[7] - m[5], m[2] - m[6], m[3] - m[1])
    if phi < SMALL_ANGLE:
        k = 0.5 + phi * phi / 12.0
    else:
        k = 0.5 * phi / math.sin(phi)
    return scale(k, w)


# --------------------------------------------------------------------------------------------
# 3x3 matrices as row-major 9-tuples
# --------------------------------------------------------------------------------------------


@jit
def load33(a, i):
    """Read the row-major 3x3 matrix ``a[i:i+9]`` of a flat array as a 9-tuple."""
    return (a[i], a[i + 1], a[i + 2], a[i + 3], a[i + 4], a[i + 5], a[i + 6], a[i + 7], a[i + 8])


@jit
def store33(a, i, m):
    for j in range(9):
        a[i + j] = m[j]


@jit
def row9(a, i):
    """Row i of an (m, 9) array (row-major matrices) as a 9-tuple."""
    return (a[i, 0], a[i, 1], a[i, 2], a[i, 3], a[i, 4], a[i, 5], a[i, 6], a[i, 7], a[i, 8])


@jit
def store_row9(a, i, m):
    for j in range(9):
        a[i, j] = m[j]


@jit
def mat_at(a, i):
    """Matrix i of an (m, 3, 3) array as a 9-tuple (no view of a[i] is made: views cost
    reference-count updates in compiled loops)."""
    return (a[i, 0, 0], a[i, 0, 1], a[i, 0, 2], a[i, 1, 0], a[i, 1, 1], a[i, 1, 2],
            a[i, 2, 0], a[i, 2, 1], a[i, 2, 2])  # fmt: skip


@jit
def mat_from_array(a):
    """A (3, 3) numpy array as a 9-tuple."""
    return (a[0, 0], a[0, 1], a[0, 2], a[1, 0], a[1, 1], a[1, 2], a[2, 0], a[2, 1], a[2, 2])


@jit
def matvec(m, v):
    """``M v``."""
    return (
        m[0] * v[0] + m[1] * v[1] + m[2] * v[2],
        m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
        m[6] * v[0] + m[7] * v[1] + m[8] * v[2],
    )


@jit
def matTvec(m, v):
    """``M^T v``."""
    return (
        m[0] * v[0] + m[3] * v[1] + m[6] * v[2],
        m[1] * v[0] + m[4] * v[1] + m[7] * v[2],
        m[2] * v[0] + m[5] * v[1] + m[8] * v[2],
    )


@jit
def col(m, j):
    """Column ``j`` of ``M`` (for an attitude: body axis b_{j+1} in inertial coordinates)."""
    return (m[j], m[3 + j], m[6 + j])


@jit
def matmul(a, b):
    """``A B``."""
    return (
        a[0] * b[0] + a[1] * b[3] + a[2] * b[6],
        a[0] * b[1] + a[1] * b[4] + a[2] * b[7],
        a[0] * b[2] + a[1] * b[5] + a[2] * b[8],
        a[3] * b[0] + a[4] * b[3] + a[5] * b[6],
        a[3] * b[1] + a[4] * b[4] + a[5] * b[7],
        a[3] * b[2] + a[4] * b[5] + a[5] * b[8],
        a[6] * b[0] + a[7] * b[3] + a[8] * b[6],
        a[6] * b[1] + a[7] * b[4] + a[8] * b[7],
        a[6] * b[2] + a[7] * b[5] + a[8] * b[8],
    )


@jit
def matTmul(a, b):
    """``A^T B``."""
    return (
        a[0] * b[0] + a[3] * b[3] + a[6] * b[6],
        a[0] * b[1] + a[3] * b[4] + a[6] * b[7],
        a[0] * b[2] + a[3] * b[5] + a[6] * b[8],
        a[1] * b[0] + a[4] * b[3] + a[7] * b[6],
        a[1] * b[1] + a[4] * b[4] + a[7] * b[7],
        a[1] * b[2] + a[4] * b[5] + a[7] * b[8],
        a[2] * b[0] + a[5] * b[3] + a[8] * b[6],
        a[2] * b[1] + a[5] * b[4] + a[8] * b[7],
        a[2] * b[2] + a[5] * b[5] + a[8] * b[8],
    )


@jit
def outer(a, b):
    """``a b^T`` as a 9-tuple."""
    return (
        a[0] * b[0], a[0] * b[1], a[0] * b[2],
        a[1] * b[0], a[1] * b[1], a[1] * b[2],
        a[2] * b[0], a[2] * b[1], a[2] * b[2],
    )  # fmt: skip


@jit
def madd(a, b):
    """``A + B`` for 9-tuples."""
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3], a[4] + b[4],
            a[5] + b[5], a[6] + b[6], a[7] + b[7], a[8] + b[8])  # fmt: skip


@jit
def mscale(s, a):
    """``s A`` for a 9-tuple."""
    return (s * a[0], s * a[1], s * a[2], s * a[3], s * a[4], s * a[5], s * a[6], s * a[7], s * a[8])


@jit
def transpose(m):
    return (m[0], m[3], m[6], m[1], m[4], m[7], m[2], m[5], m[8])


@jit
def inv33(m):
    """Inverse of a 3x3 9-tuple by the adjugate (the caller guarantees it is well conditioned)."""
    c00 = m[4] * m[8] - m[5] * m[7]
    c01 = m[5] * m[6] - m[3] * m[8]
    c02 = m[3] * m[7] - m[4] * m[6]
    inv_det = 1.0 / (m[0] * c00 + m[1] * c01 + m[2] * c02)
    return (
        c00 * inv_det,
        (m[2] * m[7] - m[1] * m[8]) * inv_det,
        (m[1] * m[5] - m[2] * m[4]) * inv_det,
        c01 * inv_det,
        (m[0] * m[8] - m[2] * m[6]) * inv_det,
        (m[2] * m[3] - m[0] * m[5]) * inv_det,
        c02 * inv_det,
        (m[1] * m[6] - m[0] * m[7]) * inv_det,
        (m[0] * m[4] - m[1] * m[3]) * inv_det,
    )


@jit
def orthonormalize(m):
    """Nearest rotation to a near-orthogonal 9-tuple (polar factor), by the Newton iteration
    R <- (R + R^{-T}) / 2, which converges quadratically from RK4 drift-sized errors."""
    for _ in range(4):
        m = mscale(0.5, madd(m, transpose(inv33(m))))
    return m


@jit
def hat(a):
    """hat(a) as a 9-tuple: hat(a) b = a x b."""
    return (0.0, -a[2], a[1], a[2], 0.0, -a[0], -a[1], a[0], 0.0)


@jit
def vee(m):
    """vee of the skew part of ``M``: vee(hat(a)) = a (reads the lower-triangular entries)."""
    return (m[7], m[2], m[3])


@jit
def vee_skew(m):
    """vee((M - M^T)/2): the vee of the skew-symmetric part of ``M``."""
    return (0.5 * (m[7] - m[5]), 0.5 * (m[2] - m[6]), 0.5 * (m[3] - m[1]))


@jit
def rodrigues_coefficients(theta):
    """(a, b) of Rodrigues' formula (K1) exp(hat(theta)) = I + a hat(theta) + b hat(theta)^2:
    a = sin|theta|/|theta|, b = (1 - cos|theta|)/|theta|^2, by their series below SMALL_ANGLE."""
    t2 = dot(theta, theta)
    if t2 < SMALL_ANGLE * SMALL_ANGLE:
        return (1.0 - t2 / 6.0 * (1.0 - t2 / 20.0 * (1.0 - t2 / 42.0)),
                0.5 - t2 / 24.0 * (1.0 - t2 / 30.0 * (1.0 - t2 / 56.0)))  # fmt: skip
    t = math.sqrt(t2)
    return math.sin(t) / t, (1.0 - math.cos(t)) / t2


@jit
def exp_so3(theta):
    """Rodrigues' formula (K1): exp(hat(theta)) as a 9-tuple."""
    a, b = rodrigues_coefficients(theta)
    x, y, z = theta
    xx, yy, zz, xy, xz, yz = x * x, y * y, z * z, x * y, x * z, y * z
    return (
        1.0 - b * (yy + zz),
        -a * z + b * xy,
        a * y + b * xz,
        a * z + b * xy,
        1.0 - b * (xx + zz),
        -a * x + b * yz,
        -a * y + b * xz,
        a * x + b * yz,
        1.0 - b * (xx + yy),
    )


@jit
def rotate_left(theta, v):
    """exp(hat(theta)) v without forming the matrix: v + a theta x v + b theta x (theta x v)."""
    a, b = rodrigues_coefficients(theta)
    tv = cross(theta, v)
    ttv = cross(theta, tv)
    return (v[0] + a * tv[0] + b * ttv[0], v[1] + a * tv[1] + b * ttv[1], v[2] + a * tv[2] + b * ttv[2])


@jit
def rotate_right(R, theta):
    """R exp(hat(theta)) (9-tuples) without forming the exponential: row r of R hat(theta) is
    R_r x theta, so each row becomes R_r + a (R_r x theta) + b ((R_r x theta) x theta)."""
    a, b = rodrigues_coefficients(theta)
    r0 = (R[0], R[1], R[2])
    r1 = (R[3], R[4], R[5])
    r2 = (R[6], R[7], R[8])
    c0, c1, c2 = cross(r0, theta), cross(r1, theta), cross(r2, theta)
    d0, d1, d2 = cross(c0, theta), cross(c1, theta), cross(c2, theta)
    return (
        r0[0] + a * c0[0] + b * d0[0], r0[1] + a * c0[1] + b * d0[1], r0[2] + a * c0[2] + b * d0[2],
        r1[0] + a * c1[0] + b * d1[0], r1[1] + a * c1[1] + b * d1[1], r1[2] + a * c1[2] + b * d1[2],
        r2[0] + a * c2[0] + b * d2[0], r2[1] + a * c2[1] + b * d2[1], r2[2] + a * c2[2] + b * d2[2],
    )  # fmt: skip


@jit
def dexpinv_right(theta, w):
    """Corrected Lie-algebra rate for a right action R = R_k exp(hat(theta)), R' = R hat(w) (K2).

    theta' = w + theta x w / 2 + theta x (theta x w) / 12, the dexp^{-1} series truncated after the
    Bernoulli term B2 (enough for a 4th-order Munthe-Kaas method).
    """
    tw = cross(theta, w)
    ttw = cross(theta, tw)
    return (
        w[0] + 0.5 * tw[0] + ttw[0] / 12.0,
        w[1] + 0.5 * tw[1] + ttw[1] / 12.0,
        w[2] + 0.5 * tw[2] + ttw[2] / 12.0,
    )


@jit
def dexpinv_left(phi, w):
    """As :func:`dexpinv_right` for a left action q = exp(hat(phi)) q_k, q' = w x q (K2):
    phi' = w - phi x w / 2 + phi x (phi x w) / 12."""
    pw = cross(phi, w)
    ppw = cross(phi, pw)
    return (
        w[0] - 0.5 * pw[0] + ppw[0] / 12.0,
        w[1] - 0.5 * pw[1] + ppw[1] / 12.0,
        w[2] - 0.5 * pw[2] + ppw[2] / 12.0,
    )


# --------------------------------------------------------------------------------------------
# numpy flavour (set-up, analysis, tests)
# --------------------------------------------------------------------------------------------


def hat_np(a: np.ndarray) -> np.ndarray:
    """hat map of a (..., 3) array: (..., 3, 3) with hat(a) @ b = a x b."""
    a = np.asarray(a, dtype=float)
    out = np.zeros(a.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2] = -a[..., 2], a[..., 1]
    out[..., 1, 0], out[..., 1, 2] = a[..., 2], -a[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -a[..., 1], a[..., 0]
    return out


def vee_np(m: np.ndarray) -> np.ndarray:
    """vee of the skew part of a (..., 3, 3) array: (..., 3)."""
    m = np.asarray(m, dtype=float)
    return 0.5 * np.stack(
        [m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0], m[..., 1, 0] - m[..., 0, 1]], axis=-1
    )


def exp_so3_np(theta: np.ndarray) -> np.ndarray:
    """Rodrigues' formula (K1) for one rotation vector (3,) -> (3, 3)."""
    return np.array(exp_so3((float(theta[0]), float(theta[1]), float(theta[2])))).reshape(3, 3)


def rot_z(psi: float) -> np.ndarray:
    """Rotation by ``psi`` about e3 (e3 down: positive psi turns e1 towards e2), (3, 3)."""
    c, s = math.cos(psi), math.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def log_so3_np(R: np.ndarray) -> np.ndarray:
    """vee(log R) (3,) of a rotation (3, 3), |angle| < pi (:func:`log_so3`)."""
    return np.array(log_so3(tuple(float(v) for v in np.asarray(R).ravel())))


def tangent_basis_np(q: np.ndarray) -> np.ndarray:
    """An orthonormal basis (3, 2) [a, q x a] of the tangent plane of S2 at the unit vector q:
    a = e1 projected normal to q (e2 when q is within 25 deg of e1), so that at q = e3 the basis
    is (e1, e2). A smooth function of q away from the switch."""
    q = np.asarray(q, dtype=float)
    e = np.array([1.0, 0.0, 0.0]) if abs(q[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    a = e - (e @ q) * q
    a /= np.linalg.norm(a)
    return np.stack([a, np.cross(q, a)], axis=1)


def log_s2_np(q_from: np.ndarray, q_to: np.ndarray) -> np.ndarray:
    """The rotation vector phi (3,), normal to both, of the shortest rotation taking the unit
    vector ``q_from`` to ``q_to``: exp(hat(phi)) q_from = q_to (angle < pi)."""
    a, b = (float(v) for v in q_from), (float(v) for v in q_to)
    (a0, a1, a2), (b0, b1, b2) = a, b
    c = (a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0)
    s = math.sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2])
    k = math.atan2(s, a0 * b0 + a1 * b1 + a2 * b2) / s if s > 0.0 else 0.0
    return np.array(c) * k
