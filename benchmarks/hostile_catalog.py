"""Issue 10's catalog, re-run as a new user would: bad inputs and fault scenarios against the CLI.

A bad input passes if it is refused with one line (``cable-yaw: error: ...``, under 500
characters), exit status 2, no traceback and nothing written; an accepted input passes if it
exits 0 with its outcome recorded. A fault scenario passes if nothing that had finished is lost
and no partial result is kept as a result. Prints one line per case and the counts; exit status
1 if any case fails. Runs in a temporary folder; about 10 minutes on a loaded 2-core machine.

    .venv/bin/python benchmarks/hostile_catalog.py [-k SUBSTRING]
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import h5py

ROOT = Path(__file__).resolve().parents[1]
PY = sys.executable
SHORT = ["traj.period=10", "sim.t_end=0.5"]


def cli(*args: str, cwd: Path, timeout: float = 180) -> subprocess.CompletedProcess:
    try:
        return subprocess.run(
            [PY, "-m", "cable_yaw.cli", *args], capture_output=True, text=True, cwd=cwd, timeout=timeout
        )
    except subprocess.TimeoutExpired:
        return subprocess.CompletedProcess(args, -9, "", f"TIMEOUT after {timeout} s")


def popen(*args: str, cwd: Path) -> subprocess.Popen:
    return subprocess.Popen([PY, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=cwd)


def wait_for(pred: Callable[[], bool], timeout: float = 120) -> bool:
    end = time.time() + timeout
    while not pred():
        if time.time() > end:
            return False
        time.sleep(0.05)
    return True


def tree(d: Path) -> set[str]:
    return {str(p.relative_to(d)) for p in d.rglob("*")}


def load(path: Path):
    from cable_yaw.io.runlog import load_run

    return load_run(path)


# ------------------------------------------------------------------------------------------------
# bad inputs: (name, args); "{D}" is the case's folder
# ------------------------------------------------------------------------------------------------

X300, X20K = "x" * 300, "z" * 20000
RUN_BAD = [
    "controller=foo",
    "traj=warp",
    "gains.ky=-1",
    "gains.ky=abc",
    "gains.kyy=1",
    "sim.attitude_hz=300",
    "sim.log_hz=7",
    "eval.window=[0,200]",
    "heading.viewpoints=[[0,0],[1,1]]",
    "plant.payload_mass=0",
    "controller.allocation=greedy",
    "sim.t_end=0",
    "sim.t_end=-1",
    "sim.t_end=nan",
    "sim.t_end=inf",
    "sim.t_end=1e9",
    "sim.t_end=1e308",
    "traj.ascent_time=1e308",
    "traj.ascent_time=0",
    "traj.period=0",
    "traj.period=-5",
    "traj.period=inf",
    "traj.amplitude_x=nan",
    "sim.log_hz=0",
    "sim.log_hz=-1",
    "sim.log_hz=1e9",
    "traj.name=a/../../x",
    "traj.name=",
    f"traj.name={X300}",
    f"traj.name={X20K}",
    "traj.name=.hidden",
    "hydra.run.dir=",
    "hydra.run.dir=/proc/cable-yaw",
    f"hydra.run.dir={X300}",
    "hydra.run.dir={D}/afile/sub",
    "gains.ky=[1,2]",
    "gains.ky={a:1}",
    "sim.t_end=abc",
    "gains.ky=" + "9" * 20000,
    "=1",
    "gains.ky",
    "+foo=1",
    "sim=nope",
    "plant=nope",
    "controller.name=foo",
    "eval.window=[5,1]",
    "eval.window=abc",
    "eval.window=[0]",
    "sim.divergence.max_tilt_deg=500",
    "sim.divergence.cable_length_min=2",
    "sim.integrator.step=0",
    "sim.integrator.step=-1",
    "sim.integrator.method=foo",
    "gains.ky=0.1 gains.ky=-2",
]
SWEEP_BAD = [
    "gains.ky=0.1,-1",
    "gains.ky=0.1,,",
    "controller=gc,nope",
    "hydra/launcher=nope",
    "hydra/launcher=joblib hydra.launcher.n_jobs=0",
    "hydra/launcher=joblib hydra.launcher.n_jobs=abc",
    "hydra.sweep.dir= gains.ky=0.1,0.2",
    "hydra.sweep.dir=/proc/cable-yaw gains.ky=0.1,0.2",
    "hydra.sweeper.max_batch_size=abc gains.ky=0.1,0.2",
    "traj.name=a/b,c",
    "gains.ky=0.1,0.2 sim.t_end=1e9",
    "+experiment=nope",
]
TABLE_BAD = [
    "gains.ky=-1",
    "traj=fast",
    "traj.period=12",
    "controller=gc",
    "controller.allocation=clip",
    "traj.ascent_time=1e308",
    "sim.t_end=abc",
    "sim.t_end=1e9",
    "--out",
    "--out=/proc/cable-yaw",
    "--out={D}/afile/x",
    "traj.name=a/b",
]
FILE_BAD = [
    "plot",
    "plot {D}/missing.h5",
    "plot {D}/emptydir",
    "plot {D}/fifo.h5",
    "plot {D}/afile",
    "plot {D}/truncated.h5",
    "plot {D}/huge.h5",
    "plot {D}/good --out {D}/afile/x",
    "plot {D}/a {D}/b",
    "animate {D}/missing.h5",
    "animate {D}/good --out {D}/afile/x/a.gif",
    "sweep-report",
    "sweep-report {D}/missing",
    "sweep-report {D}/emptydir",
    "sweep-report {D}/afile",
    "sweep-report {D}/notasweep",
    "fly",
    "--bogus",
    "run --bogus-flag",
]


def bad_inputs() -> list[tuple[str, list[str]]]:
    cases = [(f"run {a[:60]}", ["run", *a.split(" "), "hydra.run.dir={D}/out"]) for a in RUN_BAD]
    for i, (name, args) in enumerate(cases):
        if any(x.startswith("hydra.run.dir=") for x in args[1:-1]):
            cases[i] = (name, args[:-1])
    cases += [
        (f"run -m {a[:60]}", ["run", "-m", *SHORT, *a.split(" "), "hydra.sweep.dir={D}/sw"])
        for a in SWEEP_BAD
    ]
    for i, (name, args) in enumerate(cases):
        if "hydra.sweep.dir=" in " ".join(args[2:-1]):
            cases[i] = (name, args[:-1])
    for cmd in ("tables", "figures"):
        cases += [
            (f"{cmd} {a[:60]}", [cmd, *a.split(" ")] + ([] if a.startswith("--out") else ["--out", "{D}/t"]))
            for a in TABLE_BAD
        ]
    cases += [(a[:70], a.split(" ")) for a in FILE_BAD]
    return cases


def prepare_files(d: Path, good: Path) -> None:
    (d / "afile").write_text("a file\n")
    (d / "emptydir").mkdir()
    (d / "notasweep").mkdir()
    (d / "notasweep" / "notes.txt").write_text("x")
    os.mkfifo(d / "fifo.h5")
    data = (good / "run.h5").read_bytes()
    (d / "truncated.h5").write_bytes(data[: len(data) // 2])
    (d / "huge.h5").write_bytes(data)
    with h5py.File(d / "huge.h5", "a") as f:
        for name in ("time", "tau"):
            del f[name]
            f.create_dataset(name, shape=(10**11,), dtype="f8")
    os.symlink(good, d / "good")


def check_refused(p: subprocess.CompletedProcess, before: set[str], d: Path) -> str:
    lines = p.stderr.strip().splitlines()
    errors = [ln for ln in lines if not ln.startswith("cable-yaw: warning")]
    if p.returncode != 2:
        return f"exit {p.returncode}: {p.stderr.strip()[-300:]!r}"
    if "Traceback" in p.stderr or len(errors) != 1 or not errors[0].startswith("cable-yaw: error:"):
        return f"not one error line: {p.stderr.strip()[-300:]!r}"
    if len(errors[0]) >= 500:
        return f"error line of {len(errors[0])} characters"
    new = tree(d) - before
    if new:
        return f"wrote {sorted(new)[:3]}"
    return ""


def run_bad_inputs(base: Path, good: Path, select: str) -> list[tuple[str, str]]:
    out = []
    for name, args in bad_inputs():
        if select not in name:
            continue
        d = Path(tempfile.mkdtemp(dir=base, prefix="in-"))
        prepare_files(d, good)
        before = tree(d)
        p = cli(*[a.replace("{D}", str(d)) for a in args], cwd=d)
        out.append((f"input: {name}", check_refused(p, before, d)))
        print(f"{'ok  ' if not out[-1][1] else 'FAIL'} {out[-1][0]} {out[-1][1]}", flush=True)
    return out


# ------------------------------------------------------------------------------------------------
# accepted inputs and fault scenarios: each returns "" (passed) or what went wrong
# ------------------------------------------------------------------------------------------------


def accepted_duplicate(d: Path) -> str:
    p = cli("run", "gains.ky=0.1", "gains.ky=0.3", *SHORT, f"hydra.run.dir={d / 'r'}", cwd=d)
    if p.returncode != 0 or "given 2 times" not in p.stderr:
        return f"exit {p.returncode}, {p.stderr[-300:]!r}"
    m = json.loads((d / "r" / "metrics.json").read_text())
    return (
        ""
        if m.get("warnings") and load(d / "r" / "run.h5").attrs["config"]["gains"]["ky"] == 0.3
        else "no warning"
    )


def accepted_diverging(d: Path) -> str:
    p = cli("run", "controller=gc", "traj=fast", "sim.t_end=1", f"hydra.run.dir={d / 'r'}", cwd=d)
    return (
        ""
        if p.returncode == 0 and load(d / "r" / "run.h5").attrs["status"] == "diverged"
        else p.stderr[-300:]
    )


def ctrl_c_during_simulation(d: Path) -> str:
    out = d / "r"
    proc = popen("-m", "cable_yaw.cli", "run", "sim.t_end=5000", f"hydra.run.dir={out}", cwd=d)
    wait_for(lambda: (out / ".hydra").exists())
    time.sleep(4.0)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    if proc.returncode != 130:
        return f"exit {proc.returncode} {err[-300:]!r}"
    return "" if load(out / "run.h5").attrs["status"] == "interrupted" else "not marked interrupted"


SLOW_WRITE = """
import sys, time
from pathlib import Path
from cable_yaw.io import runlog
real, marker = runlog.atomic_write, Path(sys.argv[1])
def slow(path, write, fsync=True):
    def w(tmp):
        write(tmp); marker.touch(); time.sleep(3.0)
    return real(path, w, fsync)
