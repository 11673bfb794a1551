"""Load a prototype TOML file into one validated, immutable :class:`PrototypeSpec`.

Every number in the file is written with its provenance::

    stroke_m = { value = 0.012, source = "assumed", note = "1/18 RC shock absorber travel" }

A number outside its plausible range (``schema.py``) needs a reason written beside it::

    stiffness_n_m = { value = 4e5, source = "assumed", beyond_plausible = "a 20 kg lifter" }

and may carry a tolerance, relative or in its unit (``tolerance.py``: the defaults by source, and
the numbers that are never drawn)::

    damping_n_s_m = { value = 15.0, source = "assumed", tolerance = 0.5 }

and a derived or calibrated number names what it was computed from (each a field of the spec,
or a glob pattern of them; :mod:`arq_bench.spec.diff` flags it when one changes)::

    mass_kg = { value = 0.299, source = "derived", inputs = ["reference.total_mass_kg"], note = "..." }

Anything that does not fit the schema (a wrong type, a missing or unknown key, a value out of
its bounds or, without a reason, out of its plausible range) or does not fit together
(``consistency.py``: rates, arms, rotors, cages, components) raises :class:`SpecError` naming
the field and the reason, so that the command line can print one line and exit non-zero.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import json
import math
import sys
import types
import typing
from pathlib import Path
from typing import Any

from ..errors import ArqError
from ..files import read_text
from .consistency import check_consistency
from .fields import check_inputs
from .schema import BEYOND_PLAUSIBLE, SOURCES, FieldError, PrototypeSpec, Provenance
from .tolerance import SOFTWARE_SECTIONS, TOLERANCE, TOLERANCE_ABS, Tolerance, default_tolerance, never_drawn

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

class SpecError(ArqError):
    """A prototype spec that cannot be used; the message names the file and the field."""


def load_spec(path: str | Path | None = None, overrides: dict[str, Any] | None = None,
              as_built: bool = False) -> PrototypeSpec:
    """Read, validate and freeze a prototype spec.

    Parameters
    ----------
    path
        The TOML file (default: the paper's ARQ packaged with arq-bench; a command's default is
        its workspace's, :class:`arq_bench.workspace.Workspace`).
    overrides
        Dotted field paths to replace values in the file before validation, e.g.
        ``{"springs.stiffness_n_m": 5000.0}``. An overridden number's provenance becomes
        ``assumed`` with the note "command-line override"; its reason to go beyond the plausible
        range is kept, and so is its spread: the file's tolerance (written, or the default of the
        file's source), fitted to the field's range around the new value when drawn.
    as_built
        The spec is of a robot as built, a draw of a design's tolerances (:mod:`arq_bench.uncertainty`),
        not a design: the checks across fields stand but for the Hall chain's rest-reading margin
        (:func:`~arq_bench.spec.consistency.check_consistency`): a built robot whose tared rest
        reading is over the threshold is flown, and its trial records what its detector does.

    Returns
    -------
    PrototypeSpec
        The validated spec, with ``provenance`` for every number and ``canonical_json``
        (the parsed values without their provenance, for hashing).
    """
    if path is None:
        from ..workspace import default_spec_path

        path = default_spec_path()
    path = Path(path)
    try:
        text = read_text(path)
    except ArqError as exc:
        raise SpecError(str(exc)) from None
    key = (str(path.resolve()), text, json.dumps(overrides or {}, sort_keys=True, default=repr), as_built)
    if key not in _LOADED:  # the same file text and overrides: the same (frozen) spec, not parsed again
        if len(_LOADED) >= 64:
            _LOADED.clear()
        _LOADED[key] = _load(path, text, overrides, as_built)
    return _LOADED[key]


_LOADED: dict = {}


@functools.lru_cache(maxsize=8)
def _parsed(path: Path, text: str) -> dict:
    """The file's TOML, parsed once per text (drawn robots load the same file with other overrides)."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{path}: not valid TOML ({exc})") from None


@functools.cache
def _hints(cls: type) -> dict:
    return typing.get_type_hints(cls)


def _load(path: Path, text: str, overrides: dict[str, Any] | None, as_built: bool = False) -> PrototypeSpec:
    raw = copy.deepcopy(_parsed(path, text))
    for dotted, value in (overrides or {}).items():
        _apply_override(raw, dotted, value, path)
    provenance: dict[str, Provenance] = {}
    try:
        values = _build(PrototypeSpec, raw, "", provenance)
        spec = PrototypeSpec(
            **values,
            source_path=str(path.resolve()),
            provenance=types.MappingProxyType(provenance),
            canonical_json=json.dumps(_values_only(raw), sort_keys=True, separators=(",", ":")),
        )
        check_inputs(spec)
        check_consistency(spec, as_built)
        spec = _with_cage(spec)
    except FieldError as exc:
        raise SpecError(f"{path}: {exc.where}: {exc.reason}") from None
    return spec


def _with_cage(spec: PrototypeSpec) -> PrototypeSpec:
    """The spec with its cage's derived numbers (``contact.stiffness_n_m``, ``cage_load_limit_n``,
    ``cage_series_stiffness_n_m``) filled from the cage's own model (:mod:`arq_bench.parts.cage`)."""
    from ..parts.cage import cage_contact

    c = spec.contact
    try:
        cage = cage_contact(spec, c.cage_contact_factor, c.cage_series_factor, c.cage_strength_factor)
    except ValueError:
        name = spec.parts.cage.material
        raise FieldError(f"materials.{name}" if name else "parts.cage.material",
                         "the cage's material needs youngs_modulus_pa and strength_pa (its stiffness and breaking "
                         "load are modelled from its section and material: arq_bench/parts/cage.py)") from None
    contact = dataclasses.replace(c, stiffness_n_m=cage.per_point_stiffness_n_m, cage_load_limit_n=cage.load_limit_n,
                                  cage_series_stiffness_n_m=cage.series_stiffness_n_m)
    return dataclasses.replace(spec, contact=contact)


def _values_only(node: Any) -> Any:
    """The parsed file without provenance: what the model is built from. Notes, the reasons
    for going beyond a plausible range and the tolerances don't count: the same values make the
    same URDF and fly the same nominal trials, whatever is written beside them."""
    if isinstance(node, dict):
        if "value" in node and set(node) <= _NUMBER_KEYS:
            return node["value"]
        return {k: _values_only(v) for k, v in node.items()}
    return node


KEPT_DEFAULT = "__tolerance_kept__"
"""Marks the tolerance an override carried over from the file (written there, or its source's
default): fitted by the draw to the field's range around the new value, as a default is, rather
than refused by the loader. Written by the loader only."""
INPUTS = "inputs"
"""The key of a derived or calibrated number's table that names what it was computed from."""
_NUMBER_KEYS = {"value", "source", "note", BEYOND_PLAUSIBLE, TOLERANCE, TOLERANCE_ABS, KEPT_DEFAULT, INPUTS}


def _apply_override(raw: dict, dotted: str, value: Any, path: Path) -> None:
    if dotted in _DERIVED:
        raise SpecError(f"{path}: override {dotted}: derived from the cage's own model now (arq_bench/parts/cage.py): "
                        "override the cage's geometry, its material or a contact.cage_*_factor instead")
    *parents, leaf = dotted.split(".")
    node = raw
    for key in parents:
        node = node.get(key)
        if not isinstance(node, dict):
            raise SpecError(f"{path}: override {dotted}: no such field")
    current = node.get(leaf)
    if isinstance(current, dict) and "value" in current:
        node[leaf] = {"value": value, "source": "assumed", "note": "command-line override"}
        if BEYOND_PLAUSIBLE in current:  # the file's reason covers a replacement for the same number
            node[leaf][BEYOND_PLAUSIBLE] = current[BEYOND_PLAUSIBLE]
        # Another value of the same part keeps its spread: the file's tolerance, written or its
        # source's default (a design candidate's stiffness is not less certain than the file's).
        kept = _kept_tolerance(dotted, current)
        if kept:
            node[leaf].update(kept)
    elif leaf in node:
        # (a copy: a table given whole, such as [materials] with a row added, must not be the one
        # a later override of one of its numbers writes into, nor the caller's)
        node[leaf] = copy.deepcopy(value)
    elif _optional_field(dotted) is not None:
        # A field with a default that the file leaves out (added to the schema after it was
        # written): set as the file would write it, a number with its provenance.
        kind = _hints(_optional_field(dotted)[0])[leaf]
        numeric = kind not in (str, bool) and typing.get_origin(kind) is not typing.Literal
        node[leaf] = {"value": value, "source": "assumed", "note": "command-line override"} if numeric else value
    else:
        raise SpecError(f"{path}: override {dotted}: no such field")


def _optional_field(dotted: str) -> tuple[type, dataclasses.Field] | None:
    """The section's dataclass and its field of a dotted name that has a default (else None)."""
    cls: Any = PrototypeSpec
    *parents, leaf = dotted.split(".")
    for key in parents:
        hint = _hints(cls).get(key) if dataclasses.is_dataclass(cls) else None
        if hint is None or not dataclasses.is_dataclass(hint):
            return None
        cls = hint
    f = next((f for f in dataclasses.fields(cls) if f.name == leaf and not f.metadata.get("internal")), None)
    if f is None or (f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING):
        return None
    return cls, f


_DERIVED = ("contact.stiffness_n_m", "contact.cage_load_limit_n", "contact.cage_series_stiffness_n_m")
"""The numbers the loader derives (from the cage model): never written, never overridden."""


def _kept_tolerance(dotted: str, current: dict) -> dict:
    """The tolerance keys an override of ``dotted`` carries over from the file's entry: the one
    written, or its source's default, marked as kept (the draw fits it to the field's range around
    the new value; it is not checked as a written one would be). A whole number's is never drawn
    (the draw leaves whole numbers out by their type)."""
    written = {k: current[k] for k in (TOLERANCE, TOLERANCE_ABS) if k in current}
    if written:
        return {**written, KEPT_DEFAULT: True}
    t = default_tolerance(dotted, current.get("source", "assumed"))
    if t is None:
        return {}
    return {TOLERANCE: t.relative, KEPT_DEFAULT: True} if t.relative is not None else \
        {TOLERANCE_ABS: t.absolute, KEPT_DEFAULT: True}


def _join(where: str, key: str) -> str:
    return f"{where}.{key}" if where else key


MOVED = {
    "rotors.max_thrust_to_weight": "no longer an input: a rotor's maximum thrust comes from its own parts "
    "(rotors.thrust_coefficient_n_s2_rad2 or a datasheet's rotors.max_thrust_n, at rotors.max_speed_rad_s); "
    "the measured ratio, if any, is a check in reference.max_thrust_to_weight",
    "rotors.thrust_cap_to_weight": "no longer an input: the PWM cap is the flight controller's "
    "rotors.pwm_cap_fraction of the maximum thrust; the measured ratio, if any, is a check in "
    "reference.thrust_cap_to_weight",
}
"""Keys an older spec file may still have, with where their numbers went."""


def build_dataclass(cls: type, table: Any, where: str = "", provenance: dict | None = None) -> dict:
    """Check a parsed TOML table against a dataclass schema; return the constructor arguments.

    With ``provenance`` (a dict to fill) every number must be written with its provenance, as
    in a prototype spec; with None numbers are plain (rig scenarios). Raises ``FieldError``.
    """
    return _build(cls, table, where, provenance)


def _build(cls: type, table: Any, where: str, provenance: dict | None) -> dict:
    if not isinstance(table, dict):
        raise FieldError(where, f"must be a table, got {_kind(table)}")
    hints = _hints(cls)
    fields = [f for f in dataclasses.fields(cls) if not f.metadata.get("internal")]
    names = {f.name for f in fields}
    for key in table:
        derived = next((f for f in fields if f.name == key and f.metadata.get("derived")), None)
        if derived is not None:
            raise FieldError(_join(where, key), "derived now, from the cage's own section, material and arc "
                             "(arq_bench/parts/cage.py): set the cage's geometry, its material's youngs_modulus_pa "
                             "and strength_pa, or contact.cage_contact_factor / cage_series_factor / "
                             "cage_strength_factor instead")
        if key not in names:
            if _join(where, key) in MOVED:
                raise FieldError(_join(where, key), MOVED[_join(where, key)])
            raise FieldError(_join(where, key), f"unknown key (expected one of: {', '.join(sorted(names))})")
    out = {}
    for f in fields:
        at = _join(where, f.name)
        if f.metadata.get("derived"):
            continue
        if f.name not in table:
            has_default = f.default is not dataclasses.MISSING or f.default_factory is not dataclasses.MISSING
            if has_default:
                continue
            raise FieldError(at, "missing")
        out[f.name] = _convert(hints[f.name], table[f.name], at, f.metadata, provenance)
    return out


def _convert(tp: Any, raw: Any, where: str, meta: typing.Mapping, provenance: dict | None) -> Any:
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if dataclasses.is_dataclass(tp):
        return tp(**_build(tp, raw, where, provenance))
    if origin is dict:
        if not isinstance(raw, dict):
            raise FieldError(where, f"must be a table, got {_kind(raw)}")
        return types.MappingProxyType(
            {k: _convert(args[1], v, _join(where, k), meta, provenance) for k, v in raw.items()}
        )
    if origin in (typing.Union, types.UnionType):
        inner = [a for a in args if a is not type(None)]
        return _convert(inner[0], raw, where, meta, provenance)
    if origin is typing.Literal:
        if raw not in args:
            raise FieldError(where, f"must be one of {', '.join(map(repr, args))}, got {raw!r}")
        return raw
    if tp is str:
        if not isinstance(raw, str):
            raise FieldError(where, f"must be a string, got {_kind(raw)}")
        return raw
    if tp is bool:
        if not isinstance(raw, bool):
            raise FieldError(where, f"must be true or false, got {_kind(raw)}")
        return raw
    # Numbers carry their provenance (in a prototype spec), and may go beyond their plausible range.
    plausible = True
    if provenance is None:
        value = raw
    else:
        value = _unwrap(raw, where, provenance)
        if provenance[where].beyond_plausible:
            if "plausible" not in meta:
                raise FieldError(_join(where, BEYOND_PLAUSIBLE), "this number has no plausible range to go beyond")
            plausible = False
    if origin is tuple:
        if not isinstance(value, list):
            raise FieldError(where, f"value must be a list of numbers, got {_kind(value)}")
        if "length" in meta and len(value) != meta["length"]:
            raise FieldError(where, f"must have {meta['length']} entries, got {len(value)}")
        out = tuple(_number(args[0], v, f"{where}[{i}]", meta, plausible) for i, v in enumerate(value))
        kind = args[0]
    else:
        out = _number(tp, value, where, meta, plausible)
        kind = tp
    tol = provenance[where].tolerance if provenance is not None else None
    if tol is not None and not tol.default:
        _check_tolerance(tol, out, kind, where, meta, plausible)
    return out


def _check_tolerance(tol: Tolerance, value, kind: type, where: str, meta: typing.Mapping, plausible: bool) -> None:
    """A written tolerance must be drawable: not on a whole number, and every value it reaches
    within the field's bounds (and its plausible range, unless the number is let beyond it)."""
    key = _join(where, TOLERANCE if tol.relative is not None else TOLERANCE_ABS)
    if kind is int:
        raise FieldError(key, "a whole number is never drawn")
    unit = f" {meta['unit']}" if meta.get("unit") else ""
    for v in value if isinstance(value, tuple) else (value,):
        h = tol.half_width(v)
        for end in (v - h, v + h):
            try:
                _number(float, end, key, meta, plausible)
            except FieldError as exc:
                raise FieldError(key, f"{tol.describe(meta.get('unit', ''))} reaches {end:g}{unit}: "
                                 f"{exc.reason.split(' (')[0]}") from None


def _unwrap(raw: Any, where: str, provenance: dict) -> Any:
    if not isinstance(raw, dict):
        raise FieldError(
            where, 'must be written with its provenance: { value = ..., source = "paper|datasheet|'
            'assumed|calibrated|derived", note = "..." }'
        )
    extra = set(raw) - _NUMBER_KEYS
    if extra:
        raise FieldError(_join(where, sorted(extra)[0]), f"unknown key (expected value, source, note, "
                         f"{BEYOND_PLAUSIBLE}, {TOLERANCE}, {TOLERANCE_ABS}, {INPUTS})")
    if "value" not in raw:
        raise FieldError(_join(where, "value"), "missing")
    source = raw.get("source")
    if source is None:
        raise FieldError(_join(where, "source"), "missing (every number needs its provenance)")
    if source not in SOURCES:
        raise FieldError(_join(where, "source"), f"must be one of {', '.join(SOURCES)}, got {source!r}")
    note = raw.get("note", "")
    if not isinstance(note, str):
        raise FieldError(_join(where, "note"), f"must be a string, got {_kind(note)}")
    reason = raw.get(BEYOND_PLAUSIBLE, "")
    if not isinstance(reason, str) or (BEYOND_PLAUSIBLE in raw and not reason.strip()):
        raise FieldError(_join(where, BEYOND_PLAUSIBLE), "must be a string giving the reason")
    provenance[where] = Provenance(source, note, reason.strip(), _tolerance(raw, where), _inputs(raw, where, source))
    return raw["value"]


def _inputs(raw: dict, where: str, source: str) -> tuple[str, ...]:
    """The fields a derived or calibrated number names as computed from (checked against the whole
    spec once it is built: :func:`~arq_bench.spec.fields.check_inputs`)."""
    if INPUTS not in raw:
        return ()
    names = raw[INPUTS]
    at = _join(where, INPUTS)
    if source not in ("derived", "calibrated"):
        raise FieldError(at, f"only a derived or calibrated number is computed from others (this one is {source})")
    if not isinstance(names, list) or not names or not all(isinstance(n, str) and n.strip() for n in names):
        raise FieldError(at, 'must be a list of field names, e.g. ["reference.total_mass_kg", "components.*.mass_kg"]')
    return tuple(n.strip() for n in names)


def _tolerance(raw: dict, where: str) -> Tolerance | None:
    """The tolerance written in a number's table (None if none is)."""
    given = [k for k in (TOLERANCE, TOLERANCE_ABS) if k in raw]
    if not given:
        return None
    if len(given) > 1:
        raise FieldError(_join(where, TOLERANCE_ABS), f"give {TOLERANCE} (relative) or {TOLERANCE_ABS} (in the "
                         "field's unit), not both")
    key = given[0]
    t = raw[key]
    if isinstance(t, bool) or not isinstance(t, (int, float)) or not math.isfinite(t) or t < 0:
        raise FieldError(_join(where, key), f"must be a finite number of at least 0, got {t!r}")
    why = never_drawn(where) or (
        "the onboard software's own setting: it is configured from the nominal spec, as a real robot's"
        if where.split(".", 1)[0] in SOFTWARE_SECTIONS else "")
    if why:
        raise FieldError(_join(where, key), f"this number is never drawn ({why})")
    kept = bool(raw.get(KEPT_DEFAULT))
    if key == TOLERANCE:
        return Tolerance(relative=float(t), default=kept)
    return Tolerance(absolute=float(t), default=kept)


def _number(tp: Any, value: Any, where: str, meta: typing.Mapping, plausible: bool = True) -> float | int:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise FieldError(where, f"must be a number, got {_kind(value)}")
    if tp is int:
        if isinstance(value, float):
            raise FieldError(where, f"must be a whole number, got {value!r}")
    else:
        value = float(value)
        if not math.isfinite(value):
            raise FieldError(where, f"must be finite, got {value!r}")
    unit = f" {meta['unit']}" if meta.get("unit") else ""
    for key, ok, word in (
        ("gt", lambda v, b: v > b, "greater than"),
        ("ge", lambda v, b: v >= b, "at least"),
        ("lt", lambda v, b: v < b, "less than"),
        ("le", lambda v, b: v <= b, "at most"),
    ):
        if key in meta and not ok(value, meta[key]):
            what = "negative" if key in ("gt", "ge") and meta[key] == 0 and value < 0 else "out of range"
            raise FieldError(where, f"{what}: must be {word} {meta[key]}{unit}, got {value}{unit}")
    if plausible and "plausible" in meta:
        low, high = meta["plausible"]
        if not low <= value <= high:
            raise FieldError(
                where, f"implausible for a multirotor of this class: {value:g}{unit} is outside {low:g} to "
                f"{high:g}{unit} ({meta['why']}); if it is meant, give its table "
                f'{BEYOND_PLAUSIBLE} = "<the reason>"')
    return value


def _kind(value: Any) -> str:
    return {dict: "a table", list: "a list", str: "a string", bool: "a boolean"}.get(
        type(value), type(value).__name__
    )
