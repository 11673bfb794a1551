"""``arq-bench envelope``: success over a grid of scenario fields, and the highest speed that meets a target.

Each *cell* of the grid (one value per varied field: speed x approach angle x contact, pole
diameter, yaw, ...) is a seeded campaign of the scenario with those fields overridden, stored
in the results database like any other (named by the scenario, the cell and a hash of its
configuration), so an envelope resumes where it stopped and shares the cells it has in common
with an earlier one. Every cell uses the same seeds (trial i of every cell is drawn from the
scenario's seed), so neighbouring cells differ by their conditions only.

Per cell: the success rate with its 95 % Wilson interval, the outcomes, and the *limiting
quantity* of its failures (:func:`limiting_quantity`: hard-stop load, cage load, tilt, floor,
stuck, undetected). A cell *meets* the target only when its interval's lower bound is at least
the target, *misses* it when its upper bound is below, and is *undecided* when the interval
straddles it, with the trials it would need (:func:`trials_needed`: at its observed rate, the
fewest trials whose interval would lie wholly on one side; none can make it meet if the rate is
not above the target). So a few trials decide nothing near a high target: 3/3 is 0.44-1.00, and
meeting 0.95 takes at least 73 trials, all successes (:func:`min_trials_to_meet`).

Along the speed axis, per combination of the other axes, the *limit speed* is the highest grid
speed below the first cell that does not meet ``target`` (every slower one meets it: how fast
the prototype can collide and still fly on), from decided cells only: when that first cell is a
miss, the limit is exact on the grid, with what limits it (the miss's limiting quantity); when it
is undecided the limit is "at least" the speed below it.

``adaptive``: the same limit from fewer trials. A cell's verdict is that of its full N trials,
known as soon as the trials still to run cannot change it (curtailed sampling: the successes so
far already reach the fewest of N that meet, or cannot reach the most of N that miss, or neither
whatever the rest do; :func:`_decide`), so trials are run in small batches until then. Along the
speed axis the first cell that does not meet is found by bisection over the grid (this assumes
success falls with speed, which the grid mode does not: it looks at every speed).
"""

from __future__ import annotations

import itertools
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

from ..campaign import Engine, opened
from ..errors import ArqError
from ..report.replay import replay_pick, replays_of
from ..rigs.outcome import Outcome, succeeded
from ..rigs.run import Prototype, ScenarioCampaign, StoredTrial
from ..rigs.scenario import Scenario, load_scenario
from ..stats import Z95, wilson_bounds, wilson_interval
from ..workspace import Workspace

SPEED_FIELDS = ("conditions.speed_m_s", "conditions.hitter_speed_m_s")
"""The fields that are a rig's collision speed (the adaptive search runs along one of them)."""
DEFAULT_POINTS = 5
"""Values of a ``FIELD=LO:HI`` axis given without a step."""
BATCH = 2
"""Trials added at a time to an undecided cell in the adaptive search (one per core here: a
failing cell is often decided by its first failure)."""


