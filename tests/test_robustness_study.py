"""The robustness study of issue 12 (experiments/robustness_study.py): its campaigns expand into the
expected jobs with common random numbers (the same draws and seeds for GC and DYGC of a sample,
and the same payload mass in sample k of every campaign, so that the nominal campaign can stand as
every study's zero level); the summary counts, Wilson intervals and paired differences are those of
the runs; Newcombe's paired interval is pinned by its formula."""

from __future__ import annotations

import importlib.util
import json
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from omegaconf import OmegaConf

from cable_yaw.analysis.statistics import paired_difference_interval, wilson_interval
from cable_yaw.cli.app import EXPERIMENTS_DIR, _expand_sweep, _with_searchpath
from cable_yaw.monte_carlo import expand, parse_spec

_spec = importlib.util.spec_from_file_location(
    "robustness_study", Path(EXPERIMENTS_DIR) / "robustness_study.py"
)
rs = importlib.util.module_from_spec(_spec)
sys.modules["robustness_study"] = rs
_spec.loader.exec_module(rs)


def campaign(name: str) -> tuple[list[list[str]], list[tuple[int, int, list[str]]], object]:
    base, conditions = _expand_sweep(_with_searchpath([f"+experiment=robustness_{name}"]))
    spec = parse_spec(OmegaConf.to_container(base.hydra.sweeper.mc, resolve=True))
    return conditions, expand(spec, conditions), spec


EXPECTED = {  # campaign -> (levels, samples, the per-sample seed key)
    "delay": (5, 100, "delay.seed"),
    "sensing": (4, 100, "sensing.seed"),
    "mismatch": (1, 100, "mismatch.seed"),
    "turbulence": (4, 100, "wind.seed"),
    "downwash": (2, 100, None),
    "mean_wind": (3, 20, "wind.seed"),
    "turbulence_weak": (3, 100, "wind.seed"),
}


def test_every_robustness_experiment_is_a_study():
    folder = Path(EXPERIMENTS_DIR) / "experiment"
    on_disk = {p.stem.removeprefix("robustness_") for p in folder.glob("robustness_*.yaml")}
    assert on_disk == set(rs.BY_NAME) == set(EXPECTED) and set(rs.DOC_STUDIES) <= on_disk
    for study in rs.STUDIES:  # a borrowed level names a campaign and a condition that exist
        for _, name, override in study.borrowed():
            assert any(override in c for c in campaign(name)[0]), (study.name, override)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_each_campaign_expands_into_controller_x_path_x_level_x_samples_with_crn(name):
    n_levels, samples, seed_key = EXPECTED[name]
    study = rs.BY_NAME[name]
    conditions, jobs, spec = campaign(name)
    assert len(conditions) == 2 * 2 * n_levels and len(jobs) == samples * len(conditions)
    # the study's levels are exactly the experiment's swept values (none missed, none invented)
    swept = {v for c in conditions for o in c if (v := rs._value(o, study.factor)) is not None}
    assert swept == {v for v, _ in study.levels}
    assert {rs._value(o, "traj") for c in conditions for o in c} >= {t for t, _ in rs.PATHS}
    drawn: dict[tuple, list[str]] = {}
    for k, c, job in jobs:
        cond = conditions[c]
        assert job[: len(cond)] == cond
        rest = tuple(sorted(o for o in cond if not o.startswith("controller=")))
        extra = job[len(cond) :]
        keys = {o.partition("=")[0] for o in extra}
        assert keys == {"plant.payload_mass"} | ({seed_key} if seed_key else set())
        # common random numbers: the GC and DYGC jobs of sample k carry the same values
        assert drawn.setdefault((k, rest), extra) == extra
    masses = {k: v["plant.payload_mass"] for k in range(samples) for v in [spec.values(k)]}
    assert len(set(masses.values())) == samples  # each sample its own draw
    nominal = campaign("downwash")[2]  # across campaigns: sample k has the nominal campaign's mass
    assert all(nominal.values(k)["plant.payload_mass"] == m for k, m in masses.items())
    if seed_key:
        assert len({spec.values(k)[seed_key] for k in range(samples)}) == samples


