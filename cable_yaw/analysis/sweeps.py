"""`cable-yaw sweep-report MULTIRUN_DIR`: one row per job of a Hydra multirun (its overrides, its
status, every metric), as CSV and Markdown, with plots of metrics over the swept parameters and
a map of where runs diverged. Works on a partly finished sweep; a corrupt or half-written job is
reported as broken and the report goes on.
"""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from cable_yaw.analysis import optuna_report
from cable_yaw.analysis.metrics import compute_metrics
from cable_yaw.io.atomic import write_text_atomic
from cable_yaw.io.runlog import RunLogError, load_run, yaml_load
from cable_yaw.io.schema import RESULT_STATUSES

# metrics plotted by default: the paper's key quantities (Q2/Q3 are the inner quadrotors)
PLOTTED = (
    "payload_position_rmse[2]",
    "quadrotor_tilt_rmse_deg[1]",
    "quadrotor_tilt_rmse_deg[2]",
    "quadrotor_tilt_growth_deg_per_100s[1]",
    "quadrotor_heading_rmse_deg[1]",
    "cable_swing_rms_deg_worst",
)
SKIP_KEYS = ("hydra.", "+experiment", "experiment")
SWEEP_FOLDER = (
    "a sweep folder (hydra.sweep.dir of `cable-yaw run -m`) holds multirun.yaml and one folder per job"
    " (0, 1, ...), each with .hydra/overrides.yaml, run.h5 and metrics.json"
)


def _parse_value(text: str) -> Any:
    try:
        return yaml_load(text)
    except Exception:  # noqa: BLE001 - keep the raw text of an unparsable value
        return text


def _job_overrides(job: Path) -> dict[str, Any]:
    f = job / ".hydra" / "overrides.yaml"
    items = yaml_load(f.read_text()) if f.exists() else []
    out = {}
    for item in items or []:
        key, _, value = str(item).partition("=")
        if not key.startswith(SKIP_KEYS):
            out[key.lstrip("+~")] = _parse_value(value)
    return out


def _flatten(metrics: dict) -> dict[str, Any]:
    out = {}
    for k, v in metrics.items():
        if isinstance(v, list) and k != "eval_window":
            for i, x in enumerate(v):
                out[f"{k}[{i}]"] = x
        elif k != "eval_window":
            out[k] = v
    return out


def job_row(job: Path) -> dict[str, Any]:
    """The row of one job directory: ``job``, its overrides, ``status``, ``reason`` and metrics."""
    row: dict[str, Any] = {"job": job.name}
    try:
        row |= _job_overrides(job)
    except Exception as exc:  # noqa: BLE001
        return row | {"status": "broken", "reason": f".hydra/overrides.yaml unreadable: {exc}"}
    metrics_file, log_file = job / "metrics.json", job / "run.h5"
    try:
        metrics = json.loads(metrics_file.read_text()) if metrics_file.exists() else None
    except (OSError, json.JSONDecodeError) as exc:
        return row | {"status": "broken", "reason": f"metrics.json unreadable: {' '.join(str(exc).split())}"}
    if metrics is not None and metrics.get("status") == "error":
        return row | {"status": "error", "reason": metrics.get("status_reason", "")}
    if not log_file.exists():
        return row | {"status": "pending" if metrics is None else "broken", "reason": "no run.h5"}
    try:
        log = load_run(log_file)
        if metrics is None:  # the log is complete but the job died before metrics.json
            metrics = compute_metrics(log)
    except RunLogError as exc:
        return row | {"status": "broken", "reason": str(exc)}
    reason = log.attrs.get("status_reason", "")
    return row | {"status": metrics["status"], "reason": reason} | _flatten(metrics)


def collect(multirun_dir: str | Path) -> pd.DataFrame:
    """One row per job folder (folders holding a .hydra record or a run), sorted by job number."""
    root = Path(multirun_dir)
    if not root.is_dir():
        raise FileNotFoundError(f"sweep-report: {root} is not a directory")
    jobs = [d for d in root.iterdir() if d.is_dir() and ((d / ".hydra").is_dir() or (d / "run.h5").exists())]
    jobs.sort(key=lambda d: (0, int(d.name)) if d.name.isdigit() else (1, d.name))
    return pd.DataFrame([job_row(j) for j in jobs])


