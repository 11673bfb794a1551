"""``arq-bench design pareto``: a design search that trades limit speed against added mass.

A *candidate* is the prototype's spec with some of its numbers set (as for
:class:`~arq_bench.studies.design.Study`: ``--vary geometry.stroke_m=0.008:0.020``), and now also
an element of a vector (``--vary dimensions.cage_spoke_section_m[0]=0.004:0.012``: the tip spoke's
width) and the cage's material, chosen from a list (``--vary parts.cage.material=nylon,cfrp_fabric,
pa12_sls``: the base spec's own materials with a modulus and a strength, or the rows of
:data:`~arq_bench.parts.materials.CAGE_MATERIALS`, each with its density, modulus, strength and
source). Two objectives: its *limit speed* (maximise; the adaptive envelope of
:class:`~arq_bench.studies.design.Study`'s ``limit-speed``, under ``--uncertain`` with each trial's
robot drawn) and its *added mass* over the baseline, in kg as built (minimise).

The spec's checks are *constraints*, not errors (Optuna's constraints, ``Trial.set_constraint``:
Optuna 5's form of the samplers' ``constraints_func``; a trial is feasible when every value is at
most 0). A refused candidate is a completed trial with its violation stored (and in
``user_attrs["constraints"]``, :data:`CONSTRAINTS`), so the sampler learns where the refusals are
and steers away from them, rather than a pruned, wasted trial:

* ``hall``: the Hall chain's rest reading over the detector's threshold, ``(rest_d_worst -
  threshold) / threshold`` (:mod:`arq_bench.parts.hall`; negative, the margin, when it passes; 1 when
  the chain saturates or no compression within the stroke reads above the threshold). Under
  ``--uncertain`` a robot drawn from the candidate's tolerances whose tared rest reading is over the
  threshold is flown, as built (:mod:`arq_bench.uncertainty`): its false detections are failures of
  the candidate's campaigns, and lower its limit speed;
* ``spec``: 1 when another of the spec's checks refuses it (a part that does not fit, a bound);
* ``rig``: 1 when the rig refuses it (its loops' margins, a drawn robot that does not fit for
  another reason);
* ``mass``: its mass gain over ``--max-mass-gain`` (a share of the baseline's mass; without the
  option, always 0).

A candidate refused by any of them is not flown: its objectives are placeholders (the limit speed
one step below the lowest of ``--speeds``, the added mass as built or 0 when it could not be built)
and it never enters the front (Optuna's ``best_trials`` keeps the feasible ones). The range of a
varied number must itself be buildable: an end the spec refuses for that number's own bounds
(negative, beyond its plausible range, longer than the arm) is refused before anything runs; an end
that only a check across fields refuses (the Hall chain at a longer stroke) is a constraint.

The sampler is Optuna's multi-objective TPE (default: sample-efficient for the few tens of trials a
campaign-measured search affords) or NSGA-II (``sampler="nsga2"``, ``population``), both seeded and
given the constraints. The first trial is the baseline when it lies in the space (else the baseline
is measured beside the study). The study lives in ``optuna.sqlite`` in :attr:`folder` (resumable, as
the single-objective search's). The *front* (``study.best_trials``) is the figure ``front.png``
(limit speed against added mass: the front, the other feasible candidates, the refused ones at the
placeholder speed, the baseline) and ``design.json``'s ``front``. ``write`` saves one point of the
front as a spec (:func:`pick`: ``--pick N``, the front's trial N; else the fastest whose added mass
is within ``--mass-budget``; else the fastest; ties to the lighter), its URDFs built and it and the
baseline measured again on seeds the search never saw.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import hashlib
import json
import os
import re
import sys
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from ..errors import ArqError
from ..files import read_text, write_atomic
from ..parts.materials import cage_material
from ..spec import load_spec
from .design import DesignAxis, Study, _value_of, write_best
from .envelope import Axis

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

OBJECTIVES = (("limit_speed_m_s", "maximize"), ("added_mass_kg", "minimize"))
"""The two objectives, in Optuna's order, and their directions."""
CONSTRAINTS = ("hall", "spec", "rig", "mass")
"""The constraint values of a trial, in the order ``constraints_func`` returns them."""
SAMPLERS = ("tpe", "nsga2")
MATERIAL_FIELD = "parts.cage.material"


