"""Putting a chosen spring into a prototype spec file, keeping its layout and comments.

Each of ``stiffness_n_m``, ``damping_n_s_m``, ``preload_n`` in the ``[springs]`` table is
rewritten in place (one regular expression on its line) as ``{ value = ..., source = ...,
note = "..." }``; nothing else in the file changes. The new file is validated with
``load_spec`` before it replaces the old one, so a failure leaves the file as it was.
"""

from __future__ import annotations

import os
import re
import tempfile
from pathlib import Path

from ..errors import ArqError

KEYS = ("stiffness_n_m", "damping_n_s_m", "preload_n")


def _toml_str(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def write_springs(path: str | Path, values: dict[str, float], source: str, note: str):
    """Write spring values into the ``[springs]`` table of a spec file and return the reloaded spec.

    Parameters
    ----------
    path : the spec (TOML)
    values : any of ``stiffness_n_m``, ``damping_n_s_m``, ``preload_n`` (SI)
    source : provenance (``derived`` for a sizing, ``calibrated`` for an identification)
    note : provenance note (names the command that chose the value)
    """
    from ..spec import load_spec

    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8").splitlines(keepends=True)
    except OSError as exc:
        raise ArqError(f"{path}: cannot read ({exc.strerror})") from None
    section = None
    done = set()
    for i, line in enumerate(lines):
        m = re.match(r"\s*\[([^\]]+)\]\s*(#.*)?$", line)
        if m:
            section = m.group(1).strip()
            continue
        if section != "springs":
            continue
        for key in KEYS:
            if key in values and re.match(rf"\s*{key}\s*=", line):
                indent = re.match(r"\s*", line).group(0)
                eol = "\n" if line.endswith("\n") else ""
                lines[i] = (f"{indent}{key} = {{ value = {float(values[key])!r}, source = {_toml_str(source)}, "
                            f"note = {_toml_str(note)} }}{eol}")
                done.add(key)
    missing = [k for k in values if k not in done]
    if missing:
        raise ArqError(f"{path}: [springs] has no line for {', '.join(missing)}")
    text = "".join(lines)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        load_spec(tmp)  # validate before replacing
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return load_spec(path)
