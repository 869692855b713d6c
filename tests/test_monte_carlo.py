"""Monte Carlo campaigns (issue 12): sample k's draws depend on (seed, k, key) only; common random
numbers across conditions; the draws follow their distributions; bad distributions are refused
before any job runs; a campaign is bit-identical on the basic and the joblib launcher and resumes;
the statistics of mc-report are pinned by their formulas and textbook values."""

from __future__ import annotations

import hashlib
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from cable_yaw import load_run
from cable_yaw.analysis.mc_report import mc_report, paired_summary
from cable_yaw.analysis.statistics import Z95, ecdf, sign_test, t_interval, wilson_interval
from cable_yaw.monte_carlo import expand, parse_spec
from cable_yaw.validate import ParameterError

# a 3 s run (1 s ascent, 1 s hover, 1 s after the step) that completes: ~0.05 s per job
SHORT = ["traj=step", "traj.ascent_time=1", "traj.hover_time=1", "sim.t_end=1"]
SPEC = {
    "seed": 7,
    "samples": 3,
    "seeds": ["some.seed"],
    "draws": {
        "plant": {"payload_mass": {"dist": "truncnormal", "mean": 1.87, "std": 0.1, "low": 1.7, "high": 2.0}},
        "gains.ky": {"dist": "uniform", "low": 0.2, "high": 0.4},
    },
}


def spec(**changes):
    return parse_spec({**SPEC, **changes})


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "cable_yaw.cli", *args], capture_output=True, text=True, timeout=600
    )


def digests(job: Path) -> dict[str, str]:
    log = load_run(job / "run.h5")
    return {k: hashlib.sha256(np.ascontiguousarray(log[k]).tobytes()).hexdigest() for k in log.keys()}


# --------------------------------------------------------------------------------------------
# Draws
# --------------------------------------------------------------------------------------------


def test_sample_k_is_independent_of_n_order_and_the_other_keys():
    small, large = spec(samples=3), spec(samples=50)
    forward = [small.values(k) for k in range(3)]
    assert [large.values(k) for k in (2, 1, 0)][::-1] == forward  # any N, any order
    assert len({v["plant.payload_mass"] for v in forward}) == 3  # the samples differ
    assert len({v["some.seed"] for v in forward}) == 3
    # dropping another key changes nothing of this one; another campaign seed changes it
    alone = parse_spec({"seed": 7, "samples": 3, "draws": {"gains.ky": SPEC["draws"]["gains.ky"]}})
    assert [alone.values(k)["gains.ky"] for k in range(3)] == [v["gains.ky"] for v in forward]
    assert spec(seed=8).values(0)["gains.ky"] != forward[0]["gains.ky"]
    # the jobs of a smaller campaign are the first jobs (same numbers) of a larger one
    conds = [["controller=gc"], ["controller=dygc"]]
    assert expand(large, conds)[:6] == expand(small, conds)
    assert all(isinstance(v["some.seed"], int) and 0 <= v["some.seed"] < 2**32 for v in forward)


def test_common_random_numbers_every_condition_of_sample_k_gets_the_same_values():
    conds = [["controller=gc", "traj=slow"], ["controller=dygc", "traj=slow"], ["controller=gc", "traj=fast"]]
    jobs = expand(spec(), conds)
    assert [(k, c) for k, c, _ in jobs] == [(k, c) for k in range(3) for c in range(3)]
    for k in range(3):
        drawn = [job[2:] for kk, _, job in jobs if kk == k]
        assert drawn[0] == drawn[1] == drawn[2] == spec().overrides(k)


N_STAT = 4000
KS_BOUND = 1.95 / math.sqrt(N_STAT)  # the KS statistic's 0.1 % critical value (asymptotic)


