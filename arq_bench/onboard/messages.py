"""The messages of the onboard stack: what the real ARQ's nodes exchange, and at what rate.

Every module of :mod:`arq_bench.onboard` talks in these typed, immutable messages, so it can be
fed from the simulator or from the robot alike (SPEC.md §4). Conventions (SPEC.md §5): SI
units; world frame z up; body frame x forward (bisecting arms 1 and 2), y left, z up.

Quaternions are **(w, x, y, z)**, scalar first, unit, rotating body-frame vectors into the
world frame (the convention of Eigen's constructor and of PX4's ``matrix::Quatf``; MAVROS
reorders to ROS's x, y, z, w on the wire).

The messages built at every sample or tick of the step loop (``HallSample``, ``Odometry``,
``TrackingReference``, ``AttitudeSetpoint``, ``DetectorStatus``, and the controller's
``ControlTerms``) are ``typing.NamedTuple``; the rarer ones are frozen dataclasses. A NamedTuple
costs half (three fields) to a quarter (ten) as much to build (timeit, 2026-12-13) and is as
immutable, read by field name with the same defaults; it is also a tuple: it unpacks, indexes,
has ``_replace``, and compares equal to a plain tuple of the same values. None of this package
uses ``dataclasses`` functions on these.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import NamedTuple

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]


class HallSample(NamedTuple):
    """One reading of the four Hall channels, as the Arduino Nano sends it (200 Hz).

    ``d[i]`` is the compression of arm i+1 in [0, 1] (0: no force, 1: shock absorber at its
    minimum length). ``valid[i]`` is False when the transport already knows the channel is bad
    (a failed checksum, a disconnected sensor); the detector adds its own checks.
    """

    t: float
    d: tuple[float, float, float, float]
    valid: tuple[bool, bool, bool, bool] = (True, True, True, True)


@dataclass(frozen=True, slots=True)
class ImuSample:
    """Accelerometer (specific force, body frame, m/s²) and gyro (body rates, rad/s)."""

    t: float
    specific_force: Vec3
    gyro: Vec3


class Odometry(NamedTuple):
    """The vehicle state the companion computer sees (mocap position/velocity, PX4 attitude)."""

    t: float
    position: Vec3
    velocity: Vec3
    quaternion: Quat
    body_rates: Vec3


class TrackingReference(NamedTuple):
    """Flat outputs and their derivatives, from the trajectory node to the controller."""

    t: float
    position: Vec3
    velocity: Vec3 = (0.0, 0.0, 0.0)
    acceleration: Vec3 = (0.0, 0.0, 0.0)
    jerk: Vec3 = (0.0, 0.0, 0.0)
    snap: Vec3 = (0.0, 0.0, 0.0)
    yaw: float = 0.0
    yaw_rate: float = 0.0
    yaw_acceleration: float = 0.0


class AttitudeSetpoint(NamedTuple):
    """``mavros/setpoint_raw/attitude`` as the ARQ sends it at 50 Hz.

    ``quaternion`` (w, x, y, z) is the desired body-to-world attitude; ``thrust`` in [0, 1] is
    the collective thrust normalized so that 1.0 is all four rotors at the PWM cap.
    """

    t: float
    quaternion: Quat
    thrust: float


@dataclass(frozen=True, slots=True)
class WrenchCommand:
    """Collective thrust (N, along body z) and body moment (N·m) for the mixer."""

    t: float
    thrust_n: float
    moment_n_m: Vec3


@dataclass(frozen=True, slots=True)
class RotorCommand:
    """Thrust asked of each rotor (N), never outside [0, cap]; the physics applies it.

    ``saturated`` says the mixer had to reduce the roll/pitch or yaw moment to keep the
    collective thrust and the cap.
    """

    t: float
    thrust_n: tuple[float, float, float, float]
    saturated: bool = False


class Mode(str, Enum):
    """Modes of the recovery supervisor."""

    NOMINAL = "nominal"
    CONTACT = "contact"
    RECOVERY = "recovery"
    HOVER = "hover"


@dataclass(frozen=True, slots=True)
class CollisionEvent:
    """A detected collision.

    ``intensity`` is C_B (dimensionless; also the recovery distance in metres) and
    ``direction_rad`` is Ψ_B in (-π, π], CCW positive, body frame, both at the maximum.
    ``t_peak`` is the time of the maximum, ``t_detect`` the time the flag rose.
    """

    t_detect: float
    t_peak: float
    intensity: float
    direction_rad: float
    source: str = "hall"
    invalid_channels: tuple[int, ...] = ()


class DetectorStatus(NamedTuple):
    """What a detector knows after a sample; ``invalid`` lists bad channels with the reason."""

    t: float
    intensity: float
    direction_rad: float
    in_contact: bool
    detected: bool
    invalid: tuple[tuple[int, str], ...] = ()
