"""The multi-objective design search: limit speed against added mass, the spec's checks as
constraints that steer the search, the Pareto front in design.json and as a figure, a point of it
written as a spec; the cage's material from a table with its sources."""

from __future__ import annotations

import contextlib
import json
import sqlite3
from pathlib import Path
from types import SimpleNamespace

import pytest

from arq_bench.cli import main
from arq_bench.errors import ArqError
from arq_bench.parts.materials import CAGE_MATERIALS
from arq_bench.spec import load_spec
from arq_bench.studies.pareto import CONSTRAINTS, ChoiceAxis, ElementAxis, TradeStudy, parse_axis, pick_point
from arq_bench.workspace import Workspace

CHEAP = ["--set", "conditions.run_up_m=1.0", "--set", "conditions.cruise_s=0.1", "--speeds", "2.0:2.5:0.5",
         "--trials", "2", "--workers", "1", "--no-progress"]


@pytest.fixture(scope="module")
def workspace(tmp_path_factory):
    ws = tmp_path_factory.mktemp("pareto") / "ws"
    assert main(["init", str(ws)]) == 0
    return ws


def _dominated(p, rows) -> bool:
    return any(q["limit_speed_m_s"] >= p["limit_speed_m_s"] and q["added_mass_kg"] <= p["added_mass_kg"]
               and (q["limit_speed_m_s"] > p["limit_speed_m_s"] or q["added_mass_kg"] < p["added_mass_kg"])
               for q in rows)


def test_axes_parse_a_number_a_vector_entry_and_a_material_list():
    assert parse_axis("geometry.stroke_m=0.008:0.02").field == "geometry.stroke_m"
    e = parse_axis("dimensions.cage_spoke_section_m[1]=0.002:0.006:log")
    assert isinstance(e, ElementAxis) and (e.vector, e.index, e.low, e.high, e.log) == (
        "dimensions.cage_spoke_section_m", 1, 0.002, 0.006, True)
    c = parse_axis("parts.cage.material=nylon, cfrp_fabric")
    assert isinstance(c, ChoiceAxis) and c.choices == ("nylon", "cfrp_fabric")
    for bad in ("parts.cage.material=", "parts.cage.material=a,a", "dimensions.cage_spoke_section_m[0]=2:1"):
        with pytest.raises(ArqError):
            parse_axis(bad)


def test_every_cage_material_of_the_table_has_its_source_and_makes_a_cage(workspace):
    """Each row loads into the prototype as its cage's material: a stiffer material a stiffer cage."""
    import tomllib

    raw = tomllib.loads((workspace / "cad" / "arq.toml").read_text())["materials"]
    stiffness = {}
    for name, m in CAGE_MATERIALS.items():
        assert m.source and m.density_kg_m3 > 0 and m.strength_pa < m.youngs_modulus_pa
        spec = load_spec(workspace / "cad" / "arq.toml", {"parts.cage.material": name,
                                                          "materials": {**raw, name: m.spec_row()}})
        assert spec.provenance[f"materials.{name}.youngs_modulus_pa"].source == "datasheet"
        stiffness[m.youngs_modulus_pa] = spec.contact.stiffness_n_m
    ordered = [stiffness[e] for e in sorted(stiffness)]
    assert ordered == sorted(ordered) and ordered[0] < ordered[-1]


def _stub(values: dict) -> dict:
    """A candidate not flown: strokes above 15 mm are refused by the Hall chain yet score best of
    all (fast and light), so that only the constraint can keep a search away from them; below,
    speed rises with the stroke and the damping, and so does the mass with the stroke."""
    s, d = values["geometry.stroke_m"], values["springs.damping_n_s_m"]
    c = dict.fromkeys(CONSTRAINTS, 0.0)
    c["hall"] = (s - 0.015) / 0.015
    if c["hall"] > 0:
        return {"limit_speed_m_s": 9.0, "added_mass_kg": -1.0, "mass_gain": None, "constraints": c,
                "refused": "hall: stub", "measured": False, "details": {}}
    return {"limit_speed_m_s": round(2 + 100 * (s - 0.008) + d / 100, 1),  # (steps: candidates tie)
            "added_mass_kg": round(10 * (s - 0.008) ** 0.5, 3), "mass_gain": 0.0, "constraints": c, "refused": "",
            "measured": True, "details": {}}


