"""The whole loop state in local coordinates (``docs/STABILITY.md`` §1).

The state the closed loop carries from one cooperative update to the next is the plant state
``y`` (:mod:`cable_yaw.plant.state`) and every controller memory that the next update reads before
it writes it. A point of the loop is a :class:`~cable_yaw.sim.closed_loop.RunData` taken just
before a cooperative update; its local coordinates xi relative to a base point are

* vectors (positions, velocities, rates, lengths, rotor thrusts, estimates, integrals, filter
  memories): the difference, SI units;
* rotations (R0, R_i, the held R_d,i): R = R_base exp(hat(xi)), xi (3,) body rad;
* unit vectors (cable directions q_i, the held q_d,i and b_3d,i): q = exp(hat(B xi)) q_base with
  B = :func:`~cable_yaw.geometry.tangent_basis_np` (q_base) (3, 2), xi (2,) rad;
* cable rates omega_i (normal to q_i): omega = (I - q q^T)(omega_base + B xi), xi (2,) rad/s.

The memories, read from the kernels (:mod:`cable_yaw.control.cooperative`,
:mod:`cable_yaw.control.attitude`): the estimates est_x0, est_R0, est_xi (always); the attitude
integrals integ (DYGC, GC; tilt_prioritized has none) and their last integrand integ_rate[:, :3]
(``attitude_integral=trapezoid``); accel_fd (``accel_source=measured_fd``); the cable
differentiator qd, qd_dot, wd, wd_dot (``cable_ff=fd``); the attitude differentiator b3d, b3d_dot,
b3d_ddot, Rd, Wd, Wd_dot (``att_ff=fd``); the held heading b1d (``heading.mode=fixed`` without a
yaw: it is read back); the plant derivative of the last step ws.k[0] (``accel_source=oracle``).
Everything else in CtrlState is written before it is read (u, b1c, rotor_cmd, M_cmd, the logged
references) or is a flag (initialised, yaw switched, |e_x0|); a test holds the list complete.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cable_yaw.control.params import (
    ACCEL_MEASURED_FD,
    ACCEL_ORACLE,
    ATT_FF_FD,
    ATT_INTEGRAL_TRAPEZOID,
    CABLE_FF_FD,
    CONTROLLER_DYGC,
    CONTROLLER_GC,
)
from cable_yaw.control.state import CtrlState
from cable_yaw.geometry import exp_so3_np, hat_np, log_s2_np, log_so3_np, tangent_basis_np
from cable_yaw.plant.state import (
    CABLE_L,
    CABLE_Q,
    CABLE_W,
    QUAD_R,
    QUAD_W,
    SLOT_R0,
    SLOT_V0,
    SLOT_W0,
    SLOT_X0,
    cable_base,
    quad_base,
    rotor_base,
)
from cable_yaw.scenario.heading import HEADING_FIXED
from cable_yaw.sim.closed_loop import RunData
from cable_yaw.sim.integrator import Workspace

VEC, SO3, S2, TAN = "vec", "so3", "s2", "tan"
_DIM = {SO3: 3, S2: 2, TAN: 2}
_XYZ = ("x", "y", "z")


@dataclass(frozen=True)
class Block:
    """One piece of the loop state: ``kind`` (VEC | SO3 | S2 | TAN), the array it lives in
    (``where``: "y", a CtrlState field, or "ws.k0"), its flat ``offset`` there and ``size`` (VEC
    only), the names of its local components and the participation group of each; a TAN block's
    unit vector sits at ``q_offset`` of the same array."""

    kind: str
    where: str
    offset: int
    names: tuple[str, ...]
    groups: tuple[str, ...]
    size: int = 0
    q_offset: int = -1

    @property
    def dim(self) -> int:
        return self.size if self.kind == VEC else _DIM[self.kind]


def copy_data(D: RunData) -> RunData:
    """A deep copy of the loop state (the log buffers are shared: the maps log nothing)."""
    return RunData(
        D.y.copy(),
        CtrlState(*(a.copy() for a in D.CS)),
        Workspace(*(a.copy() for a in D.ws)),
        D.dist.copy(),
        D.LB,
        D.fcmd.copy(),
        D.E,  # the delay and sensing buffers: unused (the linearisation refuses those effects)
    )


def _array(D: RunData, where: str) -> np.ndarray:
    """The flat (view) array a block lives in."""
    if where == "y":
        return D.y
    if where == "ws.k0":
        return D.ws.k[0]
    return getattr(D.CS, where).reshape(-1)


class Layout:
    """The local coordinates of a loop state: an ordered list of :class:`Block` (an S2 block
    before the TAN block of its rates)."""

    def __init__(self, blocks: list[Block]):
        self.blocks = blocks
        self.dim = sum(b.dim for b in blocks)
        self.names = [n for b in blocks for n in b.names]
        self.groups = [g for b in blocks for g in b.groups]

    def bases(self, base: RunData) -> list[np.ndarray | None]:
        """The tangent basis (3, 2) at ``base`` of each S2 and TAN block (None for the others)."""
        out: list[np.ndarray | None] = []
        for b in self.blocks:
            if b.kind in (S2, TAN):
                o = b.offset if b.kind == S2 else b.q_offset
                out.append(tangent_basis_np(_array(base, b.where)[o : o + 3]))
            else:
                out.append(None)
        return out

    def perturbed(self, base: RunData, xi: np.ndarray, bases: list | None = None) -> RunData:
        """A copy of ``base`` moved by the local coordinates ``xi`` (dim,); ``bases`` =
        :meth:`bases` of ``base`` (computed when not given). Blocks whose coordinates are zero
        are copied unchanged (a TAN block is re-projected when its unit vector moved)."""
        bases = self.bases(base) if bases is None else bases
        D = copy_data(base)
        k = 0
        moved: set[tuple[str, int]] = set()
        for b, B in zip(self.blocks, bases, strict=True):
            x = xi[k : k + b.dim]
            k += b.dim
            if not x.any() and not (b.kind == TAN and (b.where, b.q_offset) in moved):
                continue
            a, a0 = _array(D, b.where), _array(base, b.where)
            o = b.offset
            if b.kind == VEC:
                a[o : o + b.size] = a0[o : o + b.size] + x
            elif b.kind == SO3:
                a[o : o + 9] = (a0[o : o + 9].reshape(3, 3) @ exp_so3_np(x)).ravel()
            elif b.kind == S2:
                a[o : o + 3] = exp_so3_np(B @ x) @ a0[o : o + 3]
                moved.add((b.where, o))
            else:  # TAN: the rate stays normal to the (moved) unit vector
                q = a[b.q_offset : b.q_offset + 3]
                w = a0[o : o + 3] + B @ x
                a[o : o + 3] = w - (q @ w) * q
        return D

    def coordinates(self, D: RunData, base: RunData, bases: list | None = None) -> np.ndarray:
        """The local coordinates (dim,) of ``D`` relative to ``base`` (the inverse of
        :meth:`perturbed` to first order); ``bases`` = :meth:`bases` of ``base``."""
        bases = self.bases(base) if bases is None else bases
        xi = np.empty(self.dim)
        k = 0
        for b, B in zip(self.blocks, bases, strict=True):
            a, a0 = _array(D, b.where), _array(base, b.where)
            o = b.offset
            if b.kind == VEC:
                xi[k : k + b.size] = a[o : o + b.size] - a0[o : o + b.size]
            elif b.kind == SO3:
                xi[k : k + 3] = log_so3_np(a0[o : o + 9].reshape(3, 3).T @ a[o : o + 9].reshape(3, 3))
            elif b.kind == S2:
                xi[k : k + 2] = B.T @ log_s2_np(a0[o : o + 3], a[o : o + 3])
            else:
                xi[k : k + 2] = B.T @ (a[o : o + 3] - a0[o : o + 3])
            k += b.dim
        return xi

    def index(self, name: str) -> int:
        """Position of the component ``name`` (ValueError if absent)."""
        return self.names.index(name)


def _vec(where: str, offset: int, names, group) -> Block:
    names = tuple(names)
    groups = (group,) * len(names) if isinstance(group, str) else tuple(group)
    return Block(VEC, where, offset, names, groups, size=len(names))


def plant_blocks(n: int) -> list[Block]:
    """The plant state (12 + 16 n local coordinates): payload x0, v0, R0, Omega0; per cable q_i
    on S2, omega_i (TAN), l_i, ldot_i; per quadrotor R_i, Omega_i; the 4n rotor thrusts."""
    rot = tuple(f"payload rotation about body {c}" for c in _XYZ)
    blocks = [
        _vec(
            "y",
            SLOT_X0,
            (f"payload position {c}" for c in _XYZ),
            tuple(f"payload translation {c}" for c in _XYZ),
        ),
        _vec(
            "y",
            SLOT_V0,
            (f"payload velocity {c}" for c in _XYZ),
            tuple(f"payload translation {c}" for c in _XYZ),
        ),
        Block(SO3, "y", SLOT_R0, tuple(f"payload angle about body {c}" for c in _XYZ), rot),
        _vec("y", SLOT_W0, (f"payload rate about body {c}" for c in _XYZ), rot),
    ]
    for i in range(n):
        c, g = cable_base(i), f"cable {i + 1} swing"
        blocks.append(
            Block(S2, "y", c + CABLE_Q, (f"cable {i + 1} swing a", f"cable {i + 1} swing b"), (g, g))
        )
        blocks.append(
            Block(
                TAN,
                "y",
                c + CABLE_W,
                (f"cable {i + 1} rate a", f"cable {i + 1} rate b"),
                (g, g),
                q_offset=c + CABLE_Q,
            )
        )
        blocks.append(
            _vec(
                "y",
                c + CABLE_L,
                (f"cable {i + 1} length", f"cable {i + 1} length rate"),
                f"cable {i + 1} stretch",
            )
        )
    for i in range(n):
        b, Q = quad_base(n, i), f"Q{i + 1}"
        groups = (f"{Q} tilt", f"{Q} tilt", f"{Q} yaw")
        blocks.append(Block(SO3, "y", b + QUAD_R, tuple(f"{Q} angle about body {c}" for c in _XYZ), groups))
        blocks.append(_vec("y", b + QUAD_W, (f"{Q} rate about body {c}" for c in _XYZ), groups))
    for i in range(n):
        blocks.append(
            _vec("y", rotor_base(n, i), (f"Q{i + 1} rotor {j + 1}" for j in range(4)), f"Q{i + 1} rotors")
        )
    return blocks


def controller_blocks(n: int, C, HP) -> list[Block]:
    """The controller memories of the module docstring for the ControlParams ``C`` and the
    HeadingParams ``HP`` (n quadrotors)."""
    blocks = [
        _vec("est_x0", 0, (f"estimate x0 {c}" for c in _XYZ), "estimator x0"),
        _vec("est_R0", 0, (f"estimate R0 {c}" for c in _XYZ), "estimator R0"),
    ]
    for i in range(n):
        Q = f"Q{i + 1}"
        blocks.append(_vec("est_xi", 3 * i, (f"estimate {Q} {c}" for c in _XYZ), f"estimator {Q}"))
        if C.controller in (CONTROLLER_DYGC, CONTROLLER_GC):
            blocks.append(_vec("integ", 3 * i, (f"integral {Q} {k}" for k in range(3)), f"integrator {Q}"))
            if C.attitude_integral == ATT_INTEGRAL_TRAPEZOID:
                blocks.append(
                    _vec("integ_rate", 4 * i, (f"integrand {Q} {k}" for k in range(3)), f"integrator {Q}")
                )
        if C.cable_ff == CABLE_FF_FD:
            g = f"cable filter {Q}"
            blocks.append(Block(S2, "qd", 3 * i, (f"held qd {Q} a", f"held qd {Q} b"), (g, g)))
            for f in ("qd_dot", "wd", "wd_dot"):
                blocks.append(_vec(f, 3 * i, (f"{f} {Q} {c}" for c in _XYZ), g))
        if C.att_ff == ATT_FF_FD:
            g = f"attitude filter {Q}"
            blocks.append(Block(S2, "b3d", 3 * i, (f"held b3d {Q} a", f"held b3d {Q} b"), (g, g)))
            for f in ("b3d_dot", "b3d_ddot"):
                blocks.append(_vec(f, 3 * i, (f"{f} {Q} {c}" for c in _XYZ), g))
            blocks.append(Block(SO3, "Rd", 9 * i, tuple(f"held Rd {Q} {c}" for c in _XYZ), (g,) * 3))
            for f in ("Wd", "Wd_dot"):
                blocks.append(_vec(f, 3 * i, (f"{f} {Q} {c}" for c in _XYZ), g))
        if HP.mode == HEADING_FIXED and np.isnan(HP.fixed_yaw):
            blocks.append(
                Block(S2, "b1d", 3 * i, (f"held b1d {Q} a", f"held b1d {Q} b"), (f"heading {Q}",) * 2)
            )
    if C.accel_source == ACCEL_MEASURED_FD:
        names = [f"{w} {c}" for w in ("last v0", "last W0", "xdd0 filter", "W0dot filter") for c in _XYZ]
        blocks.append(_vec("accel_fd", 0, names, "acceleration differentiator"))
    if C.accel_source == ACCEL_ORACLE:
        blocks.append(_vec("ws.k0", SLOT_V0, (f"last xdd0 {c}" for c in _XYZ), "oracle acceleration"))
        blocks.append(_vec("ws.k0", SLOT_W0, (f"last W0dot {c}" for c in _XYZ), "oracle acceleration"))
    return blocks


def loop_layout(n: int, C, HP) -> Layout:
    """Plant and controller coordinates of the closed loop."""
    return Layout(plant_blocks(n) + controller_blocks(n, C, HP))


def plant_layout(n: int) -> Layout:
    """The plant's coordinates alone (open loop, inputs held)."""
    return Layout(plant_blocks(n))


