"""Closed-loop flight on an ideal rigid body integrated here (numpy RK4 at 1 kHz, no PyBullet).

The plant: ẋ = v, m v̇ = -m g e3 + R (0, 0, ΣT_i), q̇ = ½ q ⊗ (0, Ω), J Ω̇ = M - Ω × JΩ with M
summed from each rotor's position and spin (written out here, independently of the mixer),
and a first-order motor lag of 20 ms on every rotor thrust. Mass properties: the stand-in
1.419 kg and J = diag(0.0095, 0.0095, 0.017) kg m² (the URDF model will supply the real ones).
The attitude path runs at its real rates: set-points at rates.setpoint_hz (50 Hz), inner loop
at rates.inner_loop_hz; the full-moment path runs at the inner-loop rate.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from arq_bench.onboard import (
    AttitudeRateController,
    GeometricController,
    Mixer,
    Odometry,
    TrackingReference,
    default_params,
)

PARAMS = default_params()
MASS = 1.419
J = np.diag([0.0095, 0.0095, 0.017])
J_INV = np.linalg.inv(J)
G = 9.81
MOTOR_TAU = 0.020
PHYSICS_HZ = PARAMS.rates.physics_hz
ARM_ANGLES = np.radians([-45.0, 45.0, 135.0, -135.0])
MOTOR_RADIUS = 0.380 / 2 - 0.0635
ROTOR_POS = np.array(
    [[MOTOR_RADIUS * math.cos(a), MOTOR_RADIUS * math.sin(a), 0.02] for a in ARM_ANGLES]
)
SPIN = np.array([1.0, -1.0, 1.0, -1.0])
C_F = 0.010


def quat_to_rot(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def derivative(s: np.ndarray, cmd: np.ndarray) -> np.ndarray:
    """State s = [p(3), v(3), q(4, wxyz), Ω(3), T(4)]."""
    v, q, om, thrust = s[3:6], s[6:10], s[10:13], s[13:17]
    r = quat_to_rot(q)
    force = r @ np.array([0.0, 0.0, thrust.sum()])
    moment = np.zeros(3)
    for i in range(4):
        moment += np.cross(ROTOR_POS[i], [0.0, 0.0, thrust[i]])
        moment[2] += -SPIN[i] * C_F * thrust[i]  # CCW rotor twists the body CW
    w, x, y, z = q
    p_, q_, r_ = om
    qdot = 0.5 * np.array([
        -x * p_ - y * q_ - z * r_,
        w * p_ + y * r_ - z * q_,
        w * q_ - x * r_ + z * p_,
        w * r_ + x * q_ - y * p_,
    ])
    out = np.empty(17)
    out[0:3] = v
    out[3:6] = force / MASS - np.array([0.0, 0.0, G])
    out[6:10] = qdot
    out[10:13] = J_INV @ (moment - np.cross(om, J @ om))
    out[13:17] = (cmd - thrust) / MOTOR_TAU
    return out


def rk4(s: np.ndarray, cmd: np.ndarray, dt: float) -> np.ndarray:
    k1 = derivative(s, cmd)
    k2 = derivative(s + 0.5 * dt * k1, cmd)
    k3 = derivative(s + 0.5 * dt * k2, cmd)
    k4 = derivative(s + dt * k3, cmd)
    s = s + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    s[6:10] /= np.linalg.norm(s[6:10])
    return s


def odometry(t: float, s: np.ndarray) -> Odometry:
    return Odometry(t, tuple(s[0:3]), tuple(s[3:6]), tuple(s[6:10]), tuple(s[10:13]))


def fly(mode: str, reference, s0: np.ndarray, seconds: float):
    """Fly for ``seconds``; returns times and states sampled at every physics step."""
    ctrl = GeometricController(PARAMS)
    mixer = Mixer(PARAMS.vehicle)
    inner = AttitudeRateController(PARAMS, mixer)
    dt = 1.0 / PHYSICS_HZ
    sp_every = round(PHYSICS_HZ / PARAMS.rates.setpoint_hz)
    inner_every = round(PHYSICS_HZ / PARAMS.rates.inner_loop_hz)
    n = round(seconds * PHYSICS_HZ)
    s = s0.copy()
    cmd = s0[13:17].copy()
    times, states = np.empty(n + 1), np.empty((n + 1, 17))
    times[0], states[0] = 0.0, s
    for k in range(n):
        t = k * dt
        if mode == "attitude":
            if k % sp_every == 0:
                inner.set_attitude_setpoint(ctrl.attitude_setpoint(odometry(t, s), reference(t)))
            if k % inner_every == 0:
                cmd = np.array(inner.update(t, tuple(s[6:10]), tuple(s[10:13])).thrust_n)
        else:
            if k % inner_every == 0:
                cmd = np.array(mixer.mix(ctrl.wrench(odometry(t, s), reference(t))).thrust_n)
        s = rk4(s, cmd, dt)
        times[k + 1], states[k + 1] = (k + 1) * dt, s
    return times, states


def initial_state(position, velocity=(0.0, 0.0, 0.0), roll_rad=0.0) -> np.ndarray:
    s = np.zeros(17)
    s[0:3] = position
    s[3:6] = velocity
    s[6:10] = [math.cos(roll_rad / 2), math.sin(roll_rad / 2), 0.0, 0.0]
    s[13:17] = MASS * G / 4
    return s


def hover_at(p):
    return lambda t: TrackingReference(t, p)


def attitude_error_norm(q: np.ndarray, yaw_d: float = 0.0) -> float:
    """|e_R| against a level attitude at yaw_d: computed here from the rotation matrices."""
    r = quat_to_rot(q)
    c, s = math.cos(yaw_d), math.sin(yaw_d)
    rd = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    e = 0.5 * (rd.T @ r - r.T @ rd)
    return float(np.linalg.norm([e[2, 1], e[0, 2], e[1, 0]]))


@pytest.mark.parametrize("mode", ["attitude", "moment"])
def test_errors_converge_from_one_metre_offset_and_thirty_degree_tilt(mode):
    target = (0.0, 0.0, 1.0)
    start = initial_state((1.0, 0.0, 1.0), roll_rad=math.radians(30))
    t, s = fly(mode, hover_at(target), start, 8.0)
    e_x = np.linalg.norm(s[:, 0:3] - target, axis=1)
    e_v = np.linalg.norm(s[:, 3:6], axis=1)
    e_r = np.array([attitude_error_norm(q) for q in s[:, 6:10]])
    assert e_x[0] == pytest.approx(1.0)
    assert e_r[0] == pytest.approx(math.sin(math.radians(30)))
    # Position errors shrink: the error envelope after 4 s is a small fraction of the start.
    assert np.max(e_x[t >= 4.0]) < 0.05
    assert e_x[-1] < 0.005 and e_v[-1] < 0.005 and e_r[-1] < 1e-3
    assert np.max(e_x[t >= 6.0]) < np.max(e_x[(t >= 2.0) & (t < 4.0)])
    # Never fell towards the floor on the way.
    assert np.min(s[:, 2]) > 0.5


@pytest.mark.parametrize("mode", ["attitude", "moment"])
def test_hovers_in_place(mode):
    target = (0.3, -0.2, 1.5)
    _, s = fly(mode, hover_at(target), initial_state(target), 5.0)
    assert np.max(np.linalg.norm(s[:, 0:3] - target, axis=1)) < 1e-3
    assert np.max(np.abs(s[:, 10:13])) < 1e-3


def figure_eight(t: float) -> TrackingReference:
    """x = A sin ωt, y = (A/2) sin 2ωt at 1 m height; A = 1 m, period 6 s."""
    a, w = 1.0, 2.0 * math.pi / 6.0
    s1, c1, s2, c2 = math.sin(w * t), math.cos(w * t), math.sin(2 * w * t), math.cos(2 * w * t)
    b = a / 2
    return TrackingReference(
        t,
        (a * s1, b * s2, 1.0),
        (a * w * c1, 2 * b * w * c2, 0.0),
        (-a * w**2 * s1, -4 * b * w**2 * s2, 0.0),
        (-a * w**3 * c1, -8 * b * w**3 * c2, 0.0),
        (a * w**4 * s1, 16 * b * w**4 * s2, 0.0),
    )


# Bounds on the figure-eight tracking error (reference: peak acceleration 2.2 m/s², peak jerk
# 4.6 m/s³ on y at 2ω = 2.09 rad/s).
# * full-moment path: Lee's law with feedforward Ω_d, Ω̇_d; only the 20 ms motor lag and the
#   2 ms control period stand between it and perfect tracking: 2 cm.
# * attitude path: the thrust direction reaches the vehicle through a 50 Hz hold (10 ms on
#   average) and PX4's attitude loop (time constant 1/MC_ROLL_P = 0.154 s), about 0.16 s of
#   lag; at 4.6 m/s³ that is a 0.75 m/s² acceleration error, which the position loop turns
#   into 0.75 / |k_x/m - (2ω)² + i 2ω k_v/m| = 0.75 / 9.7 ≈ 8 cm. Bound: 10 cm. This is the
#   architecture of the real ARQ (attitude set-points only), not a defect of the controller.
@pytest.mark.parametrize("mode, bound_m", [("attitude", 0.10), ("moment", 0.02)])
def test_tracks_a_figure_eight(mode, bound_m):
    ref0 = figure_eight(0.0)
    t, s = fly(mode, figure_eight, initial_state(ref0.position, ref0.velocity), 12.0)
    want = np.array([figure_eight(ti).position for ti in t])
    err = np.linalg.norm(s[:, 0:3] - want, axis=1)
    assert np.max(err[t >= 1.0]) < bound_m
    # The error does not grow: the second loop is no worse than the first.
    first, second = err[(t >= 1.0) & (t < 6.0)], err[t >= 7.0]
    assert np.max(second) <= np.max(first) * 1.05


def test_hall_pulse_in_hover_flies_the_recovery_and_hovers_at_the_target():
    """The whole stack at its rates: Hall at 200 Hz, odometry at 100 Hz, set-points at 50 Hz."""
    from arq_bench.onboard import HallCollisionDetector, HallSample, Mode, RecoverySupervisor
    from arq_bench.onboard.supervisor import HoverReference

    start = (0.0, 0.0, 1.0)
    detector = HallCollisionDetector.from_params(PARAMS)
    sup = RecoverySupervisor(PARAMS, HoverReference(start), detector)
    ctrl = GeometricController(PARAMS)
    inner = AttitudeRateController(PARAMS)
    dt = 1.0 / PHYSICS_HZ
    s = initial_state(start)
    cmd = s[13:17].copy()
    pulse = {200 + j: v for j, v in enumerate([0.2, 0.5, 0.6, 0.4, 0.1])}  # arm 1, from t = 1 s
    for k in range(round(6.0 * PHYSICS_HZ)):
        t = k * dt
        if k % 10 == 0:  # 100 Hz mocap
            sup.on_odometry(odometry(t, s))
        if k % 5 == 0:  # 200 Hz Hall
            d1 = pulse.get(k // 5, 0.0)
            sup.on_sensor(HallSample(t, (d1, 0.0, 0.0, 0.0)))
        if k % 20 == 0:
            inner.set_attitude_setpoint(ctrl.attitude_setpoint(odometry(t, s), sup.reference(t)))
        if k % 2 == 0:
            cmd = np.array(inner.update(t, tuple(s[6:10]), tuple(s[10:13])).thrust_n)
        s = rk4(s, cmd, dt)
    assert [m for _, m in sup.transitions][1:] == [Mode.CONTACT, Mode.RECOVERY, Mode.HOVER]
    assert sup.events[0].t_detect == pytest.approx(1.0 + (2 + 5) * 0.005)
    a = ARM_ANGLES[0]
    target = (-0.6 * math.cos(a), -0.6 * math.sin(a), 1.0)  # opposite arm 1, same height
    assert sup.target == pytest.approx(target, abs=1e-6)
    assert np.linalg.norm(s[0:3] - target) < 0.01 and np.linalg.norm(s[3:6]) < 0.01
