"""A contact the engine cannot resolve is not a measurement.

PyBullet pushes a point of the vehicle that is inside a box out through the box's nearest face.
Once the point is deeper than half the box's thickness, the nearest face is the far one: the cage
is pushed on through the obstacle, or wedged in it, and the trial would record whatever follows
(on the 0.1 m wall the bench had, a cage 5 cm into it at 5 m/s stayed there: "stuck", the robot
pressed on the wall for the rest of the trial). Such a trial raises (outcome ``error``, its reason
named), and the wall is deep enough that a cage's soft contact never gets there."""

from __future__ import annotations

import shutil

import pytest

from arq_bench.model.obstacles import WALL_THICKNESS_M, wall_urdf
from arq_bench.physics.world import Obstacle
from arq_bench.rigs.outcome import Outcome
from arq_bench.rigs.probes import TunnelledError
from arq_bench.rigs.scenario import load_scenario
from arq_bench.rigs.trial import run_trial
from arq_bench.spec import load_spec
from arq_bench.uncertainty import Draw

FAST = {"conditions.speed_m_s": 5.0}
STRONG_CAGE = {"contact.cage_strength_factor": 20.0}
"""A cage that does not break at 5 m/s (the paper ARQ's breaks at about 410 N against 300): the
trial then runs on into the contact it cannot resolve."""


def test_a_cage_driven_deeper_than_half_the_wall_raises_and_the_deep_wall_recovers_it(paper_workspace):
    ws = paper_workspace
    spec = load_spec(ws / "cad" / "arq.toml")
    scenario = load_scenario("wall_one_arm", FAST)
    draw = Draw(spec, STRONG_CAGE)
    # The wall the bench had, in a folder of its own (PyBullet keeps a file it loaded by its path).
    thin = ws / "urdf_thin"
    shutil.copytree(ws / "urdf", thin)
    (thin / "obstacles" / "wall.urdf").write_text(wall_urdf(thickness_m=0.1))
    for seed in (3, 4):
        with pytest.raises(TunnelledError, match=r"mm into obstacle body .* pushes it on through"):
            run_trial(scenario, seed, spec=spec, record=False, draw=draw, urdf_dir=thin)
        deep = run_trial(scenario, seed, spec=spec, record=False, draw=draw).summary
        assert deep.outcome == Outcome.RECOVERED  # (on the wall as it is)
    # At the paper's speed the cage stays well within either wall: the same trial on both.
    slow = load_scenario("wall_one_arm")
    a = run_trial(slow, 3, spec=spec, record=False, urdf_dir=thin).summary
    b = run_trial(slow, 3, spec=spec, record=False).summary
    assert a.outcome == b.outcome == Outcome.RECOVERED
    assert a.full_stop_after_contact_s == pytest.approx(b.full_stop_after_contact_s, rel=1e-9)
    assert a.peak_cage_force_n == pytest.approx(b.peak_cage_force_n, rel=1e-9)


def test_a_normal_turned_at_a_slabs_edge_is_not_a_tunnel_but_one_towards_its_far_side_is():
    """The numbers of two contacts the bench met with the wall (thin axis x, centre at x = 3.5 for the
    1 m wall): a fallen robot against its foot (the normal turned 94 degrees from the robot's centre
    by the edge) and a cage 57 mm into the 0.1 m wall (its normal along +x, to the far side)."""
    from arq_bench.physics.contacts import Contact
    from arq_bench.rigs.probes import _check_resolved

    wall = ((1.0, 0.0, 0.0), (3.5, 0.0, 1.5))
    thin_wall = ((1.0, 0.0, 0.0), (3.05, 0.0, 1.5))
    ceiling = ((0.0, 0.0, 1.0), (0.0, 0.0, 2.5))

    def contact(q, normal):
        return Contact(1, 0, -1, q, q, normal, -0.0003, 0.0, (0.0, 0.0, 0.0))

    _check_resolved(contact((3.0, -0.019, 0.001), (-0.978, 0.0, -0.211)), (2.96, -0.028, 0.283), wall, 3.243)
    _check_resolved(contact((3.0, -0.019, 0.3), (-0.3, 0.0, -0.954)), (2.99, -0.028, 0.31), wall, 3.0)
    _check_resolved(contact((3.0, 0.04, 1.09), (-1.0, 0.0, 0.0)), (2.75, 0.05, 1.11), thin_wall, 1.64)
    _check_resolved(contact((0.0, 0.0, 2.47), (0.0, 0.0, -1.0)), (0.0, 0.0, 2.2), ceiling, 1.0)
    with pytest.raises(TunnelledError, match="pushes it on through"):
        _check_resolved(contact((3.05, 0.04, 1.09), (1.0, 0.0, 0.0)), (2.75, 0.05, 1.11), thin_wall, 1.64)
    with pytest.raises(TunnelledError, match="pushes it on through"):
        _check_resolved(contact((0.0, 0.0, 2.49), (0.0, 0.0, 1.0)), (0.0, 0.0, 2.2), ceiling, 1.0)


def test_only_the_fixed_boxes_wider_and_taller_than_the_vehicle_are_slabs(paper_workspace):
    """The wall and the ceiling's plate are slabs (the thin axis found in the box's frame); the pole,
    the hitter and the ladder's rails and treads are not."""
    from arq_bench.physics.world import World
    from arq_bench.rigs.kinds.ceiling import plate_urdf

    spec = load_spec(paper_workspace / "cad" / "arq.toml")
    obstacles = paper_workspace / "urdf" / "obstacles"
    plate = paper_workspace / "plate.urdf"
    plate.write_text(plate_urdf())
    placed = [Obstacle(str(obstacles / "wall.urdf"), (3.0, 0.0, 0.0)), Obstacle(str(plate), (0.0, 0.0, 2.5)),
              Obstacle(str(obstacles / "pole.urdf"), (-3.0, 0.0, 0.0)),
              Obstacle(str(obstacles / "ladder.urdf"), (0.0, 3.0, 0.0)),
              Obstacle(str(obstacles / "hitter.urdf"), (0.0, -3.0, 1.0), fixed=False)]
    world = World(spec, obstacles=placed, urdf_dir=paper_workspace / "urdf")
    try:
        wall, ceiling, pole, ladder, hitter = world.obstacles
        axis, centre = world.slab(wall)
        assert axis == pytest.approx((1.0, 0.0, 0.0))
        assert centre == pytest.approx((3.0 + WALL_THICKNESS_M / 2, 0.0, 1.5))
        axis, _ = world.slab(ceiling)
        assert [abs(a) for a in axis] == pytest.approx([0.0, 0.0, 1.0])
        for body in (pole, hitter):
            assert world.slab(body) is None
        assert all(world.slab(ladder, link) is None for link in range(-1, 12))  # (root, 2 rails, 5 treads)
    finally:
        world.close()