@dataclass(frozen=True)
class ChoiceAxis:
    """The cage's material, chosen from a list (``parts.cage.material=nylon,cfrp_fabric``)."""

    field: str
    choices: tuple[str, ...]

    def key(self) -> list:
        return [self.field, list(self.choices)]

    def suggest(self, trial):
        return trial.suggest_categorical(self.field, list(self.choices))


@dataclass(frozen=True)
class ElementAxis:
    """One entry of a vector number (``dimensions.cage_spoke_section_m[0]=0.004:0.012``)."""

    field: str
    """As written, with the index: ``dimensions.cage_spoke_section_m[0]``."""
    low: float
    high: float
    log: bool = False

    @property
    def vector(self) -> str:
        return self.field.split("[", 1)[0]

    @property
    def index(self) -> int:
        return int(self.field.split("[", 1)[1].rstrip("]"))

    def key(self) -> list:
        return [self.field, self.low, self.high, self.log]

    def suggest(self, trial):
        return trial.suggest_float(self.field, self.low, self.high, log=self.log)


def parse_axis(text: str):
    """``FIELD=LO:HI[:log]`` (a number), ``FIELD[i]=LO:HI[:log]`` (a vector's entry) or
    ``parts.cage.material=A,B,...`` (the cage's material, from a list)."""
    key = text.split("=", 1)[0].strip()
    if key == MATERIAL_FIELD:
        names = tuple(n.strip() for n in text.split("=", 1)[1].split(",") if n.strip()) if "=" in text else ()
        if len(names) < 1 or len(set(names)) != len(names):
            raise ArqError(f"--vary {text!r}: expected {MATERIAL_FIELD}=NAME,NAME,... (each once)")
        return ChoiceAxis(MATERIAL_FIELD, names)
    m = re.fullmatch(r"([A-Za-z0-9_.]+)\[(\d+)\]", key)
    axis = DesignAxis.parse(text if m is None else f"{m.group(1)}={text.split('=', 1)[1]}")
    if m is None:
        return axis
    return ElementAxis(f"{m.group(1)}[{m.group(2)}]", axis.low, axis.high, axis.log)


def _own_materials(spec) -> tuple[str, ...]:
    """The spec's own materials a cage can be made of (with a modulus and a strength)."""
    return tuple(n for n, m in spec.materials.items() if m.youngs_modulus_pa is not None and m.strength_pa is not None)


def _replaced(node, path: list[str], value):
    """A frozen spec (or one of its parts) with the number at ``path`` replaced (not validated)."""
    if not path:
        return value
    head, rest = path[0], path[1:]
    if isinstance(node, Mapping):
        return {**node, head: _replaced(node[head], rest, value)}
    return dataclasses.replace(node, **{head: _replaced(getattr(node, head), rest, value)})


def hall_violation(spec) -> float:
    """The Hall chain's constraint value for a spec (module docstring): its worst rest reading over
    the threshold, a share of the threshold (at most 0: it passes); 1 when it saturates or reads no
    compression within the stroke above the threshold."""
    from ..spec.consistency import hall_design_figures

    fig = hall_design_figures(spec)
    if fig.saturation or fig.threshold_compression_m is None:
        return 1.0
    return (fig.rest_d_worst - fig.threshold) / fig.threshold


