"""Numbers that are valid floats but no robot, and user meshes that are no solid: refused by every
command that reads a spec, with one line naming the file and the field, exit 2, no traceback and
nothing written. A number may go beyond its plausible range only with a reason written beside it."""

from __future__ import annotations

import dataclasses
import math
import re
import struct
import typing
from pathlib import Path

import numpy as np
import pytest
import trimesh
from specfiles import SPEC_COMMANDS, edit_spec, refused

from arq_bench.cli import main
from arq_bench.spec import SpecError, load_spec, schema
from arq_bench.spec.consistency import cages_meet
from arq_bench.stamp import expected_digest
from arq_bench.workspace import default_spec_path


def _value(key: str, old: str, new: str, extra: str = "") -> tuple[str, str]:
    """A substitution of the first ``key = { value = old`` of the spec by ``new`` (and ``extra``
    keys, e.g. a reason)."""
    return rf"^{key} = \{{ value = {re.escape(old)}(?=[,\s])", f"{key} = {{ value = {new}{extra}"


ARMS = "[-45.0, 45.0, 135.0, -135.0]"
SPINS = "[1.0, -1.0, 1.0, -1.0]"
BATTERY_AT = "[0.0, 0.0, -0.0365]"
REASON = ', beyond_plausible = "a test of the reason"'

