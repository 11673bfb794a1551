"""The Hall chain as a designed part: its figures against hand arithmetic from the datasheet formula,
and the chains the spec check refuses (the user's report of issue 20) and lets fly (the paper ARQ)."""

from __future__ import annotations

import dataclasses
import itertools
import math

import pytest
from specfiles import edit_spec, refused

from arq_bench.cli import main
from arq_bench.errors import ArqError
from arq_bench.parts.hall import (
    NOISE_SIGMAS,
    HallChainDesign,
    arm_factor,
    calibration_table,
    disc_magnet_field_t,
    disc_magnet_gradient_t_per_m,
    hall_figures,
    hall_fit_problem,
    saturated_from_m,
    tare_shift,
    threshold_compression_m,
)
from arq_bench.spec import load_spec
from arq_bench.spec.consistency import hall_design_figures


@pytest.fixture(scope="module")
def spec():
    return load_spec()


@pytest.fixture(scope="module")
def figures(spec):
    return hall_design_figures(spec)


def test_field_of_the_papers_magnet_at_its_full_stroke_gap_by_hand():
    # 6 x 3 mm N35 disc (Br 1.2 T, R 3 mm, L 3 mm) at 2.5 mm: Br/2 [(z+L)/sqrt(R^2+(z+L)^2) - z/sqrt(R^2+z^2)]
    # = 0.6 [5.5/sqrt(9 + 30.25) - 2.5/sqrt(9 + 6.25)] = 0.6 [5.5/6.26498 - 2.5/3.90512] = 0.6 (0.877896 - 0.640184)
    assert disc_magnet_field_t(0.0025, 1.2, 0.003, 0.003) == pytest.approx(0.6 * (0.877896 - 0.640184), rel=1e-5)
    # ... and at rest, 2.5 + 12 mm: 0.6 [17.5/sqrt(9 + 306.25) - 14.5/sqrt(9 + 210.25)]
    # = 0.6 [17.5/17.755281 - 14.5/14.807093] = 0.6 (0.98562225 - 0.97926042)
    assert disc_magnet_field_t(0.0145, 1.2, 0.003, 0.003) == pytest.approx(0.6 * (0.98562225 - 0.97926042), rel=1e-5)


@pytest.mark.parametrize("z", [0.0005, 0.0025, 0.008, 0.0145, 0.03])
def test_field_slope_closed_form_is_the_fields_derivative(z):
    h = 1e-7
    numeric = (disc_magnet_field_t(z + h, 1.2, 0.003, 0.003) - disc_magnet_field_t(z - h, 1.2, 0.003, 0.003)) / (2 * h)
    assert disc_magnet_gradient_t_per_m(z, 1.2, 0.003, 0.003) == pytest.approx(numeric, rel=1e-6)
    assert numeric < 0


def test_rest_and_full_stroke_counts_of_the_paper_arq_by_hand(spec, figures):
    # A1302 at 5 V: 2.5 V + 13 V/T x B; 10-bit ADC over 5 V: floor(V / 5 x 1024).
    b_rest = 0.6 * (17.5 / math.sqrt(9 + 17.5 ** 2) - 14.5 / math.sqrt(9 + 14.5 ** 2))
    b_full = 0.6 * (5.5 / math.sqrt(9 + 5.5 ** 2) - 2.5 / math.sqrt(9 + 2.5 ** 2))
    v_rest, v_full = 2.5 + 13.0 * b_rest, 2.5 + 13.0 * b_full
    assert figures.rest_volts == pytest.approx(v_rest, rel=1e-9)
    assert figures.full_volts == pytest.approx(v_full, rel=1e-9)
    assert (figures.rest_count, figures.full_count) == (math.floor(v_rest / 5 * 1024), math.floor(v_full / 5 * 1024))
    assert (figures.rest_count, figures.full_count) == (522, 891)
    assert figures.saturation == "" and figures.saturated_from_m is None  # 4.35 V < 4.7 V at full stroke


def test_counts_per_mm_is_the_slope_of_the_counts_over_the_travel(spec, figures):
    chain = HallChainDesign.of_spec(spec)
    for q, value in ((0.0, figures.counts_per_mm_rest), (0.006, figures.counts_per_mm_mid),
                     (0.012, figures.counts_per_mm_full)):
        numeric = (chain.exact_counts(q + 1e-6) - chain.exact_counts(q - 1e-6)) / 2e-3  # counts per mm
        assert value == pytest.approx(numeric, rel=1e-5)
    # The field falls steeply with the gap: ~100 times finer at full stroke than at rest.
    assert figures.counts_per_mm_rest < 2.1 < 50 * figures.counts_per_mm_rest < figures.counts_per_mm_full