class TradeStudy(Study):
    """A multi-objective design search over a scenario (see the module docstring).

    ``TradeStudy(...).run(budget, write=..., pick=..., mass_budget_kg=...)`` is the whole procedure
    (what ``arq-bench design pareto`` does). Its arguments are those of
    :class:`~arq_bench.studies.design.Study` without ``objective`` (the limit speed and the added
    mass), with ``sampler`` (``tpe`` or ``nsga2``) and ``population`` (NSGA-II's generation).
    """

    def __init__(self, scenario_ref: str, axes: list, workspace, store, base_spec=None, base_overrides=None,
                 trials: int = 10, speeds: Axis | None = None, target: float = 0.95,
                 max_mass_gain: float | None = None, seed: int = 0, engine=None, uncertain: bool = False,
                 sampler: str = "tpe", population: int = 8):
        if sampler not in SAMPLERS:
            raise ArqError(f"--sampler {sampler!r}: one of {', '.join(SAMPLERS)}")
        if population < 2:
            raise ArqError(f"--population {population}: NSGA-II needs at least 2 (two parents a child)")
        self.sampler_name, self.population = sampler, population
        super().__init__(scenario_ref, axes, "limit-speed", workspace, store, base_spec=base_spec,
                         base_overrides=base_overrides, trials=trials, speeds=speeds, target=target,
                         max_mass_gain=max_mass_gain, seed=seed, engine=engine, uncertain=uncertain)
        key = json.dumps({"study": self.name, "sampler": sampler,
                          **({"population": population} if sampler == "nsga2" else {})}, sort_keys=True)
        digest = hashlib.sha256(key.encode()).hexdigest()[:8]
        self.name = f"design/{self.scenario.name}/{self.base_path.stem}/pareto-{digest}"
        self.folder = self.ws.results_dir / (f"design-{self.scenario.name}-{self.base_path.stem}-pareto"
                                             + ("-uncertain" if uncertain else ""))

    # -- candidates -------------------------------------------------------------------------
    def _check_axes(self) -> None:
        """Each axis names a spec number (a vector's entry, the cage's material) and each end of a
        range is within that number's own bounds; a check across fields refusing an end is left to
        the search (a constraint)."""
        own = _own_materials(self.base)
        for a in self.axes:
            if isinstance(a, ChoiceAxis):
                for name in a.choices:
                    cage_material(name, own)
                continue
            if isinstance(a, ElementAxis):
                try:
                    vec = self._vector(a.vector)
                except (AttributeError, KeyError, TypeError):
                    vec = None
                if vec is None or a.index >= len(vec):
                    raise ArqError(f"--vary {a.field}: {a.vector} is not a vector with an entry {a.index}")
            for end in (a.low, a.high):
                try:
                    self._spec_of({a.field: end})
                except ArqError as exc:
                    own_field = a.vector if isinstance(a, ElementAxis) else a.field
                    if re.search(rf": {re.escape(own_field)}(\.\w+|\[\d+\])?: ", str(exc)) or \
                            "no such field" in str(exc):
                        raise ArqError(f"--vary {a.field}={a.low:g}:{a.high:g}: {end:g} is not buildable: "
                                       f"{exc}") from None

    def overrides_of(self, values: dict) -> dict:
        """The spec overrides of a candidate: its numbers; a vector's entries as the whole vector;
        a cage material from the table as ``parts.cage.material`` and the ``[materials]`` table
        with its row added."""
        out: dict = {}
        for key, v in values.items():
            m = re.fullmatch(r"([A-Za-z0-9_.]+)\[(\d+)\]", key)
            if m is None:
                out[key] = v
                continue
            vec = list(out.get(m.group(1)) or self._vector(m.group(1)))
            vec[int(m.group(2))] = float(v)
            out[m.group(1)] = vec
        name = out.get(MATERIAL_FIELD)
        if name is not None:
            row = cage_material(name, _own_materials(self.base))
            if row is not None:
                out["materials"] = {**self._raw_materials(), row.name: row.spec_row()}
        return out

    def _vector(self, dotted: str) -> list | None:
        """The base spec's vector by its dotted name (None if it is not a vector)."""
        node = self.base
        for part in dotted.split("."):
            node = node[part] if isinstance(node, Mapping) else getattr(node, part)
        return list(node) if isinstance(node, tuple) else None

    def _raw_materials(self) -> dict:
        return copy.deepcopy(tomllib.loads(read_text(self.base_path)).get("materials", {}))

    def numbers_of(self, values: dict) -> dict:
        """A candidate's spec numbers (its overrides without the material and the table)."""
        return {k: v for k, v in self.overrides_of(values).items() if k not in (MATERIAL_FIELD, "materials")}

    def _unchecked_spec(self, values: dict):
        """The base spec with the candidate's numbers put in, unchecked (for the Hall chain's
        constraint value of a candidate the loader refuses)."""
        spec = self.base
        for key, v in self.numbers_of(values).items():
            spec = _replaced(spec, key.split("."), tuple(v) if isinstance(v, list) else v)
        return spec

    # -- one candidate ---------------------------------------------------------------------------
    def measure(self, values: dict) -> dict:
        """A candidate's objectives and constraints: ``{"limit_speed_m_s", "added_mass_kg",
        "mass_gain", "constraints", "refused", "measured", "details"}``."""
        lowest = self.speeds.values[0]
        floor = lowest - (self.speeds.values[1] - lowest) if len(self.speeds.values) > 1 else lowest - 1.0
        c = dict.fromkeys(CONSTRAINTS, 0.0)
        out = {"limit_speed_m_s": floor, "added_mass_kg": 0.0, "mass_gain": None, "constraints": c,
               "refused": "", "measured": False, "details": {}}
        try:
            spec = self._spec_of(values)
        except ArqError as exc:
            out["refused"] = str(exc)
            hall = hall_violation(self._unchecked_spec(values))
            if re.search(r": hall: ", str(exc)):
                c["hall"] = max(hall, 1e-6)
            else:
                c["hall"], c["spec"] = hall, 1.0
            return out
        c["hall"] = hall_violation(spec)
        def refused_by_the_rig(exc: ArqError) -> dict:
            out["refused"] = str(exc)
            c["rig"] = 1.0
            return out

        try:
            proto = self.prototype(values)
            proto.check_built(self.scenario.vehicle.variant, self.scenario)
        except ArqError as exc:
            return refused_by_the_rig(exc)
        base_kg = self.base_mass_kg()
        out["added_mass_kg"] = self.total_mass_kg(proto) - base_kg
        gain = out["added_mass_kg"] / base_kg if base_kg else 0.0
        out["mass_gain"] = gain
        if self.max_mass_gain is not None:
            c["mass"] = gain - self.max_mass_gain
            if c["mass"] > 0:
                out["refused"] = f"mass +{gain * 100:.1f} % over the +{self.max_mass_gain * 100:g} % allowed"
                return out
        try:
            with self._engine_open() as engine:
                ev = self._measure(proto, dict(self.base_overrides), {"values": values}, engine)
        except ArqError as exc:  # (a campaign refusing a drawn robot that does not fit together)
            return refused_by_the_rig(exc)
        out.update(limit_speed_m_s=ev.value, measured=True, details=json.loads(json.dumps(ev.details, default=str)))
        return out

    # -- the search ---------------------------------------------------------------------------
    def baseline_values(self) -> dict | None:
        """The baseline as a point of the search space (None when it lies outside)."""
        base = {}
        for a in self.axes:
            if isinstance(a, ChoiceAxis):
                now = self.base.parts.cage.material
                if now not in a.choices:
                    return None
            else:
                now = self._vector(a.vector)[a.index] if isinstance(a, ElementAxis) else _value_of(self.base, a.field)
                if not a.low <= now <= a.high:
                    return None
            base[a.field] = now
        return base

    def _sampler(self):
        """The seeded sampler. Both read each trial's constraint values (``Trial.set_constraint``,
        what Optuna 5 has in place of the samplers' ``constraints_func``, deprecated in 5.0)."""
        import optuna

        if self.sampler_name == "nsga2":
            return optuna.samplers.NSGAIISampler(population_size=self.population, seed=self.seed)
        return optuna.samplers.TPESampler(seed=self.seed)

    def search(self, budget: int):
        """Run (or resume) the search to ``budget`` finished trials; returns the Optuna study."""
        import warnings

        import optuna

        optuna.logging.set_verbosity(optuna.logging.WARNING)
        warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
        study = optuna.create_study(study_name=self.name, storage=self.storage(), load_if_exists=True,
                                    directions=[d for _, d in OBJECTIVES], sampler=self._sampler())
        if not study.trials:
            base = self.baseline_values()
            if base is not None:
                study.enqueue_trial(base, user_attrs={"baseline": True})

        def objective(trial):
            values = {a.field: a.suggest(trial) for a in self.axes}
            point = self.measure(values)
            for key in ("constraints", "refused", "measured", "mass_gain", "details"):
                trial.set_user_attr(key, point[key])
            for key in CONSTRAINTS:  # (what the sampler steers by, and best_trials keeps the feasible by)
                trial.set_constraint(key, point["constraints"][key])
            return point["limit_speed_m_s"], point["added_mass_kg"]

        done = sum(1 for t in study.trials if t.state.is_finished())
        if done < budget:
            with self._engine_open() as engine:
                engine.start()  # (before Optuna's heartbeat thread: the workers forked from one thread)
                study.optimize(objective, n_trials=budget - done, catch=())
        return study

    def run(self, budget: int, write: str | Path | None = None, command: str | None = None, pick: int | None = None,
            mass_budget_kg: float | None = None) -> dict:
        """The whole search: run (or resume) it to ``budget`` finished trials; with ``write``, the
        point :func:`pick` chooses written as that spec, built, and it and the baseline measured on
        held-out seeds; ``design.json`` and ``front.png`` in :attr:`folder`. Returns what
        ``design.json`` holds."""
        with self._engine_open():
            opt = self.search(budget)
            result = trade_summary(self, opt)
            if result["baseline"] is None:  # (outside the space: measured beside the study)
                point = self.measure({})
                result["baseline"] = {"number": None, **_point_row(point, {})}
            chosen = pick_point(result["front"], pick, mass_budget_kg) if (write is not None or pick is not None
                                                                             or mass_budget_kg is not None) else None
            result["picked"] = chosen
            if write is not None and chosen is not None:
                result["best"] = chosen
                result["written"] = self.write_and_check(result, Path(write), command or f"design pareto {self.name}")
                result["written"]["rule"] = pick_rule(pick, mass_budget_kg)
        result["figures"] = [str(front_figure(result, self.folder / "front.png"))]
        write_atomic(self.folder / "design.json", json.dumps(result, indent=2, default=str).encode())
        return result

    def write_spec(self, values: dict, path: Path, command: str) -> Path:
        """Write a candidate as the new spec ``path``: its numbers as :func:`write_best` writes
        them, and a cage material from the table as ``parts.cage.material`` with its row added to
        ``[materials]`` (its source: the row's)."""
        name = values.get(MATERIAL_FIELD)
        numbers = self.numbers_of(values)
        what = "a point of the Pareto front"
        if name is None or name == self.base.parts.cage.material:
            return write_best(self, numbers, path, command, what=what)
        text = set_cage_material(read_text(self.base_path), name, cage_material(name, _own_materials(self.base)))
        fd, tmp = tempfile.mkstemp(dir=self.base_path.parent, prefix=f".{Path(path).name}.", suffix=".toml")
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as f:
                f.write(text)
            if numbers:
                return write_best(self, numbers, path, command, base=Path(tmp), what=what)
            load_spec(tmp)  # (validated before it is written)
            if Path(path).exists():
                raise ArqError(f"{path}: already exists; give a new name")
            write_atomic(Path(path), text.encode())
            return Path(path)
        finally:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)