@dataclass(frozen=True)
class Axis:
    """One varied scenario field and its values."""

    field: str
    values: tuple

    @property
    def name(self) -> str:
        return self.field.rsplit(".", 1)[-1]

    @classmethod
    def parse(cls, text: str) -> Axis:
        """``FIELD=LO:HI[:STEP]`` (numbers; without STEP, :data:`DEFAULT_POINTS` values) or
        ``FIELD=A,B,C`` (a list, numbers or words)."""
        if "=" not in text:
            raise ArqError(f"--vary {text!r}: expected FIELD=LO:HI[:STEP] or FIELD=A,B,...")
        key, spec = (part.strip() for part in text.split("=", 1))
        if "." not in key:
            raise ArqError(f"--vary {text!r}: the field is section.name, e.g. conditions.speed_m_s")
        if ":" in spec:
            parts = spec.split(":")
            try:
                nums = [float(p) for p in parts]
            except ValueError:
                raise ArqError(f"--vary {text!r}: LO:HI[:STEP] must be numbers") from None
            if len(nums) not in (2, 3) or not all(math.isfinite(x) for x in nums):
                raise ArqError(f"--vary {text!r}: expected LO:HI or LO:HI:STEP, finite numbers")
            lo, hi = nums[0], nums[1]
            if hi < lo:
                raise ArqError(f"--vary {text!r}: HI is below LO")
            if len(nums) == 3:
                step = nums[2]
                if not step > 0:
                    raise ArqError(f"--vary {text!r}: STEP must be positive")
                count = int(math.floor((hi - lo) / step + 1e-9)) + 1
                if count > 1000:
                    raise ArqError(f"--vary {text!r}: {count} values; at most 1000")
                values = tuple(round(lo + i * step, 12) for i in range(count))
            else:
                values = tuple(round(lo + (hi - lo) * i / (DEFAULT_POINTS - 1), 12) for i in range(DEFAULT_POINTS))
                values = tuple(dict.fromkeys(values))  # (LO = HI: one value)
        else:
            from ..rigs.scenario import override_value

            # Each value read against the field's type, as --set reads it (a word field keeps ``nan``).
            values = tuple(override_value(key, v.strip(), "--vary") for v in spec.split(",") if v.strip())
            if not values:
                raise ArqError(f"--vary {text!r}: no values")
            return cls(key, values)
        from ..rigs.scenario import override_value

        if _whole_field(key, spec) and all(float(v).is_integer() for v in values):
            values = tuple(int(v) for v in values)  # (a whole-number field: 1:3 is 1, 2, 3)
        for v in (values[0], values[-1]):  # the field must exist and take these numbers
            override_value(key, repr(v), "--vary")
        return cls(key, values)


def _whole_field(key: str, text: str) -> bool:
    from ..rigs.scenario import _schema_field

    tp, _ = _schema_field(key, "--vary", text)
    return tp is int or tp == "int"


def limiting_quantity(outcome: str, summary: dict, criterion: dict) -> str | None:
    """What stopped a failed trial, in words a designer acts on (None for a success)."""
    if succeeded(outcome):
        return None
    if outcome == Outcome.OVERLOAD:
        over = summary.get("overload", "")
        return "hard-stop load" if over.startswith("hard stop") else "cage load"
    if outcome == Outcome.FELL:
        if summary.get("max_tilt_deg", 0.0) > criterion["max_tilt_deg"]:
            return "tilt"
        return "floor"
    if outcome == Outcome.FALSE_DETECTION:
        return "false detection"
    if outcome == Outcome.ERROR:
        return Outcome.ERROR
    return outcome  # undetected, stuck, no_contact


@dataclass
class Cell:
    """One cell of the envelope: its field values and what its campaign found."""

    values: dict
    campaign: str = ""
    trials: int = 0
    successes: int = 0
    outcomes: dict = field(default_factory=dict)
    causes: dict = field(default_factory=dict)
    ci95: tuple = (0.0, 1.0)
    meets: bool | None = None  # True: meets the target, False: misses it, None: undecided (or not run)
    planned: int = 0  # the cell's full size
    needed: dict | None = None  # an undecided cell: trials_needed()
    replay_of: StoredTrial | None = field(default=None, repr=False, compare=False)  # report.replay.replay_pick
    replay: dict | None = None  # its replay page (write_envelope)

    @property
    def rate(self) -> float | None:
        return self.successes / self.trials if self.trials else None

    @property
    def limiting(self) -> str | None:
        return max(self.causes, key=lambda c: (self.causes[c], c)) if self.causes else None

    @property
    def verdict(self) -> str:
        return "meets" if self.meets else "misses" if self.meets is False else "undecided"

    def decide(self, target: float) -> None:
        """Set the verdict from the trials run (module docstring)."""
        self.meets = verdict(self.successes, self.trials, target)
        self.needed = None if self.meets is not None else trials_needed(self.successes, self.trials, target)

    def as_dict(self) -> dict:
        return {"values": self.values, "campaign": self.campaign, "trials": self.trials, "planned": self.planned,
                "successes": self.successes, "success_rate": self.rate, "ci95": list(self.ci95),
                "meets_target": self.meets, "verdict": self.verdict, "trials_needed": self.needed,
                "outcomes": self.outcomes, "failure_causes": self.causes, "limiting_quantity": self.limiting,
                "replay": self.replay}


