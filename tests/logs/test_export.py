"""Trials out as logs: a short recorded trial (a wall collision at 1.7 s, 2.5 s long) exported as a
PX4 ULog and as a ROS 2 MCAP bag and read back with the formats' own libraries (pyulog's ``ULog``,
rosbags' ``Reader`` and typestore) gives the trial's recording: times to the format's resolution
(1 µs in the ULog, 1 ns in the bag, both from t = 0 at ``BOOT_OFFSET_S``), values to float32 where
the format stores float32 (every ULog float, the bag's ``Float32MultiArray`` and the Hall
message's d), exactly where it stores float64 (the bag's standard messages) or integers (the Hall
counts); PX4's topics and fields, PX4's frames (NED, FRD) in the ULog and ROS's (ENU, FLU) in the
bag; recording changes none of a trial's numbers; ``--export`` to a path that cannot be written
is one line and exit 2, before anything runs."""

from __future__ import annotations

import math

import numpy as np
import pytest
from logdata import PX4_LOGS
from pyulog import ULog
from rosbags.rosbag2 import Reader

from arq_bench.cli import main
from arq_bench.logs.export import (
    BOOT_OFFSET_S,
    COLLISION_MSGTYPE,
    HALL_MSGTYPE,
    typestore,
    write_bag,
    write_ulog,
)
from arq_bench.rigs.record import Recorder
from arq_bench.rigs.scenario import load_scenario
from arq_bench.rigs.trial import run_trial

SHORT = {"trials.duration_s": 2.5}
REAL_PX4_LOG = PX4_LOGS / "sample.ulg"
"""A real PX4 log (PX4's ULog library's test data, copied into tests/data/px4-logs)."""


@pytest.fixture(scope="module")
def trial():
    return run_trial(load_scenario("wall_one_arm", SHORT), 7, record=False, recorder=Recorder())


@pytest.fixture(scope="module")
def ulog(trial, tmp_path_factory):
    path = write_ulog(trial.recording, tmp_path_factory.mktemp("ulog") / "trial.ulg")
    return ULog(str(path))


@pytest.fixture(scope="module")
def bag(trial, tmp_path_factory):
    path = write_bag(trial.recording, tmp_path_factory.mktemp("bag") / "trial")
    ts = typestore()
    topics: dict[str, list] = {}
    with Reader(path) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        for conn, t_ns, raw in reader.messages():
            topics.setdefault(conn.topic, []).append((t_ns, ts.deserialize_cdr(raw, conn.msgtype)))
    return path, types, topics


def _us(t):
    return np.round((np.asarray(t) + BOOT_OFFSET_S) * 1e6).astype(np.uint64)


def _f32(x):
    return np.asarray(x, dtype=np.float64).astype(np.float32)


def test_recording_changes_none_of_the_trials_numbers(trial):
    plain = run_trial(load_scenario("wall_one_arm", SHORT), 7, record=False)
    assert plain.summary.as_dict() == trial.summary.as_dict()
    assert trial.summary.detection_time_s is not None  # (the short trial has its collision)


def test_the_recording_keeps_each_sensor_at_its_rate(trial):
    rec = trial.recording
    imu_t = np.array([r[0] for r in rec.imu])
    hall_t = np.array([h[1] for h in rec.hall])
    assert np.allclose(np.diff(imu_t), rec.imu_period_s)
    assert np.allclose(np.diff(hall_t), 1 / 200.0)  # the Hall chain's 200 Hz, sample to sample
    assert len(rec.local_position) == pytest.approx(2.5 * 30, abs=2)  # PX4's local position at 30 Hz
    # the arms' true compression at the Hall readings: the peak the trial's summary measured at every step
    peak = max(max(r[1:]) for r in rec.arms)
    assert peak == pytest.approx(max(trial.summary.max_compression_m), rel=0.05)


def test_the_ulog_has_px4s_sensor_combined_fields_and_types_as_a_real_px4_log():
    real = ULog(str(REAL_PX4_LOG), ["sensor_combined"]).message_formats["sensor_combined"].fields
    from arq_bench.logs.export import ulog_of
    from arq_bench.rigs.record import Recording

    ours = ulog_of(Recording(imu=[(0.0, 0, 0, 9.8, 0, 0, 0)], imu_period_s=0.002)).message_formats
    assert ours["sensor_combined"].fields == real


