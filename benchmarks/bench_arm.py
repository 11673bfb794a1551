"""Cost of the compliant-arm model per 1 ms physics step (µs), in one run.

    PYTHONPATH=. python benchmarks/bench_arm.py [steps]

Rows: bare ``pb.stepSimulation`` of urdf/arq.urdf free-floating (as loaded: default velocity
motors, URDF joint limits active on the outer stop; and as the arm model configures it:
motors off, PyBullet's limits out of the way, no PyBullet damping); the same with the arm
model, arms at rest (with and without the world's 4 rotor forces per step); one arm pushed
and oscillating off its stop (spec spring: sub-stepped); and the worst corner of the spring
range on a 20 g arm. Also the bare step and the model at rest without the fixed frame links
(rotor_i, magnet_i, hall_i), as the world loads the robot.
Fastest of 7 runs (the last row: 1/50 of the steps).
"""

from __future__ import annotations

import math
import statistics
import sys
import time
from pathlib import Path

from arq_bench.model.frames import fixed_frames
from arq_bench.physics.arm import CompliantArms
from arq_bench.physics.client import connect, load_urdf, pb
from arq_bench.physics.world import load_without_frames
from arq_bench.spec import load_spec
from arq_bench.spec.schema import Springs

URDF = Path(__file__).resolve().parents[1] / "urdf" / "arq.urdf"
DT = 1e-3


def prismatic(body: int, cid: int) -> list[int]:
    return [j for j in range(pb.getNumJoints(body, physicsClientId=cid))
            if pb.getJointInfo(body, j, physicsClientId=cid)[2] == pb.JOINT_PRISMATIC]


def timed(setup, steps: int, reps: int = 7) -> tuple[float, float]:
    """Fastest of the runs (µs per world step: the least disturbed by other processes on a
    shared machine) and mean sub-steps per world step."""
    per, subs = [], []
    for _ in range(reps):
        with connect() as cid:
            step = setup(cid)
            for _ in range(200):  # warm up, let transients pass
                step()
            n = 0
            t0 = time.perf_counter()
            for _ in range(steps):
                n += step() or 1
            per.append((time.perf_counter() - t0) / steps * 1e6)
            subs.append(n / steps)
    return min(per), statistics.mean(subs)


def bare_as_loaded(cid):
    load_urdf(URDF, cid)
    pb.setGravity(0, 0, -9.81, physicsClientId=cid)
    pb.setTimeStep(DT, physicsClientId=cid)
    return lambda: pb.stepSimulation(physicsClientId=cid)


def _configured(cid, without_frames: bool):
    """The robot as the arm model configures it; ``without_frames``: as the world loads it,
    without the 12 massless frame-marker links (not URDF_MERGE_FIXED_LINKS, which in
    PyBullet 3.2.7 drops the merged links' inertial offsets)."""
    if without_frames:
        body = load_without_frames(URDF, set(fixed_frames(URDF)), cid, (0.0, 0.0, 1.0), 0.0)
    else:
        body = load_urdf(URDF, cid)
    spec = load_spec()
    arms = CompliantArms(cid, body, prismatic(body, cid), spec.springs, spec.geometry.stroke_m, DT)
    pb.setGravity(0, 0, -9.81, physicsClientId=cid)
    pb.setTimeStep(DT, physicsClientId=cid)
    return arms


def bare_configured(cid, without_frames: bool = False):
    _configured(cid, without_frames)
    return lambda: pb.stepSimulation(physicsClientId=cid)


def model_without_frames(cid):
    return _configured(cid, True).step


def model(cid, rotor_forces=False, push=False, springs=None, mass=None):
    body = load_urdf(URDF, cid)
    joints = prismatic(body, cid)
    spec = load_spec()
    if mass is not None:
        pb.changeDynamics(body, joints[0], mass=mass, physicsClientId=cid)
    arms = CompliantArms(cid, body, joints, springs or spec.springs, spec.geometry.stroke_m, DT)
    pb.setGravity(0, 0, -9.81, physicsClientId=cid)
    total = sum(pb.getDynamicsInfo(body, j, physicsClientId=cid)[0]
                for j in range(-1, pb.getNumJoints(body, physicsClientId=cid)))
    thrust = (0.0, 0.0, 9.81 * total / 4)
    rotors = [j + 1 for j in joints]
    clock = [0.0]
    axis = (-1.0, 0.0, 0.0)  # compression, in arm 1's URDF link frame

    def apply(h):
        if rotor_forces:
            for r in rotors:
                pb.applyExternalForce(body, r, thrust, (0, 0, 0), pb.LINK_FRAME,
                                      physicsClientId=cid)
        if push:  # 10 N ± 8 N at 20 Hz pushing arm 1 in: off its stop, oscillating
            clock[0] += h
            f = 10.0 + 8.0 * math.sin(2 * math.pi * 20 * clock[0])
            orn = pb.getLinkState(body, joints[0], physicsClientId=cid)[5]
            r = pb.getMatrixFromQuaternion(orn)
            w = tuple(f * (r[3 * i] * axis[0]) for i in range(3))
            pos = pb.getLinkState(body, joints[0], physicsClientId=cid)[0]
            pb.applyExternalForce(body, joints[0], w, pos, pb.WORLD_FRAME, physicsClientId=cid)

    if not (rotor_forces or push):
        return arms.step
    return lambda: arms.step(apply)


def main() -> None:
    steps = int(sys.argv[1]) if len(sys.argv) > 1 else 3000
    rows = [
        ("bare stepSimulation, as loaded (URDF limits active)", bare_as_loaded),
        ("bare stepSimulation, motors off, limits widened", bare_configured),
        ("arm model, 4 arms at rest", model),
        ("bare, without the frame markers (4 links instead of 16)", lambda c: bare_configured(c, True)),
        ("arm model at rest, without the frame markers", model_without_frames),
        ("arm model, at rest, + 4 rotor forces per step", lambda c: model(c, rotor_forces=True)),
        ("arm model, arm 1 pushed and oscillating (spec spring)",
         lambda c: model(c, push=True)),
        ("arm model, arm 1 oscillating, k=50 kN/m c=300 m=20 g",
         lambda c: model(c, push=True, springs=Springs(50000.0, 300.0, 4.0, 400.0),
                         mass=0.02)),
    ]
    print(f"{'case':58s} {'µs/step':>9s} {'sub-steps':>9s}  (1 ms steps, fastest of 7 runs)")
    for i, (name, setup) in enumerate(rows):
        us, n = timed(setup, steps if i < len(rows) - 1 else max(20, steps // 50))
        print(f"{name:58s} {us:9.1f} {n:9.2f}")


if __name__ == "__main__":
    main()