def verdict(successes: int, trials: int, target: float) -> bool | None:
    """True when the 95 % Wilson interval of successes/trials lies at or above ``target`` (its
    lower bound at least the target), False when wholly below it, None (undecided) when it
    straddles it, or without trials."""
    if not trials:
        return None
    lo, hi = wilson_interval(successes, trials)
    return True if lo >= target else False if hi < target else None


MAX_TRIALS_NEEDED = 10 ** 9
"""Beyond this many trials :func:`trials_needed` says "more than" (a rate a hair from the target)."""


def trials_needed(successes: int, trials: int, target: float) -> dict | None:
    """What an undecided cell would need: at its observed rate, the fewest trials whose 95 %
    Wilson interval lies wholly above the target (``"to": "meet"``, a rate above the target) or
    wholly below it (``"to": "miss"``, a rate below); None for a rate exactly at the target
    (no number of trials decides it) or no trials. ``"trials"`` is None when more than
    :data:`MAX_TRIALS_NEEDED` would be needed."""
    if not trials:
        return None
    rate = successes / trials
    if rate == target:
        return None
    to = "meet" if rate > target else "miss"

    def decided(m: int) -> bool:
        lo, hi = wilson_bounds(rate, m)
        return lo >= target if to == "meet" else hi < target

    # The bound moves towards the rate as the trials grow: double, then bisect.
    hi = max(1, trials)
    while not decided(hi):
        hi *= 2
        if hi > MAX_TRIALS_NEEDED:
            return {"to": to, "trials": None, "rate": rate}
    lo = 0
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if decided(mid):
            hi = mid
        else:
            lo = mid
    return {"to": to, "trials": hi, "rate": rate}


def min_trials_to_meet(target: float) -> int | None:
    """The fewest trials whose 95 % Wilson lower bound can reach ``target`` (all of them
    successes: n / (n + z^2) >= target); None for a target of 1, which none can."""
    if target >= 1.0:
        return None
    return math.ceil(target * Z95 * Z95 / (1 - target) - 1e-9)


def needed_text(needed: dict | None) -> str:
    """An undecided cell's need, in words."""
    if needed is None:
        return "at its rate no number of trials decides it"
    many = f"{needed['trials']}" if needed["trials"] is not None else f"more than {MAX_TRIALS_NEEDED}"
    if needed["to"] == "meet":
        return f"at its rate ({needed['rate']:.2f}) {many} trials would meet the target"
    return f"at its rate ({needed['rate']:.2f}) it cannot meet the target; {many} trials would decide a miss"


@dataclass
class Envelope:
    """What :func:`run_envelope` found: the cells and, per combination of the other axes, the limit."""

    scenario: str
    prototype: dict
    axes: list[Axis]
    target: float
    trials_per_cell: int
    adaptive: bool
    cells: list[Cell]
    limits: list[dict]

    def as_dict(self) -> dict:
        return {"scenario": self.scenario, "prototype": self.prototype, "target": self.target,
                "trials_per_cell": self.trials_per_cell, "adaptive": self.adaptive,
                "axes": [{"field": a.field, "values": list(a.values)} for a in self.axes],
                "trials_run": sum(c.trials for c in self.cells),
                "cells": [c.as_dict() for c in self.cells], "limits": self.limits}


