"""The cage contact's calibration from a log's collision (arq_bench/logs/cage_fit.py): a wall trial of
a robot whose cage is not the spec's (a stiffer contact, less damping), exported as a ULog and
calibrated against the spec, gives back the cage's numbers and the absorber's within the tolerance
``--write`` would write (TOLERANCE_SIGMAS of the stated uncertainty)."""

from __future__ import annotations

import pytest

from arq_bench.logs.cage_fit import CAGE_FIELDS, calibrate_collision
from arq_bench.logs.export import write_ulog
from arq_bench.logs.identify import TOLERANCE_SIGMAS, calibrate
from arq_bench.logs.read import read_log
from arq_bench.rigs.record import Recorder
from arq_bench.rigs.scenario import load_scenario
from arq_bench.rigs.trial import run_trial
from arq_bench.spec import load_spec

OTHER_CAGE = {"contact.cage_contact_factor": 0.004, "contact.damping_n_s_m": 10.0}
"""The flown robot's cage: 57 % stiffer than the paper ARQ's calibrated contact (0.00255), two thirds of its damping."""


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    flown = load_spec(None, OTHER_CAGE)
    result = run_trial(load_scenario("wall_one_arm", {"trials.duration_s": 2.5}), seed=7, spec=flown,
                       recorder=Recorder())
    path = write_ulog(result.recording, tmp_path_factory.mktemp("cage") / "wall.ulg")
    log, spec = read_log(path), load_spec()
    (cal,) = calibrate(log, spec, event=1)
    return cal, *calibrate_collision(log, cal, spec), flown


def _within(n, truth):
    return abs(n.value - truth) <= TOLERANCE_SIGMAS * n.uncertainty


def test_the_cage_of_the_robot_that_flew_the_log_is_recovered(fitted):
    """Both numbers within their stated uncertainty; the contact factor also told from the spec's
    (its start). The damping is not, from this one collision: its interval (about +-3 N s/m) carries the
    absorber's uncertainty in series, which a one-count change of the exported Hall trace made 1.9
    times as large (10.6 +- 1.6 on the 0.1 m wall at 5b0cfdc, 10.3 +- 3.0 on the 1 m one, whose trials
    agree to 1e-11): from one log the damping is measured, and told from the spec's 15 only at 1.6 of
    its sds."""
    _, cal, fit, flown = fitted
    for field, key in zip(CAGE_FIELDS, ("cage_contact_factor", "contact_damping_n_s_m")):
        n = cal.get(key)
        assert n.field == field
        truth = OTHER_CAGE[field]
        assert _within(n, truth), (field, n.value, n.uncertainty, truth)
    factor = cal.get("cage_contact_factor")
    # it says something: the spec's own value (the start) lies outside it
    assert abs(factor.spec_value - OTHER_CAGE[CAGE_FIELDS[0]]) > TOLERANCE_SIGMAS * factor.uncertainty
    damping = cal.get("contact_damping_n_s_m")
    assert abs(damping.spec_value - damping.value) > damping.uncertainty  # (beyond one sd of it, not two)
    assert fit.trials < 60


def test_the_absorber_refitted_with_the_calibrated_cage_is_the_robots(fitted):
    first, cal, _, flown = fitted
    k = cal.get("stiffness_n_m")
    assert _within(k, flown.springs.stiffness_n_m), (k.value, k.uncertainty)
    assert _within(cal.get("damping_n_s_m"), flown.springs.damping_n_s_m)
    # the first fit, with the spec's cage in series, was not: the cage and the absorber are fitted in turn
    k0 = first.get("stiffness_n_m")
    assert not _within(k0, flown.springs.stiffness_n_m), (k0.value, k0.uncertainty)