def _synthetic(conditions: list[list[str]], status: dict[tuple[int, int], str], tilt: dict) -> tuple:
    """A campaign's manifest and load_campaign rows: job k C + c, statuses and Q2/Q3 tilt RMSE."""
    jobs = {str(k * len(conditions) + c): [k, c] for (k, c) in status}
    rows = []
    for (k, c), st in status.items():
        q2, q3 = tilt.get((k, c), (math.nan, math.nan)) if st == "completed" else (math.nan, math.nan)
        rows.append({
            "job": k * len(conditions) + c, "sample": k, "condition": " ".join(conditions[c]), "status": st,
            "status_time": 150.0 if st == "completed" else 10.0 + k + 0.5 * c * c,
            "quadrotor_tilt_rmse_deg[1]": q2, "quadrotor_tilt_rmse_deg[2]": q3,
        })  # fmt: skip
    return {"conditions": conditions, "jobs": jobs, "spec": {}}, pd.DataFrame(rows)


def test_summary_counts_wilson_and_paired_differences_on_a_synthetic_campaign(tmp_path, monkeypatch):
    rng = np.random.default_rng(3)
    conds = {
        "downwash": [[f"controller={c}", f"traj={t}", f"downwash={d}"] for c in ("gc", "dygc")
                     for t in ("slow", "fast_feasible") for d in ("none", "momentum")],
        "delay": [[f"controller={c}", f"traj={t}", f"delay.command={d}"] for c in ("gc", "dygc")
                  for t in ("slow", "fast_feasible") for d in ("0.01", "0.02", "0.03", "0.04", "0.05")],
    }  # fmt: skip
    n = 7
    data = {}
    for name, cs in conds.items():
        status = {
            (k, c): ("completed" if rng.random() < 0.6 else "diverged")
            for k in range(n)
            for c in range(len(cs))
        }
        status[(n - 1, 0)] = "error"  # not a result: counted apart
        tilt = {key: tuple(rng.uniform(0.1, 3.0, 2)) for key in status}
        data[name] = (_synthetic(cs, status, tilt), status, tilt)
        (tmp_path / "campaigns" / name).mkdir(parents=True)
        (tmp_path / "campaigns" / name / "mc.json").write_text("{}")
    monkeypatch.setattr(rs, "load_campaign", lambda folder: data[Path(folder).name][0])

    summary = rs.summarize(tmp_path)
    assert set(summary) == {"downwash", "delay"}
    assert summary["delay"]["levels"] == ["0", "10", "20", "30", "40", "50"]

    def expected(name: str, cond: list[str]):
        (manifest, _), status, tilt = data[name]
        c = manifest["conditions"].index(cond)
        sts = [status[(k, c)] for k in range(n)]
        return c, sts, tilt

    for name, traj, label, cond_of in [
        (
            "delay",
            "fast_feasible",
            "30",
            lambda ctl: [f"controller={ctl}", "traj=fast_feasible", "delay.command=0.03"],
        ),
        (
            "delay",
            "slow",
            "0",
            lambda ctl: [f"controller={ctl}", "traj=slow", "downwash=none"],
        ),  # the zero level
        ("downwash", "slow", "on", lambda ctl: [f"controller={ctl}", "traj=slow", "downwash=momentum"]),
    ]:
        src = "downwash" if "downwash=none" in cond_of("gc") or name == "downwash" else name
        cell = summary[name]["paths"][traj][label]
        per = {}
        for ctl in ("gc", "dygc"):
            c, sts, tilt = expected(src, cond_of(ctl))
            k_ok, n_res = sts.count("completed"), sum(s in ("completed", "diverged") for s in sts)
            got = cell[ctl]
            assert (got["completed"], got["results"], got["diverged"]) == (k_ok, n_res, sts.count("diverged"))
            assert got["wilson95"] == pytest.approx(list(wilson_interval(k_ok, n_res)))
            q2 = [tilt[(k, c)][0] for k in range(n) if sts[k] == "completed"]
            assert got["tilt_rmse_deg"]["Q2"]["median"] == pytest.approx(float(np.median(q2)))
            assert got["tilt_rmse_deg"]["Q2"]["q75"] == pytest.approx(float(np.quantile(q2, 0.75)))
            per[ctl] = (c, sts)
        (cg, sg), (cd, sd) = per["gc"], per["dygc"]
        res = [k for k in range(n) if sg[k] != "error" and sd[k] != "error"]
        ok_g = [sg[k] == "completed" for k in res]
        ok_d = [sd[k] == "completed" for k in res]
        counts = (
            sum(a and b for a, b in zip(ok_g, ok_d, strict=True)),
            sum(a and not b for a, b in zip(ok_g, ok_d, strict=True)),
            sum(b and not a for a, b in zip(ok_g, ok_d, strict=True)),
            sum(not a and not b for a, b in zip(ok_g, ok_d, strict=True)),
        )
        su = cell["paired"]["success"]
        assert (su["both"], su["only_a"], su["only_b"], su["neither"]) == counts
        assert [su["difference"], *su["newcombe95"]] == pytest.approx(
            list(paired_difference_interval(*counts))
        )
        both_div = [k for k in range(n) if sg[k] == "diverged" and sd[k] == "diverged"]
        dt = cell["paired"]["divergence_time_s"]
        assert dt["n"] == len(both_div)
        if both_div:  # t_div = 10 + k + c^2 / 2 in job (k, c): every difference is (cg^2 - cd^2) / 2
            assert dt["median"] == pytest.approx(0.5 * (cg * cg - cd * cd))
        _, _, tilt = expected(src, cond_of("gc"))
        both = [k for k in range(n) if sg[k] == "completed" and sd[k] == "completed"]
        d = [tilt[(k, cg)][1] - tilt[(k, cd)][1] for k in both]
        if len(d) >= 1:
            assert cell["paired"]["tilt_rmse_deg"]["Q3"]["mean"] == pytest.approx(float(np.mean(d)))
    # the files and one figure per study
    rs.report(tmp_path)
    for f in ("summary.json", "summary.csv", "summary.md", "robustness_delay.png", "robustness_downwash.png"):
        assert (tmp_path / f).stat().st_size > 0, f
    csv = pd.read_csv(tmp_path / "summary.csv")
    assert len(csv) == (6 + 2) * 2 * 2  # (delay's 6 levels + downwash's 2) x 2 paths x 2 controllers
    assert json.loads((tmp_path / "summary.json").read_text())["studies"]["delay"]["levels"][0] == "0"


