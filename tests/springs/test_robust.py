"""The recommended spring's robustness: how far its stiffness and damping may move before a
constraint fails, and by default the spring that keeps every constraint over the spec's spring
tolerance (or, when none does, says so and recommends the least-failing one)."""

from __future__ import annotations

import json
import math
import warnings
from dataclasses import replace

import pytest

from arq_bench.cli import main
from arq_bench.spec import load_spec
from arq_bench.spec.tolerance import DEFAULT_TOLERANCE
from arq_bench.springs import robust
from arq_bench.springs.design import Spring, chain_of, evaluate, recommend, request_from_spec
from arq_bench.springs.model import modes


@pytest.fixture(scope="module")
def spec():
    return load_spec()


@pytest.fixture(scope="module")
def tol(spec):
    return robust.spring_tolerance(spec)


def test_the_tolerance_is_the_specs_own_or_its_sources_default(spec, tol):
    # The paper ARQ writes none: stiffness is calibrated, damping assumed.
    assert spec.provenance["springs.stiffness_n_m"].source == "calibrated"
    assert spec.provenance["springs.damping_n_s_m"].source == "assumed"
    assert (tol.stiffness_rel, tol.damping_rel) == (DEFAULT_TOLERANCE["calibrated"], DEFAULT_TOLERANCE["assumed"])
    written = load_spec(None, {"springs.stiffness_n_m": 12000.0})  # (an override keeps the file's spread)
    assert robust.spring_tolerance(written).stiffness_rel == pytest.approx(0.10)


def test_the_box_spreads_zeta_as_hand_arithmetic_says(spec, tol):
    """zeta = c / (2 sqrt(k mu)): the box's ends multiply it by (1 -+ tc) / sqrt(1 +- tk)."""
    req = request_from_spec(spec)
    sp = Spring(15000.0, 40.0, 2.0)
    z0 = evaluate(req, sp, analyse=False).modes["arm_return"]["zeta"]
    zs = {(a, b): evaluate(req, s, analyse=False).modes["arm_return"]["zeta"] for a, b, s in robust.box(sp, tol)}
    lo, hi = robust._zeta_factors(tol)
    assert min(zs.values()) == pytest.approx(z0 * (1 - 0.3) / math.sqrt(1.1), rel=1e-9) == pytest.approx(z0 * lo)
    assert max(zs.values()) == pytest.approx(z0 * (1 + 0.3) / math.sqrt(0.9), rel=1e-9) == pytest.approx(z0 * hi)
    assert len(zs) == 9 and zs[(0, 0)] == z0


def _check_moves(req, r):
    """Each reported move is where a constraint starts to fail: feasible just inside, the named
    constraint violated just outside (re-evaluated independently of the search)."""
    for key, moves in r.moves.items():
        for way, sign in (("down", -1), ("up", 1)):
            m = moves[way]
            if m["rel"] is None or m["rel"] == 0.0:
                continue
            base = getattr(r.spring, key)
            inside = evaluate(req, replace(r.spring, **{key: base * (1 + sign * m["rel"] * 0.999)}), analyse=False)
            outside = evaluate(req, replace(r.spring, **{key: base * (1 + sign * (m["rel"] * 1.001 + 1e-6))}),
                               analyse=False)
            assert inside.feasible, (key, way)
            assert m["fails"] in [c.name for c in outside.violated], (key, way)


