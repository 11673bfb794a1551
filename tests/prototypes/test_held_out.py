"""Prototypes that are not the paper's ARQ (issue 20): each is refused before any flight with one line
naming the part and the number, or flown with its own Hall chain, cage, rotors and gains, the gains
designed by `arq-bench control tune --write` and the springs by `springs size --write` (no number typed
by hand beyond the parts), and recovers on the one-arm wall at 2.58 m/s in at least 2 of 3 trials."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from specfiles import snapshot

from arq_bench.cli import main
from arq_bench.model.assembly import vehicle_mass_properties
from arq_bench.spec import load_spec

from . import edits

REPO = Path(__file__).resolve().parents[2]

FLOWN = {"arq10": edits.arq10, "petg_cage": edits.petg_cage, "four_cell": edits.four_cell_battery}
REFUSED = {"arq10_paper_magnet": (lambda: edits.arq10("paper"), "hall: at rest"),
           "small_magnet": (edits.small_magnet, "hall: at rest")}


def _run(ws, capsys, *argv) -> tuple[int, str, str]:
    capsys.readouterr()
    status = main([*argv, "--project", str(ws)])
    out, err = capsys.readouterr()
    return status, out, err


@pytest.mark.parametrize("name", sorted(REFUSED))
def test_a_prototype_whose_hall_chain_cannot_read_its_arm_is_refused_before_any_flight(tmp_path, capsys, name):
    make, says = REFUSED[name]
    spec = edits.write_workspace(tmp_path, name, make())
    before = snapshot(tmp_path)
    for argv in (["urdf", "build"], ["rig", "run", "wall_one_arm", "--trials", "1"], ["springs", "size"]):
        status, out, err = _run(tmp_path, capsys, *argv, "--spec", str(spec))
        lines = [line for line in err.splitlines() if line.strip()]
        assert status == 2 and len(lines) == 1 and says in lines[0], (argv, err)
        assert "magnet" in lines[0] and "geometry.hall_gap_at_full_stroke_m" in lines[0]
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize("name", sorted(FLOWN))
def test_a_prototype_of_its_own_parts_is_tuned_sized_and_recovers_on_the_wall(tmp_path, capsys, name):
    spec = edits.write_workspace(tmp_path, name, FLOWN[name]())
    before = load_spec(spec)
    for argv in (["urdf", "build"], ["control", "tune", "--write"], ["springs", "size", "--write"], ["urdf", "build"]):
        status, out, err = _run(tmp_path, capsys, *argv, "--spec", str(spec))
        assert status == 0, (argv, out, err)
    after = load_spec(spec)
    # Its gains are its own: designed for this body (derived), and its springs sized for it.
    assert after.control != before.control and after.springs != before.springs
    assert after.provenance["control.rate_p"].source == "derived"
    status, out, err = _run(tmp_path, capsys, "rig", "run", "wall_one_arm", "--trials", "3", "--json", "--spec",
                            str(spec))
    assert status == 0, err
    trials = json.loads(out)["trials"]
    recovered = [t for t in trials if t["outcome"] == "recovered"]
    assert len(recovered) >= 2, [(t["outcome"], t["summary"]) for t in trials]
    # It flew its own robot: the mass its parts sum to (the [reference] mass is only a check).
    # (to 0.02 g: the flown body's mass leaves out the URDF's twelve 1 mg frame links)
    assert trials[0]["conditions"]["vehicle_mass_kg"] == pytest.approx(vehicle_mass_properties(after).mass, abs=2e-5)
    assert all(2.4 < t["summary"]["contact_speed_m_s"] < 2.8 for t in recovered)


def test_the_readme_s_second_prototype_is_the_one_flown_here():
    """docs/examples/arq10.toml (README's worked example) is the user's robot these tests fly: the paper
    ARQ's spec with the numbers of edits.arq10 changed (regenerate it from there after a change)."""
    assert (REPO / "docs" / "examples" / "arq10.toml").read_text() == edits.arq10()