def set_cage_material(text: str, name: str, row) -> str:
    """A spec's text with its cage made of ``name`` (its ``cage = { material = ... }`` line in
    ``[parts]``) and, for a row of the table (``row``), that row added to ``[materials]``."""
    lines = text.splitlines(keepends=True)
    section, done, materials_end = None, False, None
    for i, line in enumerate(lines):
        m = re.match(r"\s*\[([^\]]+)\]\s*(#.*)?$", line)
        if m:
            section = m.group(1).strip()
            continue
        if section == "materials" and line.strip() and not line.lstrip().startswith("#"):
            materials_end = i
            if row is not None and re.match(rf"\s*{re.escape(name)}\s*=", line):
                raise ArqError(f"materials.{name}: the spec has a material of that name already")
        if section == "parts" and re.match(r"\s*cage\s*=", line):
            new, n = re.subn(r'material\s*=\s*"[^"]*"', f'material = "{name}"', line, count=1)
            if n != 1:
                raise ArqError("parts.cage: no material = \"...\" on its line to set")
            lines[i], done = new, True
    if not done:
        raise ArqError("parts.cage: no line of its own (cage = { material = ... }) in [parts] to set")
    if row is not None:
        if materials_end is None:
            raise ArqError("materials: the spec has no [materials] table to add the cage's material to")
        eol = "\n"
        lines.insert(materials_end + 1, row.toml() + eol)
    return "".join(lines)


