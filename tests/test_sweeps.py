"""Sweeps: Hydra multirun with the basic, joblib and submitit_local launchers; re-runs skip
finished jobs; a failing job is recorded and never stops the sweep; sweep-report copes with a
partly finished sweep and broken jobs."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from omegaconf import OmegaConf

from cable_yaw import load_run
from cable_yaw.analysis.sweeps import collect, sweep_report

SHORT = ["traj.period=10", "sim.t_end=0.5"]  # lap 1 of the fast path, then 0.5 s: ~0.1 s per job


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "cable_yaw.cli", *args], capture_output=True, text=True, timeout=600
    )


def job_dirs(sweep: Path) -> list[Path]:
    return sorted((d for d in sweep.iterdir() if d.is_dir() and d.name.isdigit()), key=lambda d: int(d.name))


@pytest.mark.parametrize("launcher", ["joblib", "submitit_local"])
def test_parallel_launchers_run_every_job(tmp_path, launcher):
    sweep = tmp_path / launcher
    extra = ["hydra.launcher.n_jobs=2"] if launcher == "joblib" else ["hydra.launcher.timeout_min=10"]
    p = cli("run", "-m", "controller=gc,dygc", "gains.ky=0.1,0.3", *SHORT, f"hydra/launcher={launcher}",
            *extra, f"hydra.sweep.dir={sweep}")  # fmt: skip
    assert p.returncode == 0, p.stderr[-2000:]
    done = [d for d in sweep.rglob("metrics.json")]
    assert len(done) == 4
    assert {json.loads(f.read_text())["status"] for f in done} <= {"completed", "diverged"}


def test_rerun_skips_finished_jobs_and_named_experiment(tmp_path, monkeypatch, capsys):
    """In-process, the code version pinned: reuse needs a clean tree, which a test run of edited
    code is not (tests/test_hardening.py holds the version rule itself)."""
    from cable_yaw import cli as cli_module
    from cable_yaw.runs import campaign, provenance

    monkeypatch.setattr(provenance, "git_commit", lambda: "feedc0de")
    monkeypatch.setattr(campaign, "git_commit", lambda: "feedc0de")
    sweep = tmp_path / "s"
    args = ["run", "-m", "+experiment=gain_robustness_small", "gains.kb=2.5", "gains.ky=0.1,0.3", *SHORT]
    assert cli_module.main([*args, f"hydra.sweep.dir={sweep}"]) == 0
    jobs = job_dirs(sweep)
    assert len(jobs) == 4  # controller (from the experiment) x gains.ky (command line replaces it)
    stamp = {j: (j / "run.h5").stat().st_mtime_ns for j in jobs}
    (jobs[1] / "run.h5").unlink()  # as if the sweep had been interrupted during job 1
    # what a system crash could leave of files written without fsync: truncated or empty
    (jobs[2] / "metrics.json").write_text("")
    data = (jobs[3] / "run.h5").read_bytes()
    (jobs[3] / "run.h5").write_bytes(data[: len(data) // 2])
    capsys.readouterr()
    assert cli_module.main([*args, f"hydra.sweep.dir={sweep}"]) == 0
    assert capsys.readouterr().out.count("skipped") == 1 and (jobs[1] / "run.h5").exists()
    assert (jobs[0] / "run.h5").stat().st_mtime_ns == stamp[jobs[0]]
    for j in jobs[1:]:
        assert (
            load_run(j / "run.h5").attrs["status"] == json.loads((j / "metrics.json").read_text())["status"]
        )


def test_a_failing_job_is_recorded_and_the_sweep_goes_on(tmp_path, monkeypatch):
    """Inject a failure into one job (a plant that raises) through the task function itself."""
    from cable_yaw import cli as cli_module
    from cable_yaw.runs import run as runner

    real_run = runner.run

    def flaky(pp, out_dir, **kw):
        if pp.cfg.gains.ky == 0.2:
            raise RuntimeError("simulated failure in job")
        return real_run(pp, out_dir, **kw)

    monkeypatch.setattr(runner, "run", flaky)
    sweep = tmp_path / "f"
    code = cli_module.main(["run", "-m", "gains.ky=0.1,0.2,0.3", *SHORT, f"hydra.sweep.dir={sweep}"])
    assert code == 0
    status = {json.loads((j / "metrics.json").read_text())["status"] for j in job_dirs(sweep)}
    assert "error" in status and len(job_dirs(sweep)) == 3
    assert (job_dirs(sweep)[2] / "run.h5").exists()  # the job after the failure ran


def test_a_sweep_composes_each_job_once(tmp_path, monkeypatch):
    """Our sweeper composes each job once, validates it and runs that config (Hydra's basic sweeper
    composed it twice more: in validate_batch_is_legal and in the launcher; 15 compositions here).
    The constant 3: cli.validate's composition of the fixed overrides, Hydra's mode check and its
    master config."""
    from hydra._internal.config_loader_impl import ConfigLoaderImpl

    from cable_yaw import cli as cli_module
    from cable_yaw import load_run

    composed = []
    real = ConfigLoaderImpl.load_configuration

    def counting(self, *args, **kwargs):
        composed.append(kwargs.get("overrides", args[1] if len(args) > 1 else None))
        return real(self, *args, **kwargs)

    monkeypatch.setattr(ConfigLoaderImpl, "load_configuration", counting)
    sweep = tmp_path / "once"
    code = cli_module.main(
        ["run", "-m", "controller=gc,dygc", "gains.ky=0.1,0.3", *SHORT, f"hydra.sweep.dir={sweep}"]
    )
    assert code == 0
    assert len(composed) <= 4 + 3, composed
    jobs = job_dirs(sweep)
    expected = [[f"controller={c}", f"gains.ky={k}", *SHORT] for c in ("gc", "dygc") for k in ("0.1", "0.3")]
    assert [
        load_run(j / "run.h5").attrs["overrides"] for j in jobs
    ] == expected  # each job got its own config
    assert [OmegaConf.load(j / ".hydra" / "hydra.yaml").hydra.job.num for j in jobs] == [0, 1, 2, 3]


@pytest.mark.parametrize(
    "sweep_args",
    [
        ["controller=gc,dygc", "gains.ky=0.1,0.3,1", "gains.kb=2,3"],  # groups x two value keys
        ["+experiment=gain_robustness_small", "gains.kb=2.5"],  # a named sweep (add of a group)
        ["eval.window=[0,0.2],[0.1,0.3]", "traj.period=20,21", "sim.log_hz=50,100"],  # lists, interpolations
        ["gains.ky=0.1,0.2", "+extra=1,2", "hydra.job.config.override_dirname.exclude_keys=[gains.ky]"],
    ],
)
def test_derived_job_configs_equal_their_composition(tmp_path, monkeypatch, sweep_args):
    """The sweeper derives the configs of a value sweep from one composed job per family; each
    derived config must equal what Hydra composes for that job (every job checked here)."""
    from cable_yaw import cli as cli_module
    from cable_yaw.cli import app
    from hydra_plugins.cable_yaw_sweeper.sweeper import JobComposer

    monkeypatch.setattr(JobComposer, "check_every_job", True)
    monkeypatch.setattr(JobComposer, "mismatches", [])
    # `+extra=...` adds a key the schema lacks, which the CLI refuses (tests/test_hardening.py); the
    # sweeper's derivation of such adds is what is tested here
    monkeypatch.setattr(app, "check_known_keys", lambda cfg: None)
    derived = []
    real = JobComposer._derive
    monkeypatch.setattr(JobComposer, "_derive", lambda self, *a: derived.append(1) or real(self, *a))
    code = cli_module.main(["run", "-m", *sweep_args, *SHORT, f"hydra.sweep.dir={tmp_path / 's'}"])
    assert code == 0 and JobComposer.mismatches == []
    assert len(derived) >= len(job_dirs(tmp_path / "s")) // 2  # the fast path was taken


class CountingLoader:
    """Stands in for Hydra's config loader in a worker: counts the jobs it had to compose."""

    composed = 0

    def load_sweep_config(self, master_config, sweep_overrides):
        CountingLoader.composed += 1
        return OmegaConf.create({"composed": list(sweep_overrides)})


