"""The IMU baseline: an acceleration-jump threshold over a short window."""

from __future__ import annotations

import math

import numpy as np
import pytest

from arq_bench.onboard import ImuCollisionDetector, ImuSample, default_params

PARAMS = default_params()
RATE = 1000.0
WINDOW = round(PARAMS.detection.imu_window_s * RATE)
THR = PARAMS.detection.imu_threshold_m_s2


def feed(det, accel_rows):
    fired, events = None, []
    for j, a in enumerate(accel_rows):
        ev = det.update(ImuSample(j / RATE, tuple(float(v) for v in a), (0.0, 0.0, 0.0)))
        if ev is not None:
            events.append(ev)
            fired = j if fired is None else fired
    return fired, events


def test_jump_above_the_threshold_flags_on_that_sample_opposite_the_push():
    rows = np.tile([0.0, 0.0, 9.81], (100, 1))
    rows[50:, 0] = -1.5 * THR  # wall ahead: the vehicle decelerates along -x
    fired, events = feed(ImuCollisionDetector.from_params(PARAMS, RATE), rows)
    assert fired == 50
    assert events[0].direction_rad == pytest.approx(0.0)  # the obstacle is straight ahead
    assert events[0].intensity == PARAMS.detection.imu_intensity
    assert events[0].source == "imu"


def test_jump_just_under_the_threshold_does_not_flag():
    rows = np.tile([0.0, 0.0, 9.81], (100, 1))
    rows[50:, 1] = 0.99 * THR
    fired, _ = feed(ImuCollisionDetector.from_params(PARAMS, RATE), rows)
    assert fired is None


def test_slow_manoeuvre_never_flags():
    # 3 m/s² ramped over 0.3 s: a hard manoeuvre, a small jump within any 10 ms window.
    t = np.arange(1000) / RATE
    ax = 3.0 * np.clip((t - 0.2) / 0.3, 0, 1)
    rows = np.column_stack([ax, np.zeros_like(t), np.full_like(t, 9.81)])
    fired, _ = feed(ImuCollisionDetector.from_params(PARAMS, RATE), rows)
    assert fired is None


def test_non_finite_sample_is_dropped_and_reported():
    det = ImuCollisionDetector.from_params(PARAMS, RATE)
    rows = np.tile([0.0, 0.0, 9.81], (30, 1))
    rows[20, 0] = math.nan
    fired, _ = feed(det, rows[:21])
    assert fired is None and "non-finite" in det.status.invalid[0][1]
    fired, _ = feed(det, rows[21:])
    assert fired is None and det.status.invalid == ()