def _dominates(a: dict, b: dict) -> bool:
    """Whether point ``a`` dominates ``b`` (as fast and as light, and better in one)."""
    return (a["limit_speed_m_s"] >= b["limit_speed_m_s"] and a["added_mass_kg"] <= b["added_mass_kg"]
            and (a["limit_speed_m_s"] > b["limit_speed_m_s"] or a["added_mass_kg"] < b["added_mass_kg"]))


def _point_row(point: dict, values: dict) -> dict:
    return {"limit_speed_m_s": point["limit_speed_m_s"], "added_mass_kg": point["added_mass_kg"],
            "mass_gain": point.get("mass_gain"), "values": dict(values),
            "feasible": all(v <= 0 for v in point["constraints"].values()), "constraints": point["constraints"],
            "refused": point.get("refused", ""), "measured": point.get("measured", False),
            "details": point.get("details")}


def trade_summary(study: TradeStudy, opt) -> dict:
    """The search as ``design.json`` holds it: every trial (its objectives, constraint values and
    why it was refused), the front (Optuna's ``best_trials``: feasible and non-dominated, lightest
    first) and the baseline."""
    import optuna

    rows = []
    for t in opt.trials:
        if t.state != optuna.trial.TrialState.COMPLETE:
            continue
        a = t.user_attrs
        rows.append({"number": t.number, **_point_row(
            {"limit_speed_m_s": t.values[0], "added_mass_kg": t.values[1], "mass_gain": a.get("mass_gain"),
             "constraints": a.get("constraints") or {}, "refused": a.get("refused", ""),
             "measured": a.get("measured", False), "details": a.get("details")}, t.params),
            "baseline": bool(a.get("baseline"))})
    by_number = {r["number"]: r for r in rows}
    front = sorted((by_number[t.number] for t in opt.best_trials), key=lambda r: (r["added_mass_kg"],
                                                                                  -r["limit_speed_m_s"]))
    base = next((r for r in rows if r["baseline"]), None)
    return {"study": study.name, "objectives": dict(OBJECTIVES), "constraints": list(CONSTRAINTS),
            "sampler": study.sampler_name, "finished": len(rows), "refused": sum(not r["feasible"] for r in rows),
            "speeds": list(study.speeds.values), "target": study.target, "uncertain": study.uncertain,
            "front": front, "baseline": base, "trials": rows}


