"""The compliant arms against the closed-form mass-spring-damper with preload and hard stops.

The analytic case (base fixed, one slider, q(0) = 0, q̇(0) = v0 inward):
m q̈ + c q̇ + k q = -F0 while 0 < q < stroke. With x = q + F0/k the motion is the free response
of a linear oscillator from x(0) = F0/k, ẋ(0) = v0; the peak is where ẋ = 0 and the arm is
back on its stop where x = F0/k again (the stop is inelastic, so that is the settling time).
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from arq_bench.physics.arm import Q_REST, THETA, THETA_C, CompliantArms
from arq_bench.physics.client import connect, load_urdf, pb
from arq_bench.spec import load_spec
from arq_bench.spec.schema import Springs

URDF = Path(__file__).resolve().parents[2] / "urdf" / "arq.urdf"
V0 = 2.0
DT = 1e-3
TOL = 0.03


def response(k: float, c: float, m: float, f0: float, v0: float = V0):
    """x(t), ẋ(t) of m ẍ + c ẋ + k x = 0 from x(0) = F0/k, ẋ(0) = v0, and the peak time."""
    d = f0 / k
    wn = math.sqrt(k / m)
    zeta = c / (2.0 * math.sqrt(k * m))
    s = zeta * wn
    if zeta < 1.0 - 1e-9:  # underdamped
        wd = wn * math.sqrt(1.0 - zeta * zeta)
        a, b = d, (v0 + s * d) / wd

        def x(t):
            return math.exp(-s * t) * (a * math.cos(wd * t) + b * math.sin(wd * t))

        tp = math.atan2(b * wd - s * a, a * wd + s * b) / wd
    elif zeta <= 1.0 + 1e-9:  # critically damped
        a, b = d, v0 + wn * d

        def x(t):
            return (a + b * t) * math.exp(-wn * t)

        tp = v0 / (wn * b)
    else:  # overdamped
        r = wn * math.sqrt(zeta * zeta - 1.0)
        r1, r2 = -s + r, -s - r
        c1 = (v0 - r2 * d) / (r1 - r2)
        c2 = d - c1

        def x(t):
            return c1 * math.exp(r1 * t) + c2 * math.exp(r2 * t)

        tp = math.log(-c2 * r2 / (c1 * r1)) / (r1 - r2)
    return x, tp, d


def analytic_peak_and_return(k: float, c: float, m: float, f0: float, v0: float = V0):
    """Peak compression (m) and the time (s) the arm is back on its outer stop."""
    x, tp, d = response(k, c, m, f0, v0)
    lo, hi = tp, tp + 1e-4
    while x(hi) > d:  # bracket the return, then bisect (x falls monotonically to it)
        lo, hi = hi, tp + 2.0 * (hi - tp)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if x(mid) > d else (lo, mid)
    return x(tp) - d, 0.5 * (lo + hi)


def prismatic(body: int, cid: int) -> list[int]:
    return [j for j in range(pb.getNumJoints(body, physicsClientId=cid))
            if pb.getJointInfo(body, j, physicsClientId=cid)[2] == pb.JOINT_PRISMATIC]


def fixed_arm(cid: int, springs, stroke: float, m: float | None = None, v0: float | None = None):
    """The vehicle on a fixed base with the arm model; arm 1's sliding mass set to ``m`` and its
    inward speed to ``v0`` when given. Returns (body, joints, arms)."""
    body = load_urdf(URDF, cid, useFixedBase=True)
    joints = prismatic(body, cid)
    if m is not None:
        pb.changeDynamics(body, joints[0], mass=m, physicsClientId=cid)
    arms = CompliantArms(cid, body, joints, springs, stroke, dt=DT)
    if v0 is not None:
        pb.resetJointState(body, joints[0], 0.0, v0, physicsClientId=cid)
    return body, joints, arms


def simulate_hit(k: float, c: float, m: float, f0: float, v0: float = V0, stroke: float = 0.1):
    """Fixed base, arm 1 with sliding mass m hit at v0 from full length, run until well after
    the analytic return. Returns (peak, return time, final q, final q̇, resting at the end,
    per-step outputs [(compression, spring force, stop impulse) of arm 1])."""
    _, t_ret = analytic_peak_and_return(k, c, m, f0, v0) if f0 > 0 else (None, 0.05)
    with connect() as cid:
        body, joints, arms = fixed_arm(cid, Springs(k, c, f0, 400.0), stroke, m, v0)
        arms.trace = []
        outputs = []
        for _ in range(int((1.5 * t_ret + 0.02) / DT) + 1):
            arms.step()
            outputs.append((arms.compression[0], arms.spring_force[0], arms.stop_impulse[0]))
        q_end, v_end = pb.getJointState(body, joints[0], physicsClientId=cid)[:2]
        trace, rest = arms.trace, arms.all_rest
    peak = max(q[0] for _, q, _ in trace)
    t_back = None
    for (t, q, v), (_, q1, _) in zip(trace, trace[1:]):
        # On the stop is |q| <= Q_REST (the landing can leave q at +1e-20 m, not exactly 0).
        if q[0] > Q_REST and q1[0] <= Q_REST and v[0] < 0.0:
            t_back = t + q[0] / -v[0]  # the free motion crosses q = 0 within this sub-step
            break
    return peak, t_back, q_end, v_end, rest, outputs


CORNERS = [(k, c, m) for k in (300.0, 2000.0, 50000.0) for c in (0.0, 20.0, 300.0)
           for m in (0.02, 0.1, 0.2)]
F0 = load_spec().springs.preload_n


@pytest.mark.parametrize(("k", "c", "m"), CORNERS)
def test_peak_compression_matches_analytic(k, c, m):
    expected, _ = analytic_peak_and_return(k, c, m, F0)
    peak = simulate_hit(k, c, m, F0)[0]
    assert peak == pytest.approx(expected, rel=TOL)


@pytest.mark.parametrize(("k", "c", "m"), CORNERS)
def test_return_to_stop_time_matches_analytic(k, c, m):
    _, expected = analytic_peak_and_return(k, c, m, F0)
    t_back = simulate_hit(k, c, m, F0)[1]
    assert t_back is not None
    assert t_back == pytest.approx(expected, rel=TOL)


@pytest.mark.parametrize(("k", "c", "m"), CORNERS)
def test_arm_comes_to_rest_on_its_stop_without_blow_up(k, c, m):
    expected, _ = analytic_peak_and_return(k, c, m, F0)
    peak, _, q_end, v_end, rest, outputs = simulate_hit(k, c, m, F0)
    assert all(math.isfinite(f) and -1e-12 <= q <= expected * (1 + TOL) for q, f, _ in outputs)
    assert abs(q_end) < 1e-9 and abs(v_end) < 1e-6 and rest
    assert outputs[-1] == (0.0, F0, F0 * DT)  # back to the resting outputs


def test_settling_without_preload_into_the_2_percent_band():
    """No preload, overdamped: the arm creeps back; settling = last exit from 2 % of peak."""
    k, c, m = 2000.0, 60.0, 0.1  # zeta = 2.1
    x, tp, _ = response(k, c, m, 0.0)
    peak = x(tp)
    lo, hi = tp, 1.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if x(mid) > 0.02 * peak else (lo, mid)
    with connect() as cid:
        body, joints, arms = fixed_arm(cid, Springs(k, c, 0.0, 400.0), 0.1, m, V0)
        arms.trace = []
        for _ in range(int(1.5 * lo / DT)):
            arms.step()
        trace = arms.trace
    sim_peak = max(q[0] for _, q, _ in trace)
    band = 0.02 * sim_peak
    settle = next(t + (q[0] - band) / -v[0] for (t, q, v), (_, q1, _) in zip(trace, trace[1:])
                  if q[0] > band >= q1[0])
    assert sim_peak == pytest.approx(peak, rel=TOL)
    assert settle == pytest.approx(lo, rel=TOL)


def test_inner_stop_holds_and_reports_the_impact_impulse():
    """Spec spring (undamped), 12 mm stroke, hit at 6 m/s: the arm reaches minimum length at
    v_s = sqrt(v0² - ω² (x_s² - δ²)) and the inelastic stop takes m v_s."""
    spec = load_spec()
    sp, stroke, v0 = spec.springs, spec.geometry.stroke_m, 6.0
    k, f0, m = sp.stiffness_n_m, sp.preload_n, 0.1
    with connect() as cid:
        body, joints, arms = fixed_arm(cid, Springs(k, 0.0, f0, 400.0), stroke, m, v0)
        arms.trace = []
        impulses = []
        for _ in range(40):
            arms.step()
            impulses.append((arms.compression[0], arms.stop_impulse[0]))
        trace = arms.trace
    d = f0 / k
    v_s = math.sqrt(v0 ** 2 - k / m * ((stroke + d) ** 2 - d ** 2))
    assert max(q[0] for _, q, _ in trace) <= stroke + 1e-12
    assert max(q[0] for _, q, _ in trace) == pytest.approx(stroke, abs=1e-12)
    inner = sum(j for q, j in impulses if q > stroke / 2)
    assert inner > 0
    assert inner == pytest.approx(m * v_s, rel=TOL)


def free_vehicle(cid: int):
    body = load_urdf(URDF, cid)
    joints = prismatic(body, cid)
    spec = load_spec()
    arms = CompliantArms(cid, body, joints, spec.springs, spec.geometry.stroke_m, dt=DT)
    return body, joints, arms


def total_mass(body: int, cid: int) -> float:
    return sum(pb.getDynamicsInfo(body, j, physicsClientId=cid)[0]
               for j in range(-1, pb.getNumJoints(body, physicsClientId=cid)))


def test_arm_at_rest_under_preload_stays_on_its_stop_under_thrust():
    """Free vehicle, gravity, thrust on the four rotors for a 2 g climb: compression < 0.1 mm."""
    with connect() as cid:
        body, joints, arms = free_vehicle(cid)
        pb.setGravity(0, 0, -9.81, physicsClientId=cid)
        thrust = 3 * 9.81 * total_mass(body, cid) / 4
        rotors = [j + 1 for j in joints]  # rotor_i is the first child of arm_i
        assert all(pb.getJointInfo(body, r, physicsClientId=cid)[12].decode().startswith("rotor")
                   for r in rotors)

        def apply(h):
            for r in rotors:
                pb.applyExternalForce(body, r, (0, 0, thrust), (0, 0, 0), pb.LINK_FRAME,
                                      physicsClientId=cid)

        worst = 0.0
        for _ in range(300):
            arms.step(apply)
            worst = max(worst, *(abs(q) for q in arms.compression))
            worst = max(worst, *(abs(s[0]) for s in pb.getJointStates(body, joints,
                                                                     physicsClientId=cid)))
        vz = pb.getBaseVelocity(body, physicsClientId=cid)[0][2]
    assert vz == pytest.approx(2 * 9.81 * 0.3, rel=0.05)  # it did climb at 2 g
    assert worst < 1e-4


def test_push_below_preload_leaves_the_arm_on_its_stop():
    """Free vehicle accelerated at 2 g along arm 1 (the inertial push m a ≈ 1.9 N on that arm
    is below the 4 N preload): every arm stays within 0.1 mm of full length."""
    with connect() as cid:
        body, joints, arms = free_vehicle(cid)
        total = total_mass(body, cid)
        # Arm 1 points out along its URDF link frame's +x (the joint axis, -x, compresses).
        # (Not getJointInfo's frames: they are the inertial frames, which PyBullet rotates
        # to the principal axes of the arm's inertia.)
        orn = pb.getLinkState(body, joints[0], computeForwardKinematics=True,
                              physicsClientId=cid)[5]
        rot = pb.getMatrixFromQuaternion(orn)
        out = (rot[0], rot[3], rot[6])
        force = tuple(2 * 9.81 * total * u for u in out)
        com = pb.getDynamicsInfo(body, -1, physicsClientId=cid)[3]

        def apply(h):
            p = pb.getBasePositionAndOrientation(body, physicsClientId=cid)[0]
            pb.applyExternalForce(body, -1, force, (p[0] + com[0], p[1] + com[1], p[2]),
                                  pb.WORLD_FRAME, physicsClientId=cid)

        worst = 0.0
        for _ in range(200):
            arms.step(apply)
            worst = max(worst, *(abs(s[0]) for s in pb.getJointStates(body, joints,
                                                                     physicsClientId=cid)))
    assert worst < 1e-4


def test_resting_arms_take_one_step_and_report_the_preload():
    with connect() as cid:
        _, _, arms = free_vehicle(cid)
        spec = load_spec()
        steps = [arms.step() for _ in range(50)]
        outputs = (arms.compression, arms.spring_force, arms.stop_impulse)
    assert steps == [1] * 50
    assert outputs == ((0.0,) * 4, (spec.springs.preload_n,) * 4,
                       (spec.springs.preload_n * DT,) * 4)
    assert all(type(x) is float for out in outputs for x in out)


def test_rigid_vehicle_has_no_arms_and_just_steps():
    with connect() as cid:
        body = load_urdf(URDF.with_name("arq_rigid.urdf"), cid)
        arms = CompliantArms(cid, body, [], load_spec().springs, 0.012, dt=DT)
        pb.setGravity(0, 0, -9.81, physicsClientId=cid)
        for _ in range(100):
            assert arms.step() == 1
        vz = pb.getBaseVelocity(body, physicsClientId=cid)[0][2]
    assert (arms.compression, arms.spring_force, arms.stop_impulse) == ((), (), ())
    assert vz == pytest.approx(-9.81 * 0.1, rel=1e-6)


def test_substeps_are_fixed_by_the_spring_and_the_mass():
    """n = ceil(dt · max(ω_n, c/m) / 0.1) for the spec's arm, and 16 for 50 kN/m on 20 g."""
    springs = load_spec().springs
    with connect() as cid:
        _, _, arms = free_vehicle(cid)
        n_spec = arms.n_sub
        m = min(arms.m_eff)
        expected = math.ceil(DT * max(math.sqrt(springs.stiffness_n_m / m), springs.damping_n_s_m / m) / 0.1)
    with connect() as cid:
        body = load_urdf(URDF, cid, useFixedBase=True)
        joints = prismatic(body, cid)
        pb.changeDynamics(body, joints[0], mass=0.02, physicsClientId=cid)
        stiff = CompliantArms(cid, body, joints, Springs(50000.0, 0.0, 4.0, 400.0), 0.012, DT)
        n_stiff = stiff.n_sub
    assert (n_spec, n_stiff) == (expected, 16)


