"""Hall channel faults as the companion computer would see them, and what the calibration makes
of readings no compression can produce."""

from __future__ import annotations

import math
import statistics

import pytest

from arq_bench.physics.hall import FAULT_KINDS, HallChain, HallFault, bench_calibration
from arq_bench.spec import load_spec


@pytest.fixture(scope="module")
def spec():
    return load_spec()


def _counts(spec, fault, q=0.004, n=200):
    chain = HallChain(spec, seed=3, faults=(fault,))
    return [chain.sample(0.5 + 0.005 * k, [q] * 4, [0.0] * 4).counts for k in range(n)]


def test_every_fault_kind_reads_as_it_says(spec):
    clean = HallChain(spec, seed=3)
    rest = clean.to_counts(clean.voltage(0.0))
    pushed = clean.to_counts(clean.voltage(0.004))
    assert all(math.isnan(r[1]) for r in _counts(spec, HallFault("nan", 1, 0.0, 9.0)))
    assert all(r[1] is None for r in _counts(spec, HallFault("dropped", 1, 0.0, 9.0)))
    assert all(r[1] == 700 for r in _counts(spec, HallFault("stuck", 1, 0.0, 9.0, 700)))
    assert all(r[1] == rest for r in _counts(spec, HallFault("stuck_at_rest", 1, 0.0, 9.0)))
    # The other channels read the push as a clean chain does.
    assert {r[0] for r in _counts(spec, HallFault("nan", 1, 0.0, 9.0))} <= {pushed - 2, pushed - 1, pushed,
                                                                           pushed + 1, pushed + 2}
    # 0.5 V rms of noise is about 100 counts rms (4.9 mV a count); 0.3 V of offset about 61 counts.
    noisy = [r[1] for r in _counts(spec, HallFault("noise", 1, 0.0, 9.0, 0.5), n=2000)]
    per_count = spec.hall.adc_reference_v / 2 ** spec.hall.adc_bits
    assert statistics.pstdev(noisy) == pytest.approx(0.5 / per_count, rel=0.25)  # (clipped at the rails)
    shifted = [r[1] for r in _counts(spec, HallFault("offset", 1, 0.0, 9.0, 0.3))]
    assert statistics.fmean(shifted) - pushed == pytest.approx(0.3 / per_count, abs=3)


def test_a_fault_acts_only_in_its_window(spec):
    chain = HallChain(spec, seed=3, faults=(HallFault("dropped", 2, 1.0, 2.0),))
    assert chain.sample(0.995, [0.0] * 4, [0.0] * 4).counts[2] is not None
    assert chain.sample(1.0, [0.0] * 4, [0.0] * 4).counts[2] is None
    assert chain.sample(2.0, [0.0] * 4, [0.0] * 4).counts[2] is not None


def test_an_unknown_fault_or_one_without_its_value_is_refused():
    with pytest.raises(ValueError, match="unknown Hall fault"):
        HallFault("burst", 0, 0.0, 1.0)
    with pytest.raises(ValueError, match="needs its value"):
        HallFault("offset", 0, 0.0, 1.0)
    assert FAULT_KINDS == ("nan", "dropped", "stuck", "stuck_at_rest", "noise", "offset")


def test_readings_outside_the_calibration_read_outside_zero_to_one_by_their_distance(spec):
    cal = bench_calibration(spec)
    rest, full = cal.counts[0], cal.counts[-1]
    span = full - rest
    assert cal.to_d(rest) == 0.0 and cal.to_d(full) == 1.0
    # A couple of counts of noise stay within a few thousandths ...
    assert cal.to_d(rest - 2) == pytest.approx(-2 / span) and abs(cal.to_d(rest - 2)) < 0.01
    assert cal.to_d(full + 2) == pytest.approx(1 + 2 / span)
    # ... while the sensor at its output rail and the ADC at full scale read far beyond the stroke.
    chain = HallChain(spec)
    rail = chain.to_counts(spec.hall.output_max_v)
    assert cal.to_d(rail) == pytest.approx(1 + (rail - full) / span) and cal.to_d(rail) > 1.1
    assert cal.to_d(2 ** spec.hall.adc_bits - 1) > 1.3
    assert cal.to_d(0) < -1.0
    assert math.isnan(cal.to_d(math.nan))


def test_rest_readings_before_the_trial_carry_a_fault_from_the_start_and_leave_the_trials_noise(spec):
    """The hover a warm-started trial takes as flown (for the tare): the arms at rest at the Hall rate
    up to t = 0, with a fault that starts at t = 0 already there, from a noise stream of its own."""
    offset = HallFault("offset", 0, 0.0, math.inf, 0.03)  # 6 counts
    chain = HallChain(spec, seed=3, faults=(offset,))
    readings = chain.rest_readings(40, 0.0, 1100.0)
    assert len(readings) == 40 and readings[-1].t_sample_s == pytest.approx(-0.005)
    assert readings[0].t_sample_s == pytest.approx(-0.2)
    clean = HallChain(spec, seed=3)
    rest = clean.to_counts(clean.voltage(0.0))
    assert statistics.mean(r.counts[0] for r in readings) == pytest.approx(rest + 6, abs=1.0)
    assert statistics.mean(r.counts[1] for r in readings) == pytest.approx(rest, abs=1.0)
    # The trial's own samples are those it had without the readings before it (10 counts of noise on
    # channel 3 make any shared draw show).
    loud = HallFault("noise", 2, 0.0, math.inf, 0.05)
    chain = HallChain(spec, seed=3, faults=(offset, loud))
    chain.rest_readings(40, 0.0, 1100.0)
    plain = HallChain(spec, seed=3, faults=(offset, loud))
    assert [chain.sample(0.005 * k, [0.002] * 4, [1100.0] * 4).counts for k in range(50)] == \
        [plain.sample(0.005 * k, [0.002] * 4, [1100.0] * 4).counts for k in range(50)]
