"""Test helpers: edited copies of the default prototype spec."""

from __future__ import annotations

import re
from pathlib import Path

from arq_bench.spec import DEFAULT_SPEC


def edit_spec(tmp_path: Path, *substitutions: tuple[str, str], name: str = "proto.toml") -> Path:
    """A copy of cad/arq.toml in tmp_path/cad with regex substitutions applied (each must hit)."""
    text = DEFAULT_SPEC.read_text()
    for pattern, repl in substitutions:
        text, n = re.subn(pattern, repl, text, flags=re.MULTILINE)
        assert n >= 1, f"pattern {pattern!r} not found in cad/arq.toml"
    (tmp_path / "cad").mkdir(exist_ok=True)
    path = tmp_path / "cad" / name
    path.write_text(text)
    return path
