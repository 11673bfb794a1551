"""The mapping: PX4 topics by name, ROS messages by type, CSV columns by name; the user's entries
over the defaults; PX4's NED/FRD turned into the bench's ENU/FLU."""

from __future__ import annotations

import numpy as np
import pytest

from arq_bench.errors import ArqError
from arq_bench.logs.mapping import Mapping, load_mapping, ned_to_enu_quaternion, resolve, rotate
from arq_bench.logs.read import read_log


def test_px4_defaults_find_the_imu_attitude_and_position_in_a_real_log(px4_events):
    log = read_log(px4_events)
    ch = resolve(log)
    assert (ch["imu"].topic, ch["attitude"].topic, ch["position"].topic) == \
        ("sensor_combined", "vehicle_attitude", "vehicle_local_position")
    assert {"rotors", "esc", "battery", "hover_thrust", "armed", "landed"} <= set(ch)
    # the quad's four motors, in two topics: the unused outputs (NaN, 0) left out
    assert ch["rotors"].values["command"].shape[1] == ch["esc"].values["rpm"].shape[1] == 4
    # before arming the accelerometer reads +g up in FLU (PX4 logs -g on its FRD z)
    still = ch["imu"].t < 14.0
    assert np.median(ch["imu"].values["accel"][still], axis=0) == pytest.approx([0.0, 0.0, 9.81], abs=0.15)
    raw_z = log.topic("vehicle_local_position").fields["z"]
    assert np.max(ch["position"].values["position"][:, 2]) == pytest.approx(-np.min(raw_z))  # up is +z


def test_ros_messages_are_found_by_type_whatever_the_topic_name(collision_logs):
    ch = resolve(read_log(collision_logs["mcap"]))
    assert (ch["imu"].topic, ch["mocap"].topic, ch["force"].topic) == \
        ("/robot/imu", "/vicon/robot/pose", "/ft_sensor/wrench")


def test_the_attitude_conversion_turns_every_vector_as_ned_and_frd_would():
    rng = np.random.default_rng(3)
    q = rng.normal(size=(50, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    v_flu = rng.normal(size=(50, 3))
    frd = v_flu * [1, -1, -1]
    ned = rotate(q, frd)
    want_enu = ned[:, [1, 0, 2]] * [1, 1, -1]
    assert np.allclose(rotate(ned_to_enu_quaternion(q), v_flu), want_enu)
    # PX4 facing north (identity): the body's x axis points north, y in ENU
    assert np.allclose(rotate(ned_to_enu_quaternion(np.array([[1.0, 0, 0, 0]])), np.array([[1.0, 0, 0]])),
                       [[0, 1, 0]])


def test_a_user_entry_overrides_the_defaults_with_its_scale_and_frame(collision_logs, tmp_path):
    m = tmp_path / "m.toml"
    m.write_text('[log.mapping.imu]\ntopic = "csv"\naccel = ["accel_x", "accel_y", "accel_z"]\n'
                 'scale = 2.0\nframe = "FRD"\n[log.mapping.thresholds]\nforce_n = 7\n')
    mapping = load_mapping(m)
    ch = resolve(read_log(collision_logs["csv"]), mapping)
    raw = read_log(collision_logs["csv"]).topic("csv").fields
    assert np.allclose(ch["imu"].values["accel"][:, 2], -2.0 * raw["accel_z"])
    assert "gyro" not in ch["imu"].values  # the entry gave its own fields: only those
    assert mapping.thresholds == {"force_n": 7.0}


@pytest.mark.parametrize(("table", "message"), [
    ({"imu": {"topic": "/nope"}}, r"log\.mapping\.imu .*topic '/nope' is not in this log"),
    ({"imu": {"type": "sensor_msgs/msg/Imu", "accel": ["a.x", "a.y", "a.z"]}},
     r"log\.mapping\.imu .*\.accel: topic '/robot/imu' \(sensor_msgs/msg/Imu\) has no field 'a\.x'"),
    ({"force": {"topic": "/robot/imu", "type": "geometry_msgs/msg/WrenchStamped"}},
     r"topic '/robot/imu' is sensor_msgs/msg/Imu, not geometry_msgs/msg/WrenchStamped"),
    ({"imu": {"type": "nav_msgs/msg/Odometry"}}, r"no topic of type 'nav_msgs/msg/Odometry'"),
])
def test_what_the_user_names_must_be_in_the_log(collision_logs, table, message):
    with pytest.raises(ArqError, match=message):
        resolve(read_log(collision_logs["mcap"]), Mapping.from_table(table, "m.toml"))


@pytest.mark.parametrize(("table", "message"), [
    ({"imus": {}}, r"log\.mapping\.imus: no such channel"),
    ({"imu": {"topic": "x", "accel": "a"}}, r"log\.mapping\.imu\.accel: a list of field names"),
    ({"imu": {"topic": "x", "accel": ["a", "b"]}}, r"imu\.accel: 3 field names, not 2"),
    ({"imu": {"topic": "x", "frame": "ENU"}}, r"imu\.frame: 'ENU' is not one of FLU, FRD"),
    ({"imu": {"topic": 3}}, r"imu\.topic: a string"),
    ({"imu": {"topc": "x"}}, r"imu: no key 'topc'"),
])
def test_a_malformed_mapping_is_refused_naming_the_key(table, message):
    with pytest.raises(ArqError, match=message):
        Mapping.from_table(table, "m.toml")


def test_hall_counts_are_tared_on_the_first_samples_and_scaled_to_the_stroke(tmp_path):
    t = np.arange(0, 1, 0.005)
    adc = np.where(t > 0.5, 612.0, 512.0)
    (tmp_path / "h.csv").write_text("t,hall_adc\n" + "\n".join(f"{a:.3f},{b:.0f}" for a, b in zip(t, adc)))
    mapping = Mapping.from_table({"hall": {"topic": "csv", "adc": ["hall_adc"], "full": 712}}, "m.toml")
    d = resolve(read_log(tmp_path / "h.csv"), mapping)["hall"].values["compression"][:, 0]
    assert d[0] == 0.0 and d[-1] == pytest.approx(0.5)
