"""Checks of a sweep run through ``hydra/launcher=slurm`` (called by tests/slurm/slurm_test.sh).

    check_sweep.py logs SWEEP N               every job 0..N-1: run.h5 loads, status completed, metrics agree
    check_sweep.py report SWEEP N             report/sweep.csv has the N jobs, all completed
    check_sweep.py snapshot SWEEP             JSON on stdout: the submitit job folders and every log's mtime
    check_sweep.py resumed SWEEP N SNAPSHOT   the jobs of the second run were all skipped, no log rewritten

A failed check prints one line naming the job and exits 1.
"""

import csv
import json
import pickle
import re
import sys
from pathlib import Path

from cable_yaw import load_run
from cable_yaw.cli.app import SKIPPED_MARK


def fail(msg: str) -> None:
    print(f"check_sweep: FAIL: {msg}", file=sys.stderr)
    sys.exit(1)


def job_dirs(sweep: Path, n: int) -> list[Path]:
    dirs = sorted((p for p in sweep.iterdir() if p.is_dir() and p.name.isdigit()), key=lambda p: int(p.name))
    if [p.name for p in dirs] != [str(i) for i in range(n)]:
        fail(f"{sweep}: job folders {[p.name for p in dirs]}, expected 0..{n - 1}")
    return dirs


def check_logs(sweep: Path, n: int) -> None:
    print(f"    {'job':>3}  {'status':<10} {'t end':>6} {'wall [s]':>8}  overrides")
    for d in job_dirs(sweep, n):
        try:
            log = load_run(d / "run.h5")
            metrics = json.loads((d / "metrics.json").read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            fail(f"job {d.name}: {exc}")
        status = log.attrs["status"]
        if status != "completed" or metrics.get("status") != status:
            fail(f"job {d.name}: log status {status!r}, metrics.json status {metrics.get('status')!r}")
        sim = log.attrs["config"]["sim"]
        if log.time[-1] < sim["t_end"] - 1.0 / sim["log_hz"] - 1e-9:  # t: 0 at the yaw switch
            fail(f"job {d.name}: the log ends at t = {log.time[-1]} s, before sim.t_end")
        overrides = " ".join(log.attrs["overrides"])
        wall = metrics["wall_time_s"]
        print(f"    {d.name:>3}  {status:<10} {log.time[-1]:>6.2f} {wall:>8.2f}  {overrides}")
    print(f"    all {n} jobs completed; run.h5 and metrics.json readable (cable_yaw.load_run)")


def check_report(sweep: Path, n: int) -> None:
    with open(sweep / "report" / "sweep.csv", newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    if len(rows) != n or any(r["status"] != "completed" for r in rows):
        fail(f"report/sweep.csv: {[(r['job'], r['status']) for r in rows]}, expected {n} completed jobs")
    plots = sorted(p.name for p in (sweep / "report").glob("*.png"))
    if not plots:
        fail("report/: no plot written (the sweep varies a gain)")
    print(f"    sweep report: {n} completed rows, {len(plots)} plots")


def snapshot(sweep: Path) -> dict:
    return {
        "submitit": sorted(p.name for p in (sweep / ".submitit").iterdir()),
        "mtimes": {str(p.relative_to(sweep)): p.stat().st_mtime_ns for p in sweep.glob("*/run.h5")},
    }


def check_resumed(sweep: Path, n: int, before: dict) -> None:
    """The second run's array tasks (submitit folders that are new) each returned 'skipped' and said
    so in their output; the logs of the first run are untouched."""
    new = [d for d in sorted((sweep / ".submitit").iterdir()) if d.name not in before["submitit"]]
    tasks = [d for d in new if d.is_dir() and re.fullmatch(r"\d+_\d+", d.name)]  # JOBID_TASK
    if len(tasks) != n:
        fail(f"the second run submitted {len(tasks)} array tasks ({[d.name for d in new]}), expected {n}")
    for d in tasks:
        result = next(d.glob("*_result.pkl"), None)
        if result is None:
            fail(f"task {d.name}: no result file")
        with open(result, "rb") as f:
            outcome, job_return = pickle.load(f)  # submitit's (outcome, Hydra JobReturn)
        said = [ln for p in d.glob("*_log.out") for ln in p.read_text(encoding="utf-8").splitlines()]
        said = [ln for ln in said if SKIPPED_MARK in ln]
        ok = outcome == "success" and job_return.status.name == "COMPLETED"
        got = job_return._return_value  # the task's return value (or its exception)
        if not ok or got != "skipped" or len(said) != 1:
            fail(f"task {d.name}: {outcome}, {job_return.status.name}, {got!r}, {len(said)} 'skipped' lines")
        print(f"    task {d.name}: {said[0]}")
    if snapshot(sweep)["mtimes"] != before["mtimes"]:
        fail("a run.h5 of the first run was rewritten by the second")
    print(f"    all {n} jobs skipped (finished logs reused, none rewritten)")


def main(argv: list[str]) -> None:
    if len(argv) < 2:
        fail(__doc__.strip().splitlines()[0])
    cmd, sweep = argv[0], Path(argv[1])
    if cmd == "logs":
        check_logs(sweep, int(argv[2]))
    elif cmd == "report":
        check_report(sweep, int(argv[2]))
    elif cmd == "snapshot":
        print(json.dumps(snapshot(sweep)))
    elif cmd == "resumed":
        check_resumed(sweep, int(argv[2]), json.loads(Path(argv[3]).read_text(encoding="utf-8")))
    else:
        fail(f"unknown check {cmd!r}")


if __name__ == "__main__":
    main(sys.argv[1:])
