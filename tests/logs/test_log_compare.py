"""``log compare``: a bench trial exported as a ULog stands for the robot's log (its conditions are
known: it was flown at them). Compared against the same scenario, the bench flies the conditions
back (speed, yaw, approach angle) and its figures match the log's; a heavier robot stops later,
compresses its arm further and decelerates less; bad input is one line, exit 2."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from arq_bench.cli import main
from arq_bench.logs.compare import collision_figures, compare_log, contact_conditions
from arq_bench.logs.events import find_events
from arq_bench.logs.export import log_of, write_ulog
from arq_bench.logs.mapping import resolve
from arq_bench.logs.read import read_log
from arq_bench.model.assembly import vehicle_mass_properties
from arq_bench.rigs.record import Recorder
from arq_bench.rigs.scenario import load_scenario
from arq_bench.rigs.trial import run_trial
from arq_bench.spec import load_spec

SPEED, YAW, SEED, DURATION = 2.3, 12.0, 5, 2.5
"""The conditions the log's trial is flown at (not the scenario's own 2.58 m/s and 0 deg), and its
2.5 s (the contact at about 1.7 s)."""
ANGLES = [math.radians(a) for a in (-45.0, 45.0, 135.0, -135.0)]


def _scenario(**conditions):
    return load_scenario("wall_one_arm", {"trials.duration_s": DURATION, **conditions})


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    """The 'robot's' log: a wall trial at SPEED and YAW, no variation, exported as a ULog."""
    scenario = _scenario(**{"conditions.speed_m_s": SPEED, "conditions.yaw_deg": YAW, "variation.speed_rel": 0.0,
                            "variation.yaw_deg": 0.0, "variation.lateral_m": 0.0})
    trial = run_trial(scenario, SEED, record=False, stop_when_decided=False, recorder=Recorder())
    path = write_ulog(trial.recording, tmp_path_factory.mktemp("log") / "flight.ulg")
    return trial, path


@pytest.fixture(scope="module")
def same(flown):
    return compare_log(read_log(flown[1]), 1, _scenario(), load_spec(), seed=SEED)


def _row(cmp, name):
    return next(r for r in cmp.rows() if r["figure"] == name)


def test_the_figures_of_the_ulog_are_the_recordings_to_float32(flown):
    """The one function on the ULog read back (float32 fields) and on the recording itself (float64,
    :func:`log_of`): the same figures to float32's 6-7 digits; and they are the trial's own: C_B and
    Ψ_B the detector's (both from the d it got), the peak deceleration the Motion probe's within 1 %
    (the IMU's specific force turned by PX4's attitude estimate, against the true velocity's
    differences at the same inner-loop rate)."""
    trial, path = flown
    figures = []
    for log in (read_log(path), log_of(trial.recording)):
        ch, events = resolve(log), find_events(log)
        cond = contact_conditions(ch, next(e for e in events if e.kind == "collision"))
        figures.append(collision_figures(ch, events, cond, ANGLES))
    f32, f64 = figures
    assert f32.stop_time_s == pytest.approx(f64.stop_time_s, abs=2e-5)  # 1e-7 relative over ~40 ms of samples
    assert f32.intensity == pytest.approx(f64.intensity, abs=1e-4)  # (the figures are rounded to 4 places)
    assert f32.direction_deg == pytest.approx(f64.direction_deg, abs=0.01)
    assert f32.peak_deceleration_m_s2 == pytest.approx(f64.peak_deceleration_m_s2, rel=1e-5)
    s = trial.summary
    assert f64.intensity == pytest.approx(s.intensity, abs=1e-4)
    assert f64.direction_deg == pytest.approx(s.direction_deg, abs=0.01)
    assert f64.peak_deceleration_m_s2 == pytest.approx(s.peak_deceleration_m_s2, rel=0.01)


