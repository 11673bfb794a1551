"""The step loop: every task at its rate, deliveries after their delays, same seed same run."""

from __future__ import annotations

import pytest
from specfiles import effects_off

from arq_bench.physics.schedule import Schedule
from arq_bench.physics.sim import Simulation
from arq_bench.physics.world import GRAVITY, World


@pytest.fixture(scope="module")
def spec():
    return effects_off()  # (the loop's own timing: the mocap delivered as it is, the base sensors)


class OpenLoopHover:
    """Flight software that records what it gets and commands the hover throttle."""

    def __init__(self, u: float):
        self.u = u
        self.log = []

    def on_imu(self, sample):
        self.log.append(("imu", sample.t_s, sample.specific_force))

    def on_hall(self, reading):
        self.log.append(("hall", reading.t_sample_s, reading.t_arrival_s, reading.counts))

    def on_mocap(self, sample):
        self.log.append(("mocap", sample.t_sample_s, sample.t_arrival_s, sample.position))

    def setpoint_tick(self, t):
        self.log.append(("setpoint", t))

    def inner_loop_tick(self, t, q, rates):
        self.log.append(("inner", t, q, rates))
        return [self.u] * 4


def run(spec, seed: int, duration: float = 1.0):
    world = World(spec)
    u = world.mass_kg * GRAVITY / 4 / world.rotors.model.thrust_cap_n
    software = OpenLoopHover(u)
    sim = Simulation.for_spec(world, software, seed=seed)
    states = []
    sim.run(duration, on_step=lambda s, st: states.append(s.world.state()))
    world.close()
    return sim, software, states


def test_every_task_runs_at_its_rate(spec):
    sim, sw, _ = run(spec, 0)
    assert dict(sim.calls) == {"imu": 500, "hall": 200, "mocap": 100, "setpoint": 50, "inner_loop": 500}


def test_a_rate_that_does_not_divide_the_physics_rate_is_refused(spec):
    import dataclasses

    from arq_bench.errors import ArqError

    # The loader refuses such a spec first (tests/test_spec_plausibility.py); the schedule keeps
    # its own guard for a spec built in code and for a physics rate of its own.
    bad = dataclasses.replace(spec, hall=dataclasses.replace(spec.hall, rate_hz=300.0))
    with pytest.raises(ArqError, match="rates: hall at 300 Hz does not divide the physics rate of 1000 Hz"):
        Schedule.from_spec(bad)
    with pytest.raises(ArqError, match="rates: imu at 500 Hz does not divide the physics rate of 1100 Hz"):
        Schedule.from_spec(spec, physics_hz=1100.0)


def test_hall_and_mocap_arrive_after_their_delays(spec):
    _, sw, _ = run(spec, 0, duration=0.2)
    halls = [e for e in sw.log if e[0] == "hall"]
    mocaps = [e for e in sw.log if e[0] == "mocap"]
    assert all(e[2] - e[1] == pytest.approx(spec.hall.uart_delay_s) for e in halls)
    assert all(e[2] - e[1] == pytest.approx(spec.odometry.mocap_latency_s) for e in mocaps)
    # Delivered in the physics step at which they arrive, not before.
    first_hall = sw.log.index(halls[0])
    assert all(e[1] >= halls[0][2] - 1e-9 for e in sw.log[first_hall:] if e[0] == "inner")


def test_same_seed_gives_an_identical_run(spec):
    _, a, sa = run(spec, 42, duration=0.3)
    _, b, sb = run(spec, 42, duration=0.3)
    assert a.log == b.log and sa == sb


def test_other_seeds_differ_only_where_noise_enters(spec):
    _, a, sa = run(spec, 1, duration=0.3)
    _, b, sb = run(spec, 2, duration=0.3)
    assert sa == sb  # open loop: the true motion does not see the sensors
    assert [e for e in a.log if e[0] == "mocap"] != [e for e in b.log if e[0] == "mocap"]
    assert [e[:2] for e in a.log] == [e[:2] for e in b.log]  # same events at the same times


class RaisesOnThirdHall(OpenLoopHover):
    """Returns an "event" from the third Hall reading it gets (as the onboard adapter returns
    the supervisor's collision event)."""

    def on_hall(self, reading):
        super().on_hall(reading)
        n = sum(1 for e in self.log if e[0] == "hall")
        return ("event", reading.t_arrival_s) if n == 3 else None


def test_a_step_returns_what_happened_in_it(spec):
    world = World(spec)
    try:
        u = world.mass_kg * GRAVITY / 4 / world.rotors.model.thrust_cap_n
        sw = RaisesOnThirdHall(u)
        sim = Simulation.for_spec(world, sw, seed=0)
        results = [sim.step() for _ in range(100)]
    finally:
        world.close()
    halls = [r.hall for r in results if r.hall is not None]
    assert [h.t_arrival_s for h in halls] == [e[2] for e in sw.log if e[0] == "hall"]  # each delivery, once
    raised = [e for r in results for e in r.events]
    assert raised == [("event", halls[2].t_arrival_s)]  # the event, in the step that raised it
    assert next(r for r in results if r.events).hall is halls[2]
    read = [r.state for r in results if r.state is not None]
    assert len(read) == 50 and all(r.contacts == () for r in results)  # the inner loop's reads; hovering clear
