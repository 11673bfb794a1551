"""PX4's estimates as the flight software receives them, beyond the truth plus noise.

Three models, each behind a switch of the spec's ``[fidelity]`` (docs/fidelity.md):

* :class:`RateLowPass` (``gyro_lowpass``): the second-order Butterworth low-pass PX4 puts on the
  rates its rate controller sees (``IMU_GYRO_CUTOFF``), discretised by the bilinear transform
  with the cut-off prewarped, as PX4's ``math::LowPassFilter2p`` is.
* :class:`GyroAttitudeEstimate` (``gyro_attitude``): the attitude PX4's EKF2 propagates by
  integrating the gyro (as measured: clipped at its full scale, with its noise; the bias taken as
  estimated), pulled back to the truth with a time constant that stands for the EKF's aiding.
* :class:`LocalPositionEstimate` (``ekf_odometry``): the position and velocity PX4's EKF2
  propagates with the accelerometer (as measured: clipped at its full scale) and corrects with the
  motion capture's delayed positions, one Kalman filter per world axis with EKF2's accelerometer
  noise (inflated to EKF2's ``BADACC_BIAS_PNOISE`` while the accelerometer clips) and vision
  position noise; published to the companion at the MAVLink stream's rate.

Per-sample work is plain float arithmetic.
"""

from __future__ import annotations

import collections
import functools
import math

from ..spec import PrototypeSpec
from ..spec.schema import GRAVITY_M_S2
from .filters import RateLowPass
from .sensors import ImuSample, MocapSample

BADACC_PROCESS_NOISE_M_S2 = 4.9
"""EKF2's accelerometer process noise on an axis whose delta velocity clipped (PX4
``src/modules/ekf2/EKF/covariance.cpp``, ``BADACC_BIAS_PNOISE``)."""
CLIP_FRACTION = 0.999
"""A reading within this fraction of the full scale counts as clipped (PX4 flags samples at the
sensor's full-scale count)."""
HISTORY = 256
"""IMU steps of the estimate kept for fusing a delayed measurement at its own time (0.5 s at 500 Hz)."""


