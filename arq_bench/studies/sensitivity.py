"""``arq-bench sensitivity``: which toleranced numbers of a prototype move its outcomes, ranked.

The *factors* are the spec's toleranced numbers (:func:`arq_bench.uncertainty.uncertain_numbers`:
written tolerances, else the defaults by source), or those whose field matches ``--params``
globs (``springs.*,contact.*``), each over its ± tolerance; a vector (a component's position) is
one factor whose entries move together (a SALib *group*). The design comes from SALib:

* ``morris``: Morris screening (``trajectories`` x (factors + 1) points on a 4-level grid). Per
  factor and outcome, mu* is the mean absolute change of the outcome when the number crosses its
  whole tolerance range (SALib's elementary effects in the unit range);
* ``sobol``: the screening, then Sobol' indices (first order S1 and total ST, Saltelli's sampling,
  ``samples`` x (factors + 2) points) on the few numbers that survive it.

A trial's outcome also moves with its seed (sensor noise, the seeded variation of speed, yaw and
offset), and on a chaotic outcome (the largest tilt during a recovery) a change too small to
matter moves it as much as a new seed does. So the study varies one more factor, :data:`NOISE`:
which of four sets of seeds a point's trials fly. Its mu* is the *noise floor*, what re-seeding
alone does. A factor's score on an outcome is the low end of its mu*'s 95 % bootstrap interval
(what the design is sure of: a few trajectories give a heavy-tailed outcome, a load that a late
second impact doubles now and then, a wide interval) in units of that floor (of the outcome's
standard deviation across the design where re-seeding moves it not at all); its score is the
largest over the outcomes, the ranking is by it, and a number scoring below 1 cannot be told
from noise. The survivors that go to Sobol' score above 1 and at least :data:`SURVIVE_SHARE` of
the best, at most ``keep`` of them; the noise factor goes along, its ST the share of the
variance that is noise.

Outcomes (:data:`OUTCOMES`): the success rate and the continuous ones a designer reads (peak
cage and hard-stop load, largest tilt, C_B, stop time). Each sample point is a few seeded
trials of the scenario with those numbers set (the same seeds at every point: differences
between points are the numbers'), the other numbers nominal. All the points of one design are
one campaign of the results database (keys ``POINT/TRIAL``, the point named by a hash of its
numbers): one pool of workers and one progress bar serve hundreds of points, a killed study
resumes trial by trial, and a larger design of the same numbers reuses what is stored (SALib's
designs with more trajectories, or more samples, begin with the smaller ones' points).

The evaluation is a plain function of the points (:class:`CampaignEvaluator` for campaigns), so
the plumbing can be checked on analytic functions with known indices.
"""

from __future__ import annotations

import hashlib
import math
import statistics
import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..campaign import TrialSpec, run_campaign
from ..campaign.store import to_json
from ..errors import ArqError
from ..rigs.outcome import Outcome as TrialOutcome
from ..rigs.outcome import succeeded
from ..rigs.run import Prototype, campaign_config, campaign_name, campaign_trials, trial_task
from ..rigs.scenario import load_scenario
from ..spec.tolerance import matches
from ..uncertainty import Draw, uncertain_numbers
from ..workspace import Workspace

LEVELS = 4
"""Morris grid levels (the usual 4: steps of two thirds of the range)."""
NOISE = "(trial seeds)"
"""The pseudo-factor that re-seeds a point's trials (its value in [0, 1] picks one of
:data:`NOISE_SETS` sets of seeds): its mu* is the noise floor."""
NOISE_SETS = 4
"""Sets of seeds the noise factor picks from: one per Morris level."""
SURVIVE_SHARE = 0.1
"""A factor survives the screening when its score is at least this share of the best one."""


@dataclass(frozen=True)
class Outcome:
    key: str  # a trial summary field, or "success"
    label: str
    short: str  # a table column's heading
    unit: str = ""


OUTCOMES = (Outcome("success", "success rate", "success"), Outcome("peak_cage_force_n", "peak cage load", "cage", "N"),
            Outcome("peak_stop_force_n", "peak hard-stop load", "hard stop", "N"),
            Outcome("max_tilt_deg", "largest tilt", "tilt", "deg"), Outcome("intensity", "C_B", "C_B"),
            Outcome("full_stop_after_contact_s", "stop time", "stop time", "s"))
"""What each sample point is measured by."""


