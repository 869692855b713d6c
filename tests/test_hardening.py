"""Issue 10's defects, each reproduced: resumed sweeps and campaigns rerun what is not a result
(interrupted, failed, other code, a dirty tree); Ctrl-C while the log is written; two processes
and one run folder; values and environments that ended in tracebacks; a diverged run with
infinities; labels used as paths; tables with overrides that change their meaning; and the
smaller ones (a FIFO, a log declaring a huge dataset, an empty sweep folder, Ctrl-C in `tables`,
override errors without a reason, an override given twice, a 20 kB value in an error line)."""

from __future__ import annotations

import fcntl
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from cable_yaw import load_run
from cable_yaw.io.runlog import RunLogError, write_run

SHORT = ["traj.period=10", "sim.t_end=0.5"]  # lap 1 of the fast path, then 0.5 s: ~0.1 s per job
ROOT = Path(__file__).resolve().parents[1]


def cli(*args: str, cwd: Path | None = None, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "cable_yaw.cli", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=timeout,
    )


def popen(*args: str, cwd: Path | None = None) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=cwd
    )


def wait_for(predicate, proc: subprocess.Popen | None = None, timeout: float = 120.0) -> None:
    deadline = time.time() + timeout
    while not predicate():
        if proc is not None and proc.poll() is not None:
            raise AssertionError(f"the process ended first: {proc.communicate()[1][-3000:]}")
        if time.time() > deadline:
            raise AssertionError("timed out")
        time.sleep(0.05)


def one_error_line(p: subprocess.CompletedProcess | tuple, code: int = 2) -> str:
    rc, err = (p.returncode, p.stderr) if isinstance(p, subprocess.CompletedProcess) else p
    lines = [ln for ln in err.strip().splitlines() if not ln.startswith("cable-yaw: warning")]
    assert rc == code, err[-3000:]
    assert len(lines) == 1 and lines[0].startswith("cable-yaw: error:"), err[-3000:]
    assert "Traceback" not in err
    return lines[0]


def job_dirs(sweep: Path) -> list[Path]:
    return sorted((d for d in sweep.iterdir() if d.is_dir() and d.name.isdigit()), key=lambda d: int(d.name))


def restamp(job: Path, **attrs) -> None:
    """Rewrite a job's log and metrics with some root attributes changed (e.g. its status)."""
    log = load_run(job / "run.h5")
    new = {k: v for k, v in log.attrs.items()} | attrs
    write_run(job / "run.h5", log.datasets(), new)
    metrics = json.loads((job / "metrics.json").read_text())
    metrics["status"] = new["status"]
    (job / "metrics.json").write_text(json.dumps(metrics))


@pytest.fixture
def commit(monkeypatch):
    """The code version the runner stamps and the reuse rule compares, set by the test."""
    from cable_yaw.runs import campaign, provenance

    def set_commit(value: str) -> None:
        monkeypatch.setattr(provenance, "git_commit", lambda: value)
        monkeypatch.setattr(campaign, "git_commit", lambda: value)

    set_commit("feedc0de")
    return set_commit


def sweep_in_process(sweep: Path, capsys) -> tuple[int, str]:
    from cable_yaw import cli as cli_module

    code = cli_module.main(["run", "-m", "gains.ky=0.1,0.3", *SHORT, f"hydra.sweep.dir={sweep}"])
    return code, capsys.readouterr().out


# ---- 1 and 3: one reuse rule: a result, the same config, the same clean code version ----------------


def test_a_resumed_sweep_reruns_interrupted_and_failed_jobs(tmp_path, commit, capsys):
    sweep = tmp_path / "s"
    code, out = sweep_in_process(sweep, capsys)
    assert code == 0 and out.count("skipped") == 0
    jobs = job_dirs(sweep)
    restamp(jobs[0], status="interrupted", status_reason="interrupted by the user (Ctrl-C)")
    code, out = sweep_in_process(sweep, capsys)
    assert code == 0
    assert "[0]" in out and "[0] gains.ky=0.1 traj.period=10 sim.t_end=0.5: skipped" not in out, out
    assert out.count("skipped") == 1  # job 1, a result of the same config and code
    assert load_run(jobs[0] / "run.h5").attrs["status"] in ("completed", "diverged")
    (jobs[1] / "metrics.json").write_text(json.dumps({"status": "error", "status_reason": "boom"}))
    code, out = sweep_in_process(sweep, capsys)
    assert out.count("skipped") == 1  # job 0 now; the failed job 1 ran again
    assert json.loads((jobs[1] / "metrics.json").read_text())["status"] in ("completed", "diverged")


