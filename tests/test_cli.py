"""`cable-yaw run` as a user types it: success, multirun, and every bad input refused with one
line naming the field, exit status 2 and no output directory."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from omegaconf import OmegaConf

from cable_yaw import load_run


def cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "cable_yaw.cli", *args], capture_output=True, text=True, cwd=cwd, timeout=300
    )


def test_run_writes_log_metrics_and_hydra_record(tmp_path):
    out = tmp_path / "run"
    p = cli("run", "controller=gc", "traj=fast", "sim.t_end=1", f"hydra.run.dir={out}")
    assert p.returncode == 0, p.stderr
    assert "diverged" in p.stdout and str(out / "run.h5") in p.stdout.replace("\n", "")
    log = load_run(out / "run.h5")
    assert log.attrs["overrides"] == ["controller=gc", "traj=fast", "sim.t_end=1"]
    assert log.attrs["traj"] == "fast" and log.attrs["git_commit"]
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == log.attrs["status"] == "diverged"
    assert (out / ".hydra" / "config.yaml").exists()


def test_multirun_runs_every_job(tmp_path):
    sweep = tmp_path / "sweep"
    p = cli("run", "-m", "controller=gc,dygc", "gains.ky=0.1,0.3", "traj.period=10", "sim.t_end=0.5",
            f"hydra.sweep.dir={sweep}")  # fmt: skip
    assert p.returncode == 0, p.stderr
    jobs = sorted(d for d in sweep.iterdir() if d.is_dir() and (d / "run.h5").exists())
    assert len(jobs) == 4
    seen = {tuple(load_run(j / "run.h5").attrs["overrides"]) for j in jobs}
    assert ("controller=gc", "gains.ky=0.1", "traj.period=10", "sim.t_end=0.5") in seen


BAD = [
    (["controller=foo"], "controller"),
    (["traj=warp"], "traj"),
    (["gains.ky=-1"], "gains.ky"),
    (["gains.ky=abc"], "ky"),
    (["gains.kyy=1"], "kyy"),
    (["sim.attitude_hz=300"], "sim.attitude_hz"),
    (["sim.log_hz=7"], "sim.log_hz"),
    (["eval.window=[0,200]"], "eval.window"),
    (["heading.viewpoints=[[0,0],[1,1]]"], "heading.viewpoints"),
    (["plant.payload_mass=0"], "plant.payload_mass"),
    (["controller.allocation=greedy"], "controller.allocation"),
]


@pytest.mark.parametrize(("overrides", "field"), BAD)
def test_bad_input_is_refused_before_simulating(tmp_path, overrides, field):
    out = tmp_path / "never"
    p = cli("run", *overrides, f"hydra.run.dir={out}")
    assert p.returncode == 2, (p.stdout, p.stderr)
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("cable-yaw: error:") and field in lines[0], p.stderr
    assert not out.exists()


def test_unwritable_output_directory():
    """/proc cannot hold directories, even for root (CI runs as root, so a chmod would not do)."""
    p = cli("run", "sim.t_end=1", "hydra.run.dir=/proc/cable-yaw-run")
    assert p.returncode == 2 and "hydra.run.dir" in p.stderr and len(p.stderr.strip().splitlines()) == 1


def test_bad_sweep_fails_before_any_job(tmp_path):
    sweep = tmp_path / "sweep"
    p = cli("run", "-m", "controller=gc,dygc", "gains.ky=0.1,-1", f"hydra.sweep.dir={sweep}")
    assert p.returncode == 2 and "gains.ky" in p.stderr
    assert not sweep.exists()
    p = cli("run", "-m", "gains.ky=0.1,,", f"hydra.sweep.dir={sweep}")
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1
    assert not sweep.exists()


LATE_BAD = [
    (["gains.ky=0.1,0.3,-1", "controller=gc,dygc"], "gains.ky"),  # jobs 4 and 5 of 6
    (["gains.ky=0.1,0.3,-1", "controller=gc,dygc", "hydra.sweeper.max_batch_size=2"], "gains.ky"),  # batch 3
    (["controller=gc,nope"], "controller"),  # no such config: a composition error in job 1
    (["+experiment=gain_robustness_small", "gains.ky=0.1,2,-3"], "gains.ky"),  # the experiment's sweep
]


@pytest.mark.parametrize(("overrides", "field"), LATE_BAD)
def test_a_bad_late_job_stops_the_sweep_before_any_job_runs(tmp_path, overrides, field):
    sweep = tmp_path / "sweep"
    p = cli("run", "-m", *overrides, "sim.t_end=0.05", f"hydra.sweep.dir={sweep}")
    assert p.returncode == 2, (p.stdout, p.stderr)
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("cable-yaw: error:") and field in lines[0], p.stderr
    assert not sweep.exists() and "Launching" not in p.stdout


def test_unwritable_sweep_directory():
    p = cli("run", "-m", "gains.ky=0.1,0.3", "sim.t_end=0.05", "hydra.sweep.dir=/proc/cable-yaw-sweep")
    assert p.returncode == 2 and "hydra.sweep.dir" in p.stderr and len(p.stderr.strip().splitlines()) == 1


def test_unknown_command():
    p = cli("fly")
    assert p.returncode == 2 and "unknown command" in p.stderr


def _cpu_seconds(pid: int) -> float:
    """User + system CPU seconds of a running process (Linux /proc)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def test_ctrl_c_writes_what_was_simulated(tmp_path):
    import signal
    import time

    # a short run first, so that the interrupted one finds numba's cache warm and the interrupt
    # falls in the simulation, not in a compilation
    warm = subprocess.run(
        [sys.executable, "-m", "cable_yaw.cli", "run", "sim.t_end=1", f"hydra.run.dir={tmp_path / 'warm'}"],
        capture_output=True, text=True,
    )  # fmt: skip
    assert warm.returncode == 0, warm.stderr
    out = tmp_path / "run"
    proc = subprocess.Popen(
        [sys.executable, "-m", "cable_yaw.cli", "run", "sim.t_end=5000", f"hydra.run.dir={out}"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    deadline = time.time() + 120
    while not (out / ".hydra").exists() and time.time() < deadline:  # the job has started
        time.sleep(0.2)
    # interrupt after 2.5 s of the job's own CPU time, not of the wall clock: on a loaded machine
    # a fixed wall-clock wait can end before the first chunk has been simulated
    start = _cpu_seconds(proc.pid)
    while _cpu_seconds(proc.pid) - start < 2.5 and proc.poll() is None and time.time() < deadline:
        time.sleep(0.1)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    log = load_run(out / "run.h5")
    assert log.attrs["status"] == "interrupted"
    # what was simulated up to the interrupt is there (how far it got depends on the machine's
    # load: the interrupt may come before or after the yaw switch at t = 0)
    assert log.time.size > 1 and log.time[0] < log.time[-1] < 5000
    assert abs(log.attrs["status_time"] - log.time[-1]) < 1.0
    assert json.loads((out / "metrics.json").read_text())["status"] == "interrupted"


@pytest.mark.parametrize(
    "overrides",
    [[], ["controller=gc", "traj=fast", "gains.ky=0.7"], ["+experiment=gain_robustness_small"],
     ["eval.window=[1,2]", "plant.attachment_points=[[0,-1,0],[0,0,0],[0,1,0]]", "+extra=3"],
     ["traj=waypoints", "traj.times=[0,5,10,15,20]"], ["traj=step", "traj.size=-1"]],
)  # fmt: skip
def test_run_config_conversion_equals_omegaconf(overrides):
    """cli.to_run_config builds the dataclasses from plain containers; it must give exactly what
    OmegaConf.to_object gives (values, types, nested schemas, extra keys)."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir

    from cable_yaw.cli.app import CONF_DIR, _with_searchpath, to_run_config
    from cable_yaw.runs.provenance import config_yaml

    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        cfg = hydra_compose(
            config_name="config", overrides=_with_searchpath(overrides), return_hydra_config=True
        )
    plain = cfg.copy()
    OmegaConf.set_struct(plain, False)
    plain.pop("hydra")
    want, got = OmegaConf.to_object(plain), to_run_config(cfg)
    assert got == want and config_yaml(got) == config_yaml(want)
    assert vars(got).get("extra") == vars(want).get("extra")

    def leaves(x, path=""):
        if dataclasses.is_dataclass(x):
            x = {f.name: getattr(x, f.name) for f in dataclasses.fields(x)}
        if isinstance(x, dict):
            return [leaf for k, v in x.items() for leaf in leaves(v, f"{path}.{k}")]
        if isinstance(x, list):
            return [leaf for i, v in enumerate(x) for leaf in leaves(v, f"{path}[{i}]")]
        return [(path, type(x))]

    assert leaves(got) == leaves(want)