@dataclass(frozen=True)
class Factor:
    """One number varied: its field, nominal value and the range of each entry."""

    field: str
    nominal: tuple[float, ...]
    lows: tuple[float, ...]
    highs: tuple[float, ...]
    vector: bool = False
    tolerance: str = ""

    def value(self, entries) -> float | list[float]:
        entries = [float(e) for e in entries]
        return entries if self.vector else entries[0]


NOISE_FACTOR = Factor(NOISE, (0.5,), (0.0,), (1.0,), tolerance="re-seeded")


def factors_of(spec, patterns: Sequence[str] | None = None) -> list[Factor]:
    """The toleranced numbers of a spec as factors, those matching ``patterns`` if given (each
    pattern must match one: a pattern that matches nothing is a typo, refused in one line)."""
    numbers = uncertain_numbers(spec)
    if patterns:
        for p in patterns:
            if not any(matches(u.field, [p]) for u in numbers):
                raise ArqError(f"--params {p}: matches none of the {len(numbers)} toleranced numbers of "
                               f"{Path(spec.source_path).name} (e.g. {', '.join(u.field for u in numbers[:3])})")
        numbers = [u for u in numbers if matches(u.field, patterns)]
    out = []
    for u in numbers:
        bounds = u.bounds()
        out.append(Factor(u.field, u.entries, tuple(b[0] for b in bounds), tuple(b[1] for b in bounds),
                          isinstance(u.value, tuple), u.tolerance.describe(u.unit)))
    if not out:
        raise ArqError(f"{spec.source_path}: no toleranced number to vary")
    return out


def problem(factors: Sequence[Factor]) -> dict:
    """The SALib problem: one variable per entry, the entries of a vector in one group."""
    names, bounds, groups = [], [], []
    for f in factors:
        for i, (lo, hi) in enumerate(zip(f.lows, f.highs)):
            names.append(f"{f.field}[{i}]" if f.vector else f.field)
            # A zero-width entry (a coordinate without tolerance): SALib needs lo < hi.
            bounds.append([lo, hi] if hi > lo else [lo, lo + 1e-12])
            groups.append(f.field)
    return {"num_vars": len(names), "names": names, "bounds": bounds, "groups": groups}


def point_numbers(factors: Sequence[Factor], row) -> dict:
    """One sample point (a row of SALib's matrix) as spec numbers, ``field -> value``."""
    out, k = {}, 0
    for f in factors:
        n = len(f.nominal)
        out[f.field] = f.value(row[k:k + n])
        k += n
    return out


def point_key(numbers: dict) -> str:
    """A sample point's name: a hash of its numbers."""
    return hashlib.sha256(to_json(numbers).encode()).hexdigest()[:12]


Evaluator = Callable[[Sequence[Factor], list[dict]], list[dict]]
"""``evaluate(factors, points) -> outcomes``: for each point (``field -> value``) a dict
``outcome key -> value`` (None where the point has none)."""


def _columns(values: list[dict], skipped: dict) -> Iterator[tuple[Outcome, Any]]:
    """Each outcome's values over the points (a numpy array), except the outcomes some point has
    no value of or that are the same at every point (said in ``skipped``)."""
    import numpy as np

    for outcome in OUTCOMES:
        column = [v.get(outcome.key) for v in values]
        missing = sum(c is None or not math.isfinite(c) for c in column)
        if missing:
            skipped[outcome.key] = f"no value at {missing} of {len(values)} points"
        elif min(column) == max(column):
            skipped[outcome.key] = "the same at every point"
        else:
            yield outcome, np.asarray(column, dtype=float)


