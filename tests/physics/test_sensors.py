"""Motion capture, attitude estimate and IMU: rates, latency, noise and determinism."""

from __future__ import annotations

import math
import statistics

import pytest
from specfiles import effects_off

from arq_bench.physics.sensors import AttitudeEstimate, G, Imu, Mocap
from arq_bench.spec import load_spec

LEVEL = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


@pytest.fixture(scope="module")
def spec():
    return effects_off()  # (the sensors' base models; the [fidelity] ones below turn theirs on)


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


# -- fidelity: the IMU's full scale and the motion capture's Wi-Fi link -------------------------------

def test_the_clipping_ranges_are_the_full_scales_px4_programs():
    """+-16 g and +-2000 deg/s (the ICM-20689 and BMI055 drivers of PX4)."""
    imu = load_spec().imu
    assert imu.accel_range_m_s2 == pytest.approx(16 * 9.80665, abs=0.01)
    assert imu.gyro_range_rad_s == pytest.approx(math.radians(2000), abs=1e-3)


def test_a_clipping_imu_saturates_exactly_at_its_full_scale_and_passes_what_is_inside():
    spec = effects_off({"fidelity.imu_clipping": True})
    imu = Imu(spec, noise=False)
    fa, fg = spec.imu.accel_range_m_s2, spec.imu.gyro_range_rad_s
    s = imu.sample(0.0, (-30 * G, 25 * G, 0.0), LEVEL, (50.0, -0.5 * fg, -80.0))
    assert s.specific_force == (-fa, fa, G) and s.rates == (fg, -0.5 * fg, -fg)
    assert imu.clipped == 1
    inside = imu.sample(0.0, (0.5 * fa, 0.0, 0.0), LEVEL, (0.9 * fg, 0.0, 0.0))
    assert inside.specific_force == (0.5 * fa, 0.0, G) and inside.rates == (0.9 * fg, 0.0, 0.0)
    assert imu.clipped == 1


def test_without_the_switch_the_imu_reads_beyond_its_full_scale(spec):
    imu = Imu(spec, noise=False)
    assert imu.sample(0.0, (-30 * G, 0.0, 0.0), LEVEL, (50.0, 0.0, 0.0)).specific_force[0] == -30 * G


def _link(fraction, burst, jitter=0.0):
    return effects_off({"fidelity.mocap_link": True, "odometry.mocap_dropout_fraction": fraction,
                        "odometry.mocap_dropout_burst": burst, "odometry.mocap_jitter_s": jitter})


def _runs(lost):
    runs, n = [], 0
    for x in lost + [False]:
        if x:
            n += 1
        elif n:
            runs.append(n)
            n = 0
    return runs


def test_the_link_loses_the_stated_share_of_samples_in_runs_of_the_stated_mean_length():
    spec = _link(0.05, 4.0)
    mocap = Mocap(spec, seed=11, noise=False)
    n = 40000
    lost = []
    for k in range(n):
        before = mocap.lost
        mocap.sample(k * 0.01, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
        lost.append(mocap.lost > before)
    share = sum(lost) / n
    runs = _runs(lost)
    # Four standard errors: of a two-state Markov chain's share (the binomial variance times
    # (1 + l) / (1 - l), l = 1 - p_start - p_end), and of the mean of geometric runs (variance L (L - 1)).
    p_end = 1 / 4.0
    lam = 1 - 0.05 / (4.0 * 0.95) - p_end
    assert share == pytest.approx(0.05, abs=4 * math.sqrt(0.05 * 0.95 / n * (1 + lam) / (1 - lam)))
    assert statistics.fmean(runs) == pytest.approx(4.0, abs=4 * math.sqrt(4.0 * 3.0 / len(runs)))


def test_the_link_delays_by_the_latency_plus_an_exponential_jitter_and_delivers_in_order():
    spec = _link(0.0, 1.0, jitter=0.004)
    mocap = Mocap(spec, seed=2, noise=False)
    for k in range(20000):
        mocap.sample(k * 0.01, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    arrivals = [s.t_arrival_s - s.t_sample_s for s in mocap.queue]
    extra = [a - spec.odometry.mocap_latency_s for a in arrivals]
    assert min(extra) >= 0.0
    assert statistics.fmean(extra) == pytest.approx(0.004, rel=0.05)  # (rarely held back: 4 ms << 10 ms)
    times = [s.t_arrival_s for s in mocap.queue]
    assert times == sorted(times)


def test_a_link_that_loses_nothing_and_adds_no_jitter_is_the_plain_motion_capture(spec):
    a, b = Mocap(_link(0.0, 1.0), seed=4), Mocap(spec, seed=4)
    for m in (a, b):
        for k in range(50):
            m.sample(k * 0.01, (1.0, 2.0, 3.0), (0.1, 0.2, 0.3))
    assert list(a.queue) == list(b.queue)
