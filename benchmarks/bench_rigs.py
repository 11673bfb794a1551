"""Rig speed: the one-arm wall trial per simulated second, the bare engine, gym-pybullet-drones,
and campaign throughput, measured in one run.

What it compares (each figure is labelled so in the output):

* **full trial**: ``run_trial`` of ``testbench/wall_one_arm.toml`` at its nominal conditions
  (no speed, yaw or offset variation), seed 0, with the warm start off (``trials.warm_start =
  false``: the hover and the whole run-up are flown), no early stop (``stop_when_decided=False``:
  all of ``trials.duration_s`` = 11 s is stepped) and every ``[fidelity]`` effect of the packaged
  spec on (the benchmark checks that they are); logging off (``record=False``), set-up included.
  Wall time over the simulated seconds actually stepped, and per trial.
* **campaign trial**: the same scenario as a campaign flies it: warm start (as the scenario
  file says) and stopped as soon as its outcome is settled; wall time over the seconds it really
  simulated (``summary.end_time_s``), and per trial.
* **bare engine**: ``pb.stepSimulation`` of the full trial's world (the articulated vehicle
  hovering, its weight cancelled by one force a step as the rotors' wrench is applied, the arms
  held by their joint motors, the wall and the floor), nothing else in Python, per simulated second.
* **gym-pybullet-drones** (utiasDSL/gym-pybullet-drones, its ``examples/pid.py``: ``CtrlAviary``
  + ``DSLPIDControl``, one Crazyflie, ``Physics.PYB``, the example's obstacles, no GUI, no
  logger), at our physics rate (1000 Hz) and 50 Hz control (its control rate nearest our 50 Hz
  set-point), for the full trial's flight length (11 s), environment creation included, run by
  ``benchmarks/gpd_pid.py`` in a subprocess with the Python of an environment that has it
  installed: ``--gpd-python PATH`` or the environment variable ``ARQ_BENCH_GPD_PYTHON``. Without
  one the benchmark says so and prints its own figures. Its targets: the full trial at most 25 ms
  per simulated second and at most 0.5 times gym-pybullet-drones.
* **campaign throughput** (``--trials``, 0 to skip): trials per second of a campaign of one-arm
  wall trials with 1 and 2 workers (process start included) and the ratio (target >= 1.8).

The trials, the bare engine and gym-pybullet-drones are timed in ``--rounds`` alternate rounds
(this machine is shared and its speed drifts over minutes: alternating lets every figure see the
same machine), the campaigns in three; each figure is the best of its rounds.

    python benchmarks/bench_rigs.py [--rounds 5] [--trials 12] [--gpd-python /work/gpd-venv/bin/python]

Measured 2026-12-23 (2 cores shared with two other sessions' work, load average 1.8-2.7; best of three
alternate rounds; ms per simulated second; this script run against each package in turn, twice):

                        261fa1b (main, before)      68ec333 (this speed pass)
  full trial            47.7-49.6 (0.52-0.55 s)     43.1-47.4 (0.47-0.52 s)
  campaign trial        57.1-59.0 (0.25-0.26 s)     49.8-73.5 (0.22-0.32 s; the 73.5 in a slow phase:
                                                    the bare engine at 16.3 in that run)
  bare engine           11.0-12.1                   11.1-16.3
  gym-pybullet-drones, 1000 Hz physics, 50 Hz control, 11 s: 146-164
      full trial / it:  0.30-0.32                   0.29-0.30 (target <= 0.5)
  gym-pybullet-drones at its defaults (240 Hz, 48 Hz), for reference: 92-97
      full trial / it:  0.51-0.52                   0.47-0.49

The full trial's 25 ms target is not reached on this machine: what remains is PyBullet's calls
(two state reads an inner-loop tick, each copying a 30 kB state record) and the plain-float
arithmetic of the sensors, estimators and onboard stack at their rates (docs/physics.md, "Speed").
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import arq_bench
from arq_bench.campaign import Engine, ResultStore
from arq_bench.physics.client import pb
from arq_bench.physics.world import GRAVITY, World
from arq_bench.rigs.run import Prototype, ScenarioCampaign
from arq_bench.rigs.scenario import load_scenario
from arq_bench.rigs.trial import make_rig, run_trial
from arq_bench.spec import load_spec
from arq_bench.workspace import packaged

NOMINAL = {"variation.speed_rel": 0.0, "variation.yaw_deg": 0.0, "variation.lateral_m": 0.0}
FULL = {**NOMINAL, "trials.warm_start": False}
GPD_SCRIPT = Path(__file__).with_name("gpd_pid.py")
GPD_PHYSICS_HZ, GPD_CONTROL_HZ = 1000, 50
GPD_DEFAULT_HZ = (240, 48)
"""gym-pybullet-drones' own default rates (its examples' ``pyb_freq``, ``ctrl_freq``), timed for reference."""


def timed_trial(scenario, stop: bool) -> tuple[float, float]:
    """Wall time of one trial and the seconds it simulated."""
    t0 = time.perf_counter()
    r = run_trial(scenario, 0, record=False, stop_when_decided=stop)
    return time.perf_counter() - t0, r.summary.end_time_s


def bare_engine(scenario, spec, steps: int) -> float:
    """Wall time of ``steps`` bare engine steps of the full trial's world."""
    rig = make_rig(scenario, 0, spec, None)
    with World(spec, obstacles=tuple(rig.obstacles), start_position=rig.start, start_yaw=rig.yaw) as world:
        c, b = world.client, world.body
        world.arms._hold()
        weight = (0.0, 0.0, world.mass_kg * GRAVITY)
        t0 = time.perf_counter()
        for _ in range(steps):  # (the client by position, as the step loop passes it)
            pb.applyExternalForce(b, -1, weight, (0.0, 0.0, 0.0), pb.LINK_FRAME, c)
            pb.stepSimulation(c)
        wall = time.perf_counter() - t0
        assert pb.getBasePositionAndOrientation(b, physicsClientId=c)[0][2] > 0.5  # still in the air
    return wall