@dataclass
class Screening:
    """What one design found, per factor and outcome."""

    method: str
    factors: list[Factor]
    points: int
    campaign: str = ""
    indices: dict = field(default_factory=dict)  # outcome -> field -> Morris mu_star, score, ... or Sobol' S1, ST
    skipped: dict = field(default_factory=dict)  # outcome -> why

    def score(self, name: str) -> float:
        """Morris: a factor's largest low end of its mu*'s interval, in units of the noise floor (of
        an outcome's standard deviation where the floor is 0); Sobol': its largest total index."""
        key = "score" if self.method == "morris" else "ST"
        return max((per[name][key] for per in self.indices.values() if name in per), default=0.0)

    def ranking(self) -> list[Factor]:
        return sorted(self.factors, key=lambda f: (-self.score(f.field), f.field))

    @property
    def noise_floor(self) -> bool:
        """Whether the design had the noise factor (and re-seeding moved some outcome)."""
        return any(per.get(NOISE, {}).get("mu_star", 0.0) > 0.0 for per in self.indices.values())

    def survivors(self, keep: int) -> list[Factor]:
        """The numbers that stand out: above the noise floor, and at least SURVIVE_SHARE of the best."""
        ranked = [f for f in self.ranking() if f.field != NOISE]
        best = self.score(ranked[0].field) if ranked else 0.0
        if best <= 0.0:
            return []
        floor = 1.0 if self.noise_floor else 0.0
        return [f for f in ranked if self.score(f.field) > floor and self.score(f.field) >= SURVIVE_SHARE * best][:keep]

    def as_dict(self) -> dict:
        return {"method": self.method, "points": self.points, "campaign": self.campaign,
                "ranking": [{"field": f.field, "tolerance": f.tolerance, "nominal": f.value(f.nominal),
                             "range": [f.value(f.lows), f.value(f.highs)], "score": self.score(f.field),
                             "indices": {o: per[f.field] for o, per in self.indices.items() if f.field in per}}
                            for f in self.ranking()],
                "skipped_outcomes": self.skipped}


def morris(factors: Sequence[Factor], evaluate: Evaluator, trajectories: int, seed: int) -> Screening:
    """Morris screening of ``factors``; see the module docstring."""
    from SALib.analyze import morris as analyze
    from SALib.sample import morris as sample

    prob = problem(factors)
    x = sample.sample(prob, trajectories, num_levels=LEVELS, seed=seed)
    points = [point_numbers(factors, row) for row in x]
    values = evaluate(factors, points)
    result = Screening("morris", list(factors), len(points))
    for outcome, y in _columns(values, result.skipped):
        spread = float(y.std())
        si = analyze.analyze(prob, x, y, num_levels=LEVELS, seed=seed)
        names = list(si["names"])
        noise = float(si["mu_star"][names.index(NOISE)]) if NOISE in names else 0.0
        unit = noise if noise > 0.0 else spread  # (re-seeding moved it not at all: its spread)
        result.indices[outcome.key] = {
            name: {"mu_star": float(ms), "mu_star_conf": float(conf),
                   "sigma": float(sd) if math.isfinite(sd) else None,  # (SALib has none for a vector's group)
                   "ratio": float(ms) / unit, "ratio_conf": float(conf) / unit,
                   "score": max(float(ms) - float(conf), 0.0) / unit}
            for name, ms, conf, sd in zip(names, si["mu_star"], si["mu_star_conf"], si["sigma"])}
    return result


def sobol(factors: Sequence[Factor], evaluate: Evaluator, samples: int, seed: int) -> Screening:
    """Sobol' first-order and total indices of ``factors`` (Saltelli's sampling, no second order)."""
    from SALib.analyze import sobol as analyze
    from SALib.sample import sobol as sample

    prob = problem(factors)
    x = sample.sample(prob, samples, calc_second_order=False, seed=seed)
    points = [point_numbers(factors, row) for row in x]
    values = evaluate(factors, points)
    result = Screening("sobol", list(factors), len(points))
    for outcome, y in _columns(values, result.skipped):
        with warnings.catch_warnings():  # (a constant outcome is reported as such above; a constant subset is no news)
            warnings.filterwarnings("ignore", message="Constant values encountered")
            si = analyze.analyze(prob, y, calc_second_order=False, seed=seed + 1)  # (SALib ignores a seed of 0)
        names = list(dict.fromkeys(prob["groups"]))
        result.indices[outcome.key] = {
            name: {"S1": float(s1), "S1_conf": float(c1), "ST": float(st), "ST_conf": float(ct)}
            for name, s1, c1, st, ct in zip(names, si["S1"], si["S1_conf"], si["ST"], si["ST_conf"])}
    return result


def point_outcomes(records: list[dict]) -> dict:
    """A sample point's outcomes from its stored trials: the success rate and the mean of each
    continuous outcome over the trials that have it (trials that ended in an error are left out)."""
    done = [r for r in records if r["outcome"] != TrialOutcome.ERROR]
    out: dict = {"trials": len(done), "errors": len(records) - len(done)}
    out["success"] = statistics.fmean(succeeded(r["outcome"]) for r in done) if done else None
    for o in OUTCOMES[1:]:
        vals = [r["result"]["summary"].get(o.key) for r in done]
        vals = [v for v in vals if v is not None and math.isfinite(v)]
        out[o.key] = statistics.fmean(vals) if vals else None
    return out


