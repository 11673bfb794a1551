"""Campaigns of rig trials: the trial task the campaign engine runs, and how a scenario becomes trials.

``trial_task`` is the module-level function a worker process (or a Dask worker) calls; all it
gets is a :class:`~arq_bench.campaign.TrialSpec`: the scenario file, its overrides, the
prototype (its spec file and the folder of its URDFs), the trial's seed and its drawn
variation, and, when its robot is not the nominal one, that it is drawn from the seed
(``uncertain``) or which numbers are set (``numbers``: a sensitivity study's sample point). It
returns the trial's summary, its outcome, the draw it flew and, for the first trial of each
campaign, the time series the report plots.

A campaign checks before it starts what every trial would need (the URDFs built and current,
the approach long enough), so that bad input is refused with one line and nothing is stored.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path

from ..campaign import ResultStore, TrialSpec, run_campaign, seeded_trials
from ..errors import ArqError
from ..spec import PrototypeSpec, load_spec
from ..stamp import fresh_urdf
from ..uncertainty import check_drawable, check_drawn_robots, tolerance_digest, trial_draw
from ..workspace import Workspace, package_sources_digest, urdf_dir_for
from .scenario import Scenario, load_scenario, to_raw
from .trial import check_duration, draw_variation, planned_arrival_s, run_trial


@dataclass(frozen=True)
class Prototype:
    """The robot a campaign flies: its spec (the file, and any overrides of its numbers: a
    candidate design) and the folder its URDFs were built into."""

    spec: PrototypeSpec
    urdf_dir: Path
    overrides: dict = field(default_factory=dict)
    uncertain: bool = False

    @property
    def name(self) -> str:
        return Path(self.spec.source_path).stem

    @property
    def digest(self) -> str:
        """A short hash of the spec's values (a stored trial is tied to them)."""
        return hashlib.sha256(self.spec.canonical_json.encode()).hexdigest()[:16]

    @property
    def is_paper_arq(self) -> bool:
        """Whether this robot is the paper's ARQ: its values hash is the packaged paper ARQ's
        (a copy of cad/arq.toml in a workspace of its own counts, a changed number does not)."""
        return self.digest == paper_arq_digest()

    @classmethod
    def of(cls, workspace: Workspace, scenario: Scenario | None = None, spec: str | Path | None = None,
           overrides: dict | None = None, uncertain: bool = False) -> Prototype:
        """The prototype a command flies: ``spec`` (``--spec``: a name in the workspace's cad/ or a
        path), else the scenario's ``vehicle.spec``, else the workspace's default; ``uncertain``
        (``--uncertain``): drawn per trial."""
        ref = spec or (scenario.vehicle.spec if scenario is not None else "") or None
        path = workspace.spec_path(ref)
        loaded = load_spec(path, overrides)
        return cls(loaded, urdf_dir_for(path), dict(overrides or {}), uncertain=uncertain)

    def under_uncertainty(self) -> Prototype:
        """The same prototype, its robot drawn per trial."""
        return dataclasses.replace(self, uncertain=True)

    def check_built(self, variant: str, scenario: Scenario | None = None) -> None:
        """Refuse (one line) a variant whose URDF is missing or stale, gains whose loops are unstable
        or below the minimum margins on this body (:func:`~arq_bench.tuning.check.check_loops`), or
        obstacle models that are not the ones this version of arq-bench generates. The loops are
        checked unless ``scenario``'s rig keeps the motors off (a drop: no loop is closed)."""
        from ..tuning.check import check_loops
        from .kinds import rig_classes

        if scenario is None or rig_classes()[scenario.rig].motors:  # (once per body and gains)
            check_loops(self.spec, variant=variant)
        fresh_urdf(self.spec, variant, self.urdf_dir)
        if self.uncertain:
            check_drawable(self.spec, self.overrides)
        from ..model.obstacles import obstacle_files

        for name, text in obstacle_files().items():
            path = self.urdf_dir / "obstacles" / name
            try:
                same = path.read_text(encoding="utf-8") == text
            except (OSError, UnicodeDecodeError):
                same = False
            if not same:
                raise ArqError(f"{path}: missing or out of date; run `arq-bench urdf build --spec "
                               f"{self.spec.source_path}`")


_PAPER_DIGEST: list[str] = []


def paper_arq_digest() -> str:
    """The values hash (:attr:`Prototype.digest`) of the packaged paper ARQ's spec."""
    if not _PAPER_DIGEST:
        from ..workspace import default_spec_path

        _PAPER_DIGEST.append(hashlib.sha256(load_spec(default_spec_path()).canonical_json.encode()).hexdigest()[:16])
    return _PAPER_DIGEST[0]


def trial_task(spec: TrialSpec) -> dict:
    """Run one trial of a campaign (in a worker)."""
    p = spec.params
    scenario = load_scenario(p["scenario"], p.get("overrides") or {})
    proto = load_spec(p["spec"], p.get("spec_overrides"))
    draw = trial_draw(proto, spec.seed, bool(p.get("uncertain")), p.get("numbers"), p.get("spec_overrides"))
    result = run_trial(scenario, spec.seed, spec=proto, urdf_dir=p["urdf_dir"], record=bool(p.get("record")),
                       variation=p.get("variation"), draw=draw)
    out = result.as_dict()
    out["outcome"] = result.summary.outcome
    out["variation"] = p.get("variation")
    if draw is not None:
        out["draw"] = draw.as_record()
    if p.get("record"):
        out["series"] = result.series
    return out


