"""The runnable examples of the documentation: fenced ``python`` blocks marked ``<!-- test: run -->``."""

from __future__ import annotations

import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
DOCS = REPO / "docs"
MARK = "<!-- test: run -->"

# The marker, then (blank lines allowed) a ```python fence, its body, the closing fence.
_RUNNABLE = re.compile(re.escape(MARK) + r"\s*\n```python\n(.*?)^```", re.S | re.M)


def runnable_blocks(page: Path) -> list[str]:
    """The marked Python blocks of one Markdown page, in order."""
    return _RUNNABLE.findall(page.read_text(encoding="utf-8"))


def all_runnable() -> list[tuple[str, int, str]]:
    """(page relative to the repository, index on the page, code) of every marked block in docs/."""
    out = []
    for page in sorted(DOCS.rglob("*.md")):
        for i, code in enumerate(runnable_blocks(page)):
            out.append((page.relative_to(REPO).as_posix(), i, code))
    return out
