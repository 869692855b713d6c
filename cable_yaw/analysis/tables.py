"""Tables 5 and 6 in the paper's layout, computed from run logs, with the paper's values beside.

Rows and order follow the paper: payload position RMSE X/Y/Z [m], payload attitude RMSE
tilt/heading [deg], quadrotor attitude RMSE Q1..Qn tilt/heading [deg], cable swing of the worst
cable RMS/max [deg]. Columns: Conventional (GC), Proposed (DYGC), Improvement [%] =
(GC - DYGC)/GC x 100, further controllers that are not in the paper (the tilt-prioritized one),
then the paper's three columns. A diverged run shows "diverged at t = ... s"
in its column instead of numbers.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cable_yaw.analysis.metrics import compute_metrics
from cable_yaw.io.atomic import write_text_atomic
from cable_yaw.io.runlog import load_run


@dataclass(frozen=True)
class Row:
    section: str
    component: str
    key: str  # key of the paper's values
    metric: str  # key in metrics.json
    index: int | None  # element of a list-valued metric


def table_rows(n: int = 4) -> list[Row]:
    rows = [
        Row("Payload position RMSE [m]", "X", "payload_x", "payload_position_rmse", 0),
        Row("Payload position RMSE [m]", "Y", "payload_y", "payload_position_rmse", 1),
        Row("Payload position RMSE [m]", "Z", "payload_z", "payload_position_rmse", 2),
        Row("Payload attitude RMSE [deg]", "Tilt", "payload_tilt", "payload_tilt_rmse_deg", None),
        Row("Payload attitude RMSE [deg]", "Heading", "payload_heading", "payload_heading_rmse_deg", None),
    ]
    for i in range(n):
        sec = "Quadrotor attitude RMSE [deg]"
        rows.append(Row(sec, f"Q{i + 1} (Tilt)", f"q{i + 1}_tilt", "quadrotor_tilt_rmse_deg", i))
        rows.append(Row(sec, f"Q{i + 1} (Head)", f"q{i + 1}_heading", "quadrotor_heading_rmse_deg", i))
    rows += [
        Row("Cable swing [deg] (worst cable)", "RMS", "swing_rms", "cable_swing_rms_deg_worst", None),
        Row("Cable swing [deg] (worst cable)", "Max", "swing_max", "cable_swing_max_deg", None),
    ]
    return rows


def improvement(gc: float | None, dygc: float | None) -> float | None:
    """(GC - DYGC) / GC x 100; None when either is missing or GC is zero."""
    if gc is None or dygc is None or gc == 0:
        return None
    return (gc - dygc) / gc * 100.0


def _value(metrics: Mapping[str, Any], row: Row) -> float | None:
    v = metrics.get(row.metric)
    if row.index is not None:
        v = v[row.index] if v is not None and row.index < len(v) else None
    return None if v is None else float(v)


def _status_text(metrics: Mapping[str, Any]) -> str | None:
    if metrics.get("status") == "diverged":
        return f"diverged at t = {metrics['status_time']:.1f} s"
    if metrics.get("status") == "interrupted":
        return f"interrupted at t = {metrics['status_time']:.1f} s"
    return None


@dataclass
class ComparisonTable:
    """One table: title, note (the readings used), rows of cells (numbers or text)."""

    title: str
    note: str
    header: list[str]
    cells: list[list[Any]]  # per row: section, component, then the columns

    def formatted(self) -> list[list[str]]:
        return [[_fmt(c) for c in row] for row in self.cells]


def _fmt(v: Any) -> str:
    if v is None:
        return "—"
    if isinstance(v, float):
        return f"{v:.3f}" if abs(v) < 0.1 else f"{v:.2f}" if abs(v) < 100 else f"{v:.1f}"
    return str(v)


def comparison(
    gc: Mapping[str, Any],
    dygc: Mapping[str, Any],
    paper: Mapping[str, tuple[float, float, float]] | None,
    title: str,
    note: str,
    n: int = 4,
    others: Mapping[str, Mapping[str, Any]] | None = None,
) -> ComparisonTable:
    """The table for one scenario from the GC and DYGC metrics (dicts of metrics.json).
    ``others``: column label -> metrics of further controllers (not in the paper), shown after
    the improvement column."""
    others = dict(others or {})
    header = ["Section", "Component", "Conventional", "Proposed", "Improvement [%]", *others]
    if paper is not None:
        header += ["Paper: Conventional", "Paper: Proposed", "Paper: Improvement [%]"]
    gc_text, dygc_text = _status_text(gc), _status_text(dygc)
    other_text = {k: _status_text(m) for k, m in others.items()}
    cells = []
    for row in table_rows(n):
        g = None if gc_text else _value(gc, row)
        d = None if dygc_text else _value(dygc, row)
        line = [row.section, row.component, gc_text or g, dygc_text or d, improvement(g, d)]
        line += [other_text[k] or _value(m, row) for k, m in others.items()]
        if paper is not None:
            line += list(paper.get(row.key, (None, None, None)))
        cells.append(line)
    return ComparisonTable(title, note, header, cells)


def comparison_from_logs(
    gc_log: str | Path,
    dygc_log: str | Path,
    paper,
    title: str,
    note: str,
    other_logs: Mapping[str, str | Path] | None = None,
) -> ComparisonTable:
    """As :func:`comparison`, recomputing the metrics from the HDF5 logs alone (``other_logs``:
    column label -> log of a further controller)."""
    g, d = load_run(gc_log), load_run(dygc_log)
    mg, md = compute_metrics(g), compute_metrics(d)
    others = {label: compute_metrics(load_run(path)) for label, path in (other_logs or {}).items()}
    w0, w1 = mg["eval_window"]
    note = f"{note} RMS over t in [{w0:g}, {w1:g}] s after the yaw switch."
    return comparison(mg, md, paper, title, note, n=g.n, others=others)


# ---- renderers ---------------------------------------------------------------------------------


def to_markdown(t: ComparisonTable) -> str:
    rows = t.formatted()
    lines = [f"### {t.title}", "", f"_{t.note}_", "", "| " + " | ".join(t.header[1:]) + " |"]
    lines.append("|" + "|".join(["---"] + ["---:"] * (len(t.header) - 2)) + "|")
    section = None
    for r in rows:
        if r[0] != section:
            section = r[0]
            lines.append(f"| **{section}** |" + " |" * (len(t.header) - 2))
        lines.append("| " + " | ".join(r[1:]) + " |")
    return "\n".join(lines) + "\n"


def to_csv(t: ComparisonTable) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(t.header)
    for row in t.cells:
        w.writerow(["" if c is None else c for c in row])
    return buf.getvalue()


def _tex(s: str) -> str:
    return s.replace("%", r"\%").replace("_", r"\_").replace("&", r"\&").replace("—", "--")


def to_latex(t: ComparisonTable) -> str:
    rows = t.formatted()
    ncol = len(t.header) - 1
    out = [r"\begin{table}[ht]", r"\centering", rf"\caption{{{_tex(t.title)}. {_tex(t.note)}}}"]
    out += [r"\begin{tabular}{l" + "r" * (ncol - 1) + "}", r"\hline"]
    out.append(" & ".join(_tex(h) for h in t.header[1:]) + r" \\ \hline")
    section = None
    for r in rows:
        if r[0] != section:
            section = r[0]
            out.append(rf"\multicolumn{{{ncol}}}{{l}}{{\textit{{{_tex(section)}}}}} \\")
        out.append(" & ".join(_tex(c) for c in r[1:]) + r" \\")
    out += [r"\hline", r"\end{tabular}", r"\end{table}"]
    return "\n".join(out) + "\n"


def write_table(t: ComparisonTable, stem: Path) -> list[Path]:
    """Markdown, CSV and LaTeX files ``stem.{md,csv,tex}`` (each written atomically)."""
    stem.parent.mkdir(parents=True, exist_ok=True)
    paths = []
    for suffix, render in ((".md", to_markdown), (".csv", to_csv), (".tex", to_latex)):
        paths.append(write_text_atomic(stem.with_suffix(suffix), render(t)))
    return paths


def rich_table(t: ComparisonTable):
    from rich.markup import escape
    from rich.table import Table

    table = Table(title=escape(t.title), caption=escape(t.note), caption_justify="left")
    for i, h in enumerate(t.header[1:]):
        table.add_column(escape(h), justify="left" if i == 0 else "right")
    section = None
    for r in t.formatted():
        if r[0] != section:
            section = r[0]
            table.add_row(f"[italic]{escape(section)}[/italic]", *[""] * (len(t.header) - 2))
        table.add_row(*(escape(c) for c in r[1:]))
    return table
