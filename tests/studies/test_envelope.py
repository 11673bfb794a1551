"""The envelope: axes as the user writes them, failures by their limiting quantity, and the
adaptive search reaching the full grid's limit speed with a third of its trials."""

from __future__ import annotations

import itertools
import json
import math

import pytest

from arq_bench.campaign import Engine, ResultStore
from arq_bench.cli import main
from arq_bench.errors import ArqError
from arq_bench.rigs.outcome import succeeded
from arq_bench.rigs.run import Prototype
from arq_bench.stats import Z95, wilson_interval
from arq_bench.studies.envelope import (
    Axis,
    Cell,
    _decide,
    _limit,
    limiting_quantity,
    min_trials_to_meet,
    run_envelope,
    trials_needed,
    verdict,
)
from arq_bench.workspace import packaged

CHEAP = {"conditions.run_up_m": 1.0, "conditions.cruise_s": 0.1, "trials.duration_s": 4.5}
"""A wall approach that reaches the wall in about 1.5 s, judged 3 s after (for the command's
plumbing)."""


def test_axes_parse_ranges_steps_and_lists():
    assert Axis.parse("conditions.speed_m_s=2:3:0.5").values == (2.0, 2.5, 3.0)
    assert Axis.parse("conditions.speed_m_s=2:3").values == (2.0, 2.25, 2.5, 2.75, 3.0)
    assert Axis.parse("conditions.contact=one_arm,two_arms").values == ("one_arm", "two_arms")
    assert Axis.parse("conditions.approach_angle_deg=0,20").values == (0, 20)
    for bad in ("speed=2:3", "conditions.speed_m_s", "conditions.speed_m_s=3:2", "conditions.speed_m_s=2:3:0",
                "conditions.speed_m_s=a:b", "conditions.speed_m_s=0:1000:0.1"):
        with pytest.raises(ArqError):
            Axis.parse(bad)


def test_a_failure_is_named_by_what_limited_it():
    crit = {"max_tilt_deg": 70.0}
    assert limiting_quantity("recovered", {}, crit) is None
    assert limiting_quantity("overload", {"overload": "hard stop 950 N > 900 N; cage 600 N > 520 N"}, crit) == \
        "hard-stop load"
    assert limiting_quantity("overload", {"overload": "cage 600 N > 520 N"}, crit) == "cage load"
    assert limiting_quantity("fell", {"max_tilt_deg": 91.0}, crit) == "tilt"
    assert limiting_quantity("fell", {"max_tilt_deg": 20.0}, crit) == "floor"
    assert limiting_quantity("stuck", {}, crit) == "stuck"
    assert limiting_quantity("false_detection", {}, crit) == "false detection"


def test_a_cell_meets_the_target_only_when_its_wilson_lower_bound_does():
    # The report's case: 3/3 is 0.44-1.00, which straddles 0.95: undecided, not "meets".
    assert wilson_interval(3, 3)[0] < 0.5 and verdict(3, 3, 0.95) is None
    assert verdict(10, 10, 0.7) is True and verdict(9, 10, 0.7) is None  # 10/10: 0.72-1.00; 9/10: 0.60-0.98
    assert verdict(4, 10, 0.7) is False and verdict(5, 10, 0.7) is None  # 4/10: upper 0.69 < 0.7; 5/10: 0.76
    assert verdict(0, 0, 0.5) is None


def test_the_trials_an_undecided_cell_needs_are_the_fewest_whose_bound_crosses_the_target():
    # 3/3 at 0.95: all successes, n / (n + z^2) >= 0.95 from n = 73 on (scipy's Wilson bound at the counts).
    need = trials_needed(3, 3, 0.95)
    assert need == {"to": "meet", "trials": 73, "rate": 1.0} == {**need, "trials": min_trials_to_meet(0.95)}
    assert wilson_interval(73, 73)[0] >= 0.95 > wilson_interval(72, 72)[0]
    # Any rate: the Wilson bound is the target when the score test is at z, (rate - t)^2 = z^2 t (1 - t) / n,
    # so the bound is past the target from n = z^2 t (1 - t) / (rate - t)^2 on.
    for k, n, target in ((9, 10, 0.8), (19, 20, 0.9), (7, 10, 0.5), (3, 10, 0.5), (6, 10, 0.7), (1, 3, 0.5)):
        rate = k / n
        closed = math.ceil(Z95 ** 2 * target * (1 - target) / (rate - target) ** 2)
        got = trials_needed(k, n, target)
        assert got["to"] == ("meet" if rate > target else "miss")
        assert got["trials"] == closed
    assert trials_needed(5, 10, 0.5) is None  # a rate at the target: no number of trials decides it
    assert min_trials_to_meet(1.0) is None


def test_the_limit_speed_comes_from_decided_cells_only():
    speed = Axis("conditions.speed_m_s", (2.0, 2.5, 3.0, 3.5))

    def column(*verdicts):
        cells = []
        for v, meets in zip(speed.values, verdicts):
            c = Cell({speed.field: v}, trials=10, successes=10 if meets else 9 if meets is None else 2)
            c.meets, c.causes = meets, ({} if meets else {"cage load": 1})
            cells.append(c)
        return cells

    undecided = _limit({}, speed, column(True, True, None, False))
    assert (undecided["limit_speed_m_s"], undecided["bound"]) == (2.5, "at least")
    assert undecided["undecided_speed_m_s"] == 3.0
    assert undecided["limiting_quantity"] is None
    exact = _limit({}, speed, column(True, False, False, False))
    assert (exact["limit_speed_m_s"], exact["bound"], exact["limiting_quantity"]) == (2.0, "", "cage load")
    assert _limit({}, speed, column(None, True, True, True))["bound"] == "undecided"
    assert _limit({}, speed, column(False, True, True, True))["bound"] == "below the range"
    assert _limit({}, speed, column(True, True, True, True))["limit_speed_m_s"] == 3.5