def test_parallel_launchers_get_the_kept_configs_not_a_copy_per_job():
    """joblib and submitit pickle the launcher, and its config loader, with every job they ship to a
    worker: what is shipped is a directory name, not the kept configs; the worker reads its job's
    config from there and composes only a job it was not given."""
    import pickle

    from hydra import compose, initialize_config_dir

    from cable_yaw.cli.app import CONF_DIR
    from hydra_plugins.cable_yaw_sweeper.sweeper import PrecomposedConfigLoader

    jobs = [[f"gains.ky={k}"] for k in ("0.1", "0.2", "0.3")]
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        configs = [compose(config_name="config", overrides=job, return_hydra_config=True) for job in jobs]
    CountingLoader.composed = 0
    parent = PrecomposedConfigLoader(CountingLoader())
    for job, cfg in zip(jobs, configs, strict=True):
        parent.keep(job, cfg)

    def same(a, b) -> bool:  # unresolved: ${now:...} (sub-second) resolves anew on every comparison
        return OmegaConf.to_container(a, resolve=False) == OmegaConf.to_container(b, resolve=False)

    assert same(parent.load_sweep_config(None, jobs[0]), configs[0])  # in-process (the basic launcher)
    shipped = pickle.dumps(parent)
    assert len(shipped) < 2000 < len(pickle.dumps(configs[1]))
    worker = pickle.loads(shipped)
    assert same(worker.load_sweep_config(None, jobs[2]), configs[2])
    assert same(worker.load_sweep_config(None, jobs[1]), configs[1]) and CountingLoader.composed == 0
    assert parent.load_sweep_config(None, jobs[0]) == {"composed": jobs[0]}  # used up: composed
    assert CountingLoader.composed == 1
    parent.close()  # the sweep is over: the directory is gone, a late worker would compose
    assert pickle.loads(shipped).load_sweep_config(None, jobs[1]) == {"composed": jobs[1]}


