"""The robustness study of issue 12: GC and DYGC under delays, sensing noise, model mismatch,
turbulence and downwash, on the slow path and on the fast path at T = 12 s (docs/REPRODUCTION.md §9).

Five Monte Carlo campaigns (experiments/experiment/robustness_*.yaml, 100 samples each, common random
numbers: sample k draws the same payload mass and effect seeds for GC and DYGC, and the same payload
mass in every campaign) and one extra (the wind presets with their mean wind, 20 samples). Each
campaign's conditions are controller x path x level; the zero level of delay, sensing and mismatch
is the downwash campaign's ``downwash=none`` (the nominal loop with the payload mass draw). Beside
(d): the same turbulence at weaker intensities (light already diverges under both controllers). Per
(study, path, level, controller): P(success) with its Wilson 95 % interval and the Q2/Q3 tilt RMSE
(median, IQR) over the completed runs; per (study, path, level): the paired GC - DYGC difference of
P(success) (Newcombe's paired interval) and of the tilt RMSE over the samples where both completed
(t 95 %). Writes ``<root>/summary.{json,csv,md}`` and ``<root>/robustness_<study>.png``;
``--docs`` copies the figures into docs/figures/.

    .venv/bin/python experiments/robustness_study.py --run      # run (or resume) every campaign, then report
    .venv/bin/python experiments/robustness_study.py            # report the campaigns found under --root
    .venv/bin/python experiments/robustness_study.py --run --only delay --samples 50
"""

from __future__ import annotations

import argparse
import json
import math
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from cable_yaw.analysis.mc_report import condition_summary, load_campaign, paired_summary
from cable_yaw.analysis.statistics import paired_difference_interval, sign_test, t_interval
from cable_yaw.io.atomic import write_json_atomic, write_text_atomic

ROOT = Path("outputs/robustness")
DOCS_FIGURES = Path(__file__).resolve().parents[1] / "docs" / "figures"
PATHS = (("slow", "slow path"), ("fast_feasible", "fast path, T = 12 s"))
CONTROLLERS = ("gc", "dygc")
TILT = (("quadrotor_tilt_rmse_deg[1]", "Q2"), ("quadrotor_tilt_rmse_deg[2]", "Q3"))
NOMINAL = ("downwash", "downwash=none")  # the campaign and condition of the nominal loop


@dataclass(frozen=True)
class Study:
    """One effect: its campaign (``experiments/experiment/robustness_<campaign>.yaml``), the
    override that varies (``factor``), its levels (override value, label) in order, the zero level
    taken from another campaign (``zero``: label, campaign, its condition's override) and levels
    appended from other campaigns (``tail``, the same form)."""

    name: str
    title: str
    factor: str
    levels: tuple[tuple[str, str], ...]
    zero: tuple[str, str, str] | None = None
    extra: bool = False  # not one of the issue's five effects (reported apart)
    tail: tuple[tuple[str, str, str], ...] = ()

    @property
    def campaign(self) -> str:
        return self.name

    def borrowed(self) -> list[tuple[str, str, str]]:
        """The (label, campaign, override) levels taken from other campaigns."""
        return ([self.zero] if self.zero else []) + list(self.tail)

    def labels(self) -> list[str]:
        own = [label for _, label in self.levels]
        return ([self.zero[0]] if self.zero else []) + own + [label for label, _, _ in self.tail]


