"""An animation of one logged run, drawn from its HDF5 run log only.

:func:`animate_run` shows a top view (seen from above) and a 3D view of the transport, the same
drawing as :func:`~cable_yaw.analysis.scene.figure_snapshots`, one frame per subsampled log
instant. GIF is written with Pillow (frames quantised to a palette as they are drawn, so memory
stays small); MP4 with matplotlib's ``FFMpegWriter`` when ``ffmpeg`` is on the PATH.
"""

from __future__ import annotations

import math
import os
import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from cable_yaw.analysis.plots import (
    new_figure,
    quad_colour,
    run_title,
    status_text,
    status_time,
)
from cable_yaw.analysis.scene import HEADING_ARROW_LENGTH, Scene3D, SceneGeometry
from cable_yaw.io.atomic import atomic_write
from cable_yaw.io.runlog import RunLog, load_run

__all__ = ["DEFAULT_T_RANGE", "MAX_FRAMES", "TopView", "animate_run", "frame_indices"]

#: Default span of the animation, s of t: 5 s before the yaw switch to 20 s after.
DEFAULT_T_RANGE: tuple[float, float] = (-5.0, 20.0)
#: Default upper bound on the number of frames (the playback speed rises beyond it).
MAX_FRAMES = 400
#: Length of the payload trail drawn in the top view, s.
TRAIL_SECONDS = 5.0


def frame_indices(
    log: RunLog,
    fps: float = 20.0,
    speed: float = 2.0,
    t_range: Sequence[float] | None = None,
    max_frames: int = MAX_FRAMES,
) -> np.ndarray:
    """Log sample indices of the frames: one every ``speed / fps`` s of t within ``t_range``
    (s; default :data:`DEFAULT_T_RANGE` clipped to the log, or the log's last 25 s when the run
    ended before it), at most ``max_frames`` (evenly spread, i.e. faster playback, beyond).
    Samples whose state is not finite are skipped; the last finite sample of the range is
    always included (a diverged run ends on its last instant).

    Raises ``ValueError`` when an explicit ``t_range`` holds no finite sample.
    """
    if not (fps > 0 and speed > 0 and max_frames >= 1):
        raise ValueError(f"fps, speed and max_frames must be positive, got {fps}, {speed}, {max_frames}")
    t = log.time
    finite = np.isfinite(log["payload/position"]).all(axis=1) & np.isfinite(
        log["quadrotors/position"].reshape(log.N, -1)
    ).all(axis=1)
    if t_range is None:
        t0, t1 = DEFAULT_T_RANGE
        if not np.any(finite & (t >= t0) & (t <= t1)):
            last = float(t[np.flatnonzero(finite)[-1]]) if finite.any() else float(t[-1])
            t0, t1 = last - (DEFAULT_T_RANGE[1] - DEFAULT_T_RANGE[0]), last
    else:
        t0, t1 = (float(v) for v in t_range)
        if not (math.isfinite(t0) and math.isfinite(t1) and t0 <= t1):
            raise ValueError(f"t_range must be finite [t0, t1] with t0 <= t1 (s), got {t_range!r}")
    sel = np.flatnonzero(finite & (t >= t0 - 1e-9) & (t <= t1 + 1e-9))
    if not len(sel):
        raise ValueError(
            f"t_range [{t0:g}, {t1:g}] s holds no finite sample of the log (t = {t[0]:.2f} … {t[-1]:.2f} s)"
        )
    ta, tb = float(t[sel[0]]), float(t[sel[-1]])
    step = speed / fps
    count = int(math.floor((tb - ta) / step + 1e-9)) + 1
    times = np.linspace(ta, tb, max_frames) if count > max_frames else ta + step * np.arange(count)
    ts = t[sel]
    right = np.clip(np.searchsorted(ts, times), 0, len(sel) - 1)  # nearest finite sample
    left = np.clip(right - 1, 0, len(sel) - 1)
    idx = sel[np.where(np.abs(ts[left] - times) <= np.abs(ts[right] - times), left, right)]
    idx = np.unique(np.append(idx, sel[-1]))
    return idx