def pick_rule(pick: int | None, mass_budget_kg: float | None) -> str:
    """The rule :func:`pick_point` applies, in words."""
    if pick is not None:
        return "picked from the front (--pick)"
    if mass_budget_kg is not None:
        return f"the fastest on the front within {mass_budget_kg * 1e3:g} g added (--mass-budget), ties to the lighter"
    return "the fastest on the front, ties to the lighter"


def pick_point(front: list[dict], pick: int | None = None, mass_budget_kg: float | None = None) -> dict:
    """The point of the front to write: trial ``pick`` (refused, one line, when it is not on the
    front); else the fastest whose added mass is at most ``mass_budget_kg``; else the fastest; a
    tie to the lighter."""
    if not front:
        raise ArqError("design pareto: no feasible candidate, so no front to pick from (every candidate refused: "
                       "see design.json's trials for why)")
    if pick is not None:
        hit = next((r for r in front if r["number"] == pick), None)
        if hit is None:
            on = ", ".join(str(r["number"]) for r in front)
            raise ArqError(f"--pick {pick}: not on the front (its trials: {on})")
        return hit
    within = [r for r in front if mass_budget_kg is None or r["added_mass_kg"] <= mass_budget_kg]
    if not within:
        lightest = min(r["added_mass_kg"] for r in front)
        raise ArqError(f"--mass-budget {mass_budget_kg:g}: no point of the front within it (the lightest adds "
                       f"{lightest:.4g} kg)")
    return max(within, key=lambda r: (r["limit_speed_m_s"], -r["added_mass_kg"]))