def test_the_ulog_reads_back_as_the_recording_in_px4s_frames(trial, ulog):
    rec = trial.recording
    imu = np.array(rec.imu)
    sc = ulog.get_dataset("sensor_combined").data
    assert np.array_equal(sc["timestamp"], _us(imu[:, 0]))
    # FLU to FRD: x, -y, -z; at rest the accelerometer reads -g along FRD's z
    for i, sign in enumerate((1, -1, -1)):
        assert np.array_equal(sc[f"accelerometer_m_s2[{i}]"], _f32(sign * imu[:, 1 + i]))
        assert np.array_equal(sc[f"gyro_rad[{i}]"], _f32(sign * imu[:, 4 + i]))
    assert sc["accelerometer_m_s2[2]"][0] == pytest.approx(-9.8, abs=0.3)
    lp = np.array(rec.local_position)
    vlp = ulog.get_dataset("vehicle_local_position").data
    assert np.array_equal(vlp["timestamp"], _us(lp[:, 0]))
    # ENU to NED: north = y, east = x, down = -z
    assert np.array_equal(vlp["x"], _f32(lp[:, 2]))
    assert np.array_equal(vlp["y"], _f32(lp[:, 1]))
    assert np.array_equal(vlp["z"], _f32(-lp[:, 3]))
    assert np.array_equal(vlp["vx"], _f32(lp[:, 5]))
    motors = np.array(rec.motors)
    am = ulog.get_dataset("actuator_motors").data
    for i in range(4):
        assert np.array_equal(am[f"control[{i}]"], _f32(motors[:, 1 + i]))
    assert np.all(np.isnan(am["control[4]"]))


def test_the_ulog_heading_is_px4s(trial, ulog):
    """The body-to-NED quaternion: PX4's yaw is π/2 minus the bench's (ENU, counter-clockwise from east)."""
    att = ulog.get_dataset("vehicle_attitude_groundtruth").data
    w, x, y, z = (att[f"q[{i}]"].astype(float) for i in range(4))
    yaw_ned = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    truth = np.array(trial.recording.truth)
    qw, qx, qy, qz = truth[:, 7:11].T
    yaw_enu = np.arctan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
    err = np.remainder(yaw_ned - (math.pi / 2 - yaw_enu) + math.pi, 2 * math.pi) - math.pi
    assert np.max(np.abs(err)) < 1e-5
    tilt_bench = np.degrees(np.arccos(1 - 2 * (qx ** 2 + qy ** 2)))
    tilt_px4 = np.degrees(np.arccos(1 - 2 * (x ** 2 + y ** 2)))
    assert np.max(np.abs(tilt_px4 - tilt_bench)) < 1e-3  # (FRD's z is FLU's flipped: the same tilt)


def test_the_ulog_has_the_hall_channels_the_supervisor_and_the_collision(trial, ulog):
    rec = trial.recording
    hall = ulog.get_dataset("arq_hall").data
    assert np.array_equal(hall["timestamp"], _us([h[0] for h in rec.hall]))
    assert np.array_equal(hall["timestamp_sample"], _us([h[1] for h in rec.hall]))
    for i in range(4):
        assert np.array_equal(hall[f"counts[{i}]"], [h[2][i] for h in rec.hall])
        assert np.array_equal(hall[f"d[{i}]"], _f32([h[3][i] for h in rec.hall]))
    modes = ulog.get_dataset("arq_supervisor").data["mode"]
    names = dict(p.split(":") for p in ulog.msg_info_dict["arq_supervisor_modes"].split(","))
    assert [names[str(m)] for m in modes] == [m[1] for m in rec.modes]
    (t_detect, t_peak, intensity, direction, source), = rec.events
    coll = ulog.get_dataset("arq_collision").data
    assert coll["timestamp"][0] == _us(t_detect) and coll["intensity"][0] == _f32(intensity)
    assert t_detect == trial.summary.detection_time_s
    logged = [m for m in ulog.logged_messages if "collision" in m.message]
    assert len(logged) == 1 and logged[0].timestamp == _us(t_detect)
    assert ulog.get_dataset("vehicle_status").data["arming_state"][0] == 2  # armed


