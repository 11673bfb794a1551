"""Rotors: the paper's thrust figures, the PWM cap, and the first-order motor lag."""

from __future__ import annotations

import math

import pytest

from arq_bench.physics.rotors import RotorModel, Rotors
from arq_bench.spec import load_spec

PAPER_MASS_KG = 1.419
G = 9.81
PAPER_MAX_THRUST_TO_WEIGHT = 4.58
PAPER_CAP_THRUST_TO_WEIGHT = 2.0


@pytest.fixture
def model():
    # Per test (it is cheap): a module-scoped one is built by the first test alone, and a
    # mutation tool that maps tests to the code they run would then credit no other test with it.
    return RotorModel.from_spec(load_spec())


def test_full_throttle_gives_the_papers_thrust_to_weight(model):
    assert 4 * model.thrust_max_n / (PAPER_MASS_KG * G) == pytest.approx(PAPER_MAX_THRUST_TO_WEIGHT)


def test_the_pwm_cap_limits_thrust_to_twice_the_weight(model):
    rotors = Rotors(model, 0.001)
    rotors.command([5.0, 1.0, 1.0, 1.0])  # beyond the cap is clipped
    for _ in range(2000):
        rotors.step()
    assert sum(rotors.thrusts()) / (PAPER_MASS_KG * G) == pytest.approx(PAPER_CAP_THRUST_TO_WEIGHT, rel=1e-6)


def test_thrust_is_linear_in_the_command_at_steady_state(model):
    rotors = Rotors(model, 0.001)
    rotors.command([0.25, 0.5, 0.75, float("nan")])
    for _ in range(2000):
        rotors.step()
    t = rotors.thrusts()
    cap = model.thrust_cap_n
    assert t[:3] == pytest.approx([0.25 * cap, 0.5 * cap, 0.75 * cap], rel=1e-6)
    assert t[3] == 0.0  # a NaN command is no command


def test_motor_speed_follows_a_step_with_the_time_constant(model):
    dt = 0.001
    rotors = Rotors(model, dt)
    rotors.command([1.0] * 4)
    samples = []
    for _ in range(200):
        rotors.step()
        samples.append(rotors.omega[0] / model.omega_cap)
    # 63.2 % of the step after one time constant, exactly (the lag is integrated exactly).
    k = round(model.tau_s / dt)
    assert samples[k - 1] == pytest.approx(1 - math.exp(-1), rel=1e-9)


def test_drag_torques_oppose_the_spin_and_cancel_at_hover(model):
    rotors = Rotors(model, 0.001, initial_thrust_n=PAPER_MASS_KG * G / 4)
    torques = rotors.drag_torques()
    assert sum(torques) == pytest.approx(0.0, abs=1e-12)
    for s, tq in zip(model.spin, torques):
        assert math.copysign(1, tq) == -s
    assert abs(torques[0]) == pytest.approx(model.c_f * PAPER_MASS_KG * G / 4)


def test_each_rotor_is_commanded_on_its_own_channel(model):
    """Every channel in turn: above the cap clipped to it, a fraction as sqrt, negative and NaN off."""
    cap = model.omega_cap
    for i in range(4):
        for u, want in ((2.0, cap), (0.36, 0.6 * cap), (-0.5, 0.0), (float("nan"), 0.0), (0.0, 0.0)):
            rotors = Rotors(model, 0.001, initial_thrust_n=1.0)
            command = [0.25] * 4
            command[i] = u
            rotors.command(command)
            assert rotors._target[i] == pytest.approx(want, rel=1e-12, abs=0.0), (i, u)
            assert [t for k, t in enumerate(rotors._target) if k != i] == pytest.approx([0.5 * cap] * 3)


def test_the_net_wrench_is_the_sum_of_each_thrust_at_its_position_and_each_drag():
    """Unequal thrusts at an asymmetric layout: total thrust, Σ (y_i T_i, -x_i T_i) and -c_f Σ s_i T_i,
    summed here rotor by rotor (a thrust T along body z at (x, y) has moment (y T, -x T, 0))."""
    m = RotorModel.from_spec(load_spec())
    positions = ((0.1, -0.12), (0.13, 0.09), (-0.11, 0.1), (-0.08, -0.14))
    rotors = Rotors(m, 0.001, positions_xy=positions)
    rotors.omega = [500.0, 700.0, 900.0, 1100.0]
    t = [m.k_f * w * w for w in rotors.omega]
    want = (sum(t), sum(p[1] * ti for p, ti in zip(positions, t)), -sum(p[0] * ti for p, ti in zip(positions, t)),
            -m.c_f * sum(s * ti for s, ti in zip(m.spin, t)))
    assert rotors.net_wrench(positions) == pytest.approx(want, rel=1e-12)
    rotors.step()  # the step keeps it as .wrench at the new speeds (no command: they decay)
    t = rotors.thrusts()
    assert rotors.wrench[0] == pytest.approx(sum(t), rel=1e-12)
    assert rotors.wrench[3] == pytest.approx(sum(rotors.drag_torques()), rel=1e-12)


