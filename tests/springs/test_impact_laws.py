"""The impact model's recorded response against Newton's second law, the regimes the arm must
pass through, and the independent integration of ``test_independent_integration``.

Each law is read off what the model records, sample by sample: in a piece where the arm is held
the whole vehicle ``M`` is carried by the cage alone; while the arm slides head-on the body
``M_b`` is carried by the absorber alone.
"""

from __future__ import annotations

import numpy as np
import pytest
from test_impact_model import _dissipated_power, _energy, _on_a_stop
from test_independent_integration import integrate

from arq_bench.springs.model import ImpactChain, impact_response

SPEED = 2.58
"""The paper's one-arm wall speed (m/s)."""

PROGRESSIVE = ((0.0, 1500.0, 0.0), (0.003, 1500.0, 0.0), (0.003, 1500.0, 0.0), (0.008, 3000.0, 0.0))
"""Undamped cage points ``(gap, k, c)``: one at the tip, a pair 3 mm behind, one at 8 mm."""


def _cage_deflection(points, force: np.ndarray) -> np.ndarray:
    """``x_a`` from the force ``sum k_i (x_a - gap_i)+`` of undamped points (piecewise linear, rising)."""
    gap, k, _ = (np.array(col) for col in zip(*points))
    knots = np.append(np.unique(gap), gap.max() + 1.0)
    return np.interp(force, [float(np.sum(k * np.maximum(x - gap, 0.0))) for x in knots], knots)


HELD = {
    "damped cage": ImpactChain(1.32, 0.098, 12000.0, 15.0, 1e4, 4400.0, 0.012, 30.0),
    "progressive cage": ImpactChain(1.32, 0.098, 12000.0, 15.0, 1e4, 4400.0, 0.012, cage_points=PROGRESSIVE),
}


@pytest.mark.parametrize("chain", HELD.values(), ids=HELD.keys())
def test_a_held_arm_s_vehicle_decelerates_by_the_cage_force_over_its_whole_mass(chain):
    """A preload no push reaches: ``M a = N`` at every sample (the deeper cage points' offsets included)."""
    r = impact_response(chain, 3.0)
    assert set(r.pieces) <= {"held@rest", "held@rest/1", "held@rest/2", "held@rest/3"}
    assert np.allclose(chain.total_mass_kg * r.deceleration, r.deflection, rtol=1e-9, atol=1e-9)


HEAD_ON = {
    "within the stroke": ImpactChain(1.32, 0.098, 40000.0, 10.0, 10.0, 4400.0, 0.012),
    "damped cage": ImpactChain(1.32, 0.098, 12000.0, 15.0, 4.0, 4400.0, 0.012, 30.0),
    "progressive cage": ImpactChain(1.32, 0.098, 9480.0, 47.0, 56.9, 4400.0, 0.012, cage_points=PROGRESSIVE),
}


@pytest.mark.parametrize("chain", HEAD_ON.values(), ids=HEAD_ON.keys())
def test_the_body_decelerates_by_the_absorber_force_over_its_mass(chain):
    """Head-on and short of the hard stop the absorber alone pushes on the body: ``M_b a = F_abs``
    (held on the outer stop, the force the arm passes on)."""
    r = impact_response(chain, 2.0)
    assert not r.hard_stop_reached
    assert np.allclose(chain.body_mass_kg * r.deceleration, r.force, rtol=1e-9, atol=1e-9)


def test_the_arm_goes_through_held_sliding_in_contact_sliding_free():
    """Head-on within the stroke: held on its outer stop until the push beats the preload, then
    sliding with the cage on the wall; a damped cage lets go while the arm is still in (its force
    ``k_c x_a + c_c x_a'`` reaches zero first), and the arm returns free."""
    r = impact_response(HEAD_ON["damped cage"], SPEED)
    last_touch = np.flatnonzero(r.deflection > 0.0)[-1]
    assert r.q[last_touch + 1] > 0.0  # the arm still in when the cage has let go
    assert r.pieces == ["held@rest", "contact", "free"]