class _Runner:
    """Runs (and resumes) the campaign of a cell, to a given number of its trials, on the study's engine."""

    def __init__(self, ref: str, base_overrides: dict, prototype: Prototype, workspace: Workspace, store,
                 engine: Engine | None):
        self.ref, self.base_overrides = ref, base_overrides
        self.prototype, self.workspace, self.store, self.engine = prototype, workspace, store, engine
        self._scenarios: dict[str, tuple[Scenario, dict]] = {}

    def scenario_of(self, values: dict) -> tuple[Scenario, dict]:
        """The scenario of a cell (loaded once per cell) and its overrides."""
        key = repr(sorted(values.items()))
        if key not in self._scenarios:
            overrides = {**self.base_overrides, **values}
            self._scenarios[key] = load_scenario(self.ref, overrides, self.workspace), overrides
        return self._scenarios[key]

    def campaign(self, values: dict, n: int) -> ScenarioCampaign:
        """The campaign of the first ``n`` trials of a cell (refuses what could not run)."""
        scenario, overrides = self.scenario_of(values)
        label = ",".join(f"{k.rsplit('.', 1)[-1]}={v}" for k, v in values.items())
        return ScenarioCampaign.of(scenario, overrides, self.prototype, n, stem=f"envelope/{scenario.name}/{label}")

    def run(self, cell: Cell, n: int) -> None:
        scenario, _ = self.scenario_of(cell.values)
        done = self.campaign(cell.values, n).run(self.store, self.engine)
        crit = {"max_tilt_deg": scenario.criterion.max_tilt_deg}
        cell.campaign, cell.trials = done.name, len(done.trials)
        cell.successes = sum(succeeded(t.outcome) for t in done.trials)
        cell.outcomes, cell.causes = {}, {}
        for t in done.trials:
            cell.outcomes[t.outcome] = cell.outcomes.get(t.outcome, 0) + 1
            cause = limiting_quantity(t.outcome, t.summary, crit)
            if cause is not None:
                cell.causes[cause] = cell.causes.get(cause, 0) + 1
        cell.ci95 = wilson_interval(cell.successes, cell.trials)
        cell.replay_of = replay_pick(done.trials)


def check_axes(axes: list[Axis], runner: _Runner, trials: int) -> None:
    """Every value of every axis must make a valid scenario (one line naming the field if not);
    every cell's slowest approach must reach its obstacle (checked by building its trials)."""
    fields = [a.field for a in axes]
    if len(set(fields)) != len(fields):
        raise ArqError(f"--vary: a field is given twice ({', '.join(fields)})")
    for a in axes:
        for v in a.values:  # (loaded once: a one-axis envelope's cells are these scenarios)
            runner.scenario_of({a.field: v})
    for combo in itertools.product(*(a.values for a in axes)):  # (every cell: its approach must arrive in time)
        runner.campaign(dict(zip(fields, combo)), trials)


def check_envelope(scenario_ref: str, axes: list[Axis], prototype: Prototype, workspace: Workspace,
                   base_overrides: dict | None = None, trials: int | None = None) -> None:
    """Refuse (one line) an envelope that cannot run, before any database is opened: every value
    of every axis a valid scenario, every cell's approach arriving within its trials."""
    base_overrides = dict(base_overrides or {})
    base = load_scenario(scenario_ref, base_overrides, workspace)
    runner = _Runner(scenario_ref, base_overrides, prototype, workspace, None, None)
    check_axes(axes, runner, trials or base.trials.count)


