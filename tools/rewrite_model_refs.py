"""Point every reference to the team's spec note (kept outside the repository) at docs/MODEL.md.

docs/MODEL.md keeps the spec note's section numbers, so the rewrite is mechanical: the file name is
replaced and the section references stay as they are.

* In Markdown files a reference becomes a relative link, to the section's anchor when a section
  follows: `` `<spec>` §4.1 `` -> ``[MODEL.md §4.1](MODEL.md#s4.1)`` from docs/,
  ``[docs/MODEL.md §4.1](docs/MODEL.md#s4.1)`` from the root.
* Everywhere else the name is replaced in place, quoting kept: ````<spec>```` -> ````docs/MODEL.md````.

Usage, from anywhere in the repository:

    python tools/rewrite_model_refs.py          # rewrite, list the files changed
    python tools/rewrite_model_refs.py --check  # list what would change, exit 1 if anything would

Idempotent: a second run changes nothing. Runs over the files git knows (tracked, or new and not
ignored); tests/test_docs.py checks that none is left.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGET = ROOT / "docs" / "MODEL.md"
SPEC = "equations" + ".md"  # spelt in pieces so that this file is not a reference itself

_MD_REF = re.compile(r"`?" + re.escape(SPEC) + r"`?(?P<sec> §(?P<num>\d+[a-z]?(?:\.\d+)*))?")


def _files() -> list[Path]:
    out = subprocess.run(
        ["git", "ls-files", "--cached", "--others", "--exclude-standard"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    return [ROOT / line for line in out.splitlines() if line and (ROOT / line).is_file()]


def rewrite_markdown(text: str, path: Path) -> str:
    """Each reference in a Markdown file -> a relative link to MODEL.md (and its section)."""
    rel = Path(os.path.relpath(TARGET, path.parent)).as_posix()
    label = "MODEL.md" if path.parent == TARGET.parent else "docs/MODEL.md"

    def link(m: re.Match) -> str:
        if m.group("num"):
            return f"[{label}{m.group('sec')}]({rel}#s{m.group('num')})"
        return f"[{label}]({rel})"

    return _MD_REF.sub(link, text)


def rewrite_other(text: str) -> str:
    """Each reference elsewhere (code, comments, YAML) -> docs/MODEL.md, quoting kept."""
    return text.replace(SPEC, "docs/MODEL.md")


def rewrite(path: Path) -> str | None:
    """The rewritten text of ``path``, or None when it has no reference (or is not text)."""
    try:
        text = path.read_text(encoding="utf-8")
    except (UnicodeDecodeError, OSError):
        return None
    if SPEC not in text:
        return None
    return rewrite_markdown(text, path) if path.suffix == ".md" else rewrite_other(text)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="change nothing; exit 1 if a file would change")
    args = ap.parse_args(argv)
    changed = []
    for path in _files():
        new = rewrite(path)
        if new is None:
            continue
        changed.append(path.relative_to(ROOT).as_posix())
        if not args.check:
            path.write_text(new, encoding="utf-8")
    for name in changed:
        print(name)
    return 1 if args.check and changed else 0


if __name__ == "__main__":
    sys.exit(main())
