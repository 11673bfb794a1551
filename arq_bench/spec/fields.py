"""Every field of a loaded prototype spec by its dotted name, and the ``inputs`` a number names.

A spec's fields are its dataclasses' leaves (numbers, vectors, strings, switches) named as the
TOML file names them: ``springs.stiffness_n_m``, ``materials.nylon.density_kg_m3``,
``components.battery.mass_kg``, ``parts.cage.material``. An optional field left out of the file
(``parts.cage.mass_kg`` = None) is not one.
"""

from __future__ import annotations

import dataclasses
import fnmatch
from collections.abc import Mapping
from typing import Any

from .schema import FieldError


def spec_fields(spec) -> dict[str, Any]:
    """The spec's fields by dotted name, in file order (the loader's internal fields left out)."""
    out: dict[str, Any] = {}
    _walk(spec, "", out)
    return out


def _walk(node: Any, where: str, out: dict) -> None:
    if dataclasses.is_dataclass(node):
        for f in dataclasses.fields(node):
            if not f.metadata.get("internal"):
                _walk(getattr(node, f.name), f"{where}.{f.name}" if where else f.name, out)
    elif isinstance(node, Mapping):
        for k, v in node.items():
            _walk(v, f"{where}.{k}" if where else str(k), out)
    elif node is not None:
        out[where] = node


def matching(pattern: str, names, itself: str = "") -> list[str]:
    """The names a field name or glob pattern of ``inputs`` stands for (never ``itself``)."""
    return [n for n in names if n != itself and fnmatch.fnmatchcase(n, pattern)]


def check_inputs(spec) -> None:
    """Every ``inputs`` entry of every number names a field of the spec (a pattern: at least one
    other than the number itself); raises ``FieldError`` naming the number's ``inputs``."""
    names = list(spec_fields(spec))
    for where, p in spec.provenance.items():
        for pattern in p.inputs:
            if not matching(pattern, names, where):
                raise FieldError(f"{where}.inputs", f"{pattern!r}: no such field in the spec")
