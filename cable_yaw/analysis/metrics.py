"""Run metrics (``docs/MODEL.md`` §13) computed from the logged arrays only.

:func:`compute_metrics` takes a :class:`~cable_yaw.io.runlog.RunLog` (``load_run("run.h5")``) or
the dict of arrays given to :func:`~cable_yaw.io.runlog.write_run` together with its root
attributes, so any later tool reproduces ``metrics.json`` from ``run.h5`` exactly.

Definitions. RMS(x) = sqrt(mean(x²)) over the evaluation samples: those with
t0 <= t <= t1 (inclusive, with a tolerance of :data:`WINDOW_TOL` = 1 ns against rounding of the
logged time), restricted to samples whose errors and rotor commands are finite (a diverged log
may end in NaN rows; a completed log never has any). Angles are converted to degrees before
squaring. The error signals are the logged ``errors/*`` datasets, (64) and (65).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from cable_yaw.analysis.errors import compute_errors
from cable_yaw.io.runlog import RunLog, RunLogError, yaml_load
from cable_yaw.io.schema import ERROR_PATHS

__all__ = ["DEFAULT_ROTOR_THRUST_MAX", "SATURATION_TOL", "WINDOW_TOL", "compute_metrics"]

#: f_max used when the config attribute has no ``plant.rotor_thrust_max``, N per rotor.
DEFAULT_ROTOR_THRUST_MAX = 4.0
#: A rotor command within this distance of 0 or f_max counts as saturated, N.
SATURATION_TOL = 1e-9
#: Tolerance on the window bounds, s (far below the sample spacing; absorbs float rounding of t).
WINDOW_TOL = 1e-9

_USED = (*ERROR_PATHS, "quadrotors/rotor_thrust_command")


def _config_dict(config: Any) -> dict[str, Any]:
    if config is None:
        return {}
    if isinstance(config, str | bytes):
        config = yaml_load(config)
    return dict(config) if isinstance(config, Mapping) else {}


def config_lookup(config: Mapping[str, Any], dotted: str) -> Any:
    """``config['a']['b']`` for ``dotted = 'a.b'``; None where a key is missing."""
    node: Any = config
    for part in dotted.split("."):
        if not isinstance(node, Mapping) or part not in node:
            return None
        node = node[part]
    return node


def _rms(x: np.ndarray) -> np.ndarray:
    """sqrt(mean(x², axis 0)); x has at least one row."""
    return np.sqrt(np.mean(np.square(x), axis=0))


def _floats(x: np.ndarray) -> list[float]:
    return [float(v) for v in np.atleast_1d(x)]


def compute_metrics(
    source: RunLog | Mapping[str, Any],
    window: tuple[float, float] | list[float] | None = None,
    *,
    attrs: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """The metrics of one run (§13), as a JSON-ready dict.

    ``source``: a :class:`RunLog`, or a dict of schema-path -> array (``errors/*`` are built with
    :func:`compute_errors` when absent) together with ``attrs`` (the root attributes: ``status``,
    ``status_time``, ``config`` as a mapping or YAML text). ``window`` = (t0, t1) in s of t (time
    from the yaw switch); default the config's ``eval.window``.

    Keys: ``status``, ``status_time`` [s], ``eval_window`` [t0, t1] [s],
    ``payload_position_rmse`` [x, y, z] [m] (inertial), ``payload_tilt_rmse_deg``,
    ``payload_heading_rmse_deg``, ``quadrotor_tilt_rmse_deg`` [n], ``quadrotor_heading_rmse_deg``
    [n], ``cable_swing_rms_deg_worst`` (max over cables of the per-cable RMS),
    ``cable_swing_max_deg`` (max over cables and window samples), ``min_tension`` [N] (over the
    whole run), ``max_rotor_saturation_fraction`` (max over quadrotors of the fraction of window
    samples in which any rotor command is within 1e-9 N of 0 or of f_max =
    ``plant.rotor_thrust_max``, default 4.0 N), ``samples_in_window``. Values that need window
    samples are ``None`` (lists of ``None``) when the window holds none.

    A summary or float32 log (root attribute ``metrics``) gives the metrics it stores, computed
    from the float64 samples at ``sim.log_hz`` before the log was decimated or cast: exactly what
    the run printed. Another window is computed from a float32 full log's samples; a summary log
    does not hold the full-rate samples it needs (RunLogError).
    """
    if isinstance(source, RunLog) and "metrics" in source.attrs:
        stored = dict(source.attrs["metrics"])
        if window is None or [float(w) for w in window] == [float(w) for w in stored["eval_window"]]:
            return stored
        if source.form == "summary":
            raise RunLogError(
                f"{source.path}: a summary log holds the metrics of its window {stored['eval_window']} only;"
                " another window needs a full log (sim.log=full)"
            )
    if isinstance(source, RunLog):
        attrs = source.attrs

        def get(name: str) -> np.ndarray:
            return source[name]
    else:
        if attrs is None:
            raise RunLogError("compute_metrics: a dict of datasets needs attrs (status, status_time, config)")
        data = {(k[1:] if k.startswith("/") else k): v for k, v in source.items()}
        if not all(p in data for p in ERROR_PATHS):
            data.update(compute_errors(data))

        def get(name: str) -> np.ndarray:
            if name not in data:
                raise RunLogError(f"compute_metrics: dataset '{name}' is missing")
            return np.asarray(data[name], dtype=np.float64)

    config = _config_dict(attrs.get("config"))
    if window is None:
        window = config_lookup(config, "eval.window")
        if window is None:
            raise RunLogError("compute_metrics: no window given and the config has no eval.window")
    t0, t1 = (float(w) for w in window)
    if not (np.isfinite(t0) and np.isfinite(t1) and t0 <= t1):
        raise RunLogError(f"compute_metrics: window must be finite with t0 <= t1, got {[t0, t1]}")
    f_max = config_lookup(config, "plant.rotor_thrust_max")
    f_max = DEFAULT_ROTOR_THRUST_MAX if f_max is None else float(f_max)

    t = get("time")
    N = t.shape[0]
    finite_rows = np.ones(N, dtype=bool)
    for name in _USED:
        finite_rows &= np.isfinite(get(name).reshape(N, -1)).all(axis=1)
    sel = (t >= t0 - WINDOW_TOL) & (t <= t1 + WINDOW_TOL) & finite_rows
    count = int(np.count_nonzero(sel))

    tension = get("cables/tension")
    tension = tension[np.isfinite(tension)]
    n = int(get("cables/tension").shape[1])

    out: dict[str, Any] = {
        "status": str(attrs["status"]),
        "status_time": float(attrs["status_time"]),
        "eval_window": [t0, t1],
    }
    if count == 0:
        out |= {
            "payload_position_rmse": [None] * 3,
            "payload_tilt_rmse_deg": None,
            "payload_heading_rmse_deg": None,
            "quadrotor_tilt_rmse_deg": [None] * n,
            "quadrotor_heading_rmse_deg": [None] * n,
            "cable_swing_rms_deg_worst": None,
            "cable_swing_max_deg": None,
        }
    else:
        swing = np.degrees(get("errors/cable_swing")[sel])
        out |= {
            "payload_position_rmse": _floats(_rms(get("errors/payload_position")[sel])),
            "payload_tilt_rmse_deg": float(_rms(np.degrees(get("errors/payload_tilt")[sel]))),
            "payload_heading_rmse_deg": float(_rms(np.degrees(get("errors/payload_heading")[sel]))),
            "quadrotor_tilt_rmse_deg": _floats(_rms(np.degrees(get("errors/quadrotor_tilt")[sel]))),
            "quadrotor_heading_rmse_deg": _floats(_rms(np.degrees(get("errors/quadrotor_heading")[sel]))),
            "cable_swing_rms_deg_worst": float(np.max(_rms(swing))),
            "cable_swing_max_deg": float(np.max(swing)),
        }
    out["min_tension"] = float(np.min(tension)) if tension.size else None
    if count == 0:
        out["max_rotor_saturation_fraction"] = None
    else:
        f = get("quadrotors/rotor_thrust_command")[sel]  # (Nw, n, 4) N
        saturated = (np.abs(f) <= SATURATION_TOL) | (np.abs(f - f_max) <= SATURATION_TOL)
        out["max_rotor_saturation_fraction"] = float(np.max(np.mean(saturated.any(axis=2), axis=0)))
    t_sel = t[sel]
    out["quadrotor_tilt_growth_deg_per_100s"] = envelope_growth(
        t_sel, np.degrees(get("errors/quadrotor_tilt")[sel])
    )
    out["quadrotor_heading_growth_deg_per_100s"] = envelope_growth(
        t_sel, np.degrees(get("errors/quadrotor_heading")[sel])
    )
    out["samples_in_window"] = count
    return out


GROWTH_BIN = 10.0  # s


def envelope_growth(t: np.ndarray, x: np.ndarray, bin_s: float = GROWTH_BIN) -> list[float | None]:
    """Growth of an error over time: the least-squares slope of its envelope (the maximum in each
    ``bin_s`` bin) against the bin centres, in units of x per 100 s; one value per column of x
    (N, n). None (per column) with fewer than three bins. A bounded error gives ~0; the GC tilt
    growth the paper reports on Q2/Q3 would give a clearly positive slope."""
    n = x.shape[1] if x.ndim == 2 else 1
    if t.size == 0:
        return [None] * n
    edges = np.arange(t[0], t[-1] + bin_s, bin_s)
    k = np.clip(((t - t[0]) // bin_s).astype(int), 0, len(edges) - 1)
    used = np.unique(k)
    if used.size < 3:
        return [None] * n
    env = np.array([np.max(x[k == b], axis=0) for b in used]).reshape(used.size, n)
    centres = t[0] + (used + 0.5) * bin_s
    A = np.vstack([centres - centres.mean(), np.ones_like(centres)]).T
    slope = np.linalg.lstsq(A, env, rcond=None)[0][0]
    return [float(v) * 100.0 for v in slope]