def test_world_forces_are_applied_once_per_substep():
    with connect() as cid:
        _, _, arms = fixed_arm(cid, load_spec().springs, 0.012, v0=V0)
        calls = []
        taken = [arms.step(calls.append) for _ in range(10)]
    assert taken[0] == arms.n_sub > 1
    assert len(calls) == sum(taken)
    assert sum(calls) == pytest.approx(10 * DT, rel=1e-12)


def test_woken_arms_substep_at_rest():
    with connect() as cid:
        _, _, arms = free_vehicle(cid)
        arms.wake(3)
        taken = [arms.step() for _ in range(5)]
    assert taken == [arms.n_sub] * 3 + [1, 1]


def test_same_inputs_give_the_same_numbers():
    run = simulate_hit
    assert run(2000.0, 20.0, 0.02, F0) == run(2000.0, 20.0, 0.02, F0)


def test_free_vehicle_hit_matches_the_joint_with_its_effective_mass():
    """Free-floating vehicle, spec springs, arm 1 hit at 2 m/s relative to the body: the
    closed form with m = m_eff = 1/(M⁻¹)_ii (body recoil and rotation included)."""
    sp = load_spec().springs
    with connect() as cid:
        body, joints, arms = free_vehicle(cid)
        m = arms.m_eff[0]
        pb.resetJointState(body, joints[0], 0.0, V0, physicsClientId=cid)
        arms.trace = []
        for _ in range(60):
            arms.step()
        trace = arms.trace
    peak, t_ret = analytic_peak_and_return(sp.stiffness_n_m, sp.damping_n_s_m, m, sp.preload_n)
    t_back = next(t + q[0] / -v[0] for (t, q, v), (_, q1, _) in zip(trace, trace[1:])
                  if q[0] > 0.0 and q1[0] <= 0.0 and v[0] < 0.0)
    assert m < 0.0972  # lighter than the slider: the body recoils
    assert max(q[0] for _, q, _ in trace) == pytest.approx(peak, rel=TOL)
    assert t_back == pytest.approx(t_ret, rel=TOL)