def run_envelope(scenario_ref: str, axes: list[Axis], prototype: Prototype, workspace: Workspace, store,
                 base_overrides: dict | None = None, target: float = 0.95, trials: int | None = None,
                 adaptive: bool = False, along: str | None = None, engine: Engine | None = None) -> Envelope:
    """Run (or resume) an envelope; see the module docstring.

    Parameters
    ----------
    scenario_ref
        A scenario of the workspace by name, or a path.
    axes
        The varied fields (at least one).
    prototype
        The robot flown.
    store
        The results database.
    base_overrides
        Scenario overrides applied to every cell (``--set``).
    target
        The success rate a cell must meet.
    trials
        Trials per cell (default: the scenario's count).
    adaptive
        Find the limit along ``along`` by bisection with curtailed cells instead of the full grid.
    along
        The speed axis (default: the varied field among :data:`SPEED_FIELDS`).
    engine
        Where the trials run, every cell's batches on it (default: an engine of all cores,
        opened for this envelope).
    """
    if not 0.0 < target <= 1.0:
        raise ArqError(f"--target {target:g}: must be in (0, 1]")
    if not axes:
        raise ArqError("envelope: give at least one --vary FIELD=...")
    base_overrides = dict(base_overrides or {})
    base = load_scenario(scenario_ref, base_overrides, workspace)
    n = trials or base.trials.count
    speed = _speed_axis(axes, along)
    if adaptive and speed is None:
        raise ArqError("envelope --adaptive: vary a speed (" + " or ".join(SPEED_FIELDS) + ") or name it with --along")
    with opened(engine) as engine:
        runner = _Runner(scenario_ref, base_overrides, prototype, workspace, store, engine)
        check_axes(axes, runner, n)
        cells, limits = _run_cells(axes, speed, runner, n, target, adaptive)
    return Envelope(base.name, {"spec": prototype.name, "spec_path": prototype.spec.source_path,
                                "spec_sha": prototype.digest, "uncertain": prototype.uncertain,
                                **({"parts_alike": True} if prototype.parts_alike else {})},
                    axes, target, n, adaptive, cells, limits)


def _run_cells(axes: list[Axis], speed: Axis | None, runner: _Runner, n: int, target: float,
               adaptive: bool) -> tuple[list[Cell], list[dict]]:
    others = [a for a in axes if a is not speed]
    cells: list[Cell] = []
    limits: list[dict] = []
    for combo in itertools.product(*(a.values for a in others)):
        fixed = {a.field: v for a, v in zip(others, combo)}
        if speed is None:
            cell = Cell(fixed, planned=n)
            runner.run(cell, n)
            cell.decide(target)
            cells.append(cell)
            continue
        column = [Cell({**fixed, speed.field: v}, planned=n) for v in speed.values]
        if adaptive:
            _bisect(column, runner, n, target)
        else:
            for cell in column:
                runner.run(cell, n)
                cell.decide(target)
        cells += [c for c in column if c.trials]
        limits.append(_limit(fixed, speed, column))
    return cells, limits


def _speed_axis(axes: list[Axis], along: str | None) -> Axis | None:
    if along is not None:
        found = [a for a in axes if a.field == along]
        if not found:
            raise ArqError(f"--along {along}: not one of the varied fields")
        return found[0]
    return next((a for a in axes if a.field in SPEED_FIELDS), None)


def _bounds_of_n(n: int, target: float) -> tuple[int, int]:
    """Of n trials: the fewest successes that meet the target (n + 1 if none do) and the most
    that miss it (-1 if none do). The verdict of a count between the two is undecided."""
    counts = range(n + 1)
    k_meet = next((k for k in counts if verdict(k, n, target) is True), n + 1)
    k_miss = max((k for k in counts if verdict(k, n, target) is False), default=-1)
    return k_meet, k_miss


def _decide(cell: Cell, runner: _Runner, n: int, target: float) -> bool | None:
    """Add trials to a cell a batch at a time until its verdict is the full cell's (curtailed
    sampling): True (meets), False (misses) or None (undecided, whatever the rest of its trials
    do)."""
    k_meet, k_miss = _bounds_of_n(n, target)
    done = 0
    while True:
        done = min(n, done + BATCH)
        runner.run(cell, done)
        rest = n - cell.trials
        if cell.successes >= k_meet:
            cell.meets = True
        elif cell.successes + rest <= k_miss:
            cell.meets = False
        elif cell.successes > k_miss and cell.successes + rest < k_meet:
            cell.meets = None
        elif done < n:
            continue
        else:  # (cannot happen: with no trial left one of the three holds)
            cell.decide(target)
            return cell.meets
        cell.needed = None if cell.meets is not None else trials_needed(cell.successes, cell.trials, target)
        return cell.meets