STUDIES = (
    Study(
        "delay",
        "(a) command delay [ms] (+-2 ms jitter)",
        "delay.command",
        tuple((f"{d:g}", f"{1000 * d:g}") for d in (0.01, 0.02, 0.03, 0.04, 0.05)),
        zero=("0", *NOMINAL),
    ),
    Study(
        "sensing",
        "(b) sensing grade",
        "sensing",
        (("mocap_imu", "good"), ("typical", "typical"), ("degraded", "degraded"), ("poor", "poor")),
        zero=("perfect", *NOMINAL),
    ),
    Study(
        "mismatch",
        "(c) payload mass and inertia mismatch",
        "mismatch",
        (("mass_inertia_20", "+-20 %"),),
        zero=("none", *NOMINAL),
    ),
    Study(
        "turbulence",
        "(d) Dryden turbulence, no mean wind",
        "wind",
        (("calm", "none (still air)"), ("light", "light"), ("moderate", "moderate"), ("severe", "severe")),
    ),
    Study("downwash", "(e) rotor downwash on the rod", "downwash", (("none", "off"), ("momentum", "on"))),
    Study(
        "turbulence_weak",
        "beside (d): Dryden turbulence below light, W20 [m/s], no mean wind",
        "wind.w20",
        (("2.0", "2"), ("4.0", "4"), ("6.0", "6")),
        zero=("0 (still air)", "turbulence", "wind=calm"),
        extra=True,
        tail=(("7.72 (light)", "turbulence", "wind=light"),),
    ),
    Study(
        "mean_wind",
        "extra: the wind presets with their mean wind (step at t = 0)",
        "wind",
        (("light", "light"), ("moderate", "moderate"), ("severe", "severe")),
        extra=True,
    ),
)
BY_NAME = {s.name: s for s in STUDIES}
DOC_STUDIES = (
    "delay",
    "sensing",
    "mismatch",
    "turbulence",
    "turbulence_weak",
    "downwash",
)  # figures in the doc


def campaign_command(study: Study, root: Path, samples: int | None = None) -> list[str]:
    """The campaign's command line (joblib, 2 workers, 16 jobs per task; summary logs)."""
    cmd = [
        str(Path(sys.executable).with_name("cable-yaw")),
        "run",
        "-m",
        f"+experiment=robustness_{study.campaign}",
        "hydra/launcher=joblib",
        "hydra.launcher.n_jobs=2",
        "hydra.launcher.batch_size=16",
        f"hydra.sweep.dir={root / 'campaigns' / study.campaign}",
    ]
    return cmd + ([f"hydra.sweeper.mc.samples={samples}"] if samples else [])


def run_campaigns(studies: list[Study], root: Path, samples: int | None = None) -> None:
    """Run (or resume: finished jobs of the same commit are skipped) each study's campaign, after
    the campaigns it borrows levels from."""
    names = list(
        dict.fromkeys([c for s in studies for _, c, _ in s.borrowed()] + [s.campaign for s in studies])
    )
    logs = root / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    for name in names:
        with (logs / f"{name}.out").open("w") as out, (logs / f"{name}.err").open("w") as err:
            subprocess.run(campaign_command(BY_NAME[name], root, samples), stdout=out, stderr=err, check=True)


def _value(override: str, key: str) -> str | None:
    k, _, v = override.partition("=")
    return v if k.lstrip("+") == key else None


def campaign_rows(sweep_dir: Path) -> pd.DataFrame:
    """One row per job of a campaign (:func:`~cable_yaw.analysis.mc_report.load_campaign`) with
    its condition's overrides split out: ``controller``, ``traj`` and every other override as a
    column of its own (``delay.command``, ``wind``, ...)."""
    manifest, df = load_campaign(sweep_dir)
    conds = [
        {o.partition("=")[0].lstrip("+"): o.partition("=")[2] for o in c if "=" in o}
        for c in manifest["conditions"]
    ]
    index = [manifest["jobs"][str(j)][1] for j in df["job"]]
    extra = pd.DataFrame([conds[c] for c in index], index=df.index)
    return pd.concat([df.drop(columns=[c for c in extra.columns if c in df.columns]), extra], axis=1)


def _select(rows: pd.DataFrame, key: str, value: str) -> pd.DataFrame:
    if key not in rows:
        return rows.iloc[0:0]
    col = rows[key].astype(str)
    try:  # numeric levels compare as numbers (0.01 == 1e-2)
        return rows[np.isclose(pd.to_numeric(col, errors="raise").to_numpy(float), float(value))]
    except (TypeError, ValueError):
        return rows[col == value]


def _tilt_stats(done: pd.DataFrame) -> dict[str, Any]:
    out = {}
    for col, q in TILT:
        x = pd.to_numeric(done[col], errors="coerce").to_numpy(float) if col in done else np.array([])
        x = x[np.isfinite(x)]
        q25, q50, q75 = np.quantile(x, [0.25, 0.5, 0.75]) if x.size else (math.nan,) * 3
        out[q] = {"n": int(x.size), "median": float(q50), "q25": float(q25), "q75": float(q75)}
    return out


