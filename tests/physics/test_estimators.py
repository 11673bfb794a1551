"""PX4's estimates beyond the truth: the gyro low-pass, the gyro-integrated attitude, the local
position EKF; each against an independent reference (scipy's filter design and Riccati solver,
closed forms, a second integration)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import linalg, signal
from specfiles import effects_off

from arq_bench.physics.estimators import (
    BADACC_PROCESS_NOISE_M_S2,
    GyroAttitudeEstimate,
    LocalPositionEstimate,
    RateLowPass,
    steady_covariance,
)
from arq_bench.physics.sensors import G, ImuSample, MocapSample

LEVEL = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


def _spec(**overrides):
    return effects_off(overrides)  # (each model alone, with the switches the test names)


# -- the gyro low-pass -----------------------------------------------------------------------------

def test_rate_low_pass_is_scipys_second_order_butterworth():
    lp = RateLowPass(500.0, 30.0)
    b, a = signal.butter(2, 30.0, btype="low", fs=500.0)  # bilinear, cut-off prewarped
    assert (lp.b0, lp.b1, lp.b2) == pytest.approx(tuple(b), rel=1e-12)
    assert (1.0, lp.a1, lp.a2) == pytest.approx(tuple(a), rel=1e-12)


def test_rate_low_pass_passes_3_db_less_at_its_cut_off_and_is_at_rest_on_its_first_sample():
    lp = RateLowPass(500.0, 30.0)
    n = np.arange(2000)
    x = np.sin(2 * math.pi * 30.0 * n / 500.0)
    y = [lp.apply((xi, 0.0, 1.0)) for xi in x]
    amplitude = max(abs(v[0]) for v in y[1000:])
    assert amplitude == pytest.approx(10 ** (-3.0103 / 20), rel=2e-3)
    assert all(v[2] == pytest.approx(1.0, abs=1e-12) for v in y)  # a constant passes from the first sample


# -- the gyro-integrated attitude ------------------------------------------------------------------

def _gyro(t, rates):
    return ImuSample(t, (0.0, 0.0, G), rates)


def test_the_integrated_attitude_follows_a_constant_rate_as_its_closed_form():
    spec = _spec(**{"odometry.attitude_aiding_time_s": 100.0})  # (aiding negligible over 0.2 s)
    est = GyroAttitudeEstimate(spec)
    est._alpha = 0.0  # no aiding at all: pure integration
    w = (0.3, -0.2, 0.5)
    dt = 1.0 / spec.imu.rate_hz
    for k in range(100):
        est.on_imu(_gyro(k * dt, w), (1.0, 0.0, 0.0, 0.0))
    angle = 100 * dt * math.sqrt(sum(x * x for x in w))
    axis = [x / math.sqrt(sum(y * y for y in w)) for x in w]
    expected = (math.cos(angle / 2), *(a * math.sin(angle / 2) for a in axis))
    assert est.q == pytest.approx(expected, abs=1e-12)


def test_a_clipped_gyro_leaves_the_estimate_behind_by_what_it_missed_and_the_aiding_takes_it_out():
    spec = _spec(**{"fidelity.imu_clipping": True})
    rng, tau = spec.imu.gyro_range_rad_s, spec.odometry.attitude_aiding_time_s
    est = GyroAttitudeEstimate(spec)
    dt = 1.0 / spec.imu.rate_hz
    true_rate = 50.0  # rad/s about x, above the +-34.9 rad/s full scale, for 10 ms
    angle = 0.0
    for k in range(5):
        angle += true_rate * dt
        est.on_imu(_gyro(k * dt, (min(true_rate, rng), 0.0, 0.0)), (math.cos(angle / 2), math.sin(angle / 2), 0, 0))
    missed = 5 * dt * (true_rate - rng)
    err = angle - 2 * math.atan2(est.q[1], est.q[0])
    assert err == pytest.approx(missed, rel=0.02)  # (the aiding has taken 10 ms / tau of it)
    # Then still: the error decays as exp(-t / tau) (a first-order correction of dt / tau a sample).
    n = round(tau / dt)
    for k in range(n):
        est.on_imu(_gyro((5 + k) * dt, (0.0, 0.0, 0.0)), (math.cos(angle / 2), math.sin(angle / 2), 0, 0))
    left = angle - 2 * math.atan2(est.q[1], est.q[0])
    assert left == pytest.approx(err * math.exp(-1.0), rel=0.01)


def test_the_rates_the_inner_loop_gets_are_the_gyros_less_its_learnt_bias():
    spec = _spec()
    est = GyroAttitudeEstimate(spec, gyro_bias=(0.01, -0.02, 0.03))
    est.on_imu(_gyro(0.0, (0.11, 0.18, 0.33)), (1.0, 0.0, 0.0, 0.0))
    assert est.estimate(None, None)[1] == pytest.approx((0.1, 0.2, 0.3), abs=1e-15)


# -- the local position estimate -------------------------------------------------------------------

def test_the_filters_steady_covariance_solves_the_discrete_riccati_equation():
    """Against scipy's DARE for the filter that predicts at the IMU rate and measures position every
    IMU steps ``m``: the prediction over one measurement period, with the noise it accumulates."""
    dt, q, r, m = 0.002, 0.35 ** 2, 0.1 ** 2, 5
    p11, p12, p22 = steady_covariance(dt, q, r, m * dt)
    f1 = np.array([[1.0, dt], [0.0, 1.0]])
    q1 = q * np.array([[dt ** 4 / 4, dt ** 3 / 2], [dt ** 3 / 2, dt ** 2]])
    f, qm = np.eye(2), np.zeros((2, 2))
    for _ in range(m):
        f, qm = f1 @ f, f1 @ qm @ f1.T + q1
    h = np.array([[1.0, 0.0]])
    prior = linalg.solve_discrete_are(f.T, h.T, qm, np.array([[r]]))  # before a measurement
    k = prior @ h.T / (h @ prior @ h.T + r)
    posterior = (np.eye(2) - k @ h) @ prior
    assert (p11, p12, p22) == pytest.approx((posterior[0, 0], posterior[0, 1], posterior[1, 1]), rel=1e-6)


def _ekf(spec, clipping=False):
    lp = LocalPositionEstimate(spec)
    lp.start(0.0, (0.0, 0.0, 1.0), (1.0, 0.0, 0.0))
    return lp


def test_with_an_exact_accelerometer_the_estimate_follows_a_constant_acceleration_exactly():
    spec = _spec()
    lp = _ekf(spec)
    dt, a = 1.0 / spec.imu.rate_hz, 3.0
    for k in range(1, 251):
        lp.on_imu(ImuSample(k * dt, (a, 0.0, G), (0.0, 0.0, 0.0)), LEVEL)
    t = 250 * dt
    assert lp.v == pytest.approx([1.0 + a * t, 0.0, 0.0], abs=1e-12)
    assert lp.p == pytest.approx([t + 0.5 * a * t * t, 0.0, 1.0], abs=1e-12)


def test_a_clipped_accelerometer_misses_the_speed_change_beyond_its_range_and_inflates_the_noise():
    spec = _spec(**{"fidelity.imu_clipping": True})
    lp = _ekf(spec)
    rng, dt = spec.imu.accel_range_m_s2, 1.0 / spec.imu.rate_hz
    a_true = -30 * G  # a 30 g stop along x for 10 ms, read at the full scale
    p22 = lp._cov[2]
    for k in range(1, 6):
        lp.on_imu(ImuSample(k * dt, (max(a_true, -rng), 0.0, G), (0.0, 0.0, 0.0)), LEVEL)
    v_true = 1.0 + a_true * 5 * dt
    assert lp.v[0] - v_true == pytest.approx((-rng - a_true) * 5 * dt, rel=1e-9)
    assert lp.clipped_samples == 5
    # Each clipped sample adds EKF2's bad-accelerometer noise to the velocity variance.
    assert lp._cov[2] - p22 == pytest.approx(5 * (BADACC_PROCESS_NOISE_M_S2 * dt) ** 2, rel=1e-6)


def test_a_delayed_position_is_fused_at_its_own_time_as_a_second_filter_run_from_then_gives():
    """The correction carried forward through the kinematics equals re-running the prediction from
    the corrected state at the measurement's time with the same accelerometer samples."""
    spec = _spec()
    dt = 1.0 / spec.imu.rate_hz
    lp = _ekf(spec)
    accels = [2.0 * math.sin(0.3 * k) for k in range(1, 41)]
    for k, a in enumerate(accels, 1):
        lp.on_imu(ImuSample(k * dt, (a, 0.0, G), (0.0, 0.0, 0.0)), LEVEL)
    k_s = 25  # the measurement was taken at the 25th sample's time
    _, p_then, v_then = lp.history[k_s]
    p11, p12, _ = lp._cov
    z = p_then[0] + 0.05
    lp.fuse(MocapSample(k_s * dt, 40 * dt, (z, 0.0, 1.0), (0.0, 0.0, 0.0)))
    s = p11 + spec.odometry.ekf_position_noise_m ** 2
    g1, g2 = p11 / s, p12 / s
    p, v = p_then[0] + g1 * 0.05, v_then[0] + g2 * 0.05
    for a in accels[k_s:]:
        p, v = p + v * dt + 0.5 * a * dt * dt, v + a * dt
    assert lp.p[0] == pytest.approx(p, abs=1e-12)
    assert lp.v[0] == pytest.approx(v, abs=1e-12)


