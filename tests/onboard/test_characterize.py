"""Collision characterization: intensity C_B and direction Ψ_B from the four arm compressions."""

from __future__ import annotations

import cmath
import math

import numpy as np
import pytest

import arq_bench

ANGLES = [math.radians(a) for a in (-45.0, 45.0, 135.0, -135.0)]


@pytest.mark.parametrize("arm", range(4))
def test_single_arm_pushed_points_along_that_arm(arm):
    d = [0.0] * 4
    d[arm] = 0.6
    c, psi = arq_bench.characterize(d, ANGLES)
    assert c == pytest.approx(0.6)
    assert psi == pytest.approx(ANGLES[arm])


def test_arms_one_and_two_equally_pushed_point_straight_ahead():
    c, psi = arq_bench.characterize([0.7, 0.7, 0.0, 0.0], ANGLES)
    assert psi == pytest.approx(0.0, abs=1e-15)
    assert c == pytest.approx(math.sqrt(2) * 0.7)


def test_arm_one_matches_the_papers_projection():
    # Paper: d1x = d1 cos(θ/2), d1y = -d1 sin(θ/2), θ = 90° between arms 1 and 2.
    c, psi = arq_bench.characterize([0.5, 0.0, 0.0, 0.0], ANGLES)
    assert (c * math.cos(psi), c * math.sin(psi)) == pytest.approx(
        (0.5 * math.cos(math.pi / 4), -0.5 * math.sin(math.pi / 4)))


@pytest.mark.parametrize("pair", [(0, 2), (1, 3)])
def test_symmetric_opposite_pushes_cancel(pair):
    d = [0.0] * 4
    d[pair[0]] = d[pair[1]] = 0.8
    c, _ = arq_bench.characterize(d, ANGLES)
    assert c == pytest.approx(0.0, abs=1e-15)
    c, _ = arq_bench.characterize([0.4, 0.4, 0.4, 0.4], ANGLES)
    assert c == pytest.approx(0.0, abs=1e-15)


def test_backwards_collision_is_plus_pi_not_minus_pi():
    _, psi = arq_bench.characterize([0.0, 0.0, 0.5, 0.5], ANGLES)
    assert psi == pytest.approx(math.pi)
    assert -math.pi < psi <= math.pi


def test_random_inputs_match_an_independent_complex_sum():
    rng = np.random.default_rng(7)
    for _ in range(500):
        d = rng.uniform(0.0, 1.0, 4)
        angles = np.sort(rng.uniform(-math.pi, math.pi, 4))
        z = sum(di * cmath.exp(1j * a) for di, a in zip(d, angles, strict=True))
        c, psi = arq_bench.characterize(list(d), list(angles))
        assert c == pytest.approx(abs(z), abs=1e-12)
        assert psi == pytest.approx(cmath.phase(z), abs=1e-9)


def test_wrong_number_of_arms_is_refused():
    with pytest.raises(ValueError, match="arms"):
        arq_bench.characterize([0.1, 0.2, 0.3], ANGLES)