def test_sweep_report_on_a_partial_sweep_with_broken_jobs(tmp_path):
    sweep = tmp_path / "r"
    p = cli("run", "-m", "controller=gc,dygc", "gains.ky=0.1,0.3,1", *SHORT, f"hydra.sweep.dir={sweep}")
    assert p.returncode == 0, p.stderr[-2000:]
    jobs = job_dirs(sweep)
    (jobs[0] / "run.h5").write_bytes(b"not an hdf5 file")  # corrupt log
    (jobs[0] / "metrics.json").unlink()
    (jobs[1] / "metrics.json").write_text("{ half-writ")  # half-written metrics
    (jobs[2] / "run.h5").unlink()
    (jobs[2] / "metrics.json").unlink()  # not run yet
    df = collect(sweep)
    assert list(df["status"][:3]) == ["broken", "broken", "pending"]
    assert set(df["status"][3:]) <= {"completed", "diverged"}
    p = cli("sweep-report", str(sweep))
    assert p.returncode == 0, p.stderr
    report = sweep / "report"
    assert (report / "sweep.csv").exists() and (report / "sweep.md").exists()
    assert (report / "divergence_map.png").exists() and any(report.glob("metric_*.png"))
    text = (report / "sweep.md").read_text()
    assert "broken" in text and "gains.ky" in text


def test_sweep_report_needs_a_directory(tmp_path):
    p = cli("sweep-report", str(tmp_path / "nope"))
    assert p.returncode == 2 and "MULTIRUN_DIR" in p.stderr


def test_swept_parameters_and_rows(tmp_path):
    sweep = tmp_path / "p"
    p = cli("run", "-m", "controller=gc,dygc", "gains.kb=2.0,3.0", "gains.ky=0.2,0.4", *SHORT,
            f"hydra.sweep.dir={sweep}")  # fmt: skip
    assert p.returncode == 0, p.stderr[-2000:]
    df, paths = sweep_report(sweep)
    assert len(df) == 8 and {"gains.kb", "gains.ky", "controller"} <= set(df.columns)
    assert any(p.name.startswith("metric_quadrotor_tilt_rmse_deg") for p in paths)


def test_slurm_launcher_config_composes():
    p = cli("run", "hydra/launcher=slurm", "--cfg", "hydra")
    assert p.returncode == 0, p.stderr
    assert "SlurmLauncher" in p.stdout and "array_parallelism: 64" in p.stdout


def test_plot_metric_over_a_group_swept_by_name(tmp_path):
    """A config group swept by option name (``disturbance=paper,none``) is plotted over its
    options (it used to raise converting 'none' to float); a numeric one over its values."""
    from cable_yaw.analysis.sweeps import plot_metric

    df = pd.DataFrame(
        {
            "controller": ["gc", "gc", "dygc", "dygc"],
            "disturbance": ["paper", "none", "paper", "none"],
            "gains.ky": [0.1, 0.3, 0.1, 0.3],
            "min_tension": [3.9, 4.1, 3.8, 4.0],
        }
    )
    for param in ("disturbance", "gains.ky"):
        paths = plot_metric(df, "min_tension", [param], tmp_path / param)
        assert paths and all(p.exists() and p.stat().st_size > 0 for p in paths)
