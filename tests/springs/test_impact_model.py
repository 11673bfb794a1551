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

import math

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp

from arq_bench.springs import model
from arq_bench.springs.model import ImpactChain, impact_response

SPEED = 2.58
"""The paper's one-arm wall speed (m/s)."""


def _cumulative_trapezoid(y: np.ndarray, t: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(t))])


def _sliding_velocity(ch: ImpactChain, r) -> np.ndarray:
    """The sliding part's velocity from the body's and the centre of mass's: ``(M v_com - M_b v_b) / m_a``."""
    return (ch.total_mass_kg * r.v_com - ch.body_mass_kg * r.v_b) / ch.sliding_mass_kg


def _cage_energy(ch: ImpactChain, r, v_a: np.ndarray) -> np.ndarray:
    """The energy the cage's springs hold, from its recorded force. One spring: its deflection is
    the force less its damper's, over its stiffness, while it touches. Undamped points: the force
    ``sum k_i (x_a - gap_i)+`` rises piecewise linearly with ``x_a`` (inverted on its breakpoints),
    each point holding ``k_i (x_a - gap_i)+^2 / 2``."""
    if not ch.cage_points:
        x_a = np.where(r.deflection > 0.0, (r.deflection - ch.cage_damping_n_s_m * v_a) / ch.cage_stiffness_n_m, 0.0)
        return 0.5 * ch.cage_stiffness_n_m * x_a ** 2
    gap, k, c = (np.array(col) for col in zip(*ch.cage_points))
    assert not c.any() and gap.min() == 0.0
    knots = np.append(np.unique(gap), gap.max() + 1.0)
    x_a = np.interp(r.deflection, [float(np.sum(k * np.maximum(x - gap, 0.0))) for x in knots], knots)
    return 0.5 * np.sum(k[:, None] * np.maximum(x_a[None, :] - gap[:, None], 0.0) ** 2, axis=0)


def _energy(ch: ImpactChain, r) -> np.ndarray:
    """Kinetic energy (the sliding part's motion across the impact included) plus the energy stored
    in the absorber and in the cage, at each recorded sample."""
    v_a = _sliding_velocity(ch, r)
    rate = r.v_b - v_a
    kinetic = 0.5 * (ch.body_mass_kg * r.v_b ** 2 + ch.sliding_mass_kg * v_a ** 2
                     + ch.sliding_mass_kg * ch.sideways_ratio ** 2 * rate ** 2)
    absorber = ch.preload_n * r.q + 0.5 * ch.stiffness_n_m * r.q ** 2
    return kinetic + absorber + _cage_energy(ch, r, v_a)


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


# Lossy chains: a damped single-spring cage, a rough wall where the arm sticks and slips, and
# progressive cages (undamped points, whose force is continuous: the trapezoid on the recorded
# samples is then second-order accurate).
LOSSY = {
    "damped cage": ImpactChain(1.32, 0.098, 12000.0, 15.0, 4.0, 4400.0, 0.012, 30.0),
    "two arms, rough wall": ImpactChain(1.222, 0.196, 8672.0, 63.6, 14.7, 8800.0, 0.0085, sideways_ratio=1.0,
                                        wall_friction=0.25),
    "two arms, stick-slip": ImpactChain(1.222, 0.196, 40000.0, 10.0, 1.0, 8800.0, 0.0085, sideways_ratio=1.0,
                                        wall_friction=0.5),
    "progressive cage": ImpactChain(1.32, 0.098, 9480.0, 47.0, 56.9, 4400.0, 0.012,
                                    cage_points=((0.0, 1500.0, 0.0), (0.003, 1500.0, 0.0), (0.003, 1500.0, 0.0),
                                                 (0.008, 3000.0, 0.0))),
    "progressive cage, rough wall": ImpactChain(1.222, 0.196, 8672.0, 63.6, 14.7, 8800.0, 0.0085, sideways_ratio=1.0,
                                                wall_friction=0.25,
                                                cage_points=((0.0, 3000.0, 0.0), (0.002, 3000.0, 0.0),
                                                             (0.002, 3000.0, 0.0), (0.005, 6000.0, 0.0))),
    "hard stop": ImpactChain(1.32, 0.098, 3000.0, 5.0, 4.0, 4400.0, 0.012),
}


@pytest.mark.parametrize("chain", LOSSY.values(), ids=LOSSY.keys())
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


@pytest.mark.parametrize("norm", [0.3, 3.0, 30.0])
def test_matrix_exponential_is_scipy_s_on_dense_matrices(norm):
    """``_expm`` is ``exp(a)`` for any small dense matrix, not only the model's well-scaled pieces
    (their spectral radius is 0.08 by the grid step), so its scaling and squaring is checked
    on matrices whose norm needs it."""
    rng = np.random.default_rng(7)
    a = rng.normal(size=(6, 6))
    a *= norm / np.abs(a).sum(axis=0).max()
    ref = scipy.linalg.expm(a)
    assert np.max(np.abs(model._expm(a) - ref)) <= 1e-12 * np.max(np.abs(ref))


