"""``rig run``: its exit status under ``--fail-under`` and the line it writes when every trial
ended without touching the obstacle; trials stood in for by a fake trial function (in-process,
one worker), so the command's own logic is what is tested."""

from __future__ import annotations

import json

import pytest

import arq_bench.rigs.run as run
from arq_bench.cli import main
from arq_bench.cli.rig import no_contact_note
from arq_bench.rigs.run import StoredTrial


def _fake(outcomes: dict[int, str], detection: float | None = None):
    """A trial function: trial i ends ``outcomes[i]`` (else recovered), with a summary."""
    def trial(spec):
        i = int(spec.key)
        return {"outcome": outcomes.get(i, "recovered"), "variation": spec.params.get("variation"),
                "conditions": {"vehicle_mass_kg": 1.419},
                "summary": {"rig": "wall", "seed": spec.seed, "detection_time_s": detection}}
    return trial


@pytest.fixture()
def ws(tmp_path):
    assert main(["init", str(tmp_path / "ws")]) == 0
    return tmp_path / "ws"


def _rig_run(ws, *extra):
    return main(["rig", "run", "wall_one_arm", "--project", str(ws), "--trials", "4", "--workers", "1",
                 "--no-progress", "--db", str(ws / "results" / "fake.sqlite"), *extra])


@pytest.mark.parametrize("rate, status", [(None, 0), (0.0, 0), (0.5, 0), (0.51, 1), (1.0, 1)])
def test_fail_under_exits_1_only_below_the_rate(ws, monkeypatch, capsys, rate, status):
    monkeypatch.setattr(run, "trial_task", _fake({1: "stuck", 3: "fell"}))  # 2 of 4 succeed: 0.50
    assert _rig_run(ws, *([] if rate is None else ["--fail-under", str(rate)])) == status
    err = capsys.readouterr().err
    assert ("below --fail-under" in err) == (status == 1)
    if status:
        assert "success 2/4 (0.50) is below --fail-under" in err


def test_fail_under_holds_with_json_output_too(ws, monkeypatch, capsys):
    monkeypatch.setattr(run, "trial_task", _fake({0: "stuck", 1: "stuck", 2: "stuck"}))
    assert _rig_run(ws, "--json", "--fail-under", "0.3") == 1
    out = capsys.readouterr()
    assert json.loads(out.out)["outcomes"] == {"recovered": 1, "stuck": 3}


@pytest.mark.parametrize("bad", ["1.5", "-0.1", "nan", "most"])
def test_a_fail_under_outside_0_to_1_is_refused_before_anything_runs(ws, monkeypatch, capsys, bad):
    def never(spec):
        raise AssertionError("ran a trial")

    monkeypatch.setattr(run, "trial_task", never)
    assert _rig_run(ws, "--fail-under", bad) == 2
    out = capsys.readouterr()
    assert out.out == "" and out.err.count("\n") == 1 and "--fail-under" in out.err
    assert not (ws / "results" / "fake.sqlite").exists()


def test_a_campaign_that_never_touched_the_obstacle_says_so_on_stderr(ws, monkeypatch, capsys):
    monkeypatch.setattr(run, "trial_task", _fake({i: "no_contact" for i in range(4)}))
    assert _rig_run(ws) == 0
    err = capsys.readouterr().err
    (line,) = [x for x in err.splitlines() if "without touching the obstacle" in x]
    assert line.startswith("note: every trial (4/4) ended without touching the obstacle")
    assert "no collision was detected either" in line


def test_one_contact_is_enough_for_no_note(ws, monkeypatch, capsys):
    monkeypatch.setattr(run, "trial_task", _fake({0: "no_contact", 1: "no_contact", 2: "no_contact"}))
    assert _rig_run(ws) == 0
    assert "without touching" not in capsys.readouterr().err


def test_the_note_names_a_false_detection_before_the_planned_contact():
    records = [StoredTrial(f"{i:04d}", i, "no_contact", {"summary": {"detection_time_s": t}, "variation": {"v": t}},
                           {}) for i, t in enumerate((1.25, 1.5))]
    note = no_contact_note(records, lambda variation: 2.0)  # every approach planned to touch at 2.0 s
    assert "2 of them detected a collision before any contact (the earliest at 1.25 s, 0.75 s before" in note
    assert no_contact_note([], lambda v: 0.0) is None
    # Stored now as false_detection (a detection before any contact): the same note, but not when a
    # false detection did reach the obstacle after it.
    records = [StoredTrial(f"{i:04d}", i, "false_detection", {"summary": {"detection_time_s": t, "contact_time_s": c},
                                                                "variation": {"v": t}}, {})
               for i, (t, c) in enumerate(((1.25, None), (1.5, None)))]
    assert "2 of them detected a collision before any contact" in no_contact_note(records, lambda variation: 2.0)
    records[1].summary["contact_time_s"] = 2.1
    assert no_contact_note(records, lambda variation: 2.0) is None