def test_a_resumed_sweep_reruns_jobs_of_another_or_unknown_code_version(tmp_path, commit, capsys):
    sweep = tmp_path / "s"
    assert sweep_in_process(sweep, capsys)[0] == 0
    assert sweep_in_process(sweep, capsys)[1].count("skipped") == 2  # same code: reused
    for version in ("0ther", "0ther-dirty", "unknown"):  # edited (and committed) code; a dirty tree
        commit(version)
        out = sweep_in_process(sweep, capsys)[1]
        assert out.count("skipped") == 0, (version, out)
    commit("0ther-dirty")
    assert sweep_in_process(sweep, capsys)[1].count("skipped") == 0  # a dirty tree never reuses


def test_a_campaign_reruns_an_interrupted_run(tmp_path, commit):
    from cable_yaw import compose
    from cable_yaw.runs import campaign

    ov = ["traj=fast", "sim.t_end=0.5"]
    job = campaign.Job("j", compose(ov), ov)
    first = campaign.run_campaign([job], tmp_path)["j"]
    restamp(first.path.parent, status="interrupted", status_reason="interrupted by the user (Ctrl-C)")
    again = campaign.run_campaign([job], tmp_path)["j"]
    assert not again.reused and again.status in ("completed", "diverged")
    assert campaign.run_campaign([job], tmp_path)["j"].reused  # now a result


def test_sweeps_and_campaigns_ask_the_one_reuse_rule(tmp_path, commit, capsys, monkeypatch):
    from cable_yaw import compose
    from cable_yaw.runs import campaign

    asked = []
    real = campaign.reusable_status
    monkeypatch.setattr(campaign, "reusable_status", lambda *a, **k: asked.append(a[0]) or real(*a, **k))
    sweep_in_process(tmp_path / "s", capsys)
    ov = ["traj=fast", "sim.t_end=0.5"]
    campaign.run_campaign([campaign.Job("j", compose(ov), ov)], tmp_path / "c")
    assert len(asked) == 3 and {Path(a).parent for a in asked} == {tmp_path / "s", tmp_path / "c"}


# ---- 2: Ctrl-C while the log is written; temporaries of killed processes ------------------------------

SLOW_WRITE = """
import sys, time
from pathlib import Path
from cable_yaw.io import runlog
real = runlog.atomic_write
marker = Path(sys.argv[1])
def slow(path, write, fsync=True):
    def write_then_wait(tmp):
        write(tmp)
        marker.touch()  # the temporary file is written: Ctrl-C arrives now
        time.sleep(3.0)
    return real(path, write_then_wait, fsync)
runlog.atomic_write = slow
from cable_yaw.cli import main
sys.exit(main(sys.argv[2:]))
"""


@pytest.mark.parametrize("multirun", [False, True])
def test_ctrl_c_while_the_log_is_written_keeps_the_log_and_exits_130(tmp_path, multirun):
    marker, out = tmp_path / "writing", tmp_path / "out"
    args = ["run", *SHORT, f"hydra.run.dir={out}"]
    if multirun:
        args = ["run", "-m", "gains.ky=0.1,0.3", *SHORT, f"hydra.sweep.dir={out}"]
    script = tmp_path / "slow_write.py"
    script.write_text(SLOW_WRITE)
    proc = popen(str(script), str(marker), *args)
    wait_for(marker.exists, proc)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err[-3000:]
    assert "Exception ignored" not in err and "Traceback" not in err, err[-3000:]
    run_dir = out / "0" if multirun else out
    log = load_run(run_dir / "run.h5")  # the run that had finished is kept, whole
    assert log.attrs["status"] in ("completed", "diverged")
    assert json.loads((run_dir / "metrics.json").read_text())["status"] == log.attrs["status"]
    assert not list(run_dir.glob(".*.tmp-*"))
    if multirun:
        assert not (out / "1").exists() or not (out / "1" / "run.h5").exists()  # the sweep stopped


SLOW_ASSEMBLY = """
import sys, time
from pathlib import Path
from cable_yaw.sim import runner
real = runner.assemble_datasets
marker = Path(sys.argv[1])
def slow(*args):
    marker.touch()  # the loop has ended, the log is not yet written: Ctrl-C arrives now
    time.sleep(3.0)
    return real(*args)
runner.assemble_datasets = slow
from cable_yaw.cli import main
sys.exit(main(sys.argv[2:]))
"""