def test_ripple_and_noise_in_counts_by_hand(spec, figures):
    cap = math.sqrt(spec.rotors.pwm_cap_fraction)  # the fastest in flight: thrust ~ speed^2
    assert figures.flight_motor_fraction == pytest.approx(cap) == pytest.approx(math.sqrt(2 / 4.58))
    lsb = 5.0 / 1024
    assert figures.ripple_flight_counts == pytest.approx(0.005 * cap * figures.rest_volts / lsb)
    assert figures.ripple_full_counts == pytest.approx(0.005 * figures.rest_volts / lsb)
    assert figures.noise_counts == pytest.approx(150e-6 / lsb)
    # in d near rest: counts over (counts per mm at rest x 12 mm)
    assert figures.ripple_flight_d == pytest.approx(figures.ripple_flight_counts / (figures.counts_per_mm_rest * 12))


def test_the_paper_arq_reads_well_below_the_threshold_at_rest_after_the_tare(figures):
    # Its own chain: rest at 522.16 counts, ripple 1.73 counts at the PWM cap's speed: the peak reads 524,
    # two counts up: the calibration's second step, d 0.075 (the smallest compression that makes 524).
    assert figures.rest_d_nominal == pytest.approx(0.075)
    assert 0.0 < figures.rest_d_worst < figures.threshold == 0.1
    assert figures.margin == pytest.approx(figures.threshold - figures.rest_d_worst)
    assert figures.arm_factor == pytest.approx(math.sqrt(2))
    # Without a tare the sensor's tolerance (quiescent +-4 %, sensitivity +-23 %) is dozens of counts:
    assert figures.untared_rest_d[1] > 0.3
    # A push of ~1.3 mm (d 0.11) reads above the threshold.
    assert 0.0012 < figures.threshold_compression_m < 0.0014
    assert figures.problem() == ""


def test_arm_factor_of_an_x_is_two_neighbours():
    assert arm_factor((-45, 45, 135, -135)) == pytest.approx(math.sqrt(2))
    assert arm_factor((0, 120, 240)) == pytest.approx(1.0)


def test_the_tare_shift_rounds_the_mean_to_a_whole_count():
    assert tare_shift(521.6, 522) == 0 and tare_shift(521.4, 522) == -1 and tare_shift(532.5, 522) == 11


def test_the_users_twenty_mm_stroke_is_refused_at_load_in_one_line():
    # The report: the paper's 6 x 3 mm magnet at 2.5 mm with a 20 mm stroke read d = 0.1025 at rest.
    with pytest.raises(ArqError) as info:
        load_spec(overrides={"geometry.stroke_m": 0.020})
    msg = str(info.value)
    assert "\n" not in msg
    assert "hall:" in msg and "not below detection.threshold 0.1" in msg
    assert "d 0.103 as specified" in msg and "0.38 counts per mm at rest" in msg
    for fix in ("a larger magnet", "geometry.hall_gap_at_full_stroke_m", "geometry.stroke_m"):
        assert fix in msg


def test_a_weak_sensor_on_a_long_stroke_is_refused_for_the_motors_ripple():
    weak_long = {"hall.sensitivity_v_per_t": 10.0, "geometry.stroke_m": 0.016}
    with pytest.raises(ArqError, match="the motors' ripple is 1.7. counts at the PWM cap's speed"):
        load_spec(overrides=weak_long)
    # The same chain with quiet motors loads: the ripple is what it cannot tell from a push.
    quiet = load_spec(overrides={**weak_long, "hall.motor_interference_fraction": 0.0})
    f = hall_design_figures(quiet)
    assert f.rest_d_worst < 0.1 and f.ripple_flight_counts == 0.0


def test_a_chain_saturated_at_rest_is_refused():
    # A 20 x 10 mm magnet before a 5 mV/G sensor: 2.5 V + 50 V/T x 0.062 T at rest, past the 4.7 V rail.
    with pytest.raises(ArqError, match="at rest the sensor's output .5.5. V. is at its swing's end"):
        load_spec(overrides={"dimensions.magnet_radius_m": 0.01, "dimensions.magnet_thickness_m": 0.01,
                             "hall.sensitivity_v_per_t": 50.0})


def test_saturation_near_full_stroke_is_reported_not_refused(spec):
    # The A1302 at the top of its sensitivity (+23 %) reaches its rail in the last 0.1 mm.
    f = hall_design_figures(load_spec(overrides={"hall.sensitivity_v_per_t": 16.0}))
    assert f.problem() == "" and 0.0115 < f.saturated_from_m < 0.012


