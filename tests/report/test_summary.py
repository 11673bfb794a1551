"""`arq-bench spec summary`: the prototype's figures against hand arithmetic and second methods."""

from __future__ import annotations

import json
import math

import pytest
from specfiles import edit_spec, effects_off, refused

from arq_bench.cli import main
from arq_bench.physics.hall import HallChain
from arq_bench.report.summary import AIR_DENSITY_KG_M3, DRIVE_EFFICIENCY, FIGURE_OF_MERIT, USABLE_FRACTION, summarise
from arq_bench.spec import load_spec
from arq_bench.workspace import default_spec_path

G = 9.81


@pytest.fixture(scope="module")
def paper():
    return summarise(load_spec(default_spec_path()))


def test_the_paper_arq_weighs_its_measured_mass_with_the_centre_of_mass_on_the_axis(paper):
    v = paper["vehicle"]
    assert v["mass_kg"] == pytest.approx(1.419, abs=5e-4)  # the balance makes the parts the paper's 1.419 kg
    assert v["com_m"][0] == pytest.approx(0.0, abs=1e-9) and v["com_m"][1] == pytest.approx(0.0, abs=1e-9)
    inertia = v["inertia_kg_m2"]
    assert all(inertia[i][i] > 0 for i in range(3))
    assert inertia[2][2] < inertia[0][0] + inertia[1][1]  # the triangle inequality of a real body


def test_throttle_thrust_to_weight_and_disc_loading_are_the_hand_arithmetic(paper):
    r, m = paper["rotors"], paper["vehicle"]["mass_kg"]
    t_max = 4.58 * 1.419 * G / 4  # the paper's thrust-to-weight of its 1.419 kg robot, a quarter per rotor
    t_cap = 2.0 * 1.419 * G / 4
    assert r["max_thrust_n"] == pytest.approx(t_max)
    assert r["hover_throttle_of_max"] == pytest.approx(m * G / (4 * t_max))
    assert r["hover_throttle_of_cap"] == pytest.approx(m * G / (4 * t_cap))
    assert r["hover_throttle_of_cap"] == pytest.approx(0.5, abs=1e-3)  # a cap at twice the weight: half
    assert r["thrust_to_weight"] == pytest.approx(4.58, abs=2e-3)
    assert r["disc_loading_n_m2"] == pytest.approx(m * G / (4 * math.pi * 0.0635 ** 2))


def test_the_electric_model_s_hover_power_balances_at_the_battery(paper):
    """Second method: the power the four motors take equals what the battery delivers through its
    resistance, and the shaft power is the drag torque times the speed, c_f T omega."""
    spec = load_spec(default_spec_path())
    r = paper["rotors"]
    assert r["power_model"].startswith("electric motor model")
    rb, voc, i = spec.rotors.battery_resistance_ohm, spec.rotors.battery_voltage_v, r["battery_current_a"]
    assert (voc - rb * i) * i == pytest.approx(4 * r["motor_voltage_v"] * r["motor_current_a"], rel=1e-9)
    t_h = r["hover_thrust_n"]
    assert r["shaft_power_w"] == pytest.approx(4 * spec.rotors.torque_to_thrust_m * t_h * r["hover_speed_rad_s"])
    assert r["hover_speed_rad_s"] == pytest.approx(spec.rotors.max_speed_rad_s * math.sqrt(t_h / r["max_thrust_n"]))
    assert r["shaft_power_w"] < r["hover_power_w"]  # the windings and the battery lose some
    ideal = 4 * t_h ** 1.5 / math.sqrt(2 * AIR_DENSITY_KG_M3 * math.pi * 0.0635 ** 2)
    assert r["ideal_hover_power_w"] == pytest.approx(ideal)
    assert r["implied_figure_of_merit"] < 1.0  # no rotor beats momentum theory
    assert r["endurance_min"] == pytest.approx(USABLE_FRACTION * 3.5 / i * 60)


def test_without_the_electric_model_hover_power_is_momentum_theory_over_the_stated_efficiencies():
    spec = effects_off()
    r = summarise(spec)["rotors"]
    t_h = summarise(spec)["vehicle"]["mass_kg"] * G / 4
    ideal = 4 * t_h ** 1.5 / math.sqrt(2 * AIR_DENSITY_KG_M3 * math.pi * 0.0635 ** 2)
    assert r["power_model"].startswith("momentum theory")
    assert r["hover_power_w"] == pytest.approx(ideal / FIGURE_OF_MERIT / DRIVE_EFFICIENCY)
    assert r["battery_current_a"] == pytest.approx(r["hover_power_w"] / 11.1)


def test_no_battery_capacity_no_endurance(tmp_path):
    path = edit_spec(tmp_path, (r"^battery_capacity_ah = .*$", ""))
    assert summarise(load_spec(path))["rotors"]["endurance_min"] is None


def test_the_hall_section_is_the_chain_s_own_reading(paper):
    spec = load_spec(default_spec_path())
    chain = HallChain(spec, noise=False)
    h = paper["hall"]
    assert h["rest_count"] == chain.to_counts(chain.voltage(0.0))
    assert h["full_stroke_count"] == chain.to_counts(chain.voltage(spec.geometry.stroke_m))
    # The resolution at rest is the chain's own slope there: its output over 0.01 mm of travel, in counts.
    per_count = spec.hall.adc_reference_v / 2 ** spec.hall.adc_bits
    slope = (chain.voltage(1e-5) - chain.voltage(0.0)) / per_count / 1e-2
    assert h["counts_per_mm"]["rest"] == pytest.approx(slope, rel=1e-2)
    assert h["counts_per_mm"]["rest"] < h["counts_per_mm"]["mid"] < h["counts_per_mm"]["full"]
    assert h["margin"] == pytest.approx(h["threshold"] - h["rest_d_worst"]) and h["margin"] > 0


def test_the_springs_section_lists_the_sizing_s_constraints(paper):
    names = [c["name"] for c in paper["springs"]["constraints"]]
    assert "stroke" in names and "cage load" in names and "detection" in names
    loops = {lm["name"]: lm for lm in paper["control"]["loops"]}
    assert {"roll rate", "pitch attitude", "position z"} <= set(loops)
    assert all(lm["failure"] is None for lm in loops.values())  # the paper ARQ's gains pass their own check
    assert paper["cage"]["stiffness_n_m"] == 800.0


def test_cli_prints_one_page_and_json(capsys):
    assert main(["spec", "summary", "--spec", str(default_spec_path())]) == 0
    out = capsys.readouterr().out
    assert "hover throttle" in out and "endurance" in out and "control loops" in out
    assert len(out.splitlines()) < 60
    assert main(["spec", "summary", "--spec", str(default_spec_path()), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data) >= {"vehicle", "rotors", "hall", "cage", "springs", "control"}


def test_a_bad_spec_is_one_line(tmp_path, capsys):
    path = edit_spec(tmp_path, (r"^battery_capacity_ah = \{ value = 3.5", "battery_capacity_ah = { value = -3.5"))
    refused(tmp_path, capsys, ["spec", "summary", "--spec", str(path)], "rotors.battery_capacity_ah: negative")