def front_figure(result: dict, path: Path) -> Path:
    """The front as a PNG: limit speed against added mass (g), the front joined and numbered by
    trial, the other feasible candidates, the refused ones (at the placeholder speed; those the
    spec refused, never built, at 0 g), the baseline and the picked point."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    rows = result["trials"]
    front = result["front"]
    on_front = {r["number"] for r in front}
    other = [r for r in rows if r["feasible"] and r["number"] not in on_front]
    refused = [r for r in rows if not r["feasible"]]
    if other:
        ax.scatter([r["added_mass_kg"] * 1e3 for r in other], [r["limit_speed_m_s"] for r in other], c="0.6",
                   s=22, label="feasible, dominated")
    if refused:
        ax.scatter([r["added_mass_kg"] * 1e3 for r in refused], [r["limit_speed_m_s"] for r in refused], c="tab:red",
                   marker="x", s=30, label=f"refused ({len(refused)}): not flown; floor speed, 0 g if not built")
    if front:
        xs, ys = [r["added_mass_kg"] * 1e3 for r in front], [r["limit_speed_m_s"] for r in front]
        ax.step(xs, ys, where="post", c="tab:blue", lw=1)
        ax.scatter(xs, ys, c="tab:blue", s=36, zorder=3, label="Pareto front")
        for r, x, y in zip(front, xs, ys):
            ax.annotate(f"#{r['number']}", (x, y), textcoords="offset points", xytext=(4, 4), fontsize=8)
    base = result.get("baseline")
    if base is not None:
        ax.scatter([base["added_mass_kg"] * 1e3], [base["limit_speed_m_s"]], marker="*", s=160, c="tab:orange",
                   edgecolors="k", zorder=4, label="baseline")
    chosen = result.get("picked")
    if chosen is not None:
        ax.scatter([chosen["added_mass_kg"] * 1e3], [chosen["limit_speed_m_s"]], marker="o", s=140,
                   facecolors="none", edgecolors="k", zorder=5, label=f"picked (#{chosen['number']})")
    ax.set_xlabel("added mass over the baseline (g)")
    ax.set_ylabel("limit speed (m/s)" + (" under uncertainty" if result.get("uncertain") else ""))
    ax.set_title(f"{result['study']}: {result['finished']} candidates, target {result['target']:g}", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


