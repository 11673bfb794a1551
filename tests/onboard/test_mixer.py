"""Allocation from the rotor layout, and thrust-first saturation within the PWM cap."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from arq_bench.onboard import Mixer, WrenchCommand, allocation_matrix, default_params
from arq_bench.onboard.mixer import px4_torque_scale
from arq_bench.spec import load_spec

PARAMS = default_params()
VEHICLE = PARAMS.vehicle
MG = 1.419 * 9.81


def test_rotor_layout_comes_from_the_spec_geometry():
    r = 0.380 / 2 - 0.0635
    for p, a in zip(VEHICLE.rotor_positions_m, (-45, 45, 135, -135), strict=True):
        a = math.radians(a)
        assert p == pytest.approx((r * math.cos(a), r * math.sin(a), load_spec().geometry.prop_height_m))
    assert VEHICLE.spins == (1.0, -1.0, 1.0, -1.0)
    assert VEHICLE.max_thrust_per_rotor_n == pytest.approx(4.58 * MG / 4)
    assert VEHICLE.thrust_cap_per_rotor_n == pytest.approx(2.0 * MG / 4)


def test_plus_layout_reduces_to_the_papers_equation_one():
    l, cf = 0.2, 0.013
    plus = dataclasses.replace(
        VEHICLE,
        rotor_positions_m=((l, 0.0, 0.0), (0.0, l, 0.0), (-l, 0.0, 0.0), (0.0, -l, 0.0)),
        spins=(-1.0, 1.0, -1.0, 1.0),
        torque_to_thrust_m=cf,
    )
    eq1 = np.array([[1, 1, 1, 1], [0, l, 0, -l], [-l, 0, l, 0], [cf, -cf, cf, -cf]])
    assert allocation_matrix(plus) == pytest.approx(eq1, abs=1e-15)


def test_x_layout_allocation_by_hand():
    y = (0.380 / 2 - 0.0635) * math.sqrt(0.5)
    cf = 0.01
    want = np.array([[1, 1, 1, 1], [-y, y, y, -y], [-y, -y, y, y], [-cf, cf, -cf, cf]])
    assert allocation_matrix(VEHICLE) == pytest.approx(want, abs=1e-15)


def test_unsaturated_mix_reproduces_the_wrench():
    mixer = Mixer(VEHICLE)
    cmd = mixer.mix(WrenchCommand(0.0, MG, (0.1, -0.05, 0.02)))
    assert not cmd.saturated
    assert allocation_matrix(VEHICLE) @ cmd.thrust_n == pytest.approx([MG, 0.1, -0.05, 0.02])


def test_saturation_keeps_thrust_and_roll_pitch_direction_and_drops_yaw_first():
    mixer = Mixer(VEHICLE)
    cap = VEHICLE.thrust_cap_per_rotor_n
    # Yaw alone too large for the room left by the roll moment: yaw is cut, roll kept.
    cmd = mixer.mix(WrenchCommand(0.0, MG, (0.5, 0.0, 1.0)))
    f, mx, my, mz = allocation_matrix(VEHICLE) @ cmd.thrust_n
    assert cmd.saturated
    assert f == pytest.approx(MG) and mx == pytest.approx(0.5)
    assert my == pytest.approx(0.0, abs=1e-12)
    assert 0.0 < mz < 1.0
    assert max(cmd.thrust_n) <= cap + 1e-12 and min(cmd.thrust_n) >= 0.0


def test_saturation_scales_roll_and_pitch_together():
    mixer = Mixer(VEHICLE)
    cmd = mixer.mix(WrenchCommand(0.0, MG, (3.0, 1.5, 0.0)))
    f, mx, my, _ = allocation_matrix(VEHICLE) @ cmd.thrust_n
    assert cmd.saturated and f == pytest.approx(MG)
    assert mx / my == pytest.approx(2.0) and mx < 3.0


def test_no_rotor_is_ever_asked_above_the_cap():
    mixer = Mixer(VEHICLE)
    cap = VEHICLE.thrust_cap_per_rotor_n
    rng = np.random.default_rng(4)
    for _ in range(2000):
        f = rng.uniform(-10, 80)
        m = rng.normal(0.0, 2.0, 3)
        thrust = mixer.mix(WrenchCommand(0.0, f, tuple(m))).thrust_n
        assert min(thrust) >= 0.0 and max(thrust) <= cap


def test_collective_beyond_the_cap_is_clipped_to_it():
    mixer = Mixer(VEHICLE)
    cmd = mixer.mix(WrenchCommand(0.0, 10 * MG, (0.0, 0.0, 0.0)))
    assert cmd.thrust_n == pytest.approx((VEHICLE.thrust_cap_per_rotor_n,) * 4)


def test_non_finite_wrench_never_reaches_a_rotor():
    mixer = Mixer(VEHICLE)
    cmd = mixer.mix(WrenchCommand(0.0, math.nan, (math.inf, 0.1, math.nan)))
    assert all(math.isfinite(t) for t in cmd.thrust_n)
    cmd = mixer.mix(WrenchCommand(0.0, MG, (math.nan, 0.0, 0.0)))
    assert cmd.thrust_n == pytest.approx((MG / 4,) * 4)


def test_px4_torque_scale_of_a_symmetric_x_by_hand():
    # PX4 normalizes a symmetric X so a unit roll command moves each motor by ±√½ of full
    # output: 4 · √½ · y · T_full N·m; a unit yaw command moves each by ±1: 4 c_f T_full.
    cap = VEHICLE.thrust_cap_per_rotor_n
    y = (0.380 / 2 - 0.0635) * math.sqrt(0.5)
    scale = px4_torque_scale(allocation_matrix(VEHICLE), cap)
    assert scale == pytest.approx((4 * math.sqrt(0.5) * y * cap,) * 2 + (4 * 0.01 * cap,))
