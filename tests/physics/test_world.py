"""The world: hover, free fall, the rotor wrench's frames and its equivalence, determinism."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from specfiles import effects_off

from arq_bench.physics.client import pb
from arq_bench.physics.rotors import RotorModel
from arq_bench.physics.world import GRAVITY, World

REPO = Path(__file__).resolve().parents[2]
PAPER_DROP_HEIGHT_M = 1.8
PAPER_DROP_SPEED_M_S = 5.94  # sqrt(2 g 1.8)


@pytest.fixture(scope="module")
def spec():
    return effects_off()  # (the base rotors and wrench; rotor drag is tested below with its switch)


def hover_command(world: World) -> list[float]:
    model = world.rotors.model
    return [world.mass_kg * GRAVITY / 4 / model.thrust_cap_n] * 4


def test_thrust_equal_to_weight_holds_altitude(spec):
    with World(spec, variant="rigid", start_position=(0, 0, 1.0)) as world:
        world.command(hover_command(world))
        z0 = world.state().position[2]
        for _ in range(2000):
            world.step()
        s = world.state()
    assert s.position[2] == pytest.approx(z0, abs=1e-3)
    assert max(abs(v) for v in s.velocity) < 1e-3
    assert max(abs(r) for r in s.rates_body) < 1e-3


def test_free_fall_from_1_8_m_reaches_5_94_m_s_at_the_floor(spec):
    with World(spec, variant="no_battery", hover_start=False) as world:
        # Put the lowest point of the robot 1.8 m above the floor.
        lo = min(pb.getAABB(world.body, link, physicsClientId=world.client)[0][2]
                 for link in range(-1, pb.getNumJoints(world.body, physicsClientId=world.client)))
        pos, orn = pb.getBasePositionAndOrientation(world.body, physicsClientId=world.client)
        pb.resetBasePositionAndOrientation(world.body, (pos[0], pos[1], pos[2] - lo + PAPER_DROP_HEIGHT_M), orn,
                                           physicsClientId=world.client)
        world.command([0.0] * 4)
        speed = None
        for _ in range(1000):
            before = world.state().velocity[2]
            world.step()
            if pb.getContactPoints(world.body, world.floor, physicsClientId=world.client):
                speed = -before
                break
    assert speed == pytest.approx(PAPER_DROP_SPEED_M_S, rel=0.01)


def test_drag_torques_yaw_the_body_as_the_spin_convention_says(spec):
    with World(spec, variant="rigid") as world:
        hover = hover_command(world)[0]
        # Speed up the counter-clockwise rotors (spin +1): their drag yaws the body clockwise.
        u = [hover * (1.2 if s > 0 else 0.8) for s in world.rotors.model.spin]
        world.command(u)
        for _ in range(300):
            world.step()
        assert world.state().rates_body[2] < -0.1


def test_thrust_moments_roll_the_body_the_right_way(spec):
    with World(spec, variant="rigid") as world:
        hover = hover_command(world)[0]
        world.command([hover * 1.1, hover * 1.1, hover * 0.9, hover * 0.9])  # front rotors harder
        for _ in range(200):
            world.step()
        # More thrust in front (+x) pitches the nose up: negative rate about body y.
        assert world.state().rates_body[1] < -0.1


def test_net_wrench_on_the_base_equals_thrust_on_the_sliding_arms(spec):
    """Apply the rotor forces to the four rotor links instead; the motion must be the same."""
    q = [0.006, 0.0, 0.009, 0.0]
    urdf = ET.parse(REPO / "urdf" / "arq.urdf").getroot()
    rotor_offsets = [tuple(map(float, urdf.find(f"joint[@name='rotor_{i}_frame']/origin").get("xyz").split()))
                     for i in range(1, 5)]
    runs = []
    for per_link in (False, True):
        with World(spec, start_position=(0, 0, 2.0)) as world:
            c, b = world.client, world.body
            for j, qi in zip(world.arm_joints, q):
                pb.resetJointState(b, j, qi, physicsClientId=c)
                pb.setJointMotorControl2(b, j, pb.POSITION_CONTROL, targetPosition=qi, force=1e4,
                                         positionGain=1.0, physicsClientId=c)
            world.compression, world.compression_active = q, True
            hover = hover_command(world)[0]
            world.command([hover * 1.15, hover * 0.95, hover * 1.05, hover * 0.9])
            for _ in range(300):
                world.rotors.step()
                if per_link:
                    # World frame at each rotor frame's origin. (PyBullet's LINK_FRAME on a child
                    # link disagrees with this and with the base wrench, by about 2 % here.)
                    rows = world.state().rotation_rows
                    for i, t in enumerate(world.rotors.thrusts()):
                        link = world._links[f"arm_{i + 1}"]
                        frame_pos, frame_orn = pb.getLinkState(b, link, computeForwardKinematics=True,
                                                               physicsClientId=c)[4:6]
                        at, _ = pb.multiplyTransforms(frame_pos, frame_orn, rotor_offsets[i], (0, 0, 0, 1))
                        pb.applyExternalForce(b, link, (rows[0][2] * t, rows[1][2] * t, rows[2][2] * t), at,
                                              pb.WORLD_FRAME, physicsClientId=c)
                    yaw = sum(world.rotors.drag_torques())
                    pb.applyExternalTorque(b, -1, (rows[0][2] * yaw, rows[1][2] * yaw, rows[2][2] * yaw),
                                           pb.WORLD_FRAME, physicsClientId=c)
                else:
                    world._apply_rotor_wrench()
                pb.stepSimulation(physicsClientId=c)
            s = world.state()
            runs.append((s.position, s.quaternion_wxyz))
    (p0, q0), (p1, q1) = runs
    assert max(abs(a - b) for a, b in zip(p0, p1)) < 1e-6
    assert max(abs(a - b) for a, b in zip(q0, q1)) < 1e-6
    assert math.hypot(p0[0], p0[1]) > 0.01  # it did move


def test_same_commands_give_bit_identical_states(spec):
    def run():
        with World(spec) as world:
            hover = hover_command(world)[0]
            out = []
            for k in range(500):
                world.command([hover * (1 + 0.1 * math.sin(0.01 * k + i)) for i in range(4)])
                world.step()
                out.append(world.state())
            return out

    assert run() == run()


def test_a_world_on_a_reused_client_steps_as_on_a_fresh_one(spec):
    """Worlds give their emptied client to the next world of the process (arq_bench.physics.client)."""
    from arq_bench.physics import client as client_mod
    from arq_bench.physics.world import Obstacle, obstacle_urdf
    from arq_bench.workspace import packaged

    def run():
        wall = (Obstacle(obstacle_urdf(packaged().urdf_dir, "wall.urdf"), (0.24, 0.0, 0.0)),)
        with World(spec, obstacles=wall) as world:  # drifts into the wall: contact, arm model, sub-steps
            hover = hover_command(world)[0]
            out = []
            for _ in range(800):
                world.command([hover * 0.98, hover * 1.02, hover * 1.02, hover * 0.98])
                world.step()
                out.append((world.state(), world.arms.compression))
            return world.client, out

    while client_mod._IDLE:  # start from a fresh client
        pb.disconnect(client_mod._IDLE.pop())
    c1, fresh = run()
    c2, reused = run()
    assert c2 == c1  # the second world did reuse the first one's client
    assert fresh == reused
    assert max(q for _, comp in fresh for q in comp) > 5e-6  # an arm was pushed off its stop: the arm model ran


def test_rotor_model_thrust_cap_matches_the_world(spec):
    with World(spec, variant="rigid") as world:
        assert world.rotors.model == RotorModel.from_spec(spec)
        assert world.mass_kg == pytest.approx(1.444, abs=0.002)


def test_preload_holds_the_arms_at_full_length_through_a_2g_manoeuvre(spec):
    """Thrust at the cap (2 g) with a hard roll: the arms feel the body's angular acceleration
    and rate along their axes, and must not move."""
    with World(spec, start_position=(0, 0, 5.0)) as world:
        worst = fastest = 0.0
        for k in range(600):
            world.command([1.0, 0.6, 0.6, 1.0] if k < 150 else [1.0, 1.0, 1.0, 1.0])
            world.step()
            q = pb.getJointStates(world.body, world.arm_joints, physicsClientId=world.client)
            worst = max(worst, max(abs(s[0]) for s in q))
            fastest = max(fastest, max(abs(r) for r in world.state().rates_body))
    assert fastest > 5.0  # rad/s: it really manoeuvred
    assert worst < 1e-4


@pytest.mark.parametrize("obstacle, position", [("wall.urdf", (0.35, 0.0, 0.0)), ("pole.urdf", (0.5, 0.0, 0.0)),
                                                ("ladder.urdf", (0.6, 0.0, 0.0))])
def test_flying_into_an_obstacle_compresses_an_arm(spec, obstacle, position):
    from arq_bench.physics.world import Obstacle, obstacle_urdf
    from arq_bench.workspace import packaged

    urdf = obstacle_urdf(packaged().urdf_dir, obstacle)
    with World(spec, obstacles=(Obstacle(urdf, position, yaw=0.0 if obstacle != "ladder.urdf" else math.pi),),
               start_position=(0, 0, 1.0), start_yaw=math.radians(45)) as world:
        pb.resetBaseVelocity(world.body, (2.0, 0, 0), (0, 0, 0), physicsClientId=world.client)
        world.command(hover_command(world))
        worst = 0.0
        for _ in range(300):
            world.step()
            worst = max(worst, max(world.arms.compression))
    assert worst > 0.002, f"no arm compressed against the {obstacle}"
    # The speculative inner stop can be overrun for one sub-step by a sudden contact (the push
    # it predicts with is one sub-step old): measured 0.6 mm at 2 m/s, see docs/physics.md.
    assert worst <= spec.geometry.stroke_m + 0.0007


def test_mass_properties_as_loaded_match_the_model(spec):
    """What the controller is given (from the loaded URDF) equals the CAD model's numbers."""
    import numpy as np

    from arq_bench.model.assembly import FRAME_MASS_KG, vehicle_mass_properties

    for variant in ("compliant", "rigid"):
        model = vehicle_mass_properties(spec, variant)
        with World(spec, variant=variant, start_yaw=0.7) as world:
            mass, inertia = world.mass_properties()
        # The world steps the robot without its 12 massless frame markers (1e-6 kg each).
        assert mass == pytest.approx(model.mass - 12 * FRAME_MASS_KG, abs=1e-7)  # URDF keeps 9 digits
        np.testing.assert_allclose(inertia, model.inertia_matrix, rtol=1e-4, atol=1e-8)