SPEC_CASES = [
    # Each number outside its plausible range (the cases first).
    ("stiffness_1e30", [_value("stiffness_n_m", "12000.0", "1e30")], "springs.stiffness_n_m: implausible"),
    ("density_1e-9", [_value("onyx = { density_kg_m3", "1200.0", "1e-9")], "materials.onyx.density_kg_m3: implausible"),
    ("propeller_1e-12_m", [_value("propeller_thickness_m", "0.004", "1e-12")],
     "dimensions.propeller_thickness_m: implausible"),
    ("battery_a_km_away", [_value("position_m", BATTERY_AT, "[1000.0, 0.0, -0.0365]")],
     "components.battery.position_m[0]: implausible"),
    ("motor_1e30_kg", [(r"motor = \{ mass_kg = \{ value = 0.032", "motor = { mass_kg = { value = 1e30")],
     "parts.motor.mass_kg: implausible"),
    ("gain_entry", [_value("k_x", "[12.0, 12.0, 16.0]", "[1e4, 12.0, 16.0]")], "control.k_x[0]: implausible"),
    ("physics_100_hz", [_value("physics_hz", "1000.0", "100.0")], "rates.physics_hz: implausible"),
    ("adc_4_bits", [_value("adc_bits", "10", "4")], "hall.adc_bits: implausible"),
    ("stroke_1_m", [_value("stroke_m", "0.012", "1.0")], "geometry.stroke_m: implausible"),
    ("stiffness_nan", [_value("stiffness_n_m", "12000.0", "nan")], "springs.stiffness_n_m: must be finite"),
    ("stiffness_inf", [_value("stiffness_n_m", "12000.0", "inf")], "springs.stiffness_n_m: must be finite"),
    ("half_angle_closed_ring", [_value("cage_arc_half_angle_deg", "120.0", "180.0")],
     "geometry.cage_arc_half_angle_deg: out of range: must be less than 180"),
    # The reason: a string that says something; never a way past the bounds or the cross-field checks.
    ("reason_empty", [_value("stiffness_n_m", "12000.0", "4e5", ', beyond_plausible = " "')],
     "springs.stiffness_n_m.beyond_plausible: must be a string giving the reason"),
    ("reason_not_a_string", [_value("stiffness_n_m", "12000.0", "4e5", ", beyond_plausible = true")],
     "springs.stiffness_n_m.beyond_plausible: must be a string giving the reason"),
    ("reason_misspelt", [_value("stiffness_n_m", "12000.0", "4e5", ', beyond_plausibe = "x"')],
     "springs.stiffness_n_m.beyond_plausibe: unknown key"),
    ("reason_past_the_bounds", [_value("stiffness_n_m", "12000.0", "-5.0", REASON)], "springs.stiffness_n_m: negative"),
    ("reason_past_the_frame", [_value("position_m", BATTERY_AT, "[1000.0, 0.0, -0.0365]", REASON)],
     "components.battery.position_m: the box reaches 1000068 mm from the body centre, beyond the cage tips"),
    # Rates.
    ("hall_333_hz", [_value("rate_hz", "200.0", "333.0")], "hall.rate_hz: 333 Hz does not divide the physics rate"),
    ("imu_above_physics", [_value("rate_hz", "500.0", "2000.0")], "imu.rate_hz: 2000 Hz does not divide"),
    ("mocap_300_hz", [_value("mocap_rate_hz", "100.0", "300.0")], "odometry.mocap_rate_hz: 300 Hz does not divide"),
    ("setpoint_above_inner_loop", [_value("setpoint_hz", "50.0", "1000.0")],
     "rates.setpoint_hz: 1000 Hz is faster than the inner loop"),
    # Arms, rotors, cages.
    ("arms_at_one_angle", [_value("arm_angles_deg", ARMS, "[45.0, 45.0, 45.0, 45.0]")],
     "geometry.arm_angles_deg: arms 1 and 2 are both at 45 deg"),
    ("arms_clockwise", [_value("arm_angles_deg", ARMS, "[-45.0, 45.0, -135.0, 135.0]")],
     "geometry.arm_angles_deg: [-45.0, 45.0, -135.0, 135.0] deg: the arms must be numbered counter-clockwise"),
    ("arms_not_about_x", [_value("arm_angles_deg", ARMS, "[-30.0, 60.0, 150.0, -120.0]")],
     "geometry.arm_angles_deg: arms 1 and 2 at -30 and 60 deg: the body x axis must bisect them"),
    ("propellers_overlap", [_value("arm_angles_deg", ARMS, "[-20.0, 20.0, 135.0, -135.0]")],
     "geometry.prop_radius_m: the propellers of arms 1 and 2 overlap"),
    ("cages_overlap", [_value("arm_angles_deg", ARMS, "[-35.0, 35.0, 145.0, -145.0]")],
     "geometry.cage_arc_radius_m: the cages of arms 1 and 2 overlap"),
    ("spins_all_zero", [_value("spin", SPINS, "[0.0, 0.0, 0.0, 0.0]")], "rotors.spin[0]: must be +1"),
    ("spin_half", [_value("spin", SPINS, "[1.0, -0.5, 1.0, -1.0]")], "rotors.spin[1]: must be +1"),
    ("spins_all_one_way", [_value("spin", SPINS, "[1.0, 1.0, 1.0, 1.0]")], "rotors.spin: [1, 1, 1, 1] with arms"),
    ("spins_in_pairs", [_value("spin", SPINS, "[1.0, 1.0, -1.0, -1.0]")],
     "rotors.spin: [1, 1, -1, -1] with arms at [-45.0, 45.0, 135.0, -135.0] deg cannot control yaw"),
    ("spins_three_to_one", [_value("spin", SPINS, "[1.0, 1.0, 1.0, -1.0]")],
     "rotors.spin: [1, 1, 1, -1]: hovering without turning needs rotor 1 at zero or negative thrust"),
    ("cage_below_propellers", [_value("cage_band_centre_z_m", "0.026", "-0.03")],
     "geometry.cage_band_centre_z_m: the cage band (-37.5 to -22.5 mm) does not cover the propeller plane"),
    ("propeller_in_centre_body", [_value("body_plate_size_m", "[0.090, 0.090]", "[0.12, 0.12]"),
                                  _value("prop_height_m", "0.026", "0.01"),
                                  _value("cage_band_centre_z_m", "0.026", "0.01")],
     "geometry.prop_height_m: the propeller disc of arm 1 cuts into the centre body"),
    # Lumped components.
    ("battery_outside_frame", [_value("position_m", BATTERY_AT, "[0.25, 0.0, -0.0365]")],
     "components.battery.position_m: the box reaches 322 mm from the body centre, beyond the cage tips (295 mm)"),
    ("component_in_propeller", [_value("position_m", "[0.0, 0.0, 0.0263]", "[0.09, 0.09, 0.026]")],
     "components.flight_controller.position_m: the box cuts into the propeller disc of arm 2"),
    ("on_arm_not_per_arm", [(r"^\[components.adc_board\]$", '[components.adc_board]\non = "arm"')],
     'components.adc_board.on: on = "arm" needs per_arm = true'),
    ("too_heavy_to_lift", [_value("mass_kg", "0.299", "4.0")],
     "components: the components, the parts of given mass and the jigs alone weigh 4.8 kg, more than the rotors "
     "lift at the PWM cap (2.84 kg"),
    # The parts of an arm.
    ("hall_beyond_joint", [_value("hall_radius_m", "0.068", "0.09")], "geometry.hall_radius_m: the Hall sensor"),
    ("inner_arm_beyond_joint", [_value("inner_arm_start_m", "0.035", "0.2")],
     "dimensions.inner_arm_start_m: the inner arm must start inside the sliding joint"),
    ("barrel_longer_than_inner_arm", [_value("bolt_barrel_length_m", "0.035", "0.06")],
     "dimensions.bolt_barrel_length_m: 60.0 mm is longer than the inner arm it is fixed on (50.0 mm"),
    ("shock_rod_shorter_than_stroke", [_value("shock_rod_length_m", "0.022", "0.01")],
     "dimensions.shock_rod_length_m: 10.0 mm cannot travel the stroke"),
    ("shock_rod_thicker_than_body", [_value("shock_rod_radius_m", "0.0015", "0.006")],
     "dimensions.shock_rod_radius_m: the piston rod must be thinner"),
    ("standoffs_off_the_plate", [_value("body_plate_size_m", "[0.090, 0.090]", "[0.05, 0.05]"),
                                 _value("body_standoff_radius_m", "0.003", "0.008")],
     "dimensions.body_standoff_radius_m: the four standoffs do not fit"),
    # Sensors, springs, reference.
    ("hall_rest_outside_swing", [_value("output_min_v", "0.2", "2.6")],
     "hall.quiescent_fraction: the output with no field (2.5 V) must lie inside the output swing"),
    ("adc_reference_below_rest", [_value("adc_reference_v", "5.0", "2.0")], "hall.adc_reference_v: 2 V is below"),
    ("preload_over_hard_stop", [_value("preload_n", "4.0", "450.0")],
     "springs.preload_n: 450 N is not below the hard stop's load limit"),
    ("no_battery_heavier", [_value("mass_without_battery_kg", "1.12", "1.5")],
     "reference.mass_without_battery_kg: 1.5 kg is not below the total mass"),
    ("reference_cap_above_maximum", [_value("thrust_cap_to_weight", "2.0", "5.0")],
     "reference.thrust_cap_to_weight: 5 is above the maximum thrust-to-weight (reference.max_thrust_to_weight, 4.58)"),
    # The rotors: a cap above the maximum thrust, a top speed the motor cannot reach on its pack (the
    # user's 700 KV on 14.8 V, whose slip is the top speed, not the battery), both thrust inputs, an
    # older file's thrust-to-weight ratios (now a check in [reference]).
    ("cap_above_maximum", [_value("pwm_cap_fraction", "0.4366812227074236", "1.2")],
     "rotors.pwm_cap_fraction: out of range: must be at most 1"),
    ("top_speed_above_no_load", [_value("motor_kv_rpm_per_v", "2450.0", "700.0"),
                                 _value("battery_voltage_v", "11.1", "14.8")],
     "rotors.max_speed_rad_s: 2400 rad/s is above the no-load speed the pack allows, 1085 rad/s "
     "(rotors.motor_kv_rpm_per_v 700 rpm/V x rotors.battery_voltage_v 14.8 V x 2 pi / 60), by 121 %"),
    ("both_thrust_inputs", [(r"^max_thrust_n = ", 'thrust_coefficient_n_s2_rad2 = { value = 2.767160859375e-06, '
                             'source = "derived" }\nmax_thrust_n = ')],
     "rotors.thrust_coefficient_n_s2_rad2: give exactly one of it and rotors.max_thrust_n"),
    ("thrust_ratio_of_an_older_file",
     [(r"^pwm_cap_fraction = ", 'max_thrust_to_weight = { value = 4.58, source = "paper" }\npwm_cap_fraction = ')],
     "rotors.max_thrust_to_weight: no longer an input: a rotor's maximum thrust comes from its own parts"),
]