RECORDED_TRIAL = 0
"""The trial of a campaign whose time series is kept (for the report's plots)."""


def trial_base(scenario: Scenario, overrides: dict, prototype: Prototype) -> dict:
    """The params every trial of a scenario's campaign shares: what a worker loads (the files,
    the overrides, the URDFs) and how its robot is drawn. :func:`campaign_config` holds all of
    it, so two campaigns whose stored trials would differ never share a name."""
    base = {"scenario": str(Path(scenario.source_path).resolve()), "overrides": overrides,
            "spec": str(Path(prototype.spec.source_path).resolve()), "urdf_dir": str(prototype.urdf_dir.resolve())}
    if prototype.overrides:
        base["spec_overrides"] = prototype.overrides
    if prototype.uncertain:
        base["uncertain"] = True
    return base


def campaign_trials(scenario: Scenario, overrides: dict, prototype: Prototype,
                    count: int | None = None) -> list[TrialSpec]:
    """The seeded trials of a scenario flown by a prototype: variation drawn per trial, the first
    one recorded. Refuses (one line) what could not run: URDFs missing or stale, an approach that
    would not reach its obstacle within the trial, under uncertainty a drawn robot that does not
    fit together."""
    prototype.check_built(scenario.vehicle.variant, scenario)
    n = count or scenario.trials.count
    base = trial_base(scenario, overrides, prototype)
    trials = seeded_trials(scenario.trials.seed, n, lambda i, rng: {
        **base, "record": i == RECORDED_TRIAL, "variation": draw_variation(scenario, rng)})
    if prototype.uncertain:  # every robot drawn must fit together
        check_drawn_robots(prototype.spec, [t.seed for t in trials], prototype.overrides)
    # Before any worker starts: the slowest approach must reach its obstacle within the trial.
    slowest = min((t.params["variation"] for t in trials), key=lambda v: v["speed_m_s"], default=None)
    if slowest is not None:
        t_arrival = planned_arrival_s(scenario, prototype.spec, slowest, prototype.urdf_dir)
        if t_arrival:
            check_duration(scenario, t_arrival, slowest["speed_m_s"])
    return trials


def scenario_digest(scenario: Scenario) -> str:
    """A short hash of a loaded scenario (conditions, vehicle, trials, criterion...)."""
    return hashlib.sha256(json.dumps(to_raw(scenario), sort_keys=True).encode()).hexdigest()[:16]


_CODE: list[str] = []


def code_digest() -> str:
    """A short hash of the package's source: stored trials are only reused by the same code."""
    if not _CODE:
        _CODE.append(package_sources_digest()[:16])
    return _CODE[0]


def campaign_config(scenario: Scenario, overrides: dict, prototype: Prototype) -> dict:
    """What a stored trial must have been run with to be reused on resume: every param its
    trials share (:func:`trial_base`: the files, the URDFs' folder, a candidate's numbers), which
    trial is recorded, and the hashes of the scenario, the spec's values and the code. (Not the
    trial count: trial i is the same whatever the count, so a campaign can be extended.) Under
    uncertainty, the tolerances drawn from (their hash) too. The campaign's name hashes all of it
    (:func:`campaign_name`), so whatever makes a stored trial differ makes another campaign."""
    config = {"scenario": scenario.name, "overrides": overrides, "scenario_sha": scenario_digest(scenario),
              "spec": prototype.name, "spec_sha": prototype.digest, "code": code_digest(),
              "trial": {**trial_base(scenario, overrides, prototype), "recorded": RECORDED_TRIAL}}
    if prototype.uncertain:
        config["uncertain"] = tolerance_digest(prototype.spec)
    return config


def campaign_name(stem: str, prototype: Prototype, config: dict) -> str:
    """The default name of a campaign: what it runs, the prototype, and a short hash of its
    configuration, so that the campaigns of several prototypes (or of one spec before and after
    an edit) sit side by side in one database and a rerun of the same one resumes it."""
    h = hashlib.sha256(json.dumps(config, sort_keys=True).encode()).hexdigest()[:8]
    return f"{stem}/{prototype.name}{'-uncertain' if prototype.uncertain else ''}-{h}"


def run_scenario_campaign(name: str | None, scenario: Scenario, overrides: dict, store: ResultStore,
                          prototype: Prototype, count: int | None = None, workers: int | None = None,
                          scheduler: str | None = None, progress=True, trials: list[TrialSpec] | None = None):
    """Run (or resume) the campaign of one scenario; returns ``(campaign name, summary)``.
    ``trials``: :func:`campaign_trials` of the same arguments, when the caller has built them
    already; ``name`` None: :func:`campaign_name`."""
    trials = trials if trials is not None else campaign_trials(scenario, overrides, prototype, count)
    config = campaign_config(scenario, overrides, prototype)
    name = name or campaign_name(scenario.name, prototype, config)
    return name, run_campaign(name, trials, trial_task, store, workers=workers, scheduler=scheduler,
                              progress=progress, config=config)
