"""Motion capture, attitude estimate and IMU: rates, latency, noise and determinism."""

from __future__ import annotations

import statistics

import pytest

from arq_bench.physics.sensors import AttitudeEstimate, G, Imu, Mocap
from arq_bench.spec import load_spec

LEVEL = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


@pytest.fixture(scope="module")
def spec():
    return load_spec()


def test_mocap_samples_arrive_after_the_latency(spec):
    mocap = Mocap(spec, noise=False)
    mocap.sample(0.0, (1.0, 2.0, 3.0), (0.1, 0.0, 0.0))
    assert mocap.arrived(spec.odometry.mocap_latency_s - 1e-4) is None
    s = mocap.arrived(spec.odometry.mocap_latency_s)
    assert s.position == (1.0, 2.0, 3.0) and s.t_sample_s == 0.0


def test_mocap_noise_has_the_stated_spread(spec):
    mocap = Mocap(spec, seed=3)
    xs = []
    for k in range(4000):
        mocap.sample(k * 0.01, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
        xs.append(mocap.arrived(k * 0.01 + 1.0).position[0])
    assert statistics.pstdev(xs) == pytest.approx(spec.odometry.mocap_position_noise_m, rel=0.05)
    assert abs(statistics.fmean(xs)) < 4 * spec.odometry.mocap_position_noise_m / 4000**0.5


def test_imu_reads_plus_g_up_when_hovering_and_zero_in_free_fall(spec):
    imu = Imu(spec, noise=False)
    assert imu.sample(0.0, (0.0, 0.0, 0.0), LEVEL, (0.0, 0.0, 0.0)).specific_force == (0.0, 0.0, G)
    assert imu.sample(0.0, (0.0, 0.0, -G), LEVEL, (0.0, 0.0, 0.0)).specific_force == (0.0, 0.0, 0.0)


def test_imu_turns_world_acceleration_into_the_body_frame(spec):
    imu = Imu(spec, noise=False)
    yawed_90 = ((0.0, -1.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 1.0))  # body x points along world y
    f = imu.sample(0.0, (0.0, 2.0, 0.0), yawed_90, (0.0, 0.0, 0.0)).specific_force
    assert f == pytest.approx((2.0, 0.0, G))


def test_attitude_estimate_without_noise_is_the_truth(spec):
    est = AttitudeEstimate(spec, noise=False)
    q, w = est.estimate((0.9, 0.1, 0.2, 0.3), (0.1, 0.2, 0.3))
    assert q == (0.9, 0.1, 0.2, 0.3) and w == (0.1, 0.2, 0.3)


def test_same_seed_same_noise_and_sensors_draw_independent_streams(spec):
    a, b, c = Imu(spec, seed=5), Imu(spec, seed=5), Imu(spec, seed=6)
    args = (0.0, (0.0, 0.0, 0.0), LEVEL, (0.0, 0.0, 0.0))
    assert [a.sample(*args) for _ in range(10)] == [b.sample(*args) for _ in range(10)]
    assert a.sample(*args) != c.sample(*args)
