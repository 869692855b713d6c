"""Tuning studies through Hydra's Optuna sweeper (hydra/sweeper=cable_yaw_optuna, issue 13): the
objective and its divergence penalty, the hover-saturation bound of the gains, a study run through
the real plugin, a bad search space refused before any trial, a refused trial, and a resumed study."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import optuna
import pytest
from optuna.trial import TrialState

from cable_yaw.analysis.objective import (
    ObjectiveError,
    diverged_penalty,
    metric_value,
    objective_values,
)
from cable_yaw.config import GainsConfig, PlantConfig
from cable_yaw.control.hover_headroom import HoverReference, hover_headroom, hover_saturation, rotor_changes
from cable_yaw.params import make_plant_params
from cable_yaw.plant.actuators import mixer_matrix

# short trials: a hover, then a 0.5 m step of the payload, 2 s evaluated, no disturbance
SHORT = ["traj=step", "traj.hover_time=2", "sim.t_end=2", "disturbance=none", "sim.log=summary"]
STUDY = ["run", "-m", "+experiment=tune_gc", "hydra/sweeper=cable_yaw_optuna", *SHORT]


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "cable_yaw.cli", *args], capture_output=True, text=True, timeout=600
    )


def study_of(sweep: Path) -> optuna.Study:
    return optuna.load_study(study_name="cable_yaw", storage=f"sqlite:///{sweep / 'optuna.db'}")


# -- the objective ---------------------------------------------------------------------------


def _metrics(status: str = "completed", status_time: float = 150.0) -> dict:
    return {
        "status": status,
        "status_time": status_time,
        "eval_window": [0.0, 150.0],
        "quadrotor_tilt_rmse_deg": [9.0, 2.0, 3.0, 8.0],
        "quadrotor_heading_rmse_deg": [1.0, 7.0, 5.0, 1.0],
        "payload_position_rmse": [0.1, 0.2, 0.3],
        "payload_heading_rmse_deg": 4.0,
    }


def test_objective_metrics_of_a_completed_run():
    m = _metrics()
    assert metric_value(m, "inner_tilt_rmse_deg") == 3.0  # the worst of Q2, Q3 (not Q1, Q4)
    assert metric_value(m, "inner_heading_rmse_deg") == 7.0
    assert metric_value(m, "payload_position_rmse[2]") == 0.3
    assert metric_value(m, "payload_heading_rmse_deg") == 4.0
    assert objective_values(m, ["inner_tilt_rmse_deg", "inner_heading_rmse_deg"], 1000.0) == [3.0, 7.0]
    with pytest.raises(ObjectiveError, match="no such metric"):
        metric_value(m, "tilt")
    with pytest.raises(ObjectiveError, match="no objective value"):
        objective_values(_metrics("interrupted"), ["inner_tilt_rmse_deg"], 1000.0)


def test_a_diverged_run_gets_the_stated_penalty():
    """J = P + P (t_end - t_div)/t_end, t_div clipped to [0, t_end]: 2P at (or before) the switch."""
    assert diverged_penalty(75.0, 150.0, 1000.0) == 1500.0
    assert diverged_penalty(0.0, 150.0, 1000.0) == diverged_penalty(-30.0, 150.0, 1000.0) == 2000.0
    assert diverged_penalty(150.0, 150.0, 1000.0) == 1000.0
    rng = np.random.default_rng(13)
    for t_div, p in zip(rng.uniform(-50, 200, 20), rng.uniform(1, 1e4, 20), strict=True):
        expected = p + p * (150.0 - min(max(t_div, 0.0), 150.0)) / 150.0
        assert objective_values(_metrics("diverged", t_div), ["inner_tilt_rmse_deg"] * 2, p) == [expected] * 2


# -- the hover-saturation bound ----------------------------------------------------------------


def test_rotor_changes_are_the_mixer_inverse_of_the_pd_moment(rng):
    """A plain transcription: the PD moment of a single-axis error, k sin(angle) + k_w rate, through
    the inverse of the mixer matrix (23); every rotor moves by the same magnitude."""
    for _ in range(20):
        kb, kwb, ky, kwy = rng.uniform(0.01, 5.0, 4)
        tilt, yaw = rng.uniform(0.5, 20.0, 2)
        ref = HoverReference(tilt, rng.uniform(0.0, 2.0), yaw, rng.uniform(0.0, 2.0))
        lever, c_tau = rng.uniform(0.05, 0.3), rng.uniform(0.005, 0.05)
        A = mixer_matrix(lever, c_tau)
        m1 = kb * np.sin(np.radians(ref.tilt_deg)) + kwb * ref.tilt_rate
        m3 = ky * np.sin(np.radians(ref.yaw_deg)) + kwy * ref.yaw_rate
        d_roll = np.linalg.solve(A, [0.0, m1, 0.0, 0.0])
        d_pitch = np.linalg.solve(A, [0.0, 0.0, m1, 0.0])
        d_yaw = np.linalg.solve(A, [0.0, 0.0, 0.0, m3])
        d_tilt, d_y = rotor_changes(kb, kwb, ky, kwy, ref, lever, c_tau)
        np.testing.assert_allclose(np.abs(d_roll), d_tilt, rtol=1e-12)
        np.testing.assert_allclose(np.abs(d_pitch), d_tilt, rtol=1e-12)
        np.testing.assert_allclose(np.abs(d_yaw), d_y, rtol=1e-12)


def test_hover_headroom_and_table4():
    P = make_plant_params(PlantConfig())
    f_h = (0.60 * 9.81 + 1.87 * 9.81 / 4) / 4  # Table 3: m_i g plus a quarter of the payload, per rotor
    assert hover_headroom(P) == pytest.approx(min(f_h, 4.0 - f_h), rel=1e-12)
    assert hover_saturation(GainsConfig(), P, HoverReference()) is None  # Table 4 does not saturate
    msg = hover_saturation(GainsConfig(ky=2.0), P, HoverReference())
    assert msg is not None and "yaw" in msg and "k_y = 2" in msg
    assert "tilt" in hover_saturation(GainsConfig(kwb=3.0), P, HoverReference())


# -- studies through the plugin ---------------------------------------------------------------


def test_a_five_trial_study_through_the_plugin(tmp_path):
    sweep = tmp_path / "study"
    p = cli(*STUDY, "hydra.sweeper.n_trials=5", f"hydra.sweep.dir={sweep}")
    assert p.returncode == 0, p.stderr[-3000:]
    study = study_of(sweep)
    trials = study.get_trials()
    assert [t.number for t in trials] == [0, 1, 2, 3, 4]
    assert all(t.state == TrialState.COMPLETE for t in trials)
    for t in trials:  # each trial is an ordinary run in its own folder; its value is its metrics' objective
        metrics = json.loads((sweep / str(t.number) / "metrics.json").read_text())
        assert (sweep / str(t.number) / "run.h5").is_file()
        assert t.value == objective_values(metrics, ["inner_tilt_rmse_deg"], 1000.0)[0]
        assert t.user_attrs["status"] == metrics["status"]
    assert (sweep / "optimization_results.yaml").is_file()
    r = cli("sweep-report", str(sweep))
    assert r.returncode == 0, r.stderr
    assert (sweep / "report" / "optuna_history.png").is_file()
    md = (sweep / "report" / "sweep.md").read_text()
    assert "Best 5 trials" in md and "parameter importances: 5 completed trials" in md


BAD_SPACES = [
    (["gains.kb=interval(3.0,1.0)"], "gains.kb (hydra.sweeper.params): The `low` value must be smaller"),
    (["gains.kb=tag(log, interval(2.0,2.0))"], "empty"),
    (["+gains.kbb=interval(1.0,2.0)"], "kbb"),
    (["gains.kb=interval(-1.0,2.0)"], "gains.kb"),
    (["gains.ky=tag(log, interval(0.1,3.0))"], "saturates the rotors at hover"),
    (["hydra.sweeper.objective.metrics=[tilt]"], "no such metric"),
    (["hydra.sweeper.direction=[minimize,minimize]"], "one metric per direction"),
]


@pytest.mark.parametrize(("overrides", "what"), BAD_SPACES)
def test_a_bad_search_space_exits_2_before_any_trial(tmp_path, overrides, what):
    sweep = tmp_path / "study"
    p = cli(*STUDY, *overrides, f"hydra.sweep.dir={sweep}")
    assert p.returncode == 2, (p.stdout[-2000:], p.stderr[-2000:])
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("cable-yaw: error:") and what in lines[0], p.stderr
    assert not sweep.exists() and "Launching" not in p.stdout


def test_the_stock_optuna_sweeper_and_a_missing_sweeper_are_refused(tmp_path):
    sweep = tmp_path / "study"
    for extra, what in (
        (["hydra/sweeper=optuna"], "cable_yaw_optuna"),
        ([], "hydra/sweeper=cable_yaw_optuna"),
    ):
        args = ["run", "-m", "+experiment=tune_gc", *extra, *SHORT, f"hydra.sweep.dir={sweep}"]
        p = cli(*args)
        assert p.returncode == 2 and what in p.stderr and len(p.stderr.strip().splitlines()) == 1, p.stderr
        assert not sweep.exists()


def test_the_objective_of_a_diverged_trial_is_the_stated_penalty(tmp_path):
    sweep = tmp_path / "study"
    near_table4 = [f"gains.{k}=interval({v * 0.999:g},{v * 1.001:g})" for k, v in
                   (("kb", 2.5), ("kwb", 0.5), ("ky", 0.3), ("kwy", 0.3), ("kIy", 5.0))]  # fmt: skip
    # a tilt limit of 3 deg: the step at t = 0 tilts the quadrotors past it within the window
    p = cli(*STUDY, *near_table4, "hydra.sweeper.n_trials=1", "hydra.sweeper.objective.penalty=100",
            "sim.divergence.max_tilt_deg=3", f"hydra.sweep.dir={sweep}")  # fmt: skip
    assert p.returncode == 0, p.stderr[-3000:]
    (trial,) = study_of(sweep).get_trials()
    metrics = json.loads((sweep / "0" / "metrics.json").read_text())
    t_div = metrics["status_time"]
    assert (
        metrics["status"] == "diverged" and 0.0 < t_div < 2.0
    )  # during the window: the survival term counts
    assert trial.value == pytest.approx(100.0 + 100.0 * (2.0 - t_div) / 2.0, rel=1e-12)


def test_an_invalid_sampled_trial_is_refused_not_run(tmp_path):
    sweep = tmp_path / "study"
    p = cli(*STUDY, "hydra/sweeper/sampler=random", "hydra.sweeper.sampler.seed=2",
            "hydra.sweeper.n_trials=4",
            "controller.allocation=choice(yaw_last,greedy)",
            f"hydra.sweep.dir={sweep}")  # fmt: skip
    assert p.returncode == 0, p.stderr[-3000:]
    trials = study_of(sweep).get_trials()
    assert len(trials) == 4
    refused = [t for t in trials if t.params["controller.allocation"] == "greedy"]
    assert refused and len(refused) < 4  # the seed draws both
    for t in trials:
        if t in refused:
            assert t.state == TrialState.PRUNED and "controller.allocation" in t.user_attrs["refused"]
            assert not (sweep / str(t.number) / "run.h5").exists()
            assert f"[trial {t.number}] refused:" in p.stdout
        else:
            assert t.state == TrialState.COMPLETE and (sweep / str(t.number) / "run.h5").is_file()


def test_a_resumed_study_continues_its_trial_count(tmp_path):
    sweep = tmp_path / "study"
    p = cli(*STUDY, "hydra.sweeper.n_trials=2", f"hydra.sweep.dir={sweep}")
    assert p.returncode == 0, p.stderr[-3000:]
    stamps = {n: (sweep / str(n) / "run.h5").stat().st_mtime_ns for n in (0, 1)}
    study_of(sweep).ask()  # what a killed sweep leaves: trial 2 RUNNING, never told
    p = cli(*STUDY, "hydra.sweeper.n_trials=4", f"hydra.sweep.dir={sweep}")
    assert p.returncode == 0, p.stderr[-3000:]
    trials = study_of(sweep).get_trials()
    assert [t.number for t in trials] == [0, 1, 2, 3, 4]
    assert trials[2].state == TrialState.FAIL and trials[2].user_attrs["interrupted"] is True
    assert [t.state for t in trials if t.number != 2] == [TrialState.COMPLETE] * 4  # 4 counted: n_trials
    assert {n: (sweep / str(n) / "run.h5").stat().st_mtime_ns for n in (0, 1)} == stamps  # not run again
    assert all((sweep / str(n) / "run.h5").is_file() for n in (3, 4)) and not (sweep / "2").exists()
    assert "2 of 4 trials done" in p.stdout
    p = cli(*STUDY, "hydra.sweeper.n_trials=4", f"hydra.sweep.dir={sweep}")  # nothing left to do
    assert p.returncode == 0 and len(study_of(sweep).get_trials()) == 5
    p = cli(*STUDY, "hydra.sweeper.n_trials=6", "gains.kb=interval(1.0,2.0)",
            f"hydra.sweep.dir={sweep}")  # fmt: skip
    assert p.returncode == 2 and "another search space" in p.stderr and len(study_of(sweep).get_trials()) == 5


def test_penalty_exceeds_any_completed_value():
    """The default penalty ranks every diverged run below every completed one (angles < 180 deg)."""
    from hydra_plugins.cable_yaw_optuna.sweeper import ObjectiveConf

    assert ObjectiveConf().penalty > 180.0 and math.isfinite(ObjectiveConf().penalty)


def test_the_dygc_search_space_passes_its_checks(tmp_path):
    """tune_dygc's box (both corners composed and validated, the upper one within the hover
    headroom) opens a study; n_trials = 0 runs none."""
    sweep = tmp_path / "study"
    p = cli("run", "-m", "+experiment=tune_dygc", "hydra/sweeper=cable_yaw_optuna", *SHORT,
            "hydra.sweeper.n_trials=0", f"hydra.sweep.dir={sweep}")  # fmt: skip
    assert p.returncode == 0, p.stderr[-3000:]
    assert "0 of 0 trials done" in p.stdout and study_of(sweep).get_trials() == []