def test_manual_substepping_gives_the_same_numbers_as_step():
    def run(manual: bool):
        with connect() as cid:
            body, joints, arms = fixed_arm(cid, load_spec().springs, 0.012, v0=V0)
            out = []
            for _ in range(30):
                if manual:
                    n = arms.substeps()
                    pb.setTimeStep(DT / n, physicsClientId=cid)
                    for _ in range(n):
                        arms.before_step(DT / n)
                        pb.stepSimulation(physicsClientId=cid)
                    arms.end_step(n)
                else:
                    arms.step()
                out.append((arms.compression, arms.spring_force, arms.stop_impulse))
            return out

    assert run(True) == run(False)


def _presser(cid: int, body: int, joint: int, push: float):
    """apply_forces(h) pressing the arm in along its joint axis with a constant force (N), as a
    cage pressed by an obstacle pushes it."""
    axis = pb.getJointInfo(body, joint, physicsClientId=cid)[13]  # joint axis, in the link's inertial frame

    def press(h):
        orn = pb.getLinkState(body, joint, physicsClientId=cid)[1]  # (the axis is in the inertial frame)
        rows = pb.getMatrixFromQuaternion(orn)
        d = [sum(rows[3 * r + j] * axis[j] for j in range(3)) for r in range(3)]  # +q, world frame
        com = pb.getLinkState(body, joint, physicsClientId=cid)[0]
        pb.applyExternalForce(body, joint, [push * x for x in d], com, pb.WORLD_FRAME, physicsClientId=cid)

    return press


