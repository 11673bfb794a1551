"""Reading and writing the project's files: whole or not at all, and text that is text.

Everything a command writes goes through :func:`write_atomic` (a temporary beside the target,
then renamed over it), so parallel writers of the same content and an interrupted write leave
a complete file; everything it reads as text goes through :func:`read_text`, so a file that
cannot be read or is not UTF-8 text is one line naming it, not a traceback.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from .errors import ArqError


def write_atomic(path: Path, data: bytes) -> None:
    """Write a file whole or not at all (its folder is created if missing)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_json_and_figure(out_dir: str | Path, stem: str, data, draw) -> list[Path]:
    """A study's outputs into ``out_dir``: ``STEM.json`` (``data``, indented) and ``STEM.png``
    (``draw(path)`` makes it); the paths written."""
    import json

    out_dir = Path(out_dir)
    json_path, fig_path = out_dir / f"{stem}.json", out_dir / f"{stem}.png"
    write_atomic(json_path, json.dumps(data, indent=2).encode())
    draw(fig_path)
    return [json_path, fig_path]


def existing_file(path: str | Path) -> Path:
    """``path`` if it names a file; :class:`ArqError` saying what it is otherwise."""
    path = Path(path)
    if path.is_dir():
        raise ArqError(f"{path}: is a directory, not a file")
    if not path.is_file():
        raise ArqError(f"{path}: file not found")
    return path


def read_text(path: str | Path, missing: str = "file not found") -> str:
    """The UTF-8 text of a file; :class:`ArqError` naming the file and the reason otherwise
    (``missing``: what to say when it does not exist)."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise ArqError(f"{path}: {missing}") from None
    except IsADirectoryError:
        raise ArqError(f"{path}: is a directory, not a file") from None
    except OSError as exc:
        raise ArqError(f"{path}: cannot read ({exc.strerror})") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[:exc.start].count(b"\n") + 1
        raise ArqError(f"{path}: not UTF-8 text (byte {data[exc.start]:#04x} on line {line})") from None