class _NoEngine:
    """No campaign is flown: nothing to start."""

    def start(self) -> None:
        pass


def _unconstrained_share(sampler: str, n: int) -> float:
    """The share of refused proposals after the 20th of ``n`` by the same seeded sampler on the same
    stub, told nothing of the constraint (the refused ones only scored)."""
    import optuna

    opt = optuna.create_study(directions=["maximize", "minimize"], sampler=optuna.samplers.NSGAIISampler(
        population_size=10, seed=2) if sampler == "nsga2" else optuna.samplers.TPESampler(seed=2))
    opt.enqueue_trial({"geometry.stroke_m": 0.012, "springs.damping_n_s_m": 15.0})
    refused = []

    def objective(trial):
        p = _stub({"geometry.stroke_m": trial.suggest_float("geometry.stroke_m", 0.008, 0.020),
                   "springs.damping_n_s_m": trial.suggest_float("springs.damping_n_s_m", 5.0, 80.0)})
        refused.append(p["constraints"]["hall"] > 0)
        return p["limit_speed_m_s"], p["added_mass_kg"]

    opt.optimize(objective, n_trials=n)
    return sum(refused[20:]) / (n - 20)


@pytest.mark.parametrize("sampler", ["tpe", "nsga2"])
def test_the_front_holds_only_feasible_non_dominated_candidates_and_refusals_steer_the_search(
        workspace, monkeypatch, sampler):
    import optuna

    from arq_bench.studies.design import DesignAxis
    from arq_bench.studies.pareto import trade_summary

    axes = [DesignAxis.parse("geometry.stroke_m=0.008:0.020"), DesignAxis.parse("springs.damping_n_s_m=5:80")]
    study = TradeStudy("wall_one_arm", axes, Workspace(workspace), None, trials=2, target=0.3, seed=2,
                       sampler=sampler, population=10)
    monkeypatch.setattr(study, "measure", _stub)
    monkeypatch.setattr(study, "_engine_open", lambda: contextlib.nullcontext(_NoEngine()))
    monkeypatch.setattr(study, "storage", optuna.storages.InMemoryStorage)
    opt = study.search(40)
    result = trade_summary(study, opt)
    rows = result["trials"]
    feasible = [r for r in rows if r["feasible"]]
    refused = [r for r in rows if not r["feasible"]]
    assert refused and feasible and result["refused"] == len(refused)
    assert result["baseline"]["number"] == 0 and result["baseline"]["values"] == {
        "geometry.stroke_m": 0.012, "springs.damping_n_s_m": 15.0}
    front_numbers = {r["number"] for r in result["front"]}
    # The front: exactly the feasible candidates no other feasible one dominates.
    assert front_numbers == {r["number"] for r in feasible if not _dominated(r, feasible)}
    assert not front_numbers & {r["number"] for r in refused}  # (though each refused one dominates them all)
    for r in refused:  # recorded with its violation, for the sampler and in design.json
        assert r["constraints"]["hall"] > 0 and r["refused"] == "hall: stub"
        assert opt.trials[r["number"]].constraints["hall"] == r["constraints"]["hall"]
    # Steered: after the 20th candidate the refused region is proposed less often than by the
    # same sampler told only the refused candidates' (attractive) scores.
    assert sum(not r["feasible"] for r in rows[20:]) / 20 < _unconstrained_share(sampler, 40)