def _pushed_peak(k: float, c: float, m: float, f0: float, push: float) -> float:
    """Fixed base, arm 1 at rest on its stop, pushed in by a constant force from t = 0 (as a cage
    pressed by an obstacle pushes it): the largest compression over 0.1 s."""
    with connect() as cid:
        body, joints, arms = fixed_arm(cid, Springs(k, c, f0, 400.0), 0.1, m)
        press = _presser(cid, body, joints[0], push)
        arms.wake(10)  # the push is known to start: sub-step from the first step (as the world's wake)
        peak = 0.0
        for _ in range(int(0.1 / DT)):
            arms.step(press)
            peak = max(peak, pb.getJointState(body, joints[0], physicsClientId=cid)[0])
    return peak


@pytest.mark.parametrize(("k", "c", "m"), [(9480.0, 47.0, 0.1), (2000.0, 20.0, 0.1), (10500.0, 15.0, 0.1)])
def test_a_sustained_push_against_the_forced_closed_form(k, c, m):
    """m q'' + c q' + k q = P - F0 from rest: the peak is x_ss (1 + exp(-zeta pi / sqrt(1 - zeta^2))).
    The damper must see the push of the same sub-step: lagging it by one let a strongly damped arm
    go 13 % too far in the wall rig (the first case is the sizing's recommended spring)."""
    f0, push = 4.0, 50.0
    zeta = c / (2.0 * math.sqrt(k * m))
    expected = (push - f0) / k * (1.0 + math.exp(-zeta * math.pi / math.sqrt(1.0 - zeta * zeta)))
    assert _pushed_peak(k, c, m, f0, push) == pytest.approx(expected, rel=0.02)


