"""The report's explanation of stuck trials, on constructed trial summaries."""

from __future__ import annotations

import pytest

from arq_bench.report.compare import _stuck, compare_rows


def test_stuck_trials_are_explained_from_their_end_states():
    summaries = [
        {"outcome": "stuck", "in_contact_at_end": True, "end_position_m": [1.0, 0.0, 1.0],
         "target": [0.7, 0.4, 1.0], "intensity": 0.5},  # 0.5 m from its target, still touching
        {"outcome": "stuck", "in_contact_at_end": False, "end_position_m": [0.0, 0.0, 1.0],
         "target": [0.0, 0.0, 1.0], "intensity": 0.3},
        {"outcome": "recovered", "in_contact_at_end": True, "intensity": 0.9},  # not counted
    ]
    (text,) = _stuck({"summaries": summaries})
    assert text.startswith("2 trial(s) ended stuck, 1 of them still touching the obstacle")
    assert "0.50 m on average from the recovery target" in text
    assert "C_B 0.30–0.50" in text


@pytest.mark.parametrize("summaries", [[], [{"outcome": "recovered"}]])
def test_no_stuck_trial_no_explanation(summaries):
    assert _stuck({"summaries": summaries}) == []


def _row(k: int, n: int, ci95, intensity=None, stop=None) -> dict:
    stats = {"intensity": {"mean": intensity} if intensity is not None else None,
             "full_stop_after_contact_s": {"mean": stop} if stop is not None else None,
             "max_tilt_deg": None}
    return {"trials": n, "successes": k, "ci95": list(ci95), "outcomes": {}, "stats": stats, "summaries": []}


PAPER_ONE_ARM = {"successes": 8, "trials": 10, "intensity": 0.97, "full_stop_s": 0.032}


@pytest.mark.parametrize("intensity, stop, ci95, verdict", [
    (0.97, 0.032, (0.5, 0.95), "agrees"),
    (0.97 + 0.0999, 0.032 * 1.299, (0.5, 0.95), "agrees"),  # just inside both tolerances
    (0.97 - 0.1001, 0.032, (0.5, 0.95), "differs"),  # intensity just outside ±0.1
    (0.97, 0.032 * 1.301, (0.5, 0.95), "differs"),  # stop time just outside 30 %
    (0.97, 0.032, (0.81, 1.0), "differs"),  # the paper's 8/10 outside the simulation's interval
])
def test_a_row_agrees_only_when_every_figure_is_within_its_tolerance(intensity, stop, ci95, verdict):
    results = {"rows": {"wall_one_arm": _row(9, 10, ci95, intensity, stop)}, "paper": {"wall_one_arm": PAPER_ONE_ARM}}
    assert compare_rows(results)["wall_one_arm"]["verdict"] == verdict


# -- a prototype that is not the paper's ARQ: judged against its baseline -----------------------------

from arq_bench.report.validate import ROWS, aggregate  # noqa: E402
from arq_bench.rigs.run import StoredTrial  # noqa: E402
from arq_bench.stats import mean_difference, rate_difference  # noqa: E402

WALL = next(r for r in ROWS if r.name == "wall_one_arm")


@pytest.mark.parametrize("k1, n1, k2, n2, lo, hi", [
    (56, 70, 48, 80, 0.0524, 0.3339), (9, 10, 3, 10, 0.1705, 0.8090),
    (6, 7, 2, 7, 0.0582, 0.8062), (5, 56, 0, 29, -0.0381, 0.1926)])
def test_the_success_difference_interval_is_newcombes(k1, n1, k2, n2, lo, hi):
    """Newcombe (1998), Stat. Med. 17:873, Table II, method 10 (the hybrid score interval)."""
    d, low, high = rate_difference(k1, n1, k2, n2)
    assert d == pytest.approx(k1 / n1 - k2 / n2)
    assert (round(low, 4), round(high, 4)) == (lo, hi)


def test_the_figures_difference_interval_is_welchs():
    from scipy.stats import ttest_ind

    a, b = [0.80, 0.78, 0.83, 0.79], [0.97, 0.95, 0.99]
    stats = [aggregate(WALL, _records([("recovered", {"intensity": x}) for x in xs]))["stats"]["intensity"]
             for xs in (a, b)]
    m = mean_difference(*stats)
    ci = ttest_ind(a, b, equal_var=False).confidence_interval(0.95)
    assert m["difference"] == pytest.approx(sum(a) / 4 - sum(b) / 3)
    assert m["ci95"] == pytest.approx([ci.low, ci.high])
    one = aggregate(WALL, _records([("recovered", {"intensity": 0.8})]))["stats"]["intensity"]
    assert mean_difference(one, stats[1])["ci95"] is None and mean_difference(None, one) is None


def _records(trials) -> list[StoredTrial]:
    """Stored trials as a campaign gives them back: (outcome, summary figures)."""
    return [StoredTrial(f"wall_one_arm/{i:04d}", i, o, {"summary": {"outcome": o, **figs},
                                                       "conditions": {"vehicle_mass_kg": 1.42}}, {})
            for i, (o, figs) in enumerate(trials)]


