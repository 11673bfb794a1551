"""Reading real PX4 logs and written ROS 2 bags and CSV into one Log."""

from __future__ import annotations

import hashlib

import logdata as synthetic
import numpy as np
import pytest
from logdata import PX4_LOGS

from arq_bench.errors import ArqError
from arq_bench.logs.read import read_log


def test_the_copied_px4_logs_match_their_checksums_and_licence():
    lines = (PX4_LOGS / "SHA256SUMS").read_text().split("\n")
    pinned = dict(reversed(line.split()) for line in lines if line.strip())
    assert set(pinned) == {p.name for p in PX4_LOGS.glob("*.ulg")}
    for name, digest in pinned.items():
        assert hashlib.sha256((PX4_LOGS / name).read_bytes()).hexdigest() == digest, name
    assert "Redistribution and use in source and binary forms" in (PX4_LOGS / "LICENSE.md").read_text()


@pytest.mark.parametrize(("fixture", "rate"), [("px4_sample", 247.8), ("px4_events", 250.0)])
def test_sensor_combined_is_read_at_its_real_rate(request, fixture, rate):
    log = read_log(request.getfixturevalue(fixture))
    imu = log.topic("sensor_combined")
    assert log.format == "ulog"
    assert imu.rate_hz == pytest.approx(rate, abs=0.5)
    assert {"accelerometer_m_s2[2]", "gyro_rad[0]"} <= set(imu.fields)
    assert np.all(np.diff(imu.t) >= 0)


def test_ulog_instances_and_time_since_the_log_start(px4_events):
    log = read_log(px4_events)
    assert log.find("sensor_baro", 1) is not None and log.find("sensor_baro", 0) is not None
    lo, hi = log.span_s
    assert -1.0 < lo <= 0.0 and hi == pytest.approx(31.1, abs=0.1)  # the README's 31 s


@pytest.mark.parametrize("kind", ["csv", "sqlite3", "mcap", "ros1"])
def test_written_logs_read_back_with_their_types_rates_and_values(collision_logs, kind):
    log = read_log(collision_logs[kind])
    if kind == "csv":
        topic = log.topic("csv")
        assert topic.rate_hz == pytest.approx(500.0)
        accel = topic.fields["accel_x"]
    else:
        assert log.format == ("rosbag1" if kind == "ros1" else "rosbag2")
        types = {t.name: t.type for t in log.topics}
        assert types == {"/robot/imu": "sensor_msgs/msg/Imu", "/vicon/robot/pose": "geometry_msgs/msg/PoseStamped",
                         "/ft_sensor/wrench": "geometry_msgs/msg/WrenchStamped"}
        assert log.topic("/vicon/robot/pose").rate_hz == pytest.approx(100.0)
        topic = log.topic("/robot/imu")
        accel = topic.fields["linear_acceleration.x"]
        # the header stamps are the clock, not the 3 ms later record times
        assert log.origin_s == pytest.approx(synthetic.EPOCH, abs=1e-6)
    t_imu, want, *_ = synthetic.series()
    assert np.allclose(topic.t, t_imu, atol=1e-6)
    assert np.allclose(accel, want[:, 0], atol=1e-5)


def test_a_bare_mcap_or_db3_file_reads_like_its_bag_folder(collision_logs, tmp_path):
    for kind, suffix in (("mcap", ".mcap"), ("sqlite3", ".db3")):
        (tmp_path / f"x{suffix}").write_bytes(next(collision_logs[kind].glob(f"*{suffix}")).read_bytes())
        assert {t.name for t in read_log(tmp_path / f"x{suffix}").topics} == \
               {t.name for t in read_log(collision_logs[kind]).topics}


def test_a_ulog_cut_inside_its_data_is_read_to_its_last_whole_message(px4_events, tmp_path):
    full = read_log(px4_events)
    cut = tmp_path / "cut.ulg"
    cut.write_bytes(px4_events.read_bytes()[:900_001])
    log = read_log(cut)
    assert any(n.startswith("truncated") for n in log.notes)
    imu = log.topic("sensor_combined")
    n = imu.count
    assert 0.4 * full.topic("sensor_combined").count < n < full.topic("sensor_combined").count
    assert np.array_equal(imu.fields["accelerometer_m_s2[2]"], full.topic("sensor_combined").fields[
        "accelerometer_m_s2[2]"][:n])
    assert not any(n.startswith("truncated") for n in full.notes)


def test_a_ulog_cut_in_its_definitions_is_refused(px4_events, tmp_path):
    cut = tmp_path / "cut.ulg"
    cut.write_bytes(px4_events.read_bytes()[:20_000])
    with pytest.raises(ArqError, match=r"cut\.ulg: a ULog with no data to read \(cut in its header"):
        read_log(cut)


def test_a_camera_topic_is_listed_with_its_rate_but_never_unpacked(tmp_path):
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    Image, Header, Time = (ts.types[n] for n in ("sensor_msgs/msg/Image", "std_msgs/msg/Header",
                                                 "builtin_interfaces/msg/Time"))
    with Writer(tmp_path / "cam", version=9) as writer:
        conn = writer.add_connection("/camera/image_raw", Image.__msgtype__, typestore=ts)
        for i in range(20):  # 10 Hz, 640 x 480 RGB
            msg = Image(header=Header(stamp=Time(sec=100 + i // 10, nanosec=(i % 10) * 100_000_000), frame_id="cam"),
                        height=480, width=640, encoding="rgb8", is_bigendian=0, step=1920,
                        data=np.zeros(640 * 480 * 3, dtype=np.uint8))
            writer.write(conn, (100 * 10 + i) * 100_000_000, ts.serialize_cdr(msg, conn.msgtype))
    topic = read_log(tmp_path / "cam").topic("/camera/image_raw")
    assert topic.count == 20 and topic.rate_hz == pytest.approx(10.0) and topic.fields == {}