@pytest.mark.parametrize(
    "node, dist",
    [
        ({"dist": "uniform", "low": -1.0, "high": 3.0}, stats.uniform(-1.0, 4.0)),
        ({"dist": "normal", "mean": 2.0, "std": 0.5}, stats.norm(2.0, 0.5)),
        ({"dist": "lognormal", "mu": 0.3, "sigma": 0.2}, stats.lognorm(0.2, scale=math.exp(0.3))),
        (
            {"dist": "truncnormal", "mean": 1.0, "std": 0.5, "low": 0.6, "high": 2.5},
            stats.truncnorm((0.6 - 1.0) / 0.5, (2.5 - 1.0) / 0.5, loc=1.0, scale=0.5),
        ),
        ({"dist": "truncnormal", "mean": 0.0, "std": 1.0, "low": 1.0}, stats.truncnorm(1.0, np.inf)),
    ],
)
def test_draws_follow_their_distribution(node, dist):
    """Kolmogorov-Smirnov distance of N_STAT samples (k = 0 .. N_STAT-1) to the distribution:
    below the 0.1 % critical value 1.95/sqrt(N) (the draws are deterministic, so this is a fixed
    check; a wrong parameter, e.g. std read as a variance, exceeds it many times over)."""
    s = parse_spec({"seed": 3, "samples": N_STAT, "draws": {"x": node}})
    x = np.array([s.values(k)["x"] for k in range(N_STAT)])
    lo, hi = dist.support()
    assert np.all((x >= lo) & (x <= hi))
    assert stats.kstest(x, dist.cdf).statistic < KS_BOUND


def test_choice_frequencies():
    """Chi-square of the counts of a weighted choice: below its 0.1 % critical value (2 dof)."""
    p = [0.2, 0.5, 0.3]
    s = parse_spec(
        {"seed": 1, "samples": N_STAT, "draws": {"c": {"dist": "choice", "values": ["a", 2, 3.5], "p": p}}}
    )
    x = [s.values(k)["c"] for k in range(N_STAT)]
    counts = np.array([x.count("a"), x.count(2), x.count(3.5)])
    assert counts.sum() == N_STAT
    assert stats.chisquare(counts, N_STAT * np.array(p)).statistic < stats.chi2.ppf(0.999, 2)


@pytest.mark.parametrize(
    "node, field",
    [
        ({"samples": 0}, "hydra.sweeper.mc.samples"),
        ({"seed": -1}, "hydra.sweeper.mc.seed"),
        ({"draws": {"a": {"dist": "normal", "mean": 1.0, "std": -1.0}}}, "hydra.sweeper.mc.draws.a.std"),
        ({"draws": {"a": {"dist": "gamma", "k": 1.0}}}, "hydra.sweeper.mc.draws.a.dist"),
        ({"draws": {"a": {"dist": "uniform", "low": 2.0, "high": 1.0}}}, "hydra.sweeper.mc.draws.a.high"),
        ({"draws": {"a": {"dist": "normal", "mean": 1.0}}}, "hydra.sweeper.mc.draws.a.std"),
        (
            {"draws": {"a": {"dist": "choice", "values": [1, 2], "p": [0.5, 0.6]}}},
            "hydra.sweeper.mc.draws.a.p",
        ),
        ({"draws": {"a": 3.0}}, "hydra.sweeper.mc.draws.a"),
        ({"colour": 1}, "hydra.sweeper.mc.colour"),
    ],
)
def test_bad_specs_name_the_field(node, field):
    with pytest.raises(ParameterError, match=f"^{field.replace('.', '[.]')}"):
        parse_spec(
            {"seed": 0, "samples": 2, "draws": {"b": {"dist": "uniform", "low": 0, "high": 1}}, **node}
        )


def test_a_drawn_key_that_is_also_swept_is_refused():
    with pytest.raises(ParameterError, match="gains.ky is both drawn and swept"):
        expand(spec(), [["gains.ky=0.1"]])


# --------------------------------------------------------------------------------------------
# Statistics (pinned by their formulas and textbook values)
# --------------------------------------------------------------------------------------------


def test_wilson_interval():
    z2 = Z95**2
    for n in (1, 7, 40):  # k = 0 and k = n: the closed forms of the score interval's ends
        assert wilson_interval(0, n) == (0.0, pytest.approx(z2 / (n + z2), rel=1e-12))
        lo, hi = wilson_interval(n, n)
        assert hi == 1.0 and lo == pytest.approx(n / (n + z2), rel=1e-12)
    # Newcombe (1998), Stat. Med. 17:857, Table I: 81/263 -> 0.2553-0.3662; 15/148 -> 0.0624-0.1605
    assert [round(v, 4) for v in wilson_interval(81, 263)] == [0.2553, 0.3662]
    assert [round(v, 4) for v in wilson_interval(15, 148)] == [0.0624, 0.1605]
    # the interval is where the score statistic |p - pi| / sqrt(pi (1 - pi) / n) equals z
    for k, n in ((3, 11), (19, 20), (50, 77)):
        for pi in wilson_interval(k, n):
            assert abs(k / n - pi) / math.sqrt(pi * (1 - pi) / n) == pytest.approx(Z95, rel=1e-9)
    assert all(math.isnan(v) for v in wilson_interval(0, 0))


