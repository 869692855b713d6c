"""Layers point down: every import in the package (module level or inside a function) follows
the table of allowed edges below, the same table as docs/LAYOUT.md. Read from the sources with
``ast`` (nothing is imported), so a lazy import that points upward is caught too."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "cable_yaw"

# the base: parameters, schemas and math every layer may use (free among themselves)
BASE = {
    "_jit",
    "airflow",
    "config",
    "distributions",
    "model_mismatch",
    "geometry",
    "io",
    "monte_carlo",
    "noise",
    "params",
    "reference",
    "registry",
    "validate",
}
# unit (a subpackage or a top-level module of cable_yaw) -> the units it may import
ALLOWED: dict[str, set[str]] = {
    "cli": {"runs", "stability", "sim", "analysis", "control", "plant", "scenario", *BASE},
    "stability": {"sim", "analysis", "control", "plant", "scenario", *BASE},
    "runs": {"sim", "analysis", "control", "plant", "scenario", *BASE},
    "sim": {"control", "plant", "scenario", *BASE},
    "analysis": {"control", "plant", "scenario", *BASE},
    "control": {"plant", *BASE},
    "plant": BASE,
    "scenario": BASE,
    **{unit: BASE for unit in BASE},
}
FACADE = "__init__"  # cable_yaw/__init__.py: the public API (cy.run, cy.simulate, ...) may import any unit
HYDRA = ("hydra", "omegaconf")  # only the cli package composes configs (and hydra_plugins/, outside)


def _unit(rel: Path) -> str:
    return rel.parts[0].removesuffix(".py") if len(rel.parts) > 1 or rel.name != "__init__.py" else FACADE


def _imports(tree: ast.AST) -> list[tuple[str, int]]:
    """(imported module, line) of every import; ``from cable_yaw import x`` names ``cable_yaw.x``."""
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module == "cable_yaw":
                out += [(f"cable_yaw.{a.name}", node.lineno) for a in node.names]
            else:
                out.append((node.module, node.lineno))
    return out


def _edges() -> list[tuple[str, str, str]]:
    """(importing unit, imported module, file:line) for every import of the package's sources."""
    edges = []
    for f in sorted(PACKAGE.rglob("*.py")):
        rel = f.relative_to(PACKAGE)
        for mod, line in _imports(ast.parse(f.read_text(), str(f))):
            edges.append((_unit(rel), mod, f"cable_yaw/{rel}:{line}"))
    return edges


def test_the_table_covers_every_unit_of_the_package():
    units = {_unit(f.relative_to(PACKAGE)) for f in PACKAGE.rglob("*.py")} - {FACADE}
    assert units == set(ALLOWED)


def test_every_import_points_down():
    bad = []
    for src, mod, where in _edges():
        parts = mod.split(".")
        if parts[0] != "cable_yaw" or src == FACADE or len(parts) == 1:
            continue  # outside the package; the facade; `import cable_yaw` (its __version__)
        dst = parts[1]
        if dst in ("__version__",) or dst == src:
            continue
        if dst not in ALLOWED.get(src, set()):
            bad.append(f"{where}: {src} -> {dst} ({mod})")
    assert not bad, "imports pointing up or sideways:\n" + "\n".join(bad)


def test_only_the_cli_imports_hydra():
    bad = [f"{where}: {mod}" for src, mod, where in _edges() if mod.split(".")[0] in HYDRA and src != "cli"]
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize(
    "src, dst",
    [("control", "scenario"), ("sim", "analysis"), ("analysis", "sim"), ("sim", "runs"), ("io", "analysis")],
)
def test_the_edges_this_layout_removed_stay_forbidden(src, dst):
    """The upward edges issue 9 found (control -> scenario, sim -> analysis, analysis -> the
    campaign, io computing the metrics' errors) are not in the table."""
    assert dst not in ALLOWED[src]
