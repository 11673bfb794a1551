"""`arq-bench spec diff NEW --against OLD`: every changed number with its source and tolerance, the
numbers that inherit a provenance no longer true flagged (exit 1), `--fix` and `init --from`
rewriting them as assumed with their values unchanged; `inputs = [...]` on derived and calibrated
numbers."""

from __future__ import annotations

import dataclasses
import json

import pytest
from specfiles import edit_spec, refused

from arq_bench.cli import main
from arq_bench.model.assembly import vehicle_mass_properties
from arq_bench.spec import SpecError, load_spec
from arq_bench.spec.diff import diff_specs
from arq_bench.spec.fields import matching, spec_fields
from arq_bench.workspace import MARKER, default_spec_path

BATTERY = (r"mass_kg = \{ value = 0.299,", "mass_kg = { value = 0.35,")
BALANCE = "components.balance_to_paper_mass.mass_kg"


def run(capsys, *argv):
    capsys.readouterr()
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def test_the_paper_arq_against_itself_changes_nothing(capsys):
    paper = load_spec(default_spec_path())
    assert diff_specs(paper, paper).changes == []
    status, out, _ = run(capsys, "spec", "diff", str(default_spec_path()), "--against", str(default_spec_path()))
    assert status == 0 and "0 changed, 0 flagged" in out


def test_a_changed_battery_mass_flags_its_inherited_provenance_and_the_balance(tmp_path, capsys):
    path = edit_spec(tmp_path, BATTERY)
    result = diff_specs(load_spec(path), load_spec(default_spec_path()))
    changed = {c.field: c for c in result.changes}
    assert set(changed) == {"components.battery.mass_kg", BALANCE}
    battery = changed["components.battery.mass_kg"]
    assert (battery.kind, battery.old, battery.new, battery.source) == ("changed", 0.299, 0.35, "derived")
    assert battery.flag and battery.tolerance == "±5 % (default for derived)"
    balance = changed[BALANCE]
    assert balance.kind == "inputs" and balance.old == balance.new == 0.39655
    assert balance.inputs_changed == ("components.battery.mass_kg",)
    status, out, _ = run(capsys, "spec", "diff", str(path), "--against", str(default_spec_path()))
    assert status == 1
    assert "0.299 -> 0.35" in out and out.count("FLAGGED") == 2


def test_fix_rewrites_the_flagged_numbers_as_assumed_and_nothing_else(tmp_path, capsys):
    path = edit_spec(tmp_path, BATTERY)
    before_text, before = path.read_text(), load_spec(path)
    status, out, _ = run(capsys, "spec", "diff", str(path), "--against", str(default_spec_path()), "--fix")
    assert status == 0 and "rewrote components.battery.mass_kg as assumed" in out
    after = load_spec(path)
    assert after.canonical_json == before.canonical_json  # the values are untouched
    for where in ("components.battery.mass_kg", BALANCE):
        p = after.provenance[where]
        assert p.source == "assumed" and p.note.startswith(f"was {before.provenance[where].source}: ")
        assert p.inputs == ()
    assert "changed from 0.299 in" in after.provenance["components.battery.mass_kg"].note
    assert "inputs changed from" in after.provenance[BALANCE].note
    # Only those two lines of the file changed: comments and layout stay.
    old_lines, new_lines = before_text.splitlines(), path.read_text().splitlines()
    assert len(old_lines) == len(new_lines)
    assert sum(a != b for a, b in zip(old_lines, new_lines)) == 2
    status, out, _ = run(capsys, "spec", "diff", str(path), "--against", str(default_spec_path()))
    assert status == 0 and "1 changed, 0 flagged" in out


