"""The spec's [fidelity] switches and their parameters: older specs load with every effect off,
the switches are booleans, and their numbers carry provenance like every other."""

from __future__ import annotations

import dataclasses

import pytest
from specfiles import edit_spec

from arq_bench.spec import SpecError, load_spec
from arq_bench.spec.schema import Fidelity, Imu, Odometry, Rotors

NEW_FIELDS = {"imu": ("accel_range_m_s2", "gyro_range_rad_s", "gyro_cutoff_hz"),
              "odometry": ("mocap_jitter_s", "mocap_dropout_fraction", "mocap_dropout_burst", "local_position_rate_hz",
                           "mavlink_delay_s", "ekf_accel_noise_m_s2", "ekf_position_noise_m", "attitude_aiding_time_s"),
              "rotors": ("drag_coefficient_kg_rad", "motor_kv_rpm_per_v", "motor_resistance_ohm",
                         "rotor_inertia_kg_m2", "battery_voltage_v", "battery_resistance_ohm", "esc_active_braking")}


def test_a_spec_written_before_the_switches_loads_with_every_effect_off(tmp_path):
    lines = [(r"^\[fidelity\]\n(\w+ = \w+ *(#.*)?\n)+", "")]
    lines += [(rf"^{name} = .*\n", "") for names in NEW_FIELDS.values() for name in names]
    spec = load_spec(edit_spec(tmp_path, *lines))
    assert spec.fidelity == Fidelity()
    assert not any(dataclasses.astuple(spec.fidelity))
    for section, cls in (("imu", Imu), ("odometry", Odometry), ("rotors", Rotors)):
        defaults = {f.name: f.default for f in dataclasses.fields(cls) if f.name in NEW_FIELDS[section]}
        assert {k: getattr(getattr(spec, section), k) for k in defaults} == defaults


def test_the_paper_arq_states_every_new_number_with_its_provenance():
    spec = load_spec()
    for section, names in NEW_FIELDS.items():
        for name in names:
            if name != "esc_active_braking":
                assert spec.provenance[f"{section}.{name}"].note, f"{section}.{name} has no note"


def test_a_switch_is_true_or_false(tmp_path):
    with pytest.raises(SpecError, match="fidelity.rotor_drag: must be true or false, got int"):
        load_spec(edit_spec(tmp_path, (r"^rotor_drag = true", "rotor_drag = 1")))


def test_an_unknown_switch_is_named(tmp_path):
    with pytest.raises(SpecError, match="fidelity.blade_flapping: unknown key"):
        load_spec(edit_spec(tmp_path, (r"^\[fidelity\]$", "[fidelity]\nblade_flapping = true")))
