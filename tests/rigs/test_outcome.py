"""The one success criterion, on constructed trial summaries."""

from __future__ import annotations

import dataclasses
import math

import pytest

from arq_bench.rigs.kinds.drop import DropSummary
from arq_bench.rigs.outcome import OUTCOMES, HoverWatch, Limits, Outcome, TrialSummary, classify, succeeded
from arq_bench.rigs.scenario import Criterion
from arq_bench.spec import load_spec

LIMITS = Limits(stop_n=400.0, cage_n=300.0, max_tilt_deg=70.0)


def flown(**kw) -> TrialSummary:
    base = dict(rig="wall", seed=0, contact_time_s=2.0, detection_time_s=2.04, hover_again_s=2.5,
                max_tilt_deg=25.0, peak_spring_force_n=150.0, peak_stop_force_n=40.0, peak_cage_force_n=180.0)
    base.update(kw)
    return TrialSummary(**base)


def test_a_trial_that_hovers_again_with_loads_in_limits_recovered():
    assert classify(flown(), LIMITS) == "recovered" and succeeded("recovered")


def test_an_overload_wins_over_everything_and_is_named():
    s = flown(peak_cage_force_n=520.0, touched_floor=True)
    assert classify(s, LIMITS) == "overload"
    assert s.overload == "cage 520 N > 300 N"


def test_touching_the_floor_or_tilting_too_far_is_a_fall():
    assert classify(flown(touched_floor=True), LIMITS) == "fell"
    assert classify(flown(max_tilt_deg=85.0), LIMITS) == "fell"


def test_no_detection_is_undetected_even_if_it_happened_to_hover():
    assert classify(flown(detection_time_s=None), LIMITS) == "undetected"


def test_detected_but_not_hovering_again_is_stuck():
    assert classify(flown(hover_again_s=None), LIMITS) == "stuck"
    assert not succeeded("stuck")


def test_a_trial_that_never_reached_the_obstacle_is_not_a_success():
    assert classify(flown(contact_time_s=None, detection_time_s=None), LIMITS) == "no_contact"
    assert not succeeded("no_contact")


def test_a_detection_before_any_contact_is_a_false_detection_and_a_failure():
    assert classify(flown(detection_time_s=0.07, contact_time_s=None, hover_again_s=None), LIMITS) == \
        "false_detection"
    # The detector fired on the approach, before the robot touched the wall it then hit and recovered from.
    assert classify(flown(detection_time_s=1.99), LIMITS) == "false_detection"
    assert classify(flown(detection_time_s=2.0), LIMITS) == "recovered"  # (at the contact: not before it)
    assert not succeeded("false_detection")
    # An overload is still named first; the drop is judged on surviving alone.
    assert classify(flown(detection_time_s=1.0, peak_cage_force_n=520.0), LIMITS) == "overload"
    assert classify(DropSummary(rig="drop", seed=0, contact_time_s=0.6, detection_time_s=0.1), LIMITS) == \
        "survived"


def test_the_drop_succeeds_by_surviving_the_floor():
    drop = DropSummary(rig="drop", seed=0, contact_time_s=0.6, touched_floor=True)
    assert classify(drop, LIMITS) == "survived" and succeeded("survived")
    assert classify(DropSummary(rig="drop", seed=0, peak_stop_force_n=900.0), LIMITS) == "overload"


# The spec's own limits (the cage's below the hard stop's) and the scenarios' default criterion: loads
# between the two limits tell the two apart, which loads above both cannot.
SPEC = load_spec()
CRITERION = Criterion()
SPEC_LIMITS = Limits(SPEC.springs.hard_stop_load_limit_n, SPEC.contact.cage_load_limit_n, CRITERION.max_tilt_deg)
BETWEEN = 0.5 * (SPEC_LIMITS.cage_n + SPEC_LIMITS.stop_n)


def test_the_spec_cage_limit_is_below_its_hard_stop_limit():
    # (the premise of the two tests below: a load between them)
    assert SPEC_LIMITS.cage_n < BETWEEN < SPEC_LIMITS.stop_n


def test_a_hard_stop_load_between_the_cage_and_stop_limits_is_no_overload():
    s = flown(peak_stop_force_n=BETWEEN, peak_cage_force_n=0.0)
    assert classify(s, SPEC_LIMITS) == "recovered" and s.overload == ""


def test_a_cage_load_between_the_cage_and_stop_limits_is_an_overload_of_the_cage():
    s = flown(peak_stop_force_n=0.0, peak_cage_force_n=BETWEEN)
    assert classify(s, SPEC_LIMITS) == "overload"
    assert s.overload == f"cage {BETWEEN:.0f} N > {SPEC_LIMITS.cage_n:.0f} N"