def cell(rows: pd.DataFrame) -> dict[str, Any]:
    """One (path, level, controller): counts, P(success) with its Wilson interval, the median
    divergence time and the Q2/Q3 tilt RMSE statistics over the completed runs."""
    s = condition_summary(rows, [])
    div = s["divergence_times"]
    return {
        "results": s["results"],
        "completed": s["completed"],
        "diverged": s["diverged"],
        "not_results": sum(s["not_results"].values()),
        "p_success": s["success_probability"],
        "wilson95": s["success_wilson95"],
        "median_divergence_time": float(np.median(div)) if div else None,
        "tilt_rmse_deg": _tilt_stats(rows[rows["status"] == "completed"]),
    }


def paired(gc: pd.DataFrame, dygc: pd.DataFrame) -> dict[str, Any]:
    """Paired GC - DYGC of one (path, level) over the samples both have results of."""
    df = pd.concat([gc.assign(condition="gc"), dygc.assign(condition="dygc")], ignore_index=True)
    p = paired_summary(df, "gc", "dygc", [(col, q) for col, q in TILT])
    s = p["success"]
    d, lo, hi = paired_difference_interval(s["both"], s["only_a"], s["only_b"], s["neither"])
    tilt = {
        TILT[i][1]: {
            k: p["metrics"][col][k] for k in ("n", "mean", "t95", "positive", "negative", "sign_test_p")
        }
        for i, col in enumerate(c for c, _ in TILT)
        if col in p["metrics"]
    }
    return {
        "samples": p["samples"],
        "success": s | {"difference": d, "newcombe95": [lo, hi]},
        "tilt_rmse_deg": tilt,
        "divergence_time_s": paired_divergence(gc, dygc),
    }


def paired_divergence(gc: pd.DataFrame, dygc: pd.DataFrame) -> dict[str, Any]:
    """Divergence time GC - DYGC (s) over the samples where both diverged: median, mean with its t
    95 % interval, and the exact sign test (> 0: DYGC diverged first)."""

    def times(rows: pd.DataFrame) -> pd.Series:
        div = rows[rows["status"] == "diverged"].set_index("sample")
        return pd.to_numeric(div["status_time"], errors="coerce")

    a, b = times(gc), times(dygc)
    both = a.index.intersection(b.index)
    d = (a.loc[both] - b.loc[both]).to_numpy(dtype=float)
    d = d[np.isfinite(d)]
    mean, lo, hi = t_interval(d)
    pos, neg, p = sign_test(d)
    median = float(np.median(d)) if d.size else math.nan
    out = {"n": int(d.size), "median": median, "mean": mean, "t95": [lo, hi]}
    return out | {"positive": pos, "negative": neg, "sign_test_p": p}


def summarize(root: Path, studies: tuple[Study, ...] = STUDIES) -> dict[str, Any]:
    """Every study found under ``root/campaigns`` (a missing campaign is skipped, a partial one
    reported on its results): ``{study: {"title", "levels", "paths": {traj: {level: {"gc", "dygc",
    "paired"}}}}}``."""
    cache: dict[str, pd.DataFrame | None] = {}

    def rows_of(name: str) -> pd.DataFrame | None:
        if name not in cache:
            folder = root / "campaigns" / name
            cache[name] = campaign_rows(folder) if (folder / "mc.json").is_file() else None
        return cache[name]

    out: dict[str, Any] = {}
    for study in studies:
        own = rows_of(study.campaign)
        if own is None:
            continue
        borrowed = {}
        for label, name, override in study.borrowed():
            other = rows_of(name)
            if other is not None:
                key, _, value = override.partition("=")
                borrowed[label] = _select(other, key, value)
        zero = study.zero[0] if study.zero else None
        sources = [(zero, borrowed[zero])] if zero in borrowed else []
        sources += [(label, _select(own, study.factor, value)) for value, label in study.levels]
        sources += [(label, borrowed[label]) for label, _, _ in study.tail if label in borrowed]
        paths: dict[str, Any] = {}
        for traj, _ in PATHS:
            levels = {}
            for label, rows in sources:
                at = rows[rows["traj"].astype(str) == traj]
                by = {c: at[at["controller"].astype(str) == c] for c in CONTROLLERS}
                if all(len(v) == 0 for v in by.values()):
                    continue
                levels[label] = {c: cell(v) for c, v in by.items()} | {"paired": paired(by["gc"], by["dygc"])}
            paths[traj] = levels
        out[study.name] = {
            "title": study.title,
            "extra": study.extra,
            "levels": study.labels(),
            "paths": paths,
        }
    return out


