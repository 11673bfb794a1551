"""What the robot's estimators are given: motion capture, PX4's attitude estimate, the IMU.

* Motion capture (VICON over Wi-Fi): position and velocity of the body, sampled at
  ``mocap_rate_hz``, with Gaussian noise, delivered ``mocap_latency_s`` later. With
  ``fidelity.mocap_link`` the Wi-Fi link adds to each sample's latency an exponential delay of
  mean ``mocap_jitter_s``, delivers in order (a TCP stream: a late sample holds back the ones
  behind it) and loses runs of samples: each run starts with the probability that makes
  ``mocap_dropout_fraction`` of the samples lost, and lasts a geometric number of samples of mean
  ``mocap_dropout_burst`` (a two-state Gilbert channel).
* PX4 attitude estimate (EKF2 fusing the IMU): the true attitude rotated by a small random
  error and the body rates plus noise, available at every inner-loop tick (the rates through
  PX4's gyro low-pass with ``fidelity.gyro_lowpass``; for a gyro-integrated estimate see
  :mod:`arq_bench.physics.estimators`).
* IMU: specific force (acceleration minus gravity, in the body frame) and body rates, at
  ``imu.rate_hz``, with white noise and a constant bias per trial drawn from the seed; with
  ``fidelity.imu_clipping`` each axis saturates at the full scale PX4 programs
  (``imu.accel_range_m_s2``, ``imu.gyro_range_rad_s``).

All noise comes from one seeded stream per sensor (:class:`NormalStream`), so the same seed
gives the same samples and switching one sensor's noise off does not shift another's.
Per-sample work is plain float arithmetic.
"""

from __future__ import annotations

import collections
import math
from typing import NamedTuple

import numpy as np

from ..spec import PrototypeSpec
from ..spec.schema import GRAVITY_M_S2
from .filters import RateLowPass

G = GRAVITY_M_S2
ARRIVAL_SLACK_S = 1e-12
"""A reading due at t has arrived at step time t even when the sum of its sampling time and its
delay rounds a hair above the step's time."""


class MocapSample(NamedTuple):
    t_sample_s: float
    t_arrival_s: float
    position: tuple[float, float, float]
    velocity: tuple[float, float, float]


class ImuSample(NamedTuple):
    t_s: float
    specific_force: tuple[float, float, float]  # body frame, m/s^2 (reads +g up when hovering)
    rates: tuple[float, float, float]  # body frame, rad/s


_new_tuple = tuple.__new__
"""A NamedTuple made from a tuple of its fields without its ``__new__``'s Python frame (per-sample records)."""


class NormalStream:
    """Standard normal numbers for one sensor, drawn from numpy in blocks and handed out one
    float at a time (a Python-level Gaussian per sample cost more than the physics step)."""

    BLOCK = 4096

    def __init__(self, seed: int, name: str):
        # A stable per-sensor seed from the trial seed and the sensor's name (hash() is salted).
        self._rng = np.random.default_rng([seed, *name.encode()])
        self._block: list[float] = []
        self._i = 0

    def __call__(self, sigma: float) -> float:
        if self._i == len(self._block):
            self._refill()
        self._i += 1
        return sigma * self._block[self._i - 1]

    def take(self, k: int) -> list[float]:
        """The next ``k`` standard normal numbers."""
        i = self._i
        j = i + k
        if j > len(self._block):
            self._refill()  # (it starts the block at the first number not yet taken)
            i, j = 0, k
        self._i = j
        return self._block[i:j]

    def _refill(self) -> None:
        rest = self._block[self._i:]
        self._block = rest + self._rng.standard_normal(self.BLOCK).tolist()
        self._i = 0


class Mocap:
    """Motion capture with a latency: samples wait in a queue until they arrive (over the Wi-Fi
    link of ``fidelity.mocap_link``: jittered, in order, runs of them lost)."""

    def __init__(self, spec: PrototypeSpec, seed: int = 0, noise: bool = True):
        o = spec.odometry
        self.period_s = 1.0 / o.mocap_rate_hz
        self._latency = o.mocap_latency_s
        self._sp = o.mocap_position_noise_m if noise else 0.0
        self._sv = o.mocap_velocity_noise_m_s if noise else 0.0
        self._normal = NormalStream(seed, "mocap")
        self.queue: collections.deque[MocapSample] = collections.deque()
        """The samples in flight, oldest first (the step loop looks at the first every step)."""
        self.link = spec.fidelity.mocap_link
        if self.link:
            # Gilbert channel: P(start a run) = f / (L (1 - f)), P(end a run) = 1 / L, so that the
            # stationary share of lost samples is f and a run lasts L samples on average.
            f, burst = o.mocap_dropout_fraction, o.mocap_dropout_burst
            self._p_end = 1.0 / burst
            self._p_start = min(1.0, f / (burst * (1.0 - f))) if f > 0.0 else 0.0
            self._jitter = o.mocap_jitter_s
            self._uniform = np.random.default_rng([seed, *b"mocap link"])
            self._lost = False
            self._last_arrival = -math.inf
            self.lost = 0
            """Samples the link has lost so far."""

    def sample(self, t: float, position, velocity) -> None:
        e = self._normal.take(6)
        sp, sv = self._sp, self._sv
        p = (position[0] + sp * e[0], position[1] + sp * e[1], position[2] + sp * e[2])
        v = (velocity[0] + sv * e[3], velocity[1] + sv * e[4], velocity[2] + sv * e[5])
        arrival = t + self._latency
        if self.link:
            u_loss, u_jitter = self._uniform.random(2).tolist()  # (100 Hz: two draws cost less than a block)
            self._lost = u_loss >= self._p_end if self._lost else u_loss < self._p_start
            if self._lost:
                self.lost += 1
                return
            arrival = max(arrival - self._jitter * math.log(1.0 - u_jitter), self._last_arrival)
            self._last_arrival = arrival
        self.queue.append(_new_tuple(MocapSample, (t, arrival, p, v)))

    def arrived(self, t: float) -> MocapSample | None:
        """The newest sample that has arrived by ``t`` (older ones are dropped), if any."""
        latest = None
        queue, t_arrived = self.queue, t + ARRIVAL_SLACK_S
        while queue and queue[0].t_arrival_s <= t_arrived:
            latest = queue.popleft()
        return latest


