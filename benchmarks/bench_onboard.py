"""Microseconds per call of the onboard hot path, against a naive numpy version of the same maths.

Run: ``PYTHONPATH=. python benchmarks/bench_onboard.py``. Prints µs per call of

* the geometric controller producing an attitude set-point, the PX4-style inner loop (attitude
  P, rate PID, mixer), and their sum;
* the full-moment path (controller wrench + mixer);
* the Hall detector per sample;

each beside a naive implementation written the common way (small numpy arrays, ``np.cross``,
scipy ``Rotation``), timed in the same run on the same inputs.
"""

from __future__ import annotations

import math
import sys
import timeit
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from arq_bench.onboard import (  # noqa: E402
    AttitudeRateController,
    GeometricController,
    HallCollisionDetector,
    HallSample,
    Mixer,
    Odometry,
    TrackingReference,
    default_params,
)

PARAMS = default_params()
C = PARAMS.control
V = PARAMS.vehicle
ODOM = Odometry(0.0, (0.1, -0.05, 1.02), (0.3, 0.1, -0.05),
                (math.cos(0.1), math.sin(0.1) * 0.6, math.sin(0.1) * 0.8, 0.0), (0.2, -0.1, 0.05))
REF = TrackingReference(0.0, (0.0, 0.0, 1.0), (0.5, 0.0, 0.0), (0.2, 0.1, 0.0), (0.1, 0.0, 0.0),
                        (0.0, 0.05, 0.0), 0.1, 0.0, 0.0)


# ---- naive numpy baseline (the same maths, written with arrays) ----------------------------
class NaiveLee:
    def __init__(self):
        self.m, self.g = V.mass_kg, V.gravity_m_s2
        self.J = np.array(V.inertia_kg_m2).reshape(3, 3)
        self.kx, self.kv = np.array(C.k_x), np.array(C.k_v)
        self.kr, self.kw = np.array(C.k_r), np.array(C.k_omega)
        self.fmax = 4 * V.thrust_cap_per_rotor_n

    def compute(self, odom, ref):
        w, x, y, z = odom.quaternion
        r = Rotation.from_quat([x, y, z, w]).as_matrix()
        e_x = np.array(odom.position) - np.array(ref.position)
        e_v = np.array(odom.velocity) - np.array(ref.velocity)
        fd = -self.kx * e_x - self.kv * e_v + self.m * (np.array(ref.acceleration) + [0, 0, self.g])
        b3 = fd / np.linalg.norm(fd)
        b1c = np.array([math.cos(ref.yaw), math.sin(ref.yaw), 0.0])
        b2 = np.cross(b3, b1c)
        b2 /= np.linalg.norm(b2)
        rd = np.column_stack([np.cross(b2, b3), b2, b3])
        f = float(np.clip(fd @ r[:, 2], 0.0, self.fmax))
        e = 0.5 * (rd.T @ r - r.T @ rd)
        e_r = np.array([e[2, 1], e[0, 2], e[1, 0]])
        om = np.array(odom.body_rates)
        e_w = om
        moment = -self.kr * e_r - self.kw * e_w + np.cross(om, self.J @ om)
        q = Rotation.from_matrix(rd).as_quat()
        return f, np.array([q[3], q[0], q[1], q[2]]), moment


