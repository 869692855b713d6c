"""Log forms for large sweeps (issue 10, "Log size"): sim.log=full|summary, sim.log_dtype=
float64|float32. The simulation and the metrics do not depend on the form: the metrics are
computed from the full-rate float64 buffers before the log is decimated or cast, so metrics.json
is *bit-identical* across forms (compared exactly below, not to a printed precision)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import h5py
import numpy as np
import pytest

from cable_yaw import compose
from cable_yaw.analysis.metrics import compute_metrics
from cable_yaw.analysis.sweeps import job_row
from cable_yaw.cli import main
from cable_yaw.io.runlog import RunLogError, load_run, write_run
from cable_yaw.io.schema import SUMMARY_PATHS
from cable_yaw.params import ParameterError
from cable_yaw.runs import campaign
from cable_yaw.runs.run import run
from cable_yaw.runs.size import check_run_size, log_file_bytes
from cable_yaw.sim.runner import prepare

SHORT = ["sim.t_end=3"]  # the slow path: preparation and lap 1, then 3 s (completes)
FORMS = {
    "full": [],
    "full32": ["sim.log_dtype=float32"],
    "summary": ["sim.log=summary"],
    "summary32": ["sim.log=summary", "sim.log_dtype=float32"],
}
VOLATILE = ("wall_time_s",)  # the only metrics.json entry that may differ between two runs


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The same run in the four forms: {form: (result, folder)}."""
    root = tmp_path_factory.mktemp("forms")
    out = {}
    for name, ov in FORMS.items():
        res = run(prepare(compose(SHORT + ov)), root / name, show=False, fsync=False)
        out[name] = (res, root / name)
    return out


def _metrics(folder: Path) -> dict:
    m = json.loads((folder / "metrics.json").read_text())
    return {k: v for k, v in m.items() if k not in VOLATILE}


def test_the_default_full_log_is_todays_log(runs):
    res, folder = runs["full"]
    log = load_run(folder / "run.h5")
    assert log.attrs["log_form"] == "full" and log.attrs["log_dtype"] == "float64"
    assert log.attrs["sample_hz"] == 100.0 and "metrics" not in log.attrs
    assert set(log.keys()) == set(res.datasets)
    for k, v in res.datasets.items():  # bit for bit what was simulated
        assert np.array_equal(log[k], v, equal_nan=True) and log[k].tobytes() == np.asarray(v).tobytes(), k
    assert compute_metrics(log) == {k: v for k, v in _metrics(folder).items() if k != "status_reason"}


@pytest.mark.parametrize("name", ["full32", "summary", "summary32"])
def test_every_form_loads_with_its_attributes_and_the_same_metrics(runs, name):
    full_res, full_dir = runs["full"]
    res, folder = runs[name]
    log = load_run(folder / "run.h5")
    form = "summary" if name.startswith("summary") else "full"
    dtype = "float32" if name.endswith("32") else "float64"
    every = 10 if form == "summary" else 1  # sim.summary_hz = 10 of sim.log_hz = 100
    assert (log.attrs["log_form"], log.attrs["log_dtype"]) == (form, dtype) and log.form == form
    assert log.attrs["sample_hz"] == 100.0 / every
    # metrics.json: exactly the full log's (the simulation is the same, the metrics come first)
    assert _metrics(folder) == _metrics(full_dir)
    stored = {k: v for k, v in _metrics(folder).items() if k != "status_reason"}
    assert log.attrs["metrics"] == stored and compute_metrics(log) == stored
    # the datasets: the form's paths, every `every`-th full-rate sample, cast to the dtype
    assert set(log.keys()) == set(SUMMARY_PATHS if form == "summary" else full_res.datasets)
    with h5py.File(folder / "run.h5") as f:
        for k in log.keys():
            want = np.float64 if k in ("time", "tau") else np.dtype(dtype)
            assert f[k].dtype == want, k
            expect = np.asarray(full_res.datasets[k])[::every].astype(want)
            assert np.array_equal(f[k][()], expect), k
    if form == "summary":
        with pytest.raises(KeyError, match="not in this summary log"):
            log["payload/position"]


