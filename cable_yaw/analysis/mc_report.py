"""`cable-yaw mc-report DIR`: what a Monte Carlo campaign (``+experiment=monte_carlo``) says.

Per condition (the sweep's jobs before the samples were added, e.g. ``controller=gc``): the
success probability (a run that completed, over the runs that are results: completed or diverged)
with its Wilson 95 % interval, box plots of the Table 5/6 metrics over the completed runs, and the
divergence-time distribution (the fraction of runs diverged by t, an ECDF). For every pair of
conditions that differ only in ``controller=gc`` / ``controller=dygc``, the paired difference
GC - DYGC per sample on common random numbers: for each metric over the samples where both runs
completed, the mean with its t 95 % interval and the exact sign test; for success, the discordant
samples and their exact (McNemar) sign test. Written into ``DIR/mc_report/`` (atomically):
``report.md``, ``report.json``, ``runs.csv`` and PNG figures. A partly finished campaign is
reported on what has finished, and the report says how many jobs are missing.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from cable_yaw.analysis.statistics import ecdf, sign_test, t_interval, wilson_interval
from cable_yaw.analysis.sweeps import job_row
from cable_yaw.analysis.tables import table_rows
from cable_yaw.io.atomic import write_json_atomic, write_text_atomic
from cable_yaw.io.schema import RESULT_STATUSES
from cable_yaw.monte_carlo import MANIFEST

PAIR = ("gc", "dygc")  # the paired difference is PAIR[0] - PAIR[1]


class NotACampaign(ValueError):
    """The folder holds no Monte Carlo campaign (one line)."""


def metric_columns(df: pd.DataFrame) -> list[tuple[str, str]]:
    """(column, label) of the Table 5/6 metrics (analysis/tables.table_rows) present in the rows."""
    n = sum(1 for c in df.columns if c.startswith("quadrotor_tilt_rmse_deg["))
    out = []
    for r in table_rows(max(n, 1)):
        col = r.metric if r.index is None else f"{r.metric}[{r.index}]"
        if col in df.columns:
            name, _, unit = r.section.partition(" [")  # "Payload position RMSE [m]" -> ... X [m]
            out.append((col, f"{name} {r.component}" + (f" [{unit.split(']')[0]}]" if unit else "")))
    return out


def _condition_labels(conditions: list[list[str]]) -> list[str]:
    """Each condition by the overrides in which it differs from the others (``all`` if none)."""
    sets = [set(c) for c in conditions]
    common = set.intersection(*sets) if sets else set()
    return [" ".join(o for o in c if o not in common) or "all" for c in conditions]


def load_campaign(sweep_dir: str | Path) -> tuple[dict[str, Any], pd.DataFrame]:
    """The campaign's manifest and one row per job of it (``sample``, ``condition``, ``status``,
    the metrics: :func:`~cable_yaw.analysis.sweeps.job_row`; a job not started yet has status
    ``pending``). Job folders the manifest does not list (a campaign re-run with a smaller N) are
    left out."""
    root = Path(sweep_dir)
    try:
        manifest = json.loads((root / MANIFEST).read_text(encoding="utf-8"))
        jobs = {str(j): (int(k), int(c)) for j, (k, c) in manifest["jobs"].items()}
        conditions = [list(c) for c in manifest["conditions"]]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise NotACampaign(
            f"{root}: no readable {MANIFEST} ({' '.join(str(exc).split())}): not a Monte Carlo campaign"
            " (cable-yaw run -m +experiment=monte_carlo)"
        ) from None
    labels = _condition_labels(conditions)
    out = []
    for job, (k, c) in sorted(jobs.items(), key=lambda kv: int(kv[0])):
        folder = root / job  # hydra.sweep.subdir = ${hydra.job.num}
        row = job_row(folder) if folder.is_dir() else {"status": "pending", "reason": "not run yet"}
        out.append({"job": int(job), "sample": k, "condition": labels[c]} | row | {"job": int(job)})
    return manifest, pd.DataFrame(out)


def _finite(series: pd.Series) -> np.ndarray:
    a = pd.to_numeric(series, errors="coerce").to_numpy(dtype=float)
    return a[np.isfinite(a)]


def condition_summary(df: pd.DataFrame, metrics: list[tuple[str, str]]) -> dict[str, Any]:
    """Counts, success probability (Wilson 95 %), divergence times and metric statistics of the
    rows of one condition."""
    status = df["status"].astype(str)
    results = status.isin(RESULT_STATUSES)
    n, k = int(results.sum()), int((status == "completed").sum())
    lo, hi = wilson_interval(k, n)
    done = df[status == "completed"]
    stats = {}
    for col, label in metrics:
        x = _finite(done[col]) if col in done else np.array([])
        stats[col] = {
            "label": label,
            "n": int(x.size),
            **(
                {
                    "mean": float(np.mean(x)),
                    "median": float(np.median(x)),
                    "q05": float(np.quantile(x, 0.05)),
                    "q95": float(np.quantile(x, 0.95)),
                }
                if x.size
                else {}
            ),
        }
    div = df[status == "diverged"]
    return {
        "jobs": int(len(df)),
        "results": n,
        "completed": k,
        "diverged": int((status == "diverged").sum()),
        "not_results": {s: int(v) for s, v in status[~results].value_counts().items()},
        "success_probability": k / n if n else None,
        "success_wilson95": [lo, hi] if n else None,
        "divergence_times": sorted(float(t) for t in _finite(div["status_time"])) if len(div) else [],
        "metrics": stats,
    }


def _pairs(manifest: dict[str, Any], labels: list[str]) -> list[tuple[str, str]]:
    """(GC condition, DYGC condition) label pairs: conditions equal but for controller=gc/dygc."""

    def split(cond: list[str]) -> tuple[str | None, tuple[str, ...]]:
        ctrl = next(
            (o.partition("=")[2] for o in cond if o.partition("=")[0].lstrip("+") == "controller"), None
        )
        return ctrl, tuple(sorted(o for o in cond if o.partition("=")[0].lstrip("+") != "controller"))

    parts = [split(c) for c in manifest["conditions"]]
    out = []
    for i, (ci, rest_i) in enumerate(parts):
        for j, (cj, rest_j) in enumerate(parts):
            if (ci, cj) == PAIR and rest_i == rest_j:
                out.append((labels[i], labels[j]))
    return out


def paired_summary(df: pd.DataFrame, a: str, b: str, metrics: list[tuple[str, str]]) -> dict[str, Any]:
    """Paired difference a - b per sample (common random numbers): success and every metric."""
    sa = df[df["condition"] == a].set_index("sample")
    sb = df[df["condition"] == b].set_index("sample")
    both = sa.index.intersection(sb.index)
    sa, sb = sa.loc[both], sb.loc[both]
    res = sa["status"].isin(RESULT_STATUSES) & sb["status"].isin(RESULT_STATUSES)
    ok_a, ok_b = (sa["status"] == "completed")[res], (sb["status"] == "completed")[res]
    only_a, only_b = int((ok_a & ~ok_b).sum()), int((~ok_a & ok_b).sum())
    _, _, p_mcnemar = sign_test([1.0] * only_a + [-1.0] * only_b)
    both_ok = res & (sa["status"] == "completed") & (sb["status"] == "completed")
    out_metrics = {}
    for col, label in metrics:
        if col not in sa or col not in sb:
            continue
        d = pd.to_numeric(sa.loc[both_ok, col], errors="coerce") - pd.to_numeric(
            sb.loc[both_ok, col], errors="coerce"
        )
        d = d[np.isfinite(d)].to_numpy(dtype=float)
        mean, lo, hi = t_interval(d)
        pos, neg, p = sign_test(d)
        out_metrics[col] = {
            "label": label,
            "n": int(d.size),
            "mean": mean,
            "t95": [lo, hi],
            "positive": pos,
            "negative": neg,
            "sign_test_p": p,
            "differences": d.tolist(),
        }
    return {
        "a": a,
        "b": b,
        "samples": int(res.sum()),
        "success": {
            "both": int((ok_a & ok_b).sum()),
            "only_a": only_a,
            "only_b": only_b,
            "neither": int((~ok_a & ~ok_b).sum()),
            "mcnemar_exact_p": p_mcnemar,
        },
        "metrics": out_metrics,
    }


def _num(v: Any, digits: int = 4) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "—"
    return f"{v:.{digits}g}" if isinstance(v, float) else str(v)


def _markdown(sweep_dir: Path, summary: dict[str, Any]) -> str:
    s = summary
    lines = [f"# Monte Carlo report: {sweep_dir}", ""]
    spec = s["spec"]
    lines += [
        f"Seed {spec['seed']}, {spec['samples']} samples x {len(s['conditions'])} conditions"
        f" = {s['expected_jobs']} jobs; {s['result_jobs']} are results (completed or diverged).",
        "",
    ]
    if s["partial"]:
        lines += [
            f"**Partial campaign**: {s['expected_jobs'] - s['result_jobs']} of {s['expected_jobs']} jobs"
            " have no result yet (pending, interrupted, failed or broken); the figures below cover the"
            " finished ones only.",
            "",
        ]
    draws = (
        ", ".join(
            f"`{k}` ~ {v['dist']}({', '.join(f'{a}={b}' for a, b in v.items() if a != 'dist')})"
            for k, v in spec["draws"].items()
        )
        or "—"
    )
    lines += [f"Drawn: {draws}. Seeded: {', '.join(f'`{k}`' for k in spec['seeds']) or '—'}.", ""]
    lines += ["## Success probability (completed / results, Wilson 95 % interval)", ""]
    lines += [
        "| condition | results | completed | diverged | other | P(success) | 95 % interval |",
        "|---|---|---|---|---|---|---|",
    ]
    for label, c in s["per_condition"].items():
        other = ", ".join(f"{v} {k}" for k, v in c["not_results"].items()) or "0"
        ci = c["success_wilson95"]
        lines.append(
            f"| {label} | {c['results']} | {c['completed']} | {c['diverged']} | {other} |"
            f" {_num(c['success_probability'])} | {f'[{ci[0]:.3f}, {ci[1]:.3f}]' if ci else '—'} |"
        )
    lines += ["", "Divergence times: `divergence_ecdf.png` (fraction of runs diverged by t).", ""]
    lines += ["## Metrics over the completed runs (median [5 %, 95 %]); `metrics_box.png`", ""]
    labels = list(s["per_condition"])
    lines += ["| metric | " + " | ".join(labels) + " |", "|---|" + "---|" * len(labels)]
    for col, label in s["metric_columns"]:
        cells = []
        for cond in labels:
            m = s["per_condition"][cond]["metrics"].get(col, {})
            cells.append(
                f"{_num(m['median'])} [{_num(m['q05'])}, {_num(m['q95'])}] (n={m['n']})"
                if m.get("n")
                else "—"
            )
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    for pair in s["paired"]:
        lines += ["", f"## Paired difference ({pair['a']}) - ({pair['b']}), common random numbers", ""]
        su = pair["success"]
        lines += [
            f"{pair['samples']} samples with both results: both completed {su['both']}, only"
            f" ({pair['a']}) {su['only_a']}, only ({pair['b']}) {su['only_b']}, neither {su['neither']};"
            f" exact McNemar (sign) test of the discordant samples p = {_num(su['mcnemar_exact_p'], 3)}.",
            "",
        ]
        lines += ["Over the samples where both completed; `paired_differences.png`.", ""]
        lines += [
            "| metric | n | mean difference | t 95 % interval | > 0 | < 0 | sign test p |",
            "|---|---|---|---|---|---|---|",
        ]
        for m in pair["metrics"].values():
            lines.append(
                f"| {m['label']} | {m['n']} | {_num(m['mean'])} |"
                f" [{_num(m['t95'][0])}, {_num(m['t95'][1])}] | {m['positive']} | {m['negative']} |"
                f" {_num(m['sign_test_p'], 3)} |"
            )
    return "\n".join(lines) + "\n"


def _grid(count: int) -> tuple[int, int]:
    cols = min(4, max(1, count))
    return -(-count // cols), cols


def plot_metrics(df: pd.DataFrame, metrics: list[tuple[str, str]], out: Path) -> list[Path]:
    """Box plots of every metric over the completed runs, one box per condition."""
    from cable_yaw.analysis.plots import new_figure, save_figure

    done = df[df["status"] == "completed"]
    conds = list(dict.fromkeys(df["condition"]))
    if not len(done) or not metrics:
        return []
    rows, cols = _grid(len(metrics))
    fig = new_figure((3.2 * cols, 2.6 * rows))
    for i, (col, label) in enumerate(metrics):
        ax = fig.add_subplot(rows, cols, i + 1)
        data = [_finite(done.loc[done["condition"] == c, col]) for c in conds]
        ax.boxplot([d if d.size else [np.nan] for d in data], tick_labels=[c[:18] for c in conds])
        ax.set_title(label, fontsize=8)
        ax.tick_params(labelsize=7)
    return save_figure(fig, out / "metrics_box", formats=("png",))


def plot_divergence(df: pd.DataFrame, out: Path, t_max: float | None) -> list[Path]:
    """The fraction of each condition's results diverged by t (an ECDF scaled by the diverged share)."""
    from cable_yaw.analysis.plots import new_figure, save_figure

    fig = new_figure((6.4, 4.0))
    ax = fig.add_subplot(1, 1, 1)
    for c in dict.fromkeys(df["condition"]):
        sub = df[df["condition"] == c]
        n = int(sub["status"].isin(RESULT_STATUSES).sum())
        t, f = ecdf(_finite(sub.loc[sub["status"] == "diverged", "status_time"]))
        if n == 0:
            continue
        scale = t.size / n
        xs = np.concatenate([[t[0] if t.size else 0.0], t, [t_max if t_max else (t[-1] if t.size else 1.0)]])
        ys = np.concatenate([[0.0], f * scale, [scale]])
        ax.step(xs, ys, where="post", label=f"{c} ({t.size}/{n})")
    ax.set_xlabel("t (s after the yaw switch)")
    ax.set_ylabel("fraction of runs diverged by t")
    ax.set_ylim(0, 1)
    ax.legend(fontsize=8)
    return save_figure(fig, out / "divergence_ecdf", formats=("png",))


