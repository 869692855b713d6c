"""The curated mutants of ``make mutants`` still apply to today's source: each fragment occurs
exactly once in its file, so a refactor cannot silently turn a mutant into a no-op or an error."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent / "mutants"))
import run_mutants  # noqa: E402


@pytest.mark.parametrize("mutant", run_mutants.MUTANTS, ids=lambda m: m.name)
def test_mutant_fragment_occurs_once(mutant):
    text = (run_mutants.ROOT / mutant.file).read_text()
    assert text.count(mutant.old) == 1, f"{mutant.file}: fragment found {text.count(mutant.old)} times"
    assert mutant.old != mutant.new


def test_mutant_names_are_unique():
    names = [m.name for m in run_mutants.MUTANTS]
    assert len(names) == len(set(names))