class AttitudeEstimate:
    """PX4's attitude and body-rate estimate: the truth with small noise (quaternions wxyz); the
    rates through PX4's gyro low-pass with ``fidelity.gyro_lowpass``."""

    def __init__(self, spec: PrototypeSpec, seed: int = 0, noise: bool = True):
        o = spec.odometry
        self._sa = o.attitude_noise_rad if noise else 0.0
        self._sr = o.rate_noise_rad_s if noise else 0.0
        self._normal = NormalStream(seed, "attitude")
        self._lowpass = None
        if spec.fidelity.gyro_lowpass:
            self._lowpass = RateLowPass(spec.rates.inner_loop_hz, spec.imu.gyro_cutoff_hz)

    def estimate(self, quat_wxyz, rates):
        e = self._normal.take(6)
        sr, h = self._sr, self._sa / 2
        if h > 0.0:
            # A small rotation error (milliradians): the first-order quaternion, normalized.
            ex, ey, ez = h * e[3], h * e[4], h * e[5]
            k = 1.0 / math.sqrt(1.0 + ex * ex + ey * ey + ez * ez)
            # The Hamilton product quat_wxyz (k, ex k, ey k, ez k), written out (the inner-loop rate).
            aw, ax, ay, az = quat_wxyz
            bx, by, bz = ex * k, ey * k, ez * k
            quat_wxyz = (aw * k - ax * bx - ay * by - az * bz, aw * bx + ax * k + ay * bz - az * by,
                         aw * by - ax * bz + ay * k + az * bx, aw * bz + ax * by - ay * bx + az * k)
        rates = (rates[0] + sr * e[0], rates[1] + sr * e[1], rates[2] + sr * e[2])
        if self._lowpass is not None:
            rates = self._lowpass.apply(rates)
        return quat_wxyz, rates


class Imu:
    """Accelerometer and gyro with white noise and a per-trial constant bias, saturating at their
    full scale with ``fidelity.imu_clipping``."""

    def __init__(self, spec: PrototypeSpec, seed: int = 0, noise: bool = True):
        i = spec.imu
        self.period_s = 1.0 / i.rate_hz
        self._normal = n = NormalStream(seed, "imu")
        k = 1.0 if noise else 0.0
        self._ba = tuple(k * n(i.accel_bias_m_s2) for _ in range(3))
        self._bg = tuple(k * n(i.gyro_bias_rad_s) for _ in range(3))
        self._na, self._ng = k * i.accel_noise_m_s2, k * i.gyro_noise_rad_s
        self.clipping = spec.fidelity.imu_clipping
        self._fa, self._fg = i.accel_range_m_s2, i.gyro_range_rad_s
        self.clipped = 0
        """Samples with an axis at its full scale so far."""

    @property
    def accel_bias(self) -> tuple[float, float, float]:
        return self._ba

    @property
    def gyro_bias(self) -> tuple[float, float, float]:
        return self._bg

    def sample(self, t: float, accel_world, rotation_rows, rates) -> ImuSample:
        """``accel_world``: the body's acceleration; ``rotation_rows``: R (body to world) as rows."""
        ax, ay, az = accel_world[0], accel_world[1], accel_world[2] + G
        r = rotation_rows
        # Specific force in the body frame: R^T (a - g_vec), g_vec = (0, 0, -G).
        f = (r[0][0] * ax + r[1][0] * ay + r[2][0] * az,
             r[0][1] * ax + r[1][1] * ay + r[2][1] * az,
             r[0][2] * ax + r[1][2] * ay + r[2][2] * az)
        e0, e1, e2, e3, e4, e5 = self._normal.take(6)
        na, ng, ba, bg = self._na, self._ng, self._ba, self._bg
        f0, f1, f2 = f[0] + ba[0] + na * e0, f[1] + ba[1] + na * e1, f[2] + ba[2] + na * e2
        w0, w1, w2 = rates[0] + bg[0] + ng * e3, rates[1] + bg[1] + ng * e4, rates[2] + bg[2] + ng * e5
        if self.clipping:  # (min(fa, max(-fa, x)) written out: the same number, NaN to -fa included)
            fa, fg = self._fa, self._fg
            lo, hi = -fa, fa
            c0 = f0 if f0 > lo else lo
            c0 = c0 if c0 < hi else hi
            c1 = f1 if f1 > lo else lo
            c1 = c1 if c1 < hi else hi
            c2 = f2 if f2 > lo else lo
            c2 = c2 if c2 < hi else hi
            lo, hi = -fg, fg
            g0 = w0 if w0 > lo else lo
            g0 = g0 if g0 < hi else hi
            g1 = w1 if w1 > lo else lo
            g1 = g1 if g1 < hi else hi
            g2 = w2 if w2 > lo else lo
            g2 = g2 if g2 < hi else hi
            if c0 != f0 or c1 != f1 or c2 != f2 or g0 != w0 or g1 != w1 or g2 != w2:  # (as tuples compare)
                self.clipped += 1
            f0, f1, f2, w0, w1, w2 = c0, c1, c2, g0, g1, g2
        return _new_tuple(ImuSample, (t, (f0, f1, f2), (w0, w1, w2)))
