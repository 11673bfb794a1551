"""Physics speed: the vehicle with all forces and sensors against the bare engine.

Prints, for urdf/arq.urdf at the spec's physics rate on one core:
  bare      pb.stepSimulation of the same URDF with nothing applied (the engine's own limit)
  world     World.step(): rotors, net rotor wrench, compliant arms
  sim       Simulation.step(): the world plus IMU, Hall, mocap, attitude estimate and an
            open-loop flight software at their rates (free flight, hovering)
as wall time per simulated second and as steps per second, and the ratios to bare.
Targets (issue 3): the vehicle alone at least a third of the bare rate; with every sensor,
under 20 ms per simulated second. Timings are the best of five (the machine is shared).

    python benchmarks/bench_physics.py [--seconds 5]
"""

from __future__ import annotations

import argparse
import time

from arq_bench.physics.client import pb
from arq_bench.physics.sim import Simulation
from arq_bench.physics.world import GRAVITY, World
from arq_bench.spec import load_spec


class Hover:
    def __init__(self, u):
        self.u = [u] * 4

    def on_imu(self, s): pass

    def on_hall(self, r): pass

    def on_mocap(self, s): pass

    def setpoint_tick(self, t): pass

    def inner_loop_tick(self, t, q, w):
        return self.u


def measure(fn, steps: int, repeats: int = 5) -> float:
    """Best of ``repeats`` timings of ``steps`` calls (the machine is shared: the minimum is the
    figure least disturbed by other work)."""
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(steps):
            fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=1.0, help="simulated seconds per timing (best of 5)")
    args = ap.parse_args()
    spec = load_spec()
    rows = []
    with World(spec, start_position=(0, 0, 50.0)) as world:
        steps = int(args.seconds / world.dt)
        c = world.client
        bare = measure(lambda: pb.stepSimulation(c), steps)
    with World(spec, start_position=(0, 0, 50.0)) as world:
        world.command([world.mass_kg * GRAVITY / 4 / world.rotors.model.thrust_cap_n] * 4)
        w = measure(world.step, steps)
    with World(spec, start_position=(0, 0, 50.0)) as world:
        sim = Simulation.for_spec(world, Hover(world.mass_kg * GRAVITY / 4 / world.rotors.model.thrust_cap_n))
        s = measure(sim.step, steps)
    for name, wall in (("bare", bare), ("world", w), ("sim", s)):
        rows.append((name, wall / args.seconds * 1e3, steps / wall))
    print(f"{'':6s} {'ms per sim s':>13s} {'steps/s':>10s}   ({steps} steps at {1 / world.dt:.0f} Hz)")
    for name, ms, sps in rows:
        print(f"{name:6s} {ms:13.2f} {sps:10.0f}")
    print(f"vehicle alone (world) / bare rate: {rows[1][2] / rows[0][2]:.2f} (target >= 0.33); "
          f"with every sensor (sim): {rows[2][1]:.1f} ms per simulated second (target < 20), "
          f"{rows[2][2] / rows[0][2]:.2f} of the bare rate")


if __name__ == "__main__":
    main()
