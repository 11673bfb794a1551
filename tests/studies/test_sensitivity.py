"""The sensitivity study: its plumbing against functions whose indices are known (Ishigami's Sobol'
indices, a linear model's Morris mu*), the spec's numbers as factors, and a small real run."""

from __future__ import annotations

import json
import math

import pytest

from arq_bench.campaign import ResultStore
from arq_bench.cli import main
from arq_bench.errors import ArqError
from arq_bench.rigs.run import Prototype
from arq_bench.spec import load_spec
from arq_bench.studies.sensitivity import NOISE, NOISE_SETS, Factor, factors_of, morris, run_sensitivity, sobol
from arq_bench.uncertainty import uncertain_numbers
from arq_bench.workspace import packaged

ISHIGAMI_S1 = (0.3139, 0.4424, 0.0)
ISHIGAMI_ST = (0.5576, 0.4424, 0.2437)
"""Ishigami & Homma (1990), a = 7, b = 0.1, inputs uniform on [-pi, pi]: the analytic indices."""


def _scalar(name: str, lo: float, hi: float) -> Factor:
    return Factor(name, ((lo + hi) / 2,), (lo,), (hi,))


def test_sobol_indices_of_the_ishigami_function_are_the_analytic_ones():
    factors = [_scalar(f"x.{n}", -math.pi, math.pi) for n in "abc"]

    def ishigami(_, points):
        out = []
        for p in points:
            a, b, c = p["x.a"], p["x.b"], p["x.c"]
            out.append({"success": math.sin(a) + 7 * math.sin(b) ** 2 + 0.1 * c ** 4 * math.sin(a)})
        return out

    result = sobol(factors, ishigami, 1024, seed=3)
    assert result.points == 1024 * 5
    got = result.indices["success"]
    for f, s1, st in zip(factors, ISHIGAMI_S1, ISHIGAMI_ST):
        assert got[f.field]["S1"] == pytest.approx(s1, abs=0.03), f.field
        assert got[f.field]["ST"] == pytest.approx(st, abs=0.03), f.field
    assert [f.field for f in result.ranking()] == ["x.a", "x.b", "x.c"]
    # The continuous outcomes the function does not give are named as not ranked, not invented.
    assert set(result.skipped) == {"peak_cage_force_n", "peak_stop_force_n", "max_tilt_deg", "intensity",
                                   "full_stop_after_contact_s"}


def test_morris_mu_star_of_a_linear_model_is_its_slope_times_the_range():
    # y = 3 a - 0.5 b + 0 c (c moves nothing), over ranges 1, 4 and 10.
    factors = [_scalar("m.a", 0.0, 1.0), _scalar("m.b", -2.0, 2.0), _scalar("m.c", 0.0, 10.0)]

    def linear(_, points):
        return [{"success": 3 * p["m.a"] - 0.5 * p["m.b"] + 0 * p["m.c"]} for p in points]

    result = morris(factors, linear, trajectories=10, seed=5)
    assert result.points == 10 * 4
    per = result.indices["success"]
    assert per["m.a"]["mu_star"] == pytest.approx(3.0, rel=1e-9)
    assert per["m.b"]["mu_star"] == pytest.approx(2.0, rel=1e-9)
    assert per["m.c"]["mu_star"] == pytest.approx(0.0, abs=1e-12)
    assert [f.field for f in result.ranking()] == ["m.a", "m.b", "m.c"]
    assert [f.field for f in result.survivors(keep=5)] == ["m.a", "m.b"]
    assert [f.field for f in result.survivors(keep=1)] == ["m.a"]


def test_the_specs_toleranced_numbers_are_the_factors_a_vector_one_of_them(built):
    spec = load_spec(built / "cad" / "arq.toml")
    factors = factors_of(spec)
    assert [f.field for f in factors] == [u.field for u in uncertain_numbers(spec)]
    battery = next(f for f in factors if f.field == "components.battery.position_m")
    assert battery.vector and battery.lows[2] == pytest.approx(-0.0415) and battery.highs[2] == pytest.approx(-0.0315)
    springs = factors_of(spec, ["springs.*", "contact.cage_contact_factor"])
    assert [f.field for f in springs] == ["contact.cage_contact_factor", "springs.damping_n_s_m",
                                          "springs.hard_stop_load_limit_n", "springs.preload_n",
                                          "springs.stiffness_n_m"]
    with pytest.raises(ArqError, match="--params sprongs.\\*: matches none"):
        factors_of(spec, ["sprongs.*"])