def test_the_general_rotor_wrench_equals_the_aligned_one(spec):
    """The branch for a base whose inertial frame PyBullet turned away from the body frame,
    run on the aligned robot, must give the same motion as the aligned branch."""
    runs = []
    for general in (False, True):
        with World(spec, start_position=(0, 0, 2.0)) as world:
            world._inertial_is_body = not general
            hover = hover_command(world)[0]
            world.command([hover * 1.15, hover * 0.95, hover * 1.05, hover * 0.9])
            for _ in range(300):
                world.step()
            s = world.state()
            runs.append((s.position, s.quaternion_wxyz))
    (p0, q0), (p1, q1) = runs
    assert max(abs(a - b) for a, b in zip(p0, p1)) < 1e-6
    assert max(abs(a - b) for a, b in zip(q0, q1)) < 1e-6


# -- fidelity: rotor drag and the wall's friction ----------------------------------------------------

def test_rotor_drag_is_minus_k_omega_v_in_the_rotor_plane_at_each_rotor():
    """Against the formula, summed rotor by rotor, the moment by numpy's cross product."""
    import numpy as np

    drag = effects_off({"fidelity.rotor_drag": True})
    with World(drag, start_position=(0, 0, 1.0), start_yaw=0.4) as world:
        pb.resetBaseVelocity(world.body, (2.0, -1.0, 0.5), (0, 0, 0), physicsClientId=world.client)
        state = world.state()
        world.set_rotor_drag(state)
        force, moment = world.rotor_drag
        r = np.array(state.rotation_rows)
        v_body = r.T @ np.array(state.velocity)
        v_plane = np.array([v_body[0], v_body[1], 0.0])
        k = drag.rotors.drag_coefficient_kg_rad
        forces = [-k * w * v_plane for w in world.rotors.omega]
        np.testing.assert_allclose(force, sum(forces), rtol=1e-12)
        np.testing.assert_allclose(moment, sum(np.cross(p, f) for p, f in zip(world._rotor_p, forces)),
                                   rtol=1e-12, atol=1e-15)
        assert moment[1] < 0.0  # moving forward, the drag above the centre of mass pitches the nose up