def test_log_of_a_recording_is_its_ulog_read_back_in_float64(flown):
    """:func:`log_of` gives the topics, fields and clock :func:`read_log` finds in the written ULog,
    the values to the ULog's float32 (relative 6e-8; the times to the microsecond both have)."""
    trial, path = flown
    written, direct = read_log(path), log_of(trial.recording)
    assert [(t.name, sorted(t.fields)) for t in direct.topics] == [(t.name, sorted(t.fields)) for t in written.topics]
    for a, b in zip(direct.topics, written.topics):
        assert np.array_equal(a.t, b.t), a.name
        for k, v in a.fields.items():
            np.testing.assert_allclose(b.fields[k], v, rtol=1e-7, atol=1e-30, equal_nan=True, err_msg=f"{a.name}.{k}")


def test_compare_flies_back_the_speed_and_yaw_the_log_was_flown_at(same, flown):
    """The approach speed as the log shows it (its local position estimate's mean over 0.3 s before
    the contact) is 0.3 % below the commanded one (the robot still settling into its cruise); the
    short trials command the speed that shows the log's, which is the one flown within 0.1 % (the
    same settling, at a speed 0.3 % different). The yaw and the approach angle: the deceleration's
    direction is off the wall's normal by the cage's friction on the wall (about 7 degrees here),
    which the short trials find: within 0.5 deg of what was flown."""
    o = same.overrides
    assert o["conditions.speed_m_s"] == pytest.approx(SPEED, rel=0.001)
    assert same.log_conditions.speed_m_s < SPEED * 0.999  # (what the log shows is not what was flown)
    assert o["conditions.yaw_deg"] == pytest.approx(YAW, abs=0.5)
    assert o["conditions.approach_angle_deg"] == pytest.approx(0.0, abs=0.5)
    assert abs(same.normal_bias_deg) > 1.0  # (there is a bias to find: without it the yaw would be that far off)
    assert all(o[f"variation.{k}"] == 0.0 for k in ("speed_rel", "yaw_deg", "lateral_m"))
    assert same.bench_conditions.speed_m_s == pytest.approx(same.log_conditions.speed_m_s, rel=0.001)


def test_the_same_spec_gives_differences_near_zero(same):
    """The same trial re-flown, at the conditions recovered from the log: the figures from the log's
    float32 channels against those from the recording's float64 differ by far less than the
    recovery's own effect: the stop time by less than one IMU sample (2 ms), the peak deceleration by
    1 %, C_B by 0.01 (a 0.5 deg yaw moves the cage's contact along its arc), and Ψ_B by what the
    arms that do not touch read: at the sample of the maximum, a neighbour's d one ADC count above
    zero (0.0375) turns Ψ_B off the contact arm's bearing by atan(0.0375 / C_B), ~2.7 deg, and
    whether it is one count up at that sample is the Hall noise's draw."""
    stop, cb, psi, peak = (_row(same, n) for n in ("stop_time_s", "intensity", "direction_deg",
                                                   "peak_deceleration_m_s2"))
    assert abs(stop["difference"]) < 0.002
    assert abs(cb["difference"]) < 0.01
    assert abs(peak["relative"]) < 0.01
    # Ψ_B: the contact arm's bearing (arm 1, -45 deg) turned by what its neighbours read at the maximum,
    # at most their largest reading off the contact (one count above zero: 0.0375)
    for side in (same.log_figures, same.bench_figures):
        others = max(side.max_d[1:])
        assert 0.0 < others < 0.05
        assert abs(side.direction_deg - (-45.0)) <= math.degrees(math.atan(others / side.intensity)) + 0.05
    assert abs(psi["difference"]) <= 2 * math.degrees(math.atan(0.05 / cb["log"]))
    # and the bench's own probes agree with the function on its recording
    assert cb["bench"] == pytest.approx(cb["bench_summary"], abs=1e-4)
    assert peak["bench"] == pytest.approx(peak["bench_summary"], rel=0.01)