class _Scripted:
    """A runner whose cell's trials succeed as scripted (1 success, 0 failure), in order."""

    def __init__(self, script):
        self.script, self.calls = script, []

    def run(self, cell, n):
        self.calls.append(n)
        cell.trials, cell.successes = n, sum(self.script[:n])


@pytest.mark.parametrize("n, target", [(6, 0.5), (8, 0.6), (7, 0.35)])
def test_curtailed_cells_reach_the_full_cells_verdict_for_every_sequence_of_outcomes(n, target):
    for bits in itertools.product((0, 1), repeat=n):
        runner = _Scripted(bits)
        got = _decide(Cell({}), runner, n, target)
        assert got is verdict(sum(bits), n, target), bits
        assert runner.calls[-1] <= n


def test_the_adaptive_search_finds_the_grids_limit_with_a_third_of_its_trials(tmp_path):
    """(Target 0.7: the highest 10 trials can meet, 10/10 giving a lower bound of 0.72.)"""
    ws = packaged(tmp_path)
    proto = Prototype.of(ws)
    speed = Axis.parse("conditions.speed_m_s=2.5:5.25:0.25")
    with Engine(progress=False) as engine:
        with ResultStore(tmp_path / "grid.sqlite") as store:
            grid = run_envelope("wall_one_arm", [speed], proto, ws, store, target=0.7, trials=10, engine=engine)
        with ResultStore(tmp_path / "adaptive.sqlite") as store:
            fast = run_envelope("wall_one_arm", [speed], proto, ws, store, target=0.7, trials=10, adaptive=True,
                                engine=engine)
    (g,), (a,) = grid.limits, fast.limits
    grid_trials = sum(c.trials for c in grid.cells)
    fast_trials = sum(c.trials for c in fast.cells)
    assert grid_trials == 12 * 10
    # The grid's answer is a real one: some speeds meet the target and some do not.
    assert any(c.meets for c in grid.cells) and any(c.meets is False for c in grid.cells)
    assert a["limit_speed_m_s"] == g["limit_speed_m_s"] and a["limiting_quantity"] == g["limiting_quantity"]
    assert fast_trials <= grid_trials / 3, (fast_trials, grid_trials)
    # Every cell the adaptive search decided has the grid's verdict.
    verdicts = {c.values["conditions.speed_m_s"]: c.meets for c in grid.cells}
    assert all(verdicts[c.values["conditions.speed_m_s"]] == c.meets for c in fast.cells)


def test_the_command_writes_its_json_and_figure_and_resumes(tmp_path, capsys):
    assert main(["init", str(tmp_path / "ws")]) == 0
    argv = ["envelope", "wall_one_arm", "--project", str(tmp_path / "ws"), "--vary", "conditions.speed_m_s=2.5:3.0",
            "--vary", "conditions.approach_angle_deg=0,15", "--trials", "2", "--no-progress", "--json",
            *sum((["--set", f"{k}={v}"] for k, v in CHEAP.items()), [])]
    capsys.readouterr()
    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["trials_run"] == 5 * 2 * 2 and len(data["limits"]) == 2
    out = tmp_path / "ws" / "results" / "envelope-wall_one_arm-arq"
    assert json.loads((out / "envelope.json").read_text())["cells"] == data["cells"]
    assert (out / "envelope.png").stat().st_size > 10_000
    # A replay page of a failing trial for each cell that has one (and for no other), named in the JSON.
    for cell in data["cells"]:
        failed = [o for o, n in cell["outcomes"].items() if n and not succeeded(o)]
        if failed:
            assert cell["replay"]["outcome"] in failed
            assert (out / cell["replay"]["page"]).read_text().startswith("<!DOCTYPE html>")
        else:
            assert cell["replay"] is None
    # Again: every cell is stored, nothing runs.
    assert main(argv) == 0
    assert json.loads(capsys.readouterr().out)["cells"] == data["cells"]


def test_a_cell_that_fails_names_the_replay_of_its_failing_trial_in_the_json(tmp_path, capsys):
    """At 6 m/s the paper's ARQ overloads its cage: the cell's replay page is one of its failing
    trials, re-flown (the page's header has that trial's outcome), named in envelope.json."""
    assert main(["init", str(tmp_path / "ws")]) == 0
    out = tmp_path / "env"
    argv = ["envelope", "wall_one_arm", "--project", str(tmp_path / "ws"), "--vary", "conditions.speed_m_s=6.0",
            "--trials", "1", "--no-progress", "--json", "--out", str(out),
            *sum((["--set", f"{k}={v}"] for k, v in CHEAP.items()), [])]
    capsys.readouterr()
    assert main(argv) == 0
    (cell,) = json.loads(capsys.readouterr().out)["cells"]
    (outcome,) = cell["outcomes"]
    assert not succeeded(outcome)
    assert cell["replay"] == {"page": "replays/cell-1.html", "trial": "0000", "outcome": outcome}
    page = (out / "replays" / "cell-1.html").read_text()
    assert f"<span class='outcome {outcome}' id='outcome'>{outcome}</span>" in page
