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


def _innermost_table(line: str) -> tuple[int, int] | None:
    """The span of the innermost ``{ ... }`` on a line (strings and comments respected), or None."""
    stack, best, i, quote = [], None, 0, ""
    while i < len(line):
        c = line[i]
        if quote:
            if quote == '"' and c == "\\":
                i += 2
                continue
            if c == quote:
                quote = ""
        elif c in "\"'":
            quote = c
        elif c == "#":
            break
        elif c == "{":
            stack.append(i)
        elif c == "}" and stack:
            start = stack.pop()
            if best is None or start > best[0]:
                best = (start, i + 1)
        i += 1
    return best


def _pairs(body: str) -> list[tuple[str, str]]:
    """The ``key = value`` pairs of an inline table's inside, each value as written (top-level
    commas split them; strings, lists and tables are kept whole)."""
    out, depth, quote, start, i = [], 0, "", 0, 0
    parts = []
    while i < len(body):
        c = body[i]
        if quote:
            if quote == '"' and c == "\\":
                i += 2
                continue
            if c == quote:
                quote = ""
        elif c in "\"'":
            quote = c
        elif c in "[{":
            depth += 1
        elif c in "]}":
            depth -= 1
        elif c == "," and depth == 0:
            parts.append(body[start:i])
            start = i + 1
        i += 1
    parts.append(body[start:])
    for part in parts:
        if part.strip():
            key, _, value = part.partition("=")
            out.append((key.strip(), value.strip()))
    return out


def rewrite_provenance(path: str | Path, entries: dict[str, tuple[str, str]], out: str | Path | None = None) -> Path:
    """Give numbers of the spec at ``path`` a new provenance, their values untouched; returns the
    file written (``out``, a new file, or ``path`` itself).

    ``entries`` maps a dotted field (``components.battery.mass_kg``, ``materials.nylon.density_kg_m3``)
    to its new ``(source, note)``. Each number's inline table, on a line of its own, is written
    again with its value as parsed, its reason to go beyond its plausible range kept, and its
    written tolerance and ``inputs`` dropped (they were claims of the old provenance: the number
    gets its new source's default). The new text must load and have exactly the old values (the
    same ``canonical_json``), or nothing is written.
    """
    import sys

    from . import load_spec
    from .schema import BEYOND_PLAUSIBLE

    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover
        import tomli as tomllib

    path = Path(path)
    target = Path(out) if out is not None else path
    if out is not None and target.exists():
        raise ArqError(f"{target}: already exists; give a new name")
    before = load_spec(path)
    text = read_text(path)
    raw = tomllib.loads(text)
    lines = text.splitlines(keepends=True)
    section: str | None = None
    done: set[str] = set()
    for i, line in enumerate(lines):
        m = re.match(r"\s*\[([^\]]+)\]\s*(#.*)?$", line)
        if m:
            section = m.group(1).strip().replace(" ", "")
            continue
        k = re.match(r"\s*([A-Za-z0-9_-]+)\s*=", line)
        if not k:
            continue
        prefix = f"{section}.{k.group(1)}" if section else k.group(1)
        for dotted, (source, note) in entries.items():
            if dotted != prefix and not dotted.startswith(prefix + "."):
                continue
            rest = dotted[len(prefix) + 1:].split(".") if dotted != prefix else []
            if len(re.findall(r"\bsource\s*=", line)) != 1 or not all(re.search(rf"\b{re.escape(r)}\s*=\s*\{{", line)
                                                                       for r in rest):
                continue
            node = raw
            for key in dotted.split("."):
                node = node[key]
            span = _innermost_table(line)
            if span is None or tomllib.loads(f"x = {line[span[0]:span[1]]}")["x"] != node:
                continue
            written = dict(_pairs(line[span[0] + 1:span[1] - 1]))
            table = f"{{ value = {written['value']}, source = {_toml_str(source)}"
            if BEYOND_PLAUSIBLE in written:
                table += f", {BEYOND_PLAUSIBLE} = {written[BEYOND_PLAUSIBLE]}"
            table += f", note = {_toml_str(note)} }}"
            lines[i] = line[:span[0]] + table + line[span[1]:]
            done.add(dotted)
    missing = sorted(set(entries) - done)
    if missing:
        raise ArqError(f"{path}: no line of its own for {', '.join(missing)} (only numbers written as "
                       "key = { value = ..., source = ... } on one line can be rewritten)")
    new = "".join(lines)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{target.name}.", suffix=".toml")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(new)
        after = load_spec(tmp)  # validate before writing
    finally:
        os.unlink(tmp)
    if after.canonical_json != before.canonical_json:  # pragma: no cover (a bug of this function)
        raise ArqError(f"{path}: rewriting the provenance would change a value; nothing written")
    write_atomic(target, new.encode())
    return target