class CampaignEvaluator:
    """Evaluates sample points as seeded trials of a scenario, all the points of one design in one
    campaign (see the module docstring)."""

    def __init__(self, scenario_ref: str, prototype: Prototype, workspace: Workspace, store, overrides: dict,
                 trials: int, workers=None, scheduler=None, progress=True):
        self.scenario = load_scenario(scenario_ref, overrides, workspace)
        self.overrides, self.prototype, self.store = overrides, prototype, store
        self.trials, self.workers, self.scheduler, self.progress = trials, workers, scheduler, progress
        self.campaigns: list[str] = []
        # The trials of a point, for each set of seeds the noise factor picks (set 0: the scenario's).
        seed = self.scenario.trials.seed
        self.seed_sets = [campaign_trials(load_scenario(scenario_ref, {**overrides, "trials.seed": seed + k},
                                                        workspace), overrides, prototype, trials)
                          for k in range(NOISE_SETS)]  # (refuses what cannot run)

    def __call__(self, factors: Sequence[Factor], points: list[dict]) -> list[dict]:
        config = campaign_config(self.scenario, self.overrides, self.prototype)
        config = {**config, "trial": {**config["trial"], "recorded": None},  # (no point's trial is recorded)
                  "sensitivity": {"factors": [[f.field, list(f.lows), list(f.highs)] for f in factors],
                                  "trials_per_point": self.trials}}
        name = campaign_name(f"sensitivity/{self.scenario.name}", self.prototype, config)
        keys = [point_key(p) for p in points]
        specs = {}
        for key, point in zip(keys, points):
            numbers = {k: v for k, v in point.items() if k != NOISE}
            try:  # every point's robot must fit together before any is flown
                _ = Draw(self.prototype.spec, numbers, self.prototype.overrides).spec
            except ArqError as exc:
                raise ArqError(f"sensitivity: the point {key}: {exc}") from None
            seeds = self.seed_sets[min(int(point.get(NOISE, 0.0) * NOISE_SETS), NOISE_SETS - 1)]
            for t in seeds:
                k = f"{key}/{t.key}"
                if k not in specs:  # (a Morris design may visit a point twice)
                    specs[k] = TrialSpec(k, t.seed, {**t.params, "record": False, "numbers": numbers})
        run_campaign(name, list(specs.values()), trial_task, self.store, workers=self.workers,
                     scheduler=self.scheduler, progress=self.progress, config=config)
        self.campaigns.append(name)
        by_point: dict[str, list] = {}
        for r in self.store.results(name):
            if r["key"] in specs:
                by_point.setdefault(r["key"].split("/", 1)[0], []).append(r)
        return [point_outcomes(by_point.get(k, [])) for k in keys]


@dataclass
class Sensitivity:
    """What :func:`run_sensitivity` found."""

    scenario: str
    prototype: dict
    trials_per_point: int
    screening: Screening
    sobol: Screening | None = None

    def as_dict(self) -> dict:
        return {"scenario": self.scenario, "prototype": self.prototype, "trials_per_point": self.trials_per_point,
                "outcomes": {o.key: {"label": o.label, "unit": o.unit} for o in OUTCOMES},
                "morris": self.screening.as_dict(), "sobol": self.sobol.as_dict() if self.sobol else None}


