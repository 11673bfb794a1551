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


@pytest.fixture(scope="module")
def model():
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
