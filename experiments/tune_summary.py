"""The best gains of the tuning studies beside Table 4 (issue 13; docs/REPRODUCTION.md §8).

Reads every study folder given (default: outputs/multirun/tune/*, made by
``cable-yaw run -m +experiment=tune_{gc,dygc} hydra/sweeper=cable_yaw_optuna traj=...``), takes its best
trial's gains and run (the trial's own metrics.json), and runs (or reuses) the same scenario with
Table 4's gains for comparison. Writes outputs/tune_summary.{md,csv}:

    .venv/bin/python experiments/tune_summary.py [STUDY_DIR ...]
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pandas as pd

GAINS = ("gains.kb", "gains.kwb", "gains.ky", "gains.kwy", "gains.kIy")


def _row(label: str, ctrl: str, traj: str, gains: dict, metrics: dict, extra: dict) -> dict:
    def q23(key: str) -> str:
        v = metrics.get(key, [None] * 4)
        return "—" if v[1] is None else f"{v[1]:.2f} / {v[2]:.2f}"

    return {
        "scenario": traj, "controller": ctrl, "gains": label, **extra,
        **{g.split(".")[1]: round(float(gains[g]), 3) for g in GAINS},
        "status": metrics["status"]
        + ("" if metrics["status"] == "completed" else f" t={metrics['status_time']:.1f}"),
        "tilt Q2/Q3 [deg]": q23("quadrotor_tilt_rmse_deg"),
        "heading Q2/Q3 [deg]": q23("quadrotor_heading_rmse_deg"),
        "tilt growth Q2/Q3 [deg/100 s]": q23("quadrotor_tilt_growth_deg_per_100s"),
        "payload Z [m]": "—" if metrics["payload_position_rmse"][2] is None
        else f"{metrics['payload_position_rmse'][2]:.4f}",
    }  # fmt: skip


def main(argv: list[str]) -> int:
    import optuna

    from cable_yaw.analysis.objective import DEFAULT_PENALTY, objective_values
    from cable_yaw.analysis.optuna_report import load_study
    from cable_yaw.analysis.sweeps import to_markdown
    from cable_yaw.cli.app import compose
    from cable_yaw.config import GainsConfig
    from cable_yaw.io.atomic import write_text_atomic
    from cable_yaw.runs.campaign import Job, run_campaign

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    dirs = [Path(a) for a in argv] or sorted(Path("outputs/multirun/tune").glob("*_*"))
    rows, baselines = [], []
    for d in dirs:
        study = load_study(d)
        done = [t for t in study.trials if t.value is not None]
        best = study.best_trial
        metrics = json.loads((d / str(best.number) / "metrics.json").read_text())
        cfg = yaml_of(d / str(best.number))
        ctrl, traj = cfg["controller"]["name"], cfg["traj"]["name"]
        n_div = sum(t.user_attrs.get("status") == "diverged" for t in done)
        extra = {"trials / diverged": f"{len(study.trials)} / {n_div}", "objective": round(best.value, 4)}
        rows.append(_row(f"tuned (trial {best.number})", ctrl, traj, best.params, metrics, extra))
        ov = [f"controller={ctrl}", f"traj={traj}", "sim.log=summary"]
        baselines.append((len(rows) - 1, Job(f"table4_{ctrl}_{traj}", compose(ov), ov)))
    results = run_campaign([j for _, j in baselines], Path("outputs/tune_summary_runs"))
    g4 = GainsConfig()
    table4 = {g: getattr(g4, g.split(".")[1]) for g in GAINS}
    for k, (i, job) in enumerate(baselines):
        metrics = json.loads((results[job.name].path.parent / "metrics.json").read_text())
        obj = round(objective_values(metrics, ["inner_tilt_rmse_deg"], DEFAULT_PENALTY)[0], 4)
        tuned = rows[i + k]
        r = _row("Table 4", tuned["controller"], tuned["scenario"], table4, metrics,
                 {"trials / diverged": "—", "objective": obj})  # fmt: skip
        rows.insert(i + 1 + k, r)
    df = pd.DataFrame(rows)
    out = Path("outputs")
    write_text_atomic(out / "tune_summary.csv", df.to_csv(index=False))
    write_text_atomic(out / "tune_summary.md", to_markdown(df, float_digits=4))
    print(to_markdown(df, float_digits=4))
    return 0


def yaml_of(job_dir: Path) -> dict:
    from cable_yaw.io.runlog import yaml_load

    return yaml_load((job_dir / ".hydra" / "config.yaml").read_text())


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
