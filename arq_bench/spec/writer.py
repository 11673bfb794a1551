"""Writing chosen numbers into a prototype spec file, keeping its layout and comments.

Each number (``section.key``, written on a line of its own in its ``[section]`` table) is
rewritten in place (one regular expression on its line) as ``{ value = ..., source = ...,
note = "..." }``; nothing else in the file changes. The new text is validated with
:func:`~arq_bench.spec.load_spec` (beside the file, so its meshes resolve) before it replaces
the file or is written as a new one: a failure writes nothing.
"""

from __future__ import annotations

import os
import re
import tempfile
from pathlib import Path

from ..errors import ArqError
from ..files import read_text, write_atomic


def _toml_str(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def rewrite_numbers(path: str | Path, values: dict[str, float], source: str, note: str,
                    out: str | Path | None = None, tolerances: dict | None = None) -> Path:
    """Write ``values`` (``{"springs.stiffness_n_m": 9480.0, ...}``) into the spec at ``path``, or
    into a new spec ``out`` made from it; returns the file written.

    Parameters
    ----------
    path : the spec (TOML)
    values : dotted ``section.key`` names and their values (SI; a list for a vector)
    source : provenance (``derived`` for a sizing or a design search, ``calibrated`` for an identification)
    note : provenance note (names the command that chose the value)
    out : a new file to write instead of replacing ``path`` (refused if it exists)
    tolerances : per dotted name, a :class:`~arq_bench.spec.tolerance.Tolerance` to write with the
        number (else none is written, and the number has its new source's default)
    """
    from . import load_spec

    path = Path(path)
    target = Path(out) if out is not None else path
    if out is not None and target.exists():
        raise ArqError(f"{target}: already exists; give a new name")
    lines = read_text(path).splitlines(keepends=True)
    section = None
    done = set()
    for i, line in enumerate(lines):
        m = re.match(r"\s*\[([^\]]+)\]\s*(#.*)?$", line)
        if m:
            section = m.group(1).strip()
            continue
        for dotted, value in values.items():
            sec, key = dotted.rsplit(".", 1)
            if section == sec and re.match(rf"\s*{re.escape(key)}\s*=", line):
                indent = re.match(r"\s*", line).group(0)
                eol = "\n" if line.endswith("\n") else ""
                t = (tolerances or {}).get(dotted)
                spread = "" if t is None else (f", tolerance = {t.relative!r}" if t.relative is not None
                                               else f", tolerance_abs = {t.absolute!r}")
                text = (f"[{', '.join(repr(float(v)) for v in value)}]" if isinstance(value, (list, tuple))
                        else repr(float(value)))
                lines[i] = (f"{indent}{key} = {{ value = {text}, source = {_toml_str(source)}{spread}, "
                            f"note = {_toml_str(note)} }}{eol}")
                done.add(dotted)
    missing = sorted(set(values) - done)
    if missing:
        raise ArqError(f"{path}: no line of its own for {', '.join(missing)} (only numbers written as "
                       "key = { ... } on a line of their table can be written back)")
    text = "".join(lines)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{target.name}.", suffix=".toml")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        load_spec(tmp)  # validate before writing
    finally:
        os.unlink(tmp)
    write_atomic(target, text.encode())
    return target