def _validation(mine, theirs, paper_arq=False, baseline=True) -> dict:
    """Results of `validate --spec arq10 [--baseline arq]` for the one-arm wall row, from stored trials."""
    paper = {"wall_one_arm": {**PAPER_ONE_ARM, "speed_m_s": 2.58, "hover_again_s": None, "height_m": None,
                              "impact_speed_m_s": None, "result": None}}
    out = {"prototype": {"spec": "arq10", "spec_sha": "a1b2", "paper_arq": paper_arq},
           "rows": {"wall_one_arm": aggregate(WALL, _records(mine))}, "paper": paper}
    if baseline:
        out["baseline"] = {"prototype": {"spec": "arq", "name": "ARQ", "spec_sha": "c3d4", "paper_arq": True},
                           "rows": {"wall_one_arm": aggregate(WALL, _records(theirs))}}
    return out


def _ok(cb, stop=0.032, hover=0.9):
    return ("recovered", {"intensity": cb, "full_stop_after_contact_s": stop, "hover_again_s": hover})


def test_a_row_as_successful_as_its_baseline_reads_same_whatever_the_paper_says():
    """The report's case: arq10 2/2 with C_B 0.80 against arq 2/2 at 0.97 is the same success
    (the paper's 0.97 is another robot's figure, not arq10's verdict)."""
    results = _validation([_ok(0.80), _ok(0.81)], [_ok(0.97), _ok(0.96)])
    c = compare_rows(results)["wall_one_arm"]
    assert c["verdict"] == "same" and c["against"] == "arq"
    assert c["verdict_text"] == "same as arq: not distinguishable with 2 trials each"
    assert c["figures"]["intensity"]["difference"] == pytest.approx(-0.16)
    assert any(n.startswith("C_B 0.81 against 0.96: -0.16 (95 % interval") for n in c["notes"])
    assert any("The paper's ARQ (for reference, not the verdict): 8/10, C_B 0.97" in n for n in c["notes"])
    # The same row judged as the paper's ARQ would differ (C_B outside 0.97 +- 0.1): the verdict is the baseline's.
    assert compare_rows({**results, "prototype": {"paper_arq": True}})["wall_one_arm"]["verdict"] == "differs"


@pytest.mark.parametrize("k_mine, k_theirs, n, verdict", [
    (10, 0, 10, "better"), (0, 10, 10, "worse"), (10, 3, 10, "better"), (3, 1, 3, "same"), (7, 9, 10, "same")])
def test_better_or_worse_only_when_the_difference_interval_excludes_zero(k_mine, k_theirs, n, verdict):
    trials = lambda k: [_ok(0.9)] * k + [("fell", {"intensity": 0.9})] * (n - k)  # noqa: E731
    c = compare_rows(_validation(trials(k_mine), trials(k_theirs)))["wall_one_arm"]
    d, lo, hi = rate_difference(k_mine, n, k_theirs, n)
    assert c["verdict"] == verdict == ("better" if lo > 0 else "worse" if hi < 0 else "same")
    assert c["success_difference"] == {"difference": d, "ci95": [lo, hi]}


def test_the_paper_arq_is_still_judged_against_the_paper_beside_a_baseline():
    results = _validation([_ok(0.97)] * 2, [_ok(0.5)] * 2, paper_arq=True)
    c = compare_rows(results)["wall_one_arm"]
    assert c["against"] == "the paper" and c["verdict"] == "agrees"


def test_another_prototype_without_a_baseline_is_not_judged():
    c = compare_rows(_validation([_ok(0.80)] * 2, None, baseline=False))["wall_one_arm"]
    assert c["verdict"] == "not judged" and "is not the paper's ARQ" in c["notes"][0]


def test_the_report_table_says_what_the_rows_are_judged_against():
    from arq_bench.report.write import render_markdown

    results = _validation([_ok(0.80), _ok(0.81)], [_ok(0.97), _ok(0.96)])
    results.update(generator="test", quick=True, wall_s=1.0, campaign="c", criteria={},
                   prototype={**results["prototype"], "name": "ARQ 10", "spec_path": "cad/arq10.toml"})
    md = render_markdown(results, compare_rows(results), [])
    assert "| verdict (against the baseline arq) |" in md
    assert "| same as arq: not distinguishable with 2 trials each |" in md
    assert "## Row by row: against the baseline arq" in md


def test_the_paper_arq_is_known_by_its_values_hash(tmp_path):
    from arq_bench.cli import main
    from arq_bench.rigs.run import Prototype
    from arq_bench.workspace import packaged, workspace_of

    assert Prototype.of(packaged(tmp_path)).is_paper_arq
    assert main(["init", str(tmp_path / "ws")]) == 0
    ws = workspace_of(tmp_path / "ws" / "cad" / "arq.toml")
    assert Prototype.of(ws).is_paper_arq  # a copy of it, in a workspace of its own
    assert not Prototype.of(ws, overrides={"springs.damping_n_s_m": 20.0}).is_paper_arq
