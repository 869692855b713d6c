"""Analysis of logged runs: the metrics of ``docs/MODEL.md`` §13."""

from cable_yaw.analysis.errors import compute_errors
from cable_yaw.analysis.metrics import compute_metrics

__all__ = ["compute_errors", "compute_metrics"]