def test_an_arm_on_its_hard_stop_is_held_there():
    r = impact_response(ImpactChain(1.32, 0.098, 3000.0, 5.0, 4.0, 4400.0, 0.012), SPEED)
    assert r.hard_stop_reached and "held@stroke" in r.pieces and "held@friction" not in r.pieces
    at_stop = np.flatnonzero(r.q >= 0.012)
    assert at_stop.size and np.all(r.q[at_stop] == 0.012)  # held, not past it


def test_a_rough_wall_holds_the_arm_between_its_stops():
    """Two arms at 45 deg, the cages sticking on the wall (mu 0.5): the arm stops in mid-travel."""
    ch = ImpactChain(1.222, 0.196, 40000.0, 10.0, 1.0, 8800.0, 0.0085, sideways_ratio=1.0, wall_friction=0.5)
    r = impact_response(ch, SPEED)
    assert "held@friction" in r.pieces and not r.hard_stop_reached


def test_a_progressive_cage_s_pieces_count_its_engaged_points_and_the_deepest_it_reached():
    """The pieces name how many point groups (by gap: 0, 3 and 8 mm) touch, the tip alone first;
    the deepest gap engaged is the largest one the cage's deflection passed (read off its force)."""
    r = impact_response(HEAD_ON["progressive cage"], 2.0)
    deepest = _cage_deflection(PROGRESSIVE, r.deflection).max()
    gaps = sorted({g for g, _, _ in PROGRESSIVE})
    assert r.deepest_engaged_gap_m == max(g for g in gaps if g < deepest) > 0.0
    counts = {int(p.rsplit("/", 1)[1]) for p in r.pieces}
    assert max(counts) == sum(g < deepest for g in gaps) and {1, 2} <= counts
    assert r.pieces[0] == "held@rest/1"


def test_a_response_not_over_by_the_time_limit_has_no_end_figures():
    """The docstring's contract: what is not over by ``max_time_s`` is None."""
    r = impact_response(HEAD_ON["damped cage"], SPEED, max_time_s=0.01)
    assert r.contact_duration_s is None and r.rebound_speed_m_s is None
    assert r.restitution is None and r.return_time_s is None


AGAINST_THE_REFERENCE = {
    # (M, m_a, k, c, F0, k_c, stroke)
    "long contact piece": (1.418, 0.098, 40000.0, 10.0, 10.0, 4400.0, 0.02),
    "no preload": (1.418, 0.098, 12000.0, 15.0, 0.0, 4400.0, 0.02),
}
"""A stiff spring on a soft cage, whose contact piece lasts more than one segment of the model's
grid (400 steps of its fastest mode); and an arm with no preload, whose return to the outer stop
is only approached (the model counts it back within 2e-5 of the stroke)."""


@pytest.mark.parametrize("args", AGAINST_THE_REFERENCE.values(), ids=AGAINST_THE_REFERENCE.keys())
def test_figures_agree_with_the_independent_integration(args):
    mass, m_a, k, c, f0, k_cage, stroke = args
    ref = integrate(mass, m_a, 1, 0.0, k, c, f0, k_cage, stroke, SPEED)
    r = impact_response(ImpactChain(mass - m_a, m_a, k, c, f0, k_cage, stroke), SPEED)
    assert not ref["hard_stop"] and not r.hard_stop_reached
    assert r.peak_compression_m == pytest.approx(ref["peak_m"], rel=1e-4)
    assert r.peak_deceleration_m_s2 == pytest.approx(ref["decel_m_s2"], rel=1e-4)
    assert r.contact_duration_s == pytest.approx(ref["contact_s"], rel=1e-4)
    assert r.return_time_s == pytest.approx(ref["return_s"], rel=1e-4)


