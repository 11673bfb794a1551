"""Campaigns of rig trials: the trial task the campaign engine runs, and how a scenario becomes trials.

``trial_task`` is the module-level function a worker process (or a Dask worker) calls; all it
gets is a :class:`~arq_bench.campaign.TrialSpec`: the scenario (a testbench name or a path),
its overrides, the trial's seed and its drawn variation. It returns the trial's summary, its
outcome and, for the first trial of each campaign, the time series the report plots.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from ..campaign import ResultStore, TrialSpec, run_campaign, seeded_trials
from .scenario import TESTBENCH, Scenario, load_scenario, to_raw
from .trial import check_duration, draw_variation, planned_contact_s, run_trial


def scenario_ref(scenario: Scenario) -> str:
    """How a trial names its scenario: the testbench name when it is one, else the path."""
    path = Path(scenario.source_path).resolve()
    return path.stem if path.parent == TESTBENCH.resolve() else str(path)


def trial_task(spec: TrialSpec) -> dict:
    """Run one trial of a campaign (in a worker)."""
    p = spec.params
    scenario = load_scenario(p["scenario"], p.get("overrides") or {})
    result = run_trial(scenario, spec.seed, record=bool(p.get("record")), variation=p.get("variation"))
    out = result.as_dict()
    out["outcome"] = result.summary.outcome
    out["variation"] = p.get("variation")
    if p.get("record"):
        out["series"] = result.series
    return out


def campaign_trials(scenario: Scenario, overrides: dict, count: int | None = None) -> list[TrialSpec]:
    """The seeded trials of a scenario: variation drawn per trial, the first one recorded."""
    ref = scenario_ref(scenario)
    n = count or scenario.trials.count
    trials = seeded_trials(scenario.trials.seed, n, lambda i, rng: {
        "scenario": ref, "overrides": overrides, "record": i == 0, "variation": draw_variation(scenario, rng)})
    # Before any worker starts: the slowest approach must reach its obstacle within the trial.
    slowest = min((t.params["variation"] for t in trials), key=lambda v: v["speed_m_s"], default=None)
    if slowest is not None:
        t_contact = planned_contact_s(scenario, variation=slowest)
        if t_contact:
            check_duration(scenario, t_contact, slowest["speed_m_s"])
    return trials


def spec_digest() -> str:
    """A short hash of the default prototype spec's values (a campaign is tied to them)."""
    from ..spec import load_spec

    return hashlib.sha256(load_spec().canonical_json.encode()).hexdigest()[:16]


def scenario_digest(scenario: Scenario) -> str:
    """A short hash of a loaded scenario (conditions, vehicle, trials, criterion...)."""
    return hashlib.sha256(json.dumps(to_raw(scenario), sort_keys=True).encode()).hexdigest()[:16]


def code_digest() -> str:
    """A short hash of the package's source: stored trials are only reused by the same code."""
    h = hashlib.sha256()
    root = Path(__file__).resolve().parents[1]
    for path in sorted(root.rglob("*.py")):
        h.update(path.relative_to(root).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def campaign_config(scenario: Scenario, overrides: dict, n: int) -> dict:
    """What a stored trial must have been run with to be reused on resume."""
    return {"scenario": scenario_ref(scenario), "overrides": overrides, "scenario_sha": scenario_digest(scenario),
            "spec": spec_digest(), "code": code_digest(), "trials": n}


def run_scenario_campaign(name: str, scenario: Scenario, overrides: dict, store: ResultStore,
                          count: int | None = None, workers: int | None = None,
                          scheduler: str | None = None, progress=True, trials: list[TrialSpec] | None = None):
    """Run (or resume) the campaign of one scenario; returns the campaign summary. ``trials``:
    :func:`campaign_trials` of the same arguments, when the caller has built them already."""
    trials = trials if trials is not None else campaign_trials(scenario, overrides, count)
    config = campaign_config(scenario, overrides, len(trials))
    return run_campaign(name, trials, trial_task, store, workers=workers, scheduler=scheduler,
                        progress=progress, config=config)