def flat_rows(summary: dict[str, Any]) -> pd.DataFrame:
    """One row per (study, path, level, controller) of :func:`summarize` (the CSV)."""
    rows = []
    for name, st in summary.items():
        for traj, levels in st["paths"].items():
            for level, cells in levels.items():
                pr = cells["paired"]
                for c in CONTROLLERS:
                    x = cells[c]
                    row = {
                        "study": name, "path": traj, "level": level, "controller": c,
                        "results": x["results"], "completed": x["completed"], "diverged": x["diverged"],
                        "p_success": x["p_success"],
                        "wilson_low": (x["wilson95"] or [None, None])[0],
                        "wilson_high": (x["wilson95"] or [None, None])[1],
                        "median_divergence_time_s": x["median_divergence_time"],
                    }  # fmt: skip
                    for q, t in x["tilt_rmse_deg"].items():
                        row |= {f"{q}_tilt_rmse_median_deg": t["median"], f"{q}_tilt_rmse_q25_deg": t["q25"]}
                        row |= {f"{q}_tilt_rmse_q75_deg": t["q75"], f"{q}_tilt_rmse_n": t["n"]}
                    su = pr["success"]
                    row |= {
                        "paired_samples": pr["samples"], "only_gc": su["only_a"], "only_dygc": su["only_b"],
                        "dP_gc_minus_dygc": su["difference"], "dP_low": su["newcombe95"][0],
                        "dP_high": su["newcombe95"][1], "mcnemar_p": su["mcnemar_exact_p"],
                    }  # fmt: skip
                    dv = pr["divergence_time_s"]
                    row |= {
                        "dtdiv_median_s": dv["median"],
                        "dtdiv_n": dv["n"],
                        "dtdiv_sign_p": dv["sign_test_p"],
                    }
                    for q, t in pr["tilt_rmse_deg"].items():
                        row |= {f"d{q}_tilt_mean_deg": t["mean"], f"d{q}_tilt_t95_low": t["t95"][0]}
                        row |= {f"d{q}_tilt_t95_high": t["t95"][1], f"d{q}_tilt_n": t["n"]}
                    rows.append(row)
    return pd.DataFrame(rows)


def _f(v: Any, fmt: str = ".2f") -> str:
    return "—" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, fmt)


def _p(x: dict[str, Any]) -> str:
    if not x["results"]:
        return "—"
    lo, hi = x["wilson95"]
    return f"{x['completed']}/{x['results']} = {x['p_success']:.2f} [{lo:.2f}, {hi:.2f}]"


def _tilt(x: dict[str, Any]) -> str:
    t = x["tilt_rmse_deg"]
    return (
        " / ".join(f"{_f(t[q]['median'])} ({_f(t[q]['q25'])}–{_f(t[q]['q75'])})" for _, q in TILT)
        if t["Q2"]["n"]
        else "—"
    )


def _dtilt(pr: dict[str, Any]) -> str:
    t = pr["tilt_rmse_deg"]
    if not t or not t.get("Q2", {}).get("n"):
        return "—"
    return (
        " / ".join(
            f"{_f(t[q]['mean'], '+.3g')} [{_f(t[q]['t95'][0], '+.3g')}, {_f(t[q]['t95'][1], '+.3g')}]"
            for _, q in TILT
        )
        + f" (n={t['Q2']['n']})"
    )


