"""Scenario files: every testbench file loads; bad files and overrides get one clear line."""

from __future__ import annotations

import pytest

from arq_bench.cli import main
from arq_bench.report.validate import ROWS
from arq_bench.rigs.kinds import rig_classes
from arq_bench.rigs.scenario import ScenarioError, load_scenario, parse_override
from arq_bench.rigs.schema import Paper
from arq_bench.workspace import packaged


@pytest.mark.parametrize("path", sorted(packaged().testbench_dir.glob("*.toml")), ids=lambda p: p.stem)
def test_every_testbench_scenario_loads(path):
    s = load_scenario(path)
    assert s.rig in rig_classes()
    assert s.trials.count >= 5
    # A row of the paper's table, or a scenario with a [paper] section: the paper's result to compare
    # (a rig the paper did not test, the ceiling, has none).
    if any(row.scenario == path.stem for row in ROWS) or s.paper != Paper():
        assert s.paper.result


def test_each_wall_type_has_ten_trials_like_the_paper():
    assert load_scenario("wall_one_arm").trials.count == 10
    assert load_scenario("wall_two_arms").trials.count == 10


def test_overrides_are_validated_like_the_file():
    assert load_scenario("pole", {"conditions.pole_diameter_m": 0.5}).conditions.pole_diameter_m == 0.5
    with pytest.raises(ScenarioError, match="conditions.pole_diameter_m: out of range"):
        load_scenario("pole", {"conditions.pole_diameter_m": 0.0})
    assert parse_override("conditions.speed_m_s=2.5") == ("conditions.speed_m_s", 2.5)
    assert parse_override("vehicle.detector=imu") == ("vehicle.detector", "imu")


@pytest.mark.parametrize("text, message", [
    ('rig = "wall"\n[conditions\nspeed_m_s = 2.0\n', "not valid TOML"),
    ('rig = "trampoline"\n', "rig: unknown rig 'trampoline'"),
    ('rig = "wall"\n[conditions]\nspeed_m_s = "fast"\n', "conditions.speed_m_s: must be a number"),
    ('rig = "wall"\n[conditions]\nsped_m_s = 2.0\n', "conditions.sped_m_s: unknown key"),
    ('rig = "wall"\n[vehicle]\ndetector = "radar"\n', "vehicle.detector: must be one of 'hall', 'imu'"),
])
def test_a_malformed_scenario_gets_one_line_and_exit_2(text, message, tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    assert main(["rig", "run", str(path), "--db", str(tmp_path / "r.sqlite"), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0] and "bad.toml" in err[0]
    assert not (tmp_path / "r.sqlite").exists()


@pytest.mark.parametrize("override, message", [
    # (the --set flag is named: the value is checked against its field when the flag is read)
    ("conditions.speed_m_s=-2", "--set conditions.speed_m_s=-2: negative"),
    ("conditions.pole_diameter_m=0", "--set conditions.pole_diameter_m=0: out of range"),
    ("conditions.run_up_m=10", "the approach reaches the obstacle at 12.1 s (+0.5 s), after trials.duration_s = 11 s"),
])
def test_an_impossible_override_gets_one_line_and_exit_2(override, message, tmp_path, capsys):
    status = main(["rig", "run", "pole", "--set", override, "--set", "trials.warm_start=false", "--db",
                   str(tmp_path / "r.sqlite"), "--no-progress"])
    assert status == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
    assert not (tmp_path / "r.sqlite").exists()  # refused before anything ran


def test_an_unknown_rig_name_lists_the_known_ones(capsys):
    assert main(["rig", "run", "trampoline"]) == 2
    err = capsys.readouterr().err
    assert "no such scenario" in err and "wall_one_arm" in err