def test_t_interval_sign_test_and_ecdf():
    mean, lo, hi = t_interval([1.0, 2.0, 3.0, 4.0, 5.0])  # t_{4, 0.975} = 2.776445, s = sqrt(2.5)
    assert mean == 3.0 and hi - mean == pytest.approx(2.776445 * math.sqrt(2.5) / math.sqrt(5), rel=1e-6)
    assert lo == pytest.approx(2 * mean - hi)
    assert sign_test([1.0] * 8 + [-2.0] * 2 + [0.0] * 3) == (
        8,
        2,
        pytest.approx(2 * 56 / 1024),
    )  # zeros dropped
    assert sign_test([]) == (0, 0, 1.0)
    x, f = ecdf([3.0, 1.0, 2.0, 2.0])
    assert x.tolist() == [1.0, 2.0, 2.0, 3.0] and f.tolist() == [0.25, 0.5, 0.75, 1.0]


def test_paired_summary_is_gc_minus_dygc_per_sample():
    rng = np.random.default_rng(0)
    a, b = rng.normal(2.0, 0.3, 6), rng.normal(1.5, 0.3, 6)
    rows = [{"sample": k, "condition": "gc", "status": "completed", "m": a[k]} for k in range(6)]
    rows += [{"sample": k, "condition": "dygc", "status": "completed", "m": b[k]} for k in range(6)]
    rows[5]["status"] = "diverged"  # sample 5: GC diverged, DYGC completed
    rows[11]["m"] = np.nan  # sample 5 of DYGC: its metric is not used either way
    out = paired_summary(pd.DataFrame(rows), "gc", "dygc", [("m", "metric m")])
    d = (a - b)[:5]
    m = out["metrics"]["m"]
    assert m["n"] == 5 and m["mean"] == pytest.approx(d.mean(), rel=1e-12)
    assert m["t95"][1] - m["mean"] == pytest.approx(stats.t.ppf(0.975, 4) * d.std(ddof=1) / math.sqrt(5))
    assert (m["positive"], m["negative"]) == (int((d > 0).sum()), int((d < 0).sum()))
    assert out["success"] == {"both": 5, "only_a": 0, "only_b": 1, "neither": 0, "mcnemar_exact_p": 1.0}


# --------------------------------------------------------------------------------------------
# Campaigns through the CLI
# --------------------------------------------------------------------------------------------

DRAWS = [
    "hydra.sweeper.mc.samples=2",
    "hydra.sweeper.mc.seed=11",
    "+hydra.sweeper.mc.draws.gains.ky={dist:uniform,low:0.2,high:0.4}",
]


def test_a_distribution_that_can_draw_an_invalid_value_exits_2_before_any_job(tmp_path):
    sweep = tmp_path / "bad"
    p = cli("run", "-m", "+experiment=monte_carlo", *SHORT,
            "+hydra.sweeper.mc.draws.plant.cable_stiffness={dist:normal,mean:1e4,std:100}",
            f"hydra.sweep.dir={sweep}")  # fmt: skip
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(
        "cable-yaw: error: hydra.sweeper.mc.draws.plant.cable_stiffness"
    )
    assert "down to -inf" in lines[0] and "must be a finite number > 0" in lines[0]
    assert not sweep.exists() and "Launching" not in p.stdout
    p = cli(
        "run",
        "-m",
        "+experiment=monte_carlo",
        *SHORT,
        "hydra.sweeper.mc.samples=-3",
        f"hydra.sweep.dir={sweep}",
    )
    assert p.returncode == 2 and "hydra.sweeper.mc.samples = -3" in p.stderr and not sweep.exists()