def test_ctrl_c_between_the_loop_and_the_log_keeps_the_run(tmp_path):
    """The window between the end of the simulation loop and the writing of the log (assembling
    the datasets, closing the progress bar) is part of the critical section: a Ctrl-C there keeps
    the finished run and exits 130."""
    marker, out = tmp_path / "assembling", tmp_path / "out"
    script = tmp_path / "slow_assembly.py"
    script.write_text(SLOW_ASSEMBLY)
    proc = popen(str(script), str(marker), "run", *SHORT, f"hydra.run.dir={out}")
    wait_for(marker.exists, proc)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err[-3000:]
    assert "Traceback" not in err, err[-3000:]
    log = load_run(out / "run.h5")
    assert log.attrs["status"] in ("completed", "diverged")
    assert json.loads((out / "metrics.json").read_text())["status"] == log.attrs["status"]


def test_stale_temporaries_are_removed_and_a_live_process_s_are_kept(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True)
    stale = out / f".run.h5.tmp-{int(dead.stdout)}"
    live_proc = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        live = out / f".metrics.json.tmp-{live_proc.pid}"
        stale.write_bytes(b"x" * 1000)
        live.write_bytes(b"y")
        p = cli("run", *SHORT, f"hydra.run.dir={out}")
        assert p.returncode == 0, p.stderr[-2000:]
        assert not stale.exists() and live.exists()
    finally:
        live_proc.kill()
        live_proc.wait()


# ---- 4: one run per folder; default folders that do not meet -------------------------------------------


def test_a_second_process_in_a_held_run_folder_is_refused(tmp_path):
    out = tmp_path / "run"
    first = popen("-m", "cable_yaw.cli", "run", "sim.t_end=3000", "sim.log_hz=10", f"hydra.run.dir={out}")
    try:
        wait_for(lambda: (out / ".hydra" / "overrides.yaml").exists(), first)
        p = cli("run", "gains.ky=0.7", *SHORT, f"hydra.run.dir={out}")
        line = one_error_line(p)
        assert "another cable-yaw process" in line and str(out) in line
        assert "gains.ky=0.7" not in (out / ".hydra" / "overrides.yaml").read_text()  # its record kept
    finally:
        first.send_signal(signal.SIGINT)
        first.communicate(timeout=120)
    assert first.returncode == 130
    assert load_run(out / "run.h5").attrs["overrides"] == ["sim.t_end=3000", "sim.log_hz=10"]


def test_a_held_sweep_folder_is_refused(tmp_path):
    sweep = tmp_path / "s"
    sweep.mkdir()
    fd = os.open(sweep / ".sweep.lock", os.O_RDWR | os.O_CREAT)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)  # another process's sweep
        p = cli("run", "-m", "gains.ky=0.1,0.3", *SHORT, f"hydra.sweep.dir={sweep}")
        assert "another cable-yaw process" in one_error_line(p)
        assert not (sweep / "0").exists() and not (sweep / "multirun.yaml").exists()
    finally:
        os.close(fd)


def test_default_run_folders_of_the_same_second_differ():
    from hydra import compose, initialize_config_dir

    from cable_yaw.cli.app import CONF_DIR

    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        dirs = {str(compose("config", return_hydra_config=True).hydra.run.dir) for _ in range(3)}
        sweeps = {str(compose("config", return_hydra_config=True).hydra.sweep.dir) for _ in range(3)}
    assert len(dirs) == 3 and len(sweeps) == 3


# ---- 5, 7, 8, 9: one line and exit 2 instead of a traceback (nothing written) ---------------------------

BAD_RUNS = [
    (["traj.ascent_time=1e308"], "traj.ascent_time"),
    (["sim.t_end=1e9"], "sim.t_end"),  # log buffers of 2.8e5 GB
    (["traj.name=" + "x" * 300], "traj.name"),  # a folder name too long
    (["hydra.run.dir=" + "y" * 300], "hydra.run.dir"),
    (["traj.name=a/../../x"], "traj.name"),  # a label used as a path
    (["hydra.run.dir="], "hydra.run.dir"),  # would write into the working directory
    (["sim.t_end=abc"], "Float"),  # the reason of "Error merging override"
    (["gains.ky=[1,2]"], "gains.ky"),
]