def test_a_stand_in_evaluator_of_spec_numbers_is_ranked_through_the_whole_study(built):
    """Every toleranced number of the ARQ a factor; an evaluator that only the battery's height
    (three times as much), the absorber's stiffness and, less than the noise of re-seeding, its
    preload move: the ranking, the noise floor and the survivors say so."""
    ws = packaged(built)
    proto = Prototype.of(ws, spec=built / "cad" / "arq.toml")
    noise = (0.0, 1.0, -0.6, 0.4)  # by set of seeds: mu* of re-seeding 0.6 / (2/3) = 0.9
    k0 = proto.spec.springs.stiffness_n_m  # (calibrated: +-10 %, so the slope 1 / (0.1 k0) spans 2)

    def stand_in(factors, points):
        assert {f.field for f in factors} == set(points[0])  # (the numbers not varied: nominal)
        return [{"success": (p["springs.stiffness_n_m"] - k0) / (0.1 * k0)
                 + 3 * (p["components.battery.position_m"][2] + 0.0365) / 0.005
                 + 0.7 * (p.get("springs.preload_n", 4.0) - 4.0) / 2.4
                 + noise[min(int(p[NOISE] * NOISE_SETS), NOISE_SETS - 1)]} for p in points]

    result = run_sensitivity("wall_one_arm", proto, ws, None, method="sobol", trajectories=6, samples=256, keep=3,
                             evaluate=stand_in)
    m = result.screening
    # 66 drawn numbers (tests/test_uncertainty.py) and the re-seeding, + each trajectory's start
    assert m.points == 6 * (66 + 1 + 1)
    per = m.indices["success"]
    # mu*: the whole range of each (2 x 0.1 k0, 2 x 5 mm, 2 x 1.2 N) times its slope; scores in units
    # of the noise's mu*.
    assert per[NOISE]["mu_star"] == pytest.approx(0.9, rel=1e-6)
    assert per["components.battery.position_m"]["mu_star"] == pytest.approx(6.0, rel=1e-6)
    assert per["springs.stiffness_n_m"]["mu_star"] == pytest.approx(2.0, rel=1e-6)
    assert per["springs.preload_n"]["mu_star"] == pytest.approx(0.7, rel=1e-6)
    assert m.score("springs.stiffness_n_m") == pytest.approx(2.0 / 0.9, rel=1e-6)
    ranked = [f.field for f in m.ranking()]
    assert ranked[:4] == ["components.battery.position_m", "springs.stiffness_n_m", NOISE, "springs.preload_n"]
    assert max(per[f]["mu_star"] for f in ranked[4:]) < 1e-9
    # The preload is a tenth of the best, but below the noise: it does not survive.
    assert m.score("springs.preload_n") >= 0.1 * m.score(ranked[0])
    assert [f.field for f in m.survivors(keep=3)] == ["components.battery.position_m", "springs.stiffness_n_m"]
    s = result.sobol
    assert [f.field for f in s.factors] == ["components.battery.position_m", "springs.stiffness_n_m", NOISE]
    # Variances 3, 1/3 and 0.34 (the four noise values): S1 0.817, 0.091, 0.093; no interaction.
    got = s.indices["success"]
    for name, share in (("components.battery.position_m", 0.817), ("springs.stiffness_n_m", 0.091), (NOISE, 0.093)):
        assert got[name]["S1"] == pytest.approx(share, abs=0.05), name
        assert got[name]["ST"] == pytest.approx(share, abs=0.05), name


CHEAP = ["--set", "conditions.run_up_m=1.0", "--set", "conditions.cruise_s=0.1", "--set", "trials.duration_s=4.5"]


def test_the_command_runs_the_study_on_the_rig_stores_its_points_and_resumes(tmp_path, capsys):
    assert main(["init", str(tmp_path / "ws")]) == 0
    argv = ["sensitivity", "wall_one_arm", "--project", str(tmp_path / "ws"), "--params", "springs.*",
            "--method", "sobol", "--trajectories", "2", "--trials", "1", "--keep", "2", "--samples", "4",
            "--no-progress", "--json", *CHEAP]
    capsys.readouterr()
    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    ranking = data["morris"]["ranking"]
    springs = {"springs.stiffness_n_m", "springs.damping_n_s_m", "springs.preload_n", "springs.hard_stop_load_limit_n"}
    assert {r["field"] for r in ranking} == springs | {NOISE}
    assert data["morris"]["points"] == 2 * 6 and data["sobol"]["points"] == 4 * (len(data["sobol"]["ranking"]) + 2)
    sobol_fields = [r["field"] for r in data["sobol"]["ranking"]]
    assert NOISE in sobol_fields and 2 <= len(sobol_fields) <= 3  # (at most --keep 2 survivors, and the noise)
    assert [r["score"] for r in ranking] == sorted((r["score"] for r in ranking), reverse=True)
    out = tmp_path / "ws" / "results" / "sensitivity-wall_one_arm-arq"
    assert (out / "sensitivity.png").stat().st_size > 10_000
    assert json.loads((out / "sensitivity.json").read_text()) == data
    # Each stored trial flew the numbers of its point (the draw it stored), the others nominal.
    with ResultStore(tmp_path / "ws" / "results" / "rigs.sqlite") as store:
        records = store.results(data["morris"]["campaign"])
        finished = {r["key"]: r["finished"] for r in records}
    assert len(records) == 12
    for r in records:
        assert r["result"]["draw"] == r["params"]["numbers"]
        assert set(r["params"]["numbers"]) == springs
    # The noise factor re-seeds: the points fly more than one set of seeds.
    assert len({r["seed"] for r in records}) > 1
    # Again: every point is stored, nothing runs twice, the same answer.
    assert main(argv) == 0
    assert json.loads(capsys.readouterr().out) == data
    with ResultStore(tmp_path / "ws" / "results" / "rigs.sqlite") as store:
        assert {r["key"]: r["finished"] for r in store.results(data["morris"]["campaign"])} == finished