def test_same_seed_same_logs_on_the_basic_and_the_joblib_launcher(tmp_path):
    runs = {}
    for launcher in ("basic", "joblib"):
        sweep = tmp_path / launcher
        extra = ["hydra/launcher=joblib", "hydra.launcher.n_jobs=2"] if launcher == "joblib" else []
        p = cli("run", "-m", "+experiment=monte_carlo", *SHORT, *DRAWS, *extra, f"hydra.sweep.dir={sweep}")
        assert p.returncode == 0, p.stderr[-2000:]
        runs[launcher] = {j: digests(sweep / str(j)) for j in range(4)}
        manifest = json.loads((sweep / "mc.json").read_text())
        assert manifest["jobs"] == {"0": [0, 0], "1": [0, 1], "2": [1, 0], "3": [1, 1]}
    assert runs["basic"] == runs["joblib"]
    values = parse_spec(json.loads((tmp_path / "basic" / "mc.json").read_text())["spec"])
    for j in range(4):  # the drawn value in the job's overrides and config, exactly; CRN across controllers
        log = load_run(tmp_path / "basic" / str(j) / "run.h5")
        assert log.attrs["config"]["gains"]["ky"] == values.values(j // 2)["gains.ky"]
        assert f"gains.ky={values.values(j // 2)['gains.ky']!r}" in log.attrs["overrides"]
        assert log.attrs["controller"] == ("gc", "dygc")[j % 2]


def test_mc_report_on_a_finished_and_a_resumed_campaign(tmp_path, monkeypatch, capsys):
    """In-process with the code version pinned (reuse needs a clean tree, tests/test_sweeps.py)."""
    from cable_yaw import cli as cli_module
    from cable_yaw.runs import campaign, provenance

    monkeypatch.setattr(provenance, "git_commit", lambda: "feedc0de")
    monkeypatch.setattr(campaign, "git_commit", lambda: "feedc0de")
    sweep = tmp_path / "mc"
    args = ["run", "-m", "+experiment=monte_carlo", *SHORT, *DRAWS, f"hydra.sweep.dir={sweep}"]
    assert cli_module.main(args) == 0
    stamps = {j: (sweep / str(j) / "run.h5").stat().st_mtime_ns for j in range(4)}
    capsys.readouterr()
    assert cli_module.main([*args, "hydra.sweeper.mc.samples=3"]) == 0  # one more sample: 2 new jobs
    out = capsys.readouterr().out
    assert out.count("skipped") == 4 and all(f"[{j}]" in out for j in (4, 5))
    assert {j: (sweep / str(j) / "run.h5").stat().st_mtime_ns for j in range(4)} == stamps

    statuses = [json.loads((sweep / str(j) / "metrics.json").read_text())["status"] for j in range(6)]
    assert cli_module.main(["mc-report", str(sweep)]) == 0
    report = sweep / "mc_report"
    for name in ("report.md", "report.json", "runs.csv", "metrics_box.png", "divergence_ecdf.png"):
        assert (report / name).stat().st_size > 0, name
    s = json.loads((report / "report.json").read_text())
    assert s["expected_jobs"] == s["result_jobs"] == 6 and not s["partial"]
    for c, ctrl in enumerate(("gc", "dygc")):
        cs = s["per_condition"][f"controller={ctrl}"]
        done = [st for j, st in enumerate(statuses) if j % 2 == c]
        assert cs["results"] == 3 and cs["completed"] == done.count("completed")
        assert cs["success_wilson95"] == pytest.approx(list(wilson_interval(cs["completed"], 3)))
    (pair,) = s["paired"]
    assert (pair["a"], pair["b"], pair["samples"]) == ("controller=gc", "controller=dygc", 3)
    key = "quadrotor_tilt_rmse_deg[1]"
    rows = pd.read_csv(report / "runs.csv")
    gc, dy = (
        rows[rows["condition"] == c].set_index("sample")[key] for c in ("controller=gc", "controller=dygc")
    )
    assert pair["metrics"][key]["differences"] == pytest.approx((gc - dy).dropna().tolist(), rel=1e-12)

    (sweep / "5" / "run.h5").unlink()  # as if job 5 had not finished: a partial campaign
    (sweep / "5" / "metrics.json").unlink()
    summary, _ = mc_report(sweep)
    assert summary["partial"] and summary["result_jobs"] == 5
    assert "Partial campaign" in (report / "report.md").read_text()
    assert cli_module.main(["mc-report", str(tmp_path)]) == 2  # not a campaign: one line, exit 2
    assert "not a Monte Carlo campaign" in capsys.readouterr().err