# The reported forces that decide an overload (peak_spring_force_n, peak_stop_force_n), on hits
# with known answers: the closed form above, step by step.
FORCE_CASES = [(2000.0, 20.0, 0.1), (300.0, 20.0, 0.2), (2000.0, 300.0, 0.1), (10500.0, 15.0, 0.1), (2000.0, 0.0, 0.1)]


def _step_mean_force(x, d: float, k: float, c: float, f0: float, t0: float, t1: float) -> float:
    """(1/Δt) ∫ (F0 + k q + c q̇) dt over [t0, t1] with q = x - d: the spring term by Simpson on
    the closed form, the damper term exactly (c Δq / Δt)."""
    mid = 0.5 * (t0 + t1)
    mean_q = (x(t0) + 4.0 * x(mid) + x(t1)) / 6.0 - d
    return f0 + k * mean_q + c * (x(t1) - x(t0)) / (t1 - t0)


@pytest.mark.parametrize(("k", "c", "m"), FORCE_CASES)
def test_the_reported_spring_force_is_spring_damper_and_preload_step_by_step(k, c, m):
    x, _, d = response(k, c, m, F0)
    _, t_ret = analytic_peak_and_return(k, c, m, F0)
    outputs = simulate_hit(k, c, m, F0)[5]
    steps = int(t_ret / DT) - 1  # every step that ends before the arm is back on its stop
    want = [_step_mean_force(x, d, k, c, F0, n * DT, (n + 1) * DT) for n in range(steps)]
    got = [f for _, f, _ in outputs[:steps]]
    # The model applies the spring at each sub-step's start and the damper at its end (implicit):
    # against the continuous mean that is at most half a sub-step of the force's rate of change,
    # (k |q̇| + c |q̈|) h / 2 (h = dt / n_sub, n_sub as the model fixes it), here 1-30 N; leaving the
    # damper out would be off by c v0 = 30-600 N at the first step.
    n_sub = max(1, math.ceil(DT * max(math.sqrt(k / m) / THETA, c / m / THETA_C)))
    times = [t_ret * i / 4000 for i in range(4001)]
    e = 1e-7
    speed = [(x(t + e) - x(t - e)) / (2 * e) for t in times]
    accel = [(x(t + e) - 2 * x(t) + x(t - e)) / (e * e) for t in times[1:]]
    lag = (k * max(map(abs, speed)) + c * max(map(abs, accel))) * DT / n_sub / 2
    peak = max(want)
    assert abs(max(got) - peak) <= lag + 0.01 * peak
    assert max(abs(g - w) for g, w in zip(got, want)) <= lag + 0.01 * peak