def test_the_paper_arq_has_no_spring_that_holds_over_its_tolerance_and_says_so(spec, tol):
    """The nominal optimum sits on its constraints at +0 % (stroke, damping ratio, detection): a
    little softer it bottoms, a little stiffer a 0.5 m/s bump does not read the detection margin
    through the Hall chain. No spring keeps both the stroke at the softest corner of the box and the
    detection at the stiffest; the recommended one holds over the largest share of the tolerance the
    search finds (measured: 1/16 of it, stiffness +-0.6 %, damping +-1.9 %)."""
    req = request_from_spec(spec)
    rr = robust.recommend_robust(req, tol, suggest=False)
    nominal = recommend(req, suggest=False)
    assert not rr.robust and rr.why
    assert rr.nominal.design.spring == nominal.design.spring
    assert rr.recommendation.feasible and evaluate(req, rr.recommendation.design.spring).feasible
    share = rr.held_share
    assert 0 < share < 1 and f"holds over {share * 100:.0f} % of it" in rr.why
    part = robust.SpringTolerance(tol.stiffness_rel * share, tol.damping_rel * share)
    for _, _, sp in robust.box(rr.recommendation.design.spring, part):  # (re-predicted over its share)
        assert evaluate(req, sp, analyse=False).feasible
    assert not robust.robustness(req, nominal.design.spring, part).holds  # the nominal optimum does not hold there
    worst = robust._box_worst(req, rr.recommendation.design.spring, tol)
    assert worst < 0  # (over the whole tolerance it does not hold ...)
    assert worst > robust._box_worst(req, nominal.design.spring, tol)  # (... but fails by less than the nominal)
    r0 = robust.robustness(req, nominal.design.spring, tol)
    moved = [m["rel"] for w in r0.moves.values() for m in w.values()]
    assert min(moved) < 0.01  # the nominal optimum cannot move 1 % one way or another
    _check_moves(req, r0)
    _check_moves(req, rr.robustness)


def test_where_a_spring_holds_every_box_point_meets_every_constraint(spec, tol):
    req = request_from_spec(spec, contact="two_arms")
    rr = robust.recommend_robust(req, tol, suggest=False)
    assert rr.robust and rr.robustness.holds
    for _, _, sp in robust.box(rr.recommendation.design.spring, tol):
        assert evaluate(req, sp, analyse=False).feasible  # (re-predicted, not the search's own verdict)
    assert not robust.robustness(req, rr.nominal.design.spring, tol).holds  # the nominal optimum does not
    r = rr.robustness
    assert r.moves["stiffness_n_m"]["down"]["rel"] >= tol.stiffness_rel * (1 - 1e-6)
    assert r.moves["damping_n_s_m"]["down"]["rel"] >= tol.damping_rel * (1 - 1e-6)
    _check_moves(req, r)


def test_with_an_exact_spring_the_robust_search_is_the_nominal_one(spec):
    """A limit case: tolerance 0, the box is the nominal spring alone."""
    req = request_from_spec(spec)
    exact = robust.SpringTolerance(0.0, 0.0)
    rr = robust.recommend_robust(req, exact, suggest=False)
    assert rr.robust
    nominal = recommend(req, suggest=False).design
    got = rr.recommendation.design
    assert got.feasible
    assert got.response.peak_deceleration_m_s2 <= nominal.response.peak_deceleration_m_s2 * 1.01


def test_size_prints_and_reports_the_margins(capsys):
    assert main(["springs", "size", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    r = out["robustness"]
    assert r["robust"] is False and r["why_not_robust"]
    assert out["spring"] == r["robustness"]["spring"]
    assert set(r["robustness"]["moves"]) == {"stiffness_n_m", "damping_n_s_m"} and len(r["robustness"]["box"]) == 9
    assert main(["springs", "size"]) == 0
    text = capsys.readouterr().out
    assert "stiffness may move down" in text and "note: no spring keeps every constraint over" in text
    assert main(["springs", "size", "--nominal", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert "robustness" not in out and "stroke" in out["binding"]


def test_control_modes_never_warn():
    """python-control divides 0 by 0 for a rigid-body pole's zeta: not on the user's terminal."""
    req = request_from_spec(load_spec())
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for contact in ("one_arm", "two_arms"):
            r = replace(req, contact=contact)
            for k in (10.0, 1e3, 1e4, 1e6, 5e6):
                for c in (0.0, 1e-3, 50.0, 1e4):
                    m = modes(chain_of(r, Spring(k, c, 1.0)))
                    assert all(math.isfinite(w) for w, _ in m["contact"])


def test_a_verify_flight_that_never_touches_the_wall_fails_with_exit_1(monkeypatch, capsys):
    from arq_bench.checks import verify as v

    def failed(*args, **kwargs):
        raise v.VerificationFailed("springs verify: the wall_one_arm trial never touched the wall within 9 s")

    monkeypatch.setattr(v, "verify", failed)
    assert main(["springs", "verify"]) == 1
    err = capsys.readouterr().err
    assert "never touched the wall" in err and "error:" not in err
    assert main(["springs", "verify", "--json"]) == 1
    assert json.loads(capsys.readouterr().out)["agrees"] is False
