"""Tables 5/6: layout, improvement formula, diverged columns, and tables rebuilt from logs alone."""

from __future__ import annotations

import csv
import io

import numpy as np
import pytest

from cable_yaw.analysis.errors import compute_errors
from cable_yaw.analysis.paper_values import TABLE5_SLOW, TABLE6_FAST
from cable_yaw.analysis.tables import (
    comparison,
    comparison_from_logs,
    improvement,
    table_rows,
    to_csv,
    to_latex,
    to_markdown,
)
from cable_yaw.io.runlog import write_run
from tests.synthetic import make_attrs, make_datasets

PAPER_ORDER = [
    "X", "Y", "Z", "Tilt", "Heading",
    "Q1 (Tilt)", "Q1 (Head)", "Q2 (Tilt)", "Q2 (Head)", "Q3 (Tilt)", "Q3 (Head)", "Q4 (Tilt)", "Q4 (Head)",
    "RMS", "Max",
]  # fmt: skip


def test_rows_follow_the_paper_and_cover_its_values():
    rows = table_rows(4)
    assert [r.component for r in rows] == PAPER_ORDER
    assert {r.key for r in rows} == set(TABLE5_SLOW) == set(TABLE6_FAST)


def test_paper_improvement_column_is_the_formula():
    """The paper's own Improvement column follows (GC - DYGC)/GC x 100 from its rounded values."""
    for table in (TABLE5_SLOW, TABLE6_FAST):
        for gc, dygc, imp in table.values():
            assert abs(improvement(gc, dygc) - imp) < 1.0 + 50 * 0.0005 / gc * 100


def _log(tmp_path, name, angle_deg, status="completed", status_time=0.49):
    """A synthetic log whose quadrotor i has a constant tilt error of (i + 1) * angle_deg."""
    d = make_datasets(N=50)
    n = 4
    R = np.tile(np.eye(3), (50, n, 1, 1))
    Rd = R.copy()
    for i in range(n):
        a = np.radians(angle_deg * (i + 1))
        Rd[:, i] = [[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]]
    d["quadrotors/attitude"], d["quadrotors/attitude_desired"] = R, Rd
    d.update(compute_errors(d))  # of the new attitudes
    attrs = make_attrs(status=status, status_time=status_time)
    return write_run(tmp_path / f"{name}.h5", d, attrs)


def test_table_from_synthetic_logs(tmp_path):
    gc = _log(tmp_path, "gc", 2.0)
    dygc = _log(tmp_path, "dygc", 1.0)
    t = comparison_from_logs(gc, dygc, TABLE5_SLOW, "Table 5", "note")
    by = {row[1]: row for row in t.cells}
    for i in range(4):
        g, d, imp = by[f"Q{i + 1} (Tilt)"][2:5]
        assert g == pytest.approx(2.0 * (i + 1), rel=1e-9) and d == pytest.approx(1.0 * (i + 1), rel=1e-9)
        assert imp == pytest.approx(50.0, rel=1e-9)
        assert by[f"Q{i + 1} (Tilt)"][5:] == list(TABLE5_SLOW[f"q{i + 1}_tilt"])
    md, tex, text = to_markdown(t), to_latex(t), to_csv(t)
    assert "| Q2 (Tilt) | 4.00 | 2.00 | 50.00 | 12.99 | 2.27 | 82.50 |" in md
    assert r"\begin{tabular}" in tex and "Q2 (Tilt) & 4.00 & 2.00 & 50.00" in tex
    parsed = list(csv.reader(io.StringIO(text)))
    assert parsed[0][:5] == ["Section", "Component", "Conventional", "Proposed", "Improvement [%]"]
    assert len(parsed) == 1 + len(PAPER_ORDER)


def test_a_diverged_run_shows_as_such(tmp_path):
    gc = _log(tmp_path, "gc", 2.0, status="diverged", status_time=0.31)
    dygc = _log(tmp_path, "dygc", 1.0)
    t = comparison_from_logs(gc, dygc, TABLE6_FAST, "Table 6", "note")
    for row in t.cells:
        assert row[2] == "diverged at t = 0.3 s"
        assert row[4] is None  # no improvement against a diverged run
    assert "diverged at t =" in to_markdown(t)
    t2 = comparison({"status": "diverged", "status_time": 12.34}, {"status": "diverged", "status_time": 1.0},
                    None, "x", "y")  # fmt: skip
    assert t2.cells[0][2:5] == ["diverged at t = 12.3 s", "diverged at t = 1.0 s", None]
    assert len(t2.header) == 5  # no paper columns when there are no paper values


def test_printed_tables_equal_tables_rebuilt_from_the_four_logs(tmp_path):
    """The tables job builds its tables from the logs; rebuilding them from the four HDF5 files
    alone gives the same cells (a tiny campaign: short runs, working reading)."""
    from cable_yaw import compose
    from cable_yaw.runs.campaign import Job, run_campaign
    from cable_yaw.runs.tables_job import CONTROLLERS, EXTRA_COLUMNS, build_tables

    jobs = []
    for traj in ("slow", "fast", "fast_feasible"):
        for ctrl in CONTROLLERS:
            ov = [f"controller={ctrl}", f"traj={traj}", "sim.t_end=1"]
            jobs.append(Job(f"working_{traj}_{ctrl}", compose(ov), ov))
    results = run_campaign(jobs, tmp_path)
    tables = build_tables(results, readings=("working",))
    label = EXTRA_COLUMNS["tilt_prioritized"]
    for traj, paper in (("slow", TABLE5_SLOW), ("fast", TABLE6_FAST)):
        run = {c: results[f"working_{traj}_{c}"].path for c in CONTROLLERS}
        rebuilt = comparison_from_logs(
            run["gc"], run["dygc"], paper, "t", "n", {label: run["tilt_prioritized"]}
        )
        assert rebuilt.cells == tables[f"{traj}_working"].cells
        # the extra column sits after the improvement and before the paper's columns, and holds
        # the tilt-prioritized run's own metrics
        assert tables[f"{traj}_working"].header[5] == label
        alone = comparison_from_logs(run["tilt_prioritized"], run["dygc"], paper, "t", "n")
        assert [row[5] for row in rebuilt.cells] == [row[2] for row in alone.cells]
    slow = {row[1]: row for row in tables["slow_working"].cells}
    assert isinstance(slow["Z"][2], float) and isinstance(slow["Z"][3], float)
    assert isinstance(slow["Z"][5], float)
    assert str(tables["fast_working"].cells[0][2]).startswith("diverged at t = ")


def test_campaign_reuses_a_finished_run_with_the_same_config_and_code(tmp_path, monkeypatch):
    from cable_yaw import compose
    from cable_yaw.runs import campaign, provenance

    monkeypatch.setattr(provenance, "git_commit", lambda: "feedc0de")
    monkeypatch.setattr(campaign, "git_commit", lambda: "feedc0de")
    ov = ["traj=fast", "sim.t_end=1"]
    job = campaign.Job("j", compose(ov), ov)
    first = campaign.run_campaign([job], tmp_path)["j"]
    again = campaign.run_campaign([job], tmp_path)["j"]
    assert not first.reused and again.reused and again.path == first.path
    other = campaign.Job("j", compose([*ov, "gains.ky=0.4"]), ov)
    assert not campaign.run_campaign([other], tmp_path)["j"].reused  # another config: another key
    monkeypatch.setattr(campaign, "git_commit", lambda: "feedc0de-dirty")
    assert not campaign.run_campaign([job], tmp_path)["j"].reused  # uncommitted code is never trusted