@pytest.mark.parametrize(("overrides", "field"), BAD_RUNS)
def test_a_bad_run_is_one_line_and_nothing_written(tmp_path, overrides, field):
    out = tmp_path / "never"
    args = list(overrides)
    if not any(o.startswith("hydra.run.dir") for o in overrides):
        args.append(f"hydra.run.dir={out}")
    p = cli("run", *args, cwd=tmp_path, timeout=120)
    line = one_error_line(p)
    assert field in line and len(line) < 500, line
    assert not out.exists() and not (tmp_path / "run.h5").exists() and not (tmp_path / "outputs").exists()
    assert not (tmp_path.parent / "x").exists()


def test_a_bad_launcher_option_is_one_line(tmp_path):
    sweep = tmp_path / "s"
    p = cli("run", "-m", "hydra/launcher=joblib", "hydra.launcher.n_jobs=0", "gains.ky=0.1,0.3", *SHORT,
            f"hydra.sweep.dir={sweep}")  # fmt: skip
    assert "n_jobs" in one_error_line(p)


def test_a_20_kb_value_is_cut_in_the_error_line(tmp_path):
    p = cli("run", "traj.name=" + "z" * 20000, f"hydra.run.dir={tmp_path / 'x'}")
    line = one_error_line(p)
    assert len(line) < 500 and "characters, cut" in line


@pytest.mark.parametrize(
    ("args", "field"),
    [
        (["gains.ky=-1"], "gains.ky"),  # validated like `run`
        (["traj.ascent_time=1e308"], "traj.ascent_time"),
        (["traj=fast"], "traj"),  # "Table 5 — slow" would hold fast runs
        (["traj.period=12"], "traj.period"),
        (["controller.allocation=clip"], "controller.allocation"),
        (["controller=gc"], "controller"),
    ],
)
@pytest.mark.parametrize("command", ["tables", "figures"])
def test_tables_and_figures_refuse_bad_or_meaning_changing_overrides(tmp_path, command, args, field):
    p = cli(command, *args, "--out", str(tmp_path / "t"), cwd=tmp_path, timeout=120)
    assert field in one_error_line(p)
    assert not (tmp_path / "t").exists() and not (tmp_path / "outputs").exists()


def test_extra_table_overrides_label_the_tables():
    from cable_yaw.runs.tables_job import extra_label

    assert "gains.ky=0.5" in extra_label(["gains.ky=0.5"]) and "NOT the paper" in extra_label(["a=1"])
    assert extra_label([]) == ""


def test_plot_out_under_a_file_and_a_fifo(tmp_path):
    run_dir = tmp_path / "r"
    assert cli("run", *SHORT, f"hydra.run.dir={run_dir}").returncode == 0
    (tmp_path / "file").write_text("")
    assert "--out" in one_error_line(cli("plot", str(run_dir), "--out", str(tmp_path / "file" / "figs")))
    fifo = tmp_path / "run.h5"
    os.mkfifo(fifo)
    assert "not a regular file" in one_error_line(cli("plot", str(fifo), timeout=60))


def test_a_log_declaring_a_huge_dataset_is_refused_before_reading(tmp_path):
    from tests.synthetic import make_attrs, make_datasets

    path = write_run(tmp_path / "huge.h5", make_datasets(), make_attrs())
    with h5py.File(path, "a") as f:
        for name in ("time", "tau"):
            del f[name]
            f.create_dataset(name, shape=(10**11,), dtype="f8")  # 800 GB declared, nothing stored
    with pytest.raises(RunLogError, match="shape|declares"):
        load_run(path)


def test_sweep_report_of_an_empty_or_non_sweep_folder(tmp_path):
    (tmp_path / "empty").mkdir()
    line = one_error_line(cli("sweep-report", str(tmp_path / "empty")))
    assert "no sweep job" in line and "multirun.yaml" in line
    assert not (tmp_path / "empty" / "report").exists()


def test_an_override_given_twice_is_used_and_said(tmp_path):
    out = tmp_path / "r"
    p = cli("run", "gains.ky=0.1", "gains.ky=0.3", *SHORT, f"hydra.run.dir={out}")
    assert p.returncode == 0 and "gains.ky given 2 times" in p.stderr
    metrics = json.loads((out / "metrics.json").read_text())
    assert any("gains.ky" in w for w in metrics["warnings"])
    assert load_run(out / "run.h5").attrs["config"]["gains"]["ky"] == 0.3  # Hydra's: the last one


# ---- 5: a full disk -----------------------------------------------------------------------------------