def test_hover_start_gives_the_hover_wrench_at_the_origin_by_default(model):
    rotors = Rotors(model, 0.001, initial_thrust_n=PAPER_MASS_KG * G / 4)
    assert rotors.wrench == pytest.approx((PAPER_MASS_KG * G, 0.0, 0.0, 0.0), abs=1e-12)
    assert rotors.speed_fractions() == pytest.approx([rotors.omega[0] / model.omega_max] * 4)
    assert 0.0 < rotors.speed_fractions()[0] < 1.0


def test_the_lag_decays_towards_a_lower_command_too(model):
    rotors = Rotors(model, 0.001, initial_thrust_n=model.thrust_cap_n)
    rotors.command([0.0] * 4)
    rotors.step()
    assert rotors.omega[0] == pytest.approx(model.omega_cap * math.exp(-0.001 / model.tau_s), rel=1e-12)


def test_the_cap_speed_gives_the_cap_thrust(model):
    assert model.thrust_cap_n == pytest.approx(PAPER_CAP_THRUST_TO_WEIGHT * PAPER_MASS_KG * G / 4, rel=1e-12)
    assert model.omega_cap < model.omega_max


@pytest.mark.parametrize("kw", [{"positions_xy": ((0.0, 0.0),) * 3}])
def test_anything_but_four_rotors_is_refused(model, kw):
    with pytest.raises(ValueError, match="four rotors"):
        Rotors(model, 0.001, **kw)
    import dataclasses

    with pytest.raises(ValueError, match="four rotors"):
        Rotors(dataclasses.replace(model, spin=(1.0, -1.0, 1.0)), 0.001)


# -- fidelity: the electric motors --------------------------------------------------------------------

@pytest.fixture(scope="module")
def electric():
    from arq_bench.physics.rotors import ElectricMotor

    spec = load_spec(None, {"fidelity.motor_electrical": True})
    model = RotorModel.from_spec(spec)
    return spec, model, ElectricMotor.from_spec(spec, model)


def _electric_rotors(electric, dt=1e-4, thrust=PAPER_MASS_KG * G / 4):
    from arq_bench.physics.rotors import ElectricRotors

    _, model, motor = electric
    return ElectricRotors(model, motor, dt, initial_thrust_n=thrust)


def _run(rotors, seconds, dt):
    for _ in range(round(seconds / dt)):
        rotors.step()


def test_electric_motors_at_the_pwm_cap_make_twice_the_weight_on_the_sagging_battery(electric):
    spec, model, motor = electric
    dt = 1e-4
    rotors = _electric_rotors(electric, dt)
    rotors.command([1.0] * 4)
    _run(rotors, 1.0, dt)
    assert sum(rotors.thrusts()) / (PAPER_MASS_KG * G) == pytest.approx(PAPER_CAP_THRUST_TO_WEIGHT, rel=1e-6)
    # The bus sags by the battery's resistance times the current it delivers (duty times the winding current).
    r = spec.rotors
    i_bus = sum(d * i for d, i in zip(rotors._duty, rotors.currents))
    assert rotors.bus_v == pytest.approx(r.battery_voltage_v - r.battery_resistance_ohm * i_bus, rel=1e-12)
    assert rotors.bus_v < r.battery_voltage_v - 0.3


def test_near_hover_the_electric_motor_responds_as_a_first_order_lag_of_its_linearised_time_constant(electric):
    """A small duty step: the speed's step response against 1 - exp(-t / tau), tau = J / (2 c_q w + K^2 / R)
    (the linearisation; the battery held still by a zero resistance)."""
    from arq_bench.physics.rotors import ElectricMotor, ElectricRotors

    spec, model, _ = electric
    stiff = load_spec(None, {"fidelity.motor_electrical": True, "rotors.battery_resistance_ohm": 0.0})
    motor = ElectricMotor.from_spec(stiff, model)
    dt = 1e-5
    rotors = ElectricRotors(model, motor, dt, initial_thrust_n=PAPER_MASS_KG * G / 4)
    w0 = rotors.omega[0]
    rotors._duty = [d * 1.01 for d in rotors._duty]  # a 1 % step in the duty
    trace = []
    for _ in range(round(0.2 / dt)):
        rotors.step()
        trace.append(rotors.omega[0] - w0)
    final = trace[-1]
    tau = motor.time_constant_s(w0)
    k = round(tau / dt)
    assert trace[k - 1] / final == pytest.approx(1 - math.exp(-1), abs=0.005)
    assert tau == pytest.approx(spec.rotors.motor_time_constant_s, rel=0.01)  # (the spec's note: 20.0 ms)


