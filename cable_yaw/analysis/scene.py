"""The 3-D scene of a logged run: the rod, cables, quadrotors, their headings and viewpoints at one
sample (:class:`SceneGeometry`, :class:`Scene3D`), the paper's snapshot figures (Figs. 11 and 12,
:func:`figure_snapshots`; the animation draws the same scene) and :func:`plot_run`, what
``cable-yaw plot RUN.h5`` calls.

Conventions (as :mod:`cable_yaw.analysis.plots`): time is t (s) from the yaw switch; the inertial
e3 points **down**, so 3D views plot the altitude h = −z upwards and (by default) invert the y
axis: the picture is a proper rotation of the world (x, y, z) -> (x, −y, −z), not a mirror image.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from cable_yaw.analysis.metrics import config_lookup
from cable_yaw.analysis.plots import (
    figure_run_overview,
    log_config,
    new_figure,
    quad_colour,
    run_title,
    save_figure,
)
from cable_yaw.io.runlog import RunLog, load_run

#: Snapshot instants of :func:`plot_run` (the paper's Fig. 11 a–d), s of t.
DEFAULT_SNAPSHOT_TIMES: tuple[float, ...] = (-0.5, 0.0, 3.0, 6.0)
#: Half-length of the drawn rod when the attachment points give none, m (payload frame b2).
ROD_HALF_LENGTH = 0.9
#: Length of the drawn heading arrows (body b1), m.
HEADING_ARROW_LENGTH = 0.6

# Colours: one per controller (fixed for the paper's two, so GC and DYGC look the same in every
# figure whatever the order), one per quadrotor.


def _up(p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Inertial points (..., 3) (z down) -> plotted x, y, altitude h = −z."""
    p = np.asarray(p)
    return p[..., 0], p[..., 1], -p[..., 2]


def rod_points(log: RunLog) -> np.ndarray:
    """The rod's end points in the payload frame, (2, 3) m: (0, ±h, 0) with h the largest
    |ρ_i · b2| of the attachment points (0.9 m in the paper), :data:`ROD_HALF_LENGTH` if zero."""
    rho = np.asarray(log.attrs["attachment_points"], dtype=float)
    h = float(np.max(np.abs(rho[:, 1]))) if rho.size else 0.0
    h = h if h > 0.0 else ROD_HALF_LENGTH
    return np.array([[0.0, -h, 0.0], [0.0, h, 0.0]])


def viewpoints(log: RunLog) -> np.ndarray:
    """The heading viewpoints (k, 2) x, y in m from the config (``heading.viewpoints``)."""
    vp = config_lookup(log_config(log), "heading.viewpoints")
    if vp is None:
        return np.zeros((0, 2))
    arr = np.asarray(vp, dtype=float)
    return arr.reshape(-1, 2) if arr.size else np.zeros((0, 2))


def sample_index(log: RunLog, t: float) -> int | None:
    """The index of the sample nearest to t (s), or ``None`` when t is outside the logged span
    (by more than half a sample) or that sample is not finite."""
    time = log.time
    dt = float(np.median(np.diff(time))) if log.N > 1 else 0.0
    if not (time[0] - 0.5 * dt - 1e-9 <= t <= time[-1] + 0.5 * dt + 1e-9):
        return None
    k = int(np.argmin(np.abs(time - t)))
    ok = np.isfinite(log["payload/position"][k]).all() and np.isfinite(log["quadrotors/position"][k]).all()
    return k if ok else None


