"""Bad input to `arq-bench urdf build`: one line naming the field and the reason, exit 2,
and nothing written."""

from __future__ import annotations

import pytest
import trimesh
from specfiles import edit_spec

from arq_bench.cli import main


def run_build(capsys, spec, tmp_path):
    out = tmp_path / "out"
    status = main(["urdf", "build", "--spec", str(spec), "--out", str(out / "urdf"),
                   "--meshes", str(out / "meshes")])
    err = capsys.readouterr().err
    return status, err, out


CASES = [
    ("malformed_toml", [(r"^\[springs\]$", "[springs")], "not valid TOML"),
    ("wrong_type", [(r"stiffness_n_m = \{ value = 12000.0", 'stiffness_n_m = { value = "stiff"')],
     "springs.stiffness_n_m: must be a number, got a string"),
    ("missing_field", [(r"^preload_n = .*$", "")], "springs.preload_n: missing"),
    ("negative_mass", [(r"value = 0.0372,", "value = -0.0372,")],
     "components.flight_controller.mass_kg: negative: must be greater than 0 kg"),
    ("negative_density", [(r"density_kg_m3 = \{ value = 1140.0", "density_kg_m3 = { value = -1140.0")],
     "materials.nylon.density_kg_m3: negative"),
    ("stroke_longer_than_arm", [(r"stroke_m = \{ value = 0.012", "stroke_m = { value = 0.05")],
     "geometry.stroke_m: stroke 50.0 mm is not shorter than the sliding arm"),
    ("cage_not_enclosing_prop", [(r"cage_arc_radius_m = \{ value = 0.120", "cage_arc_radius_m = { value = 0.080")],
     "geometry.cage_arc_radius_m: cage does not enclose the propeller"),
    ("unknown_key", [(r"^\[springs\]$", "[springs]\nstifness_n_m = { value = 1.0, source = \"assumed\" }")],
     "springs.stifness_n_m: unknown key"),
    ("missing_provenance", [(r'preload_n = \{ value = 4.0, source = "assumed",', "preload_n = { value = 4.0,")],
     "springs.preload_n.source: missing"),
    ("bare_number", [(r"^preload_n = .*$", "preload_n = 4.0")],
     "springs.preload_n: must be written with its provenance"),
    ("unknown_material", [(r'cage = \{ material = "nylon" \}', 'cage = { material = "kevlar" }')],
     "parts.cage.material: unknown material 'kevlar'"),
    ("missing_mesh", [(r'cage = \{ material = "nylon" \}', 'cage = { material = "nylon", mesh = "nowhere.stl" }')],
     "parts.cage.mesh:"),
]


@pytest.mark.parametrize("name, subs, message", CASES, ids=[c[0] for c in CASES])
def test_bad_spec_gets_one_line_exit_2_and_writes_nothing(name, subs, message, capsys, tmp_path):
    spec = edit_spec(tmp_path, *subs)
    status, err, out = run_build(capsys, spec, tmp_path)
    assert status == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("error: ")
    assert message in lines[0]
    assert str(spec.name) in lines[0]
    assert not out.exists()


def _cage_mesh(scale: float = 1.0) -> trimesh.Trimesh:
    ring = trimesh.creation.annulus(r_min=0.105, r_max=0.11, height=0.02, sections=64)
    ring.apply_translation([0.175, 0.0, 0.026])
    ring.apply_scale(scale)
    return ring


def test_a_mesh_in_millimetres_is_refused_not_scaled(capsys, tmp_path):
    (tmp_path / "cad").mkdir()
    _cage_mesh(1000.0).export(tmp_path / "cad" / "cage_mm.stl")
    spec = edit_spec(tmp_path, (r'cage = \{ material = "nylon" \}',
                                'cage = { material = "nylon", mesh = "cage_mm.stl" }'))
    status, err, out = run_build(capsys, spec, tmp_path)
    assert status == 2
    assert "parts.cage.mesh" in err and "looks like millimetres" in err
    assert not out.exists()


def test_a_mesh_declared_in_millimetres_is_scaled_to_metres(tmp_path):
    from arq_bench.cad.meshes import resolve_part
    from arq_bench.spec import load_spec

    (tmp_path / "cad").mkdir()
    _cage_mesh(1000.0).export(tmp_path / "cad" / "cage_mm.stl")
    spec = load_spec(edit_spec(tmp_path, (r'cage = \{ material = "nylon" \}',
                                          'cage = { material = "nylon", mesh = "cage_mm.stl", mesh_units = "mm" }')))
    part = resolve_part("cage", spec.parts.cage, spec)
    assert part.mesh.extents.max() == pytest.approx(0.22, rel=1e-6)


def test_a_mesh_that_is_not_watertight_is_refused_without_a_mass(capsys, tmp_path):
    (tmp_path / "cad").mkdir()
    open_ring = _cage_mesh()
    open_ring.update_faces(list(range(len(open_ring.faces) - 4)))  # punch a hole
    open_ring.export(tmp_path / "cad" / "cage_open.stl")
    spec = edit_spec(tmp_path, (r'cage = \{ material = "nylon" \}',
                                'cage = { material = "nylon", mesh = "cage_open.stl" }'))
    status, err, out = run_build(capsys, spec, tmp_path)
    assert status == 2
    assert "parts.cage.mesh" in err and "not watertight" in err and "parts.cage.mass_kg" in err
    assert not out.exists()


def test_a_mesh_that_is_not_watertight_is_used_when_its_mass_is_given(tmp_path):
    from arq_bench.cad.meshes import resolve_part
    from arq_bench.spec import load_spec

    (tmp_path / "cad").mkdir()
    open_ring = _cage_mesh()
    open_ring.update_faces(list(range(len(open_ring.faces) - 4)))
    open_ring.export(tmp_path / "cad" / "cage_open.stl")
    spec = load_spec(edit_spec(tmp_path, (
        r'cage = \{ material = "nylon" \}',
        'cage = { mesh = "cage_open.stl", material = "nylon", mass_kg = { value = 0.05, source = "assumed" } }')))
    assert resolve_part("cage", spec.parts.cage, spec).mass.mass == pytest.approx(0.05)
    # The cage's material stays named: its stiffness and strength are modelled from it
    # (arq_bench/parts/cage.py); without one the cage is refused.
    from arq_bench.spec import SpecError

    with pytest.raises(SpecError, match="parts.cage.material: the cage's material needs youngs_modulus_pa"):
        no_material = 'cage = { mesh = "cage_open.stl", mass_kg = { value = 0.05, source = "assumed" } }'
        load_spec(edit_spec(tmp_path, (r'cage = \{ material = "nylon" \}', no_material), name="no_material.toml"))


def test_a_bad_override_names_the_field(tmp_path):
    from arq_bench.spec import SpecError, load_spec

    with pytest.raises(SpecError, match="springs.stiffness_n_m: negative"):
        load_spec(overrides={"springs.stiffness_n_m": -5.0})
    with pytest.raises(SpecError, match="override springs.nothing: no such field"):
        load_spec(overrides={"springs.nothing": 1.0})


def test_every_number_of_the_default_spec_has_a_known_source():
    from arq_bench.spec import load_spec
    from arq_bench.spec.schema import SOURCES

    spec = load_spec()
    assert len(spec.provenance) > 100
    assert {p.source for p in spec.provenance.values()} <= set(SOURCES)
    assert spec.provenance["reference.total_mass_kg"].source == "paper"
    assert spec.provenance["detection.threshold"].source == "paper"