def test_the_estimate_reaches_the_companion_at_the_mavlink_rate_after_its_delay():
    spec = _spec()
    lp = _ekf(spec)
    dt = 1.0 / spec.imu.rate_hz
    got = []
    for k in range(1, 1001):  # 2 s
        lp.on_imu(ImuSample(k * dt, (0.0, 0.0, G), (0.0, 0.0, 0.0)), LEVEL)
        s = lp.arrived(k * dt)
        if s is not None:
            got.append(s)
    rate = spec.odometry.local_position_rate_hz
    assert len(got) == pytest.approx(2.0 * rate, abs=1)
    gaps = np.diff([s.t_sample_s for s in got])
    assert np.all(np.abs(gaps - 1.0 / rate) <= dt + 1e-9)  # on the rate's grid, to one IMU sample
    assert all(s.t_arrival_s - s.t_sample_s == pytest.approx(spec.odometry.mavlink_delay_s) for s in got)


def test_the_stream_starts_at_its_phase_and_each_trial_draws_its_own():
    """The first estimate is published phase x period after the start (then on that grid); the
    simulation draws the phase from the trial's seed: the same for a seed, spread over the period
    across seeds (a collision then meets estimates of every age, as a flight controller's clock
    has no relation to it)."""
    spec = _spec()
    dt, period = 1.0 / spec.imu.rate_hz, 1.0 / spec.odometry.local_position_rate_hz
    for phase in (0.0, 0.3, 0.9):
        lp = LocalPositionEstimate(spec, phase=phase)
        lp.start(0.0, (0.0, 0.0, 1.0), (0.0, 0.0, 0.0))
        sent = []
        for k in range(1, 60):
            lp.on_imu(ImuSample(k * dt, (0.0, 0.0, G), (0.0, 0.0, 0.0)), LEVEL)
            sent += [s.t_sample_s for s in lp.outbox if s.t_sample_s not in sent]
        assert sent[0] == pytest.approx(max(dt, phase * period), abs=dt + 1e-9)
        assert np.diff(sent) == pytest.approx([period] * (len(sent) - 1), abs=dt + 1e-9)
    with pytest.raises(ValueError, match="phase"):
        LocalPositionEstimate(spec, phase=1.0)

    from arq_bench.physics.sim import Simulation
    from arq_bench.physics.world import World

    flown = effects_off({"fidelity.ekf_odometry": True})

    def phase_of(seed):
        world = World(flown)
        try:
            return Simulation.for_spec(world, None, seed=seed).local_position._phase
        finally:
            world.close()

    assert phase_of(3) == phase_of(3)
    phases = [phase_of(s) for s in range(12)]
    assert len(set(phases)) == 12 and min(phases) < 0.25 and max(phases) > 0.75
