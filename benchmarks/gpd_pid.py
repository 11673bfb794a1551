"""gym-pybullet-drones' standard example, timed: run with *its* Python, not arq-bench's.

``benchmarks/bench_rigs.py`` starts this script in a subprocess with the interpreter of a
separate environment that has gym-pybullet-drones installed (it imports nothing of arq-bench).
It flies the library's ``examples/pid.py`` as that example does (``CtrlAviary`` with
``DSLPIDControl``, one Crazyflie 2.x on the example's circular waypoint trajectory, the example's
obstacles, ``Physics.PYB``), without the GUI, the logger, the plots or the real-time sync, at the
physics and control rates given, for the flight length given, and prints one JSON line: the wall
time of the whole run (the environment's creation and reset included, as an arq-bench trial's
set-up is), the simulated seconds and the rates.

    <gpd-python> benchmarks/gpd_pid.py --physics-hz 1000 --control-hz 50 --duration-s 11
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
from gym_pybullet_drones.control.DSLPIDControl import DSLPIDControl
from gym_pybullet_drones.envs.CtrlAviary import CtrlAviary
from gym_pybullet_drones.utils.enums import DroneModel, Physics


def fly(physics_hz: int, control_hz: int, duration_s: float) -> dict:
    """One flight of the example (one drone); the wall time of all of it."""
    t0 = time.perf_counter()
    h, r = 0.1, 0.3  # (the example's first drone)
    init_xyz = np.array([[r * np.cos(np.pi / 2), r * np.sin(np.pi / 2) - r, h]])
    init_rpy = np.array([[0.0, 0.0, 0.0]])
    n_wp = control_hz * 10
    target = np.zeros((n_wp, 3))
    for i in range(n_wp):
        target[i, :] = (r * np.cos((i / n_wp) * (2 * np.pi) + np.pi / 2) + init_xyz[0, 0],
                        r * np.sin((i / n_wp) * (2 * np.pi) + np.pi / 2) - r + init_xyz[0, 1], 0)
    wp = 0
    env = CtrlAviary(drone_model=DroneModel("cf2x"), num_drones=1, initial_xyzs=init_xyz, initial_rpys=init_rpy,
                     physics=Physics("pyb"), neighbourhood_radius=10, pyb_freq=physics_hz, ctrl_freq=control_hz,
                     gui=False, record=False, obstacles=True, user_debug_gui=False)
    ctrl = DSLPIDControl(drone_model=DroneModel("cf2x"))
    action = np.zeros((1, 4))
    ticks = int(duration_s * env.CTRL_FREQ)
    for _ in range(ticks):
        obs, _, _, _, _ = env.step(action)
        action[0, :], _, _ = ctrl.computeControlFromState(control_timestep=env.CTRL_TIMESTEP, state=obs[0],
                                                          target_pos=np.hstack([target[wp, 0:2], init_xyz[0, 2]]),
                                                          target_rpy=init_rpy[0, :])
        wp = wp + 1 if wp < n_wp - 1 else 0
    z = float(obs[0][2])
    env.close()
    wall = time.perf_counter() - t0
    return {"wall_s": wall, "simulated_s": ticks / control_hz, "physics_hz": physics_hz, "control_hz": control_hz,
            "final_z_m": z}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--physics-hz", type=int, default=1000)
    ap.add_argument("--control-hz", type=int, default=50)
    ap.add_argument("--duration-s", type=float, default=11.0)
    ap.add_argument("--rounds", type=int, default=1, help="flights; the best is printed")
    args = ap.parse_args()
    best = min((fly(args.physics_hz, args.control_hz, args.duration_s) for _ in range(args.rounds)),
               key=lambda r: r["wall_s"])
    print(json.dumps(best))


if __name__ == "__main__":
    main()
