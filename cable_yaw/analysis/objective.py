"""The objective of a tuning trial: values read from a run's metrics (``metrics.json``, §13).

A completed run's objective is the named metric. A diverged run gets a large finite penalty P plus
a term that rewards the time it survived, so that the optimiser can still rank diverging gain sets:

    J = P + P (t_end - t_div) / t_end,    t_div clipped to [0, t_end]

(t_div: ``status_time``, s after the yaw switch; t_end: the end of the evaluation window), i.e.
J = 2P for a run that diverged at the yaw switch (or before it) and J -> P for one that held to the
end. P must exceed any value a completed run can have (tilt and heading errors are below 180 deg).

Metric names: a key of the metrics (``payload_heading_rmse_deg``; an element of a list as
``quadrotor_tilt_rmse_deg[1]``) or one of :data:`DERIVED`, the worst of the inner quadrotors Q2/Q3
(indices 1 and 2; the quadrotors whose tilt grows under GC in the paper).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from typing import Any

#: name -> (metrics key, quadrotor indices whose worst value is taken)
DERIVED = {
    "inner_tilt_rmse_deg": ("quadrotor_tilt_rmse_deg", (1, 2)),
    "inner_heading_rmse_deg": ("quadrotor_heading_rmse_deg", (1, 2)),
    "inner_tilt_growth_deg_per_100s": ("quadrotor_tilt_growth_deg_per_100s", (1, 2)),
}
#: keys of compute_metrics that hold a number (or a list of numbers) a run can be ranked by
METRIC_KEYS = (
    "payload_position_rmse", "payload_tilt_rmse_deg", "payload_heading_rmse_deg", "quadrotor_tilt_rmse_deg",
    "quadrotor_heading_rmse_deg", "cable_swing_rms_deg_worst", "cable_swing_max_deg", "min_tension",
    "max_rotor_saturation_fraction", "quadrotor_tilt_growth_deg_per_100s",
    "quadrotor_heading_growth_deg_per_100s",
)  # fmt: skip
_ITEM = re.compile(r"([a-z0-9_]+)(?:\[(\d+)\])?")
DEFAULT_PENALTY = 1000.0


class ObjectiveError(ValueError):
    """A metric the objective names does not exist, or a run has no value for it."""


def check_metric_name(name: str) -> None:
    """Refuse a metric name that no run has (one line naming the allowed names)."""
    m = _ITEM.fullmatch(str(name))
    if name in DERIVED or (m and m.group(1) in METRIC_KEYS):
        return
    raise ObjectiveError(
        f"objective metric {name!r}: no such metric; use one of {', '.join(DERIVED)}"
        f" or a metrics key ({', '.join(METRIC_KEYS)}; list elements as KEY[i])"
    )


def metric_value(metrics: Mapping[str, Any], name: str) -> float:
    """The value of metric ``name`` (see the module docstring) in a run's metrics dict."""
    check_metric_name(name)
    if name in DERIVED:
        key, idx = DERIVED[name]
        values = [metrics.get(key, [None] * 3)[i] for i in idx]
    else:
        key, i = _ITEM.fullmatch(name).groups()
        v = metrics.get(key)
        values = [v[int(i)] if isinstance(v, list) and i is not None and int(i) < len(v) else v]
    if any(not isinstance(v, int | float) or not math.isfinite(v) for v in values):
        raise ObjectiveError(f"the run has no finite value of {name} ({values})")
    return float(max(values))


def diverged_penalty(status_time: float, t_end: float, penalty: float) -> float:
    """P + P (t_end - t_div) / t_end with t_div clipped to [0, t_end] (module docstring)."""
    if t_end <= 0.0:  # an empty window: nothing survived in it
        return 2.0 * penalty
    t_div = min(max(float(status_time), 0.0), float(t_end))
    return penalty + penalty * (t_end - t_div) / t_end


def objective_values(metrics: Mapping[str, Any], names: Sequence[str], penalty: float) -> list[float]:
    """One value per objective metric: the metric of a completed run, the divergence penalty of a
    diverged one (every objective alike). Raises ObjectiveError for another status (an error, an
    interrupted run: no result)."""
    status = metrics.get("status")
    if status == "diverged":
        t_end = float(metrics["eval_window"][1])
        return [diverged_penalty(metrics["status_time"], t_end, penalty)] * len(names)
    if status != "completed":
        raise ObjectiveError(f"a {status} run has no objective value")
    return [metric_value(metrics, n) for n in names]


__all__ = [
    "DEFAULT_PENALTY", "DERIVED", "METRIC_KEYS", "ObjectiveError", "check_metric_name", "diverged_penalty",
    "metric_value", "objective_values",
]  # fmt: skip
