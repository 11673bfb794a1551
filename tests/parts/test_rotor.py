"""The rotor as a designed part: its thrust limits come from its own motor, propeller and battery
and the flight controller's cap; the spec's [reference] figures are checks on the model, never
inputs to it."""

from __future__ import annotations

import dataclasses
import io
import math

import pytest
from specfiles import edit_spec

from arq_bench.model.assembly import vehicle_mass_properties
from arq_bench.model.reference import reference_checks, report_reference
from arq_bench.parts.rotor import RotorDesign, no_load_speed_rad_s
from arq_bench.physics.rotors import RotorModel
from arq_bench.rigs.scenario import load_scenario
from arq_bench.rigs.trial import run_trial
from arq_bench.spec import SpecError, load_spec
from arq_bench.spec.schema import GRAVITY_M_S2, Reference

PAPER_MASS_KG, PAPER_MAX_TW, PAPER_CAP_TW = 1.419, 4.58, 2.0
"""The paper's robot: its weight and its two thrust-to-weight ratios (what the rotors were before)."""


@pytest.fixture(scope="module")
def spec():
    return load_spec()


def test_the_paper_arq_keeps_the_thrust_limits_it_had_from_its_ratios_to_the_float(spec):
    # Before, the limits were ratio x 1.419 kg x g / 4; now the rotor's own thrust and the PWM cap.
    t_max, t_cap = spec.rotor_thrust_limits_n
    assert t_max == PAPER_MAX_TW * (PAPER_MASS_KG * GRAVITY_M_S2) / 4
    assert t_cap == PAPER_CAP_TW * (PAPER_MASS_KG * GRAVITY_M_S2) / 4
    model = RotorModel.from_spec(spec)
    assert model.k_f == t_max / spec.rotors.max_speed_rad_s ** 2
    assert model.omega_cap == math.sqrt(t_cap / model.k_f)


def test_the_paper_arq_passes_the_paper_s_4_58_and_2_computed_from_its_parts(spec):
    checks = {c.field: c for c in reference_checks(spec)}
    assert set(checks) == {f"reference.{f.name}" for f in dataclasses.fields(Reference)}
    assert all(c.passed for c in checks.values()), [c.line() for c in checks.values() if not c.passed]
    # Independently: four rotors' thrust over the weight of the model's own mass (the sum of its parts).
    m = vehicle_mass_properties(spec).mass
    t_max, t_cap = spec.rotor_thrust_limits_n
    assert checks["reference.max_thrust_to_weight"].model == pytest.approx(4 * t_max / (m * GRAVITY_M_S2), rel=1e-12)
    assert checks["reference.thrust_cap_to_weight"].model == pytest.approx(4 * t_cap / (m * GRAVITY_M_S2), rel=1e-12)
    assert checks["reference.max_thrust_to_weight"].model == pytest.approx(PAPER_MAX_TW, rel=1e-4)
    assert checks["reference.thrust_cap_to_weight"].model == pytest.approx(PAPER_CAP_TW, rel=1e-4)
    assert checks["reference.total_mass_kg"].model == pytest.approx(m, rel=1e-12)


def test_a_reference_figure_the_model_misses_is_told_in_one_line_and_changes_nothing(tmp_path, spec):
    # A paper's figure is allowed its +-2 % (the default tolerance of its source): 4.9 is 6.5 % off.
    path = edit_spec(tmp_path, (r"^max_thrust_to_weight = \{ value = 4.58,", "max_thrust_to_weight = { value = 4.9,"))
    off = load_spec(path)
    out = io.StringIO()
    missed = report_reference(off, out)
    assert [c.field for c in missed] == ["reference.max_thrust_to_weight"]
    lines = out.getvalue().splitlines()
    assert len(lines) == 1 and "reference.max_thrust_to_weight" in lines[0]
    assert "the model's 4.58" in lines[0] and "the reference's 4.9" in lines[0] and "-6.53 %" in lines[0]
    assert "outside its +-2 %" in lines[0]
    assert off.rotor_thrust_limits_n == spec.rotor_thrust_limits_n
    assert RotorModel.from_spec(off) == RotorModel.from_spec(spec)


# -- k_T or a datasheet's thrust --------------------------------------------------------------------

def test_the_thrust_coefficient_and_a_datasheet_thrust_give_the_same_maximum_thrust():
    # Closed form: k_T omega^2; and from the thrust back to k_T.
    a = RotorDesign.of(1800.0, 0.5, thrust_coefficient_n_s2_rad2=3.0e-6)
    assert a.max_thrust_n == pytest.approx(3.0e-6 * 1800.0 ** 2, rel=1e-15) == pytest.approx(9.72, rel=1e-12)
    b = RotorDesign.of(1800.0, 0.5, max_thrust_n=9.72)
    assert b.thrust_coefficient_n_s2_rad2 == pytest.approx(3.0e-6, rel=1e-15)
    assert b.cap_thrust_n == pytest.approx(a.cap_thrust_n, rel=1e-15) == pytest.approx(4.86, rel=1e-12)
    assert b.cap_speed_rad_s == pytest.approx(1800.0 * math.sqrt(0.5), rel=1e-12)
    with pytest.raises(ValueError):
        RotorDesign.of(1800.0, 0.5)
    with pytest.raises(ValueError):
        RotorDesign.of(1800.0, 0.5, 3.0e-6, 9.72)