def _varied_chains(spec):
    """The paper's chain with its magnet, gap and sensor moved far, each with a threshold of 0.1 or
    1: chains that fit, saturate (at rest, before the threshold), read one count over the stroke,
    and that no compression takes above the threshold."""
    base = HallChainDesign.of_spec(spec)
    return [(dataclasses.replace(base, magnet_remanence_t=br, sensitivity_v_per_t=sens, gap_at_full_stroke_m=gap,
                                 quiescent_fraction=q), threshold)
            for br, sens, gap, q, threshold in itertools.product((0.002, 0.02, 1.2, 3.0), (2.0, 13.0, 60.0),
                                                                  (0.0005, 0.0025, 0.01), (0.2, 0.5, 0.9), (0.1, 1.0))]


def test_the_sweep_is_the_raw_volts_point_by_point(spec):
    for chain in [HallChainDesign.of_spec(spec), *(c for c, _ in _varied_chains(spec)[::25])]:
        for points in (400, 2000, 7):
            sweep = list(chain.raw_volts_sweep(points))
            assert len(sweep) == points + 1
            assert sweep == [(chain.stroke_m * i / points, chain.raw_volts(chain.stroke_m * i / points))
                             for i in range(points + 1)]  # (exactly: the same operations)


def test_the_scans_find_what_a_point_by_point_loop_finds(spec):
    """Saturation and the threshold's compression from the sweep, against the definitions written out
    point by point with :meth:`raw_volts` and :meth:`counts_at` (a second method)."""
    checked = {"saturated": 0, "threshold": 0}
    for chain, threshold in _varied_chains(spec)[::3]:
        lo, hi = chain.swing_v
        top = min(hi, chain.adc_reference_v)
        grid = [chain.stroke_m * i / 2000 for i in range(2001)]
        expected = next((q for q in grid if chain.raw_volts(q) >= top or chain.raw_volts(q) <= lo), None)
        assert saturated_from_m(chain) == expected
        checked["saturated"] += expected is not None
        cal = calibration_table(chain)
        if cal is not None:
            shift = chain.counts_at(0.0) - cal.rest_count
            expected = next((q for q in grid if cal.to_d(chain.counts_at(q) - shift) > threshold), None)
            assert threshold_compression_m(chain, cal, threshold) == expected
            checked["threshold"] += expected is not None
    assert min(checked.values()) > 5  # (both found, and not found, in the chains checked)


def test_the_as_built_check_is_the_figures_own_answer_without_the_rest_margin(spec):
    """hall_fit_problem (what a drawn robot's arms are checked with) against the full figures'
    problem(rest_margin=False), over chains of every kind of answer."""
    answers = []
    for chain, threshold in _varied_chains(spec):
        expected = hall_figures(chain, spec.geometry.arm_angles_deg, threshold, 0.9).problem(rest_margin=False)
        assert hall_fit_problem(chain, threshold) == expected
        answers.append(expected)
    kinds = {a[:12] for a in answers}  # it fits; it saturates at rest, or before the threshold; one count; never reads
    assert {"", "at rest the ", "the count do", "no compressi"} <= kinds and any(a.startswith("from ") for a in answers)


def test_the_rest_reading_over_every_position_within_its_count_bounds_the_nominal(spec, figures):
    chain = HallChainDesign.of_spec(spec)
    cal = calibration_table(chain)
    # Hand check of the nominal rest: floor(x + ripple + 5 sigma) with x the exact rest count.
    x = chain.exact_counts(0.0)
    peak = math.floor(x + figures.ripple_flight_counts + NOISE_SIGMAS * figures.noise_counts)
    assert peak == 524 and cal.to_d(peak) == figures.rest_d_nominal
    assert figures.rest_d_worst >= figures.rest_d_nominal
    # Quiet motors and no noise: nothing moves the reading off its rest count.
    still = hall_figures(chain.__class__(**{**chain.__dict__, "motor_interference_fraction": 0.0,
                                              "noise_rms_v": 0.0}), spec.geometry.arm_angles_deg, 0.1, 0.5)
    assert still.rest_d_nominal == 0.0


@pytest.mark.parametrize("argv", [["rig", "run", "wall_one_arm", "--trials", "1"], ["springs", "size"]],
                         ids=["rig run", "springs size"])
def test_the_users_spec_file_is_refused_by_the_commands_that_fly_or_size_it(tmp_path, capsys, argv):
    ws = tmp_path / "ws"
    assert main(["init", str(ws)]) == 0
    path = edit_spec(ws, (r"^stroke_m = \{ value = 0\.012", "stroke_m = { value = 0.020"), name="long.toml")
    refused(ws, capsys, [*argv, "--spec", str(path)], "not below detection.threshold 0.1")