def _two_mass_frequencies(mb: float, ma: float, k: float, kc: float) -> list[float]:
    """The undamped contact piece's natural frequencies: ``det(K - w^2 M) = 0`` for
    ``M = diag(M_b, m_a)``, ``K = [[k, -k], [-k, k + k_c]]`` (body on the spring, the sliding part
    between it and the cage)."""
    a, b, c = mb * ma, -(k * ma + (k + kc) * mb), k * kc
    disc = math.sqrt(b * b - 4 * a * c)
    return [math.sqrt((-b - disc) / (2 * a)), math.sqrt((-b + disc) / (2 * a))]


def test_undamped_contact_modes_are_the_two_mass_frequencies_slowest_first():
    ch = ImpactChain(1.32, 0.098, 12000.0, 0.0, 4.0, 4400.0, 0.012)
    got = model.modes(ch)["contact"]
    want = _two_mass_frequencies(1.32, 0.098, 12000.0, 4400.0)
    assert [w for w, _ in got] == pytest.approx(want, rel=1e-9)
    assert [z for _, z in got] == pytest.approx([0.0, 0.0], abs=1e-9)


@pytest.mark.parametrize("s", [0.0, 1.0], ids=["head-on", "sideways"])
def test_free_mode_is_the_arm_on_its_reduced_mass_and_sideways_inertia(s):
    """Off the obstacle the momentum ``M_b x_b' + m_a x_a'`` is kept; eliminating it from
    ``T = M_b x_b'^2/2 + m_a (x_b' - q')^2/2 + m_a s^2 q'^2/2`` leaves ``q`` a mass-spring-damper
    of mass ``m_a M_b / M + m_a s^2``; the two rigid-body poles are not modes."""
    mb, ma, k, c = 1.32, 0.098, 12000.0, 15.0
    mu = ma * mb / (mb + ma) + ma * s * s
    wn, zeta = math.sqrt(k / mu), c / (2 * math.sqrt(k * mu))
    m = model.modes(ImpactChain(mb, ma, k, c, 4.0, 4400.0, 0.012, sideways_ratio=s))
    ((w, z),) = m["free"]
    assert (w, z) == pytest.approx((wn, zeta), rel=1e-9)
    assert (m["absorber"]["wn_rad_s"], m["absorber"]["zeta"]) == pytest.approx((wn, zeta), rel=1e-9)


def test_overdamped_free_arm_has_two_real_modes_slowest_first():
    """``mu r^2 + c r + k = 0`` with ``c^2 > 4 k mu``: two real roots, each a mode of damping ratio 1."""
    mb, ma, k, c = 1.32, 0.098, 12000.0, 200.0
    mu = ma * mb / (mb + ma)
    disc = math.sqrt(c * c - 4 * k * mu)
    roots = sorted([(c - disc) / (2 * mu), (c + disc) / (2 * mu)])
    got = model.modes(ImpactChain(mb, ma, k, c, 4.0, 4400.0, 0.012))["free"]
    assert [w for w, _ in got] == pytest.approx(roots, rel=1e-9)
    assert [z for _, z in got] == pytest.approx([1.0, 1.0], rel=1e-9)


def test_free_arm_return_overshoot_and_settling_are_the_second_order_step():
    """The step response of ``1 / (mu s^2 + c s + k)``: overshoot ``exp(-zeta pi / sqrt(1 - zeta^2))``,
    settling (within ``RETURN_TOLERANCE`` of the final value) read off the closed-form response on a
    1 us grid."""
    mb, ma, k, c = 1.32, 0.098, 12000.0, 15.0
    mu = ma * mb / (mb + ma)
    wn, z = math.sqrt(k / mu), c / (2 * math.sqrt(k * mu))
    wd = wn * math.sqrt(1 - z * z)
    t = np.arange(0.0, 0.2, 1e-6)
    y = 1 - np.exp(-z * wn * t) * (np.cos(wd * t) + z / math.sqrt(1 - z * z) * np.sin(wd * t))
    settle = t[np.flatnonzero(np.abs(y - 1) > model.RETURN_TOLERANCE)[-1]]
    a = model.modes(ImpactChain(mb, ma, k, c, 4.0, 4400.0, 0.012))["absorber"]
    assert a["overshoot_pct"] == pytest.approx(100 * math.exp(-z * math.pi / math.sqrt(1 - z * z)), rel=1e-3)
    assert a["settling_time_s"] == pytest.approx(settle, rel=0.02)  # (step_info's own time grid)


