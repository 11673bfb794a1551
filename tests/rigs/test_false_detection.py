"""A drawn robot is a built one: when only its Hall chain's rest-reading margin fails (the design check
of issue 20, which refuses the nominal spec), it is flown, and its trial records what its detector
does; a detection before any contact is the outcome ``false_detection``, a failure."""

from __future__ import annotations

import pytest

from arq_bench.rigs.outcome import Outcome, succeeded
from arq_bench.rigs.run import Prototype, campaign_trials, fly
from arq_bench.rigs.scenario import load_scenario
from arq_bench.rigs.trial import run_trial
from arq_bench.spec import SpecError, load_spec
from arq_bench.studies.envelope import limiting_quantity
from arq_bench.uncertainty import Draw
from arq_bench.workspace import urdf_dir_for

SEED = 4303219638442704519
"""Trial 0017 of ``rig run wall_one_arm --uncertain`` in a fresh workspace: arms 1 and 2 of its robot
are over the rest-reading margin (d 0.115 and more, the rest at its worst within its count)."""


def test_a_campaign_of_a_hundred_with_a_robot_over_the_rest_margin_is_not_refused_and_that_robot_flies(
        paper_workspace):
    spec = load_spec(paper_workspace / "cad" / "arq.toml")
    proto = Prototype(spec, urdf_dir_for(spec.source_path), uncertain=True)
    trials = campaign_trials(load_scenario("wall_one_arm"), {}, proto, 100)  # (it refused on SEED)
    trial = next(t for t in trials if t.seed == SEED)
    result, draw = fly(trial)
    with pytest.raises(SpecError, match="not below detection.threshold"):
        load_spec(spec.source_path, {**{k: list(v) if isinstance(v, tuple) else v for k, v in draw.values.items()},
                                     **draw.arm_values[0]})
    s = result.summary
    # What happens physically: the margin is the design's worst case (the rest anywhere within its
    # count, the noise at its sigmas); this robot's detector does not fire at rest, but at the wall.
    assert s.contact_time_s is not None and s.detection_time_s > s.contact_time_s
    assert s.outcome != Outcome.FALSE_DETECTION and s.detected_by == "hall"


def test_a_robot_whose_detector_fires_at_rest_is_flown_and_its_trial_is_a_false_detection():
    spec = load_spec()
    weak = Draw(spec, {"hall.sensitivity_v_per_t": 3.0})  # d 0.225 at rest after the tare, as designed
    with pytest.raises(SpecError, match="not below detection.threshold"):
        load_spec(overrides={"hall.sensitivity_v_per_t": 3.0})
    s = run_trial(load_scenario("wall_one_arm"), 0, spec=spec, record=False, draw=weak).summary
    assert s.detection_time_s is not None and s.detected_by == "hall"
    assert s.contact_time_s is None or s.detection_time_s < s.contact_time_s
    assert s.outcome == Outcome.FALSE_DETECTION and not succeeded(s.outcome)
    assert limiting_quantity(s.outcome, s.as_dict(), {"max_tilt_deg": 70.0}) == "false detection"
