"""The Hall channels' tare in the hover before the mission: a constant offset present from the start
is zeroed (no false detection) while a real push still detects; the same offset arriving after the
tare is what it would have done without one."""

from __future__ import annotations

import math

from arq_bench.onboard.tare import HallTare
from arq_bench.parts.hall import HallCalibration, tare_shift
from arq_bench.rigs.scenario import load_scenario
from arq_bench.rigs.trial import run_trial

CAL = HallCalibration((522.0, 523.0, 524.0, 891.0), (0.0, 0.0375, 0.075, 1.0))

# 30 mV on arm 1, the hit arm: 6 counts, d 0.2 on the paper ARQ's calibration (above the 0.1 threshold).
OFFSET = {"faults.kind": "offset", "faults.arm": 1, "faults.value": 0.03, "trials.duration_s": 1.5,
          "variation.yaw_deg": 0.0}


def test_the_tare_zeroes_each_channel_on_the_middle_of_its_range_rounded():
    tare = HallTare(4, 4, 0.2, CAL)
    for counts in ((528, 522, 520, None), (529, 523, 522, None), (528, 522, 521, float("nan")), (528, 523, 523, None)):
        tare.add(counts)
    # ranges 528-529, 522-523, 520-523 and no readable sample: zeros 528.5, 522.5, 521.5: shifts 7 and 1 (half
    # up), 0 (a ripple dithered about the rest count: its floored counts centre half a count below it), none
    assert tare.take() == (7, 1, 0, 0)
    assert tare.zero_counts[:3] == (528.5, 522.5, 521.5)


def test_the_middle_of_the_range_is_not_biased_by_a_window_that_misses_part_of_the_ripples_period():
    # The ripple as the 200 Hz samples alias it: 1.2 counts about 522.16, a period of 30 samples; the 40-sample
    # window holds 1.33 periods, its extra third about the trough: the mean (521.7 over whole periods) sinks
    # below 521.5 and would move the zero by a count; the range does not.
    counts = [math.floor(522.16 + 1.2 * math.sin(2 * math.pi * (k / 30 + 0.59))) for k in range(40)]
    assert tare_shift(sum(counts) / 40, 522) == -1
    tare = HallTare(1, 40, 0.2, CAL)
    for c in counts:
        tare.add((c,))
    assert tare.take() == (0,)


def test_a_reading_that_is_no_arm_at_rest_is_not_tared():
    tare = HallTare(1, 3, 0.2, CAL)
    for _ in range(3):
        tare.add((900,))  # stuck past full stroke: d 1.02
    assert tare.take() == (0,)


def test_an_offset_from_the_start_is_tared_away_and_the_hit_still_detects():
    summary = run_trial(load_scenario("passive_hit", {**OFFSET, "faults.start_s": 0.0}), seed=0, record=False).summary
    assert summary.contact_time_s is not None and summary.contact_time_s > 0.5
    assert summary.detection_time_s is not None and summary.detection_time_s > summary.contact_time_s
    assert summary.detected_by == "hall" and summary.intensity > 0.1


def test_the_same_offset_after_the_tare_is_taken_for_a_push():
    # The control: arriving at 0.3 s, after the tare (0-0.2 s), the offset reads d 0.2 in hover and is
    # detected as a collision long before the board arrives.
    summary = run_trial(load_scenario("passive_hit", {**OFFSET, "faults.start_s": 0.3}), seed=0, record=False).summary
    assert summary.detection_time_s is not None and summary.detection_time_s < 0.4
    assert summary.contact_time_s is None or summary.detection_time_s < summary.contact_time_s
