"""The drop rig: what lands first, what the arms take, what the probe reads, and the rolled drop's bounce."""

from __future__ import annotations

import math

import numpy as np
import pytest
from drop_trials import bounce, drop_summary, nominal_drop
from planar_drop import RollPlane, penalty_drop, plastic_drop, roll_plane_model, tip_over_rate

from arq_bench.rigs.kinds.base import draw_variation
from arq_bench.rigs.kinds.drop import axial_share, tilt_toward, touch_order
from arq_bench.rigs.probes import cage_of
from arq_bench.rigs.scenario import load_scenario
from arq_bench.spec import load_spec

FREE_FALL_M_S = math.sqrt(2 * 9.81 * 1.8)  # the paper's 5.9 m/s


@pytest.fixture(scope="module")
def spec():
    return load_spec()


def test_a_level_robot_reaches_lowest_with_its_centre_body_a_slight_roll_with_two_outer_arms_then_two_cages(spec):
    """The cage band rides on the propeller plane, above the centre body's box and the outer arm's
    box below the arm: rolled 8°, the two lowered arms' boxes reach lowest (4.4° is where they
    pass the box's edge), and only past about 13° the cages beyond them."""
    level = touch_order(spec, "no_battery", 0.0, 0.0)
    assert level[0].part == "centre body"
    # The box's bottom against the cage band's (band centre minus half its height).
    g = spec.geometry
    assert level[0].height_m < g.cage_band_centre_z_m - g.cage_band_height_m / 2
    slight = [t.part for t in touch_order(spec, "no_battery", 8.0, 0.0)[:2]]
    assert sorted(slight) == ["outer arm 1", "outer arm 4"]  # the two arms on the -y side
    rolled = [t.part for t in touch_order(spec, "no_battery", 20.0, 0.0)[:2]]
    assert sorted(rolled) == ["cage 1", "cage 4"]


@pytest.mark.parametrize("tilt", [15.0, 30.0, 60.0])
def test_tilting_towards_an_arm_points_it_down_by_the_tilt_and_leaves_its_neighbours_level(spec, tilt):
    roll, pitch = tilt_toward(tilt, spec.geometry.arm_angles_deg[0])
    shares = [axial_share(spec, roll, pitch, arm) for arm in (1, 2, 3, 4)]
    assert shares == pytest.approx([math.sin(math.radians(tilt)), 0.0, -math.sin(math.radians(tilt)), 0.0], abs=1e-12)
    assert touch_order(spec, "no_battery", roll, pitch)[0].part == "cage 1"


def test_the_drop_scenario_lands_on_the_lowered_arms_cage_and_drives_that_arm_in(spec):
    scenario, _ = nominal_drop()
    c = scenario.conditions
    first = touch_order(spec, scenario.vehicle.variant, c.drop_roll_deg, c.drop_pitch_deg)[0].part
    arm = int(first.split()[1])
    # As testbench/drop.toml says: tilted 35° towards that arm, which takes sin 35° = 0.57 of the
    # floor force along itself.
    assert first.startswith("cage")
    assert axial_share(spec, c.drop_roll_deg, c.drop_pitch_deg, arm) == pytest.approx(math.sin(math.radians(35)),
                                                                                      abs=1e-3)
    s = drop_summary()
    assert s.first_contact_part == first
    q = s.max_compression_m
    stroke = spec.geometry.stroke_m
    assert 0.5 * stroke < q[arm - 1] < stroke  # most of its stroke, not bottomed
    # The arms beside it stay level; the far one (pointing a few degrees up by then) goes in only
    # when the centre body strikes the floor, stopped while the arm's own mass goes on (about 2 mm).
    assert all(x < 0.25 * q[arm - 1] for i, x in enumerate(q) if i != arm - 1)


def test_a_level_drop_lands_on_the_centre_body_at_the_free_fall_speed_with_the_arms_at_rest():
    s = drop_summary({"conditions.drop_roll_deg": 0.0, "conditions.drop_pitch_deg": 0.0})
    assert s.first_contact_part == "body"
    assert s.body_touchdown_speed_m_s == pytest.approx(FREE_FALL_M_S, rel=0.01)
    assert max(s.max_compression_m) == 0.0
    assert s.peak_cage_force_n == 0.0