class TopView:
    """The transport seen from above on 2D axes (x right; y inverted so that the view is from
    above, not from below, with e3 down): reference path, payload trail, rod, attachment points,
    cables, quadrotors with heading arrows (b1, horizontal part) and dotted lines to their
    viewpoints (black crosses)."""

    def __init__(self, ax: Any, geom: SceneGeometry, lo: np.ndarray, hi: np.ndarray, invert_y: bool = True):
        self.ax, self.geom = ax, geom
        n = geom.log.n
        ref = geom.reference
        ax.plot(ref[:, 0], ref[:, 1], color="0.7", lw=0.6, label="reference path")
        self.trail = ax.plot([], [], color="tab:gray", lw=1.2, label=f"payload, last {TRAIL_SECONDS:g} s")[0]
        vp = geom.viewpoints
        if len(vp):
            ax.plot(vp[:, 0], vp[:, 1], "x", color="k", ms=8, mew=2, label="viewpoints")
        self.nv = min(n, len(vp))
        self.sight = [ax.plot([], [], ":", color=quad_colour(i), lw=0.7)[0] for i in range(self.nv)]
        self.cables = [ax.plot([], [], color="0.25", lw=1.0)[0] for _ in range(n)]
        self.rod = ax.plot([], [], color="k", lw=3.0, solid_capstyle="round", label="payload rod")[0]
        self.attach = ax.plot([], [], "o", color="k", ms=3)[0]
        self.quads = [
            ax.plot([], [], "o", color=quad_colour(i), ms=6, label=f"Q{i + 1}")[0] for i in range(n)
        ]
        zeros = np.zeros(n)
        self.arrows = ax.quiver(
            zeros,
            zeros,
            zeros,
            zeros,
            color="k",
            angles="xy",
            scale_units="xy",
            scale=1.0,
            width=0.004,
            zorder=5,
        )
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim((hi[1], lo[1]) if invert_y else (lo[1], hi[1]))
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)" + (" (inverted: seen from above)" if invert_y else ""))
        ax.grid(True, alpha=0.3)

    def update(self, k: int) -> None:
        """Draw sample k."""
        g = self.geom.log
        geo = self.geom.at(k)
        t = g.time
        k0 = int(np.searchsorted(t, t[k] - TRAIL_SECONDS))
        trail = g["payload/position"][k0 : k + 1]
        self.trail.set_data(trail[:, 0], trail[:, 1])
        self.rod.set_data(geo["rod"][:, 0], geo["rod"][:, 1])
        self.attach.set_data(geo["attach"][:, 0], geo["attach"][:, 1])
        quads, attach = geo["quads"], geo["attach"]
        for i, (cable, quad) in enumerate(zip(self.cables, self.quads, strict=True)):
            cable.set_data([quads[i, 0], attach[i, 0]], [quads[i, 1], attach[i, 1]])
            quad.set_data(quads[i : i + 1, 0], quads[i : i + 1, 1])
        vp = self.geom.viewpoints
        for i, line in enumerate(self.sight):
            line.set_data([quads[i, 0], vp[i, 0]], [quads[i, 1], vp[i, 1]])
        b1 = geo["b1"] * HEADING_ARROW_LENGTH
        self.arrows.set_offsets(quads[:, :2])
        self.arrows.set_UVC(b1[:, 0], b1[:, 1])