def _ddiv(t: dict[str, Any]) -> str:
    if not t["n"]:
        return "—"
    return (
        f"{_f(t['median'], '+.1f')} ({t['positive']}+/{t['negative']}-, p={t['sign_test_p']:.2g}, n={t['n']})"
    )


def compact_markdown(summary: dict[str, Any]) -> str:
    """One short table per study (both paths), what docs/REPRODUCTION.md §9 shows: P(success)
    [Wilson 95 %], the paired ΔP [Newcombe 95 %], the Q2/Q3 tilt RMSE medians and the paired Q2 Δtilt
    [t 95 %]."""

    def pci(x: dict[str, Any]) -> str:
        return (
            "—"
            if not x["results"]
            else f"{x['p_success']:.2f} [{x['wilson95'][0]:.2f}, {x['wilson95'][1]:.2f}]"
        )

    def med(x: dict[str, Any]) -> str:
        t = x["tilt_rmse_deg"]
        return "—" if not t["Q2"]["n"] else f"{t['Q2']['median']:.2f} / {t['Q3']['median']:.2f}"

    lines = []
    for st in summary.values():
        lines += [f"**{st['title']}**", ""]
        lines += [
            "| path | level | P GC | P DYGC | ΔP GC − DYGC | tilt GC Q2 / Q3 [deg] |"
            " tilt DYGC Q2 / Q3 [deg] | Δtilt Q2 [deg] | Δt_div [s] |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        for traj, title in PATHS:
            for level, c in st["paths"].get(traj, {}).items():
                su, t2 = c["paired"]["success"], c["paired"]["tilt_rmse_deg"].get("Q2", {})
                dp = f"{su['difference']:+.2f} [{su['newcombe95'][0]:+.2f}, {su['newcombe95'][1]:+.2f}]"
                dt = "—"
                if t2.get("n", 0) >= 2:
                    dt = f"{t2['mean']:+.3g} [{t2['t95'][0]:+.3g}, {t2['t95'][1]:+.3g}] (n={t2['n']})"
                dv = c["paired"]["divergence_time_s"]
                dd = "—" if not dv["n"] else f"{dv['median']:+.1f} ({dv['positive']}+/{dv['negative']}−)"
                cells = [title.split(",")[0].replace(" path", ""), level, pci(c["gc"]), pci(c["dygc"]), dp]
                lines.append("| " + " | ".join([*cells, med(c["gc"]), med(c["dygc"]), dt, dd]) + " |")
        lines.append("")
    return "\n".join(lines)


def markdown(summary: dict[str, Any], costs: dict[str, dict[str, float]] | None = None) -> str:
    """The tables of :func:`summarize`, one per study and path."""
    lines = ["# Robustness study (issue 12)", ""]
    lines += [
        "P(success) = completed / results with the Wilson 95 % interval; tilt RMSE of Q2 / Q3 in deg, median"
        " (IQR) over the completed runs; ΔP = P_GC - P_DYGC paired on common random numbers with Newcombe's"
        " 95 % interval and the exact McNemar p of the discordant samples; Δtilt = GC - DYGC, mean"
        " [t 95 %] over the samples where both completed; t_div: the median time of the diverged runs"
        " (s after the yaw switch; the preparatory phase is t < 0); Δt_div: GC - DYGC over the samples where"
        " both diverged, median (number > 0 / < 0, exact sign test p; > 0: DYGC diverged first).",
        "",
    ]
    for st in summary.values():
        lines += [f"## {st['title']}", ""]
        for traj, title in PATHS:
            levels = st["paths"].get(traj, {})
            if not levels:
                continue
            lines += [f"**{title}**", ""]
            lines += [
                "| level | GC P(success) | DYGC P(success) | ΔP [95 %] (McNemar p) | GC tilt Q2 / Q3 |"
                " DYGC tilt Q2 / Q3 | Δtilt Q2 / Q3 | median t_div GC / DYGC [s] | Δt_div [s] |",
                "|---|---|---|---|---|---|---|---|---|",
            ]
            for level, c in levels.items():
                su = c["paired"]["success"]
                dp = (
                    f"{su['difference']:+.2f} [{su['newcombe95'][0]:+.2f}, {su['newcombe95'][1]:+.2f}]"
                    f" (p={su['mcnemar_exact_p']:.2g})"
                    if c["paired"]["samples"]
                    else "—"
                )
                cells = [
                    level,
                    _p(c["gc"]),
                    _p(c["dygc"]),
                    dp,
                    _tilt(c["gc"]),
                    _tilt(c["dygc"]),
                    _dtilt(c["paired"]),
                    " / ".join(_f(c[x]["median_divergence_time"], ".1f") for x in CONTROLLERS),
                    _ddiv(c["paired"]["divergence_time_s"]),
                ]
                lines.append("| " + " | ".join(cells) + " |")
            lines.append("")
    if costs:
        lines += ["## Campaign cost", "", "| campaign | CPU user + sys [s] | wall [s] |", "|---|---|---|"]
        for name, c in costs.items():
            lines.append(f"| {name} | {c['cpu_s']:.0f} | {c['wall_s']:.0f} |")
        lines.append("")
    return "\n".join(lines)


def campaign_costs(root: Path) -> dict[str, dict[str, float]]:
    """CPU (user + sys, all processes) and wall time of each campaign from ``/usr/bin/time -v``
    records ``<root>/logs/<campaign>.time`` (when the campaign was run under it)."""
    out = {}
    for f in sorted((root / "logs").glob("*.time")):
        text = f.read_text()
        user = re.search(r"User time \(seconds\): ([\d.]+)", text)
        sys_ = re.search(r"System time \(seconds\): ([\d.]+)", text)
        wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): ([\d:.]+)", text)
        if not (user and sys_ and wall):
            continue
        secs = sum(float(p) * 60**i for i, p in enumerate(reversed(wall.group(1).split(":"))))
        out[f.stem] = {"cpu_s": float(user.group(1)) + float(sys_.group(1)), "wall_s": secs}
    return out


