"""A synthetic collision written as a robot would log it: a CSV, ROS 2 bags (sqlite3 and MCAP) and a
ROS 1 bag, written with rosbags' own writers (sensor_msgs/msg/Imu, geometry_msgs/msg/PoseStamped,
geometry_msgs/msg/WrenchStamped).

The robot flies level at ``SPEED`` m/s along ``DIRECTION`` (ENU), meets a wall at ``T_HIT`` s and
stops at a constant ``DECEL`` m/s² (in ``SPEED / DECEL`` = 50 ms), then rests in the air; the IMU
(500 Hz, body = world, identity attitude) reads the specific force a + g ẑ, the force sensor
(500 Hz) the wall's push m a, the motion capture (100 Hz) the positions. Seeded noise of the
spec's sizes (IMU 0.03 m/s², motion capture 0.5 mm, force 0.1 N).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

PX4_LOGS = Path(__file__).resolve().parent.parent / "data" / "px4-logs"
"""The real PX4 logs the tests read (PX4's pyulog test logs, BSD-3-Clause, LICENSE.md there)."""

SPEED = 1.5
DIRECTION = (math.cos(math.radians(30.0)), math.sin(math.radians(30.0)), 0.0)
T_HIT = 2.0
DECEL = 30.0
MASS = 1.4
DURATION = 3.0
G = 9.80665
EPOCH = 1_700_000_000  # the bags' clock: a Unix time, as a real robot stamps its messages


def kinematics(t: np.ndarray):
    """Position, velocity and acceleration (ENU) at the times ``t``."""
    d = np.array(DIRECTION)
    stop = SPEED / DECEL
    tau = np.clip(t - T_HIT, 0.0, stop)
    s = np.where(t < T_HIT, SPEED * (t - T_HIT), SPEED * tau - 0.5 * DECEL * tau ** 2)
    v = np.where(t < T_HIT, SPEED, SPEED - DECEL * tau)
    a = np.where((t >= T_HIT) & (t < T_HIT + stop), -DECEL, 0.0)
    return s[:, None] * d + np.array([0.0, 0.0, 1.0]), v[:, None] * d, a[:, None] * d


def series(seed: int = 21):
    rng = np.random.default_rng(seed)
    t_imu = np.arange(0.0, DURATION, 0.002)
    _, _, a = kinematics(t_imu)
    accel = a + np.array([0.0, 0.0, G]) + rng.normal(0.0, 0.03, a.shape)
    gyro = rng.normal(0.0, 0.004, a.shape)
    force = MASS * a + rng.normal(0.0, 0.1, a.shape)
    t_mocap = np.arange(0.0, DURATION, 0.01)
    pos, _, _ = kinematics(t_mocap)
    pos = pos + rng.normal(0.0, 0.0005, pos.shape)
    return t_imu, accel, gyro, force, t_mocap, pos


def write_csv(path: Path) -> Path:
    """One CSV at the IMU's rate; the motion capture's columns interpolated onto it."""
    t, accel, gyro, force, tm, pos = series()
    p = np.column_stack([np.interp(t, tm, pos[:, i]) for i in range(3)])
    cols = ["time", "accel_x", "accel_y", "accel_z", "gyro_x", "gyro_y", "gyro_z", "mocap_x", "mocap_y", "mocap_z",
            "fx", "fy", "fz"]
    rows = np.column_stack([t, accel, gyro, p, force])
    path.write_text(",".join(cols) + "\n" + "\n".join(",".join(f"{v:.6f}" for v in r) for r in rows) + "\n")
    return path


def write_bag(path: Path, storage: str) -> Path:
    """A bag at ``path`` (``storage``: ``sqlite3`` or ``mcap``, a ROS 2 bag folder; ``ros1``, a ROS 1
    ``.bag`` file), written with rosbags' writer and the standard messages of its typestore."""
    from rosbags.rosbag1 import Writer as Writer1
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    ros1 = storage == "ros1"
    ts = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    Imu, Pose, Wrench = (ts.types[n] for n in ("sensor_msgs/msg/Imu", "geometry_msgs/msg/PoseStamped",
                                               "geometry_msgs/msg/WrenchStamped"))
    Header, Time = ts.types["std_msgs/msg/Header"], ts.types["builtin_interfaces/msg/Time"]
    V3, Q, P, Po = (ts.types[n] for n in ("geometry_msgs/msg/Vector3", "geometry_msgs/msg/Quaternion",
                                          "geometry_msgs/msg/Point", "geometry_msgs/msg/Pose"))
    W = ts.types["geometry_msgs/msg/Wrench"]
    serialize = ts.serialize_ros1 if ros1 else ts.serialize_cdr

    def header(t: float, frame: str):
        ns = int(round(t * 1e9))
        stamp = Time(sec=EPOCH + ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
        return Header(seq=0, stamp=stamp, frame_id=frame) if ros1 else Header(stamp=stamp, frame_id=frame)

    def stamp_ns(t: float) -> int:
        return EPOCH * 1_000_000_000 + int(round(t * 1e9)) + 3_000_000  # received 3 ms after the stamp

    t, accel, gyro, force, tm, pos = series()
    zero9 = np.zeros(9)
    msgs = []
    writer = Writer1(path) if ros1 else Writer(path, version=9, storage_plugin=StoragePlugin.MCAP
                                               if storage == "mcap" else StoragePlugin.SQLITE3)
    with writer:
        imu = writer.add_connection("/robot/imu", Imu.__msgtype__, typestore=ts)
        mocap = writer.add_connection("/vicon/robot/pose", Pose.__msgtype__, typestore=ts)
        ft = writer.add_connection("/ft_sensor/wrench", Wrench.__msgtype__, typestore=ts)
        for i, ti in enumerate(t):
            msgs.append((stamp_ns(ti), imu, Imu(
                header=header(ti, "base_link"), orientation=Q(x=0.0, y=0.0, z=0.0, w=1.0),
                orientation_covariance=zero9, angular_velocity=V3(x=gyro[i, 0], y=gyro[i, 1], z=gyro[i, 2]),
                angular_velocity_covariance=zero9,
                linear_acceleration=V3(x=accel[i, 0], y=accel[i, 1], z=accel[i, 2]),
                linear_acceleration_covariance=zero9)))
            msgs.append((stamp_ns(ti), ft, Wrench(
                header=header(ti, "ft_sensor"), wrench=W(force=V3(x=force[i, 0], y=force[i, 1], z=force[i, 2]),
                                                         torque=V3(x=0.0, y=0.0, z=0.0)))))
        for i, ti in enumerate(tm):
            msgs.append((stamp_ns(ti), mocap, Pose(
                header=header(ti, "world"), pose=Po(position=P(x=pos[i, 0], y=pos[i, 1], z=pos[i, 2]),
                                                    orientation=Q(x=0.0, y=0.0, z=0.0, w=1.0)))))
        for ns, conn, msg in sorted(msgs, key=lambda m: m[0]):
            writer.write(conn, ns, serialize(msg, conn.msgtype))
    return path
