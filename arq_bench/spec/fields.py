"""Every field of a loaded prototype spec by its dotted name, and the ``inputs`` a number names.

A spec's fields are its dataclasses' leaves (numbers, vectors, strings, switches) named as the
TOML file names them: ``springs.stiffness_n_m``, ``materials.nylon.density_kg_m3``,
``components.battery.mass_kg``, ``parts.cage.material``. An optional field left out of the file
(``parts.cage.mass_kg`` = None) is not one.
"""

from __future__ import annotations

import dataclasses
import fnmatch
import functools
from collections.abc import Mapping
from typing import Any

from .schema import FieldError


def spec_fields(spec, unset: bool = False) -> dict[str, Any]:
    """The spec's fields by dotted name, in file order (the loader's internal fields left out; with
    ``unset``, also the optional ones this spec leaves out, as None: one of two alternatives such
    as ``rotors.max_thrust_n`` and ``rotors.thrust_coefficient_n_s2_rad2`` is still a field)."""
    out: dict[str, Any] = {}
    _walk(spec, "", out, unset)
    return out


def _walk(node: Any, where: str, out: dict, unset: bool = False) -> None:
    if dataclasses.is_dataclass(node):
        for f in dataclasses.fields(node):
            if not f.metadata.get("internal"):
                _walk(getattr(node, f.name), f"{where}.{f.name}" if where else f.name, out, unset)
    elif isinstance(node, Mapping):
        for k, v in node.items():
            _walk(v, f"{where}.{k}" if where else str(k), out, unset)
    elif node is not None or unset:
        out[where] = node


def matching(pattern: str, names, itself: str = "") -> list[str]:
    """The names a field name or glob pattern of ``inputs`` stands for (never ``itself``)."""
    return [n for n in names if n != itself and fnmatch.fnmatchcase(n, pattern)]


def check_inputs(spec) -> None:
    """Every ``inputs`` entry of every number names a field of the spec (a pattern: at least one
    other than the number itself); raises ``FieldError`` naming the number's ``inputs``."""
    unknown = _unknown_input(tuple(spec_fields(spec, unset=True)),
                             tuple((where, pattern) for where, p in spec.provenance.items() for pattern in p.inputs))
    if unknown is not None:
        where, pattern = unknown
        raise FieldError(f"{where}.inputs", f"{pattern!r}: no such field in the spec")


@functools.lru_cache(maxsize=16)
def _unknown_input(names: tuple[str, ...], inputs: tuple[tuple[str, str], ...]) -> tuple[str, str] | None:
    """The first (number, pattern) of ``inputs`` that matches none of ``names`` but the number itself
    (kept per names and inputs: the robots drawn from one spec all have the same)."""
    for where, pattern in inputs:
        if not matching(pattern, names, where):
            return where, pattern
    return None