def test_without_braking_a_rotor_cut_off_slows_under_its_propellers_drag_alone(electric):
    """J w' = -c_q w^2 has the closed form w(t) = w0 / (1 + c_q w0 t / J)."""
    from arq_bench.physics.rotors import ElectricMotor, ElectricRotors

    spec, model, _ = electric
    free = load_spec(None, {"fidelity.motor_electrical": True, "rotors.esc_active_braking": False})
    motor = ElectricMotor.from_spec(free, model)
    dt = 1e-5
    rotors = ElectricRotors(model, motor, dt, initial_thrust_n=PAPER_MASS_KG * G / 4)
    w0 = rotors.omega[0]
    rotors.command([0.0] * 4)
    _run(rotors, 0.1, dt)
    expected = w0 / (1 + motor.c_q * w0 * 0.1 / motor.inertia_kg_m2)
    assert rotors.omega[0] == pytest.approx(expected, rel=1e-3)
    assert rotors.currents == [0.0] * 4


def test_with_braking_a_rotor_cut_off_slows_faster_than_its_propeller_alone_would(electric):
    dt = 1e-5
    rotors = _electric_rotors(electric, dt)
    w0 = rotors.omega[0]
    rotors.command([0.0] * 4)
    _run(rotors, 0.02, dt)
    _, _, motor = electric
    coasting = w0 / (1 + motor.c_q * w0 * 0.02 / motor.inertia_kg_m2)
    assert rotors.omega[0] < 0.6 * coasting
    assert all(i < 0.0 for i in rotors.currents)  # the ESC drives the current backwards


def test_a_battery_that_cannot_hold_the_cap_is_refused_with_one_line(tmp_path):
    from arq_bench.spec import SpecError

    # Below the no-load speed (2848 rad/s), but a pack of 0.1 ohm sags below what four motors need
    # at the cap: the loaded top speed claimed (the cap is at sqrt(0.437) of it) is the slip.
    with pytest.raises(SpecError, match=r"rotors.max_speed_rad_s: 2400 rad/s puts the PWM cap at 1586 rad/s "
                                        r"\(17.9 A\), where each motor needs 6.99 V, more than the battery holds"):
        load_spec(None, {"fidelity.motor_electrical": True, "rotors.battery_resistance_ohm": 0.1})
    load_spec(None, {"fidelity.motor_electrical": True, "rotors.battery_resistance_ohm": 0.05})


@pytest.mark.parametrize("braking", [True, False])
def test_the_written_out_electric_step_is_one_rotor_step_per_rotor_bit_for_bit(electric, braking):
    """``ElectricRotors.step`` is :meth:`ElectricRotors._rotor` written out for the four rotors (the
    physics rate), its wrench :meth:`Rotors._own_wrench`: the same bits, over commands that drive,
    hold, coast (a current that would reverse) and stop."""
    import dataclasses

    import numpy as np

    from arq_bench.physics.rotors import ElectricRotors

    spec, model, motor = electric
    motor = dataclasses.replace(motor, braking=braking)
    rotors = ElectricRotors(model, motor, 1e-3, initial_thrust_n=PAPER_MASS_KG * G / 4)
    rng = np.random.default_rng(3)
    for n in range(400):
        u = [0.0, 1.0, 0.5, 0.05] if n % 50 == 0 else rng.uniform(-0.1, 1.1, 4).tolist()
        rotors.command(u)
        before_w, duty, bus = list(rotors.omega), list(rotors._duty), rotors.bus_v
        rotors.step()
        expected = [rotors._rotor(w, d * bus) for w, d in zip(before_w, duty)]
        assert rotors.omega == [w for w, _ in expected]
        assert rotors.currents == [i for _, i in expected]
        assert rotors.bus_v == motor.v_open_v - motor.r_battery_ohm * sum(d * i for d, (_, i) in zip(duty, expected))
        assert rotors.wrench == rotors._own_wrench()