def test_a_point_is_picked_by_its_trial_or_as_the_fastest_within_a_mass_budget():
    front = [{"number": 3, "limit_speed_m_s": 2.0, "added_mass_kg": -0.01},
             {"number": 7, "limit_speed_m_s": 3.0, "added_mass_kg": 0.02},
             {"number": 9, "limit_speed_m_s": 3.5, "added_mass_kg": 0.05}]
    assert pick_point(front)["number"] == 9
    assert pick_point(front, mass_budget_kg=0.03)["number"] == 7
    assert pick_point(front, pick=3)["number"] == 3
    with pytest.raises(ArqError, match="--pick 4: not on the front"):
        pick_point(front, pick=4)
    with pytest.raises(ArqError, match="no point of the front within it"):
        pick_point(front, mass_budget_kg=-0.02)
    with pytest.raises(ArqError, match="no feasible candidate"):
        pick_point([])


def _rows(db: Path) -> list[tuple]:
    with sqlite3.connect(db) as con:
        return con.execute("SELECT t.number, p.param_name, p.param_value FROM trials t JOIN trial_params p "
                           "ON p.trial_id = t.trial_id ORDER BY t.number, p.param_name").fetchall()


def test_a_small_search_refuses_a_stroke_the_hall_chain_cannot_read_resumes_and_writes_a_picked_point(
        workspace, monkeypatch, capsys):
    """Strokes up to 20 mm (the Hall chain refuses those from about 15 mm) and the cage's material:
    a refused stroke is a completed trial with its Hall violation, never on the front; a second run
    resumes the study (its first trials kept) and writes the picked point of the front as a spec
    (its stroke and its cage's material, with the material's row and sources)."""
    monkeypatch.chdir(workspace)
    argv = ["design", "pareto", "wall_one_arm", "--vary", "geometry.stroke_m=0.008:0.020", "--vary",
            "parts.cage.material=nylon,cfrp_fabric,pa12_sls", "--seed", "4", *CHEAP, "--json"]
    assert main([*argv, "--budget", "3"]) == 0
    folder = workspace / "results" / "design-wall_one_arm-arq-pareto"
    first = _rows(folder / "optuna.sqlite")
    capsys.readouterr()
    assert main([*argv, "--budget", "5"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["finished"] == 5 and _rows(folder / "optuna.sqlite")[:len(first)] == first  # resumed
    assert json.loads((folder / "design.json").read_text()) == json.loads(json.dumps(out, default=str))
    refused = [r for r in out["trials"] if not r["feasible"]]
    assert refused, "seed 4 proposes a stroke the Hall chain refuses within 5 trials"
    for r in refused:
        assert r["values"]["geometry.stroke_m"] > 0.012 and r["constraints"]["hall"] > 0
        assert ": hall: " in r["refused"] and not r["measured"]
    front = out["front"]
    assert front and {r["number"] for r in front}.isdisjoint(r["number"] for r in refused)
    feasible = [r for r in out["trials"] if r["feasible"]]
    assert all(not _dominated(r, feasible) for r in front)
    assert out["baseline"]["number"] == 0 and out["baseline"]["added_mass_kg"] == 0.0
    assert Path(out["figures"][0]).stat().st_size > 5_000
    # --write --pick: that point of the front as a spec of its own.
    chosen = max(front, key=lambda r: r["added_mass_kg"])
    capsys.readouterr()
    assert main([*argv, "--budget", "5", "--write", "cad/picked.toml", "--pick", str(chosen["number"])]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["finished"] == 5 and out["picked"]["number"] == chosen["number"]
    written = load_spec(workspace / "cad" / "picked.toml")
    assert written.geometry.stroke_m == pytest.approx(chosen["values"]["geometry.stroke_m"])
    assert written.parts.cage.material == chosen["values"]["parts.cage.material"]
    if written.parts.cage.material in CAGE_MATERIALS:
        row = CAGE_MATERIALS[written.parts.cage.material]
        assert written.materials[row.name].youngs_modulus_pa == row.youngs_modulus_pa
        assert row.source in written.provenance[f"materials.{row.name}.strength_pa"].note
    assert (workspace / "urdf" / "picked.urdf").is_file() and out["written"]["held_out"] is not None


@pytest.mark.parametrize("extra, says", [
    (["--vary", "parts.cage.material=nylon,unobtainium"], "cage material 'unobtainium': not in the table"),
    (["--vary", "geometry.stroke_m=-0.01:0.02"], "--vary geometry.stroke_m=-0.01:0.02: -0.01 is not buildable"),
    (["--vary", "geometry.stroke_m=0.008:0.2"], "0.2 is not buildable"),
    (["--vary", "dimensions.cage_spoke_section_m[2]=0.002:0.006"], "is not a vector with an entry 2"),
    (["--vary", "geometry.stroke_m=0.008:0.012", "--pick", "0"], "--pick and --mass-budget choose the point"),
])
def test_bad_input_is_one_line_and_nothing_is_run(tmp_path, capsys, extra, says):
    ws = tmp_path / "ws"
    assert main(["init", str(ws)]) == 0
    capsys.readouterr()
    assert main(["design", "pareto", "wall_one_arm", "--project", str(ws), *CHEAP, *extra]) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if not line.startswith("note:")]
    assert len(err) == 1 and says in err[0]
    assert not (ws / "results" / "rigs.sqlite").exists()


def test_a_candidate_of_a_table_material_is_drawn_per_trial_from_its_own_overrides(workspace):
    """Under --uncertain each trial's robot is the candidate's overrides (the [materials] table with
    the row added) then its draw: a draw must not write into those overrides, or the next trial's
    robot is not the candidate's (it was refused as loaded with other overrides)."""
    from arq_bench.studies.design import DesignAxis
    from arq_bench.uncertainty import trial_draw

    study = TradeStudy("wall_one_arm", [parse_axis("parts.cage.material=nylon,petg"),
                                        DesignAxis.parse("geometry.stroke_m=0.010:0.012")],
                       Workspace(workspace), None, trials=2, target=0.3)
    overrides = study.overrides_of({"parts.cage.material": "petg", "geometry.stroke_m": 0.011})
    before = json.dumps(overrides, sort_keys=True)
    spec = load_spec(study.base_path, overrides)
    densities = set()
    for seed in range(3):
        drawn = trial_draw(spec, seed, True, None, overrides).spec
        assert drawn.parts.cage.material == "petg"
        densities.add(drawn.materials["petg"].density_kg_m3)
    assert json.dumps(overrides, sort_keys=True) == before and len(densities) == 3


def test_a_candidate_whose_drawn_robot_does_not_fit_together_is_a_rig_refusal(workspace):
    """Under --uncertain a campaign still refuses a drawn robot that does not fit together (a negative
    preload, say: not the Hall rest margin, whose robots are flown), before or while the candidate's
    campaigns run: the candidate is then refused by the rig, not flown, its Hall chain judged nominal."""
    from arq_bench.studies.design import DesignAxis

    study = TradeStudy("wall_one_arm", [DesignAxis.parse("geometry.stroke_m=0.010:0.012")], Workspace(workspace), None,
                       trials=2, target=0.3, uncertain=True)
    message = "the trial of seed 7: the drawn robot does not fit together (x.toml: springs.preload_n: negative)"

    def refuse(*_args, **_kw):
        raise ArqError(message)

    for where in ("prototype", "_measure"):
        with pytest.MonkeyPatch.context() as mp:
            if where == "_measure":
                mp.setattr(study, "prototype", lambda values: SimpleNamespace(check_built=lambda *a: None))
                mp.setattr(study, "total_mass_kg", lambda proto: 1.0)
                mp.setattr(study, "base_mass_kg", lambda: 1.0)
            mp.setattr(study, where, refuse)
            point = study.measure({"geometry.stroke_m": 0.011})
        assert point["constraints"]["rig"] == 1.0, where
        assert point["constraints"]["hall"] <= 0.0 and not point["measured"] and point["refused"] == message