def test_the_paper_arq_written_with_k_t_flies_the_same_rotors(tmp_path, spec):
    k_t = spec.rotor_design.thrust_coefficient_n_s2_rad2
    path = edit_spec(tmp_path, (r"^max_thrust_n = .*$",
                                f'thrust_coefficient_n_s2_rad2 = {{ value = {k_t!r}, source = "derived" }}'),
                     (r'"rotors.max_thrust_n"', '"rotors.thrust_coefficient_n_s2_rad2"'))  # (the rotor drag's inputs)
    with_k_t = load_spec(path)
    assert with_k_t.rotors.max_thrust_n is None
    assert with_k_t.rotor_thrust_limits_n == spec.rotor_thrust_limits_n
    assert RotorModel.from_spec(with_k_t) == RotorModel.from_spec(spec)


def test_neither_thrust_input_is_refused_in_one_line(tmp_path):
    path = edit_spec(tmp_path, (r"^max_thrust_n = .*\n", ""), (r'"rotors.max_thrust_n", ', ""))
    with pytest.raises(SpecError, match=r"rotors.thrust_coefficient_n_s2_rad2: give exactly one of it and "
                                        r"rotors.max_thrust_n .*: neither given$"):
        load_spec(path)


# -- the top speed the motor reaches on its pack -----------------------------------------------------

def test_the_no_load_speed_is_kv_times_the_pack():
    assert no_load_speed_rad_s(2450.0, 11.1) == pytest.approx(2450 * 11.1 / 60 * 2 * math.pi, rel=1e-15)
    assert no_load_speed_rad_s(2450.0, 11.1) == pytest.approx(2847.85, abs=0.01)  # 27,195 rpm


@pytest.mark.parametrize("electric", [True, False])
def test_a_top_speed_the_pack_cannot_give_names_the_top_speed_not_the_battery(electric):
    # The user's case: 2400 rad/s on a 700 KV motor and a 14.8 V pack (no-load 1085 rad/s). The
    # cap check blamed rotors.battery_voltage_v ("need 28.00 V") when the slip was the top speed.
    with pytest.raises(SpecError) as err:
        load_spec(None, {"fidelity.motor_electrical": electric, "rotors.motor_kv_rpm_per_v": 700.0,
                         "rotors.battery_voltage_v": 14.8})
    message = str(err.value)
    assert "rotors.max_speed_rad_s: 2400 rad/s is above the no-load speed the pack allows, 1085 rad/s" in message
    assert "motor_kv_rpm_per_v 700 rpm/V" in message and "battery_voltage_v 14.8 V" in message and "121 %" in message
    assert "battery_voltage_v: the motors need" not in message and "\n" not in message
    # Its own top speed below the no-load speed, the same motor and pack fit.
    fits = load_spec(None, {"fidelity.motor_electrical": electric, "rotors.motor_kv_rpm_per_v": 700.0,
                            "rotors.battery_voltage_v": 14.8, "rotors.max_speed_rad_s": 950.0})
    assert fits.rotor_design.max_speed_rad_s == 950.0


# -- every [reference] figure is a check only ---------------------------------------------------------

SHORT = {"variation.speed_rel": 0.0, "variation.yaw_deg": 0.0, "variation.lateral_m": 0.0,
         "conditions.run_up_m": 1.0, "conditions.cruise_s": 0.1, "trials.duration_s": 2.5}
"""A short nominal one-arm wall trial: approach, impact, detection, the recovery under way."""


def _summary(spec) -> dict:
    result = run_trial(load_scenario("wall_one_arm", SHORT), seed=5, spec=spec, record=False)
    return dataclasses.asdict(result.summary)


def test_changing_any_reference_figure_changes_no_trial(spec):
    nominal = _summary(spec)
    assert nominal["contact_time_s"] is not None
    for f in dataclasses.fields(Reference):  # a new figure is covered as it is added
        value = getattr(spec.reference, f.name)
        assert value is not None, f"reference.{f.name}: the paper ARQ gives it, so it is tested here"
        changed = load_spec(None, {f"reference.{f.name}": value * 0.8})
        assert getattr(changed.reference, f.name) == value * 0.8
        assert changed.rotor_thrust_limits_n == spec.rotor_thrust_limits_n, f.name
        assert repr(_summary(changed)) == repr(nominal), f"reference.{f.name} changed the trial"