def plot_study(name: str, st: dict[str, Any], out: Path) -> list[Path]:
    """P(success) (Wilson), Q2/Q3 tilt RMSE (median, IQR), paired ΔP (Newcombe) and Δtilt (t 95 %)
    against the level: one column per path, GC and DYGC side by side."""
    from matplotlib.ticker import NullFormatter, ScalarFormatter

    from cable_yaw.analysis.plots import new_figure, save_figure

    fig = new_figure((8.0, 9.0))
    axes = fig.subplots(4, 2, sharex="col", squeeze=False)
    colors = {"gc": "C0", "dygc": "C1"}
    for j, (traj, title) in enumerate(PATHS):
        levels = st["paths"].get(traj, {})
        names = [lv for lv in st["levels"] if lv in levels]
        x = np.arange(len(names), dtype=float)
        ax_p, ax_t, ax_dp, ax_dt = axes[:, j]
        for i, c in enumerate(CONTROLLERS):
            off = (i - 0.5) * 0.24
            p = np.array(
                [levels[n][c]["p_success"] if levels[n][c]["results"] else np.nan for n in names], float
            )
            ci = np.array([levels[n][c]["wilson95"] or [np.nan, np.nan] for n in names], float).reshape(-1, 2)
            ax_p.errorbar(
                x + off,
                p,
                yerr=[p - ci[:, 0], ci[:, 1] - p],
                fmt="o",
                color=colors[c],
                capsize=3,
                label=c.upper(),
            )
            for k, (_, q) in enumerate(TILT):
                t = [levels[n][c]["tilt_rmse_deg"][q] for n in names]
                med = np.array([v["median"] for v in t], float)
                lo, hi = np.array([v["q25"] for v in t], float), np.array([v["q75"] for v in t], float)
                ax_t.errorbar(
                    x + off + (k - 0.5) * 0.1, med, yerr=[med - lo, hi - med], fmt="os"[k], color=colors[c],
                    mfc=colors[c] if k == 0 else "none", capsize=2, label=f"{c.upper()} {q}",
                )  # fmt: skip
        for n_i, n in enumerate(names):
            su = levels[n]["paired"]["success"]
            if levels[n]["paired"]["samples"]:
                d, (lo, hi) = su["difference"], su["newcombe95"]
                ax_dp.errorbar([x[n_i]], [d], yerr=[[d - lo], [hi - d]], fmt="D", color="k", capsize=3)
            for k, (_, q) in enumerate(TILT):
                t = levels[n]["paired"]["tilt_rmse_deg"].get(q)
                if t and t["n"] >= 2:
                    m, (lo, hi) = t["mean"], t["t95"]
                    ax_dt.errorbar(
                        [x[n_i] + (k - 0.5) * 0.2], [m], yerr=[[m - lo], [hi - m]], fmt="os"[k], color="k",
                        mfc="k" if k == 0 else "none", capsize=3, label=q if n_i == 0 else None,
                    )  # fmt: skip
        ax_p.set_title(title, fontsize=9)
        ax_p.set_ylim(-0.05, 1.05)
        ax_p.set_ylabel("P(success), Wilson 95 %", fontsize=8)
        ax_t.set_ylabel("tilt RMSE [deg], median, IQR", fontsize=8)
        ax_dp.set_ylabel("ΔP GC − DYGC (Newcombe)", fontsize=8)
        ax_dt.set_ylabel("Δ tilt RMSE GC − DYGC [deg]", fontsize=8)
        if (
            np.isfinite(ax_t.dataLim.ymin)
            and ax_t.dataLim.ymin > 0
            and ax_t.dataLim.ymax / ax_t.dataLim.ymin > 20
        ):
            ax_t.set_yscale("log")
            ax_t.yaxis.set_major_formatter(ScalarFormatter())
            ax_t.yaxis.set_minor_formatter(NullFormatter())
        for ax in (ax_dp, ax_dt):
            ax.axhline(0.0, color="0.5", lw=0.6)
        ax_dt.set_xticks(x, names, fontsize=8, rotation=20)
        for ax in axes[:, j]:
            ax.tick_params(labelsize=7)
    axes[0, 0].legend(fontsize=7)
    axes[1, 0].legend(fontsize=6, ncol=2)
    if axes[3, 0].get_legend_handles_labels()[0]:
        axes[3, 0].legend(fontsize=7)
    fig.suptitle(st["title"], fontsize=10)
    return save_figure(fig, out / f"robustness_{name}", formats=("png",), dpi=80)