def swept_parameters(df: pd.DataFrame) -> list[str]:
    """Override keys that take more than one value in the sweep (controller excluded)."""
    metric_like = {
        "job",
        "status",
        "reason",
        "status_time",
        "status_reason",
        "wall_time_s",
        "samples_in_window",
    }
    keys = []
    for c in df.columns:
        if c in metric_like or c == "controller" or "[" in c or c.endswith(("_deg", "_fraction", "_tension")):
            continue
        if c in _METRIC_NAMES:
            continue
        if df[c].astype(str).nunique() > 1:
            keys.append(c)
    return keys


_METRIC_NAMES = {
    "payload_tilt_rmse_deg", "payload_heading_rmse_deg", "cable_swing_rms_deg_worst", "cable_swing_max_deg",
    "min_tension", "max_rotor_saturation_fraction",
}  # fmt: skip


def to_markdown(df: pd.DataFrame, float_digits: int = 4) -> str:
    def cell(v: Any) -> str:
        if v is None or (isinstance(v, float) and math.isnan(v)):
            return "—"
        if isinstance(v, float):
            return f"{v:.{float_digits}g}"
        return str(v).replace("|", "\\|")

    cols = list(df.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, r in df.iterrows():
        lines.append("| " + " | ".join(cell(r[c]) for c in cols) + " |")
    return "\n".join(lines) + "\n"


def _numeric(series: pd.Series) -> pd.Series:
    return pd.to_numeric(series, errors="coerce")


def plot_metric(df: pd.DataFrame, metric: str, params: list[str], out: Path) -> list[Path]:
    """Line plot over one swept parameter, or heat maps over two, per controller. With more swept
    parameters the first two are used and the others are aggregated by their median (stated in
    the title)."""
    from cable_yaw.analysis.plots import new_figure, save_figure

    if metric not in df.columns or not params:
        return []
    ctrls = sorted(df["controller"].astype(str).unique()) if "controller" in df.columns else ["all"]
    data = df.assign(_m=_numeric(df[metric]))
    extra = f" (median over {', '.join(params[2:])})" if len(params) > 2 else ""
    if len(params) == 1:
        fig = new_figure((6.4, 4.0))
        ax = fig.add_subplot(1, 1, 1)
        p = params[0]
        numeric = pd.to_numeric(data[p], errors="coerce").notna().all()
        # a group swept by name (disturbance=paper,none) is drawn over its options, in order
        levels = None if numeric else sorted(data[p].astype(str).unique())
        for c in ctrls:
            sub = data if c == "all" else data[data["controller"].astype(str) == c]
            if numeric:
                g = sub.groupby(pd.to_numeric(sub[p]))["_m"].median().sort_index()
                ax.plot(g.index.astype(float), g.values, marker="o", label=c.upper())
            else:
                g = sub.groupby(sub[p].astype(str))["_m"].median().reindex(levels)
                ax.plot(range(len(levels)), g.values, marker="o", label=c.upper())
        if levels is not None:
            ax.set_xticks(range(len(levels)), levels)
        ax.set_xlabel(p)
        ax.set_ylabel(metric)
        ax.legend()
        ax.set_title(metric + extra)
    else:
        p, q = params[0], params[1]
        fig = new_figure((5.0 * len(ctrls), 4.2))
        finite = data["_m"][np.isfinite(data["_m"])]
        vmin, vmax = (finite.min(), finite.max()) if len(finite) else (None, None)  # one scale for all
        for k, c in enumerate(ctrls):
            ax = fig.add_subplot(1, len(ctrls), k + 1)
            sub = data if c == "all" else data[data["controller"].astype(str) == c]
            grid = sub.pivot_table(index=q, columns=p, values="_m", aggfunc="median")
            with warnings.catch_warnings():  # a one-cell-wide grid (a partial sweep) is still drawn
                warnings.simplefilter("ignore", UserWarning)
                im = ax.imshow(
                    grid.values, origin="lower", aspect="auto", cmap="viridis", vmin=vmin, vmax=vmax
                )
            ax.set_xticks(
                range(grid.shape[1]), [f"{v:g}" if isinstance(v, float) else v for v in grid.columns]
            )
            ax.set_yticks(range(grid.shape[0]), [f"{v:g}" if isinstance(v, float) else v for v in grid.index])
            ax.set_xlabel(p)
            ax.set_ylabel(q)
            ax.set_title(f"{c.upper()}: {metric}{extra}", fontsize=9)
            fig.colorbar(im, ax=ax)
    return save_figure(fig, out / f"metric_{metric.replace('[', '_').replace(']', '')}", formats=("png",))


def plot_divergence_map(df: pd.DataFrame, params: list[str], out: Path) -> list[Path]:
    """Where runs diverged: the fraction of completed runs (1 = all completed) per cell."""
    from cable_yaw.analysis.plots import new_figure, save_figure

    if not params or "status" not in df.columns:
        return []
    ctrls = sorted(df["controller"].astype(str).unique()) if "controller" in df.columns else ["all"]
    data = df.assign(_ok=(df["status"] == "completed").astype(float))
    p = params[0]
    q = params[1] if len(params) > 1 else None
    fig = new_figure((5.0 * len(ctrls), 4.2))
    for k, c in enumerate(ctrls):
        ax = fig.add_subplot(1, len(ctrls), k + 1)
        sub = data if c == "all" else data[data["controller"].astype(str) == c]
        if q is None:
            g = sub.groupby(p)["_ok"].mean().sort_index()
            ax.bar(
                [f"{v:g}" if isinstance(v, float) else str(v) for v in g.index], g.values, color="tab:green"
            )
            ax.set_ylim(0, 1)
            ax.set_ylabel("fraction completed")
        else:
            grid = sub.pivot_table(index=q, columns=p, values="_ok", aggfunc="mean")
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)
                im = ax.imshow(grid.values, origin="lower", aspect="auto", cmap="RdYlGn", vmin=0, vmax=1)
            ax.set_xticks(
                range(grid.shape[1]), [f"{v:g}" if isinstance(v, float) else v for v in grid.columns]
            )
            ax.set_yticks(range(grid.shape[0]), [f"{v:g}" if isinstance(v, float) else v for v in grid.index])
            ax.set_ylabel(q)
            fig.colorbar(im, ax=ax, label="fraction completed")
        ax.set_xlabel(p)
        ax.set_title(f"{c.upper()}: runs that completed", fontsize=9)
    return save_figure(fig, out / "divergence_map", formats=("png",))


