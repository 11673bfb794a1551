"""Free flight as one rigid body (arq_bench/physics/free_flight.py) against the articulated body
it stands in for: the same mass properties, the same motion, and the hand-back before contact."""

from __future__ import annotations

import math

import numpy as np
import pytest

from arq_bench.physics.world import World
from arq_bench.rigs.scenario import load_scenario
from arq_bench.rigs.trial import run_trial
from arq_bench.spec import load_spec


@pytest.fixture(scope="module")
def spec():
    return load_spec()


def test_the_rigid_body_has_the_vehicles_mass_and_inertia(spec):
    with World(spec, free_flight=True) as world:
        mass, inertia = world.mass_properties()
        ff = world._ff
        assert ff.mass_kg == pytest.approx(mass, rel=1e-12)
        assert sorted(ff.principal_inertia) == pytest.approx(sorted(np.linalg.eigvalsh(inertia)), rel=1e-9)


def _fly(spec, free: bool):
    """1.5 s of hover with a roll, pitch and yaw manoeuvre, states read at the inner-loop rate."""
    with World(spec, start_position=(0.0, 0.0, 2.0), free_flight=free) as world:
        hover = world.mass_kg * 9.80665 / 4 / world.rotors.model.thrust_cap_n
        free_steps = 0
        for k in range(1500):
            if k % 2 == 0:
                world.state()  # the clearance check rides on the state reads, as in the step loop
                s = 0.01 * math.sin(0.004 * k)
                world.command([hover * (1 + s), hover * (1 - 0.5 * s), hover * (1 + 0.3 * s), hover * (1 - s)])
            world.step()
            free_steps += world.free
        return world.state(), free_steps


def test_free_flight_moves_as_the_articulated_body_held_on_its_stops(spec):
    art, n_art = _fly(spec, free=False)
    rig, n_free = _fly(spec, free=True)
    assert n_art == 0 and n_free > 1400  # the rigid body flew nearly all of it
    # Measured: 1.6e-5 m apart after 0.5 m of flight tilting to 10 deg (the articulated body's arms,
    # held by joint motors that hold a velocity, give by up to 0.3 µm; the two integrate the same
    # motion in different coordinates). 0.1 mm is far below any figure the rigs report.
    assert math.dist(art.position, rig.position) < 1e-4
    assert math.dist(art.velocity, rig.velocity) < 2e-4
    assert max(abs(a - b) for a, b in zip(art.quaternion_wxyz, rig.quaternion_wxyz)) < 1e-4
    assert math.dist(art.rates_body, rig.rates_body) < 1e-3
    assert math.dist(art.position, (0.0, 0.0, 2.0)) > 0.3  # it did move, and turn
    assert art.rotation_rows[2][2] < math.cos(math.radians(5.0))


def test_the_vehicle_is_handed_back_before_it_touches_the_wall():
    """The rigid body has no collision shape: a hand-back too late would fly through the wall."""
    scenario = load_scenario("wall_one_arm", {"variation.speed_rel": 0.0, "variation.yaw_deg": 0.0,
                                              "variation.lateral_m": 0.0, "trials.duration_s": 5.0})
    free = run_trial(scenario, 0, record=False).summary
    art = run_trial(scenario, 0, record=False, on_step=lambda world: None).summary  # never free
    assert free.contact_time_s == art.contact_time_s
    assert free.contact_speed_m_s == pytest.approx(art.contact_speed_m_s, rel=1e-5)
    assert free.max_compression_m[0] == pytest.approx(art.max_compression_m[0], rel=1e-3)
    assert free.intensity == pytest.approx(art.intensity, abs=0.01)