@pytest.mark.parametrize("roll, pitch", [(20.0, 0.0), (22.21, 20.7), (50.77, 37.76)])
def test_the_robot_meets_the_floor_at_the_free_fall_speed_from_its_height_at_any_tilt(roll, pitch):
    """The rig puts the lowest point of the shapes (not of the engine's looser bounding boxes) at 1.8 m."""
    s = drop_summary({"conditions.drop_roll_deg": roll, "conditions.drop_pitch_deg": pitch, "trials.duration_s": 0.7})
    assert s.contact_speed_m_s == pytest.approx(FREE_FALL_M_S, rel=0.005)
    assert s.contact_time_s == pytest.approx(math.sqrt(2 * 1.8 / 9.81), abs=1.5e-3)


def test_the_centre_bodys_first_impact_acceleration_does_not_grow_with_the_physics_rate():
    """Read over 1 ms whatever the step. Per step, the arm's return onto its outer stop (an
    impulse) read 17 g at 1 kHz and 61 g at 4 kHz (3.6 times). Over the window the reading has no
    trend with the rate, only the scatter of where the window falls on the impact's few
    impulses (measured at 1, 2, 4 and 8 kHz: 15.2, 14.0, 12.5 and 14.2 g, within 10 % of 14)."""
    slow = drop_summary().first_impact_peak_acc_m_s2
    fast = drop_summary(physics_hz=4000.0).first_impact_peak_acc_m_s2
    assert 0.8 * slow < fast < 1.25 * slow


def test_the_hard_stops_impulse_is_the_same_at_1_and_2_khz_while_its_force_over_a_step_doubles():
    slow, fast = drop_summary(), drop_summary(physics_hz=2000.0)
    assert fast.peak_stop_impulse_n_s == pytest.approx(slow.peak_stop_impulse_n_s, rel=0.15)
    assert fast.peak_stop_force_n > 1.6 * slow.peak_stop_force_n


def test_a_cage_is_told_from_the_centre_body_in_the_body_frame_at_any_tilt(spec):
    """Tilted 60° towards arm 1, its cage tip lies 0.147 m from the world's vertical through the
    centre: within the 0.15 m that a level robot's body could reach, still on the cage."""
    from arq_bench.physics.world import VehicleState

    roll, pitch = tilt_toward(60.0, -45.0)
    r, p = math.radians(roll), math.radians(pitch)
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    rows = ry @ rx
    tip_body = 0.295 * np.array([math.cos(math.radians(-45)), math.sin(math.radians(-45)), 0.0])
    tip = rows @ tip_body
    assert math.hypot(tip[0], tip[1]) < 0.15
    state = VehicleState(0.0, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0),
                         tuple(map(tuple, rows)))
    angles = tuple(math.radians(a) for a in spec.geometry.arm_angles_deg)
    assert cage_of(tuple(tip), state, angles) == 0


def test_the_drops_roll_and_pitch_vary_within_their_half_widths_and_leave_the_other_draws_as_they_were():
    scenario = load_scenario("drop")
    v, c = scenario.variation, scenario.conditions
    draws = [draw_variation(scenario, np.random.default_rng(k)) for k in range(50)]
    for k, d in enumerate(draws):
        u = np.random.default_rng(k).uniform(-1.0, 1.0, 3)
        assert d["yaw_deg"] == c.yaw_deg + v.yaw_deg * u[1]
        assert abs(d["drop_roll_deg"] - c.drop_roll_deg) <= v.drop_roll_deg
        assert abs(d["drop_pitch_deg"] - c.drop_pitch_deg) <= v.drop_pitch_deg
    assert np.std([d["drop_roll_deg"] for d in draws]) > 0.4 * v.drop_roll_deg


# The rolled drop (issue 14: "dropped at 20° roll, the compliant robot flips upside down"): the
# cages, then the motors and outer arms behind them, set the robot spinning, the centre body's two
# edges strike in turn, and the robot leaves the floor upwards, compliant or rigid, as a rigid
# body does; PyBullet's penetration recovery on the centre body's rigid contact adds enough to
# that to throw it over its far cage (docs/fidelity.md, "The drop rig").