def test_a_full_disk_while_writing_is_one_line_naming_the_path(tmp_path, monkeypatch, capsys):
    import errno

    from cable_yaw import cli as cli_module
    from cable_yaw.runs import run as runner

    def full(path, *a, **k):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(runner, "write_run", full)
    out = tmp_path / "r"
    code = cli_module.main(["run", *SHORT, f"hydra.run.dir={out}"])
    err = capsys.readouterr().err
    assert code == 1 and "No space left on device" in err and str(out / "run.h5") in err
    assert len(err.strip().splitlines()) == 1


@pytest.fixture
def tiny_fs(tmp_path):
    """A 2 MB tmpfs (needs root and mount; skipped where either is missing)."""
    mnt = tmp_path / "tiny"
    mnt.mkdir()
    p = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=2m", "tmpfs", str(mnt)], capture_output=True)
    if p.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs: {p.stderr.decode().strip()}")
    yield mnt
    subprocess.run(["umount", str(mnt)], check=False)


def test_a_log_larger_than_the_free_disk_is_refused_before_simulating(tiny_fs):
    p = cli("run", "traj.period=10", "sim.t_end=5", f"hydra.run.dir={tiny_fs / 'r'}")
    line = one_error_line(p)
    assert "disk" in line and str(tiny_fs) in line


def test_a_sweep_on_a_full_disk_records_what_failed(tiny_fs):
    # each log (~0.75 MB at 10 Hz) fits the free disk when the sweep is checked; the disk fills as
    # the jobs write: the jobs that find no room are recorded as failed, the sweep goes on
    p = cli("run", "-m", "gains.ky=0.1,0.2,0.3,0.4", "traj.period=10", "sim.t_end=5", "sim.log_hz=10",
            f"hydra.sweep.dir={tiny_fs / 's'}")  # fmt: skip
    assert p.returncode == 0 and "Traceback" not in p.stderr, p.stderr[-3000:]
    status = {}
    for job in job_dirs(tiny_fs / "s"):
        status[job.name] = json.loads((job / "metrics.json").read_text())
        if status[job.name]["status"] != "error":
            assert load_run(job / "run.h5").attrs["status"] == status[job.name]["status"]  # whole
    failed = [m for m in status.values() if m["status"] == "error"]
    assert failed and all("disk" in m["status_reason"] for m in failed), status
    assert not list((tiny_fs / "s").glob("*/.*.tmp-*"))


# ---- 6: a diverged run with infinities leaves its log --------------------------------------------------


def test_a_diverged_run_with_infinite_values_leaves_its_log(tmp_path, monkeypatch):
    from cable_yaw import compose
    from cable_yaw.runs import run as runner
    from cable_yaw.sim.runner import prepare

    real = runner.simulate

    def overflowing(pp, progress=None, after_loop=None):
        result = real(pp, progress, after_loop)
        result.datasets["payload/velocity"][-1, 0] = np.inf  # the state overflowed
        result.status, result.status_reason = "diverged", "payload position error exceeded the limit"
        return result

    monkeypatch.setattr(runner, "simulate", overflowing)
    result = runner.run(prepare(compose(SHORT)), tmp_path / "r", show=False)
    log = load_run(tmp_path / "r" / "run.h5")
    assert log.attrs["status"] == "diverged" == result.status
    assert "infinite" in log.attrs["status_reason"]
    assert np.isnan(log["payload/velocity"][-1, 0])
    assert json.loads((tmp_path / "r" / "metrics.json").read_text())["status"] == "diverged"


# ---- 9: Ctrl-C stops `tables` ---------------------------------------------------------------------------


def test_ctrl_c_stops_tables_and_its_partial_run_is_not_reused(tmp_path):
    out = tmp_path / "t"
    args = ["-m", "cable_yaw.cli", "tables", "sim.t_end=20000", "sim.log_hz=1", "--out", str(out)]
    proc = popen(*args)
    wait_for(lambda: (out / "runs").exists() and any((out / "runs").iterdir()), proc)
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    try:
        _, err = proc.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        raise AssertionError("tables went on after Ctrl-C") from None
    assert proc.returncode == 130 and "Traceback" not in err, err[-3000:]
    runs = [d for d in (out / "runs").iterdir() if (d / "run.h5").exists()]
    # the run Ctrl-C stopped is logged as interrupted (or, stopped before its first sample, not at all)
    assert len(runs) <= 1 and all(load_run(r / "run.h5").attrs["status"] == "interrupted" for r in runs)
    assert not (out / "tables.md").exists()
