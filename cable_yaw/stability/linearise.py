"""Finite-difference Jacobians of the sampled-data loop's maps and their eigenvalues
(``docs/STABILITY.md`` §2).

A map F takes a loop state (:class:`~cable_yaw.sim.closed_loop.RunData` just before a
cooperative update) to the state some periods later, e.g. :func:`loop_map`: ``run_chunk`` over
``periods`` cooperative periods from a deep copy. Its Jacobian in the local coordinates of a
:class:`~cable_yaw.stability.state_vector.Layout`, at a base point x*, relative to the image F(x*),

    J[:, j] = (xi(F(x* + eps e_j)) - xi(F(x* - eps e_j))) / (2 eps),

(central differences, error O(eps^2) + O(u |x| / eps)); two step sizes are computed and compared.
Discrete eigenvalues lambda of J give s = ln(lambda) / dt (dt = the map's duration, s): growth
rate Re s (1/s), frequency |Im s| / 2 pi (Hz).
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from cable_yaw.sim.closed_loop import DIVERGED, RunData, RunModel, run_chunk
from cable_yaw.sim.integrator import run_held_inputs
from cable_yaw.stability.state_vector import Layout, copy_data

LoopMap = Callable[[RunData], RunData]

EPS = 1e-6  # finite-difference step in every local coordinate (m, rad, m/s, rad/s, N, ...)
EPS_CHECK = 1e-5  # the second step size the Jacobian is checked against


class MapDiverged(RuntimeError):
    """A perturbed or base run of the map hit a divergence limit (the linearisation is void)."""


def loop_map(M: RunModel, s0: int, periods: int) -> LoopMap:
    """F: the closed loop of ``M`` over ``periods`` cooperative periods from plant step ``s0``
    (a multiple of coop_every), applied to a deep copy. Raises :class:`MapDiverged`."""
    steps = periods * M.C.coop_every

    def F(D: RunData) -> RunData:
        Dc = copy_data(D)
        _, _, status, _ = run_chunk(s0, s0 + steps, 0, M, Dc)
        if status == DIVERGED:
            raise MapDiverged(f"the loop diverged within the map from step {s0} ({steps} steps)")
        return Dc

    return F


def plant_map(S, P, fcmd: np.ndarray, steps: int) -> LoopMap:
    """F: the plant alone over ``steps`` plant steps with the rotor commands ``fcmd`` (n, 4) N
    held and no disturbance (no controller)."""
    dist = np.zeros((1, fcmd.shape[0] + 1, 6))
    log_T = np.zeros((0, fcmd.shape[0]))

    def F(D: RunData) -> RunData:
        Dc = copy_data(D)
        log_y = np.zeros((0, D.y.shape[0]))
        run_held_inputs(Dc.y, S, P, fcmd[None], dist, steps, steps, 1, Dc.ws, log_y, log_T)
        return Dc

    return F


def fd_jacobian(F: LoopMap, base: RunData, layout: Layout, eps: float = EPS) -> np.ndarray:
    """Central-difference Jacobian (dim, dim) of F at ``base`` in the local coordinates of
    ``layout`` (outputs relative to F(base))."""
    image = F(base)
    b_in, b_out = layout.bases(base), layout.bases(image)
    J = np.empty((layout.dim, layout.dim))
    e = np.zeros(layout.dim)
    for j in range(layout.dim):
        e[j] = eps
        plus = layout.coordinates(F(layout.perturbed(base, e, b_in)), image, b_out)
        e[j] = -eps
        minus = layout.coordinates(F(layout.perturbed(base, e, b_in)), image, b_out)
        e[j] = 0.0
        J[:, j] = (plus - minus) / (2.0 * eps)
    return J


@dataclass
class Spectrum:
    """Eigen-decomposition of a map's Jacobian: ``eigenvalues`` lambda (m,) complex, sorted by
    |lambda| descending; ``vectors`` (dim, m) the right eigenvectors (unit 2-norm); ``dt`` (s)
    the map's duration; ``growth`` Re ln(lambda)/dt (1/s, -inf for lambda = 0); ``frequency``
    |Im ln(lambda)|/(2 pi dt) (Hz)."""

    eigenvalues: np.ndarray
    vectors: np.ndarray
    dt: float

    @property
    def spectral_radius(self) -> float:
        return float(np.abs(self.eigenvalues).max())

    @property
    def growth(self) -> np.ndarray:
        with np.errstate(divide="ignore"):
            return np.log(np.abs(self.eigenvalues)) / self.dt

    @property
    def frequency(self) -> np.ndarray:
        return np.abs(np.angle(self.eigenvalues)) / (2.0 * np.pi * self.dt)


@functools.cache
def _single_threaded_blas() -> None:
    """One BLAS thread: on a shared 2-core machine OpenBLAS's threads make a (200, 200) eig ten
    times slower (0.03 s of CPU, seconds of waiting). Best effort: the library numpy loaded."""
    try:
        with open("/proc/self/maps") as f:
            libs = {line.split()[-1] for line in f if "openblas" in line.lower()}
    except OSError:
        return
    for path in libs:
        with contextlib.suppress(OSError):
            lib = ctypes.CDLL(path)
            for name in (
                "scipy_openblas_set_num_threads64_",
                "openblas_set_num_threads64_",
                "openblas_set_num_threads",
            ):
                fn = getattr(lib, name, None)
                if fn is not None:
                    fn(1)
                    break


def spectrum(J: np.ndarray, dt: float, N: np.ndarray | None = None) -> Spectrum:
    """Eigenvalues and right eigenvectors of J, least stable first; dt the map's duration (s).

    ``N`` (dim, r), orthonormal: directions with J N = N (equilibria, e.g. the estimators'
    redundancy) left out. With Q an orthonormal complement of N, J = [N Q] [[I, A], [0, B]]
    [N Q]^T and B = Q^T J Q holds the other dim - r eigenvalues; an eigenvector w of B (mu != 1)
    is the eigenvector Q w + N A w / (mu - 1) of J."""
    _single_threaded_blas()
    if N is None or N.shape[1] == 0:
        lam, V = np.linalg.eig(J)
    else:
        U, _, _ = np.linalg.svd(N, full_matrices=True)
        Q = U[:, N.shape[1] :]
        lam, W = np.linalg.eig(Q.T @ J @ Q)
        A = N.T @ J @ Q
        with np.errstate(divide="ignore", invalid="ignore"):
            V = Q @ W + N @ ((A @ W) / np.where(np.abs(lam - 1.0) > 1e-12, lam - 1.0, np.inf))
        V /= np.linalg.norm(V, axis=0)
    order = np.lexsort((-lam.imag, -np.abs(lam)))  # |lambda| descending, the +Im partner first
    return Spectrum(lam[order], V[:, order], dt)


def fd_agreement(J1: np.ndarray, J2: np.ndarray) -> float:
    """max |J1 - J2| / max |J1|: how far two step sizes' Jacobians differ."""
    return float(np.abs(J1 - J2).max() / max(np.abs(J1).max(), 1e-300))
