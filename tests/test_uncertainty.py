"""Tolerances and draws: written or by default, refused where they cannot be drawn, drawn
reproducibly from the seed within their ± range, and flown (the drawn spec)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.stats import kstest
from specfiles import edit_spec, refused

from arq_bench.cli import main
from arq_bench.errors import ArqError
from arq_bench.spec import SpecError, load_spec
from arq_bench.spec.tolerance import DEFAULT_POSITION_TOLERANCE_M, DEFAULT_TOLERANCE, default_tolerance
from arq_bench.uncertainty import (
    Draw,
    check_drawable,
    check_drawn_robots,
    draw_values,
    drawn_robot,
    number,
    trial_draw,
    uncertain_numbers,
)


@pytest.fixture(scope="module")
def spec():
    return load_spec()


def _tolerances(spec) -> dict:
    return {u.field: u for u in uncertain_numbers(spec)}


def test_a_number_without_a_tolerance_gets_the_default_of_its_source(spec):
    u = _tolerances(spec)
    # One number of each source, with what cad/arq.toml says of it.
    for field, source in (("springs.damping_n_s_m", "assumed"), ("springs.stiffness_n_m", "calibrated"),
                          ("hall.magnet_remanence_t", "datasheet"), ("hall.supply_v", "paper"),
                          ("components.battery.mass_kg", "derived")):
        assert spec.provenance[field].source == source and spec.provenance[field].tolerance is None
        assert u[field].tolerance.relative == DEFAULT_TOLERANCE[source], field
    assert DEFAULT_TOLERANCE == {"paper": 0.02, "datasheet": 0.05, "derived": 0.05, "calibrated": 0.10,
                                 "assumed": 0.30}
    # A place has an absolute default (a relative spread of a zero coordinate would be none).
    place = u["components.battery.position_m"].tolerance
    assert place.relative is None and place.absolute == DEFAULT_POSITION_TOLERANCE_M["assumed"] == 0.005
    assert u["components.battery.position_m"].bounds()[2] == pytest.approx((-0.0415, -0.0315))


def test_the_software_the_shape_the_schedule_and_whole_numbers_are_exact_by_default(spec):
    drawn = set(_tolerances(spec))
    for field in ("control.k_x", "detection.threshold", "recovery.max_velocity_m_s", "rates.physics_hz",
                  "geometry.stroke_m", "dimensions.motor_radius_m", "components.battery.size_m",
                  "reference.total_mass_kg", "reference.max_thrust_to_weight", "rotors.spin", "rotors.pwm_cap_fraction",
                  "hall.rate_hz", "imu.rate_hz", "odometry.mocap_rate_hz",
                  "hall.adc_bits", "detection.samples_after_max", "imu.accel_range_m_s2", "imu.gyro_cutoff_hz",
                  "odometry.local_position_rate_hz", "odometry.ekf_accel_noise_m_s2",
                  "odometry.attitude_aiding_time_s"):
        assert field in spec.provenance and field not in drawn, field
    assert default_tolerance("control.k_x", "datasheet") is None
    # The rest of the spec's numbers are drawn: 66 of the paper ARQ's (the motors' and the
    # battery's, the rotor drag, the mocap link's latency and losses among them). The cage's
    # derived contact stiffness and load limit are drawn through their model's calibration factors
    # and the nylon's strength; its modulus and the sizing's series factor are written exact. The
    # rotors' thrust is their own (max_thrust_n); the PWM cap is a setting, never drawn.
    assert len(drawn) == 66
    assert {"contact.cage_contact_factor", "contact.cage_strength_factor", "materials.nylon.strength_pa"} <= drawn
    assert not {"contact.stiffness_n_m", "contact.cage_load_limit_n", "materials.nylon.youngs_modulus_pa",
                "contact.cage_series_factor", "rotors.pwm_cap_fraction"} & drawn
    assert {"rotors.motor_resistance_ohm", "rotors.drag_coefficient_kg_rad", "odometry.mocap_jitter_s",
            "odometry.mavlink_delay_s"} <= drawn
    assert {"springs.stiffness_n_m", "contact.cage_contact_factor", "materials.nylon.density_kg_m3",
            "parts.motor.mass_kg", "rigid.jig_mass_kg", "rotors.max_thrust_n"} <= drawn


def test_a_written_tolerance_replaces_the_default_and_leaves_the_values_hash(tmp_path, spec):
    path = edit_spec(tmp_path, (r'(damping_n_s_m = \{ value = 15.0, source = "assumed")(, note = "oil damper)',
                                r'\1, tolerance = 0.5\2'),
                     (r'(position_m = \{ value = \[0.0, 0.0, -0.0365\], source = "assumed")',
                      r'\1, tolerance_abs = 0.002'))
    mine = load_spec(path)
    assert mine.canonical_json == spec.canonical_json
    u = _tolerances(mine)
    assert u["springs.damping_n_s_m"].tolerance.relative == 0.5 and not u["springs.damping_n_s_m"].tolerance.default
    assert u["springs.damping_n_s_m"].bounds() == [(7.5, 22.5)]
    assert u["components.battery.position_m"].tolerance.absolute == 0.002


@pytest.mark.parametrize("edit,says", [
    ((r'(stiffness_n_m = \{ value = 12000.0, source = "calibrated")', r'\1, tolerance = 0.1, tolerance_abs = 5'),
     "springs.stiffness_n_m.tolerance_abs: give tolerance (relative) or tolerance_abs"),
    ((r'(stiffness_n_m = \{ value = 12000.0, source = "calibrated")', r'\1, tolerance = -0.1'),
     "springs.stiffness_n_m.tolerance: must be a finite number of at least 0"),
    ((r'(stiffness_n_m = \{ value = 12000.0, source = "calibrated")', r'\1, tolerance = "10 %"'),
     "springs.stiffness_n_m.tolerance: must be a finite number of at least 0"),
    ((r'(stiffness_n_m = \{ value = 12000.0, source = "calibrated")', r'\1, tolerance = 1.0'),
     "springs.stiffness_n_m.tolerance: ±100 % reaches 0 N/m: out of range: must be greater than 0"),
    ((r'(output_max_v = \{ value = 4.7, source = "datasheet"), tolerance_abs = 0.05', r'\1, tolerance_abs = 4.5'),
     "hall.output_max_v.tolerance_abs: ±4.5 V reaches 0.2 V: implausible for a multirotor of this class"),
    ((r'(adc_bits = \{ value = 10, source = "datasheet")', r'\1, tolerance = 0.1'),
     "hall.adc_bits.tolerance: a whole number is never drawn"),
    ((r'(stroke_m = \{ value = 0.012, source = "assumed")', r'\1, tolerance = 0.1'),
     "geometry.stroke_m.tolerance: this number is never drawn (the robot's shape"),
    ((r'(rate_hz = \{ value = 200.0, source = "paper")', r'\1, tolerance = 0.1'),
     "hall.rate_hz.tolerance: this number is never drawn (a rate of the multi-rate schedule"),
    ((r'(spin = \{ value = \[1.0, -1.0, 1.0, -1.0\], source = "assumed")', r'\1, tolerance = 0.1'),
     "rotors.spin.tolerance: this number is never drawn (a direction"),
    ((r'(stiffness_n_m = \{ value = 12000.0, source = "calibrated")', r'\1, tolerence = 0.1'),
     "springs.stiffness_n_m.tolerence: unknown key"),
    # (the software is configured from the nominal spec: a drawn gain would be stored and never flown)
    ((r'(k_x = \{ value = \[12.0, 12.0, 16.0\], source = "assumed")', r'\1, tolerance = 0.1'),
     "control.k_x.tolerance: this number is never drawn (the onboard software's own setting"),
    ((r'(threshold = \{ value = 0.1, source = "paper")', r'\1, tolerance = 0.5'),
     "detection.threshold.tolerance: this number is never drawn (the onboard software's own setting"),
])
def test_a_tolerance_that_cannot_be_drawn_is_refused_when_the_spec_is_loaded(tmp_path, edit, says):
    with pytest.raises(SpecError) as err:
        load_spec(edit_spec(tmp_path, edit))
    assert says in str(err.value) and "\n" not in str(err.value)


def test_a_default_tolerance_is_narrowed_to_stay_inside_the_range_of_its_field():
    # An assumed restitution of 0.8 would reach 1.04 at +-30 %; the plausible range ends at 0.9.
    u = _tolerances(load_spec(overrides={"contact.restitution": 0.8}))["contact.restitution"]
    lo, hi = u.bounds()[0]
    assert hi == pytest.approx(0.9) and lo == pytest.approx(0.7) and u.tolerance.default


def test_draws_are_reproducible_from_the_seed_and_within_each_tolerance(spec):
    numbers = uncertain_numbers(spec)
    first = draw_values(spec, 12345)
    assert draw_values(spec, 12345) == first
    assert draw_values(spec, 12346) != first
    assert set(first) == {u.field for u in numbers}
    seeds = range(300)
    draws = [draw_values(spec, s) for s in seeds]
    for u in numbers:
        for i, (lo, hi) in enumerate(u.bounds()):
            if hi == lo:
                continue
            x = np.array([d[u.field][i] if isinstance(u.value, tuple) else d[u.field] for d in draws])
            assert x.min() >= lo and x.max() <= hi, u.field
            # Uniform over the range: 300 draws fill it (Kolmogorov-Smirnov against U(lo, hi)).
            assert kstest((x - lo) / (hi - lo), "uniform").pvalue > 1e-4, u.field
    # Each number has its own stream: two numbers' draws are not the same unit draw.
    a = np.array([d["springs.stiffness_n_m"] for d in draws])
    b = np.array([d["springs.damping_n_s_m"] for d in draws])
    assert abs(np.corrcoef(a, b)[0, 1]) < 0.2


def test_a_numbers_draw_does_not_depend_on_which_other_numbers_are_toleranced(tmp_path, spec):
    path = edit_spec(tmp_path, (r'(damping_n_s_m = \{ value = 15.0, source = "assumed")(, note = "oil damper)',
                                r'\1, tolerance = 0\2'))
    other = load_spec(path)
    assert "springs.damping_n_s_m" not in draw_values(other, 7)
    mine, theirs = draw_values(spec, 7), draw_values(other, 7)
    assert theirs["springs.stiffness_n_m"] == mine["springs.stiffness_n_m"]


def test_the_drawn_spec_holds_the_draw_and_the_nominal_numbers_elsewhere(spec):
    draw = trial_draw(spec, 99, uncertain=True)
    flown = draw.spec
    for field, value in draw.values.items():
        assert number(flown, field) == pytest.approx(value, rel=0, abs=0), field
    assert flown.control == spec.control and flown.geometry == spec.geometry
    assert flown.canonical_json != spec.canonical_json
    assert json.loads(json.dumps(draw.as_record())) == draw.as_record()
    # Set numbers on top of a draw, or alone; nothing asked: the nominal robot.
    assert trial_draw(spec, 99, numbers={"springs.preload_n": 5.0}).values == {"springs.preload_n": 5.0}
    assert trial_draw(spec, 99) is None
    with pytest.raises(ArqError, match="springs.nosuch: no such number"):
        Draw(spec, {"springs.nosuch": 1.0})
    # The shape is the URDF's and stays nominal; a whole number is never drawn.
    with pytest.raises(ArqError, match="geometry.stroke_m: cannot be drawn or set for a trial \\(the robot's shape"):
        Draw(spec, {"geometry.stroke_m": 0.015})
    with pytest.raises(ArqError, match="hall.adc_bits: cannot be drawn or set for a trial \\(a whole number"):
        Draw(spec, {"hall.adc_bits": 12})


def test_a_robot_whose_drawn_numbers_could_not_fit_together_is_refused_in_one_line(tmp_path):
    # The loaded top speed 2400 +- 500 rad/s, the no-load speed of the motor on its pack 2848 rad/s
    # (2450 KV x 11.1 V, both exact here): a drawn robot can have a top speed its motor cannot reach.
    path = edit_spec(tmp_path, (r'(max_speed_rad_s = \{ value = 2400.0, source = "assumed"), tolerance = 0.05',
                                r'\1, tolerance_abs = 500'),
                     (r'(motor_kv_rpm_per_v = \{ value = 2450.0, source = "assumed"), tolerance = 0.05',
                      r'\1, tolerance = 0'),
                     (r'(battery_voltage_v = \{ value = 11.1, source = "datasheet")', r'\1, tolerance = 0'))
    with pytest.raises(ArqError) as err:
        check_drawable(load_spec(path))
    assert "the drawn robot does not fit together" in str(err.value) and "max_speed_rad_s" in str(err.value)
    assert "above the no-load speed" in str(err.value)
    check_drawable(load_spec())


def test_a_campaign_one_of_whose_drawn_robots_would_not_fit_is_refused_before_it_runs(tmp_path, capsys):
    # The Hall sensor's highest output 4.8-5.0 V, its supply 4.9-5.1 V: both ends of every range fit,
    # but some draws put the output above the supply.
    ws = tmp_path / "ws"
    assert main(["init", str(ws)]) == 0
    path = edit_spec(ws, (r'(output_max_v = \{ value = )4.7(, source = "datasheet"), tolerance_abs = 0.05',
                          r'\g<1>4.9\2, tolerance_abs = 0.1'))
    check_drawable(load_spec(path))
    assert main(["urdf", "build", "--spec", str(path)]) == 0
    refused(ws, capsys, ["rig", "run", "wall_one_arm", "--spec", str(path), "--trials", "40", "--uncertain"],
            "hall.output_max_v: output swing must satisfy min < max <= supply")


def test_an_overridden_number_keeps_the_files_tolerance(tmp_path):
    """A candidate design's value of a number is the same part with another value: its spread is the
    file's (written, or the default of the file's source), not an assumption's +-30 %; the software's
    numbers and whole numbers stay exact."""
    path = edit_spec(tmp_path, (r'(damping_n_s_m = \{ value = 15.0, source = "assumed")', r'\1, tolerance = 0.07'))
    spec = load_spec(path, {"springs.stiffness_n_m": 9000.0, "springs.damping_n_s_m": 20.0,
                            "components.battery.position_m": [0.0, 0.0, -0.03], "control.k_x": [10.0, 10.0, 14.0],
                            "hall.adc_bits": 12})
    u = _tolerances(spec)
    assert u["springs.stiffness_n_m"].tolerance.relative == DEFAULT_TOLERANCE["calibrated"]
    assert u["springs.damping_n_s_m"].tolerance.relative == 0.07
    assert u["components.battery.position_m"].tolerance.absolute == DEFAULT_POSITION_TOLERANCE_M["assumed"]
    assert "control.k_x" not in u and "hall.adc_bits" not in u
    assert spec.provenance["springs.stiffness_n_m"].note == "command-line override"
    # A written tolerance carried to a value near a bound is fitted to the field's range, not
    # refused (a rail-to-rail output; the file's +-0.05 V would reach -0.03 V), and a drawn robot
    # of a spec whose tolerance just reaches a bound fits (its drawn values keep the spread too).
    near = load_spec(None, {"hall.output_min_v": 0.02})
    lo, hi = _tolerances(near)["hall.output_min_v"].bounds()[0]
    assert lo >= 0.0 and hi == pytest.approx(0.02 + (0.02 - lo)) and hi <= 0.07
    low_rail = (r'(output_min_v = \{ value = )0.2(, source = "datasheet"), tolerance_abs = 0.05',
                r'\g<1>0.05\2, tolerance_abs = 0.05')
    edge = load_spec(edit_spec(tmp_path, low_rail, name="edge.toml"))
    check_drawable(edge)
    for seed in range(20):
        _ = Draw(edge, draw_values(edge, seed)).spec


SEED_OVER_THE_REST_MARGIN = 4303219638442704519
"""A seed whose drawn robot (the packaged ARQ, each arm its own parts) has two arms whose tared Hall
rest reading is over the design's margin (arms 1 and 2: d 0.115 and more at rest, the worst position
of the rest within its count, above the threshold 0.1): the real robot of that batch would fly."""


def _plain(values):
    return {k: list(v) if isinstance(v, tuple) else v for k, v in values.items()}


def test_a_drawn_robot_over_only_the_hall_rest_margin_is_flown_and_the_same_numbers_as_a_design_are_refused(spec):
    values, arms = drawn_robot(spec, SEED_OVER_THE_REST_MARGIN)
    with pytest.raises(SpecError, match="hall: at rest, tared in hover, one arm reads d up to 0.1"):
        load_spec(spec.source_path, {**_plain(values), **_plain(arms[0])})  # as a design: refused
    check_drawn_robots(spec, [SEED_OVER_THE_REST_MARGIN])  # as built: no refusal
    draw = Draw(spec, values, {}, arms)
    assert draw.arm_specs[0].hall.sensitivity_v_per_t == arms[0]["hall.sensitivity_v_per_t"]


def test_a_drawn_robot_failing_another_hall_check_is_still_refused(spec):
    # A swing that ends below the rest output: the chain reads its rail at rest, no robot of it reads
    # the arm (not a margin, a misfit).
    with pytest.raises(ArqError, match="the drawn robot does not fit together .* at rest the sensor's output"):
        _ = Draw(spec, {"hall.output_max_v": 2.52}).spec
    # The margin alone, set (a sensitivity study's point): flown as built, refused as a design.
    weak = {"hall.sensitivity_v_per_t": 3.0}
    assert Draw(spec, weak).spec.hall.sensitivity_v_per_t == 3.0
    with pytest.raises(SpecError, match="not below detection.threshold"):
        load_spec(overrides=weak)
