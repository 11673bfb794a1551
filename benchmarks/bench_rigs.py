"""Rig speed: a closed-loop wall trial against the bare engine, and campaign throughput.

Prints, in one run:
  * wall time per simulated second of the one-arm wall trial (onboard stack in the loop,
    sensors, contacts, logging off; set-up included) against bare ``pb.stepSimulation`` of the
    same world with the vehicle hovering, arms held (target: the trial under 30 ms per
    simulated second on one core);
  * trials per second of a campaign of one-arm wall trials (of the scenario's duration) with 1
    and 2 workers, and the ratio (target: 2 workers at least 1.8 times 1); the times include
    starting the worker processes. The trial and the bare engine are timed in five alternate
    rounds, the campaigns in three; each figure is the best of its rounds.

    python benchmarks/bench_rigs.py [--trials 12]
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path

from arq_bench.campaign import Engine, ResultStore
from arq_bench.physics.client import pb
from arq_bench.physics.world import GRAVITY, Obstacle, World, obstacle_urdf
from arq_bench.rigs.run import Prototype, ScenarioCampaign
from arq_bench.rigs.scenario import load_scenario
from arq_bench.rigs.trial import run_trial
from arq_bench.spec import load_spec
from arq_bench.workspace import packaged

NOMINAL = {"variation.speed_rel": 0.0, "variation.yaw_deg": 0.0, "variation.lateral_m": 0.0}


def trial_cost(rounds: int = 5) -> tuple[float, float]:
    """Best wall time per simulated second of the trial and of the bare engine, measured in
    alternate rounds (this machine's speed drifts over minutes: alternating lets both see the
    same machine)."""
    scenario = load_scenario("wall_one_arm", NOMINAL)
    duration = scenario.trials.duration_s
    spec = load_spec()
    run_trial(scenario, 0, record=False)  # (first-use costs: imports, the frame-less URDF copy)
    best = bare = math.inf
    with World(spec, obstacles=(Obstacle(obstacle_urdf(packaged().urdf_dir, "wall.urdf"), (3.0, 0.0, 0.0)),),
               start_position=(0, 0, 1.0)) as world:
        # The engine alone on the same world: the articulated vehicle hovering (its weight
        # cancelled by one force per step, as the rotors' wrench is applied), arms held by their
        # joint motors, nothing else in Python.
        c, b = world.client, world.body
        world.arms._hold()
        weight = (0.0, 0.0, world.mass_kg * GRAVITY)
        steps = int(duration / world.dt)
        for _ in range(rounds):
            t0 = time.perf_counter()
            run_trial(scenario, 0, record=False)
            best = min(best, time.perf_counter() - t0)
            _, orn = pb.getBasePositionAndOrientation(b, physicsClientId=c)
            pb.resetBasePositionAndOrientation(b, (0.0, 0.0, 1.0), orn, physicsClientId=c)
            pb.resetBaseVelocity(b, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), physicsClientId=c)
            t0 = time.perf_counter()
            for _ in range(steps):  # (the client by position, as the step loop passes it)
                pb.applyExternalForce(b, -1, weight, (0.0, 0.0, 0.0), pb.LINK_FRAME, c)
                pb.stepSimulation(c)
            bare = min(bare, time.perf_counter() - t0)
            assert pb.getBasePositionAndOrientation(b, physicsClientId=c)[0][2] > 0.5  # still in the air
    return best / duration * 1e3, bare / duration * 1e3


def throughput(workers: int, n: int) -> float:
    scenario = load_scenario("wall_one_arm")
    with tempfile.TemporaryDirectory() as tmp:
        with ResultStore(Path(tmp) / "bench.sqlite") as store:
            t0 = time.perf_counter()
            with Engine(workers, progress=False) as engine:
                ScenarioCampaign.of(scenario, {}, Prototype.of(packaged()), n, name="bench").run(store, engine)
            return n / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--trials", type=int, default=12, help="trials per throughput measurement")
    args = ap.parse_args()
    trial_ms, bare_ms = trial_cost()
    print(f"one-arm wall trial, closed loop: {trial_ms:.1f} ms per simulated second (target < 30); "
          f"bare engine, same world: {bare_ms:.1f} ms ({trial_ms / bare_ms:.1f} x)")
    # Interleaved, best of three each: this machine's speed drifts by tens of per cent over
    # minutes, which one measurement of each would take for a scaling effect.
    one = two = 0.0
    for _ in range(3):
        one = max(one, throughput(1, args.trials))
        two = max(two, throughput(2, args.trials))
    print(f"campaign of {args.trials} one-arm wall trials: 1 worker {one:.2f} trials/s, 2 workers {two:.2f} trials/s, "
          f"ratio {two / one:.2f} (target >= 1.8)")


if __name__ == "__main__":
    main()