def test_friction_opposes_the_compression_rate_when_cage_points_engage_mid_slide():
    """A progressive cage on a rough wall with a light preload: points engage while the arm slides
    (the sense of ``q'`` taken from the state, not from a held piece). Energy changes only by the
    dampers' and friction's work but at the inelastic stops (``test_impact_model``'s balance)."""
    points = ((0.0, 3000.0, 0.0), (0.002, 3000.0, 0.0), (0.002, 3000.0, 0.0), (0.005, 6000.0, 0.0))
    ch = ImpactChain(1.222, 0.196, 8672.0, 20.0, 1.0, 8800.0, 0.0085, sideways_ratio=1.0, wall_friction=0.25,
                     cage_points=points)
    r = impact_response(ch, SPEED)
    assert r.pieces[1:3] == ["contact/1", "contact/2"]
    e0 = 0.5 * ch.total_mass_kg * SPEED ** 2
    p = _dissipated_power(ch, r)
    balance = np.diff(_energy(ch, r)) + 0.5 * (p[1:] + p[:-1]) * np.diff(r.t)
    stop = np.array([_on_a_stop(ch, r.q[i], r.q[i + 1]) for i in range(len(r.q) - 1)])
    assert np.max(np.abs(balance[~stop])) <= 5e-5 * e0


def _held_runs(r, lo: float, hi: float) -> np.ndarray:
    """Samples where the compression is the same as the sample before (the arm held), within ``(lo, hi]``."""
    same = np.r_[False, r.q[1:] == r.q[:-1]]
    return np.flatnonzero(same & (r.q > lo) & (r.q <= hi))


ON_THE_STOP = {
    "head-on": ImpactChain(1.32, 0.098, 40000.0, 10.0, 10.0, 4400.0, 0.012),
    "sliding on a rough wall": ImpactChain(1.32, 0.098, 12000.0, 0.0, 20.0, 4400.0, 0.012, sideways_ratio=1.0,
                                           wall_friction=0.3),
}


@pytest.mark.parametrize("chain", ON_THE_STOP.values(), ids=ON_THE_STOP.keys())
def test_the_arm_leaves_its_outer_stop_when_the_push_reaches_the_preload_and_friction(chain):
    """The held arm passes ``N M_b / M`` to the body; it gives way when that reaches ``F0 + mu s N``
    (the sample at the switch is the first of the sliding piece, still at ``q = 0``)."""
    r = impact_response(chain, SPEED)
    i = np.flatnonzero(r.q > 0.0)[0] - 1
    push = r.deflection[i] * chain.body_mass_kg / chain.total_mass_kg
    assert push == pytest.approx(chain.preload_n + chain.friction_ratio * r.deflection[i], rel=1e-8)
    assert np.all(r.deflection[:i] * chain.body_mass_kg / chain.total_mass_kg
                  <= chain.preload_n + chain.friction_ratio * r.deflection[:i] + 1e-9)


def test_the_arm_leaves_its_hard_stop_when_the_push_falls_to_the_spring_force_there():
    ch = ImpactChain(1.32, 0.098, 3000.0, 5.0, 4.0, 4400.0, 0.012)
    r = impact_response(ch, SPEED)
    j = _held_runs(r, 0.0, ch.stroke_m)[-1]  # the last sample on the stop: the switch
    push = r.deflection[j] * ch.body_mass_kg / ch.total_mass_kg
    assert r.q[j] == ch.stroke_m and r.q[j + 1] < ch.stroke_m
    assert push == pytest.approx(ch.preload_n + ch.stiffness_n_m * ch.stroke_m, rel=1e-8)


def test_an_arm_held_by_the_wall_pushes_with_its_spring_and_slips_when_friction_cannot_hold_it():
    """Held in mid-travel (``q' = 0``) the absorber's force is ``F0 + k q`` (no damper force); it
    moves again where ``|N M_b / M - F0 - k q|`` reaches the friction's ``mu s N``."""
    ch = ImpactChain(1.222, 0.196, 40000.0, 10.0, 1.0, 8800.0, 0.0085, sideways_ratio=1.0, wall_friction=0.5)
    r = impact_response(ch, SPEED)
    held = _held_runs(r, 0.0, ch.stroke_m * (1 - 1e-9))
    assert held.size > 3
    assert np.allclose(r.force[held], ch.preload_n + ch.stiffness_n_m * r.q[held], rtol=1e-12)
    j = held[-1]
    spring = ch.preload_n + ch.stiffness_n_m * r.q[j]
    excess = abs(r.deflection[j] * ch.body_mass_kg / ch.total_mass_kg - spring)
    assert excess == pytest.approx(ch.friction_ratio * r.deflection[j], rel=1e-6)

