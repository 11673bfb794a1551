"""Free flight as one rigid body (arq_bench/physics/free_flight.py) against the articulated body
it stands in for: the same mass properties, the same motion, and the hand-back before contact."""

from __future__ import annotations

import math

import numpy as np
import pytest

from arq_bench.physics.world import GRAVITY, World
from arq_bench.rigs.scenario import load_scenario
from arq_bench.rigs.trial import run_trial
from arq_bench.spec import load_spec


@pytest.fixture(scope="module")
def spec():
    return load_spec()


def test_the_rigid_body_has_the_vehicles_mass_and_inertia(spec):
    """Against the CAD model's own sum over its parts (arq_bench.model.assembly), not the world's."""
    from arq_bench.model.assembly import FRAME_MASS_KG, vehicle_mass_properties

    model = vehicle_mass_properties(spec)
    with World(spec, free_flight=True) as world:
        ff = world._ff
        assert ff.mass_kg == pytest.approx(model.mass - 12 * FRAME_MASS_KG, abs=1e-7)  # frame markers left out
        assert sorted(ff.principal_inertia) == pytest.approx(sorted(np.linalg.eigvalsh(model.inertia_matrix)),
                                                             rel=1e-4)


def _fly(spec, free: bool, general: bool = False):
    """1.5 s of hover with a roll, pitch and yaw manoeuvre, states read at the inner-loop rate.
    ``general``: the rotor wrench through the branch for a base inertial frame turned away from
    the body frame (every shipped URDF has them aligned)."""
    with World(spec, start_position=(0.0, 0.0, 2.0), free_flight=free) as world:
        if general:
            world._inertial_is_body = False
        hover = world.mass_kg * GRAVITY / 4 / world.rotors.model.thrust_cap_n
        free_steps = 0
        for k in range(1500):
            if k % 2 == 0:
                world.advance_clearance(world.state())  # the clearance gate from the read, as the step loop does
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


def test_the_general_wrench_branch_moves_the_rigid_body_alike(spec):
    aligned, _ = _fly(spec, free=True)
    general, n_free = _fly(spec, free=True, general=True)
    assert n_free > 1400
    # The same wrench by other products: they part by rounding only (measured 1.4e-8 after 1.5 s).
    assert math.dist(aligned.position, general.position) < 1e-7
    assert max(abs(a - b) for a, b in zip(aligned.quaternion_wxyz, general.quaternion_wxyz)) < 1e-7


def test_the_vehicle_is_handed_back_before_it_touches_the_wall(monkeypatch):
    """The rigid body has no collision shape: a hand-back too late would fly through the wall.
    Against a reference with no clearance check at all (every step asks PyBullet for contacts).
    On the base model: the [fidelity] effects feed the two runs' rounding-level differences back
    through the controller (every effect on: 1.4e-6 s apart at contact; rotor drag alone, which
    reads the velocity of a base whose held arms move by micrometres in the articulated run,
    2.6e-7 s, and 0.16 % on a compression 0.2 mm short of the stop)."""
    from specfiles import effects_off

    from arq_bench.physics import world as world_mod

    spec = effects_off()

    scenario = load_scenario("wall_one_arm", {"variation.speed_rel": 0.0, "variation.yaw_deg": 0.0,
                                              "variation.lateral_m": 0.0, "trials.duration_s": 7.5})
    worlds = []
    original = world_mod.World.__init__

    def keep(self, *args, **kwargs):
        original(self, *args, **kwargs)
        worlds.append(self)

    monkeypatch.setattr(world_mod.World, "__init__", keep)
    free = run_trial(scenario, 0, spec=spec, record=False).summary
    assert worlds[-1].free_steps > 3000  # the approach flew as one rigid body
    monkeypatch.setattr(world_mod.World, "_update_clearance", lambda self, pos, vel: None)  # never clear
    art = run_trial(scenario, 0, spec=spec, record=False).summary
    assert worlds[-1].free_steps == 0
    assert free.contact_time_s == pytest.approx(art.contact_time_s, abs=1e-6)  # (the same step; its depth to 1 µm)
    assert free.contact_speed_m_s == pytest.approx(art.contact_speed_m_s, rel=1e-5)
    assert free.max_compression_m[0] == pytest.approx(art.max_compression_m[0], rel=1e-3)
    assert free.intensity == pytest.approx(art.intensity, abs=0.01)