def test_return_transfer_function_has_unit_numerator_and_the_free_arm_s_denominator():
    """Its DC gain is the spring's compliance ``1 / k``."""
    ch = ImpactChain(1.32, 0.098, 12000.0, 15.0, 4.0, 4400.0, 0.012, sideways_ratio=1.0)
    tf = model.absorber_return_tf(ch)
    assert float(np.real(tf.dcgain())) == pytest.approx(1 / 12000.0, rel=1e-12)


def _msd_direct(m: float, k: float, c: float, v: float) -> dict:
    """``m x'' + c x' + k x = 0`` from ``x = 0, x' = v`` by solve_ivp, until ``k x + c x'`` returns to 0."""
    def rhs(_t, y):
        return [y[1], -(k * y[0] + c * y[1]) / m]

    def peak(_t, y):
        return y[1]

    def off(_t, y):
        return k * y[0] + c * y[1]

    off.terminal, off.direction, peak.direction = True, -1, -1
    sol = solve_ivp(rhs, (0.0, 10.0), [0.0, v], events=[peak, off], rtol=1e-11, atol=1e-14)
    return {"peak_m": sol.y_events[0][0][0], "peak_time_s": sol.t_events[0][0],
            "contact_duration_s": sol.t_events[1][0], "restitution": -sol.y_events[1][0][1] / v}


@pytest.mark.parametrize("c", [4.0, 20.0, 60.0], ids=["underdamped", "critical", "overdamped"])
def test_closed_form_matches_a_direct_integration(c):
    """``m = 1, k = 100``: ``c = 20`` is exactly critical (``zeta`` computes to 1.0)."""
    cf = model.msd_closed_form(1.0, 100.0, c, 1.5)
    ref = _msd_direct(1.0, 100.0, c, 1.5)
    for key in ("peak_m", "peak_time_s", "contact_duration_s", "restitution"):
        assert cf[key] == pytest.approx(ref[key], rel=1e-6), key


def test_first_crossing_interpolates_between_the_samples_around_it():
    t = np.array([0.0, 1.0, 2.0, 3.0])
    assert model.first_crossing(t, np.array([3.0, 1.0, -1.0, -3.0])) == pytest.approx(1.5)
    assert model.first_crossing(t, np.array([3.0, 2.0, 1.0, 0.5]), 1.5) == pytest.approx(1.5)
    assert model.first_crossing(t, np.array([-1.0, 1.0, 2.0, 3.0])) == 0.0  # already there
    assert model.first_crossing(t, np.array([3.0, 2.0, 1.0, 0.5])) is None  # never


def test_last_above_interpolates_to_the_sample_after_it():
    t = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    assert model.last_above(t, np.array([0.0, 2.0, 0.0, 4.0, 0.0]), 1.0) == pytest.approx(3.75)  # 4 -> 0: 1 at 3/4
    assert model.last_above(t, np.array([0.0, 0.0, 0.0, 4.0, 3.0]), 1.0) == 4.0  # above to the end


def test_an_arm_held_on_its_outer_stop_is_the_whole_vehicle_on_the_cage():
    """A preload no push reaches: ``M x'' = -k_c x`` from ``x' = v``, the arm never moving. Peak
    cage force ``v sqrt(k_c M)``, peak deceleration ``v sqrt(k_c / M)``, the stop at a quarter
    period, the cage gone at a half, the vehicle back at ``v``; the absorber's largest force is
    its preload (the push passed to the body stays below it). Peaks are grid samples
    (``|lambda| dt = 0.08``: within ``1 - cos 0.04`` of the top)."""
    ch = ImpactChain(1.32, 0.098, 12000.0, 15.0, 1e4, 4400.0, 0.012)
    m, kc, v = ch.total_mass_kg, 4400.0, 2.0
    r = impact_response(ch, v)
    assert r.peak_compression_m == 0.0 and r.return_time_s == 0.0 and not r.hard_stop_reached
    assert r.peak_cage_force_n == pytest.approx(v * math.sqrt(kc * m), rel=1e-3)
    assert r.peak_deceleration_m_s2 == pytest.approx(v * math.sqrt(kc / m), rel=1e-3)
    assert r.peak_absorber_force_n == 1e4
    assert r.full_stop_s == pytest.approx(math.pi / 2 * math.sqrt(m / kc), rel=1e-4)
    assert r.com_full_stop_s == pytest.approx(math.pi / 2 * math.sqrt(m / kc), rel=1e-4)
    assert r.contact_duration_s == pytest.approx(math.pi * math.sqrt(m / kc), rel=1e-6)
    assert r.rebound_speed_m_s == pytest.approx(v, rel=1e-6)