runlog.atomic_write = slow
from cable_yaw.cli import main
sys.exit(main(sys.argv[2:]))
"""


def ctrl_c_during_the_write(d: Path) -> str:
    (d / "slow.py").write_text(SLOW_WRITE)
    out, marker = d / "r", d / "marker"
    proc = popen(str(d / "slow.py"), str(marker), "run", "sim.t_end=20", f"hydra.run.dir={out}", cwd=d)
    if not wait_for(marker.exists):
        return "the write never began"
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    if proc.returncode != 130 or "Traceback" in err or "Exception ignored" in err:
        return f"exit {proc.returncode} {err[-300:]!r}"
    ok = load(out / "run.h5").attrs["status"] == json.loads((out / "metrics.json").read_text())["status"]
    return "" if ok and not list(out.glob(".*.tmp-*")) else "log, metrics or temporaries wrong"


def ctrl_c_in_a_sweep_then_resume(d: Path) -> str:
    sweep = d / "s"
    args = [
        "-m",
        "cable_yaw.cli",
        "run",
        "-m",
        "sim.t_end=6000",
        "sim.log_hz=1",
        "gains.ky=0.1,0.3",
        f"hydra.sweep.dir={sweep}",
    ]
    proc = popen(*args, cwd=d)
    wait_for(lambda: (sweep / "0" / ".hydra").exists())
    time.sleep(3.0)
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=120)
    if proc.returncode != 130 or load(sweep / "0" / "run.h5").attrs["status"] != "interrupted":
        return f"first pass: exit {proc.returncode}"
    p = subprocess.run([PY, *args], capture_output=True, text=True, cwd=d)  # the same command again
    if (
        p.returncode != 0
        or "skipped" in p.stdout
        or load(sweep / "0" / "run.h5").attrs["status"] == "interrupted"
    ):
        return f"resume kept the interrupted job: exit {p.returncode} {p.stdout[-300:]!r}"
    p = subprocess.run([PY, *args], capture_output=True, text=True, cwd=d)
    from cable_yaw.runs.campaign import trusted_version
    from cable_yaw.runs.provenance import git_commit

    want = 2 if trusted_version(git_commit()) else 0  # a dirty tree never reuses
    return "" if p.stdout.count("skipped") == want else f"second resume skipped {p.stdout.count('skipped')}"


def kill_9_during_the_write_then_rerun(d: Path) -> str:
    (d / "slow.py").write_text(SLOW_WRITE)
    out, marker = d / "r", d / "marker"
    proc = popen(str(d / "slow.py"), str(marker), "run", *SHORT, f"hydra.run.dir={out}", cwd=d)
    wait_for(marker.exists)
    proc.kill()
    proc.communicate()
    if not list(out.glob(".run.h5.tmp-*")):
        return "no orphan to clean (scenario not reproduced)"
    p = cli("run", *SHORT, f"hydra.run.dir={out}", cwd=d)
    return "" if p.returncode == 0 and not list(out.glob(".*.tmp-*")) else f"orphan kept, exit {p.returncode}"


def two_processes_one_folder(d: Path) -> str:
    out = d / "r"
    first = popen(
        "-m", "cable_yaw.cli", "run", "sim.t_end=3000", "sim.log_hz=10", f"hydra.run.dir={out}", cwd=d
    )
    wait_for(lambda: (out / ".hydra" / "overrides.yaml").exists())
    p = cli("run", *SHORT, f"hydra.run.dir={out}", cwd=d)
    first.send_signal(signal.SIGINT)
    first.communicate(timeout=120)
    if p.returncode != 2 or len(p.stderr.strip().splitlines()) != 1:
        return f"second: exit {p.returncode} {p.stderr[-300:]!r}"
    return (
        "" if load(out / "run.h5").attrs["overrides"] == ["sim.t_end=3000", "sim.log_hz=10"] else "first lost"
    )


def two_sweeps_one_folder(d: Path) -> str:
    sweep = d / "s"
    first = popen(
        "-m",
        "cable_yaw.cli",
        "run",
        "-m",
        "sim.t_end=3000",
        "sim.log_hz=10",
        "gains.ky=0.1,0.2",
        f"hydra.sweep.dir={sweep}",
        cwd=d,
    )
    wait_for(lambda: (sweep / "0" / ".hydra").exists())
    p = cli("run", "-m", *SHORT, "gains.ky=0.1,0.2", f"hydra.sweep.dir={sweep}", cwd=d)
    first.send_signal(signal.SIGINT)
    first.communicate(timeout=120)
    return "" if p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1 else f"exit {p.returncode}"


def two_default_runs_at_once(d: Path) -> str:
    procs = [popen("-m", "cable_yaw.cli", "run", *SHORT, cwd=d) for _ in range(2)]
    codes = [p.wait(timeout=300) for p in procs]
    logs = list((d / "outputs" / "runs").glob("*/run.h5"))
    return "" if codes == [0, 0] and len(logs) == 2 else f"exits {codes}, {len(logs)} logs"


def tiny_disk(d: Path) -> Path | None:
    mnt = d / "tiny"
    mnt.mkdir()
    p = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=2m", "tmpfs", str(mnt)], capture_output=True)
    return mnt if p.returncode == 0 else None


def full_disk_single_run(d: Path) -> str:
    mnt = tiny_disk(d)
    if mnt is None:
        return "SKIP (no tmpfs)"
    try:
        p = cli("run", "sim.t_end=20", f"hydra.run.dir={mnt / 'r'}", cwd=d)
        return (
            "" if p.returncode == 2 and "disk" in p.stderr and not (mnt / "r").exists() else p.stderr[-300:]
        )
    finally:
        subprocess.run(["umount", str(mnt)])


def full_disk_mid_sweep(d: Path) -> str:
    mnt = tiny_disk(d)
    if mnt is None:
        return "SKIP (no tmpfs)"
    try:
        p = cli(
            "run",
            "-m",
            "gains.ky=0.1,0.2,0.3,0.4",
            "traj.period=10",
            "sim.t_end=5",
            "sim.log_hz=10",
            f"hydra.sweep.dir={mnt / 's'}",
            cwd=d,
        )
        if p.returncode != 0 or "Traceback" in p.stderr:
            return f"exit {p.returncode} {p.stderr[-300:]!r}"
        for job in (mnt / "s").iterdir():
            if job.is_dir() and job.name.isdigit():
                m = json.loads((job / "metrics.json").read_text())
                if m["status"] != "error" and load(job / "run.h5").attrs["status"] != m["status"]:
                    return f"job {job.name} inconsistent"
        return "" if not list((mnt / "s").glob("*/.*.tmp-*")) else "temporaries left"
    finally:
        subprocess.run(["umount", str(mnt)])


def ctrl_c_stops_tables(d: Path) -> str:
    out = d / "t"
    proc = popen("-m", "cable_yaw.cli", "tables", "sim.t_end=20000", "sim.log_hz=1", "--out", str(out), cwd=d)
    wait_for(lambda: (out / "runs").exists() and any((out / "runs").iterdir()))
    time.sleep(2.0)
    proc.send_signal(signal.SIGINT)
    try:
        proc.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        return "tables went on after Ctrl-C"
    from cable_yaw import compose  # noqa: F401
    from cable_yaw.runs.campaign import reusable_status

    runs = [r for r in (out / "runs").iterdir() if (r / "run.h5").exists()]
    kept = [r for r in runs if reusable_status(r, _cfg_of(r)) is not None]
    return "" if proc.returncode == 130 and not kept else f"exit {proc.returncode}, reusable partial {kept}"


def _cfg_of(run_dir: Path):
    from cable_yaw import compose

    return compose(load(run_dir / "run.h5").attrs["overrides"])


FAULTS = [
    accepted_duplicate,
    accepted_diverging,
    ctrl_c_during_simulation,
    ctrl_c_during_the_write,
    ctrl_c_in_a_sweep_then_resume,
    kill_9_during_the_write_then_rerun,
    two_processes_one_folder,
    two_sweeps_one_folder,
    two_default_runs_at_once,
    full_disk_single_run,
    full_disk_mid_sweep,
    ctrl_c_stops_tables,
]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-k", default="", help="only the cases whose name contains this")
    select = ap.parse_args().k
    results: list[tuple[str, str]] = []
    with tempfile.TemporaryDirectory(prefix="cable-yaw-catalog-") as tmp:
        base = Path(tmp)
        good = base / "good"
        p = cli("run", *SHORT, f"hydra.run.dir={good}", cwd=base)
        assert p.returncode == 0, p.stderr
        results += run_bad_inputs(base, good, select)
        for fault in FAULTS:
            if select not in fault.__name__:
                continue
            d = Path(tempfile.mkdtemp(dir=base, prefix="fault-"))
            try:
                why = fault(d)
            except Exception as exc:  # noqa: BLE001 - a scenario that crashes is a failed scenario
                why = f"{type(exc).__name__}: {exc}"
            results.append((f"fault: {fault.__name__}", why))
            mark = "ok  " if not why else "SKIP" if why.startswith("SKIP") else "FAIL"
            print(f"{mark} {results[-1][0]} {why}", flush=True)
    inputs = [r for r in results if r[0].startswith("input")]
    faults = [r for r in results if r[0].startswith("fault")]
    print(f"\nbad inputs: {sum(not w for _, w in inputs)}/{len(inputs)} handled as promised")
    print(f"fault scenarios: {sum(not w for _, w in faults)}/{len(faults)} handled as promised")
    return 0 if all(not w for _, w in results) else 1


if __name__ == "__main__":
    sys.exit(main())