@pytest.mark.parametrize(("k", "c", "m"), FORCE_CASES)
def test_the_outer_stop_takes_the_return_momentum(k, c, m):
    """The stop is inelastic: on the step the arm comes back to full length it takes m |q̇| at
    the return (the closed form's; v0 itself without damping, by energy), plus at most the
    preload's F0 dt of holding."""
    x, _, d = response(k, c, m, F0)
    _, t_ret = analytic_peak_and_return(k, c, m, F0)
    h = 1e-7
    v_ret = abs((x(t_ret + h) - x(t_ret - h)) / (2 * h))
    if c == 0.0:
        assert v_ret == pytest.approx(V0, rel=1e-6)
    outputs = simulate_hit(k, c, m, F0)[5]
    moving = int(t_ret / DT) - 1
    assert all(j == 0.0 for _, _, j in outputs[:moving])  # no stop acts while the arm travels
    landing = max(j for _, _, j in outputs[moving:])
    assert abs(landing - m * v_ret) <= F0 * DT + TOL * m * v_ret
    assert outputs[-1][2] == F0 * DT  # then resting on it: the preload, held


def _pressed(springs, push: float, steps: int, m: float = 0.1):
    """Fixed base, arm 1 pressed in by a constant force from rest; per-step outputs of arm 1
    (compression, spring force, stop impulse) and its joint state at the end."""
    with connect() as cid:
        body, joints, arms = fixed_arm(cid, springs, 0.012, m)
        press = _presser(cid, body, joints[0], push)
        arms.wake(10)
        out = []
        for _ in range(steps):
            arms.step(press)
            out.append((arms.compression[0], arms.spring_force[0], arms.stop_impulse[0]))
        state = pb.getJointState(body, joints[0], physicsClientId=cid)[:2]
    return out, state