@pytest.fixture(scope="module")
def ws(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("plausible") / "ws"
    assert main(["init", str(root)]) == 0
    return root


def _write_spec(ws: Path, name: str, substitutions) -> Path:
    text = (ws / "cad" / "arq.toml").read_text()
    for pattern, repl in substitutions:
        text, n = re.subn(pattern, repl, text, count=1, flags=re.MULTILINE)
        assert n == 1, f"{pattern!r} not in the spec"
    path = ws / "cad" / f"{name}.toml"
    path.write_text(text)
    return path


def _command_id(command: list[str]) -> str:
    return " ".join(command[:2]) + (" baseline" if "--baseline" in command else "")


@pytest.mark.parametrize("case", SPEC_CASES, ids=[c[0] for c in SPEC_CASES])
@pytest.mark.parametrize("command", SPEC_COMMANDS, ids=_command_id)
def test_a_spec_that_is_no_robot_is_refused_by_every_command(ws, capsys, case, command):
    name, substitutions, says = case
    path = _write_spec(ws, name, substitutions)
    try:
        refused(ws, capsys, [a.format(f=path) for a in command], f"{path.name}: {says}")
    finally:
        path.unlink()


# -- user meshes -------------------------------------------------------------------------------------

def _cage_ring(scale: float = 1.0) -> trimesh.Trimesh:
    ring = trimesh.creation.annulus(r_min=0.105, r_max=0.11, height=0.02, sections=64)
    ring.apply_translation([0.175, 0.0, 0.026])
    ring.apply_scale(scale)
    return ring


def _binary_stl(triangles: np.ndarray) -> bytes:
    """A binary STL of (n, 3, 3) vertices written as given (trimesh would not write a NaN)."""
    out = bytearray(b"arq-bench test".ljust(80, b" ") + struct.pack("<I", len(triangles)))
    for tri in np.asarray(triangles, dtype="<f4"):
        out += struct.pack("<3f", 0.0, 0.0, 0.0) + tri.tobytes() + b"\0\0"
    return bytes(out)


def _with_bad_vertex(value: float) -> bytes:
    triangles = _cage_ring().triangles.copy()
    triangles[7, 1, 2] = value
    return _binary_stl(triangles)


def _inside_out() -> bytes:
    ring = _cage_ring()
    ring.invert()
    return _binary_stl(ring.triangles)


FLAT_SQUARE = np.array([[[0.1, 0, 0], [0.2, 0, 0], [0.2, 0.1, 0]], [[0.1, 0, 0], [0.2, 0.1, 0], [0.1, 0.1, 0]],
                        [[0.1, 0, 0], [0.2, 0.1, 0], [0.2, 0, 0]], [[0.1, 0, 0], [0.1, 0.1, 0], [0.2, 0.1, 0]]])
NO_AREA = np.array([[[0.1, 0, 0], [0.2, 0, 0], [0.15, 0, 0]], [[0.1, 0.1, 0.1], [0.1, 0.2, 0.1], [0.1, 0.15, 0.1]]])
MASS = ', mass_kg = { value = 0.04, source = "assumed" }'

MESH_CASES = [
    ("nan_vertex", lambda: _with_bad_vertex(math.nan), "",
     ": a vertex is not a finite number, e.g. (0.279494, 0.0102918, nan), in 1 of its 512 triangles"),
    ("nan_vertex_with_mass", lambda: _with_bad_vertex(math.nan), MASS, ": a vertex is not a finite number"),
    ("inf_vertex", lambda: _with_bad_vertex(math.inf), "", ": a vertex is not a finite number, e.g. (0.279494, "
                                                           "0.0102918, inf)"),
    ("metres_declared_mm", lambda: _binary_stl(_cage_ring().triangles), ', mesh_units = "mm"',
     ": part is 0.22 mm across; it looks like metres: drop mesh_units = \"mm\""),
    ("millimetres_undeclared", lambda: _binary_stl(_cage_ring(1000.0).triangles), "",
     ": part is 220 m across; it looks like millimetres"),
    ("no_triangles", lambda: _binary_stl(np.zeros((0, 3, 3))), "", ": contains no triangles"),
    ("no_area", lambda: _binary_stl(NO_AREA), MASS, ": its triangles have no area"),
    ("flat", lambda: _binary_stl(FLAT_SQUARE), "", ": is flat (0 mm thick), so it encloses no volume"),
    ("flat_with_mass", lambda: _binary_stl(FLAT_SQUARE), MASS, ": is flat (0 mm thick)"),
    ("inside_out", _inside_out, "", " encloses a negative volume (-6.74e-05 m^3): its triangles face inwards"),
]
MESH_READERS = (("urdf", "build"), ("springs", "size"), ("springs", "verify"), ("springs", "identify"),
                ("rig", "run"), ("validate", "--quick"), ("calibrate", "--log"))
"""The commands that draw the parts themselves: the springs and a calibration need the model's masses, and a
command that flies checks the [reference] figures and the control loops against the sum of the parts before it
looks for a URDF; the others show a URDF, which `urdf build` refuses to make from such a mesh."""


@pytest.mark.parametrize("case", MESH_CASES, ids=[c[0] for c in MESH_CASES])
@pytest.mark.parametrize("command", SPEC_COMMANDS, ids=_command_id)
def test_a_user_mesh_that_is_no_solid_is_refused_by_every_command(ws, capsys, case, command):
    name, make, extra, says = case
    mesh = ws / "cad" / f"{name}.stl"
    mesh.write_bytes(make())
    path = _write_spec(ws, name, [(r'^cage = \{ material = "nylon" \}',
                                   f'cage = {{ material = "nylon", mesh = "{mesh.name}"{extra} }}')])
    if tuple(command[:2]) in MESH_READERS:
        says = f"{path.name}: parts.cage.mesh: {mesh}{says}"
    else:  # a URDF is needed, and `urdf build` refuses to make one from this mesh
        says = f"{name}.urdf: not found; run `arq-bench urdf build --spec"
    try:
        refused(ws, capsys, [a.format(f=path) for a in command], says)
    finally:
        path.unlink()
        mesh.unlink()


def test_a_part_drawn_from_degenerate_dimensions_is_refused_not_divided_by_zero(tmp_path, capsys):
    # A propeller disc 1e-12 m thick, let beyond its range: the CAD's disc has no volume (it was a
    # ZeroDivisionError when its given mass was spread over it).
    spec = edit_spec(tmp_path, _value("propeller_thickness_m", "0.004", "1e-12", REASON))
    assert load_spec(spec).dimensions.propeller_thickness_m == 1e-12
    refused(tmp_path, capsys, ["urdf", "build", "--spec", str(spec)],
            "parts.propeller: the part drawn from the spec's dimensions is flat")


# -- the plausible ranges ----------------------------------------------------------------------------

def _number_fields(cls: type, where: str = ""):
    """Every numeric field of the spec's schema: (dotted path, metadata)."""
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        if f.metadata.get("internal"):
            continue
        tp = hints[f.name]
        at = f"{where}.{f.name}" if where else f.name
        if typing.get_origin(tp) is dict:
            tp, at = typing.get_args(tp)[1], f"{at}.*"
        if dataclasses.is_dataclass(tp):
            yield from _number_fields(tp, at)
            continue
        args = [a for a in typing.get_args(tp) if a is not type(None) and a is not Ellipsis]
        if tp in (int, float) or set(args) & {int, float}:
            yield at, f.metadata


def test_every_number_of_the_spec_has_a_plausible_range_inside_its_bounds_with_its_reason():
    fields = dict(_number_fields(schema.PrototypeSpec))
    assert len(fields) > 100
    for at, meta in fields.items():
        assert "plausible" in meta and meta["why"], f"{at} has no plausible range with a reason"
        low, high = meta["plausible"]
        assert low < high, at
        assert low >= meta.get("ge", -math.inf) and low >= meta.get("gt", -math.inf), at
        assert high <= meta.get("le", math.inf) and high <= meta.get("lt", math.inf), at


def test_the_paper_arq_loads_with_every_number_inside_its_plausible_range():
    spec = load_spec(default_spec_path())
    assert spec.name == "ARQ" and spec.beyond_plausible == {}
    assert spec.springs.stiffness_n_m == 12000.0 and spec.hall.rate_hz == 200.0


def test_a_number_beyond_its_range_needs_a_reason_and_with_one_loads(tmp_path):
    with pytest.raises(SpecError, match="springs.stiffness_n_m: implausible"):
        load_spec(edit_spec(tmp_path, _value("stiffness_n_m", "12000.0", "4e5"), name="bare.toml"))
    spec = load_spec(edit_spec(tmp_path, _value("stiffness_n_m", "12000.0", "4e5", REASON), name="reasoned.toml"))
    assert spec.springs.stiffness_n_m == 4e5
    assert spec.beyond_plausible == {"springs.stiffness_n_m": "a test of the reason"}
    assert spec.provenance["springs.stiffness_n_m"].beyond_plausible == "a test of the reason"


def test_the_reason_covers_every_entry_of_a_vector(tmp_path):
    spec = load_spec(edit_spec(tmp_path, _value("k_x", "[12.0, 12.0, 16.0]", "[600.0, 600.0, 800.0]", REASON)))
    assert spec.control.k_x == (600.0, 600.0, 800.0)


def test_a_reason_beside_a_number_changes_neither_the_values_hash_nor_the_urdf_stamp(tmp_path):
    # The same values make the same URDF and fly the same trials, whatever is written beside them.
    density = "density_kg_m3"
    a = load_spec(edit_spec(tmp_path, _value(f"nylon = {{ {density}", "1140.0", "30000.0", REASON), name="a.toml"))
    b = load_spec(edit_spec(tmp_path, _value(f"nylon = {{ {density}", "1140.0", "30000.0",
                                             ', beyond_plausible = "another reason"'), name="b.toml"))
    assert a.canonical_json == b.canonical_json
    assert expected_digest(a, "compliant") == expected_digest(b, "compliant")
    plain = load_spec(edit_spec(tmp_path, name="plain.toml"))
    noted = load_spec(edit_spec(tmp_path, _value("stroke_m", "0.012", "0.012", REASON), name="noted.toml"))
    assert plain.canonical_json == noted.canonical_json == load_spec().canonical_json
    assert a.canonical_json != plain.canonical_json


def test_a_command_line_override_keeps_the_files_reason_for_that_number(tmp_path):
    reasoned = edit_spec(tmp_path, _value("stiffness_n_m", "12000.0", "4e5", REASON))
    assert load_spec(reasoned, {"springs.stiffness_n_m": 5e5}).springs.stiffness_n_m == 5e5
    with pytest.raises(SpecError, match="springs.stiffness_n_m: implausible"):
        load_spec(overrides={"springs.stiffness_n_m": 5e5})


def test_a_prototype_beyond_a_range_with_its_reason_builds(tmp_path, capsys):
    # A cage of tungsten-loaded nylon, 26 times the density: the cage links weigh that much more.
    spec = edit_spec(tmp_path, _value("nylon = { density_kg_m3", "1140.0", "30000.0", REASON))
    assert main(["urdf", "build", "--spec", str(spec), "--project", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert (tmp_path / "urdf" / "proto.urdf").is_file()
    from arq_bench.cad.meshes import resolve_part

    paper = resolve_part("cage", load_spec().parts.cage, load_spec())
    heavy = resolve_part("cage", load_spec(spec).parts.cage, load_spec(spec))
    assert heavy.mass.mass == pytest.approx(paper.mass.mass * 30000.0 / 1140.0, rel=1e-9)
    assert "total mass" in out


# -- the geometry of the cross-field checks, against a second method ----------------------------------

def _cage_band_points(spec, arm: int, n_angle: int = 1441, n_radial: int = 4) -> np.ndarray:
    g = spec.geometry
    a = math.radians(g.arm_angles_deg[arm])
    centre = g.cage_centre_m * np.array([math.cos(a), math.sin(a)])
    phi = a + np.radians(np.linspace(-g.cage_arc_half_angle_deg, g.cage_arc_half_angle_deg, n_angle))
    r = np.linspace(g.cage_arc_radius_m - g.cage_wall_m, g.cage_arc_radius_m, n_radial)
    points = centre[:, None, None] + r[None, None, :] * np.array([np.cos(phi), np.sin(phi)])[:, :, None]
    return points.reshape(2, -1).T


def _in_cage_band(spec, arm: int, points: np.ndarray) -> np.ndarray:
    g = spec.geometry
    a = math.radians(g.arm_angles_deg[arm])
    rel = points - g.cage_centre_m * np.array([math.cos(a), math.sin(a)])
    dist = np.hypot(rel[:, 0], rel[:, 1])
    off = np.degrees(np.abs(np.angle(np.exp(1j * (np.arctan2(rel[:, 1], rel[:, 0]) - a)))))
    return (dist >= g.cage_arc_radius_m - g.cage_wall_m) & (dist <= g.cage_arc_radius_m) & (
        off <= g.cage_arc_half_angle_deg)


def _cages_meet_by_sampling(spec, i: int, j: int) -> bool | None:
    """Whether the cage bands of arms i and j share a point, by sampling band i and testing band j;
    None when the sampling cannot tell (the nearest miss is within the sampling step)."""
    points = _cage_band_points(spec, i)
    if _in_cage_band(spec, j, points).any():
        return True
    g = spec.geometry  # band j grown by a little more than the sampling step
    grown = dataclasses.replace(spec, geometry=dataclasses.replace(
        g, cage_arc_radius_m=g.cage_arc_radius_m + 1e-3, cage_wall_m=g.cage_wall_m + 2e-3,
        cage_arc_half_angle_deg=min(g.cage_arc_half_angle_deg + 1.0, 179.9)))
    return None if _in_cage_band(grown, j, points).any() else False


def test_the_cage_overlap_test_agrees_with_sampling_the_bands():
    base = load_spec()
    rng = np.random.default_rng(13)
    decided = {True: 0, False: 0}
    for _ in range(200):
        half_gap, back = rng.uniform(20.0, 70.0), rng.uniform(110.0, 160.0)
        wall = rng.uniform(0.001, 0.01)
        g = dataclasses.replace(
            base.geometry, arm_angles_deg=(-half_gap, half_gap, back, -back), cage_wall_m=wall,
            cage_arc_radius_m=rng.uniform(0.03 + wall, 0.16), cage_arc_half_angle_deg=rng.uniform(20.0, 175.0))
        spec = dataclasses.replace(base, geometry=g)
        for i, j in ((0, 1), (1, 2), (0, 2), (0, 3), (2, 3), (3, 1)):
            sampled = _cages_meet_by_sampling(spec, i, j)
            if sampled is not None:
                assert cages_meet(g, i, j) == sampled, (g.arm_angles_deg, i, j, g.cage_arc_radius_m, wall,
                                                        g.cage_arc_half_angle_deg)
                decided[sampled] += 1
    assert decided[True] > 50 and decided[False] > 50, decided


def test_the_paper_arqs_cages_clear_each_other_and_closer_arms_make_them_meet():
    g = load_spec().geometry
    assert not any(cages_meet(g, i, j) for i in range(4) for j in range(i + 1, 4))
    closer = dataclasses.replace(g, arm_angles_deg=(-35.0, 35.0, 145.0, -145.0))
    assert cages_meet(closer, 0, 1) and cages_meet(closer, 2, 3) and not cages_meet(closer, 1, 2)


def test_the_range_of_sin_over_an_interval_matches_dense_sampling():
    from arq_bench.spec.consistency import _sin_range

    rng = np.random.default_rng(7)
    for _ in range(500):
        lo = rng.uniform(-3 * math.pi, 3 * math.pi)
        hi = lo + rng.uniform(0.0, 2 * math.pi)
        values = np.sin(np.linspace(lo, hi, 20001))
        low, high = _sin_range(lo, hi)
        assert low == pytest.approx(values.min(), abs=1e-6) and high == pytest.approx(values.max(), abs=1e-6)