def test_the_bag_reads_back_as_the_recording_with_ros_message_types(trial, bag):
    path, types, topics = bag
    assert types["/arq/imu"] == "sensor_msgs/msg/Imu"
    assert types["/arq/local_position/pose"] == "geometry_msgs/msg/PoseStamped"
    assert types["/arq/ground_truth/odom"] == "nav_msgs/msg/Odometry"
    assert types["/arq/hall"] == HALL_MSGTYPE and types["/arq/collision"] == COLLISION_MSGTYPE
    rec = trial.recording
    imu = topics["/arq/imu"]
    assert [t for t, _ in imu] == [round((r[0] + BOOT_OFFSET_S) * 1e9) for r in rec.imu]
    for (t_ns, msg), r in zip(imu, rec.imu):  # float64, FLU: exactly the bench's
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        assert stamp == t_ns
        a, w = msg.linear_acceleration, msg.angular_velocity
        assert (a.x, a.y, a.z, w.x, w.y, w.z) == r[1:]
        assert msg.orientation_covariance[0] == -1.0
    pose = topics["/arq/local_position/pose"]
    assert [(m.pose.position.x, m.pose.position.y, m.pose.position.z) for _, m in pose] == \
        [r[1:4] for r in rec.local_position]
    odom = topics["/arq/ground_truth/odom"]
    assert [m.pose.pose.position.z for _, m in odom] == [r[3] for r in rec.truth]
    # the twist in base_link: a level robot flying along +x of the world at yaw ψ has body v = R^T v
    _, m0 = odom[0]
    r0 = rec.truth[0]
    yaw = 2 * math.atan2(r0[10], r0[7])
    assert m0.twist.twist.linear.x == pytest.approx(math.cos(yaw) * r0[4] + math.sin(yaw) * r0[5], abs=1e-6)
    hall = topics["/arq/hall"]
    assert [list(m.counts) for _, m in hall] == [list(h[2]) for h in rec.hall]
    assert np.array_equal(np.array([m.d for _, m in hall]), _f32([h[3] for h in rec.hall]))
    (t_ns, coll), = topics["/arq/collision"]
    assert t_ns == round((rec.events[0][0] + BOOT_OFFSET_S) * 1e9) and coll.source == "hall"
    assert [m.data for _, m in topics["/arq/supervisor/mode"]] == [m[1] for m in rec.modes]


def test_the_bag_is_one_mcap_file_an_mcap_reader_opens(trial, bag):
    path, types, topics = bag
    (mcap_file,) = path.glob("*.mcap")
    try:
        from mcap.reader import make_reader
    except ImportError:  # (not installed with rosbags: its own MCAP reader, on the file alone)
        from rosbags.rosbag2.storage_mcap import McapReader  # noqa: F401
        with Reader(path) as reader:
            assert {c.topic for c in reader.connections} == set(types)
        assert mcap_file.read_bytes()[:8] == b"\x89MCAP0\r\n"
        return
    with open(mcap_file, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert {ch.topic for ch in summary.channels.values()} == set(types)
        assert {s.name for s in summary.schemas.values()} >= {HALL_MSGTYPE, "sensor_msgs/msg/Imu"}


def test_export_to_a_path_that_cannot_be_written_is_one_line_and_exit_2(tmp_path, capsys):
    ws = tmp_path / "ws"
    assert main(["init", str(ws)]) == 0
    capsys.readouterr()
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    status = main(["rig", "run", "wall_one_arm", "--project", str(ws), "--trials", "1", "--workers", "1",
                   "--no-progress", "--db", str(tmp_path / "r.sqlite"), "--export", "ulog", str(blocker / "logs")])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1 and "--export" in err[0]
    assert not (tmp_path / "r.sqlite").exists()  # refused before anything ran
    assert blocker.read_text() == "not a folder"
