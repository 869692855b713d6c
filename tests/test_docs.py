"""The model document docs/MODEL.md is the target of every model reference in the repository.

Code comments, docstrings, config comments and the docs cite sections (``§5.6``), open questions
(``Q26``) and equation numbers (``(26)``, ``(A6)``). These tests check that each cited section has
a heading in MODEL.md, each question is listed in its §15 table, each equation number is defined
there (a bold ``**(NN)**`` label), that no file still points to the spec note outside the
repository, and that the equation labels attached to quantities in the config and the log schema
are the right ones.
"""

from __future__ import annotations

import io
import re
import subprocess
import tokenize
from pathlib import Path

import pytest

from cable_yaw import config as cf
from cable_yaw.io.schema import SCHEMA

ROOT = Path(__file__).resolve().parents[1]
MODEL = ROOT / "docs" / "MODEL.md"
SPEC_NAME = "equations" + ".md"  # spelt so that this file does not refer to it itself
THIS = Path(__file__).resolve()

SECTION_RE = re.compile(r"§\s?(\d+[a-z]?(?:\.\d+)*)")
QUESTION_RE = re.compile(r"\bQ(\d{1,2})\b")
# the paper's numbers and our lettered labels (A1)-(A6), (B1), (K1), (K2), (M1), (S1)
EQUATION_RE = re.compile(r"\(((?:[ABKMS])?\d{1,2})\)")
EQUATION_DEF_RE = re.compile(r"\*\*\(((?:[ABKMS])?\d{1,2})\)\*\*")
HEADING_RE = re.compile(r"^#{2,4} §(\d+[a-z]?(?:\.\d+)*)\s", re.M)
ANCHOR_RE = re.compile(r'<a id="s(\d+[a-z]?(?:\.\d+)*)"></a>')
QUESTION_ROW_RE = re.compile(r"^\| Q(\d+) \|", re.M)

# Where references are checked: the package, the configs, the docs, and the other sources.
SCANNED_DIRS = ("cable_yaw", "conf", "docs", "experiments", "tests", "benchmarks", "hydra_plugins")
SCANNED_FILES = ("README.md",)


def _repo_files() -> list[Path]:
    """Files of the repository (tracked or new, not ignored); a plain walk without git."""
    try:
        out = subprocess.run(
            ["git", "ls-files", "--cached", "--others", "--exclude-standard"],
            cwd=ROOT,
            capture_output=True,
            text=True,
            check=True,
        ).stdout
        files = [ROOT / line for line in out.splitlines() if line]
    except (OSError, subprocess.CalledProcessError):
        skip = {".git", ".venv", "outputs", "__pycache__", ".pytest_cache", ".ruff_cache"}
        files = [p for p in ROOT.rglob("*") if p.is_file() and not skip & set(p.relative_to(ROOT).parts)]
    return sorted(p for p in files if p.is_file())


def _python_prose(text: str) -> str:
    """Comments and string literals (docstrings, schema descriptions) of a Python source."""
    parts = []
    for tok in tokenize.generate_tokens(io.StringIO(text).readline):
        if tok.type in (tokenize.COMMENT, tokenize.STRING):
            parts.append(tok.string)
        elif tok.type == getattr(tokenize, "FSTRING_MIDDLE", -1):
            parts.append(tok.string)
    return "\n".join(parts)


def _yaml_prose(text: str) -> str:
    """The comments of a YAML file."""
    return "\n".join(line.split("#", 1)[1] for line in text.splitlines() if "#" in line)


def _prose(path: Path) -> str | None:
    text = path.read_text(encoding="utf-8")
    if path.suffix == ".py":
        return _python_prose(text)
    if path.suffix in (".yaml", ".yml"):
        return _yaml_prose(text)
    if path.suffix == ".md":
        return text
    return None


def _scanned() -> list[Path]:
    out = []
    for p in _repo_files():
        rel = p.relative_to(ROOT)
        if p == THIS or p.suffix not in (".py", ".yaml", ".yml", ".md"):
            continue
        if rel.parts[0] in SCANNED_DIRS or str(rel) in SCANNED_FILES:
            out.append(p)
    return out


def _references(regex: re.Pattern) -> dict[str, list[str]]:
    """Cited label -> the files citing it."""
    refs: dict[str, list[str]] = {}
    for p in _scanned():
        prose = _prose(p)
        for label in set(regex.findall(prose or "")):
            refs.setdefault(label, []).append(str(p.relative_to(ROOT)))
    return refs


MODEL_TEXT = MODEL.read_text(encoding="utf-8")
SECTIONS = set(HEADING_RE.findall(MODEL_TEXT))
QUESTIONS = set(QUESTION_ROW_RE.findall(MODEL_TEXT))
EQUATIONS = set(EQUATION_DEF_RE.findall(MODEL_TEXT))