@pytest.mark.parametrize("load", ["peak_stop_force_n", "peak_cage_force_n"])
def test_a_load_exactly_at_its_limit_is_no_overload_and_the_next_float_above_is(load):
    limit = SPEC_LIMITS.stop_n if load == "peak_stop_force_n" else SPEC_LIMITS.cage_n
    assert classify(flown(**{load: limit}), SPEC_LIMITS) == "recovered"
    assert classify(flown(**{load: math.nextafter(limit, math.inf)}), SPEC_LIMITS) == "overload"


def test_both_overloads_are_named_stop_first():
    stop, cage = SPEC_LIMITS.stop_n + 100.0, SPEC_LIMITS.cage_n + 80.0
    s = flown(peak_stop_force_n=stop, peak_cage_force_n=cage)
    assert classify(s, SPEC_LIMITS) == "overload"
    assert s.overload == (f"hard stop {stop:.0f} N > {SPEC_LIMITS.stop_n:.0f} N; "
                          f"cage {cage:.0f} N > {SPEC_LIMITS.cage_n:.0f} N")


def test_a_tilt_exactly_at_the_limit_is_no_fall_and_the_next_float_above_is():
    limit = SPEC_LIMITS.max_tilt_deg
    assert classify(flown(max_tilt_deg=limit), SPEC_LIMITS) == "recovered"
    assert classify(flown(max_tilt_deg=math.nextafter(limit, math.inf)), SPEC_LIMITS) == "fell"


def test_a_fall_wins_over_a_missing_contact_detection_or_hover():
    s = flown(touched_floor=True, contact_time_s=None, detection_time_s=None, hover_again_s=None)
    assert classify(s, SPEC_LIMITS) == "fell"


def test_the_drop_ignores_the_floor_and_the_tilt_but_not_its_loads():
    drop = DropSummary(rig="drop", seed=0, contact_time_s=0.6, touched_floor=True, max_tilt_deg=120.0)
    assert classify(drop, SPEC_LIMITS) == "survived"
    drop.peak_cage_force_n = BETWEEN
    assert classify(drop, SPEC_LIMITS) == "overload"


def test_only_recovered_and_survived_are_successes():
    assert [o for o in OUTCOMES if succeeded(o)] == ["recovered", "survived"]


# The hover rule, fed at 1024 Hz (binary-exact times: the hold and the time limit are compared
# to the exact step at which they are reached). Contact at 2 s, the target at the origin, 1 m up.
STEP = 1.0 / 1024.0
CONTACT_S = 2.0
TARGET = (0.0, 0.0, 1.0)
STILL = (0.0, 0.0, 0.0)


def watch() -> HoverWatch:
    return HoverWatch(CRITERION.hover_radius_m, CRITERION.hover_speed_m_s, CRITERION.hover_hold_s,
                      CRITERION.time_limit_s)


def feed(w: HoverWatch, t0: float, seconds: float, position=TARGET, velocity=STILL, target=TARGET,
         contact=CONTACT_S) -> list[float | None]:
    """Feed ``seconds`` of a constant state from ``t0``; the results of every update."""
    return [w.update(t0 + k * STEP, position, velocity, target, contact) for k in range(round(seconds / STEP))]


def test_hovering_on_the_target_counts_once_held_for_exactly_the_hold_time():
    w = watch()
    out = feed(w, 2.5, CRITERION.hover_hold_s + 2 * STEP)
    hold = round(CRITERION.hover_hold_s / STEP)
    assert out[hold - 1] is None  # held one step short of the hold time
    assert out[hold] == pytest.approx(0.5, abs=0.0)  # hover began 0.5 s after the contact
    assert out[-1] == 0.5


def test_hovering_exactly_at_the_radius_does_not_count_and_just_inside_does():
    r = CRITERION.hover_radius_m
    at = (TARGET[0] + r, TARGET[1], TARGET[2])
    assert math.dist(at, TARGET) == r
    assert feed(watch(), 2.5, 3.0, position=at)[-1] is None
    inside = (TARGET[0] + math.nextafter(r, 0.0), TARGET[1], TARGET[2])
    assert feed(watch(), 2.5, 3.0, position=inside)[-1] == 0.5


def test_hovering_four_radii_away_does_not_count():
    far = (TARGET[0] + 4 * CRITERION.hover_radius_m * 0.99, TARGET[1], TARGET[2])
    assert feed(watch(), 2.5, 3.0, position=far)[-1] is None


def test_moving_exactly_at_the_hover_speed_does_not_count_and_just_under_does():
    v = CRITERION.hover_speed_m_s
    assert feed(watch(), 2.5, 3.0, velocity=(0.0, v, 0.0))[-1] is None
    assert feed(watch(), 2.5, 3.0, velocity=(0.0, math.nextafter(v, 0.0), 0.0))[-1] == 0.5