class SceneGeometry:
    """Per-sample geometry of the transport, inertial, m (z down): rod ends (2, 3), attachment
    points (n, 3) = x0 + R0 ρ_i, quadrotor positions (n, 3) and headings b1 (n, 3)."""

    def __init__(self, log: RunLog):
        self.log = log
        self.rod_body = rod_points(log)
        self.rho = np.asarray(log.attrs["attachment_points"], dtype=float)
        self.viewpoints = viewpoints(log)
        ref = log["payload/position_desired"]
        self.reference = ref[np.isfinite(ref).all(axis=1)]

    def at(self, k: int) -> dict[str, np.ndarray]:
        """The geometry of sample k."""
        g = self.log
        x0 = g["payload/position"][k]
        R0 = g["payload/attitude"][k]
        return {
            "x0": x0,
            "rod": x0 + self.rod_body @ R0.T,
            "attach": x0 + self.rho @ R0.T,
            "quads": g["quadrotors/position"][k],
            "b1": g["quadrotors/attitude"][k][:, :, 0],
        }

    def extent(self, ks: Sequence[int] | np.ndarray = ()) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper corners (3,) in plotted coordinates (x, y, h), m, with a margin: the
        reference path from one lap before the earliest sample of ``ks`` (one ``traj.period``,
        10 s if unknown; the figure-eight without the take-off line once t > −period), the
        viewpoints (at altitude 0) and the vehicles of samples ``ks``."""
        t = self.log.time
        t_min = float(min((t[int(k)] for k in ks), default=t[0]))
        period = config_lookup(log_config(self.log), "traj.period")
        lap = float(period) if isinstance(period, int | float) and period > 0 else 10.0
        ref = self.log["payload/position_desired"][t >= min(t_min, 0.0) - lap - 1e-9]
        ref = ref[np.isfinite(ref).all(axis=1)]
        pts = [np.column_stack(_up(ref))] if len(ref) else []
        if len(self.viewpoints):
            pts.append(np.column_stack([self.viewpoints, np.zeros(len(self.viewpoints))]))
        for k in ks:
            geo = self.at(int(k))
            pts.append(np.column_stack(_up(np.vstack([geo["quads"], geo["attach"], geo["rod"]]))))
        allp = np.vstack(pts) if pts else np.zeros((1, 3))
        allp = allp[np.isfinite(allp).all(axis=1)]
        if not len(allp):
            allp = np.zeros((1, 3))
        lo, hi = allp.min(axis=0), allp.max(axis=0)
        lo[2] = min(lo[2], 0.0)
        margin = np.array([1.0, 1.0, 0.3])
        return lo - margin, hi + margin


class Scene3D:
    """The 3D drawing of one sample, updatable (used by the snapshots and the animation).

    Static: the reference payload path (thin grey line), the viewpoints (black crosses; each
    at its quadrotor's altitude once a sample is drawn). Per sample: the rod (thick black line
    through the attachment points' region), the attachment points, the cables (quadrotor to
    attachment point), the quadrotors (coloured dots) with their heading arrows (body b1) and a
    dotted line to their viewpoints.
    """

    def __init__(self, ax: Any, geom: SceneGeometry, lo: np.ndarray, hi: np.ndarray, invert_y: bool = True):
        self.ax, self.geom = ax, geom
        self.box = (np.asarray(lo, dtype=float), np.asarray(hi, dtype=float))
        n = geom.log.n
        x, y, h = (np.array(a) for a in _up(geom.reference))  # the part inside the box
        outside = (x < lo[0]) | (x > hi[0]) | (y < lo[1]) | (y > hi[1]) | (h < lo[2]) | (h > hi[2])
        x[outside] = np.nan
        if len(x):
            ax.plot(x, y, h, color="0.6", lw=0.6, label="reference path")
        self.rod = ax.plot([], [], [], color="k", lw=3.0, solid_capstyle="round", label="payload rod")[0]
        self.attach = ax.plot([], [], [], "o", color="k", ms=3, label="_attachment points")[0]
        self.cables = [
            ax.plot([], [], [], color="0.25", lw=1.0, label="cables" if i == 0 else "_")[0] for i in range(n)
        ]
        self.quads = [
            ax.plot([], [], [], "o", color=quad_colour(i), ms=6, label=f"Q{i + 1}")[0] for i in range(n)
        ]
        nv = min(n, len(geom.viewpoints))
        self.crosses = ax.plot([], [], [], "x", color="k", ms=8, mew=2, label="viewpoints")[0]
        self.sight = [ax.plot([], [], [], ":", color=quad_colour(i), lw=0.7, label="_")[0] for i in range(nv)]
        self.arrows: Any = None
        self.nv = nv
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim((hi[1], lo[1]) if invert_y else (lo[1], hi[1]))
        ax.set_zlim(lo[2], hi[2])
        span = hi - lo
        ax.set_box_aspect((span[0], span[1], max(span[2], 0.2 * max(span[0], span[1]))))
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_zlabel("altitude −z (m)")
        ax.view_init(elev=28.0, azim=-125.0 if invert_y else -55.0)

    def update(self, k: int) -> None:
        """Draw sample k."""
        geo = self.geom.at(k)
        self.rod.set_data_3d(*_up(geo["rod"]))
        self.attach.set_data_3d(*_up(geo["attach"]))
        quads, attach = geo["quads"], geo["attach"]
        for i, (cable, quad) in enumerate(zip(self.cables, self.quads, strict=True)):
            cable.set_data_3d(*_up(np.vstack([quads[i], attach[i]])))
            quad.set_data_3d(*_up(quads[i : i + 1]))
        vp = self.geom.viewpoints[: self.nv].copy()
        lo, hi = self.box
        vp[(vp[:, 0] < lo[0]) | (vp[:, 0] > hi[0]) | (vp[:, 1] < lo[1]) | (vp[:, 1] > hi[1])] = np.nan
        h = -quads[: self.nv, 2]
        self.crosses.set_data_3d(vp[:, 0], vp[:, 1], h)  # (3D axes do not clip: hide those outside)
        for i, line in enumerate(self.sight):
            line.set_data_3d(*np.array([[quads[i, 0], vp[i, 0]], [quads[i, 1], vp[i, 1]], [h[i], h[i]]]))
        if self.arrows is not None:
            self.arrows.remove()
        x, y, z = _up(quads)
        u, v, w = _up(geo["b1"] * HEADING_ARROW_LENGTH)
        self.arrows = self.ax.quiver(x, y, z, u, v, w, colors="k", lw=1.2, arrow_length_ratio=0.35)


def figure_snapshots(
    log: RunLog, times: Sequence[float], *, invert_y: bool = True, zoom: float | None = None
) -> Figure:
    """The paper's Figs. 11 / 12: 3D snapshots of the transport at the given t values (s).

    One 3D subplot per time (a ceil(k/2) x 2 grid for k > 1), drawn by :class:`Scene3D`: rod,
    attachment points, cables, quadrotors with heading arrows (b1), viewpoints (black crosses
    at each quadrotor's altitude) and the reference payload path over the whole log. Equal scale
    in x and y (the altitude axis may be stretched). The scene spans the whole reference path
    and the viewpoints, or ``zoom`` m about the payload. A time outside the log (or after a
    divergence, where the state is not finite) gives an empty panel saying so.
    """
    times = [float(t) for t in times]
    if not times:
        raise ValueError("figure_snapshots: no times given")
    k_count = len(times)
    ncols = 1 if k_count == 1 else 2
    rows = math.ceil(k_count / ncols)
    fig = new_figure((6.5 * ncols, 4.4 * rows + 0.5))
    geom = SceneGeometry(log)
    idx = [sample_index(log, t) for t in times]
    valid = [k for k in idx if k is not None]
    lo, hi = geom.extent(valid)
    for j, (t, k) in enumerate(zip(times, idx, strict=True)):
        ax = fig.add_subplot(rows, ncols, j + 1, projection="3d")
        if zoom is not None and k is not None:
            c = np.array(_up(geom.at(k)["x0"]))
            lo_j = np.array([c[0] - zoom, c[1] - zoom, min(0.0, c[2] - zoom)])
            hi_j = np.array([c[0] + zoom, c[1] + zoom, c[2] + zoom])
        else:
            lo_j, hi_j = lo, hi
        scene = Scene3D(ax, geom, lo_j, hi_j, invert_y=invert_y)
        letter = chr(ord("a") + j)
        if k is None:
            ax.set_title(f"({letter}) t = {t:g} s", fontsize=10)
            ax.text2D(
                0.5,
                0.5,
                f"t = {t:g} s is not in the log\n(logged t = {log.time[0]:.2f} … {log.time[-1]:.2f} s)",
                transform=ax.transAxes,
                ha="center",
                va="center",
                color="tab:red",
                gid="outside",
            )
            continue
        scene.update(k)
        ax.set_title(f"({letter}) t = {log.time[k]:.2f} s", fontsize=10)
        if k == valid[0]:
            ax.legend(fontsize=7, loc="upper left")
    fig.suptitle(f"Snapshots: {run_title(log)}", fontsize=11)
    return fig


def _snapshot_times(log: RunLog, wanted: Sequence[float]) -> list[float]:
    inside = [t for t in wanted if sample_index(log, t) is not None]
    if inside:
        return inside
    # None inside (e.g. a run that diverged before t = 0): the last seconds before the end.
    finite = np.flatnonzero(np.isfinite(log["payload/position"]).all(axis=1))
    if not len(finite):
        return []
    t_last = float(log.time[finite[-1]])
    return sorted({max(float(log.time[0]), t_last - d) for d in (3.0, 2.0, 1.0, 0.0)})


def plot_run(
    path_to_run_h5: str | os.PathLike[str],
    out_dir: str | os.PathLike[str] | None = None,
    formats: Sequence[str] = ("png", "pdf"),
) -> list[Path]:
    """The figures of one run: ``overview.<fmt>`` and ``snapshots.<fmt>`` in ``out_dir``
    (default ``<run dir>/figures/``). Snapshots are at t = −0.5, 0, 3, 6 s when inside the log;
    when none is (a run that diverged before the yaw switch), at the last 3 s before its end.
    Returns the written paths. Raises :class:`~cable_yaw.io.runlog.RunLogError` for a bad log.
    """
    log = load_run(path_to_run_h5)
    out = Path(out_dir) if out_dir is not None else Path(path_to_run_h5).parent / "figures"
    written = save_figure(figure_run_overview(log), out / "overview", formats)
    times = _snapshot_times(log, DEFAULT_SNAPSHOT_TIMES)
    if times:
        written += save_figure(figure_snapshots(log, times), out / "snapshots", formats)
    return written