def _qmul(a, b):
    """Hamilton product of (w, x, y, z) quaternions."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw)


def _rotvec_quat(rx: float, ry: float, rz: float):
    """The unit quaternion (w, x, y, z) of the rotation vector r (rad)."""
    angle = math.sqrt(rx * rx + ry * ry + rz * rz)
    if angle < 1e-12:
        return (1.0, 0.5 * rx, 0.5 * ry, 0.5 * rz)
    s = math.sin(0.5 * angle) / angle
    return (math.cos(0.5 * angle), rx * s, ry * s, rz * s)


class GyroAttitudeEstimate:
    """The attitude PX4 propagates with its gyro, and the rates its controllers are given.

    Each IMU sample's rates (clipped at the gyro's full scale when ``fidelity.imu_clipping`` is on,
    with its noise, less the bias the EKF has learnt: the trial's own) turn the estimate through the
    sample's period; then the estimate is pulled towards the true attitude by ``dt / tau`` of the
    error (``odometry.attitude_aiding_time_s``), which stands for the EKF's aiding. A gyro that
    clips while the body turns faster leaves the estimate behind by what it missed, and the aiding
    takes that out over ``tau``. The rates returned are the gyro's (less its bias), through
    :class:`RateLowPass` when ``fidelity.gyro_lowpass`` is on.

    Parameters
    ----------
    spec
        The prototype spec.
    gyro_bias
        The IMU's bias this trial (body frame, rad/s): what the EKF's converged bias estimate removes.
    start_wxyz
        The true attitude at the start (the estimate is converged there).
    """

    def __init__(self, spec: PrototypeSpec, gyro_bias=(0.0, 0.0, 0.0), start_wxyz=(1.0, 0.0, 0.0, 0.0)):
        self._dt = 1.0 / spec.imu.rate_hz
        self._alpha = min(1.0, self._dt / spec.odometry.attitude_aiding_time_s)
        self._bias = tuple(gyro_bias)
        self.q = tuple(start_wxyz)
        self._rates = (0.0, 0.0, 0.0)
        self._lowpass = (RateLowPass(spec.rates.inner_loop_hz, spec.imu.gyro_cutoff_hz)
                         if spec.fidelity.gyro_lowpass else None)

    def on_imu(self, sample: ImuSample, true_wxyz) -> None:
        """Propagate with one IMU sample, then correct towards ``true_wxyz`` (the truth at its time)."""
        b = self._bias
        r = sample[2]  # (sample.rates)
        wx, wy, wz = r[0] - b[0], r[1] - b[1], r[2] - b[2]
        self._rates = (wx, wy, wz)
        dt = self._dt
        # _qmul(self.q, _rotvec_quat(wx dt, wy dt, wz dt)), written out in their operations (500 Hz).
        rx, ry, rz = wx * dt, wy * dt, wz * dt
        angle = math.sqrt(rx * rx + ry * ry + rz * rz)
        if angle < 1e-12:
            bw, bx, by, bz = 1.0, 0.5 * rx, 0.5 * ry, 0.5 * rz
        else:
            s = math.sin(0.5 * angle) / angle
            bw, bx, by, bz = math.cos(0.5 * angle), rx * s, ry * s, rz * s
        aw, ax, ay, az = self.q
        qw, qx, qy, qz = (aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                          aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw)
        # The error rotation q^-1 true (its vector part, small), and the correction by alpha of it.
        tw, tx, ty, tz = true_wxyz
        ew = qw * tw + qx * tx + qy * ty + qz * tz
        k = self._alpha if ew >= 0.0 else -self._alpha
        ex = k * (qw * tx - qx * tw - qy * tz + qz * ty)
        ey = k * (qw * ty + qx * tz - qy * tw - qz * tx)
        ez = k * (qw * tz - qx * ty + qy * tx - qz * tw)
        # q (1, ex, ey, ez), normalized (the first-order quaternion of the rotation vector 2 alpha e).
        w, x, y, z = (qw - qx * ex - qy * ey - qz * ez, qx + qw * ex + qy * ez - qz * ey,
                      qy + qw * ey - qx * ez + qz * ex, qz + qw * ez + qx * ey - qy * ex)
        n = 1.0 / math.sqrt(w * w + x * x + y * y + z * z)
        self.q = (w * n, x * n, y * n, z * n)

    def estimate(self, quat_wxyz, rates):
        """The attitude estimate and the rates for the inner loop (the truth passed in is not used:
        the estimate is its own)."""
        out = self._rates
        if self._lowpass is not None:
            out = self._lowpass.apply(out)
        return self.q, out


class LocalPositionEstimate:
    """PX4's local position and velocity (EKF2: the IMU integrated, the motion capture fused).

    One linear Kalman filter per world axis with state (position, velocity): predicted at each IMU
    sample with the accelerometer (its specific force turned into the world by the attitude and
    gravity added; its bias, the trial's own, taken as learnt) and process noise
    ``odometry.ekf_accel_noise_m_s2`` (EKF2_ACC_NOISE), or :data:`BADACC_PROCESS_NOISE_M_S2` while
    a reading clips; corrected with each motion-capture position, noise
    ``odometry.ekf_position_noise_m`` (EKF2_EVP_NOISE), at the sample's own time (EKF2 fuses on a
    delayed horizon; here the estimate at that time is taken from a history and the correction
    carried forward through the kinematics: a position and velocity change at ``t_s`` is a change
    ``dp + dv (t - t_s)``, ``dv`` now). The measurement's time is taken as known (a delay compensation
    tuned to the link). The estimate is published at ``odometry.local_position_rate_hz`` and reaches
    the companion ``odometry.mavlink_delay_s`` later.

    Parameters
    ----------
    spec
        The prototype spec.
    accel_bias
        The accelerometer's bias this trial (body frame, m/s²).
    phase
        Where in its period the stream publishes first, as a share of the period (0: at the
        start). The flight controller's clock has no relation to the collision's: a trial draws
        it (the stream's 33 ms at 30 Hz otherwise puts every trial's collision at the same place
        between two estimates, and the estimate the recovery plans from is then the same age in all).
    """

    def __init__(self, spec: PrototypeSpec, accel_bias=(0.0, 0.0, 0.0), phase: float = 0.0):
        if not 0.0 <= phase < 1.0:
            raise ValueError("LocalPositionEstimate: phase must be in [0, 1)")
        self._phase = phase
        o = spec.odometry
        self._dt = 1.0 / spec.imu.rate_hz
        self._q_nominal = o.ekf_accel_noise_m_s2 ** 2
        self._q_clipped = BADACC_PROCESS_NOISE_M_S2 ** 2
        self._r = o.ekf_position_noise_m ** 2
        self._clip = spec.imu.accel_range_m_s2 * CLIP_FRACTION if spec.fidelity.imu_clipping else math.inf
        self._bias = tuple(accel_bias)
        self._period = 1.0 / o.local_position_rate_hz
        self._delay = o.mavlink_delay_s
        self._mocap_period = 1.0 / o.mocap_rate_hz
        dt = self._dt
        self._half_dt2 = 0.5 * dt * dt
        self._q11, self._q12, self._q22 = 0.25 * dt ** 4, 0.5 * dt ** 3, dt * dt  # (Q per unit noise)
        self.p = (0.0, 0.0, 0.0)
        self.v = (0.0, 0.0, 0.0)
        # Covariance per axis (the axes share it: the same noise on each): P11, P12, P22.
        self._cov = (self._r, 0.0, self._q_nominal * 0.1)
        self.history: collections.deque = collections.deque(maxlen=HISTORY)
        self.outbox: collections.deque[MocapSample] = collections.deque()
        """Published estimates in flight to the companion, oldest first."""
        self._next_publish = 0.0
        self.started = False
        self.clipped_samples = 0

    def start(self, t: float, position, velocity) -> None:
        """Start converged on the true state (the trial starts in a steady hover)."""
        self.p, self.v = tuple(position), tuple(velocity)
        self._cov = steady_covariance(self._dt, self._q_nominal, self._r, self._mocap_period)
        self.history.clear()
        self.history.append((t, self.p, self.v))
        self._next_publish = t + self._phase * self._period
        self.started = True

    def on_imu(self, sample: ImuSample, rotation_rows) -> None:
        """Predict over one IMU period with this sample's specific force (body frame)."""
        t, f, _ = sample  # (t_s, specific_force, rates)
        b = self._bias
        fx, fy, fz = f[0] - b[0], f[1] - b[1], f[2] - b[2]
        clip = self._clip
        clipped = abs(f[0]) >= clip or abs(f[1]) >= clip or abs(f[2]) >= clip
        if clipped:
            self.clipped_samples += 1
        r0, r1, r2 = rotation_rows
        ax = r0[0] * fx + r0[1] * fy + r0[2] * fz
        ay = r1[0] * fx + r1[1] * fy + r1[2] * fz
        az = r2[0] * fx + r2[1] * fy + r2[2] * fz - GRAVITY_M_S2
        dt, half = self._dt, self._half_dt2
        (px, py, pz), (vx, vy, vz) = self.p, self.v
        self.p = p = (px + vx * dt + ax * half, py + vy * dt + ay * half, pz + vz * dt + az * half)
        self.v = v = (vx + ax * dt, vy + ay * dt, vz + az * dt)
        # P <- F P F^T + Q, F = [[1, dt], [0, 1]], Q of white acceleration noise q over dt.
        p11, p12, p22 = self._cov
        q = self._q_clipped if clipped else self._q_nominal
        self._cov = (p11 + 2.0 * dt * p12 + dt * dt * p22 + q * self._q11, p12 + dt * p22 + q * self._q12,
                     p22 + q * self._q22)
        # (t: the sample is the mean over the period that ends at its time)
        self.history.append((t, p, v))
        if t + 1e-12 >= self._next_publish:
            self.outbox.append(MocapSample(t, t + self._delay, p, v))
            self._next_publish += self._period
            if self._next_publish <= t:  # (a pause: publish on the rate's grid from now on)
                self._next_publish = t + self._period

    def fuse(self, measurement: MocapSample) -> None:
        """Correct with one motion-capture position, at its sample time."""
        hist = self.history
        t_s = measurement.t_sample_s
        # The estimate at the measurement's time: the latest history entry at or before it.
        k = len(hist) - 1
        while k > 0 and hist[k][0] > t_s + 1e-12:
            k -= 1
        t_then, (ex, ey, ez), _ = hist[k]
        p11, p12, p22 = self._cov
        s = p11 + self._r
        g1, g2 = p11 / s, p12 / s
        self._cov = (p11 - g1 * p11, p12 - g1 * p12, p22 - g2 * p12)
        z = measurement.position
        nx, ny, nz = z[0] - ex, z[1] - ey, z[2] - ez  # the innovation
        dpx, dpy, dpz, dvx, dvy, dvz = g1 * nx, g1 * ny, g1 * nz, g2 * nx, g2 * ny, g2 * nz
        for j in range(k, len(hist)):  # carry the correction through the history and to now
            tj, (px, py, pz), (vx, vy, vz) = hist[j]
            lag = tj - t_then
            hist[j] = (tj, (px + dpx + dvx * lag, py + dpy + dvy * lag, pz + dpz + dvz * lag),
                       (vx + dvx, vy + dvy, vz + dvz))
        _, self.p, self.v = hist[-1]

    def arrived(self, t: float) -> MocapSample | None:
        """The newest published estimate that has reached the companion by ``t`` (older ones dropped)."""
        latest = None
        box, t_arrived = self.outbox, t + 1e-12
        while box and box[0].t_arrival_s <= t_arrived:
            latest = box.popleft()
        return latest


@functools.lru_cache(maxsize=16)
def steady_covariance(dt: float, q: float, r: float, measurement_period_s: float) -> tuple[float, float, float]:
    """The filter's covariance (P11, P12, P22) just after a measurement, in steady state: predicted
    at ``dt`` with white acceleration noise ``q`` and updated every ``measurement_period_s`` with
    position noise ``r`` (iterated to convergence; 40 000 updates, so kept for its arguments:
    every trial of a spec starts from the same)."""
    p11, p12, p22 = r, 0.0, q
    steps = max(1, round(measurement_period_s / dt))
    for _ in range(2000):
        for _ in range(steps):
            p11 = p11 + 2.0 * dt * p12 + dt * dt * p22 + 0.25 * q * dt ** 4
            p12 = p12 + dt * p22 + 0.5 * q * dt ** 3
            p22 = p22 + q * dt * dt
        s = p11 + r
        g1, g2 = p11 / s, p12 / s
        p11, p12, p22 = p11 - g1 * p11, p12 - g1 * p12, p22 - g2 * p12
    return p11, p12, p22
