"""The impact model (``springs/model.py``) against what is known without it.

Conservation laws read off the response the model records (the momentum along the impact
changes by the cage's impulse alone; energy changes only by what the damper, the wall's friction
and the inelastic stops take), the closed forms of its limit cases (the arm held on its outer
stop: the whole vehicle on the cage, a half period ``pi sqrt(M / k_c)``; the ideal absorber; the
free arm's return), and the interpolation helpers on data whose answer is known by hand. Each
test is a few impacts of a few tens of milliseconds of model time: they run in seconds, and they
are the per-mutant tests of ``docs/mutation.md``.
"""

from __future__ import annotations

import numpy as np
import pytest

from arq_bench.springs.model import ImpactChain, impact_response

SPEED = 2.58
"""The paper's one-arm wall speed (m/s)."""


def _cumulative_trapezoid(y: np.ndarray, t: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(t))])


def _sliding_velocity(ch: ImpactChain, r) -> np.ndarray:
    """The sliding part's velocity from the body's and the centre of mass's: ``(M v_com - M_b v_b) / m_a``."""
    return (ch.total_mass_kg * r.v_com - ch.body_mass_kg * r.v_b) / ch.sliding_mass_kg


def _energy(ch: ImpactChain, r) -> np.ndarray:
    """Kinetic energy (the sliding part's motion across the impact included) plus the energy stored
    in the absorber and in a single-spring cage, at each recorded sample. The cage's deflection
    is its force less its damper's, over its stiffness, while it touches."""
    v_a = _sliding_velocity(ch, r)
    rate = r.v_b - v_a
    kinetic = 0.5 * (ch.body_mass_kg * r.v_b ** 2 + ch.sliding_mass_kg * v_a ** 2
                     + ch.sliding_mass_kg * ch.sideways_ratio ** 2 * rate ** 2)
    absorber = ch.preload_n * r.q + 0.5 * ch.stiffness_n_m * r.q ** 2
    x_a = np.where(r.deflection > 0.0, (r.deflection - ch.cage_damping_n_s_m * v_a) / ch.cage_stiffness_n_m, 0.0)
    return kinetic + absorber + 0.5 * ch.cage_stiffness_n_m * x_a ** 2


def _dissipated_power(ch: ImpactChain, r) -> np.ndarray:
    """What the absorber's damper ``c q'``, the wall's friction ``mu s N |q'|`` and the cage's damper take.

    The absorber's force less its spring is its damper's while it slides; held, ``q' = 0``."""
    v_a = _sliding_velocity(ch, r)
    rate = r.v_b - v_a
    damper = (r.force - ch.preload_n - ch.stiffness_n_m * r.q) * rate
    friction = ch.friction_ratio * r.deflection * np.abs(rate)
    cage = np.where(r.deflection > 0.0, ch.cage_damping_n_s_m * v_a ** 2, 0.0)
    return damper + friction + cage


def _on_a_stop(ch: ImpactChain, q_before: float, q_after: float) -> bool:
    """A sample step that ends on the outer stop, or on the hard stop, from off it."""
    full = ch.stroke_m * (1 - 1e-9)
    return (q_after <= 0.0 < q_before) or (q_before < full <= q_after)


# A one-arm wall (1.418 kg; stroke 12 mm) with springs that reach the hard stop or not, head-on
# and with the sliding part moving along the wall (s = tan 45 deg), the cage and damper lossless.
LOSSLESS = {
    "head-on, hard stop": ImpactChain(1.32, 0.098, 12000.0, 0.0, 4.0, 4400.0, 0.012),
    "head-on, soft spring": ImpactChain(1.32, 0.098, 3000.0, 0.0, 4.0, 4400.0, 0.012),
    "head-on, within the stroke": ImpactChain(1.32, 0.098, 40000.0, 0.0, 10.0, 4400.0, 0.012),
    "sideways, hard stop": ImpactChain(1.32, 0.098, 12000.0, 0.0, 4.0, 4400.0, 0.012, sideways_ratio=1.0),
    "sideways, within the stroke": ImpactChain(1.32, 0.098, 40000.0, 0.0, 10.0, 4400.0, 0.012,
                                               sideways_ratio=1.0),
}


@pytest.mark.parametrize("chain", LOSSLESS.values(), ids=LOSSLESS.keys())
def test_a_lossless_chain_keeps_its_energy_but_at_the_stops(chain):
    """Between switches the pieces are sampled exactly (energy to round-off); a switch found on
    the Hermite interpolant moves it by at most ~1e-7; a stop takes the relative kinetic energy."""
    r = impact_response(chain, SPEED)
    e0 = 0.5 * chain.total_mass_kg * SPEED ** 2
    e = _energy(chain, r)
    assert e[0] == pytest.approx(e0, rel=1e-12)
    stops = 0
    for i in range(len(e) - 1):
        if _on_a_stop(chain, r.q[i], r.q[i + 1]):
            stops += 1
            assert e[i + 1] <= e[i] + 1e-6 * e0  # an inelastic stop takes energy, never gives it
        else:
            assert abs(e[i + 1] - e[i]) <= 1e-6 * e0, (i, r.t[i])
    assert stops >= 1  # the arm comes back onto its outer stop (and may bottom on the way)


