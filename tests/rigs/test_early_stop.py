"""A trial ends when its outcome is settled: on every row of the validation set (its first
:data:`TRIALS_PER_ROW` campaign trials, their seeds and variations as the campaign draws them),
every outcome (and the figures the report reads) is what the full-length trial gives."""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor

from arq_bench.report.validate import ROWS
from arq_bench.rigs.run import Prototype, campaign_trials
from arq_bench.rigs.scenario import load_scenario
from arq_bench.rigs.trial import run_trial
from arq_bench.workspace import packaged

FIGURES = ("outcome", "contact_time_s", "intensity", "direction_deg", "full_stop_after_contact_s", "hover_again_s",
           "detection_time_s", "contact_speed_m_s", "first_impact_cage_force_n", "vehicle_speed_after_hit_m_s",
           "first_contact_part", "first_impact_peak_acc_m_s2", "body_touchdown_speed_m_s", "end_tilt_deg")
"""What the report reads of a trial that an early stop must not change."""
TRIALS_PER_ROW = 3
"""Trials of each row flown both ways (all 65 of the set took 100 s of CI's 20 minutes; three of
every row keep every rig, detector, fault and variant)."""


def _both(args):
    scenario, overrides, seed, variation = args
    s = load_scenario(scenario, overrides)
    full = run_trial(s, seed, record=False, variation=variation, stop_when_decided=False).summary
    early = run_trial(s, seed, record=False, variation=variation).summary
    return full, early


def test_stopping_when_decided_changes_no_outcome_of_the_validation_set():
    ws = packaged()
    proto = Prototype.of(ws)
    jobs = []
    for row in ROWS:
        s = load_scenario(row.scenario, row.overrides, ws)
        jobs += [(row.name, (row.scenario, row.overrides, t.seed, t.params["variation"]))
                 for t in campaign_trials(s, row.overrides, proto, TRIALS_PER_ROW)]
    with ProcessPoolExecutor(2) as pool:
        pairs = list(pool.map(_both, [j for _, j in jobs]))
    shorter = 0
    for (name, _), (full, early) in zip(jobs, pairs):
        for f in FIGURES:
            assert getattr(early, f, None) == getattr(full, f, None), f"{name} seed {early.seed}: {f}"  # (drop-only)
        assert early.end_time_s <= full.end_time_s
        shorter += early.end_time_s < full.end_time_s - 1.0
    assert len(pairs) == TRIALS_PER_ROW * len(ROWS) and shorter > len(pairs) / 2  # most stop well before their duration