def test_a_datasheet_or_paper_figure_changed_is_flagged_unless_its_provenance_is_written_anew(tmp_path):
    paper = load_spec(default_spec_path())
    kept = edit_spec(tmp_path, (r"value = 0.0372,", "value = 0.045,"), name="kept.toml")
    flagged = {c.field for c in diff_specs(load_spec(kept), paper).flagged}
    assert "components.flight_controller.mass_kg" in flagged
    anew = edit_spec(tmp_path, (r'value = 0.0372, source = "datasheet", note = "Pixhawk 4 Mini"',
                                'value = 0.045, source = "datasheet", note = "Pixhawk 6C Mini"'), name="anew.toml")
    assert "components.flight_controller.mass_kg" not in {c.field for c in diff_specs(load_spec(anew), paper).flagged}
    # An assumed number claims nothing: changing it flags only what is computed from it.
    damp = edit_spec(tmp_path, (r"damping_n_s_m = \{ value = 15.0, source = \"assumed\", note = \"oil",
                                'damping_n_s_m = { value = 20.0, source = "assumed", note = "oil'), name="damp.toml")
    result = diff_specs(load_spec(damp), paper)
    assert [c.field for c in result.changes] == ["springs.damping_n_s_m"] and not result.flagged
    assert result.changes[0].note_kept  # shown with its old note, for the reader to judge


def test_the_contact_stiffness_is_flagged_after_the_cage_changed(tmp_path):
    path = edit_spec(tmp_path, (r"cage_wall_m = \{ value = 0.0015,", "cage_wall_m = { value = 0.002,"))
    result = diff_specs(load_spec(path), load_spec(default_spec_path()))
    flagged = {c.field: c for c in result.flagged}
    # The contact stiffness itself follows the cage (the loader derives it); what the paper ARQ calibrated on its
    # own cage and this one inherits is the factor.
    assert {"contact.cage_contact_factor", "contact.cage_series_factor", "springs.stiffness_n_m",
            "geometry.cage_band_height_m", BALANCE} <= set(flagged)
    assert "contact.stiffness_n_m" not in flagged
    assert all(c.kind == "inputs" and c.inputs_changed == ("geometry.cage_wall_m",) for c in flagged.values())
    assert "geometry.cage_wall_m" not in flagged  # assumed: its new value claims nothing


def test_materials_and_components_compare_by_name(tmp_path):
    extra = ('[components.extra]\nmass_kg = { value = 0.01, source = "assumed" }\n'
             'size_m = { value = [0.01, 0.01, 0.01], source = "assumed" }\n'
             'position_m = { value = [0.0, 0.0, 0.0], source = "assumed" }\n\n[components.adc_board]')
    path = edit_spec(tmp_path, (r"^\[components.adc_board\]$", extra),
                     (r'^ndfeb = .*$', 'ndfeb = { density_kg_m3 = { value = 7500.0, source = "datasheet" } }\n'
                      'steel = { density_kg_m3 = { value = 7850.0, source = "datasheet" } }'))
    result = diff_specs(load_spec(path), load_spec(default_spec_path()))
    kinds = {c.field: c.kind for c in result.changes}
    assert kinds["components.extra.mass_kg"] == "added" and kinds["materials.steel.density_kg_m3"] == "added"
    back = diff_specs(load_spec(default_spec_path()), load_spec(path))
    assert {c.field: c.kind for c in back.changes}["components.extra.mass_kg"] == "removed"
    # A part added to the mass is an input of the balance.
    assert BALANCE in {c.field for c in result.flagged}


def test_the_balance_names_every_field_that_changes_the_modelled_mass():
    """Each geometry, dimension, density and mass field is nudged: those that move the model's
    mass must be among the balance's inputs (else a changed one would leave it unflagged)."""
    paper = load_spec(default_spec_path())
    m0 = vehicle_mass_properties(paper).mass
    names = spec_fields(paper)
    covered = {n for pat in paper.provenance[BALANCE].inputs for n in matching(pat, names, BALANCE)}
    moved = set()
    for name, value in names.items():
        if name.split(".")[0] not in ("geometry", "dimensions", "materials", "parts", "components") or name == BALANCE:
            continue
        if isinstance(value, (bool, str)) or name.endswith(("position_m", "size_m")):
            continue
        for factor in (1.01, 0.99):
            new = [v * factor for v in value] if isinstance(value, tuple) else value * factor
            if name == "geometry.arm_angles_deg":
                new = [value[0] + 1.0, *value[1:]]
            try:
                spec = load_spec(default_spec_path(), {name: new})
            except SpecError:
                continue
            if abs(vehicle_mass_properties(spec).mass - m0) > 1e-9:
                moved.add(name)
            break
    assert moved - covered == set()
    assert "components.battery.mass_kg" in moved and "geometry.cage_wall_m" in moved  # the nudge does reach