def test_the_speed_is_the_norm_of_the_velocity_not_one_component():
    v = CRITERION.hover_speed_m_s * 0.8  # each component under the limit, the norm over it
    assert math.hypot(v, v, 0.0) > CRITERION.hover_speed_m_s
    assert feed(watch(), 2.5, 3.0, velocity=(v, v, 0.0))[-1] is None


def test_a_hover_that_begins_exactly_at_the_time_limit_counts_and_one_step_later_does_not():
    begin = CONTACT_S + CRITERION.time_limit_s
    assert feed(watch(), begin, 2.0)[-1] == CRITERION.time_limit_s
    late = watch()
    feed(late, begin - 1.0, 1.0 + STEP, position=(5.0, 0.0, 1.0))  # away until one step past the limit
    assert feed(late, begin + STEP, 2.0)[-1] is None


def test_a_hover_that_begins_in_time_counts_even_though_its_hold_ends_after_the_limit():
    begin = CONTACT_S + CRITERION.time_limit_s - 0.5
    assert feed(watch(), begin, 2.0)[-1] == CRITERION.time_limit_s - 0.5


def test_leaving_the_radius_for_one_read_restarts_the_count():
    w = watch()
    feed(w, 2.5, 0.75)
    assert w.update(3.25, (1.0, 0.0, 1.0), STILL, TARGET, CONTACT_S) is None
    assert feed(w, 3.25 + STEP, 0.9)[-1] is None  # 1.65 s since 2.5, but only 0.9 s unbroken
    assert feed(w, 3.25 + STEP + 0.9, 0.2)[-1] == 1.25 + STEP


def test_a_new_recovery_target_restarts_the_count_even_at_the_same_place():
    w = watch()
    feed(w, 2.5, 0.75)
    again = (TARGET[0], TARGET[1], TARGET[2])  # a new plan: a new object
    assert again is not TARGET
    assert feed(w, 3.25, 0.9, target=again)[-1] is None
    assert feed(w, 4.15, 0.2, target=again)[-1] == 1.25


def test_no_target_or_no_contact_never_counts():
    assert feed(watch(), 2.5, 3.0, target=None)[-1] is None
    assert feed(watch(), 2.5, 3.0, contact=None)[-1] is None


def test_once_hovering_again_the_result_stays_when_the_robot_leaves():
    w = watch()
    feed(w, 2.5, 1.5)
    assert w.update(4.0, (3.0, 0.0, 1.0), (2.0, 0.0, 0.0), TARGET, CONTACT_S) == 0.5
    assert w.hover_again_s == 0.5


def test_a_summary_as_a_dict_holds_every_figure():
    s = flown(max_d=[0.5, 0.1, 0.0, 0.0])
    d = s.as_dict()
    assert d["rig"] == "wall" and d["max_d"] == [0.5, 0.1, 0.0, 0.0] and d["hover_again_s"] == 2.5
    assert set(d) == {f.name for f in dataclasses.fields(TrialSummary)}


def test_a_rigs_own_figures_are_in_its_summarys_dict_and_not_in_the_common_one():
    drop = DropSummary(rig="drop", seed=0, first_contact_part="cage 1").as_dict()
    assert drop["first_contact_part"] == "cage 1" and set(flown().as_dict()) < set(drop)
    assert "first_contact_part" not in flown().as_dict()


def test_the_outcome_is_its_string_in_comparisons_json_and_text():
    import json

    assert Outcome.RECOVERED == "recovered" and json.dumps({"o": Outcome.ERROR}) == '{"o": "error"}'
    assert f"{Outcome.NO_CONTACT}" == "no_contact" and Outcome.ERROR not in OUTCOMES


def test_a_collision_missed_before_a_fall_is_undetected_not_fell():
    from arq_bench.rigs.outcome import Limits, TrialSummary, classify

    limits = Limits(stop_n=900.0, cage_n=520.0, max_tilt_deg=70.0)
    missed = TrialSummary(rig="pole", seed=0, contact_time_s=5.0, touched_floor=True, floor_time_s=6.0,
                          contact_intensity=0.04)
    assert classify(missed, limits) == "undetected"
    detected = TrialSummary(rig="pole", seed=0, contact_time_s=5.0, detection_time_s=5.04, touched_floor=True)
    assert classify(detected, limits) == "fell"
    tipped = TrialSummary(rig="pole", seed=0, contact_time_s=5.0, max_tilt_deg=80.0)
    assert classify(tipped, limits) == "undetected"
    before_contact = TrialSummary(rig="pole", seed=0, touched_floor=True)
    assert classify(before_contact, limits) == "fell"