def test_model_document_structure():
    """§1-§16 (with §12b) are all there, each heading has its anchor, Q1-Q27 are all listed."""
    assert {str(k) for k in range(1, 17)} | {"12b"} <= SECTIONS
    assert SECTIONS == set(ANCHOR_RE.findall(MODEL_TEXT))
    assert {str(k) for k in range(1, 28)} == QUESTIONS
    # every equation the code evaluates has its definition; the paper's are (1)-(65)
    assert not {str(k) for k in range(1, 66)} - EQUATIONS
    assert {"A1", "A2", "A3", "A4", "A5", "A6", "B1", "K1", "K2", "M1", "S1"} <= EQUATIONS


def test_the_scan_sees_the_references():
    """Guard against a scan that silently finds nothing."""
    assert len(_references(SECTION_RE)) > 20
    assert {"1", "13", "26"} <= set(_references(QUESTION_RE))
    assert {"26", "28", "A6", "K2", "M1"} <= set(_references(EQUATION_RE))


def test_cited_sections_exist():
    missing = {s: f for s, f in _references(SECTION_RE).items() if s not in SECTIONS}
    assert not missing, f"sections cited but not in docs/MODEL.md: {missing}"


def test_cited_questions_are_listed():
    missing = {q: f for q, f in _references(QUESTION_RE).items() if q not in QUESTIONS}
    assert not missing, f"open questions cited but not listed in docs/MODEL.md §15: {missing}"


def test_cited_equations_are_defined():
    missing = {e: f for e, f in _references(EQUATION_RE).items() if e not in EQUATIONS}
    assert not missing, f"equation numbers cited but not defined in docs/MODEL.md: {missing}"


def test_no_reference_to_the_spec_outside_the_repository():
    """The spec note is not part of a clone: every reference goes to docs/MODEL.md instead."""
    offenders = []
    for p in _repo_files():
        if p == THIS:
            continue
        try:
            text = p.read_text(encoding="utf-8")
        except (UnicodeDecodeError, OSError):
            continue
        if SPEC_NAME in text:
            offenders.append(str(p.relative_to(ROOT)))
    assert not offenders, f"files referring to {SPEC_NAME} (run tools/rewrite_model_refs.py): {offenders}"


def _model_table(section: str) -> list[list[str]]:
    """Rows (cells) of the first table after the heading of ``section`` in MODEL.md."""
    start = MODEL_TEXT.index(f"## §{section} ")
    rows = []
    for line in MODEL_TEXT[start:].splitlines()[1:]:
        if line.startswith("#"):
            break
        if line.startswith("|") and not line.startswith("|---"):
            rows.append([c.strip() for c in line.strip("|").split("|")])
        elif rows and not line.startswith("|"):
            break
    return rows


def _config_comments(cls: type) -> dict[str, str]:
    """Field name -> its end-of-line comment in cable_yaw/config.py, for one schema class."""
    src = (ROOT / "cable_yaw" / "config.py").read_text(encoding="utf-8")
    body = src[src.index(f"class {cls.__name__}") :]
    body = body[: body.index("\n\n\n")] if "\n\n\n" in body else body
    out = {}
    for m in re.finditer(r"^    (\w+): [^\n#]*#([^\n]*)$", body, re.M):
        out[m.group(1)] = m.group(2)
    return out


def test_gain_comments_cite_the_equations_the_gain_enters():
    """Each Table 4 gain's comment in config.py cites only equations that §12b says it enters."""
    rows = _model_table("12b")
    enters = {}
    for row in rows[1:]:
        fields = re.findall(r"`gains\.(\w+)`", row[2])
        for f in fields:
            enters[f] = set(EQUATION_RE.findall(row[3]))
    gain_fields = {f.name for f in cf.GainsConfig.__dataclass_fields__.values()}
    assert set(enters) == gain_fields
    comments = _config_comments(cf.GainsConfig)
    for name in gain_fields:
        cited = set(EQUATION_RE.findall(comments[name]))
        assert cited, f"gains.{name}: its comment names no equation"
        assert cited <= enters[name], f"gains.{name}: comment cites {cited}, §12b says {enters[name]}"


# The equation each log quantity is defined by (MODEL.md §5.1, §6, §13).
SCHEMA_EQUATIONS = {
    "payload/force_desired": {"26"},
    "payload/moment_desired": {"28"},
    "quadrotors/attitude_desired": {"42"},
    "errors/payload_tilt": {"64"},
    "errors/payload_heading": {"64"},
    "errors/quadrotor_tilt": {"64"},
    "errors/quadrotor_heading": {"64"},
    "errors/cable_swing": {"65"},
}


@pytest.mark.parametrize("spec", SCHEMA, ids=lambda s: s.path)
def test_log_schema_equation_labels(spec):
    """A dataset description that names an equation names the right one (F_d is (26), not (28))."""
    cited = set(EQUATION_RE.findall(spec.description))
    assert cited == SCHEMA_EQUATIONS.get(spec.path, set()), spec.description
