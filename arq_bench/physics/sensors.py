"""What the robot's estimators are given: motion capture, PX4's attitude estimate, the IMU.

* Motion capture (VICON over Wi-Fi): position and velocity of the body, sampled at
  ``mocap_rate_hz``, with Gaussian noise, delivered ``mocap_latency_s`` later.
* PX4 attitude estimate (EKF2 fusing the IMU): the true attitude rotated by a small random
  error and the body rates plus noise, available at every inner-loop tick.
* IMU: specific force (acceleration minus gravity, in the body frame) and body rates, at
  ``imu.rate_hz``, with white noise and a constant bias per trial drawn from the seed.

All noise comes from one seeded ``random.Random`` per sensor, so the same seed gives the same
stream and switching one sensor's noise off does not shift another's. Per-sample work is
plain float arithmetic.
"""

from __future__ import annotations

import collections
import math
import random
from dataclasses import dataclass

from ..spec import PrototypeSpec

G = 9.81


@dataclass(frozen=True)
class MocapSample:
    t_sample_s: float
    t_arrival_s: float
    position: tuple[float, float, float]
    velocity: tuple[float, float, float]


@dataclass(frozen=True)
class ImuSample:
    t_s: float
    specific_force: tuple[float, float, float]  # body frame, m/s^2 (reads +g up when hovering)
    rates: tuple[float, float, float]  # body frame, rad/s


def _seed(seed: int, stream: str) -> int:
    """A per-sensor seed derived from the trial seed (stable across runs, unlike hash())."""
    return (seed * 1_000_003 + sum(ord(c) << (8 * i) for i, c in enumerate(stream))) & 0x7FFFFFFF


class Mocap:
    """Motion capture with a fixed latency: samples wait in a queue until they arrive."""

    def __init__(self, spec: PrototypeSpec, seed: int = 0, noise: bool = True):
        o = spec.odometry
        self.period_s = 1.0 / o.mocap_rate_hz
        self._latency = o.mocap_latency_s
        self._sp = o.mocap_position_noise_m if noise else 0.0
        self._sv = o.mocap_velocity_noise_m_s if noise else 0.0
        self._rng = random.Random(_seed(seed, "mocap"))
        self._queue: collections.deque[MocapSample] = collections.deque()

    def sample(self, t: float, position, velocity) -> None:
        g = self._rng.gauss
        p = tuple(x + g(0.0, self._sp) for x in position)
        v = tuple(x + g(0.0, self._sv) for x in velocity)
        self._queue.append(MocapSample(t, t + self._latency, p, v))

    def arrived(self, t: float) -> MocapSample | None:
        """The newest sample that has arrived by ``t`` (older ones are dropped), if any."""
        latest = None
        while self._queue and self._queue[0].t_arrival_s <= t + 1e-12:
            latest = self._queue.popleft()
        return latest


def _quat_mul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw)


class AttitudeEstimate:
    """PX4's attitude and body-rate estimate: the truth with small noise (quaternions wxyz)."""

    def __init__(self, spec: PrototypeSpec, seed: int = 0, noise: bool = True):
        o = spec.odometry
        self._sa = o.attitude_noise_rad if noise else 0.0
        self._sr = o.rate_noise_rad_s if noise else 0.0
        self._rng = random.Random(_seed(seed, "attitude"))

    def estimate(self, quat_wxyz, rates):
        g = self._rng.gauss
        if self._sa > 0.0:
            ex, ey, ez = g(0.0, self._sa), g(0.0, self._sa), g(0.0, self._sa)
            angle = math.sqrt(ex * ex + ey * ey + ez * ez)
            s = math.sin(angle / 2) / angle if angle > 0 else 0.5
            quat_wxyz = _quat_mul(quat_wxyz, (math.cos(angle / 2), ex * s, ey * s, ez * s))
        return quat_wxyz, tuple(r + g(0.0, self._sr) for r in rates)


class Imu:
    """Accelerometer and gyro with white noise and a per-trial constant bias."""

    def __init__(self, spec: PrototypeSpec, seed: int = 0, noise: bool = True):
        i = spec.imu
        self.period_s = 1.0 / i.rate_hz
        self._rng = random.Random(_seed(seed, "imu"))
        g = self._rng.gauss
        k = 1.0 if noise else 0.0
        self._ba = tuple(k * g(0.0, i.accel_bias_m_s2) for _ in range(3))
        self._bg = tuple(k * g(0.0, i.gyro_bias_rad_s) for _ in range(3))
        self._na, self._ng = k * i.accel_noise_m_s2, k * i.gyro_noise_rad_s

    def sample(self, t: float, accel_world, rotation_rows, rates) -> ImuSample:
        """``accel_world``: the body's acceleration; ``rotation_rows``: R (body to world) as rows."""
        ax, ay, az = accel_world[0], accel_world[1], accel_world[2] + G
        r = rotation_rows
        # Specific force in the body frame: R^T (a - g_vec), g_vec = (0, 0, -G).
        f = (r[0][0] * ax + r[1][0] * ay + r[2][0] * az,
             r[0][1] * ax + r[1][1] * ay + r[2][1] * az,
             r[0][2] * ax + r[1][2] * ay + r[2][2] * az)
        g = self._rng.gauss
        return ImuSample(t, tuple(x + b + g(0.0, self._na) for x, b in zip(f, self._ba)),
                         tuple(x + b + g(0.0, self._ng) for x, b in zip(rates, self._bg)))