def test_a_float32_log_recomputes_the_metrics_to_the_printed_precision(runs):
    """Another window on a float32 full log is computed from its float32 samples; the values
    agree with the float64 computation to the 4 significant digits the reports print."""
    full = load_run(runs["full"][1] / "run.h5")
    f32 = load_run(runs["full32"][1] / "run.h5")
    w = [0.5, 2.5]
    a, b = compute_metrics(full, w), compute_metrics(f32, w)
    assert a.keys() == b.keys() and a != b  # it really was recomputed from the cast samples
    for k in a:
        for x, y in zip(np.atleast_1d(a[k]), np.atleast_1d(b[k]), strict=True):
            if isinstance(x, float) and x is not None:
                assert f"{x:.4g}" == f"{y:.4g}" or abs(x - y) <= 1e-6 * max(1.0, abs(x)), (k, x, y)
            else:
                assert x == y, k


def test_a_summary_log_refuses_another_window_in_one_line(runs):
    log = load_run(runs["summary"][1] / "run.h5")
    with pytest.raises(RunLogError, match=r"summary log holds the metrics of its window .* only") as e:
        compute_metrics(log, [0.5, 2.5])
    assert "\n" not in str(e.value)
    assert compute_metrics(log, log.attrs["metrics"]["eval_window"]) == log.attrs["metrics"]


def test_sizes_follow_the_form_and_check_run_size_estimates_them(runs):
    sizes = {name: os.path.getsize(folder / "run.h5") for name, (_, folder) in runs.items()}
    for name, (res, folder) in runs.items():
        estimate = check_run_size(res.prepared.cfg, folder)
        form = "summary" if name.startswith("summary") else "full"
        dtype = "float32" if name.endswith("32") else "float64"
        N = res.datasets["time"].shape[0]
        assert (
            log_file_bytes(N, 4, form, dtype, 10)
            <= sizes[name]
            <= log_file_bytes(N, 4, form, dtype, 10) + 64e3
        )
        # the estimate counts one sample more than the run logs (the end instant), never fewer
        assert estimate >= log_file_bytes(N, 4, form, dtype, 10)
    assert sizes["summary32"] < sizes["summary"] < 0.05 * sizes["full"]
    assert sizes["full32"] < 0.55 * sizes["full"]


def test_check_run_size_refuses_by_the_disk_need_of_the_chosen_form(monkeypatch, tmp_path):
    import shutil

    from cable_yaw.runs import size

    cfg_full, cfg_sum = compose(SHORT), compose([*SHORT, "sim.log=summary", "sim.log_dtype=float32"])
    need_full, need_sum = check_run_size(cfg_full), check_run_size(cfg_sum)
    assert need_sum < 0.02 * need_full
    free = (need_full + need_sum) // 2  # room for the summary, not for the full log
    monkeypatch.setattr(size.shutil, "disk_usage", lambda p: shutil._ntuple_diskusage(free, 0, free))
    assert check_run_size(cfg_sum, tmp_path) == need_sum
    with pytest.raises(ParameterError, match=r"sim.log=full.* of disk.*or use sim.log=summary") as e:
        check_run_size(cfg_full, tmp_path)
    assert "\n" not in str(e.value)


