"""Round trip through the bench's own reader: a short recorded wall trial exported as a PX4 ULog
and as a ROS 2 MCAP bag, read back with :func:`arq_bench.logs.read.read_log` and the default
mapping (nothing configured), gives the trial's own recording in the bench's frames (the IMU's
specific force and rates, the local position, the Hall channels' d), to the float32 the ULog stores,
and :func:`~arq_bench.logs.events.find_events` finds the trial's collision: at the contact time
the trial measured (within the 20 ms a collision takes to show in the IMU and the Hall channels at
their rates), with the approach speed the trial measured at contact."""

from __future__ import annotations

import numpy as np
import pytest

from arq_bench.logs.events import find_events
from arq_bench.logs.export import write_bag, write_ulog
from arq_bench.logs.mapping import resolve
from arq_bench.logs.read import read_log
from arq_bench.rigs.record import Recorder
from arq_bench.rigs.scenario import load_scenario
from arq_bench.rigs.trial import run_trial


@pytest.fixture(scope="module")
def trial():
    return run_trial(load_scenario("wall_one_arm", {"trials.duration_s": 2.5}), 11, record=False,
                     recorder=Recorder())


@pytest.fixture(scope="module", params=["ulog", "mcap"])
def log(request, trial, tmp_path_factory):
    folder = tmp_path_factory.mktemp(request.param)
    path = (write_ulog(trial.recording, folder / "trial.ulg") if request.param == "ulog"
            else write_bag(trial.recording, folder / "trial"))
    return request.param, read_log(path)


def test_the_default_mapping_reads_back_the_recorded_imu_position_and_hall(trial, log):
    """Times on the log's own clock (the reader starts it at the log's first message: the trial's
    first IMU sample at t = 0). The ULog's position is PX4's local position estimate as the
    companion computer got it; the bag carries the estimate as a PoseStamped (the motion capture's
    type, so mapped as ``mocap``) and the true state as an Odometry, which the default mapping
    takes as the position (a ``nav_msgs/msg/Odometry`` is the position source by type)."""
    fmt, read = log
    rec = trial.recording
    ch = resolve(read)
    imu = np.array(rec.imu)
    got = ch["imu"]
    np.testing.assert_allclose(got.t, imu[:, 0], atol=1e-6)
    np.testing.assert_allclose(got.values["accel"], imu[:, 1:4], rtol=1e-6, atol=1e-5)
    np.testing.assert_allclose(got.values["gyro"], imu[:, 4:7], rtol=1e-6, atol=1e-6)
    lp = np.array(rec.local_position)
    estimate = ch["position"] if fmt == "ulog" else ch["mocap"]
    np.testing.assert_allclose(estimate.t, lp[:, 0], atol=1e-6)
    np.testing.assert_allclose(estimate.values["position"], lp[:, 1:4], rtol=1e-6, atol=1e-5)
    if fmt == "ulog":
        np.testing.assert_allclose(estimate.values["velocity"], lp[:, 4:7], rtol=1e-6, atol=1e-5)
    else:
        truth = np.array(rec.truth)
        np.testing.assert_allclose(ch["position"].t, truth[:, 0], atol=1e-6)
        np.testing.assert_allclose(ch["position"].values["position"], truth[:, 1:4], rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(ch["position"].values["velocity"], truth[:, 4:7], rtol=1e-9, atol=1e-9)
    d = np.array([h[3] for h in rec.hall], dtype=float)
    np.testing.assert_allclose(ch["hall"].values["compression"], d, rtol=1e-6, atol=1e-6)


def test_the_events_of_the_exported_trial_hold_its_collision(trial, log):
    _, read = log
    s = trial.summary
    assert s.contact_time_s is not None
    collisions = [e for e in find_events(read) if e.kind == "collision"]
    assert collisions, "no collision found in the exported trial"
    first = collisions[0]
    assert first.t_s == pytest.approx(s.contact_time_s, abs=0.02)
    assert first.approach_speed_m_s == pytest.approx(s.contact_speed_m_s, rel=0.1)
