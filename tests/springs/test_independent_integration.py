"""The recommended springs against an independent integration of the full equations.

The reference here is written from the Lagrangian in the coordinates the package does not use:
the body's position ``x`` along the impact and each arm's own compression ``q``, ``n`` arms at
``alpha`` to the impact, their cages sliding along the wall. Each sliding part sits at
``(x - q cos(alpha), q sin(alpha))`` relative to where it was (across the impact it moves as
the arm goes in), so

    T = M_b x'^2 / 2 + n m_a ((x' - q' cos a)^2 + (q' sin a)^2) / 2,

the cage (a lossless spring ``k_c`` per cage, the sizing's default) pushes with
``F_c = k_c max(x - q cos a, 0)``, the absorber with ``F0 + k q + c q'`` and the wall's friction
(Coulomb, ``mu``) against the cage's sideways motion. The arm is held (``q' = 0``) on its outer
stop while the reaction the stop must give stays positive, and by friction while the reaction
stays within ``n mu F_c sin a``. scipy's ``solve_ivp`` integrates it with event location; nothing
of ``arq_bench.springs`` but the request and the recommendation is used.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from arq_bench.spec import load_spec
from arq_bench.springs.design import Spring, evaluate, recommend, request_from_spec
from arq_bench.springs.model import ImpactChain, impact_response

RETURN_SHARE = 0.02
"""The arm is back at nominal once its compression stays below 2 % of the stroke (the package's definition)."""
OPTS = dict(rtol=1e-10, atol=1e-13, max_step=2e-5)


def integrate(mass, m_a, n, alpha_deg, k, c, f0, k_cage, stroke, v, mu=0.0, t_end=1.0):
    """The impact of ``n`` arms (per arm ``k``, ``c``, ``f0``, ``stroke``) at ``v``; returns its figures."""
    a = math.radians(alpha_deg)
    ca, sa = math.cos(a), math.sin(a)
    mq = np.array([[mass, -n * m_a * ca], [-n * m_a * ca, n * m_a]])  # of (x, q), from T

    def cage(x, q):
        return k_cage * max(x - q * ca, 0.0)

    def slide_acc(z, s):  # s: the sign of q' over the phase (the phase ends where q' = 0)
        x, _, q, qd = z
        fc = cage(x, q)
        fq = n * (fc * ca - (f0 + k * q + c * qd) - s * mu * fc * sa)
        return np.linalg.solve(mq, [-n * fc, fq])

    def reaction(z, q_h):
        """What the stop (or friction) must add to the arms' equation to keep ``q = q_h``; and ``F_c``."""
        fc = cage(z[0], q_h)
        return n * m_a * ca * n * fc / mass - n * (fc * ca - f0 - k * q_h), fc

    ts, qs, acc = [], [], []
    leaves = [0.0]
    t, y, mode, q_h, s = 0.0, np.array([0.0, v]), "held", 0.0, 1
    hard = False
    for _ in range(200):
        if mode == "held":
            def go_in(_t, z, q_h=q_h):  # the stop would have to pull, or friction cannot hold it in
                r, fc = reaction(z, q_h)
                return -r - n * mu * fc * sa

            def go_out(_t, z, q_h=q_h):  # friction cannot hold it out (no outer stop here)
                r, fc = reaction(z, q_h)
                return r - n * mu * fc * sa if q_h > 0 else -1.0

            def off(_t, z, q_h=q_h):
                return z[0] - q_h * ca

            go_in.terminal = go_out.terminal = off.terminal = True
            go_in.direction = go_out.direction = 1
            off.direction = -1
            if go_in(t, y) > 0 or go_out(t, y) > 0:
                mode, s = "slide", 1 if go_in(t, y) > 0 else -1
                y = np.array([y[0], y[1], q_h, 0.0])
                continue
            sol = solve_ivp(lambda _t, z, q_h=q_h: [z[1], -n * cage(z[0], q_h) / mass], (t, t_end), y,
                            events=[go_in, go_out, off], **OPTS)
            ts.append(sol.t)
            qs.append(np.full(sol.t.size, q_h))
            acc.append(np.array([n * cage(x, q_h) / mass for x in sol.y[0]]))
            if sol.status != 1:
                break
            which = next(i for i, te in enumerate(sol.t_events) if te.size)
            t, z = sol.t_events[which][0], sol.y_events[which][0]
            if which == 2:
                leaves.append(t)
                if q_h == 0.0:
                    break  # the cage leaves with the arm at rest
                mode, s, y = "slide", -1, np.array([z[0], z[1], q_h, 0.0])
                continue
            mode, s, y = "slide", 1 if which == 0 else -1, np.array([z[0], z[1], q_h, 0.0])
            continue

        def home(_t, z):
            return z[2]

        def bottom(_t, z):
            return stroke - z[2]

        def still(_t, z):  # q' = 0: held (by friction on the wall), or turning
            return z[3]

        def leave(_t, z):
            return z[0] - z[2] * ca

        home.terminal = bottom.terminal = still.terminal = True
        home.direction, bottom.direction, still.direction, leave.direction = -1, -1, -s, -1
        def rhs(_t, z, s=s):
            xdd, qdd = slide_acc(z, s)
            return [z[1], xdd, z[3], qdd]

        sol = solve_ivp(rhs, (t, t_end), y, events=[home, bottom, still, leave], **OPTS)
        ts.append(sol.t)
        qs.append(sol.y[2])
        acc.append(np.array([-slide_acc(z, s)[0] for z in sol.y.T]))
        leaves += list(sol.t_events[3])
        if sol.status != 1:
            break
        which = next(i for i, te in enumerate(sol.t_events[:3]) if te.size)
        t, z = sol.t_events[which][0], sol.y_events[which][0]
        if which == 1:
            hard = True
            break
        if which == 0:  # back on the outer stop, inelastic: the momentum along the impact is kept
            y = np.array([z[0], (mq[0] @ [z[1], z[3]]) / mass])
            if z[0] <= 0.0:
                break  # the cage is off the wall: the vehicle flies away, the arm at rest
            mode, q_h = "held", 0.0
            continue
        mode, q_h, y = "held", z[2], np.array([z[0], z[1]])
    t = np.concatenate(ts)
    q = np.concatenate(qs)
    lvl = RETURN_SHARE * stroke
    above = np.flatnonzero(q > lvl)
    j = above[-1] if above.size else None
    if hard:  # (integrated only up to the hard stop: the arm has not returned)
        ret = None
    else:
        ret = 0.0 if j is None else t[j] + (q[j] - lvl) / (q[j] - q[j + 1]) * (t[j + 1] - t[j])
    return {"peak_m": float(q.max()), "decel_m_s2": float(np.max(np.abs(np.concatenate(acc)))),
            "contact_s": float(max(leaves)), "return_s": ret, "hard_stop": hard}


THRESHOLD_SAFETY = 1.5 * 0.1
"""The detection margin the sizing promises by default: 1.5 x the detector's threshold 0.1."""
AGREE = 0.05

# (contact, speed m/s, stroke m, slowest collision to detect m/s): the corners of 1.5-4 m/s and
# 8-20 mm for one and two arms. At 4 m/s a spring that uses 90 % of its stroke reaches only
# d = 0.11 at 0.5 m/s (1/8 of the speed): those requests detect from 0.8 m/s.
GRID = [("one_arm", 1.5, 0.008, 0.5), ("one_arm", 1.5, 0.020, 0.5), ("one_arm", 4.0, 0.008, 0.8),
        ("one_arm", 4.0, 0.020, 0.8), ("two_arms", 1.5, 0.008, 0.5), ("two_arms", 1.5, 0.020, 0.5),
        ("two_arms", 4.0, 0.008, 0.8), ("two_arms", 4.0, 0.020, 0.8)]
IDS = [f"{g[0]}-{g[1]}-{g[2] * 1e3:g}mm" for g in GRID]
CASES = [g[:3] for g in GRID]


@pytest.fixture(scope="module")
def spec():
    return load_spec()


@pytest.fixture(scope="module")
def recommended(spec):
    """Each request of the grid, its recommendation and the reference integration of that spring."""
    out = {}
    for contact, v, stroke, slow in GRID:
        req = request_from_spec(spec, contact=contact, speed_m_s=v, stroke_m=stroke, detect_from_m_s=slow)
        if stroke > spec.geometry.stroke_m:
            # The paper's Hall chain (6 x 3 mm magnet at 2.5 mm) cannot read a 20 mm stroke: it reads its own
            # rest above the threshold on the motors' ripple (tests/parts/test_hall.py). The grid tests the
            # impact model, so those corners are sized on d alone, as for a chain designed for the stroke.
            req = replace(req, hall=None)
        rec = recommend(req, suggest=False)
        sp = rec.design.spring
        ref = integrate(req.vehicle_mass_kg, req.sliding_mass_kg, req.arms_in_contact, req.impact_angle_deg,
                        sp.stiffness_n_m, sp.damping_n_s_m, sp.preload_n, req.cage_stiffness_n_m, stroke, v)
        out[(contact, v, stroke)] = (req, rec, ref)
    return out


def _figures(design):
    r = design.response
    return {"peak_m": design.per_arm["peak_compression_m"], "decel_m_s2": r.peak_deceleration_m_s2,
            "contact_s": r.contact_duration_s, "return_s": r.return_time_s}


@pytest.mark.parametrize("contact,v,stroke", CASES, ids=IDS)
def test_recommended_spring_agrees_with_the_independent_integration(recommended, contact, v, stroke):
    req, rec, ref = recommended[(contact, v, stroke)]
    assert rec.feasible
    for key, value in _figures(rec.design).items():
        assert value == pytest.approx(ref[key], rel=AGREE), key


@pytest.mark.parametrize("contact,v,stroke", CASES, ids=IDS)
def test_no_recommendation_reaches_the_hard_stop_in_the_independent_integration(recommended, contact, v, stroke):
    req, rec, ref = recommended[(contact, v, stroke)]
    assert not ref["hard_stop"] and ref["peak_m"] < stroke
    # Nor just below the target speed's margin: the sizing's 10 % of the stroke is kept.
    assert ref["peak_m"] <= (1 - req.stroke_margin) * stroke * (1 + 1e-3)


@pytest.mark.parametrize("contact,v,stroke,slow", GRID, ids=IDS)
def test_every_recommendation_detects_collisions_down_to_its_detect_from_speed(recommended, contact, v, stroke, slow):
    req, rec, _ = recommended[(contact, v, stroke)]
    sp = rec.design.spring
    for speed in (slow, 0.5 * (slow + v)):  # one arm, head-on: d rises with the speed
        one = integrate(req.vehicle_mass_kg, req.sliding_mass_kg, 1, 0.0, sp.stiffness_n_m, sp.damping_n_s_m,
                        sp.preload_n, req.cage_stiffness_n_m, stroke, speed)
        assert one["peak_m"] / stroke >= THRESHOLD_SAFETY * (1 - 1e-3), speed
    assert rec.design.per_arm["detectable"]["with_margin_from_m_s"] <= slow


@pytest.mark.parametrize("mu", [0.25, 0.5])
@pytest.mark.parametrize("spring", [Spring(4336.0, 31.8, 5.2), Spring(20000.0, 5.0, 0.5)], ids=["soft", "stiff"])
def test_two_arm_impact_on_a_wall_with_friction_agrees_with_the_independent_integration(spec, mu, spring):
    """The cages stick and slip on the wall (the arm held by friction, then sliding again)."""
    req = replace(request_from_spec(spec, contact="two_arms"), wall_friction=mu)
    d = evaluate(req, spring, analyse=False)
    ref = integrate(req.vehicle_mass_kg, req.sliding_mass_kg, 2, req.impact_angle_deg, spring.stiffness_n_m,
                    spring.damping_n_s_m, spring.preload_n, req.cage_stiffness_n_m, req.stroke_m, req.speed_m_s, mu=mu)
    assert any(p.startswith("held@friction") for p in d.response.pieces)
    for key, value in _figures(d).items():
        assert value == pytest.approx(ref[key], rel=AGREE), key


def test_friction_takes_compression_from_the_two_arm_impact(spec):
    """A check of the reference itself: on a rough wall the arms go in less than on a slippery one."""
    req = request_from_spec(spec, contact="two_arms")
    args = (req.vehicle_mass_kg, req.sliding_mass_kg, 2, 45.0, 4336.0, 31.8, 5.2, req.cage_stiffness_n_m,
            req.stroke_m, req.speed_m_s)
    assert integrate(*args, mu=0.5)["peak_m"] < integrate(*args, mu=0.25)["peak_m"] < integrate(*args)["peak_m"]


@pytest.mark.parametrize("share,reached", [(0.97, True), (1.03, False)], ids=["short", "long"])
def test_the_hard_stop_is_reached_where_the_independent_integration_bottoms(share, reached):
    """One arm head-on (the paper's 2.58 m/s wall), a stroke 3 % either side of the compression
    the reference reaches with all the travel it wants."""
    mass, m_a, k, c, f0, k_cage, v = 1.418, 0.098, 12000.0, 15.0, 4.0, 4400.0, 2.58
    peak = integrate(mass, m_a, 1, 0.0, k, c, f0, k_cage, 1.0, v)["peak_m"]
    ref = integrate(mass, m_a, 1, 0.0, k, c, f0, k_cage, share * peak, v)
    r = impact_response(ImpactChain(mass - m_a, m_a, k, c, f0, k_cage, share * peak), v)
    assert ref["hard_stop"] is reached and r.hard_stop_reached is reached
    assert r.peak_compression_m == pytest.approx(min(share, 1.0) * peak, rel=1e-3)