def _newcombe(a: int, b: int, c: int, d: int, z: float = 1.959963984540054) -> tuple[float, float, float]:
    """Newcombe (1998) method 10 transcribed: Wilson ends of both margins, corrected phi."""
    n = a + b + c + d
    p1, p2 = (a + b) / n, (a + c) / n

    def wilson(p: float) -> tuple[float, float]:
        centre, half = p + z * z / (2 * n), z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
        return (centre - half) / (1 + z * z / n), (centre + half) / (1 + z * z / n)

    (l1, u1), (l2, u2) = wilson(p1), wilson(p2)
    m = (a + b) * (c + d) * (a + c) * (b + d)
    big_a = a * d - b * c
    phi = (
        0.0 if m == 0 else (big_a - n / 2 if big_a > n / 2 else (big_a if big_a < 0 else 0.0)) / math.sqrt(m)
    )
    low = p1 - p2 - math.sqrt((p1 - l1) ** 2 - 2 * phi * (p1 - l1) * (u2 - p2) + (u2 - p2) ** 2)
    high = p1 - p2 + math.sqrt((u1 - p1) ** 2 - 2 * phi * (u1 - p1) * (p2 - l2) + (p2 - l2) ** 2)
    return p1 - p2, max(low, -1.0), min(high, 1.0)


def test_newcombe_paired_interval_is_its_formula():
    rng = np.random.default_rng(0)
    for _ in range(300):
        counts = tuple(int(v) for v in rng.integers(0, 40, 4))
        if sum(counts) == 0:
            continue
        assert paired_difference_interval(*counts) == pytest.approx(_newcombe(*counts), abs=1e-12), counts
    # phi's three branches: A > n/2 (shrunk), 0 <= A <= n/2 (set to 0), A < 0 (kept)
    for counts in [(30, 2, 3, 30), (1, 1, 7, 12), (2, 20, 15, 1)]:
        assert paired_difference_interval(*counts) == pytest.approx(_newcombe(*counts), abs=1e-12)
    # all samples concordant: D = 0 and a non-empty interval symmetric about it
    d, lo, hi = paired_difference_interval(20, 0, 0, 0)
    assert d == 0.0 and lo == pytest.approx(-hi) and hi > 0.1
    # GC always, DYGC never (phi 0: empty margins): D = 1, low 1 - sqrt(2) (1 - Wilson low of 20/20)
    low_20 = wilson_interval(20, 20)[0]
    assert paired_difference_interval(0, 20, 0, 0) == pytest.approx(
        (1.0, 1.0 - math.sqrt(2) * (1 - low_20), 1.0)
    )
    assert all(math.isnan(v) for v in paired_difference_interval(0, 0, 0, 0))
    with pytest.raises(ValueError):
        paired_difference_interval(-1, 0, 0, 1)