def test_an_arm_pressed_onto_its_inner_stop_reports_the_stops_share_of_the_push():
    """Statics once it has settled on the inner stop: the spring holds F0 + k·stroke, the stop the
    rest of the push, (P - F0 - k·stroke)·dt per step."""
    sp = load_spec().springs
    stroke, push = 0.012, 300.0
    out, (q, v) = _pressed(Springs(sp.stiffness_n_m, sp.damping_n_s_m, sp.preload_n, 400.0), push, 150)
    spring = sp.preload_n + sp.stiffness_n_m * stroke
    assert push > spring
    assert q == pytest.approx(stroke, abs=1e-9) and abs(v) < 1e-6
    for comp, force, impulse in out[-20:]:
        assert comp == pytest.approx(stroke, abs=1e-9)
        assert force == pytest.approx(spring, rel=1e-3)
        assert impulse == pytest.approx((push - spring) * DT, rel=1e-3)


def test_a_push_under_the_inner_stop_force_settles_on_the_spring_alone():
    sp = load_spec().springs
    push = 60.0  # between the preload and F0 + k·stroke (130 N): no stop acts once settled
    out, (q, v) = _pressed(Springs(sp.stiffness_n_m, sp.damping_n_s_m, sp.preload_n, 400.0), push, 300)
    assert q == pytest.approx((push - sp.preload_n) / sp.stiffness_n_m, rel=1e-3) and abs(v) < 1e-4
    for _, force, impulse in out[-20:]:
        assert force == pytest.approx(push, rel=1e-3) and impulse == 0.0


def test_arms_held_below_the_preload_report_the_preload_on_every_step():
    """Free vehicle under a 2 g climb (the inertial push ≈ 1.9 N < F0): every step reports the
    spring at F0 and the outer stop taking F0·dt, the resting outputs, on all four arms."""
    sp = load_spec().springs
    with connect() as cid:
        body, joints, arms = free_vehicle(cid)
        thrust = 3 * 9.81 * total_mass(body, cid) / 4
        rotors = [j + 1 for j in joints]

        def apply(h):
            for r in rotors:
                pb.applyExternalForce(body, r, (0, 0, thrust), (0, 0, 0), pb.LINK_FRAME, physicsClientId=cid)

        outputs = []
        for _ in range(100):
            arms.step(apply)
            outputs.append((arms.spring_force, arms.stop_impulse))
    for force, impulse in outputs:
        assert force == pytest.approx((sp.preload_n,) * 4, rel=1e-6)
        assert impulse == pytest.approx((sp.preload_n * DT,) * 4, rel=1e-6)


@pytest.mark.parametrize("urdf, arm_joints", [("arq_rigid.urdf", False), ("arq.urdf", True)])
def test_the_model_switches_pybullets_default_damping_off_for_every_link(urdf, arm_joints):
    """PyBullet damps every body by default (0.04: 1 m/s falls to 0.92 m/s in a second, NOTES.md):
    a vehicle coasting and spinning in free space for a second keeps its velocities."""
    with connect() as cid:
        body = load_urdf(URDF.with_name(urdf), cid)
        joints = prismatic(body, cid) if arm_joints else []
        arms = CompliantArms(cid, body, joints, load_spec().springs, 0.012, dt=DT)
        pb.resetBaseVelocity(body, (1.0, 0.0, 0.0), (0.0, 0.0, 2.0), physicsClientId=cid)
        for _ in range(1000):
            arms.step()
        lin, ang = pb.getBaseVelocity(body, physicsClientId=cid)
    assert math.hypot(*lin) == pytest.approx(1.0, rel=1e-6)
    assert math.hypot(*ang) == pytest.approx(2.0, rel=1e-5)


