"""Argument types of the command line: every flag checked when it is parsed, before any work.

argparse calls a flag's ``type`` on its text; these types refuse what no command could use
(a count of trials of 0, an infinite speed, a picture 0 pixels wide, an output file under a
file) with the reason, which the command line prints as one line and exit 2, before anything
is created. Bounds that a schema already states (a scenario's trial count) are taken from it.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
from pathlib import Path


def _fail(reason: str):
    raise argparse.ArgumentTypeError(reason)


def whole(lo: int, hi: int | None = None):
    """A whole number in [lo, hi]."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            _fail(f"must be a whole number, got {text!r}")
        if value < lo or (hi is not None and value > hi):
            _fail(f"must be a whole number from {lo} to {hi}, got {value}" if hi is not None else
                  f"must be a whole number of at least {lo}, got {value}")
        return value
    return parse


def real(gt: float | None = None, ge: float | None = None, lt: float | None = None, le: float | None = None):
    """A finite number within the given bounds."""
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            _fail(f"must be a number, got {text!r}")
        if not math.isfinite(value):
            _fail(f"must be finite, got {text}")
        checks = ((gt, float.__gt__, "greater than"), (ge, float.__ge__, "at least"),
                  (lt, float.__lt__, "less than"), (le, float.__le__, "at most"))
        for bound, holds, word in checks:
            if bound is not None and not holds(value, float(bound)):
                _fail(f"must be {word} {bound:g}, got {value:g}")
        return value
    return parse


def schema_field(cls: type, name: str):
    """The value of a schema field (a dataclass with ``num`` bounds), checked as the file's is."""
    from ..spec.loader import FieldError, _number

    f = next(f for f in dataclasses.fields(cls) if f.name == name)
    tp = int if f.type in (int, "int") else float

    def parse(text: str):
        try:
            value = int(text) if tp is int else float(text)
        except ValueError:
            _fail(f"must be a {'whole number' if tp is int else 'number'}, got {text!r}")
        try:
            return _number(tp, value, name, f.metadata)
        except FieldError as exc:
            _fail(exc.reason)
    return parse


def power_of_two(lo: int, hi: int):
    """A power of two in [lo, hi] (a Sobol' sequence's sample size)."""
    def parse(text: str) -> int:
        value = whole(lo, hi)(text)
        if value & (value - 1):
            _fail(f"must be a power of two (Sobol' sampling), got {value}")
        return value
    return parse


def globs(text: str) -> list[str]:
    """A comma-separated list of field globs (``springs.*,contact.*``), none of them empty."""
    items = [t.strip() for t in text.split(",")]
    if not all(items):
        _fail(f"expected GLOB[,GLOB...] such as springs.*,contact.*, got {text!r}")
    return items


def scheduler_address(text: str) -> str:
    """``tcp://HOST:PORT`` of a Dask scheduler (its form; whether it answers is the campaign's to find)."""
    scheme, sep, rest = text.partition("://")
    host, colon, port = rest.rpartition(":")
    if not sep or not scheme or not host or not colon or not port.isdigit() or not 0 < int(port) < 65536:
        _fail(f"expected an address like tcp://HOST:PORT, got {text!r}")
    return text


def _writable_folder(path: Path, target: Path) -> None:
    """The nearest existing folder at or above ``path`` must be a folder that can hold files (to
    make ``target``): tried by making a file there and removing it (a permission bit does not
    tell: root may write anywhere the bits allow, yet not under ``/proc``, a read-only mount or a
    full disk)."""
    import tempfile

    here = path
    while not here.exists():
        if here.parent == here:
            break
        here = here.parent
    if not here.is_dir():
        _fail(f"{here} is a file, not a folder, so {target} cannot be made")
    before = here.stat()
    try:
        fd, probe = tempfile.mkstemp(dir=here, prefix=".arq-bench-probe-")
    except OSError as exc:
        _fail(f"{here}: cannot write there ({exc.strerror or exc}), so {target} cannot be made")
    os.close(fd)
    os.unlink(probe)
    try:  # (the folder as it was: a refused command leaves nothing changed, not even its time stamp)
        os.utime(here, ns=(before.st_atime_ns, before.st_mtime_ns))
    except OSError:
        pass


def output_file(text: str) -> Path:
    """A file a command will write (its folder is made if missing)."""
    path = Path(text)
    if path.is_dir():
        _fail(f"{path} is a folder; give a file name")
    _writable_folder(path.parent, path)
    return path


def output_dir(text: str) -> Path:
    """A folder a command will write into (made if missing)."""
    path = Path(text)
    if path.exists() and not path.is_dir():
        _fail(f"{path} is a file, not a folder")
    _writable_folder(path, path)
    return path


def check_output(path: str | Path, what: str, folder: bool = False) -> Path:
    """The same checks for an output a command chose itself (a default such as the workspace's
    ``results/rigs.sqlite``), before any work: one line naming ``what`` (the flag whose default it
    is) if it cannot be written."""
    from ..errors import ArqError

    try:
        return (output_dir if folder else output_file)(str(path))
    except argparse.ArgumentTypeError as exc:
        raise ArqError(f"{what}: {exc}") from None