def gpd_flight(python: str, duration_s: float, physics_hz: int = GPD_PHYSICS_HZ,
               control_hz: int = GPD_CONTROL_HZ) -> dict:
    """One flight of gym-pybullet-drones' example in its own interpreter (its timing, its JSON)."""
    out = subprocess.run([python, str(GPD_SCRIPT), "--physics-hz", str(physics_hz), "--control-hz",
                          str(control_hz), "--duration-s", repr(duration_s)],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def throughput(workers: int, n: int) -> float:
    scenario = load_scenario("wall_one_arm")
    with tempfile.TemporaryDirectory() as tmp:
        with ResultStore(Path(tmp) / "bench.sqlite") as store:
            t0 = time.perf_counter()
            with Engine(workers, progress=False) as engine:
                ScenarioCampaign.of(scenario, {}, Prototype.of(packaged()), n, name="bench").run(store, engine)
            return n / (time.perf_counter() - t0)


def _commit() -> str:
    """The commit of the arq_bench measured (the one imported), marked when its tree has changes."""
    where = str(Path(arq_bench.__file__).parent)
    try:
        out = subprocess.run(["git", "-C", where, "rev-parse", "--short", "HEAD"],
                             capture_output=True, text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", where, "status", "--porcelain", "--", "."],
                               capture_output=True, text=True).stdout.strip()
        return out + (" + uncommitted changes" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def _gpd_usable(python: str | None) -> str | None:
    """Why gym-pybullet-drones cannot be run, or None."""
    if not python:
        return "no --gpd-python and no ARQ_BENCH_GPD_PYTHON"
    try:
        subprocess.run([python, "-c", "import gym_pybullet_drones"], capture_output=True, check=True)
    except (OSError, subprocess.CalledProcessError):
        return f"{python} cannot import gym_pybullet_drones"
    return None


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=5, help="alternate rounds of the trials, engine and baseline")
    ap.add_argument("--trials", type=int, default=12, help="trials per throughput measurement (0: skip)")
    ap.add_argument("--gpd-python", default=os.environ.get("ARQ_BENCH_GPD_PYTHON"),
                    help="a Python with gym-pybullet-drones installed (default: $ARQ_BENCH_GPD_PYTHON)")
    args = ap.parse_args()
    with open("/proc/loadavg") if Path("/proc/loadavg").exists() else open(os.devnull) as f:
        load = " ".join(f.read().split()[:3]) or "unknown"
    print(f"measured at {_commit()} (load average {load}), best of {args.rounds} alternate rounds")
    spec = load_spec()
    effects = {f.name: getattr(spec.fidelity, f.name) for f in dataclasses.fields(spec.fidelity)}
    assert all(effects.values()), f"an effect of [fidelity] is off: {effects}"
    full, campaign = load_scenario("wall_one_arm", FULL), load_scenario("wall_one_arm", NOMINAL)
    steps = int(round(full.trials.duration_s / (1.0 / spec.rates.physics_hz)))
    why_not = _gpd_usable(args.gpd_python)
    run_trial(campaign, 0, record=False)  # (first-use costs: imports, the frame-less URDF copy)
    best = {"full": math.inf, "campaign": math.inf, "bare": math.inf, "gpd": math.inf, "gpd_default": math.inf}
    simulated = {}
    for _ in range(args.rounds):
        wall, simulated["full"] = timed_trial(full, stop=False)
        best["full"] = min(best["full"], wall)
        wall, simulated["campaign"] = timed_trial(campaign, stop=True)
        best["campaign"] = min(best["campaign"], wall)
        best["bare"] = min(best["bare"], bare_engine(full, spec, steps))
        if why_not is None:
            g = gpd_flight(args.gpd_python, simulated["full"])
            best["gpd"], simulated["gpd"] = min(best["gpd"], g["wall_s"]), g["simulated_s"]
            g = gpd_flight(args.gpd_python, simulated["full"], *GPD_DEFAULT_HZ)
            best["gpd_default"], simulated["gpd_default"] = min(best["gpd_default"], g["wall_s"]), g["simulated_s"]
    per_s = {k: best[k] / simulated.get(k, steps / spec.rates.physics_hz) * 1e3 for k in best if best[k] < math.inf}
    print(f"full trial (one-arm wall, nominal, no warm start, no early stop, every [fidelity] effect on, set-up "
          f"included): {per_s['full']:.1f} ms per simulated second ({simulated['full']:.1f} s simulated, "
          f"{best['full']:.2f} s per trial; target <= 25)")
    print(f"campaign trial (the same with the scenario's warm start, stopped when decided): {per_s['campaign']:.1f} "
          f"ms per simulated second ({simulated['campaign']:.2f} s simulated, {best['campaign']:.2f} s per trial)")
    print(f"bare engine (pb.stepSimulation of the full trial's world, vehicle hovering, arms held, nothing else): "
          f"{per_s['bare']:.1f} ms per simulated second (full trial / bare engine: "
          f"{per_s['full'] / per_s['bare']:.1f} x)")
    if why_not is None:
        print(f"gym-pybullet-drones (examples/pid.py: CtrlAviary + DSLPIDControl, one drone, {GPD_PHYSICS_HZ} Hz "
              f"physics, {GPD_CONTROL_HZ} Hz control, {simulated['gpd']:.1f} s flight, set-up included): "
              f"{per_s['gpd']:.1f} ms per simulated second (full trial / gym-pybullet-drones: "
              f"{per_s['full'] / per_s['gpd']:.2f}; target <= 0.5)")
        print(f"gym-pybullet-drones at its own default rates ({GPD_DEFAULT_HZ[0]} Hz physics, {GPD_DEFAULT_HZ[1]} Hz "
              f"control; not our physics rate, for reference): {per_s['gpd_default']:.1f} ms per simulated second "
              f"(full trial / it: {per_s['full'] / per_s['gpd_default']:.2f})")
    else:
        print(f"gym-pybullet-drones: not available ({why_not}); not compared")
    sys.stdout.flush()
    if args.trials <= 0:
        return
    # Interleaved, best of three each: this machine's speed drifts by tens of per cent over
    # minutes, which one measurement of each would take for a scaling effect.
    one = two = 0.0
    for _ in range(3):
        one = max(one, throughput(1, args.trials))
        two = max(two, throughput(2, args.trials))
    print(f"campaign of {args.trials} one-arm wall trials (campaign trials): 1 worker {one:.2f} trials/s, 2 workers "
          f"{two:.2f} trials/s, ratio {two / one:.2f} (target >= 1.8)")


if __name__ == "__main__":
    main()
