"""Edited copies of the paper ARQ's spec: the prototypes the held-out tests fly (issue 20).

Each prototype is a list of :class:`Number` edits applied to ``cad/arq.toml`` as a user applies them
by hand: the number's whole line is rewritten with its new value, source and note (so that nothing
of the paper's provenance stays on a changed number).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from arq_bench.cli import main
from arq_bench.workspace import MARKER, default_spec_path


@dataclass(frozen=True)
class Number:
    """One number of the spec: ``section`` (a TOML table, e.g. ``rotors`` or ``components.battery``),
    its key, the new value as TOML text, its source and note."""

    section: str
    key: str
    value: str
    source: str = "assumed"
    note: str = ""


def apply(text: str, edits: list[Number]) -> str:
    """``text`` (a spec file) with each edit's line rewritten inside its section (each must hit once)."""
    for e in edits:
        header = re.search(rf"^\[{re.escape(e.section)}\]$", text, flags=re.M)
        assert header, f"no [{e.section}]"
        start = header.end()
        nxt = re.search(r"^\[", text[start:], flags=re.M)
        end = start + nxt.start() if nxt else len(text)
        line = f'{e.key} = {{ value = {e.value}, source = "{e.source}", note = "{e.note}" }}'
        block, n = re.subn(rf"^{re.escape(e.key)} = [^\n]*$", lambda _m, line=line: line, text[start:end],
                           count=1, flags=re.M)
        assert n == 1, f"no {e.key} in [{e.section}]"
        text = text[:start] + block + text[end:]
    return text


def part_mass(text: str, part: str, mass_kg: float, note: str) -> str:
    """``text`` with the [parts] entry ``part`` given a datasheet mass."""
    new = f'{part} = {{ mass_kg = {{ value = {mass_kg}, source = "datasheet", note = "{note}" }} }}'
    text, n = re.subn(rf"^{part} = \{{ mass_kg = [^\n]*$", lambda _m: new, text, count=1, flags=re.M)
    assert n == 1, part
    return text


def write_workspace(root: Path, name: str, text: str) -> Path:
    """A workspace at ``root`` (made by `arq-bench init` if it is none: the paper ARQ's scenarios)
    holding the spec ``text`` as ``cad/<name>.toml``."""
    if not (root / MARKER).exists():
        assert main(["init", str(root)]) == 0
    path = root / "cad" / f"{name}.toml"
    path.write_text(text)
    return path


def paper_text() -> str:
    return default_spec_path().read_text()


# -- the user's robot of issue 20: 2.2 kg, 10-inch propellers, 700 KV on 4S, a 20 mm stroke, arms of 210 mm

ARQ10_FRAME = [
    Number("geometry", "prop_tip_to_tip_m", "0.674", "assumed",
           "motor radius 0.210 + a 10-inch prop 0.127, both sides"),
    Number("geometry", "cage_tip_to_tip_m", "0.700", "assumed", "a 140 mm cage arc around each motor at 210 mm"),
    Number("geometry", "prop_radius_m", "0.127", "datasheet", "10-inch propellers"),
    Number("geometry", "joint_radius_m", "0.150", "assumed", "the sliding joint 60 mm inside the motor"),
    Number("geometry", "hall_radius_m", "0.128", "assumed", "the A1302 on the bolt barrel"),
    Number("geometry", "cage_arc_radius_m", "0.140", "assumed", "127 mm prop + 13 mm"),
    Number("geometry", "stroke_m", "0.020", "assumed", "1/10 RC shock absorber, 20 mm"),
    Number("dimensions", "motor_radius_m", "0.023", "datasheet", "4114-class bell, 46 mm"),
    Number("dimensions", "motor_height_m", "0.026", "datasheet", "4114-class"),
    Number("dimensions", "inner_arm_start_m", "0.045", "assumed"),
    Number("dimensions", "bolt_barrel_length_m", "0.050", "assumed", "3-inch surface bolt"),
    Number("dimensions", "bolt_rod_length_m", "0.065", "assumed", "3-inch surface bolt"),
    Number("dimensions", "shock_body_length_m", "0.045", "assumed", "1/10 RC shock absorber"),
    Number("dimensions", "shock_rod_length_m", "0.035", "assumed", "1/10 RC shock absorber"),
    Number("dimensions", "body_plate_size_m", "[0.140, 0.140]", "assumed"),
]
ARQ10_POWER = [
    Number("reference", "total_mass_kg", "2.2", "assumed", "weighed with the 4S 5000 mAh battery"),
    Number("reference", "mass_without_battery_kg", "1.65", "assumed", "weighed without the battery"),
    Number("reference", "max_thrust_to_weight", "2.2", "assumed", "the motor's table: 1.22 kg a rotor on 4S"),
    Number("reference", "thrust_cap_to_weight", "2.0", "assumed", "the cap set in PX4"),
    Number("rotors", "pwm_cap_fraction", "0.9", "assumed", "PX4's output limited to 90 % of full thrust"),
    Number("rotors", "max_speed_rad_s", "922.0", "datasheet",
           "700 KV x 14.8 V x 2 pi / 60 = 1085 rad/s no-load, 0.85 loaded"),
    Number("rotors", "torque_to_thrust_m", "0.016", "assumed", "10x4.5 propeller"),
    Number("rotors", "motor_time_constant_s", "0.05", "assumed", "4114 motor with a 10-inch prop"),
    Number("rotors", "drag_coefficient_kg_rad", "2.4e-4", "derived",
           "k_d = 2.14 T_h / (omega_h^2 R) = 2.14 x 5.4 / (619^2 x 0.127)"),
    Number("rotors", "motor_kv_rpm_per_v", "700.0", "datasheet", "4114 700 KV"),
    Number("rotors", "motor_resistance_ohm", "0.11", "datasheet", "4114 700 KV winding"),
    Number("rotors", "rotor_inertia_kg_m2", "1.0e-4", "derived",
           "prop 0.016 x 0.127^2 / 3 = 8.6e-5 plus the bell 1.6e-5"),
    Number("rotors", "battery_voltage_v", "14.8", "datasheet", "4S LiPo"),
    Number("rotors", "battery_resistance_ohm", "0.02", "assumed", "4S 5000 mAh pack with leads"),
    Number("rotors", "max_thrust_n", "12.0", "datasheet", "10x4.5 on a 4114 700 KV at 14.8 V: 1.22 kg"),
    Number("rotors", "battery_capacity_ah", "5.0", "datasheet", "4S 5000 mAh"),
    Number("components.battery", "mass_kg", "0.55", "datasheet", "4S 5000 mAh LiPo"),
    Number("components.battery", "size_m", "[0.155, 0.048, 0.040]", "datasheet", "4S 5000 mAh LiPo"),
    Number("components.battery", "position_m", "[0.0, 0.0, -0.042]", "assumed", "strapped under the bottom plate"),
    Number("components.balance_to_paper_mass", "mass_kg", "0.453", "assumed",
           "wiring, fasteners and the rest: the balance to the weighed 2.2 kg (urdf build prints the total)"),
]
LARGE_MAGNET = [
    Number("dimensions", "magnet_radius_m", "0.00635", "datasheet", "1/2 inch x 5 mm N42 disc"),
    Number("dimensions", "magnet_thickness_m", "0.005", "datasheet", "1/2 inch x 5 mm N42 disc"),
    Number("hall", "magnet_remanence_t", "1.3", "datasheet", "N42 NdFeB"),
]