def test_the_independent_reference_gives_the_closed_form_plastic_impact_at_one_point():
    """A rigid body falling at v0 onto one corner d off its centre of mass, no friction:
    J = v0 / (1/m + d²/I), then v = -v0 + J/m and ω = d J / I."""
    m, inertia, d, v0 = 1.0, 0.01, 0.1, 5.0
    model = RollPlane(m, inertia, np.array([0.01]), np.array([[0.0, 1.0]]), np.array([[d, 0.0]]), 600.0, 15.0, 0.0, 0.0)
    b = plastic_drop(model, 0.0, v0_m_s=v0, t_end=2e-4, gravity=0.0)
    j = v0 / (1 / m + d * d / inertia)
    assert b.vz == pytest.approx(-v0 + j / m, rel=1e-3)
    assert b.roll_rate == pytest.approx(d * j / inertia, rel=1e-3)


def test_the_rolled_drops_bounce_is_the_same_with_a_plastic_or_a_stiff_damped_centre_body(spec):
    """The 20° roll's verdict holds whichever way the centre body's rigid contact is idealised:
    sequential plastic impulses, or a stiff, heavily damped spring at every corner at once."""
    model = roll_plane_model(spec, "rigid_no_battery")
    plastic, damped = plastic_drop(model, 20.0), penalty_drop(model, 20.0)
    assert damped.vz == pytest.approx(plastic.vz, rel=0.05)
    assert damped.roll_rate == pytest.approx(plastic.roll_rate, rel=0.05)
    assert abs(damped.roll_rate) < tip_over_rate(model, damped.roll_deg)


def test_a_rolled_rigid_drop_bounces_up_as_the_rigid_body_reference_does(spec):
    ref = plastic_drop(roll_plane_model(spec, "rigid_no_battery"), 20.0)
    sim = bounce("rigid_no_battery", 20.0, duration_s=0.7)
    assert ref.vz > 1.0
    assert sim["vz"] == pytest.approx(ref.vz, rel=0.08)
    assert sim["roll_rate"] == pytest.approx(ref.roll_rate, rel=0.08)


def test_a_rolled_drop_bounces_no_higher_and_rolls_no_faster_with_compliant_arms_than_with_rigid_ones():
    """At 10 kHz neither robot is sub-stepped differently from the other. The low cages, then the
    motors and outer arms on the same arm links, drive the arms in by about 2 mm; the absorbers
    take energy out of the bounce (their dampers and inelastic stops) and give back at most what
    their springs hold, 0.1 J against about 1 J in the bounce: the arms are not what turns the robot over."""
    compliant = bounce("no_battery", 20.0, physics_hz=10000.0, duration_s=0.7)
    rigid = bounce("rigid_no_battery", 20.0, physics_hz=10000.0, duration_s=0.7)
    assert 0.0 < compliant["vz"] < rigid["vz"]
    assert abs(compliant["roll_rate"]) < abs(rigid["roll_rate"])


@pytest.mark.parametrize("variant", ["no_battery", "rigid_no_battery"])
def test_a_drop_rolled_20_degrees_lands_right_side_up(spec, variant):
    """The bounce leaves the robot short of the roll rate that carries it over its far cage."""
    b = bounce(variant, 20.0)
    assert abs(b["roll_rate"]) < 0.95 * tip_over_rate(roll_plane_model(spec, variant), b["roll_deg"])
    assert b["max_tilt"] < 90.0 and b["end_tilt"] < 10.0


def test_the_solvers_penetration_recovery_is_what_throws_a_rolled_drop_over():
    """Roll-only drops from 12° to 28°: with PyBullet's recovery of a rigid contact's penetration
    at its default 0.2 a step, some end upside down; with the world's, none does."""
    rolls = range(12, 29, 2)
    default = [bounce("rigid_no_battery", r, engine={"contactERP": 0.2})["end_tilt"] for r in rolls]
    world = [bounce("rigid_no_battery", r)["end_tilt"] for r in rolls]
    assert any(t > 90.0 for t in default)
    assert all(t < 10.0 for t in world)
