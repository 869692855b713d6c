"""The Optuna part of ``cable-yaw sweep-report DIR`` for a tuning study (``hydra/sweeper=cable_yaw_optuna``):
the trial history (objective against trial number, best so far), the best trials, and the parameter
importances where Optuna provides them.

The study is read from the SQLite file the sweeper keeps in the sweep folder (:data:`STUDY_FILE`).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from cable_yaw.io.atomic import write_text_atomic

if TYPE_CHECKING:
    import pandas as pd
# pandas is imported where it is used: Hydra's plugin scan imports this module (for STUDY_FILE) in
# every `cable-yaw run`, which should not pay for pandas (0.6 s)

STUDY_FILE = "optuna.db"  # the study's SQLite file in a tuning sweep's folder
MIN_TRIALS_FOR_IMPORTANCE = 10  # completed trials; fewer give importances that mean nothing
N_BEST = 10


def has_study(multirun_dir: str | Path) -> bool:
    return (Path(multirun_dir) / STUDY_FILE).is_file()


def load_study(multirun_dir: str | Path) -> Any:
    """The (only, or first) study in the sweep folder's SQLite file."""
    import optuna

    storage = f"sqlite:///{(Path(multirun_dir) / STUDY_FILE).resolve()}"
    names = [s.study_name for s in optuna.get_all_study_summaries(storage)]
    if not names:
        raise ValueError(f"{Path(multirun_dir) / STUDY_FILE} holds no study")
    return optuna.load_study(study_name=names[0], storage=storage)


def trials_frame(study: Any) -> pd.DataFrame:
    """One row per trial: number, state, value(s), params, and the sweeper's notes (run status,
    the reason a trial was refused or failed, whether an interrupt ended it)."""
    import pandas as pd

    rows = []
    for t in study.get_trials(deepcopy=False):
        row: dict[str, Any] = {"trial": t.number, "state": t.state.name}
        values = t.values if t.values is not None else []
        for k, v in enumerate(values):
            row["value" if len(study.directions) == 1 else f"value_{k}"] = v
        row |= dict(t.params)
        row["status"] = t.user_attrs.get("status", "")
        note = t.user_attrs.get("refused") or t.user_attrs.get("reason") or ""
        row["note"] = "interrupted" if t.user_attrs.get("interrupted") else note
        rows.append(row)
    return pd.DataFrame(rows)


def plot_history(study: Any, out: Path) -> list[Path]:
    """Objective against trial number with the best so far (one objective), or the objectives
    against each other with the Pareto front (several); divergence penalties drawn as such."""
    from optuna.trial import TrialState

    from cable_yaw.analysis.plots import new_figure, save_figure

    done = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    if not done:
        return []
    fig = new_figure((6.8, 4.2))
    ax = fig.add_subplot(1, 1, 1)
    if len(study.directions) == 1:
        n = np.array([t.number for t in done])
        v = np.array([t.value for t in done])
        sign = 1.0 if study.direction.name == "MINIMIZE" else -1.0
        best = sign * np.minimum.accumulate(sign * v)
        ok = np.array([t.user_attrs.get("status") != "diverged" for t in done])
        ax.scatter(n[ok], v[ok], s=10, label="completed run")
        ax.scatter(n[~ok], v[~ok], s=10, marker="x", color="tab:red", label="diverged (penalty)")
        ax.step(n, best, where="post", color="k", label="best so far")
        if np.all(v > 0) and v.max() / v.min() > 50:
            ax.set_yscale("log")
        ax.set_xlabel("trial")
        ax.set_ylabel("objective")
    else:
        vals = np.array([t.values[:2] for t in done])
        front = {t.number for t in study.best_trials}
        on = np.array([t.number in front for t in done])
        ax.scatter(vals[~on, 0], vals[~on, 1], s=10, label="trial")
        ax.scatter(vals[on, 0], vals[on, 1], s=16, color="tab:red", label="Pareto front")
        ax.set_xlabel("objective 0")
        ax.set_ylabel("objective 1")
    ax.legend(fontsize=8)
    ax.set_title(f"Optuna study {study.study_name!r}: {len(done)} completed trials", fontsize=9)
    return save_figure(fig, out / "optuna_history", formats=("png",))


def importances(study: Any) -> tuple[dict[str, float] | None, str]:
    """optuna.importance.get_param_importances of a one-objective study, or None and why not."""
    from optuna.trial import TrialState

    n = len(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)))
    if len(study.directions) != 1:
        return None, "parameter importances: not computed for a multi-objective study"
    if n < MIN_TRIALS_FOR_IMPORTANCE:
        return None, f"parameter importances: {n} completed trials, fewer than {MIN_TRIALS_FOR_IMPORTANCE}"
    try:
        import optuna.importance

        return dict(optuna.importance.get_param_importances(study)), "parameter importances (fANOVA)"
    except ImportError as exc:  # optuna 2.10's evaluators need scikit-learn (not a dependency)
        return None, f"parameter importances: unavailable ({' '.join(str(exc).split()[:12])} ...)"


def optuna_report(multirun_dir: str | Path, out: Path) -> tuple[list[str], list[Path]]:
    """Markdown lines (best trials, importances) and files (``optuna_trials.csv``, the history plot)."""
    import pandas as pd

    from cable_yaw.analysis.sweeps import to_markdown

    study = load_study(multirun_dir)
    df = trials_frame(study)
    paths = [write_text_atomic(out / "optuna_trials.csv", df.to_csv(index=False))]
    paths += plot_history(study, out)
    counts = df["state"].value_counts().to_dict() if len(df) else {}
    lines = [f"## Optuna study {study.study_name!r}", ""]
    lines += [f"{len(df)} trials: {', '.join(f'{v} {k}' for k, v in counts.items())}", ""]
    complete = df[df["state"] == "COMPLETE"] if len(df) else df
    if len(complete):
        if len(study.directions) == 1:
            asc = study.direction.name == "MINIMIZE"
            best = complete.sort_values("value", ascending=asc).head(N_BEST)
            lines += [f"Best {len(best)} trials:", ""]
        else:
            front = {t.number for t in study.best_trials}
            best = complete[complete["trial"].isin(front)]
            lines += [f"Pareto front ({len(best)} trials):", ""]
        lines += [to_markdown(best.drop(columns=["state"]).reset_index(drop=True)), ""]
    imp, what = importances(study)
    lines += [f"{what}:" if imp is not None else what, ""]
    if imp is not None:
        lines += [to_markdown(pd.DataFrame({"parameter": list(imp), "importance": list(imp.values())})), ""]
    return lines, paths


__all__ = [
    "STUDY_FILE",
    "has_study",
    "importances",
    "load_study",
    "optuna_report",
    "plot_history",
    "trials_frame",
]
