"""``arq-bench log inspect`` and ``log events``: their output on real and written logs, and one line,
exit 2, for every bad log or mapping."""

from __future__ import annotations

import json

import pytest

from arq_bench.cli import main


def _run(capsys, *argv):
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def test_inspect_lists_the_topics_rates_and_channels_of_a_real_log(capsys, px4_sample):
    status, out, _ = _run(capsys, "log", "inspect", str(px4_sample), "--json")
    assert status == 0
    data = json.loads(out)
    topics = {t["name"]: t for t in data["topics"]}
    sc = topics["sensor_combined"]
    assert sc["rate_hz"] == pytest.approx(248, abs=0.5)
    assert sc["largest_gap_s"] > 5 / sc["rate_hz"] and sc["gaps"] >= 1  # the real logger drops a few
    assert data["channels"]["imu"]["topic"] == "sensor_combined"
    assert data["channels"]["attitude"]["fields"] == {"q": ["q[0]", "q[1]", "q[2]", "q[3]"]}
    assert data["channels"]["force"] is None
    status, text, _ = _run(capsys, "log", "inspect", str(px4_sample))
    assert status == 0 and "sensor_combined" in text and "imu           sensor_combined" in text


def test_events_json_on_the_written_bag(capsys, collision_logs):
    status, out, _ = _run(capsys, "log", "events", str(collision_logs["sqlite3"]), "--json")
    assert status == 0
    events = json.loads(out)["events"]
    assert [e["kind"] for e in events] == ["collision"]
    assert events[0]["approach_speed_m_s"] == pytest.approx(1.5, rel=0.02)


def test_the_workspace_mapping_is_used_and_a_mapping_file_wins(capsys, collision_logs, tmp_path, monkeypatch):
    (tmp_path / "arq-bench.toml").write_text('[workspace]\nname = "w"\n[log.mapping.thresholds]\nforce_n = 1e6\n'
                                             'imu_jump_m_s2 = 1e6\ndecel_m_s2 = 1e6\n')
    monkeypatch.chdir(tmp_path)
    status, out, _ = _run(capsys, "log", "events", str(collision_logs["mcap"]), "--json")
    assert status == 0 and json.loads(out)["events"] == []
    (tmp_path / "m.toml").write_text("[log.mapping]\n")
    status, out, _ = _run(capsys, "log", "events", str(collision_logs["mcap"]), "--json", "--mapping", "m.toml")
    assert [e["kind"] for e in json.loads(out)["events"]] == ["collision"]


def _bad(tmp_path, px4_events, collision_logs, case):
    """(argv, what the one line must name) of each bad log or mapping."""
    if case == "empty":
        (tmp_path / "e.ulg").write_bytes(b"")
        return ["log", "inspect", str(tmp_path / "e.ulg")], ["e.ulg", "empty"]
    if case == "truncated":
        (tmp_path / "t.ulg").write_bytes(px4_events.read_bytes()[:20_000])
        return ["log", "events", str(tmp_path / "t.ulg")], ["t.ulg", "truncated"]
    if case == "cut_mcap":
        mcap = next(collision_logs["mcap"].glob("*.mcap"))
        (tmp_path / "c.mcap").write_bytes(mcap.read_bytes()[:50_000])
        return ["log", "inspect", str(tmp_path / "c.mcap")], ["c.mcap", "not a readable ROS bag"]
    if case == "missing_topic":
        (tmp_path / "m.toml").write_text('[log.mapping.imu]\ntopic = "/drone/imu"\n')
        return (["log", "events", str(collision_logs["mcap"]), "--mapping", str(tmp_path / "m.toml")],
                ["bag_mcap", "'/drone/imu'", "not in this log"])
    if case == "wrong_field":
        (tmp_path / "m.toml").write_text('[log.mapping.force]\ntopic = "/ft_sensor/wrench"\n'
                                         'force = ["wrench.f.x", "wrench.f.y", "wrench.f.z"]\n')
        return (["log", "inspect", str(collision_logs["mcap"]), "--mapping", str(tmp_path / "m.toml")],
                ["/ft_sensor/wrench", "'wrench.f.x'", "log.mapping.force"])
    if case == "wrong_type":
        (tmp_path / "m.toml").write_text('[log.mapping.mocap]\ntopic = "/robot/imu"\n'
                                         'type = "geometry_msgs/msg/PoseStamped"\n')
        return (["log", "inspect", str(collision_logs["mcap"]), "--mapping", str(tmp_path / "m.toml")],
                ["'/robot/imu'", "sensor_msgs/msg/Imu", "not geometry_msgs/msg/PoseStamped"])
    if case == "bad_toml":
        (tmp_path / "m.toml").write_text('[log.mapping.imu]\ntopic = \n')
        return ["log", "inspect", str(collision_logs["csv"]), "--mapping", str(tmp_path / "m.toml")], ["m.toml", "TOML"]
    if case == "unknown_threshold":
        (tmp_path / "m.toml").write_text('[log.mapping.thresholds]\nforce = 3\n')
        return (["log", "events", str(collision_logs["csv"]), "--mapping", str(tmp_path / "m.toml")],
                ["thresholds.force", "no such threshold"])
    if case == "backwards":
        (tmp_path / "b.csv").write_text("time,accel_x\n0.0,1\n0.1,1\n0.05,1\n0.2,1\n")
        return ["log", "inspect", str(tmp_path / "b.csv")], ["b.csv", "'csv'", "time goes backwards at 0.1"]
    if case == "no_time":
        (tmp_path / "n.csv").write_text("a,b\n1,2\n")
        return ["log", "inspect", str(tmp_path / "n.csv")], ["n.csv", "no time column"]
    if case == "missing_file":
        return ["log", "inspect", str(tmp_path / "nope.ulg")], ["nope.ulg", "no such file"]
    raise AssertionError(case)


@pytest.mark.parametrize("case", ["empty", "truncated", "cut_mcap", "missing_topic", "wrong_field", "wrong_type",
                                  "bad_toml", "unknown_threshold", "backwards", "no_time", "missing_file"])
def test_a_bad_log_or_mapping_gives_one_line_and_exit_2(capsys, tmp_path, px4_events, collision_logs, case):
    argv, names = _bad(tmp_path, px4_events, collision_logs, case)
    status, out, err = _run(capsys, *argv)
    assert status == 2
    assert out == ""
    lines = err.strip().split("\n")
    assert len(lines) == 1 and lines[0].startswith("error: ")
    for name in names:
        assert name in lines[0], (name, lines[0])