def test_inputs_are_provenance_not_values(tmp_path):
    paper = load_spec(default_spec_path())
    assert paper.provenance["components.battery.mass_kg"].inputs == ("reference.total_mass_kg",
                                                                     "reference.mass_without_battery_kg")
    bare = edit_spec(tmp_path, (r'inputs = \[[^\]]*\], ', ""))
    assert load_spec(bare).canonical_json == paper.canonical_json


CENTRE_INPUTS = r'source = "derived", inputs = \["geometry.prop_height_m"\]'


@pytest.mark.parametrize("substitution, says", [
    ((CENTRE_INPUTS, 'source = "derived", inputs = ["geometry.prop_hieght_m"]'),
     "geometry.cage_band_centre_z_m.inputs: 'geometry.prop_hieght_m': no such field"),
    ((CENTRE_INPUTS, 'source = "derived", inputs = "geometry.prop_height_m"'),
     "geometry.cage_band_centre_z_m.inputs: must be a list of field names"),
    ((r'(stroke_m = \{ value = 0.012, source = "assumed"),', r'\1, inputs = ["geometry.prop_height_m"],'),
     "geometry.stroke_m.inputs: only a derived or calibrated number is computed from others"),
])
def test_bad_inputs_are_one_line(tmp_path, capsys, substitution, says):
    path = edit_spec(tmp_path, substitution)
    refused(tmp_path, capsys, ["spec", "diff", str(path)], says)


def test_bad_files_are_one_line_exit_2(tmp_path, capsys):
    (tmp_path / MARKER).touch()
    (tmp_path / "bad.toml").write_text("name = \n")
    refused(tmp_path, capsys, ["spec", "diff", str(tmp_path / "bad.toml")], "not valid TOML")
    refused(tmp_path, capsys, ["spec", "diff", str(tmp_path / "none.toml")], "file not found")
    refused(tmp_path, capsys, ["spec", "diff", str(default_spec_path()), "--against", str(tmp_path / "bad.toml")],
            "not valid TOML")


def test_json_lists_the_changes(tmp_path, capsys):
    path = edit_spec(tmp_path, BATTERY)
    status, out, _ = run(capsys, "spec", "diff", str(path), "--json")
    data = json.loads(out)
    assert status == 1 and data["flagged"] == 2
    assert {c["field"] for c in data["changes"] if c["flagged"]} == {"components.battery.mass_kg", BALANCE}


def test_init_from_a_changed_spec_rewrites_what_it_inherits_from_the_paper_arq(tmp_path, capsys):
    (tmp_path / "src").mkdir()
    src = edit_spec(tmp_path / "src", BATTERY)
    status, out, _ = run(capsys, "init", str(tmp_path / "ws"), "--from", str(src))
    assert status == 0
    assert "rewrote components.battery.mass_kg as assumed" in out and f"rewrote {BALANCE} as assumed" in out
    copy = load_spec(tmp_path / "ws" / "cad" / "proto.toml")
    assert copy.canonical_json == load_spec(src).canonical_json
    assert copy.provenance["components.battery.mass_kg"].source == "assumed"
    assert "the paper ARQ" in copy.provenance[BALANCE].note
    assert not diff_specs(copy, load_spec(default_spec_path())).flagged
    # The paper ARQ itself has nothing to rewrite.
    status, out, _ = run(capsys, "init", str(tmp_path / "ws2"), "--from", str(default_spec_path()))
    assert status == 0 and "rewrote" not in out
    assert (tmp_path / "ws2" / "cad" / "arq.toml").read_text() == default_spec_path().read_text()


def test_every_field_of_the_spec_is_listed_once():
    paper = load_spec(default_spec_path())
    names = spec_fields(paper)
    assert set(paper.provenance) <= set(names)  # every number is a field
    assert "parts.cage.material" in names and "fidelity.rotor_drag" in names
    assert not any(f.name in names for f in dataclasses.fields(paper) if f.metadata.get("internal"))
