"""Analysis of logged runs: the metrics of ``docs/MODEL.md`` §13."""

from cable_yaw.analysis.metrics import compute_errors, compute_metrics

__all__ = ["compute_errors", "compute_metrics"]