def _bisect(column: list[Cell], runner: _Runner, n: int, target: float) -> None:
    """The first cell that misses the target, by bisection over the speeds (success assumed to
    fall with speed): the bracket starts one step beyond each end of the range (a speed below it
    taken to meet the target, one above it to miss it), so no end is run unless the search
    narrows to it."""
    lo, hi = -1, len(column)
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if _decide(column[mid], runner, n, target) is True:  # (an undecided cell does not meet)
            lo = mid
        else:
            hi = mid


def _limit(fixed: dict, speed: Axis, column: list[Cell]) -> dict:
    """The limit speed of one column, from decided cells: the highest speed below its first cell
    (of those run) that does not meet the target; exact when that cell misses (with its limiting
    quantity), "at least" when it is undecided (with the trials it would need)."""
    first = next((i for i, c in enumerate(column) if c.trials and c.meets is not True), None)
    if first is None:
        top = max((i for i, c in enumerate(column) if c.trials), default=len(column) - 1)
        return {"fixed": fixed, "limit_speed_m_s": column[top].values[speed.field], "bound": "at least",
                "limiting_quantity": None}
    cell = column[first]
    out = {"fixed": fixed, "limiting_quantity": cell.limiting if cell.meets is False else None}
    if cell.meets is None:
        out.update(undecided_speed_m_s=cell.values[speed.field], trials_needed=cell.needed)
    else:
        out["first_failing_speed_m_s"] = cell.values[speed.field]
    if first == 0:
        out.update(limit_speed_m_s=None, bound="below the range" if cell.meets is False else "undecided")
    else:
        out.update(limit_speed_m_s=column[first - 1].values[speed.field],
                   bound="" if cell.meets is False else "at least")
    return out


def write_envelope(env: Envelope, out_dir: Path) -> list[Path]:
    """The replay page of a failing trial of each cell that has one (``replays/cell-N.html``, N the
    cell's number in ``envelope.json`` from 1, the number the figure marks it with), then
    envelope.json and the figure into ``out_dir``; the paths written."""
    from ..files import write_json_and_figure

    failing = {f"cell-{i}": c.replay_of for i, c in enumerate(env.cells, 1)
               if c.replay_of is not None and not succeeded(c.replay_of.outcome)}
    pages = replays_of(failing, Path(out_dir) / "replays", {
        name: f"{env.scenario} envelope, {name}: " + ", ".join(f"{k.rsplit('.', 1)[-1]}={v}" for k, v in
                                                             env.cells[int(name[5:]) - 1].values.items())
        + f" · trial {t.key}" for name, t in failing.items()})
    for i, cell in enumerate(env.cells, 1):
        rep = pages.get(f"cell-{i}")
        cell.replay = {**rep, "page": os.path.relpath(rep["page"], out_dir)} if rep else None
    written = write_json_and_figure(out_dir, "envelope", env.as_dict(), lambda path: _figure(env, path))
    return written + [Path(rep["page"]) for rep in pages.values()]


CAUSE_MARKS = {"hard-stop load": "H", "cage load": "C", "tilt": "T", "floor": "F", Outcome.STUCK: "S",
               Outcome.UNDETECTED: "U", Outcome.NO_CONTACT: "N", "false detection": "D",
               Outcome.ERROR: "E"}
"""The letter a cell's limiting quantity is labelled with in the figure."""


def _replay_mark(env: Envelope, cell: Cell) -> str:
    """`` #N`` for a cell with a failing trial's replay page (N: its number, from 1), else ''."""
    return f" #{env.cells.index(cell) + 1}" if cell.replay else ""


