"""Rig scenarios: the data files under testbench/ that say what a rig does.

A scenario names its rig (``drop``, ``wall``, ``pole``, ``hit``, ``unstructured``), the
conditions of the experiment (speed, contact type, angles, obstacle parameters), the vehicle
configuration (compliant or rigid, recovery on or off, Hall or IMU detector), the trials
(count, base seed, duration), the seeded variation between trials, and the paper's row it
reproduces (``[paper]``: the paper's figures live here and only here). The success criterion
is not per scenario: it is one function for every rig (:mod:`arq_bench.rigs.outcome`), with
its thresholds in ``[criterion]`` so they are stated beside the results they judge.

Overrides from the command line use dotted names (``conditions.speed_m_s=2.0``); a malformed
file, an unknown key or an impossible value gets one line naming the file, the field and the
reason.
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path
from typing import Any

from ..errors import ArqError
from ..files import read_text
from ..spec.loader import FieldError, build_dataclass
from ..workspace import Workspace, packaged
from .schema import (  # noqa: F401  (the schema's names, re-exported: rigs.scenario is their public place)
    Conditions,
    Criterion,
    Faults,
    Paper,
    Scenario,
    ScenarioError,
    Trials,
    Variation,
    Vehicle,
)

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib



def load_scenario(path_or_name: str | Path, overrides: dict[str, Any] | None = None,
                  workspace: Workspace | None = None) -> Scenario:
    """A scenario from a file, or by name from a workspace's testbench/ (``wall_one_arm``;
    default workspace: the paper's ARQ packaged with arq-bench)."""
    workspace = workspace or packaged()
    path = workspace.scenario_path(path_or_name)
    known = ", ".join(workspace.scenario_names()) or "none"
    try:
        raw = tomllib.loads(read_text(path, missing=f"no such scenario ({workspace.testbench_dir} has: {known})"))
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: not valid TOML ({exc})") from None
    except ArqError as exc:
        raise ScenarioError(str(exc)) from None
    for dotted, value in (overrides or {}).items():
        *parents, leaf = dotted.split(".")
        node = raw
        for key in parents:
            node = node.setdefault(key, {})
            if not isinstance(node, dict):
                raise ScenarioError(f"override {dotted}={value!r}: {key} is not a section")
        node[leaf] = value
    from .kinds import rig_classes

    rig = raw.get("rig")
    if rig not in rig_classes():
        raise ScenarioError(f"{path}: rig: unknown rig {rig!r} (expected one of: {', '.join(sorted(rig_classes()))})")
    try:
        values = build_dataclass(Scenario, raw)
    except FieldError as exc:
        # A field an override set (or made, under a section it named) is the override's fault, not the file's.
        by = next((k for k in (overrides or {}) if exc.where == k or exc.where.startswith(k + ".")
                   or k.startswith(exc.where + ".")), None)
        if by is not None:
            raise ScenarioError(f"override {by}={overrides[by]!r}: {exc.where}: {exc.reason}") from None
        raise ScenarioError(f"{path}: {exc.where}: {exc.reason}") from None
    f = values.get("faults")
    if f is not None and f.kind in ("noise", "offset") and f.value is None:
        raise ScenarioError(f"{path}: faults.value: a {f.kind} fault needs its value (volts)")
    values.setdefault("name", path.stem)
    return Scenario(**values, source_path=str(path))


def parse_override(text: str, flag: str = "--set") -> tuple[str, Any]:
    """``conditions.speed_m_s=2.0`` -> ("conditions.speed_m_s", 2.0): the value read against the
    field's type in the scenario schema (a word field, such as ``faults.kind``, takes ``nan`` as
    the word; a number field refuses ``nan`` and ``inf``), an unknown field refused; every
    refusal is one line naming ``flag`` and the field."""
    if "=" not in text:
        raise ScenarioError(f"{flag} {text!r}: expected section.field=value")
    key, value = (part.strip() for part in text.split("=", 1))
    return key, override_value(key, value, flag)


def _schema_field(key: str, flag: str, value: str):
    """The type and metadata of a scenario field by its dotted name; an unknown one refused."""
    import typing

    cls, parts = Scenario, key.split(".")
    for i, part in enumerate(parts):
        fields = {f.name: f for f in dataclasses.fields(cls) if not f.metadata.get("internal")}
        if part not in fields:
            where = ".".join(parts[:i]) or "the scenario"
            raise ScenarioError(f"{flag} {key}={value}: unknown field {part!r} of {where} (expected one of: "
                                f"{', '.join(sorted(fields))})")
        f = fields[part]
        tp = typing.get_type_hints(cls)[part]
        if i == len(parts) - 1:
            return tp, f.metadata
        if not dataclasses.is_dataclass(tp):
            raise ScenarioError(f"{flag} {key}={value}: {'.'.join(parts[:i + 1])} is a field, not a section")
        cls = tp
    raise ScenarioError(f"{flag} {key}={value}: {key} is a section, not a field")  # pragma: no cover


def _words(tp) -> bool:
    """Whether a field takes words (a string or one of listed words) rather than numbers or true/false."""
    import typing

    if typing.get_origin(tp) is typing.Literal:
        return all(isinstance(a, str) for a in typing.get_args(tp))
    return tp is str


def override_value(key: str, text: str, flag: str = "--set") -> Any:
    """The value of ``key`` written as ``text`` on the command line, read as the field's type and
    checked as the file's would be (one line naming ``flag`` and the field if it does not fit)."""
    from ..spec.loader import _convert

    if "." not in key and key not in {f.name for f in dataclasses.fields(Scenario)}:
        raise ScenarioError(f"{flag} {key}={text}: expected section.field=value, e.g. conditions.speed_m_s=2.0")
    tp, meta = _schema_field(key, flag, text)
    if dataclasses.is_dataclass(tp):
        raise ScenarioError(f"{flag} {key}={text}: {key} is a section, not a field")
    try:
        parsed = tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        parsed = text  # a bare word
    if _words(tp) and not isinstance(parsed, str):
        parsed = text  # a word field takes the text as written (``nan``, ``inf``, ``1``)
    try:
        _convert(tp, parsed, key, meta, None)
    except FieldError as exc:
        raise ScenarioError(f"{flag} {key}={text}: {exc.reason}") from None
    return parsed


def to_raw(obj: Any) -> Any:
    """A scenario (or any of its sections) back as plain TOML-like data."""
    if dataclasses.is_dataclass(obj):
        return {f.name: to_raw(getattr(obj, f.name)) for f in dataclasses.fields(obj)
                if not f.metadata.get("internal") and getattr(obj, f.name) is not None}
    return obj