def memory_fields(layout: Layout) -> set[str]:
    """The CtrlState fields (and "ws.k0") the layout carries."""
    return {b.where for b in layout.blocks if b.where != "y"}


def estimator_redundancy(layout: Layout, base: RunData, rho: np.ndarray, projected: bool) -> np.ndarray:
    """Orthonormal directions N (dim, r) of the estimates that the loop cannot see.

    The estimates enter the controller only through (25)-(28) and (37)-(38): Delta_x0 + sum_i
    d_par,i, Delta_R0 + sum_i rho_i x R0^T d_par,i (body) and each (I - q_i q_i^T) Delta_xi, with
    d_par,i = q_i q_i^T Delta_xi (``projected``) or Delta_xi; their rates (43)-(45) read only the
    tracking errors. So the null space of that linear map (6 + 3n -> 6 + 3n) is a set of
    equilibria: eigenvalue 1 of every period map, exactly, for any gains (n of them at hover).
    """
    n = rho.shape[0]
    R0 = base.y[6:15].reshape(3, 3)
    G = np.zeros((6 + 3 * n, 6 + 3 * n))
    G[0:3, 0:3] = np.eye(3)
    G[3:6, 3:6] = np.eye(3)
    for i in range(n):
        q = base.y[cable_base(i) + CABLE_Q : cable_base(i) + CABLE_Q + 3]
        par = np.outer(q, q) if projected else np.eye(3)
        c = 6 + 3 * i
        G[0:3, c : c + 3] = par
        G[3:6, c : c + 3] = hat_np(rho[i]) @ R0.T @ par
        G[c : c + 3, c : c + 3] = np.eye(3) - np.outer(q, q)
    _, sv, Vt = np.linalg.svd(G)
    null = Vt[sv < 1e-9 * sv.max()]
    cols = [layout.index(f"estimate x0 {c}") for c in _XYZ] + [layout.index(f"estimate R0 {c}") for c in _XYZ]
    cols += [layout.index(f"estimate Q{i + 1} {c}") for i in range(n) for c in _XYZ]
    N = np.zeros((layout.dim, null.shape[0]))
    N[cols, :] = null.T
    return N