class NaiveInner:
    def __init__(self, mixer: Mixer):
        self.att_p = np.array(C.attitude_p)
        self.kp, self.ki, self.kd = np.array(C.rate_p), np.array(C.rate_i), np.array(C.rate_d)
        self.integ = np.zeros(3)
        self.prev = None
        self.acc = np.zeros(3)
        self.dt = 1.0 / PARAMS.rates.inner_loop_hz
        self.scale = np.array(mixer.normalized_torque_scale_n_m)
        self.binv = np.linalg.inv(mixer.matrix)
        self.cap = V.thrust_cap_per_rotor_n
        self.fmax = mixer.max_collective_n

    def update(self, q, rates, q_d, thrust):
        rot = Rotation.from_quat([q[1], q[2], q[3], q[0]])
        rot_d = Rotation.from_quat([q_d[1], q_d[2], q_d[3], q_d[0]])
        err = (rot.inv() * rot_d).as_rotvec()
        rate_sp = np.clip(err * self.att_p, -np.array(C.max_rate_rad_s), np.array(C.max_rate_rad_s))
        rates = np.array(rates)
        if self.prev is not None:
            self.acc += 0.3 * ((rates - self.prev) / self.dt - self.acc)
        self.prev = rates
        e = rate_sp - rates
        u = np.clip(self.kp * e + self.integ - self.kd * self.acc, -1, 1)
        self.integ = np.clip(self.integ + self.ki * e * self.dt, -0.3, 0.3)
        wrench = np.concatenate([[thrust * self.fmax], u * self.scale])
        return np.clip(self.binv @ wrench, 0.0, self.cap)


def naive_characterize(d, cos_a, sin_a):
    d = np.nan_to_num(np.clip(np.asarray(d), 0.0, 1.0))
    dx, dy = float(np.sum(d * cos_a)), float(np.sum(d * sin_a))
    return math.hypot(dx, dy), math.atan2(dy, dx)


def per_call_us(fn, number: int) -> float:
    best = min(timeit.repeat(fn, number=number, repeat=5))
    return best / number * 1e6


def main() -> None:
    ctrl = GeometricController(PARAMS)
    mixer = Mixer(V)
    inner = AttitudeRateController(PARAMS, mixer)
    sp = ctrl.attitude_setpoint(ODOM, REF)
    inner.set_attitude_setpoint(sp)
    det = HallCollisionDetector.from_params(PARAMS)
    sample = HallSample(0.0, (0.02, 0.01, 0.0, 0.03))

    naive_ctrl = NaiveLee()
    naive_inner = NaiveInner(mixer)
    cos_a, sin_a = np.cos(PARAMS.arm_angles_rad), np.sin(PARAMS.arm_angles_rad)
    q, rates = ODOM.quaternion, ODOM.body_rates

    n = 20000
    rows = [
        ("controller -> attitude set-point", lambda: ctrl.attitude_setpoint(ODOM, REF),
         lambda: naive_ctrl.compute(ODOM, REF)),
        ("inner loop: attitude P + rate PID + mixer", lambda: inner.update(0.0, q, rates),
         lambda: naive_inner.update(q, rates, sp.quaternion, sp.thrust)),
        ("full-moment path: controller wrench + mixer",
         lambda: mixer.mix(ctrl.wrench(ODOM, REF)),
         lambda: naive_inner.binv @ np.concatenate([[1.0], naive_ctrl.compute(ODOM, REF)[2]])),
        ("Hall detector, per sample", lambda: det.update(sample),
         lambda: naive_characterize(sample.d, cos_a, sin_a)),
    ]
    print(f"{'per call (µs, best of 5)':<48}{'onboard':>10}{'naive numpy':>14}")
    results = {}
    for name, fast, naive in rows:
        a, b = per_call_us(fast, n), per_call_us(naive, n)
        results[name] = (a, b)
        print(f"{name:<48}{a:>10.1f}{b:>14.1f}")
    a = sum(results[k][0] for k in list(results)[:2])
    b = sum(results[k][1] for k in list(results)[:2])
    print(f"{'controller + attitude loop + mixer (sum)':<48}{a:>10.1f}{b:>14.1f}")
    # A 1 kHz tick of the attitude path runs the controller every 20th tick, the inner loop
    # every 2nd: the average cost per physics tick.
    per_tick = results[rows[0][0]][0] / 20 + results[rows[1][0]][0] / 2
    print(f"average onboard cost per 1 kHz physics tick (attitude path): {per_tick:.1f} µs")


if __name__ == "__main__":
    main()
