"""Figures of logged runs, drawn from HDF5 run logs (``run.h5``) only.

Every function takes :class:`~cable_yaw.io.runlog.RunLog` objects (``load_run("run.h5")``) and
returns a :class:`matplotlib.figure.Figure` with its own Agg canvas: no pyplot, no global state,
no display needed. :func:`save_figure` writes a figure atomically. The 3-D scene (the snapshots of
Figs. 11 and 12, the animation's frames) and :func:`~cable_yaw.analysis.scene.plot_run` are in
:mod:`cable_yaw.analysis.scene`.

Conventions. Time is t (s) from the yaw switch (negative before it). Angles are logged in rad and
plotted in deg. The inertial e3 points **down**: 3D views plot the altitude h = −z upwards and
(by default) invert the y axis, so that the picture is a proper rotation of the world
(x, y, z) -> (x, −y, −z) and not a mirror image; top views are likewise seen from above.

Figures:

* :func:`figure_attitude_errors` — the paper's Figs. 7 and 9 (e_tilt, e_head per quadrotor);
* :func:`figure_payload_position_error` — Figs. 8 and 10 (payload position error x, y, z);
* :func:`figure_run_overview` — a one-run summary (errors, tensions, rotor saturation, status).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from cable_yaw.analysis.metrics import DEFAULT_ROTOR_THRUST_MAX, SATURATION_TOL, config_lookup
from cable_yaw.io.atomic import atomic_write
from cable_yaw.io.runlog import RunLog

__all__ = [
    "data_lines",
    "figure_attitude_errors",
    "figure_payload_position_error",
    "figure_run_overview",
    "new_figure",
    "rotor_saturation",
    "run_title",
    "save_figure",
]

_CONTROLLER_COLOURS = {"gc": "tab:blue", "dygc": "tab:red"}
_PALETTE = tuple(f"tab:{c}" for c in "blue red green purple orange brown pink olive cyan gray".split())
_QUAD_COLOURS = tuple(f"tab:{c}" for c in "blue orange green red purple brown pink olive cyan gray".split())
#: gid of the data lines (one per signal and run) and of the status markers (vertical lines).
GID_DATA = "data"
GID_STATUS = "status"
GID_YAW_SWITCH = "yaw_switch"


# --------------------------------------------------------------------------------------------
# Small helpers
# --------------------------------------------------------------------------------------------


def new_figure(figsize: tuple[float, float], dpi: float = 100.0) -> Figure:
    """A Figure with its own Agg canvas (no pyplot). ``figsize`` in inches."""
    fig = Figure(figsize=figsize, dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def log_config(log: RunLog) -> dict[str, Any]:
    cfg = log.attrs.get("config")
    return cfg if isinstance(cfg, dict) else {}


def status_time(log: RunLog) -> float | None:
    """t (s) at which a diverged or interrupted run ended; ``None`` for a completed run."""
    if log.attrs.get("status") in ("diverged", "interrupted"):
        return float(log.attrs["status_time"])
    return None


def status_text(log: RunLog) -> str:
    """``"diverged at t = -7.44 s"`` / ``"interrupted at t = … s"`` / ``"completed"``."""
    t = status_time(log)
    if t is None:
        return str(log.attrs.get("status", "completed"))
    return f"{log.attrs['status']} at t = {t:.2f} s"


def run_title(log: RunLog, label: str | None = None) -> str:
    """``"DYGC / traj fast — diverged at t = -8.04 s"``: controller, trajectory, status."""
    name = label or str(log.attrs.get("controller", "?")).upper()
    text = f"{name} / traj {log.attrs.get('traj', '?')}"
    return text + (f" — {status_text(log)}" if status_time(log) is not None else "")


def _logs_title(what: str, logs: Mapping[str, RunLog]) -> str:
    trajs = sorted({str(g.attrs.get("traj", "?")) for g in logs.values()})
    head = f"{what} — traj {', '.join(trajs)} — {' vs '.join(logs)}"
    notes = [f"{label} {status_text(g)}" for label, g in logs.items() if status_time(g) is not None]
    return head + ("\n" + "; ".join(notes) if notes else "")


def _controller_colours(labels: Sequence[str]) -> dict[str, str]:
    out: dict[str, str] = {}
    used = {_CONTROLLER_COLOURS[s.lower()] for s in labels if s.lower() in _CONTROLLER_COLOURS}
    spare = [c for c in _PALETTE if c not in used]
    for label in labels:
        key = label.lower()
        if key in _CONTROLLER_COLOURS and _CONTROLLER_COLOURS[key] not in out.values():
            out[label] = _CONTROLLER_COLOURS[key]
        else:
            out[label] = spare.pop(0) if spare else _PALETTE[len(out) % len(_PALETTE)]
    return out


def quad_colour(i: int) -> str:
    """The colour of quadrotor i (0-based) in every figure."""
    return _QUAD_COLOURS[i % len(_QUAD_COLOURS)]


def _resolve_window(logs: Sequence[RunLog], window: Sequence[float] | None) -> tuple[float, float, str]:
    """(t0, t1, note) in s. Default: t >= 0 to the end of the longest log; when no log reaches
    t = 0 (all diverged earlier) the whole logs are shown and ``note`` says so."""
    ends = [float(g.time[-1]) for g in logs]
    starts = [float(g.time[0]) for g in logs]
    if window is not None:
        t0, t1 = (float(w) for w in window)
        if not (math.isfinite(t0) and math.isfinite(t1) and t0 < t1):
            raise ValueError(f"window must be finite (t0, t1) with t0 < t1 (s), got {window!r}")
        return t0, t1, ""
    if max(ends) >= 0.0:
        return 0.0, max(ends), ""
    return min(starts), max(ends), "no samples at t ≥ 0: whole log shown"


def _mask(t: np.ndarray, t0: float, t1: float) -> np.ndarray:
    tol = 1e-9
    return (t >= t0 - tol) & (t <= t1 + tol)


def _mark_status(ax: Axes, log: RunLog, colour: str = "k", label: str | None = None) -> None:
    """A vertical line at the time a diverged or interrupted run ended (gid ``status``)."""
    t = status_time(log)
    if t is None:
        return
    ax.axvline(t, color=colour, ls=":", lw=1.5, gid=GID_STATUS, label=label or f"_{status_text(log)}")


def _set_time_limits(ax: Axes, t0: float, t1: float, logs: Sequence[RunLog]) -> None:
    """x limits (t0, t1) s, widened a little on the right when a status marker would sit on the
    frame (a diverged run that ends at t1), so that the marker stays visible."""
    span = max(t1 - t0, 1e-3)
    ends = [t for t in (status_time(g) for g in logs) if t is not None]
    right = t1 + 0.015 * span if any(t1 - 0.005 * span <= t <= t1 + 0.015 * span for t in ends) else t1
    ax.set_xlim(t0, max(right, t0 + 1e-3))


def _mark_yaw_switch(ax: Axes, t0: float, t1: float) -> None:
    if t0 < 0.0 < t1:
        ax.axvline(0.0, color="0.5", ls="-.", lw=0.8, gid=GID_YAW_SWITCH, label="_yaw switch (t = 0)")


def _mark_status_all(ax: Axes, logs: Mapping[str, RunLog], colours: Mapping[str, str]) -> None:
    for label, g in logs.items():
        _mark_status(ax, g, colours[label])


def data_lines(ax: Axes) -> list[Any]:
    """The data lines of an axes (gid ``data``): what the figure functions plot per signal."""
    return [ln for ln in ax.get_lines() if ln.get_gid() == GID_DATA]


# --------------------------------------------------------------------------------------------
# Time-series figures
# --------------------------------------------------------------------------------------------


def figure_attitude_errors(logs: Mapping[str, RunLog], window: Sequence[float] | None = None) -> Figure:
    """The paper's Figs. 7 / 9: quadrotor tilt and heading errors (64), in deg, against t (s).

    One panel per quadrotor Q1..Qn on a ceil(n/2) x 2 grid; in each, for every run of ``logs``
    (label -> log, e.g. ``{"GC": gc, "DYGC": dygc}``) e_tilt (solid) and e_head (dashed) in the
    run's colour. ``window`` = (t0, t1) in s; default t >= 0 to the end of the longest log (the
    whole logs when none reaches t = 0). A diverged / interrupted run is marked by a dotted
    vertical line at its end and named in the title.
    """
    if not logs:
        raise ValueError("figure_attitude_errors: no logs given")
    n = max(g.n for g in logs.values())
    t0, t1, note = _resolve_window(list(logs.values()), window)
    colours = _controller_colours(list(logs))
    rows = math.ceil(n / 2)
    ncols = 2 if n > 1 else 1
    fig = new_figure((11.0, 2.8 * rows + 0.8))
    axes = fig.subplots(rows, ncols, sharex=True, squeeze=False)
    for i in range(rows * ncols):
        ax = axes.flat[i]
        if i >= n:
            ax.set_visible(False)
            continue
        for label, g in logs.items():
            sel = _mask(g.time, t0, t1)
            t = g.time[sel]
            tilt = np.degrees(g["errors/quadrotor_tilt"][sel, i]) if i < g.n else np.full(t.shape, np.nan)
            head = np.degrees(g["errors/quadrotor_heading"][sel, i]) if i < g.n else np.full(t.shape, np.nan)
            c = colours[label]
            ax.plot(t, tilt, color=c, ls="-", lw=1.0, gid=GID_DATA, label=f"{label} $e_{{tilt}}$")
            ax.plot(t, head, color=c, ls="--", lw=1.0, gid=GID_DATA, label=f"{label} $e_{{head}}$")
        _mark_status_all(ax, logs, colours)
        _mark_yaw_switch(ax, t0, t1)
        _set_time_limits(ax, t0, t1, list(logs.values()))
        ax.set_title(f"({chr(ord('a') + i)}) Quadrotor Q{i + 1}", fontsize=10)
        ax.set_ylabel("attitude error (deg)")
        ax.grid(True, alpha=0.3)
        if i >= n - ncols:
            ax.set_xlabel("t (s)")
            ax.xaxis.set_tick_params(labelbottom=True)
    axes.flat[0].legend(fontsize=8, ncols=2, loc="upper right")
    title = _logs_title("Quadrotor attitude errors $e_{tilt}$ (solid), $e_{head}$ (dashed)", logs)
    fig.suptitle(title + (f"\n({note})" if note else ""), fontsize=11)
    return fig


def figure_payload_position_error(
    logs: Mapping[str, RunLog], window: Sequence[float] | None = None
) -> Figure:
    """The paper's Figs. 8 / 10: payload position error e_x0 = x0 − x0d (25), m, against t (s).

    Three stacked panels (x, y, z inertial; z points down, so e_z > 0 means the payload is
    below its reference), one line per run of ``logs`` (label -> log). ``window`` as in
    :func:`figure_attitude_errors`.
    """
    if not logs:
        raise ValueError("figure_payload_position_error: no logs given")
    t0, t1, note = _resolve_window(list(logs.values()), window)
    colours = _controller_colours(list(logs))
    fig = new_figure((9.0, 7.5))
    axes = fig.subplots(3, 1, sharex=True)
    names = ("x", "y", "z")
    for j, ax in enumerate(axes):
        for label, g in logs.items():
            sel = _mask(g.time, t0, t1)
            e = g["errors/payload_position"][sel, j]
            ax.plot(g.time[sel], e, color=colours[label], lw=1.0, gid=GID_DATA, label=label)
        _mark_status_all(ax, logs, colours)
        _mark_yaw_switch(ax, t0, t1)
        ax.axhline(0.0, color="0.6", lw=0.6, gid="zero")
        _set_time_limits(ax, t0, t1, list(logs.values()))
        unit = "m, e3 down" if names[j] == "z" else "m"
        ax.set_ylabel(f"$e_{{x_0,{names[j]}}}$ ({unit})")
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("t (s)")
    axes[0].legend(fontsize=8, loc="upper right")
    title = _logs_title("Payload position error $e_{x_0} = x_0 - x_{0d}$", logs)
    fig.suptitle(title + (f"\n({note})" if note else ""), fontsize=11)
    return fig


def rotor_saturation(log: RunLog) -> tuple[np.ndarray, np.ndarray]:
    """Fractions (N,) in [0, 1] of the 4n rotor commands at 0 and at f_max per sample.

    A command within ``SATURATION_TOL`` N of a bound counts (the metrics' definition); f_max is the
    config's ``plant.rotor_thrust_max`` (default 4 N). Non-finite samples give NaN.
    """
    f_max = config_lookup(log_config(log), "plant.rotor_thrust_max")
    f_max = DEFAULT_ROTOR_THRUST_MAX if f_max is None else float(f_max)
    f = log["quadrotors/rotor_thrust_command"].reshape(log.N, -1)
    finite = np.isfinite(f).all(axis=1)
    low = np.mean(np.abs(f) <= SATURATION_TOL, axis=1)
    high = np.mean(np.abs(f - f_max) <= SATURATION_TOL, axis=1)
    low[~finite] = np.nan
    high[~finite] = np.nan
    return low, high


def figure_run_overview(log: RunLog) -> Figure:
    """A one-run summary over the whole log, against t (s).

    Panels: payload position error x, y, z (m); quadrotor tilt error (deg); quadrotor heading
    error (deg); cable tensions (N); rotor saturation (% of the 4n rotor commands at 0 or at
    f_max). The yaw switch (t = 0) is a dash-dotted line; the end of a diverged / interrupted run
    a dotted red line, and the title names controller, trajectory and status.
    """
    t = log.time
    n = log.n
    fig = new_figure((10.0, 12.0))
    axes = fig.subplots(5, 1, sharex=True)
    e = log["errors/payload_position"]
    for j, (name, c) in enumerate(zip(("x", "y", "z"), ("tab:blue", "tab:orange", "tab:green"), strict=True)):
        axes[0].plot(t, e[:, j], color=c, lw=1.0, gid=GID_DATA, label=f"$e_{name}$")
    axes[0].set_ylabel("payload position error (m)")
    tilt = np.degrees(log["errors/quadrotor_tilt"])
    head = np.degrees(log["errors/quadrotor_heading"])
    tension = log["cables/tension"]
    for i in range(n):
        c = quad_colour(i)
        axes[1].plot(t, tilt[:, i], color=c, lw=0.9, gid=GID_DATA, label=f"Q{i + 1}")
        axes[2].plot(t, head[:, i], color=c, lw=0.9, gid=GID_DATA, label=f"Q{i + 1}")
        axes[3].plot(t, tension[:, i], color=c, lw=0.9, gid=GID_DATA, label=f"cable {i + 1}")
    axes[1].set_ylabel("tilt error $e_{tilt}$ (deg)")
    axes[2].set_ylabel("heading error $e_{head}$ (deg)")
    axes[3].set_ylabel("cable tension (N)")
    axes[3].axhline(0.0, color="0.6", lw=0.6, gid="zero")
    low, high = rotor_saturation(log)
    axes[4].plot(t, 100.0 * (low + high), color="k", lw=1.0, gid=GID_DATA, label="at 0 or $f_{max}$")
    axes[4].plot(t, 100.0 * low, color="tab:blue", lw=0.8, ls="--", gid=GID_DATA, label="at 0")
    axes[4].plot(t, 100.0 * high, color="tab:red", lw=0.8, ls="--", gid=GID_DATA, label="at $f_{max}$")
    axes[4].set_ylabel("saturated rotors (%)")
    axes[4].set_ylim(-2.0, 102.0)
    axes[4].set_xlabel("t (s)")
    for ax in axes:
        _mark_yaw_switch(ax, float(t[0]), float(t[-1]))
        _mark_status(ax, log, "tab:red", label=status_text(log) if ax is axes[0] else None)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="upper left", ncols=4)
    _set_time_limits(axes[0], float(t[0]), float(t[-1]), [log])
    title = run_title(log) if status_time(log) is not None else f"{run_title(log)} — {status_text(log)}"
    if status_time(log) is not None and log.attrs.get("status_reason"):
        title += f" ({log.attrs['status_reason']})"
    fig.suptitle(f"Run overview: {title}\n{log.path}", fontsize=10)
    return fig


# --------------------------------------------------------------------------------------------
# Output
# --------------------------------------------------------------------------------------------


def save_figure(
    fig: Figure,
    path_without_suffix: str | os.PathLike[str],
    formats: Sequence[str] = ("png", "pdf"),
    dpi: float = 150.0,
) -> list[Path]:
    """Write ``fig`` as ``<path>.<fmt>`` for each format, atomically
    (:func:`cable_yaw.io.atomic.atomic_write`); parent directories are created. Returns the paths."""
    base = Path(path_without_suffix)
    base.parent.mkdir(parents=True, exist_ok=True)
    out: list[Path] = []
    for fmt in formats:
        fmt = fmt.lower().lstrip(".")
        kw: dict[str, Any] = {"metadata": {"CreationDate": None}} if fmt == "pdf" else {}
        path = base.with_name(f"{base.name}.{fmt}")
        out.append(atomic_write(path, lambda tmp, f=fmt, k=kw: fig.savefig(tmp, format=f, dpi=dpi, **k)))
    return out