def run_sensitivity(scenario_ref: str, prototype: Prototype, workspace: Workspace, store, overrides: dict | None = None,
                    params: Sequence[str] | None = None, method: str = "morris", trials: int = 2,
                    trajectories: int = 4, samples: int = 32, keep: int = 4, workers=None, scheduler=None,
                    progress=True, evaluate: Evaluator | None = None) -> Sensitivity:
    """Rank the toleranced numbers of ``prototype`` by their effect on a scenario's outcomes.

    Parameters
    ----------
    scenario_ref
        A scenario of the workspace by name, or a path.
    params
        Globs of the fields to vary (default: every toleranced number).
    method
        ``"morris"`` (screening) or ``"sobol"`` (the screening, then Sobol' indices on its survivors).
    trials
        Seeded trials per sample point.
    trajectories
        Morris trajectories (points: trajectories x (factors + 1)).
    samples
        Sobol' base sample (points: samples x (survivors + 2)); a power of two.
    keep
        At most this many survivors go on to Sobol'.
    evaluate
        The evaluator (default: campaigns of the scenario, :class:`CampaignEvaluator`).
    """
    if method not in ("morris", "sobol"):
        raise ArqError(f"--method {method}: expected morris or sobol")
    overrides = dict(overrides or {})
    if prototype.uncertain:
        raise ArqError("sensitivity: the study sets the numbers itself; fly the nominal prototype")
    factors = [*factors_of(prototype.spec, params), NOISE_FACTOR]
    evaluator = evaluate or CampaignEvaluator(scenario_ref, prototype, workspace, store, overrides, trials, workers,
                                              scheduler, progress)
    scenario = load_scenario(scenario_ref, overrides, workspace)
    seed = scenario.trials.seed
    screening = morris(factors, evaluator, trajectories, seed)
    result = Sensitivity(scenario.name, {"spec": prototype.name, "spec_path": prototype.spec.source_path,
                                         "spec_sha": prototype.digest}, trials, screening)
    campaigns = getattr(evaluator, "campaigns", None)
    if campaigns:
        screening.campaign = campaigns[-1]
    if method == "sobol":
        survivors = screening.survivors(keep)
        if not survivors:
            raise ArqError("sensitivity --method sobol: no number stood out of the noise in the screening")
        result.sobol = sobol([*survivors, NOISE_FACTOR], evaluator, samples, seed)
        if campaigns:
            result.sobol.campaign = campaigns[-1]
    return result


def write_sensitivity(result: Sensitivity, out_dir: Path) -> list[Path]:
    """sensitivity.json and sensitivity.png into ``out_dir``; the paths written."""
    from ..files import write_json_and_figure

    return write_json_and_figure(out_dir, "sensitivity", result.as_dict(), lambda path: _figure(result, path))


FIGURE_FACTORS = 15
"""The figure shows the best-ranked numbers, at most this many."""


def _figure(result: Sensitivity, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    unit = "the noise floor (re-seeding)" if result.screening.noise_floor else "the outcome's sd"
    panels = [(result.screening, "ratio", "ratio_conf", f"Morris mu* (across the tolerance range) / {unit}, "
               "95 % interval", "what to measure first")]
    if result.sobol is not None:
        panels.append((result.sobol, "ST", "ST_conf", "Sobol' total index ST (S1 hatched)", "Sobol' on the survivors"))
    rows = min(FIGURE_FACTORS, len(result.screening.factors))
    fig, axes = plt.subplots(1, len(panels), figsize=(8.5 * len(panels), 1.5 + 0.45 * rows), squeeze=False,
                             layout="constrained")
    colour = {o.key: f"C{i}" for i, o in enumerate(OUTCOMES)}  # (the same in both panels)
    for ax, (screen, key, conf, title, what) in zip(axes[0], panels):
        ranked = screen.ranking()[:FIGURE_FACTORS]
        outcomes = [o for o in OUTCOMES if o.key in screen.indices]
        height = 0.8 / max(len(outcomes), 1)
        y = np.arange(len(ranked))
        for k, o in enumerate(outcomes):
            per = screen.indices[o.key]
            vals = [per[f.field][key] for f in ranked]
            err = [per[f.field][conf] for f in ranked]
            pos = y + (k - (len(outcomes) - 1) / 2) * height
            ax.barh(pos, vals, height=height, xerr=err, label=o.label, capsize=2, color=colour[o.key])
            if key == "ST":
                ax.barh(pos, [per[f.field]["S1"] for f in ranked], height=height, fill=False, hatch="//",
                        edgecolor="k", linewidth=0.5)
        if key == "ratio" and screen.noise_floor:
            ax.axvline(1.0, color="k", linestyle="--", linewidth=1)
            ax.text(1.0, -0.6, " noise floor", fontsize=7, va="bottom")
        ax.set_yticks(y, [f"{f.field} ({f.tolerance})" for f in ranked], fontsize=7)
        ax.invert_yaxis()
        ax.set_xlabel(title)
        ax.grid(axis="x", alpha=0.3)
        if outcomes:
            ax.legend(fontsize=7, loc="lower right")
        ax.set_title(f"{result.scenario}, {result.prototype['spec']}: {what} "
                     f"({screen.points} points x {result.trials_per_point} trials)", fontsize=9)
    tmp = path.with_name(f".{path.name}.tmp.png")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(tmp, dpi=110, bbox_inches="tight")
    plt.close(fig)
    tmp.replace(path)