@pytest.mark.parametrize(
    ("override", "expect"),
    [
        ("sim.log=partial", "sim.log = 'partial': must be one of full, summary"),
        ("sim.log_dtype=float16", "sim.log_dtype = 'float16': must be one of float64, float32"),
        ("sim.summary_hz=0", "sim.summary_hz = 0"),
        ("sim.summary_hz=30", "sim.summary_hz = 30.0: must divide sim.log_hz = 100 Hz"),
    ],
)
def test_bad_log_values_are_refused_in_one_line_and_nothing_is_written(override, expect, tmp_path, capsys):
    rc = main(["run", *SHORT, "sim.log=summary", override, f"hydra.run.dir={tmp_path}/run"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "\n" not in err and expect in err, err
    assert not (tmp_path / "run").exists()


def test_summary_hz_is_checked_only_for_a_summary_log():
    prepare(compose([*SHORT, "sim.summary_hz=30"]))  # a full log: the rate is not used
    with pytest.raises(ParameterError, match=r"^sim.summary_hz = 30.0: must divide sim.log_hz = 100 Hz$"):
        prepare(compose([*SHORT, "sim.summary_hz=30", "sim.log=summary"]))


def test_a_summary_log_is_not_reused_where_a_full_log_is_needed(tmp_path, monkeypatch):
    """Even a summary log that claims the full config (its config attribute rewritten) is not
    reused by a campaign of the full config (the tables'): the rule checks the form itself."""
    from cable_yaw.runs import provenance

    monkeypatch.setattr(provenance, "git_commit", lambda: "feedc0de")
    monkeypatch.setattr(campaign, "git_commit", lambda: "feedc0de")
    cfg_full, cfg_sum = compose(SHORT), compose([*SHORT, "sim.log=summary"])
    job = campaign.Job("j", cfg_full, SHORT)
    out = tmp_path / f"j_{campaign.job_key(cfg_full, 'feedc0de')}"
    run(prepare(cfg_sum), out, show=False, fsync=False)
    assert campaign.reusable_status(out, cfg_sum) == "completed"  # a summary for a summary: yes
    assert campaign.reusable_status(out, cfg_full) is None  # by its config
    log = load_run(out / "run.h5")
    write_run(out / "run.h5", log.datasets(), dict(log.attrs) | {"config": provenance.config_yaml(cfg_full)})
    assert campaign.reusable_status(out, cfg_full) is None  # by its form
    got = campaign.run_campaign([job], tmp_path)["j"]
    assert not got.reused and load_run(got.path).form == "full"
    assert campaign.run_campaign([job], tmp_path)["j"].reused


def test_sweep_report_reads_a_summary_job_even_without_metrics_json(runs, tmp_path):
    import shutil

    job = tmp_path / "0"
    shutil.copytree(runs["summary32"][1], job)
    row = job_row(job)
    (job / "metrics.json").unlink()
    again = job_row(job)  # the metrics come from the log's stored metrics
    assert row["status"] == again["status"] == "completed"
    for k in row:
        if k not in (*VOLATILE, "reason", "status_reason"):  # from metrics.json only, as for a full log
            assert row[k] == again[k], k


def test_plot_refuses_a_summary_log_in_one_line(runs, capsys):
    rc = main(["plot", str(runs["summary"][1] / "run.h5")])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "\n" not in err and "needs a full log (run again with sim.log=full)" in err, err


def test_figures_refuse_a_summary_campaign(capsys, tmp_path):
    rc = main(["figures", "sim.log=summary", "--out", str(tmp_path / "f")])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "\n" not in err and "need sim.log=full" in err, err


def test_the_reader_refuses_a_log_whose_form_and_content_disagree(runs, tmp_path):
    log = load_run(runs["summary"][1] / "run.h5")
    attrs = dict(log.attrs)
    with pytest.raises(RunLogError, match="metrics"):
        write_run(tmp_path / "a.h5", log.datasets(), {k: v for k, v in attrs.items() if k != "metrics"})
    with pytest.raises(RunLogError, match="missing dataset"):
        write_run(tmp_path / "b.h5", log.datasets(), attrs | {"log_form": "full", "log_dtype": "float32"})
    full = load_run(runs["full"][1] / "run.h5").datasets()
    with pytest.raises(RunLogError, match="a summary log holds no dataset"):
        write_run(tmp_path / "c.h5", full, attrs)
    # a float32 label on float64 data: the file is re-labelled by hand, the reader refuses it
    path = tmp_path / "d.h5"
    write_run(path, log.datasets(), attrs)
    with h5py.File(path, "r+") as f:
        f.attrs["log_dtype"] = "float32"
    with pytest.raises(RunLogError, match=r"stored as float64, expected float32"):
        load_run(path)


def test_a_log_written_before_the_forms_reads_as_full_float64(runs, tmp_path):
    import shutil

    path = tmp_path / "old.h5"
    shutil.copy(runs["full"][1] / "run.h5", path)
    with h5py.File(path, "r+") as f:
        for name in ("log_form", "log_dtype", "sample_hz"):
            del f.attrs[name]
    log = load_run(path)
    assert (log.form, log.attrs["log_dtype"]) == ("full", "float64") and "sample_hz" not in log.attrs


def test_a_diverged_float32_log_stores_values_beyond_its_range_as_nan():
    """A diverged run may hold finite float64 values a float32 cannot (> 3.4e38): they are
    stored as NaN (what the schema allows in a diverged run) and the reason says so."""
    from cable_yaw.runs.run import _infinities_as_nan
    from cable_yaw.sim.runner import RunResult

    for dtype, expect in (("float32", "values beyond the float32 range"), ("float64", None)):
        pp = prepare(compose([*SHORT, f"sim.log_dtype={dtype}"]))
        data = {"time": np.array([0.0, 1.0]), "payload/position": np.array([[1e39, 1.0, -np.inf]])}
        res = RunResult("diverged", "non-finite state", 1.0, data, pp, 0.0)
        _infinities_as_nan(res)
        x = res.datasets["payload/position"][0]
        assert np.isnan(x[2]) and x[1] == 1.0
        if expect:
            assert np.isnan(x[0]) and res.status_reason == f"non-finite state ({expect} stored as NaN)"
        else:
            assert x[0] == 1e39 and res.status_reason == "non-finite state (infinite values stored as NaN)"