def test_without_the_switch_there_is_no_rotor_drag(spec):
    with World(spec, start_position=(0, 0, 1.0)) as world:
        world.set_rotor_drag(world.state())
        assert world.rotor_drag is None


def test_rotor_drag_slows_a_level_vehicle_as_exp_minus_d_t():
    """Level, hover thrust, moving along x: v(t) = v0 exp(-D t), D = k_d sum(omega) / m (over 60 ms,
    before the drag's own pitching moment tilts the thrust by more than a few mrad)."""
    drag = effects_off({"fidelity.rotor_drag": True})
    with World(drag, variant="rigid", start_position=(0, 0, 1.0)) as world:
        world.command(hover_command(world))
        pb.resetBaseVelocity(world.body, (3.0, 0.0, 0.0), (0, 0, 0), physicsClientId=world.client)
        d = drag.rotors.drag_coefficient_kg_rad * sum(world.rotors.omega) / world.mass_kg
        for _ in range(60):
            world.set_rotor_drag(world.state())
            world.step()
        v = world.state().velocity[0]
    assert 3.0 - v == pytest.approx(3.0 * (1 - math.exp(-d * 0.06)), rel=0.03)


@pytest.mark.parametrize("obstacle", ["floor.urdf", "wall.urdf", "pole.urdf", "ladder.urdf", "hitter.urdf"])
def test_the_friction_between_a_cage_and_an_obstacle_is_the_specs(spec, obstacle):
    """Bullet multiplies the two bodies' frictions; the obstacles carry 1, so the cage's is the pair's."""
    from arq_bench.physics.world import Obstacle, obstacle_urdf
    from arq_bench.workspace import packaged

    urdf = obstacle_urdf(packaged().urdf_dir, obstacle)
    with World(spec, obstacles=(Obstacle(urdf, (2.0, 0.0, 0.0)),), floor=False) as world:
        assert world.cage_friction(world.obstacles[0]) == pytest.approx(spec.contact.friction)