def arq10(magnet: str = "large") -> str:
    """The user's 2.2 kg, 10-inch robot; ``magnet`` "paper" keeps the paper's 6 x 3 mm magnet, which
    its 20 mm stroke cannot read (issue 20's report), "large" the 1/2 inch x 5 mm disc that works."""
    header = "# The ARQ of Liu & Karydis (the paper in shared/seed/): every number of the prototype."
    mine = "# ARQ10: a 2.2 kg compliant quadrotor on 10-inch propellers, its numbers changed from the paper ARQ's."
    text = paper_text().replace(header, mine, 1).replace('name = "ARQ"', 'name = "ARQ10"', 1)
    text = apply(text, ARQ10_FRAME + ARQ10_POWER + (LARGE_MAGNET if magnet == "large" else []))
    text = part_mass(text, "motor", 0.085, "4114 700 KV with wires")
    return part_mass(text, "propeller", 0.016, "10x4.5 two-blade")


def petg_cage() -> str:
    """The paper ARQ with another cage: PETG instead of nylon, a 2 mm band and an 8 x 5 mm spoke."""
    text = paper_text().replace(
        '[parts]', '[materials.petg]\ndensity_kg_m3 = { value = 1270.0, source = "datasheet", note = "PETG" }\n'
        'youngs_modulus_pa = { value = 2.1e9, source = "datasheet", note = "PETG, printed, along the layers" }\n'
        'strength_pa = { value = 5.0e7, source = "datasheet", note = "PETG tensile strength" }\n\n[parts]', 1)
    text = text.replace('cage = { material = "nylon" }', 'cage = { material = "petg" }', 1)
    return apply(text, [
        Number("geometry", "cage_wall_m", "0.002", "assumed", "a 2 mm PETG band"),
        Number("dimensions", "cage_spoke_section_m", "[0.008, 0.005]", "assumed", "the PETG cage's tip spoke"),
    ])


def four_cell_battery() -> str:
    """The paper ARQ on another battery: a 4S 1800 mAh pack (0.21 kg); the motors now turn faster on it,
    and their thrust is given by the propeller's thrust coefficient instead of a datasheet thrust."""
    text = apply(paper_text(), [
        Number("reference", "total_mass_kg", "1.331", "assumed", "weighed with the 4S 1800 mAh pack"),
        Number("components.battery", "mass_kg", "0.21", "datasheet", "4S 1800 mAh LiPo"),
        Number("components.battery", "size_m", "[0.105, 0.035, 0.035]", "datasheet", "4S 1800 mAh LiPo"),
        Number("rotors", "battery_voltage_v", "14.8", "datasheet", "4S LiPo"),
        Number("rotors", "battery_resistance_ohm", "0.025", "assumed", "4S 1800 mAh pack with leads"),
        Number("rotors", "battery_capacity_ah", "1.8", "datasheet", "4S 1800 mAh"),
        Number("rotors", "max_speed_rad_s", "3100.0", "assumed", "0.82 of 2450 KV x 14.8 V x 2 pi / 60 = 3797 rad/s"),
    ])
    line = ('thrust_coefficient_n_s2_rad2 = { value = 2.767e-06, source = "assumed", '
            'note = "the 5-inch propeller: 15.9 N at 2400 rad/s" }')
    text, n = re.subn(r"^max_thrust_n = [^\n]*$", lambda _m: line, text, count=1, flags=re.M)
    assert n == 1
    return text


def small_magnet() -> str:
    """The paper ARQ with a 3 x 1.5 mm magnet: too weak for its 12 mm stroke at 2.5 mm."""
    return apply(paper_text(), [
        Number("dimensions", "magnet_radius_m", "0.0015", "datasheet", "3 x 1.5 mm disc"),
        Number("dimensions", "magnet_thickness_m", "0.0015", "datasheet", "3 x 1.5 mm disc"),
    ])