def report(root: Path, docs: bool = False) -> tuple[dict[str, Any], list[Path]]:
    """Summarize every campaign under ``root``, write the summary files and the figures (copied
    into docs/figures/ with ``docs``); returns the summary and the paths written."""
    root.mkdir(parents=True, exist_ok=True)
    summary = summarize(root)
    costs = campaign_costs(root)
    paths = [
        write_json_atomic(root / "summary.json", {"studies": summary, "campaign_costs": costs}),
        write_text_atomic(root / "summary.csv", flat_rows(summary).to_csv(index=False)),
        write_text_atomic(root / "summary.md", markdown(summary, costs)),
        write_text_atomic(root / "summary_compact.md", compact_markdown(summary)),
    ]
    for name, st in summary.items():
        figs = plot_study(name, st, root)
        paths += figs
        if docs and name in DOC_STUDIES:
            DOCS_FIGURES.mkdir(parents=True, exist_ok=True)
            for f in figs:
                paths.append(Path(shutil.copy2(f, DOCS_FIGURES / f.name)))
    return summary, paths


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--root", type=Path, default=ROOT, help="campaigns under ROOT/campaigns; summary into ROOT"
    )
    ap.add_argument("--run", action="store_true", help="run (or resume) the campaigns first")
    ap.add_argument("--only", nargs="*", choices=sorted(BY_NAME), help="the studies to run (default: all)")
    ap.add_argument("--samples", type=int, default=None, help="override each campaign's sample count")
    ap.add_argument("--docs", action="store_true", help="copy the figures the doc shows into docs/figures/")
    args = ap.parse_args(argv)
    if args.run:
        run_campaigns([BY_NAME[n] for n in (args.only or BY_NAME)], args.root, args.samples)
    summary, paths = report(args.root, docs=args.docs)
    print(json.dumps({"studies": sorted(summary), "written": [str(p) for p in paths]}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
