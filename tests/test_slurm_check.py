"""The checks behind `make slurm-test` (tests/slurm/check_sweep.py) reject what they must: a resumed
job that ran again instead of being skipped, a job that did not say so, a rewritten log, a missing
task. (`make slurm-test` itself needs root or a cluster and is run by CI after `make test`.)"""

from __future__ import annotations

import importlib.util
import json
import os
import pickle
import subprocess
from pathlib import Path

import pytest
from hydra.core.utils import JobReturn, JobStatus

from cable_yaw.cli.app import skipped_line

SLURM = Path(__file__).parent / "slurm"


def _check_sweep():
    spec = importlib.util.spec_from_file_location("check_sweep", SLURM / "check_sweep.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


check_sweep = _check_sweep()


def _first_run(sweep: Path, n: int) -> dict:
    """A sweep folder as the first run leaves it (logs and one finished submitit array)."""
    for i in range(n):
        (sweep / str(i)).mkdir(parents=True)
        (sweep / str(i) / "run.h5").write_bytes(b"log")
        (sweep / ".submitit" / f"1_{i}").mkdir(parents=True)
    return check_sweep.snapshot(sweep)


def _task(sweep: Path, name: str, value, status=JobStatus.COMPLETED, line: str | None = "skipped") -> None:
    d = sweep / ".submitit" / name
    d.mkdir(parents=True)
    ret = JobReturn(status=status, _return_value=value)
    (d / f"{name}_0_result.pkl").write_bytes(pickle.dumps(("success", ret)))
    if line == "skipped":
        text = skipped_line("[0] controller=gc", "completed", "/x/0") + "\n"
    else:
        text = f"[0] controller=gc: {line} (/x/0)\n" if line else "[0] ok\n"
    (d / f"{name}_0_log.out").write_text("submitit INFO - Starting\n" + text, encoding="utf-8")


def test_resumed_accepts_skipped_jobs(tmp_path, capsys):
    before = _first_run(tmp_path, 2)
    _task(tmp_path, "2_0", "skipped")
    _task(tmp_path, "2_1", "skipped")
    (tmp_path / ".submitit" / "2").mkdir()  # submitit's array folder: not a task
    check_sweep.check_resumed(tmp_path, 2, before)
    assert "all 2 jobs skipped" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("case", "reason"),
    [
        ("ran_again", "'completed', 0 'skipped' lines"),
        ("no_line", "'skipped', 0 'skipped' lines"),
        ("failed", "FAILED"),
        ("rewritten", "rewritten"),
        ("missing_task", "submitted 1 array tasks"),
    ],
)
def test_resumed_rejects(tmp_path, capsys, case, reason):
    before = _first_run(tmp_path, 2)
    _task(tmp_path, "2_0", "skipped")
    if case == "ran_again":
        _task(tmp_path, "2_1", "completed", line="completed")
    elif case == "no_line":
        _task(tmp_path, "2_1", "skipped", line=None)
    elif case == "failed":
        _task(tmp_path, "2_1", RuntimeError("boom"), status=JobStatus.FAILED)
    elif case == "rewritten":
        _task(tmp_path, "2_1", "skipped")
        p = tmp_path / "1" / "run.h5"
        st = p.stat()
        p.write_bytes(b"new")
        os.utime(p, ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000))
    with pytest.raises(SystemExit) as exc:
        check_sweep.check_resumed(tmp_path, 2, json.loads(json.dumps(before)))
    assert exc.value.code == 1
    err = capsys.readouterr().err
    assert "FAIL" in err and reason in err, err


def test_script_parses():
    p = subprocess.run(["bash", "-n", str(SLURM / "slurm_test.sh")], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
