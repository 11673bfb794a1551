"""An approach that cannot reach its obstacle within the trial is refused before the campaign:
when the commanded approach brings the cage to the obstacle, from the scenario's geometry and its
speed, against the trial's duration; and an approach the check lets through does reach it."""

from __future__ import annotations

import math

import pytest

from arq_bench.rigs.kinds.base import APPROACH_STANDOFF_M, SURFACE_X_M
from arq_bench.rigs.mission import CRUISE_THROUGH_S
from arq_bench.rigs.run import Prototype, campaign_trials
from arq_bench.rigs.scenario import ScenarioError, load_scenario
from arq_bench.rigs.trial import MIN_AFTER_CONTACT_S, make_rig, planned_arrival_s, run_trial
from arq_bench.spec import load_spec
from arq_bench.workspace import packaged

NOMINAL = {"variation.speed_rel": 0.0, "variation.yaw_deg": 0.0, "variation.lateral_m": 0.0,
           "variation.sensor_noise": False}


def _variation(v, lateral=0.0):
    return {"speed_m_s": v, "yaw_deg": 0.0, "lateral_m": lateral, "drop_roll_deg": 0.0, "drop_pitch_deg": 0.0}


@pytest.mark.parametrize("speed,angle", [(2.0, 0.0), (0.2, 0.0), (1.0, 40.0)])
def test_the_wall_arrival_is_the_cruise_and_the_standoff_at_the_speed(speed, angle):
    """Warm start: the cruise (conditions.cruise_s) ends at the planned contact point; the cage
    is then the standoff short of the face, along the approach 1 / cos(angle) of it."""
    s = load_scenario("wall_one_arm", {**NOMINAL, "conditions.speed_m_s": speed,
                                       "conditions.approach_angle_deg": angle})
    d = APPROACH_STANDOFF_M / math.cos(math.radians(angle))
    assert d <= CRUISE_THROUGH_S * speed  # (within the cruise past the contact point: the hand formula)
    assert planned_arrival_s(s) == pytest.approx(s.conditions.cruise_s + d / speed, rel=1e-9)


@pytest.mark.parametrize("lateral", [0.0, 0.038, -0.05])
def test_the_pole_arrival_is_where_a_cage_circle_first_meets_the_pole(lateral):
    """A second method: march the robot along the approach until the nearest cage circle's
    centre is the two radii from the pole's axis."""
    spec = load_spec()
    s = load_scenario("pole", {**NOMINAL, "conditions.speed_m_s": 2.0})
    rig = make_rig(s, 0, spec, _variation(2.0, lateral), None)
    g, r_pole = spec.geometry, s.conditions.pole_diameter_m / 2
    p0 = rig.mission.contact_point

    def gap(x):  # how far the nearest cage circle is from touching, the robot x past the contact point
        centres = [(p0[0] + x + g.cage_centre_m * math.cos(math.radians(a)),
                    p0[1] + g.cage_centre_m * math.sin(math.radians(a))) for a in g.arm_angles_deg]
        return min(math.hypot(cx - SURFACE_X_M - r_pole, cy) for cx, cy in centres) - r_pole - g.cage_arc_radius_m

    lo, hi = 0.0, 0.5
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if gap(mid) > 0 else (lo, mid)
    assert rig.t_arrival_planned == pytest.approx(rig.t_contact_planned + lo / 2.0, abs=1e-6)
    assert lo > APPROACH_STANDOFF_M  # (the pole meets the cages at their sides, behind their front line)


def test_a_speed_whose_approach_cannot_arrive_is_refused_before_the_campaign():
    ws = packaged()
    for name, speed in (("wall_one_arm", 0.001), ("pole", 0.005), ("wall_two_arms", 0.004)):
        s = load_scenario(name, {"conditions.speed_m_s": speed}, ws)
        with pytest.raises(ScenarioError, match="approach reaches the obstacle at"):
            campaign_trials(s, {"conditions.speed_m_s": speed}, Prototype.of(ws, s), 2)


def test_the_slowest_speed_the_check_accepts_is_where_the_arrival_meets_the_duration():
    ws = packaged()
    s = load_scenario("wall_one_arm", {**NOMINAL, "trials.duration_s": 4.0}, ws)
    # Hand: within the cruise past the contact point, arrival = cruise_s + standoff / v.
    v = APPROACH_STANDOFF_M / (4.0 - MIN_AFTER_CONTACT_S - s.conditions.cruise_s)
    proto = Prototype.of(ws, s)
    for speed, ok in ((v * 1.01, True), (v * 0.99, False)):
        o = {**NOMINAL, "trials.duration_s": 4.0, "conditions.speed_m_s": speed}
        if ok:
            campaign_trials(load_scenario("wall_one_arm", o, ws), o, proto, 1)
        else:
            with pytest.raises(ScenarioError):
                campaign_trials(load_scenario("wall_one_arm", o, ws), o, proto, 1)


def test_a_slow_approach_the_check_accepts_reaches_the_round_pole():
    """0.05 m/s into the pole, 4 cm off its axis: the arrival is planned from the circles (the
    round pole and the cages' sides, 6 cm past the contact point), and the trial waits for it."""
    o = {**NOMINAL, "conditions.speed_m_s": 0.05, "conditions.lateral_offset_m": 0.04}
    s = load_scenario("pole", o)
    t_arrival = planned_arrival_s(s)
    s_ok = campaign_trials(s, o, Prototype.of(packaged(), s), 1)  # (accepted)
    assert s_ok
    summary = run_trial(s, 0, record=False).summary
    assert summary.outcome != "no_contact" and summary.contact_time_s is not None
    assert t_arrival - 0.1 < summary.contact_time_s < t_arrival + MIN_AFTER_CONTACT_S
