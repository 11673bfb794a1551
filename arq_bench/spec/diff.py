"""``arq-bench spec diff NEW --against OLD``: what changed between two prototype specs, and what a
changed spec still claims that is no longer true.

Every field of the two loaded specs is compared by value (vectors whole; materials, parts and
components by name, so one present in only one spec is added or removed). Each changed number is
listed with its old and new value, its source and its tolerance (the default of its source when
none is written, :mod:`arq_bench.spec.tolerance`). A number is *flagged* when it carries over a
provenance that is no longer true, that is when NEW has the same source and note as OLD and

* its value changed and its source is ``paper``, ``datasheet``, ``derived`` or ``calibrated``:
  the paper, the datasheet, the note's arithmetic or the calibration gave the old value, not
  this one (an ``assumed`` number claims nothing, and a number whose source or note was written
  anew is the writer's word);
* its value did not change, it is ``derived`` or ``calibrated``, and one of the fields it names
  as its ``inputs`` changed (the balance mass after the battery, the cage's contact stiffness
  after the cage).

Whether a note's words ("5-inch", "3S") still hold cannot be told in general and is not guessed
from the text: only the rules above flag. A changed ``assumed`` number that kept its note is
shown with it, unflagged, for the reader to judge. :func:`fix` rewrites the flagged numbers of NEW as
``assumed``, with a note saying what they were and why they are no longer that
(:func:`~arq_bench.spec.writer.rewrite_provenance`: the values stay exactly as they were).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .fields import matching, spec_fields
from .schema import PrototypeSpec
from .tolerance import default_tolerance

CLAIMING = ("paper", "datasheet", "derived", "calibrated")
"""The sources that claim a value came from somewhere: a changed value cannot keep them as they were."""
COMPUTED = ("derived", "calibrated")
"""The sources of a number computed from others (its ``inputs``)."""


@dataclass(frozen=True)
class Change:
    """One field that differs between the specs, or a number flagged for its inputs.

    ``kind``: ``changed``, ``added`` (only in NEW), ``removed`` (only in OLD) or ``inputs`` (the
    same value, computed from fields that changed). ``source``/``tolerance``: NEW's (OLD's for a
    removed one; "" for a field that is not a number). ``flag``: why the number's provenance is
    no longer true ("" if it is not flagged)."""

    field: str
    kind: str
    old: Any = None
    new: Any = None
    source: str = ""
    tolerance: str = ""
    note: str = ""
    flag: str = ""
    inputs_changed: tuple[str, ...] = ()
    inputs_text: str = ""
    """The changed inputs with their old and new values (for ``kind == "inputs"``)."""
    note_kept: bool = False
    """A changed value that kept OLD's note (shown, not flagged: what a note says is not judged)."""

    def as_dict(self) -> dict:
        return {"field": self.field, "kind": self.kind, "old": _plain(self.old), "new": _plain(self.new),
                "source": self.source, "tolerance": self.tolerance, "note": self.note, "flagged": bool(self.flag),
                "flag": self.flag, "inputs_changed": list(self.inputs_changed), "note_kept": self.note_kept}


@dataclass
class SpecDiff:
    """The changes from ``old`` to ``new`` (the loaded specs), in NEW's field order."""

    new: PrototypeSpec
    old: PrototypeSpec
    changes: list[Change] = field(default_factory=list)

    @property
    def flagged(self) -> list[Change]:
        return [c for c in self.changes if c.flag]

    def as_dict(self) -> dict:
        return {"new": self.new.source_path, "against": self.old.source_path,
                "changed": sum(c.kind != "inputs" for c in self.changes), "flagged": len(self.flagged),
                "changes": [c.as_dict() for c in self.changes]}


def _plain(v: Any) -> Any:
    return list(v) if isinstance(v, tuple) else v


def _same(a: Any, b: Any) -> bool:
    """Equal values (a field keeps its type: the loader makes every float field a float)."""
    return a == b


def _tolerance_text(spec: PrototypeSpec, where: str) -> str:
    p = spec.provenance.get(where)
    if p is None:
        return ""
    unit = _unit(where)
    if p.tolerance is not None:
        return p.tolerance.describe(unit) + (" (kept from the file)" if p.tolerance.default else "")
    t = default_tolerance(where, p.source)
    return "exact (never drawn)" if t is None else f"{t.describe(unit)} (default for {p.source})"


def _unit(where: str) -> str:
    for suffix, unit in (("_m", "m"), ("_kg", "kg"), ("_n", "N"), ("_v", "V"), ("_s", "s")):
        if where.endswith(suffix):
            return unit
    return ""