def sweep_report(multirun_dir: str | Path, out: str | Path | None = None) -> tuple[pd.DataFrame, list[Path]]:
    """Write ``report/sweep.csv``, ``report/sweep.md`` and the plots; returns the table and paths."""
    df = collect(multirun_dir)
    out = Path(out) if out is not None else Path(multirun_dir) / "report"
    out.mkdir(parents=True, exist_ok=True)
    paths = [write_text_atomic(out / "sweep.csv", df.to_csv(index=False))]
    params = swept_parameters(df) if len(df) else []
    counts = df["status"].value_counts().to_dict() if len(df) else {}
    summary = ", ".join(f"{v} {k}" for k, v in counts.items())
    head = [f"# Sweep report: {Path(multirun_dir)}", "", f"{len(df)} jobs: {summary}", ""]
    head += [f"Swept: {', '.join(params) or '—'}", ""]
    study = optuna_report.has_study(multirun_dir)  # a tuning study: its trials are not a grid
    if study:
        lines, study_paths = optuna_report.optuna_report(multirun_dir, out)
        head += lines
        paths += study_paths
    paths.append(write_text_atomic(out / "sweep.md", "\n".join(head) + "\n" + to_markdown(df)))
    ok = df[df["status"].isin(RESULT_STATUSES)] if len(df) else df  # an interrupted job is no result
    params = swept_parameters(ok) if len(ok) else []  # plot over what the finished jobs cover
    if len(ok) and params and not study:
        for metric in PLOTTED:
            paths += plot_metric(ok, metric, params, out)
        paths += plot_divergence_map(ok, params, out)
    return df, paths


__all__ = ["collect", "job_row", "plot_divergence_map", "plot_metric", "sweep_report", "swept_parameters"]