# Lossy chains whose cage force is continuous (a cage without damping, or points without it):
# the trapezoid on the recorded samples is then second-order accurate.
LOSSY = {
    "damped cage": ImpactChain(1.32, 0.098, 12000.0, 15.0, 4.0, 4400.0, 0.012, 30.0),
    "two arms, rough wall": ImpactChain(1.222, 0.196, 8672.0, 63.6, 14.7, 8800.0, 0.0085, sideways_ratio=1.0,
                                        wall_friction=0.25),
    "two arms, stick-slip": ImpactChain(1.222, 0.196, 40000.0, 10.0, 1.0, 8800.0, 0.0085, sideways_ratio=1.0,
                                        wall_friction=0.5),
    "progressive cage": ImpactChain(1.32, 0.098, 9480.0, 47.0, 56.9, 4400.0, 0.012,
                                    cage_points=((0.0, 1500.0, 0.0), (0.003, 1500.0, 0.0), (0.003, 1500.0, 0.0),
                                                 (0.008, 3000.0, 0.0))),
    "hard stop": ImpactChain(1.32, 0.098, 3000.0, 5.0, 4.0, 4400.0, 0.012),
}


SINGLE_SPRING_CAGE = {name: ch for name, ch in LOSSY.items() if not ch.cage_points}
"""The lossy chains whose cage's stored energy can be read off its force (one spring)."""


@pytest.mark.parametrize("chain", SINGLE_SPRING_CAGE.values(), ids=SINGLE_SPRING_CAGE.keys())
def test_energy_goes_only_to_the_dampers_the_wall_s_friction_and_the_stops(chain):
    """``E0 - E(t)`` is the work of the dampers and of friction (trapezoid on the samples, within
    5e-5 of the impact's energy a step and 5e-4 in all), plus a loss at each inelastic stop and,
    where a damped cage lets go, the energy its spring still holds: its force ``k_c x_a + c_c x_a'``
    is zero there, so ``x_a = -c_c x_a' / k_c`` and ``k_c x_a^2 / 2`` goes to its damper."""
    r = impact_response(chain, SPEED)
    e0 = 0.5 * chain.total_mass_kg * SPEED ** 2
    p = _dissipated_power(chain, r)
    v_a = _sliding_velocity(chain, r)
    dt = np.diff(r.t)
    balance = np.diff(_energy(chain, r)) + 0.5 * (p[1:] + p[:-1]) * dt  # 0 but at the stops and the release
    stop = np.array([_on_a_stop(chain, r.q[i], r.q[i + 1]) for i in range(len(r.q) - 1)])
    release = (r.deflection[:-1] > 0.0) & (r.deflection[1:] == 0.0)
    assert stop.any() and release.sum() == 1
    assert np.all(balance[stop] < 0.0)
    # (the cage's damper works up to the release: its power at the release sample, still touching)
    at_release = balance[release] + 0.5 * chain.cage_damping_n_s_m * v_a[1:][release] ** 2 * dt[release]
    x_a = -chain.cage_damping_n_s_m * v_a[1:][release] / chain.cage_stiffness_n_m
    assert at_release == pytest.approx(-0.5 * chain.cage_stiffness_n_m * x_a ** 2, abs=1e-5 * e0)
    rest = ~stop & ~release
    assert np.max(np.abs(balance[rest])) <= 5e-5 * e0
    assert abs(np.sum(balance[rest])) <= 5e-4 * e0


@pytest.mark.parametrize("chain", LOSSY.values(), ids=LOSSY.keys())
def test_momentum_along_the_impact_changes_by_the_cage_impulse_alone(chain):
    """``d/dt (M_b v_b + m_a v_a) = -N`` in every piece (the absorber, its stops and the wall's
    friction are internal or across the impact), so ``M (v - v_com(t))`` is the cage's impulse so far."""
    r = impact_response(chain, SPEED)
    m = chain.total_mass_kg
    impulse = _cumulative_trapezoid(r.deflection, r.t)
    assert np.max(np.abs(m * (SPEED - r.v_com) - impulse)) <= 2e-3 * m * SPEED
    assert impulse[-1] == pytest.approx(m * SPEED * (1 + r.restitution), rel=2e-3)
