"""Events: on a real PX4 flight, checked against what the log's own vehicle_status and
vehicle_land_detected say; on the written collision, at its known time and approach speed."""

from __future__ import annotations

import math

import logdata
import numpy as np
import pytest

from arq_bench.logs.events import Thresholds, find_events
from arq_bench.logs.mapping import Mapping
from arq_bench.logs.read import read_log


def _changes(topic, field):
    x = topic.fields[field]
    i = np.nonzero(np.diff(x))[0] + 1
    return [(float(topic.t[k]), float(x[k])) for k in i]


@pytest.fixture(scope="module")
def px4_flight(px4_events):
    log = read_log(px4_events)
    return log, find_events(log)


def test_arming_and_disarming_are_where_vehicle_status_changes_its_arming_state(px4_flight):
    log, events = px4_flight
    status = _changes(log.topic("vehicle_status"), "arming_state")  # 2: ARMED
    arms = [(e.kind, e.t_s) for e in events if e.kind in ("arm", "disarm")]
    assert arms == [("arm" if s == 2 else "disarm", pytest.approx(t)) for t, s in status]
    assert [k for k, _ in arms] == ["arm", "disarm"]


def test_the_take_off_hover_is_airborne_by_the_land_detector_at_the_flight_s_height(px4_flight):
    log, events = px4_flight
    landed = _changes(log.topic("vehicle_land_detected"), "landed")
    take_off = next(t for t, v in landed if v == 0)
    touch = next(t for t, v in landed if v == 1 and t > take_off)
    hovers = [e for e in events if e.kind == "hover"]
    assert len(hovers) == 1
    h = hovers[0]
    assert take_off < h.t_s < h.end_s < touch
    assert h.end_s - h.t_s >= Thresholds().hover_s
    # PX4's hover thrust estimator, which runs only in the air, is estimating then
    est = log.topic("hover_thrust_estimate")
    assert np.any((est.t > h.t_s) & (est.t < h.end_s))
    # at the top of the climb: within 10 cm of the log's highest point (PX4's z is down)
    lp = log.topic("vehicle_local_position")
    during = (lp.t >= h.t_s) & (lp.t <= h.end_s)
    assert -np.mean(lp.fields["z"][during]) == pytest.approx(-np.min(lp.fields["z"]), abs=0.1)


def test_the_landing_precedes_px4_s_ground_contact_by_less_than_its_confirmation_time(px4_flight):
    """PX4's land detector declares ground contact only after its EKF's vertical speed and the
    thrust have stayed low for its trigger time (LNDMC_TRIG_TIME, 1 s by default, in stages):
    the touchdown comes before it, by up to about twice that."""
    log, events = px4_flight
    land = log.topic("vehicle_land_detected")
    contact = next(t for t, v in _changes(land, "ground_contact") if v == 1 and t > 20)
    landings = [e for e in events if e.kind == "landing"]
    assert len(landings) == 1
    e = landings[0]
    assert contact - 2.0 < e.t_s < contact
    assert e.approach_direction[2] < -0.9 and 0.3 < e.approach_speed_m_s < 1.0  # a descent, at PX4's land speed
    disarm = next(x.t_s for x in events if x.kind == "disarm")
    assert e.t_s < disarm


def test_a_robot_on_the_bench_never_armed_has_no_events(px4_sample):
    assert find_events(read_log(px4_sample)) == []


@pytest.mark.parametrize("kind", ["csv", "sqlite3", "mcap", "ros1"])
def test_the_written_collision_is_found_at_its_time_with_its_approach(collision_logs, kind):
    events = find_events(read_log(collision_logs[kind]))
    assert [e.kind for e in events] == ["collision"]
    e = events[0]
    assert set(e.sources) == {"imu", "force", "mocap"}
    assert e.t_s == pytest.approx(logdata.T_HIT, abs=0.002 + 1e-9)  # one IMU period
    assert e.approach_speed_m_s == pytest.approx(logdata.SPEED, rel=0.02)
    assert np.dot(e.approach_direction, logdata.DIRECTION) > math.cos(math.radians(2.0))
    assert e.peak_accel_m_s2 == pytest.approx(logdata.DECEL, rel=0.03)
    assert e.peak_force_n == pytest.approx(logdata.MASS * logdata.DECEL, rel=0.03)


def test_the_motion_capture_alone_finds_the_collision_within_its_differentiation_span(collision_logs, tmp_path):
    log = read_log(collision_logs["csv"])
    # the CSV without its IMU and force columns, at the motion capture's 100 Hz
    keep = ["time", "mocap_x", "mocap_y", "mocap_z"]
    t = log.topic("csv").t
    rows = np.column_stack([t] + [log.topic("csv").fields[k] for k in keep[1:]])[::5]  # 100 Hz
    (tmp_path / "m.csv").write_text(",".join(keep) + "\n" + "\n".join(",".join(f"{v:.6f}" for v in r) for r in rows))
    events = find_events(read_log(tmp_path / "m.csv"))
    assert [(e.kind, e.sources) for e in events] == [("collision", ("mocap",))]
    assert events[0].t_s == pytest.approx(logdata.T_HIT, abs=0.05)
    assert events[0].approach_speed_m_s == pytest.approx(logdata.SPEED, rel=0.02)


def test_a_threshold_from_the_mapping_changes_what_counts(collision_logs):
    log = read_log(collision_logs["csv"])
    strict = Mapping.from_table({"thresholds": {"force_n": 100.0, "imu_jump_m_s2": 100.0,
                                                "decel_m_s2": 100.0}}, "m")
    assert find_events(log, strict) == []


def test_a_drop_is_a_free_fall_then_a_landing(tmp_path):
    """An accelerometer trace of a drop test: at rest, 0.3 s of free fall (44 cm), a 20 g impact."""
    t = np.arange(0.0, 2.0, 0.001)
    g = logdata.G
    az = np.where(t < 0.5, g, 0.0)
    az = np.where((t >= 0.8) & (t < 0.81), 20 * g, az)
    az = np.where(t >= 0.81, g, az)
    rows = "\n".join(f"{a:.4f},0,0,{b:.4f}" for a, b in zip(t, az))
    (tmp_path / "drop.csv").write_text("time,accel_x,accel_y,accel_z\n" + rows)
    events = find_events(read_log(tmp_path / "drop.csv"))
    kinds = [(e.kind, round(e.t_s, 3)) for e in events]
    assert kinds == [("free_fall", 0.5), ("landing", 0.8)]
    assert "0.300 s" in events[0].detail
    assert events[1].peak_accel_m_s2 == pytest.approx(19 * g, rel=0.01)


@pytest.mark.parametrize(("armed", "hovers"), [(None, 0), (1, 1), (0, 0)])
def test_a_hover_needs_the_robot_off_the_ground_as_the_log_can_tell(tmp_path, armed, hovers):
    """Still at 1 m for 2 s: a hover when the log starts armed (in flight already, as a bench trial);
    nothing when it has no arming (1 m is its lowest point: a robot on a table) or is never armed."""
    t = np.arange(0.0, 2.0, 0.01)
    cols = "time,x,y,z,vx,vy,vz" + (",armed" if armed is not None else "")
    rows = [f"{a:.2f},0,0,1,0,0,0" + (f",{armed}" if armed is not None else "") for a in t]
    (tmp_path / "h.csv").write_text(cols + "\n" + "\n".join(rows) + "\n")
    found = [e for e in find_events(read_log(tmp_path / "h.csv")) if e.kind == "hover"]
    assert len(found) == hovers
    if hovers:
        assert (found[0].t_s, found[0].end_s) == (0.0, pytest.approx(1.99))