def test_settled_arms_are_at_rest_unwoken_and_untraced():
    with connect() as cid:
        _, _, arms = free_vehicle(cid)
        assert arms.settled()
        arms.wake(1)
        assert not arms.settled()
        arms.step()
        assert arms.settled()
        arms.trace = []
        assert not arms.settled()
    with connect() as cid:
        _, _, hit = fixed_arm(cid, load_spec().springs, 0.012, v0=V0)
        hit.step()
        assert not hit.settled()  # moving
    with connect() as cid:
        body = load_urdf(URDF.with_name("arq_rigid.urdf"), cid)
        assert CompliantArms(cid, body, [], load_spec().springs, 0.012, dt=DT).settled()  # no arms


def test_a_peeked_read_is_the_joint_state_and_the_next_step_uses_it():
    with connect() as cid:
        body, joints, arms = free_vehicle(cid)
        peeked = arms.peek()
        assert peeked == pb.getJointStates(body, joints, physicsClientId=cid)
        assert arms.step() == 1
        assert arms._peeked is None  # consumed by the step


def test_resumed_arms_are_held_on_their_stops_by_the_joint_motors():
    """After the world stepped the vehicle as one rigid body: the motors hold each arm with the
    preload, so a push below it leaves the arm where it is and the model has nothing to do."""
    sp = load_spec().springs
    with connect() as cid:
        body, joints, arms = free_vehicle(cid)
        arms.resume()
        assert arms._held and arms._peeked is None
        pb.setGravity(0, 0, -9.81, physicsClientId=cid)
        for _ in range(50):
            assert arms.step() == 1
            assert (arms.spring_force, arms.stop_impulse) == ((sp.preload_n,) * 4, (sp.preload_n * DT,) * 4)
        assert all(abs(s[0]) < 1e-6 for s in pb.getJointStates(body, joints, physicsClientId=cid))


def test_substeps_follow_the_damping_when_it_dominates_and_the_accuracy_asked():
    """n = ceil(dt · max(ω_n / θ, (c/m) / θ_c)): 150 for 300 N·s/m on 20 g at θ_c = 0.1, 1 for a soft
    undamped spring on 0.2 kg, and each scales with its own θ."""
    def n_sub(k, c, m, **kw):
        with connect() as cid:
            body = load_urdf(URDF, cid, useFixedBase=True)
            joints = prismatic(body, cid)
            return CompliantArms(cid, body, joints, Springs(k, c, 4.0, 400.0), 0.012, DT, m_eff=(m,) * 4, **kw).n_sub

    assert n_sub(300.0, 300.0, 0.02) == 150
    assert n_sub(300.0, 300.0, 0.02, theta_c=0.05) == 300
    assert n_sub(300.0, 0.0, 0.2) == 1
    assert n_sub(2000.0, 0.0, 0.02, theta=0.05) == math.ceil(DT * math.sqrt(2000.0 / 0.02) / 0.05)


def test_an_effective_mass_given_is_used_as_given():
    with connect() as cid:
        body = load_urdf(URDF, cid, useFixedBase=True)
        masses = [0.05, 0.06, 0.07, 0.08]
        arms = CompliantArms(cid, body, prismatic(body, cid), load_spec().springs, 0.012, m_eff=masses)
        assert arms.m_eff == (0.05, 0.06, 0.07, 0.08) and all(type(m) is float for m in arms.m_eff)
        assert arms.dt == 1e-3  # the default world step


def test_arms_held_by_the_motors_give_way_to_a_push_above_the_preload():
    """The joint motors hold with at most F0: a sustained 60 N push compresses a held arm to
    (P - F0) / k all the same (the model takes over from the motors)."""
    sp = load_spec().springs
    push = 60.0
    with connect() as cid:
        body, joints, arms = fixed_arm(cid, sp, 0.012, 0.1)
        arms.resume()  # held, as after a stretch of free flight
        press = _presser(cid, body, joints[0], push)
        for _ in range(300):
            arms.step(press)
        q = pb.getJointState(body, joints[0], physicsClientId=cid)[0]
    assert q == pytest.approx((push - sp.preload_n) / sp.stiffness_n_m, rel=1e-2)