def plot_paired(paired: list[dict[str, Any]], out: Path) -> list[Path]:
    """Box plots of the paired differences per metric, one box per pair."""
    from cable_yaw.analysis.plots import new_figure, save_figure

    if not paired or not paired[0]["metrics"]:
        return []
    cols_ = list(paired[0]["metrics"])
    rows, cols = _grid(len(cols_))
    fig = new_figure((3.2 * cols, 2.6 * rows))
    for i, col in enumerate(cols_):
        ax = fig.add_subplot(rows, cols, i + 1)
        data = [np.asarray(p["metrics"][col]["differences"]) for p in paired]
        ax.boxplot(
            [d if d.size else [np.nan] for d in data], tick_labels=[f"{k + 1}" for k in range(len(paired))]
        )
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_title(f"{paired[0]['metrics'][col]['label']}: GC - DYGC", fontsize=8)
        ax.tick_params(labelsize=7)
    return save_figure(fig, out / "paired_differences", formats=("png",))


def mc_report(sweep_dir: str | Path, out: str | Path | None = None) -> tuple[dict[str, Any], list[Path]]:
    """Write the report of a campaign folder into ``out`` (default ``DIR/mc_report``); returns the
    summary (what report.json holds) and the paths written. Raises :class:`NotACampaign`."""
    root = Path(sweep_dir)
    manifest, df = load_campaign(root)
    out = Path(out) if out is not None else root / "mc_report"
    out.mkdir(parents=True, exist_ok=True)
    metrics = metric_columns(df)
    labels = list(dict.fromkeys(_condition_labels(manifest["conditions"])))
    per = {c: condition_summary(df[df["condition"] == c], metrics) for c in labels}
    paired = [
        paired_summary(df, a, b, metrics)
        for a, b in _pairs(manifest, _condition_labels(manifest["conditions"]))
    ]
    n_results = int(df["status"].isin(RESULT_STATUSES).sum())
    summary = {
        "sweep_dir": str(root),
        "spec": manifest["spec"],
        "conditions": labels,
        "expected_jobs": int(len(df)),
        "result_jobs": n_results,
        "partial": n_results < len(df),
        "metric_columns": metrics,
        "per_condition": per,
        "paired": paired,
    }
    paths = [write_text_atomic(out / "runs.csv", df.to_csv(index=False))]
    paths.append(write_json_atomic(out / "report.json", summary))
    paths.append(write_text_atomic(out / "report.md", _markdown(root, summary)))
    t_end = _finite(df["status_time"]).max(initial=-math.inf) if "status_time" in df else -math.inf
    paths += plot_metrics(df, metrics, out)
    paths += plot_divergence(df, out, float(t_end) if np.isfinite(t_end) else None)
    paths += plot_paired(paired, out)
    return summary, paths


__all__ = ["NotACampaign", "load_campaign", "mc_report", "paired_summary", "condition_summary"]