def _build(log: RunLog, idx: np.ndarray, invert_y: bool, dpi: float) -> tuple[Figure, Any]:
    fig = new_figure((11.0, 4.8), dpi=dpi)
    geom = SceneGeometry(log)
    lo, hi = geom.extent(idx)
    ax_top = fig.add_subplot(1, 2, 1)
    ax_3d = fig.add_subplot(1, 2, 2, projection="3d")
    top = TopView(ax_top, geom, lo, hi, invert_y)
    scene = Scene3D(ax_3d, geom, lo, hi, invert_y)
    clock = ax_top.text(
        0.02,
        0.97,
        "",
        transform=ax_top.transAxes,
        va="top",
        ha="left",
        fontsize=9,
        family="monospace",
        bbox={"fc": "white", "ec": "0.7", "alpha": 0.85},
    )
    t_end = status_time(log)
    fig.suptitle(f"{run_title(log)}", fontsize=10)
    handles, labels = ax_top.get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=len(labels), fontsize=7, frameon=False)

    def update(k: int) -> None:
        top.update(k)
        scene.update(k)
        t = float(log.time[k])
        text = f"t = {t:7.2f} s"
        if t < 0.0:
            text += "  (before yaw switch)"
        if t_end is not None and t >= t_end - 0.02:
            text += f"\n{status_text(log)}"
            clock.set_color("tab:red")
        clock.set_text(text)

    update(int(idx[0]))
    fig.canvas.draw()
    fig.set_layout_engine("none")  # freeze the layout: no jitter between frames, faster drawing
    return fig, update


def _write_gif(fig: Figure, update: Any, idx: np.ndarray, path: Path, fps: float) -> None:
    from PIL import Image

    frames = []
    canvas = fig.canvas
    for k in idx:
        update(int(k))
        canvas.draw()
        rgba = np.asarray(canvas.buffer_rgba())
        im = Image.fromarray(rgba[..., :3].copy(), "RGB")
        frames.append(im.quantize(colors=128, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE))
    duration = max(20, int(round(1000.0 / fps / 10.0)) * 10)  # GIF delays are in 10 ms units
    frames[0].save(path, format="GIF", save_all=True, append_images=frames[1:], duration=duration, loop=0)


def _write_mp4(fig: Figure, update: Any, idx: np.ndarray, path: Path, fps: float, dpi: float) -> None:
    from matplotlib.animation import FFMpegWriter

    writer = FFMpegWriter(fps=fps, codec="h264", extra_args=["-pix_fmt", "yuv420p"])
    with writer.saving(fig, str(path), dpi=dpi):
        for k in idx:
            update(int(k))
            writer.grab_frame()


def animate_run(
    path_to_run_h5: str | os.PathLike[str],
    out: str | os.PathLike[str] | None = None,
    fps: float = 20.0,
    speed: float = 2.0,
    t_range: Sequence[float] | None = None,
    *,
    max_frames: int = MAX_FRAMES,
    dpi: float = 80.0,
    invert_y: bool = True,
) -> Path:
    """Animate one run: a top view and a 3D view of the transport, one frame per ``speed / fps``
    s of t (``speed`` = simulated seconds per second of playback) over ``t_range`` (s; default
    [−5, 20] s clipped to the log, see :func:`frame_indices`), at most ``max_frames`` frames.

    ``out``: default ``<run dir>/animation.gif``; a ``.gif`` is written with Pillow, an ``.mp4``
    with ffmpeg (``RuntimeError`` when ``ffmpeg`` is not on the PATH). The file is written to a
    temporary name and renamed. ``dpi`` sets the frame size (11 x 4.8 in). Returns the path.
    Raises :class:`~cable_yaw.io.runlog.RunLogError` for a bad log, ``ValueError`` for another
    suffix or an empty ``t_range``.
    """
    out_path = Path(out) if out is not None else Path(path_to_run_h5).parent / "animation.gif"
    suffix = out_path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"animation output must end in .gif or .mp4, got {out_path.name!r}")
    if suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise RuntimeError("writing an .mp4 needs ffmpeg on the PATH (not found); write a .gif instead")
    log = load_run(path_to_run_h5)
    idx = frame_indices(log, fps, speed, t_range, max_frames)
    fig, update = _build(log, idx, invert_y, dpi)
    out_path.parent.mkdir(parents=True, exist_ok=True)

    def write(tmp: Path) -> None:
        if suffix == ".gif":
            _write_gif(fig, update, idx, tmp, fps)
        else:
            _write_mp4(fig, update, idx, tmp, fps, dpi)

    return atomic_write(out_path, write, tmp_suffix=suffix)  # ffmpeg picks the format by the extension