def _figure(env: Envelope, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    speed = _speed_axis(env.axes, None) or env.axes[0]
    others = [a for a in env.axes if a is not speed]
    panel_axes = others[1:]
    panels = list(itertools.product(*(a.values for a in panel_axes))) or [()]
    fig, axes = plt.subplots(1, len(panels), figsize=(6.2 * len(panels), 4.2), squeeze=False)
    for ax, panel in zip(axes[0], panels):
        fixed_panel = {a.field: v for a, v in zip(panel_axes, panel)}
        mine = [c for c in env.cells if all(c.values.get(k) == v for k, v in fixed_panel.items())]
        if others:
            y_axis = others[0]
            grid = np.full((len(y_axis.values), len(speed.values)), np.nan)
            for c in mine:
                i, j = y_axis.values.index(c.values[y_axis.field]), speed.values.index(c.values[speed.field])
                grid[i, j] = c.rate if c.rate is not None else np.nan
                mark = CAUSE_MARKS.get(c.limiting, "") if c.meets is False else "?" if c.meets is None else ""
                ax.text(j, i, f"{c.successes}/{c.trials}\n{mark}{_replay_mark(env, c)}", ha="center", va="center",
                        fontsize=7)
            im = ax.imshow(grid, origin="lower", aspect="auto", vmin=0, vmax=1, cmap="RdYlGn")
            ax.set_yticks(range(len(y_axis.values)), [str(v) for v in y_axis.values])
            ax.set_ylabel(y_axis.field)
            ax.set_xticks(range(len(speed.values)), [f"{v:g}" if isinstance(v, float) else str(v)
                                                      for v in speed.values])
            xs, ys = [], []
            for lim in env.limits:
                if all(lim["fixed"].get(k) == v for k, v in fixed_panel.items()) and lim["limit_speed_m_s"] is not None:
                    xs.append(speed.values.index(lim["limit_speed_m_s"]) + (0.5 if lim["bound"] == "" else 0.0))
                    ys.append(y_axis.values.index(lim["fixed"][y_axis.field]))
            if xs:
                ax.step(xs, ys, where="mid", color="k", linewidth=2, label=f"limit (target {env.target:g})")
                ax.legend(fontsize=8, loc="upper right")
            fig.colorbar(im, ax=ax, label="success rate")
        else:
            xs = [c.values[speed.field] for c in mine]
            rates = [c.rate for c in mine]
            lo = [c.rate - c.ci95[0] for c in mine]
            hi = [c.ci95[1] - c.rate for c in mine]
            ax.errorbar(xs, rates, yerr=[lo, hi], fmt="o-", capsize=3, label="success (95 % CI)")
            for c in mine:
                label = c.limiting if c.meets is False else "undecided" if c.meets is None else None
                label = ((label or "") + _replay_mark(env, c)).strip()
                if label:
                    ax.annotate(label, (c.values[speed.field], c.rate), textcoords="offset points",
                                xytext=(0, -14), ha="center", fontsize=7)
            ax.axhline(env.target, color="grey", linestyle="--", linewidth=1, label=f"target {env.target:g}")
            for lim in env.limits:
                if lim["limit_speed_m_s"] is not None:
                    ax.axvline(lim["limit_speed_m_s"], color="k", linewidth=1.5, label="limit speed")
            ax.set_ylim(-0.05, 1.05)
            ax.set_ylabel("success rate")
            ax.legend(fontsize=8)
        ax.set_xlabel(speed.field)
        title = f"{env.scenario}, {env.prototype['spec']}{' (uncertain)' if env.prototype.get('uncertain') else ''}"
        if fixed_panel:
            title += " | " + ", ".join(f"{k.rsplit('.', 1)[-1]}={v}" for k, v in fixed_panel.items())
        ax.set_title(title, fontsize=9)
    if others:
        fig.text(0.01, -0.06, "cells that miss the target, by their limiting quantity: "
                 + ", ".join(f"{m} {c}" for c, m in CAUSE_MARKS.items())
                 + "; ? undecided (the 95 % interval straddles the target)", fontsize=7)
    if any(c.replay for c in env.cells):
        fig.text(0.01, -0.10 if others else -0.04, "#N: a failing trial of cell N, replayed in replays/cell-N.html "
                 "(arq-bench rig replay)", fontsize=7)
    tmp = path.with_name(f".{path.name}.tmp.png")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(tmp, dpi=110, bbox_inches="tight")
    plt.close(fig)
    tmp.replace(path)