def fmt(v: Any) -> str:
    """A value as the diff prints it."""
    if v is None:
        return "(none)"
    if isinstance(v, tuple):
        return "[" + ", ".join(fmt(x) for x in v) + "]"
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def diff_specs(new: PrototypeSpec, old: PrototypeSpec) -> SpecDiff:
    """Compare two loaded specs field by field and flag what NEW inherits that is no longer true."""
    nf, of = spec_fields(new), spec_fields(old)
    names = list(nf) + [n for n in of if n not in nf]
    changed = {n for n in names if n not in nf or n not in of or not _same(nf[n], of[n])}
    out = SpecDiff(new, old)
    for n in names:
        if n == "name":
            continue
        spec = new if n in nf else old
        p = spec.provenance.get(n)
        po = old.provenance.get(n)
        inherited = p is not None and po is not None and (p.source, p.note) == (po.source, po.note)
        source, tol, note = (p.source, _tolerance_text(spec, n), p.note) if p is not None else ("", "", "")
        if n in changed:
            kind = "added" if n not in of else "removed" if n not in nf else "changed"
            flag = ""
            if kind == "changed" and inherited and p.source in CLAIMING:
                flag = (f"still {p.source}" + (f" ({p.note!r})" if p.note else "") +
                        f", which gave {fmt(of[n])}, not {fmt(nf[n])}")
            kept = kind == "changed" and inherited and bool(p.note) and not flag
            out.changes.append(Change(n, kind, of.get(n), nf.get(n), source, tol, note, flag, note_kept=kept))
            continue
        if not inherited or p.source not in COMPUTED:
            continue
        inputs = tuple(dict.fromkeys(p.inputs + po.inputs))
        moved = tuple(dict.fromkeys(m for pat in inputs for m in matching(pat, names, n) if m in changed))
        if moved:
            what = ", ".join(f"{m} {fmt(of.get(m))} -> {fmt(nf.get(m))}" for m in moved)
            out.changes.append(Change(n, "inputs", of[n], nf[n], source, tol, note,
                                      f"{p.source} from inputs that changed: {what}", moved, what))
    return out


def fix_note(change: Change, old_label: str) -> str:
    """The note a flagged number gets when it is rewritten as ``assumed``: what it was, and why it
    is no longer that."""
    was = f"was {change.source}" + (f": {change.note}" if change.note else "")
    if change.kind == "inputs":
        why = f"inputs changed from {old_label}: {change.inputs_text}; the value is kept, not recomputed"
    else:
        why = f"changed from {fmt(change.old)} in {old_label}"
    return f"{was}; {why}"


def fix(path: str | Path, result: SpecDiff, old_label: str, out: str | Path | None = None) -> list[tuple[str, str]]:
    """Rewrite NEW's flagged numbers (the spec at ``path``, or a new file ``out`` made from it) as
    ``assumed`` with :func:`fix_note`'s note; their values stay exactly as they were. Returns the
    fields rewritten with their new notes (nothing is written when nothing is flagged)."""
    from .writer import rewrite_provenance

    entries = {c.field: ("assumed", fix_note(c, old_label)) for c in result.flagged}
    if entries or out is not None:
        rewrite_provenance(path, entries, out)
    return [(f, note) for f, (_, note) in entries.items()]


def report_lines(result: SpecDiff, new_label: str, old_label: str) -> list[str]:
    """The diff as text: one line per change, the flagged ones with the reason."""
    n_changed = sum(c.kind != "inputs" for c in result.changes)
    lines = [f"{new_label} against {old_label}: {n_changed} changed, {len(result.flagged)} flagged"]
    width = max((len(c.field) for c in result.changes), default=0)
    for c in result.changes:
        if c.kind == "added":
            what = f"added {fmt(c.new)}"
        elif c.kind == "removed":
            what = f"removed (was {fmt(c.old)})"
        elif c.kind == "inputs":
            what = f"{fmt(c.new)} (unchanged)"
        else:
            what = f"{fmt(c.old)} -> {fmt(c.new)}"
        prov = f"  [{c.source}, {c.tolerance}]" if c.source else ""
        lines.append(f"  {c.field:{width}s}  {what}{prov}")
        if c.flag:
            lines.append(f"  {'':{width}s}  FLAGGED: {c.flag}")
        elif c.note_kept:
            lines.append(f"  {'':{width}s}  note kept from the old value: {c.note!r}")
    return lines


__all__ = ["Change", "SpecDiff", "diff_specs", "fix", "fix_note", "report_lines"]