def test_a_heavier_robot_stops_later_compresses_further_and_decelerates_less(same, flown):
    """The same log against the spec's robot 0.3 kg heavier (its battery's mass): at the same
    approach, the bench (checked: 1.72 kg here stops 3.7 ms later, C_B +0.08, peak -9 %) moves
    each figure well beyond the same-spec differences above, the stop time as sqrt(m / k) would.
    The peak falls only while the arm does not reach its stroke's end (d 0.82 here): at 2.64 m/s the
    heavier robot's arm bottoms (d 1.0) and the hard stop raises the peak instead (docs/logs.md)."""
    assert max(flown[0].summary.max_d) < 0.9
    mass = vehicle_mass_properties(load_spec()).mass + 0.3
    heavy = compare_log(read_log(flown[1]), 1, _scenario(), load_spec(), seed=SEED, mass_kg=mass)
    assert heavy.mass_kg == pytest.approx(mass)
    assert _row(heavy, "stop_time_s")["difference"] > 0.002
    assert _row(heavy, "intensity")["difference"] > 0.03
    assert _row(heavy, "peak_deceleration_m_s2")["relative"] < -0.05
    assert heavy.bench_summary["full_stop_after_contact_s"] > same.bench_summary["full_stop_after_contact_s"]


@pytest.fixture(scope="module")
def workspace(tmp_path_factory):
    root = tmp_path_factory.mktemp("ws") / "ws"
    assert main(["init", str(root)]) == 0
    return root


def test_the_command_prints_the_table_and_writes_the_figure(capsys, workspace, flown, tmp_path):
    capsys.readouterr()
    status = main(["log", "compare", str(flown[1]), "--event", "1", "--scenario", "wall_one_arm", "--seed", str(SEED),
                   "--set", f"trials.duration_s={DURATION}", "-o", str(tmp_path / "out"), "--json",
                   "--project", str(workspace)])
    out, _ = capsys.readouterr()
    assert status == 0
    data = json.loads(out)
    assert [r["figure"] for r in data["figures"]] == ["stop_time_s", "intensity", "direction_deg",
                                                     "peak_deceleration_m_s2", "hover_again_s"]
    assert data["overrides"]["conditions.speed_m_s"] == pytest.approx(SPEED, rel=0.001)
    assert (tmp_path / "out" / "compare.png").stat().st_size > 10_000
    assert json.loads((tmp_path / "out" / "compare.json").read_text())["figures"] == data["figures"]


def _no_velocity_csv(trial, path):
    """The trial's IMU and Hall channels as a CSV, without any position or velocity."""
    rec = trial.recording
    imu = np.asarray(rec.imu)
    ht = np.array([h[0] for h in rec.hall])
    d = np.array([h[3] for h in rec.hall])
    k = np.clip(np.searchsorted(ht, imu[:, 0], side="right") - 1, 0, len(ht) - 1)
    cols = ["time", "accel_x", "accel_y", "accel_z", "gyro_x", "gyro_y", "gyro_z", "hall_0", "hall_1", "hall_2",
            "hall_3"]
    rows = np.column_stack([imu, d[k]])
    path.write_text(",".join(cols) + "\n" + "\n".join(",".join(f"{x:.6f}" for x in r) for r in rows) + "\n")
    return path


@pytest.mark.parametrize("case", ["no_event", "not_a_collision", "drop", "hit", "no_velocity"])
def test_bad_input_is_one_line_and_exit_2(capsys, workspace, flown, px4_events, tmp_path, case):
    log, event, scenario = str(flown[1]), "1", "wall_one_arm"
    if case == "no_event":
        event, names = "7", ["--event 7", "1 events", "#1"]
    elif case == "not_a_collision":
        log, names = str(px4_events), ["--event 1", "an arm, not a collision", "no collision"]
    elif case in ("drop", "hit"):
        scenario = "drop" if case == "drop" else "passive_hit"
        names = [f"a {case} rig", "wall", "pole", "unstructured"]
    else:
        log, names = str(_no_velocity_csv(flown[0], tmp_path / "imu.csv")), ["imu.csv", "no velocity source"]
    capsys.readouterr()
    status = main(["log", "compare", log, "--event", event, "--scenario", scenario, "-o", str(tmp_path / "out"),
                   "--project", str(workspace)])
    out, err = capsys.readouterr()
    assert status == 2
    assert out == ""
    lines = err.strip().split("\n")
    assert len(lines) == 1 and lines[0].startswith("error: "), lines
    for name in names:
        assert name in lines[0], (name, lines[0])
    assert not (tmp_path / "out").exists()
