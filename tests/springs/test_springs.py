"""Spring sizing (issue 6): the impact model against closed forms, the sizing's constraints,
identification, the rig check, the spec writer and the command line."""

from __future__ import annotations

import json
import math
import shutil

import control
import numpy as np
import pytest

from arq_bench.cli import main
from arq_bench.spec import load_spec
from arq_bench.springs import design, identify, model
from arq_bench.springs.design import Spring, chain_of, evaluate, recommend, request_from_spec
from arq_bench.springs.model import ImpactChain, impact_response, msd_closed_form
from arq_bench.workspace import MARKER, default_spec_path


@pytest.fixture(scope="module")
def spec():
    return load_spec()


@pytest.fixture(scope="module")
def req(spec):
    return request_from_spec(spec)


@pytest.fixture(scope="module")
def rec(req):
    return recommend(req)


def test_grid_response_is_control_forced_response():
    ch = ImpactChain(1.32, 0.098, 12000.0, 15.0, 4.0, 4400.0, 0.012)
    sys = model.contact_system(ch)
    dt = 1e-4
    phi = model._transition_stack(sys, dt)
    x0 = np.array([0.001, 2.0, 0.0005, 2.5])
    t = np.arange(model.SEGMENT_STEPS + 1) * dt
    u = np.array([4.0, 1.5])  # the preload and an engaged cage point's offset
    ref = control.forced_response(sys, t, np.tile(u[:, None], t.size), X0=x0).states
    ours = (phi @ np.append(x0, u))[:, :-2].T
    assert np.allclose(ours, ref, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("zeta", [0.2, 1.0, 2.0], ids=["underdamped", "critical", "overdamped"])
def test_peak_duration_rebound_match_the_closed_form(zeta):
    # The ideal absorber: a light sliding part, a stiff cage, no preload.
    m, k, v = 1.4, 15000.0, 2.0
    c = 2 * zeta * math.sqrt(k * m)
    r = impact_response(ImpactChain(m, 1e-3 * m, k, c, 0.0, 1000 * k, 1.0), v)
    cf = msd_closed_form(m * 1.001, k, c, v)
    assert r.peak_compression_m == pytest.approx(cf["peak_m"], rel=0.01)
    assert r.contact_duration_s == pytest.approx(cf["contact_duration_s"], rel=0.02)
    assert r.restitution == pytest.approx(cf["restitution"], rel=0.01)


def test_closed_form_is_continuous_through_critical_damping():
    a = msd_closed_form(1.0, 100.0, 2 * 10 * 0.999999, 1.0)
    b = msd_closed_form(1.0, 100.0, 2 * 10 * 1.000001, 1.0)
    for key in a:
        assert a[key] == pytest.approx(b[key], rel=1e-3)


@pytest.mark.parametrize("cage_damping", [0.0, 10.0, 40.0, 200.0])
def test_contact_duration_of_a_held_arm_is_the_cage_contact_in_closed_form(cage_damping):
    # A preload no push reaches: the whole vehicle on the (Kelvin-Voigt) cage, which lets go when
    # its force k_c x + c_c x' returns to zero. (Before the cage's event compared metres with
    # newtons the undamped contact ended on the last grid sample still touching: 0.69 % short.)
    ch = ImpactChain(1.32, 0.098, 12000.0, 15.0, 1e4, 4400.0, 0.012, cage_damping)
    r = impact_response(ch, 2.0)
    cf = msd_closed_form(ch.total_mass_kg, 4400.0, cage_damping, 2.0)
    assert r.pieces == ["held@rest"]
    assert r.contact_duration_s == pytest.approx(cf["contact_duration_s"], rel=1e-6)
    assert r.restitution == pytest.approx(cf["restitution"], rel=1e-5)  # the cage's spring energy kept


@pytest.mark.parametrize("k", [12000.0, 5e6])
def test_discretisation_is_control_sample_system(k):
    ch = ImpactChain(1.32, 0.098, k, 15.0, 4.0, 4400.0, 0.012, sideways_ratio=1.0, wall_friction=0.25)
    sys = model.contact_system(ch)
    dt = model._grid_dt(sys)
    aug = np.block([[sys.A, sys.B], [np.zeros((2, 6))]])
    ref = control.sample_system(control.ss(aug, np.zeros((6, 1)), np.eye(6), np.zeros((6, 1))), dt, method="zoh").A
    assert np.allclose(model._expm(aug * dt), ref, rtol=1e-10, atol=1e-12)


def test_undamped_series_chain_stops_in_a_quarter_period():
    m, ks, kc, v = 1.4, 15000.0, 4400.0, 2.0
    keff = 1 / (1 / ks + 1 / kc)
    r = impact_response(ImpactChain(m, 1e-3 * m, ks, 0.0, 0.0, kc, 1.0), v)
    assert r.full_stop_s == pytest.approx(math.pi / 2 * math.sqrt(m / keff), rel=0.01)
    assert r.peak_cage_force_n == pytest.approx(v * math.sqrt(keff * m), rel=0.01)
    assert r.restitution == pytest.approx(1.0, abs=0.02)


def _cage_force(chain, xa, va):
    """The progressive cage's force law, per point: each point past its gap pushes, none pulls."""
    g, k, c = (np.array(col) for col in zip(*chain.cage_groups))
    return float(np.where(xa > g, np.maximum(k * (xa - g) + c * va, 0.0), 0.0).sum())


def _ivp_impact(chain, v):
    """The same impact by direct integration (scipy solve_ivp, events for the arm leaving and
    coming back to its outer stop): the vehicle held on the cage, then the arm sliding."""
    from scipy.integrate import solve_ivp

    mb, ma, k, c, f0 = (chain.body_mass_kg, chain.sliding_mass_kg, chain.stiffness_n_m, chain.damping_n_s_m,
                        chain.preload_n)
    m = mb + ma
    opts = dict(max_step=2e-5, rtol=1e-10, atol=1e-12)

    def leave(t, y):
        return _cage_force(chain, y[0], y[1]) * mb / m - f0

    def off(t, y):  # the cage has let go (held the whole time)
        return y[0] + 1.0 if y[1] > 0 else _cage_force(chain, y[0], y[1]) - 1e-9

    leave.terminal = off.terminal = True
    leave.direction, off.direction = 1, -1
    s1 = solve_ivp(lambda t, y: [y[1], -_cage_force(chain, y[0], y[1]) / m], (0, 0.5), [0.0, v],
                   events=[leave, off], **opts)
    if s1.t_events[1].size:
        return {"peak_m": 0.0, "restitution": -s1.y_events[1][0][1] / v}

    def slide(t, y):
        fa = f0 + k * (y[0] - y[2]) + c * (y[1] - y[3])
        return [y[1], -fa / mb, y[3], (fa - _cage_force(chain, y[2], y[3])) / ma]

    def back(t, y):
        return y[0] - y[2] - 1e-9

    back.terminal, back.direction = True, -1
    t1, (xa, va) = s1.t_events[0][0], s1.y_events[0][0]
    s2 = solve_ivp(slide, (t1, 0.5), [xa, va, xa, va], events=back, **opts)
    t = np.concatenate([s1.t, s2.t])
    q = np.concatenate([np.zeros(s1.t.size), s2.y[0] - s2.y[2]])
    vcom = np.concatenate([s1.y[1], (mb * s2.y[1] + ma * s2.y[3]) / m])
    i = int(np.flatnonzero(vcom <= 0)[0])
    lvl = model.RETURN_TOLERANCE * chain.stroke_m
    j = int(np.flatnonzero(q > lvl)[-1])
    return {"peak_m": q.max(), "stop_s": t[i - 1] + vcom[i - 1] / (vcom[i - 1] - vcom[i]) * (t[i] - t[i - 1]),
            "return_s": t[j] + (q[j] - lvl) / (q[j] - q[j + 1]) * (t[j + 1] - t[j])}


def _spec_cage_chain(spec, req, spring):
    return chain_of(design.replace(req, cage_points=design.spec_cage_points(spec)), spring)


def test_spec_cage_points_follow_the_cage_geometry(spec):
    from arq_bench.model.assembly import CAGE_SEGMENTS

    g = spec.geometry
    big_r = g.cage_arc_radius_m - g.cage_band_height_m / 2
    step = 2 * math.radians(g.cage_arc_half_angle_deg) / CAGE_SEGMENTS
    pts = design.spec_cage_points(spec)
    assert len(pts) == CAGE_SEGMENTS and pts[0][0] == 0.0 and pts[1][0] > 0.0  # one sphere on the tip
    for i in (1, 2):  # the pairs either side, symmetric
        want = big_r * (1 - math.cos(i * step))
        assert pts[2 * i - 1][0] == pytest.approx(want) and pts[2 * i][0] == pytest.approx(want)
    assert all(p[1:] == (spec.contact.stiffness_n_m, spec.contact.damping_n_s_m) for p in pts)
    at45 = design.spec_cage_points(spec, 45.0)
    assert at45[0][0] == 0.0 and 0.0 < at45[1][0] < pts[1][0]  # two spheres either side of the 45 deg line


@pytest.mark.parametrize("spring,v", [(Spring(9480.0, 47.0, 56.9), 2.55), (Spring.of_spec(load_spec()), 1.8),
                                      (Spring(30000.0, 10.0, 2.0), 3.5)], ids=["recommended", "spec", "stiff"])
def test_progressive_cage_matches_a_direct_integration(spec, req, spring, v):
    ch = _spec_cage_chain(spec, req, spring)
    r = impact_response(ch, v)
    ref = _ivp_impact(ch, v)
    assert len(set(r.pieces)) > 3 and r.deepest_engaged_gap_m > 0.0  # spheres engaged one after the other
    assert r.peak_compression_m == pytest.approx(ref["peak_m"], rel=0.01)
    assert r.com_full_stop_s == pytest.approx(ref["stop_s"], rel=0.005)
    assert r.return_time_s == pytest.approx(ref["return_s"], rel=0.005)


def test_progressive_cage_with_the_arm_held_rebounds_as_the_direct_integration(spec, req):
    # A preload no push reaches: the whole vehicle on the cage, the points letting go one by one
    # (the deepest first: per point, a point stops pushing when k (x - gap) + c x' reaches 0).
    ch = _spec_cage_chain(spec, req, Spring(10500.0, 15.0, 1e4))
    r = impact_response(ch, 2.0)
    ref = _ivp_impact(ch, 2.0)
    assert r.peak_compression_m == 0.0 and r.deepest_engaged_gap_m > 0.015
    assert r.restitution == pytest.approx(ref["restitution"], rel=0.01)


def test_one_point_progressive_cage_is_the_single_spring(spec):
    one = ImpactChain(1.32, 0.098, 12000.0, 15.0, 4.0, 4400.0, 0.012, 30.0)
    pts = design.replace(one, cage_points=((0.0, 4400.0, 30.0),))
    a, b = impact_response(one, 2.58), impact_response(pts, 2.58)
    assert a.peak_compression_m == pytest.approx(b.peak_compression_m, rel=1e-12)
    assert a.return_time_s == pytest.approx(b.return_time_s, rel=1e-12)


def test_preload_holds_the_arm_until_the_cage_push_exceeds_it():
    r = impact_response(ImpactChain(1.3, 0.1, 10000.0, 20.0, 500.0, 4400.0, 0.012), 1.0)
    assert r.peak_compression_m == 0.0 and r.pieces == ["held@rest"]
    assert r.restitution == pytest.approx(1.0, rel=1e-3)


def test_feasible_request_meets_every_reported_constraint(req, rec):
    assert rec.feasible
    d = evaluate(req, rec.design.spring)  # re-predicted independently of the search
    assert d.feasible and all(c.ok for c in d.constraints)
    r = d.response
    assert d.per_arm["peak_compression_m"] <= 0.9 * req.stroke_m * (1 + 1e-9) and not r.hard_stop_reached
    assert r.return_time_s < 1.0
    assert "stroke" in [c.name for c in rec.design.binding]
    assert 0.2 <= d.modes["arm_return"]["zeta"] <= 0.8


def test_infeasible_request_exits_nonzero_naming_the_binding_constraint(capsys):
    # (--detect-from 1.0: at 0.5 m/s, 1/9 of the speed, a linear spring that uses 90 % of the stroke
    # reaches only d = 0.1; detection would be violated too)
    assert main(["springs", "size", "--speed", "4.5", "--detect-from", "1.0", "--json"]) == 1
    out = json.loads(capsys.readouterr().out)
    assert not out["feasible"] and out["violated"] == ["cage load"]
    # No stroke: the one that keeps the cage load (26 mm on d alone) is one the paper's Hall chain cannot
    # read: a 1 m/s bump moves its count by one, and its rest reads d 0.22 on the ripple.
    assert "cage load" in out["message"] and out["suggestions"]["stroke_m"] is None
    assert out["suggestions"]["speed_m_s"] < 4.5


def test_detection_of_the_slowest_collision_binds_the_preload(req, rec):
    """The preload no longer goes to its cap (56.9 N, with which the arm did not move below
    0.77 m/s): it stops where a 0.5 m/s one-arm bump still reaches 1.5 x the threshold."""
    d = rec.design
    assert "detection" in [c.name for c in d.binding]
    assert design.detection_intensity(req, d.spring, req.detect_from_m_s) >= 0.15 * (1 - 1e-9)
    assert d.spring.preload_n < 0.1 * req.max_preload_share * d.spring.stiffness_n_m * req.stroke_m
    assert d.per_arm["detectable"]["with_margin_from_m_s"] <= req.detect_from_m_s


def test_detectable_range_brackets_the_detection_threshold(req, rec):
    sp, rng = rec.design.spring, rec.design.per_arm["detectable"]
    for key, level in (("from_m_s", rng["threshold"]), ("with_margin_from_m_s", rng["margin_threshold"])):
        # through the Hall chain: the sampled peak against the compression whose count reads the level
        value, limit = design.detection_margin(req, sp, rng[key] * 1.002, level)
        assert value >= limit
        value, limit = design.detection_margin(req, sp, rng[key] * 0.995, level)
        assert value < limit
        assert design.detection_reading(req, sp, rng[key] * 1.002)["d"] >= level
    hs = rng["hard_stop_from_m_s"]
    assert hs > req.speed_m_s
    assert design.impact_response(chain_of(req, sp), hs * 1.002).hard_stop_reached
    assert not design.impact_response(chain_of(req, sp), hs * 0.995).hard_stop_reached


def test_detect_from_comes_from_the_spec_with_its_provenance(spec, req):
    assert req.detect_from_m_s == spec.detection.detect_from_m_s == 0.5
    assert spec.provenance["detection.detect_from_m_s"].source == "assumed"


def test_too_fast_for_a_gentle_bump_is_infeasible_and_says_from_where_it_detects(capsys):
    # 4 m/s on 8 mm: a linear spring using 90 % of its stroke reaches d = 0.11 at 0.5 m/s
    assert main(["springs", "size", "--speed", "4", "--stroke", "0.008", "--json"]) == 1
    out = json.loads(capsys.readouterr().out)
    assert out["violated"] == ["detection"]
    assert 0.5 < out["suggestions"]["detect_from_m_s"] < 1.0 and "detecting from" in out["message"]


def test_two_arm_contact_projects_the_absorbers(req):
    two = design.replace(req, contact="two_arms")
    ch = chain_of(two, Spring(1000.0, 10.0, 5.0))
    assert ch.stiffness_n_m == pytest.approx(2 * 1000.0 / 0.5)
    assert ch.preload_n == pytest.approx(2 * 5.0 / math.sqrt(0.5))
    assert ch.stroke_m == pytest.approx(req.stroke_m * math.sqrt(0.5))
    assert ch.body_mass_kg == pytest.approx(req.vehicle_mass_kg - 2 * req.sliding_mass_kg)


def test_two_arm_chain_carries_the_sliding_parts_motion_along_the_wall(req):
    two = design.replace(req, contact="two_arms", wall_friction=0.3)
    ch = chain_of(two, Spring(1000.0, 10.0, 5.0))
    assert ch.sideways_ratio == pytest.approx(1.0)  # tan 45 deg
    assert ch.sideways_mass_kg == pytest.approx(2 * req.sliding_mass_kg)  # n m_a tan^2: one more sliding mass each
    assert ch.friction_ratio == pytest.approx(0.3)
    one = chain_of(req, Spring(1000.0, 10.0, 5.0))
    assert one.sideways_mass_kg == 0.0 and one.friction_ratio == 0.0


def test_two_arm_free_mode_is_the_arm_return_the_damping_band_checks(req):
    # (Without the sliding parts' motion along the wall the free mode was 363.7 rad/s at zeta
    # 0.294 while the band was checked on 247.5 rad/s at 0.20.)
    d = evaluate(design.replace(req, contact="two_arms"), Spring(3968.0, 7.6, 11.9))
    (free,) = d.modes["free"]
    assert free["wn_rad_s"] == pytest.approx(d.modes["arm_return"]["wn_rad_s"], rel=1e-6)
    assert free["zeta"] == pytest.approx(d.modes["arm_return"]["zeta"], rel=1e-6)


def test_free_flight_load_is_centrifugal_at_the_rate_limits(req):
    load = design.free_flight_load(req)
    w2 = 3.49 ** 2 + (3.84 * math.sqrt(0.5) * 2) ** 2
    assert load["total_n"] == pytest.approx(req.sliding_mass_kg * w2 * req.sliding_com_radius_m)
    assert load["thrust_cap_axial_n"] == 0.0


def test_identify_paper_figures_gives_the_default_spec_calibration(spec):
    idf = identify.identify_from_figures(spec=spec)
    assert idf.series["k_spring"] == pytest.approx(15.1e3, rel=0.005)
    assert idf.series["k_cage"] == pytest.approx(4.4e3, rel=0.01)
    assert "series estimate 15.1 kN/m" in idf.spec_value["note"] and idf.spec_value["source"] == "calibrated"
    assert idf.model["full_stop_s"] == pytest.approx(0.032, rel=1e-3)
    assert idf.model["intensity"] == pytest.approx(0.97, rel=1e-3)


def test_calibration_uses_the_one_series_estimate():
    from arq_bench.checks import calibration

    assert calibration.series_estimate is identify.series_estimate


@pytest.mark.parametrize("k,c", [(8000.0, 10.0), (20000.0, 60.0)])
def test_identify_recovers_stiffness_and_damping_from_a_trace(k, c):
    truth = ImpactChain(1.32, 0.098, k, c, 4.0, 4400.0, 0.012)
    r = impact_response(truth, 2.0)
    t = np.arange(0.0, r.t[-1], 0.002)
    q = np.interp(t, r.t, r.q) + np.random.default_rng(1).normal(0.0, 5e-5, t.size)
    guess = ImpactChain(1.32, 0.098, 12000.0, 15.0, 4.0, 4400.0, 0.012)
    fit = identify.fit_trace(t, q, 2.0, guess)
    assert fit.stiffness_n_m == pytest.approx(k, rel=0.03)
    assert fit.damping_n_s_m == pytest.approx(c, rel=0.1)


def _trace(chain, speed=2.0, noise=5e-5, seed=1, step=0.002):
    r = impact_response(chain, speed)
    t = np.arange(0.0, r.t[-1], step)
    return t, np.interp(t, r.t, r.q) + np.random.default_rng(seed).normal(0.0, noise, t.size)


@pytest.mark.parametrize("k,c,f0", [(8000.0, 10.0, 20.0), (20000.0, 60.0, 0.0), (9480.0, 47.0, 56.9)])
def test_identify_recovers_stiffness_damping_and_preload_from_a_trace(k, c, f0):
    t, q = _trace(ImpactChain(1.32, 0.098, k, c, f0, 4400.0, 0.012))
    fit = identify.fit_trace(t, q, 2.0, ImpactChain(1.32, 0.098, 10500.0, 15.0, 4.0, 4400.0, 0.012))
    assert fit.explained and fit.residual_ratio < 2.0
    assert fit.stiffness_n_m == pytest.approx(k, rel=0.05)
    assert fit.damping_n_s_m == pytest.approx(c, rel=0.05)
    assert fit.preload_n == pytest.approx(f0, rel=0.05, abs=1.0)  # (1 N: 1 % of the peak absorber force)


def test_trace_noise_is_estimated_from_the_trace_alone():
    t, q = _trace(ImpactChain(1.32, 0.098, 10500.0, 15.0, 4.0, 4400.0, 0.012), noise=5e-5, step=2e-4)
    assert identify.trace_noise(q) == pytest.approx(5e-5, rel=0.15)


@pytest.fixture()
def trace_57n(tmp_path):
    t, q = _trace(ImpactChain(1.32, 0.098, 9480.0, 47.0, 56.9, 4400.0, 0.012))
    path = tmp_path / "t57.csv"
    np.savetxt(path, np.c_[t, q], delimiter=",", header="t_s,q_m", comments="")
    return path, t, q


def test_identify_fits_the_preload_the_spec_does_not_have(trace_57n, capsys):
    path, _, _ = trace_57n
    assert main(["springs", "identify", "--trace", str(path), "--speed", "2.0", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["explained"] and out["preload_n"] == pytest.approx(56.9, rel=0.05)
    assert out["stiffness_n_m"] == pytest.approx(9480.0, rel=0.05) and out["residual_ratio"] < 3.0


def test_identify_refuses_a_trace_its_given_preload_cannot_explain(trace_57n, capsys):
    # The spec's 4 N instead of 57 N: the fit gave k +72 % silently, its residual 20 x the noise
    path, _, _ = trace_57n
    assert main(["springs", "identify", "--trace", str(path), "--speed", "2.0", "--preload", "4"]) == 1
    cap = capsys.readouterr()
    assert cap.out == "" and len(cap.err.strip().splitlines()) == 1 and "refused" in cap.err


def test_identify_refuses_a_trace_it_cannot_fit(trace_57n, tmp_path, capsys):
    _, t, q = trace_57n
    r = impact_response(ImpactChain(1.32, 0.098, 9480.0, 47.0, 56.9, 4400.0, 0.012), 2.0)
    path = tmp_path / "two_bumps.csv"
    np.savetxt(path, np.c_[t, q + np.interp(t - 0.03, r.t, r.q, left=0.0)], delimiter=",", header="t_s,q_m",
               comments="")
    assert main(["springs", "identify", "--trace", str(path), "--speed", "2.0", "--json"]) == 1
    out = json.loads(capsys.readouterr().out)
    assert not out["explained"] and out["residual_ratio"] > 3.0 and "stiffness_n_m" not in out


IMPACT_ONLY_S = 7.0
"""A verify trial long enough for the impact and the arm's return (the approach plans contact at
about 6.2 s; the trial refuses a duration that ends less than 0.5 s after it), not for the rig's
outcome: for the tests that read only the impact."""
IMPACT_ONLY_TWO_ARMS_S = 8.0
"""The same for the two-arm wall (contact planned at about 7.1 s)."""


def test_verify_says_when_the_hard_stop_is_reached(req, spec):
    """The spec's spring at 3 m/s bottoms (calibrated to the paper's C_B 0.97 at 2.58 m/s, it
    comes within 0.3 mm of the stop there)."""
    from arq_bench.checks.verify import verify

    v = verify(design.replace(req, speed_m_s=3.0), Spring.of_spec(spec), duration_s=IMPACT_ONLY_S)
    assert v.hard_stop_sim and v.hard_stop_model
    assert any("hard stop reached" in e for e in v.explanations)


@pytest.fixture(scope="module")
def verified(req, rec):
    from arq_bench.checks.verify import verify

    return verify(req, rec.design.spring, duration_s=IMPACT_ONLY_S)


@pytest.fixture(scope="module")
def verified_spec_spring(req, spec):
    # The spec's own spring, below the speed at which it reaches the hard stop.
    from arq_bench.checks.verify import verify

    return verify(design.replace(req, speed_m_s=1.8), Spring.of_spec(spec))


def test_verify_explains_every_difference_beyond_the_tolerance(verified):
    v = verified
    assert not v.hard_stop_sim and not v.hard_stop_model
    assert any("hard stop not reached" in e for e in v.explanations)
    for r in v.rows:
        if r["diff"] is not None and not r["within"]:
            assert any(r["quantity"] in e for e in v.explanations)
    assert any(e.startswith("cage:") for e in v.explanations)
    # The rig arrives pitched towards the wall by the rotors' drag (fidelity.rotor_drag: about 4 deg at
    # 2.58 m/s), so the rotation is reported, with the tilt it touched at.
    tilt = v.rig_contact["tilt_at_contact_deg"]
    assert 3.0 < tilt < 7.0
    assert any("rotated" in e and f"touched tilted {tilt:.0f} deg" in e for e in v.explanations)


def test_verify_agrees_with_the_rig_within_10_percent_without_the_hard_stop(verified):
    """The recommended spring at the paper's speed. (Measured: -1 %, -0 %, +0 %. Before the arm's
    damper took the cage's push of the same sub-step the rig's arm went 13 % too far in: 7.96 mm
    at 1 kHz, converging on the model's 6.9 mm only as the step shrank.)"""
    from arq_bench.checks.verify import TOLERANCE

    v = verified
    assert not v.hard_stop_sim and not v.hard_stop_model
    assert v.agrees_spec_cage
    for r in v.rows[:3]:
        assert abs(r["diff_spec_cage"]) <= TOLERANCE, r["quantity"]


def test_verify_agrees_with_the_rig_within_10_percent_for_the_spec_spring_below_the_hard_stop(verified_spec_spring):
    from arq_bench.checks.verify import TOLERANCE

    v = verified_spec_spring
    assert not v.hard_stop_sim and not v.hard_stop_model
    assert v.agrees_spec_cage
    for r in v.rows[:3]:
        assert abs(r["diff_spec_cage"]) <= TOLERANCE, r["quantity"]


def test_verify_measures_both_sides_alike(verified, verified_spec_spring, spec):
    for v in (verified, verified_spec_spring):
        stop = next(r for r in v.rows if r["quantity"] == "time to full stop")
        ret = next(r for r in v.rows if r["quantity"] == "return time")
        # 1 kHz and interpolated: not on the 200 Hz log's 5 ms grid, not on the 500 Hz state reads
        assert abs(ret["simulated"] * 200 - round(ret["simulated"] * 200)) > 1e-6
        assert abs(stop["simulated"] * 500 - round(stop["simulated"] * 500)) > 1e-6
        # From the first touch: before the step that reports it, by one step and the depth
        # reached at the contact speed (well under one more step)
        rig = v.rig_contact
        assert 1e-3 < rig["report_lag_s"] < 2e-3
        assert rig["first_touch_s"] == pytest.approx(rig["reported_s"] - rig["report_lag_s"])
        # ... which is the trial's own contact time (corrected the same way, in the trial's probe)
        assert rig["contact_time_s"] == pytest.approx(rig["first_touch_s"], abs=2e-5)
        # The spec cage is the geometry's spheres with the spec's per-point contact: the tip first,
        # and as deep into the wall the model and the rig engage the same spheres
        sc = v.spec_cage
        ring = sorted({round(p[0], 12) for p in design.spec_cage_points(spec)})[1]  # the spheres beside the tip
        assert sc["first_points"] == 1 and sc["gaps_m"][1] == pytest.approx(ring)
        assert (sc["per_point_damping_n_s_m"], sc["per_point_stiffness_n_m"]) == (spec.contact.damping_n_s_m,
                                                                                 spec.contact.stiffness_n_m)
        assert sc["engaged_points_max"] == rig["points_max"]
        # The rig arrives in steady flight at the target speed, pitched only by the rotors' drag
        # (fidelity.rotor_drag: about 4 deg at 2.58 m/s), and hardly turns in the impact
        assert abs(rig["tilt_at_contact_deg"]) < 7.0 and rig["peak_rate_rad_s"] < 1.0
        assert v.contact_speed_m_s == pytest.approx(v.speed_m_s, rel=0.02)


def test_write_puts_the_spring_into_a_copy_and_regenerates_the_urdf(tmp_path, capsys):
    (tmp_path / MARKER).touch()  # a workspace: the URDFs go to tmp_path/urdf
    (tmp_path / "cad").mkdir()
    path = tmp_path / "cad" / "proto.toml"
    shutil.copy(default_spec_path(), path)
    before = path.read_text().splitlines()
    assert main(["springs", "size", "--spec", str(path), "--speed", "2.2", "--write"]) == 0
    after = path.read_text().splitlines()
    changed = [i for i, (a, b) in enumerate(zip(before, after)) if a != b]
    assert len(before) == len(after) and len(changed) == 3
    assert all(after[i].split("=")[0].strip() in ("stiffness_n_m", "damping_n_s_m", "preload_n") for i in changed)
    new = load_spec(path)
    assert new.provenance["springs.stiffness_n_m"].source == "derived"
    assert "arq-bench springs size --speed 2.2" in new.provenance["springs.preload_n"].note
    assert (tmp_path / "urdf" / "proto.urdf").exists()
    assert "wrote" in capsys.readouterr().out


def test_the_provenance_note_names_every_option_that_shaped_the_spring():
    import argparse

    from arq_bench.cli.springs import _options_of

    opts = _options_of(argparse.Namespace(speed=2.2, contact="two_arms", spec_cage=True, zeta=None))
    assert opts == ["--speed", "2.2", "--contact", "two_arms", "--spec-cage"]  # (--spec-cage was left out)


@pytest.mark.parametrize("argv,field", [
    (["--mass", "-1"], "mass"),
    (["--sliding-mass", "2.0"], "sliding_mass"),
    (["--stroke", "0"], "stroke"),
    (["--speed", "0"], "speed"),
    (["--detect-from", "0"], "detect_from"),
    (["--wall-friction", "-0.1"], "wall_friction"),
    (["--wall-friction", "0.9", "--contact", "two_arms"], "wall_friction"),  # the cages lock on the wall
])
def test_bad_input_gets_one_line_and_exit_2(argv, field, capsys):
    assert main(["springs", "size", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("error:")
    assert field.replace("_", "") in err.replace("_", "").replace("-", "")


def test_every_subcommand_has_json(tmp_path, capsys):
    assert main(["springs", "identify", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["series_estimate"]["k_cage"] > 0
    assert main(["springs", "chart", "--n", "5", "-o", str(tmp_path / "c.png"), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert (tmp_path / "c.png").exists() and any(any(row) for row in out["grid"]["feasible"])
    assert main(["springs", "size", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["feasible"]
    trace = tmp_path / "trace.csv"
    req = request_from_spec(load_spec())  # (identify reads the spec's masses: the trace must be of them)
    r = impact_response(ImpactChain(req.vehicle_mass_kg - req.sliding_mass_kg, req.sliding_mass_kg, 12000.0, 15.0,
                                     4.0, 4400.0, 0.012), 2.0)
    t = np.arange(0.0, r.t[-1], 0.002)
    np.savetxt(trace, np.c_[t, np.interp(t, r.t, r.q)], delimiter=",", header="t_s,q_m", comments="")
    assert main(["springs", "identify", "--trace", str(trace), "--speed", "2.0", "--cage-stiffness", "4400",
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["stiffness_n_m"] == pytest.approx(12000.0, rel=0.02)


def test_verify_json_and_exit_status(capsys):
    # The calibration point: the default spring at 2.58 m/s stops short of the hard stop, and the
    # rig and the model agree on it (the time to full stop among the rows within the tolerance).
    assert main(["springs", "verify", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert not out["hard_stop_reached_sim"] and out["agrees"]
    assert [r["quantity"] for r in out["rows"]][:3] == ["peak compression", "time to full stop", "return time"]
    assert next(r for r in out["rows"] if r["quantity"] == "time to full stop")["within"]
    # At 3 m/s it bottoms: reported, not a failure of the comparison.
    assert main(["springs", "verify", "--speed", "3.0", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["hard_stop_reached_sim"]


def test_sizing_on_the_spec_cage_is_proved_by_the_rig(spec, capsys):
    """``--spec-cage``: the spring sized on the rig's own cage uses the stroke as designed, in the
    rig too (measured: 10.67 mm predicted, 10.74 mm in the rig, of 12 mm with a 10 % margin). The
    spec cage, soft at first, takes more of a gentle bump than the
    whole-hoop estimate: at 0.5 m/s no spring reaches the detection margin through the Hall chain
    (``size`` suggests detecting from 0.62 m/s: the count that reads d 0.15 needs 2.0 mm, where d
    alone asked 1.8 mm and suggested 0.58 m/s), hence ``--detect-from 0.65``."""
    from dataclasses import replace

    from arq_bench.checks.verify import TOLERANCE, verify
    from arq_bench.springs.design import spec_cage_points

    # (--nominal: the spring of the nominal search, which this test proves in the rig; the default one
    # keeps the constraints over the spring's tolerance: tests/springs/test_robust.py)
    assert main(["springs", "size", "--spec-cage", "--detect-from", "0.65", "--nominal", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    req = replace(request_from_spec(spec, detect_from_m_s=0.65), cage_points=spec_cage_points(spec))
    rec = recommend(req)
    assert out["spring"]["stiffness_n_m"] == pytest.approx(rec.design.spring.stiffness_n_m)
    peak = rec.design.per_arm["peak_compression_m"]
    assert peak <= (1 - req.stroke_margin) * req.stroke_m + 1e-9
    v = verify(req, rec.design.spring, duration_s=IMPACT_ONLY_S)
    assert not v.hard_stop_sim and v.agrees_spec_cage
    q = next(r for r in v.rows if r["quantity"] == "peak compression")
    assert abs(q["simulated"] / peak - 1) <= TOLERANCE


@pytest.fixture(scope="module")
def verified_two_arms(spec):
    from arq_bench.checks.verify import verify

    req = request_from_spec(spec, contact="two_arms")
    return verify(req, recommend(req, suggest=False).design.spring, duration_s=IMPACT_ONLY_TWO_ARMS_S)


def test_two_arm_verify_agrees_with_the_rig_on_its_wall_friction(verified_two_arms, spec):
    """The rig's wall: the cage's contact.friction, 0.5 (the obstacles carry 1, the neutral factor
    of Bullet's product). (Measured: 3.11 mm predicted, 3.17 mm in the rig, -2 %, -2 %, -0 %.
    Without the sliding parts' motion along the wall and its friction the spec cage missed the rig
    by +41 % in compression.)"""
    from arq_bench.checks.verify import TOLERANCE

    v = verified_two_arms
    assert v.spec_cage["friction"] == pytest.approx(spec.contact.friction)
    assert v.rig_contact["friction_share"] == pytest.approx(spec.contact.friction, abs=0.03)  # they slide, mostly
    assert not v.hard_stop_sim and not v.hard_stop_model and v.agrees_spec_cage
    for r in v.rows[:3]:
        assert abs(r["diff_spec_cage"]) <= TOLERANCE, r["quantity"]


def test_on_a_frictionless_wall_the_cage_above_the_centre_of_mass_pitches_the_body_and_verify_says_so(spec):
    """With nothing to hold the cages on the wall, the contact on the band (centred on the propeller
    plane, 29 mm above the centre of mass; 15 mm as the drag-pitched approach meets the wall) pitches
    the body during the impact; the model, moving in a line, misses the rig, and verify names the
    rotation. (Measured: 10.8 rad/s, +4 %, -12 %, +22 %; with every fidelity effect off 13.5 rad/s.
    With the band 12 mm above the centre of mass it agreed, +1 %, -3 %, +5 %: the friction of any
    real wall holds the cages, see docs/fidelity.md.)"""
    from arq_bench.checks.verify import verify

    req = request_from_spec(spec, contact="two_arms")
    v = verify(req, recommend(req, suggest=False).design.spring, duration_s=IMPACT_ONLY_TWO_ARMS_S,
               spec_overrides={"contact.friction": 0.0})
    assert v.spec_cage["friction"] == 0.0 and v.rig_contact["friction_share"] == 0.0
    assert not v.hard_stop_sim and not v.agrees_spec_cage
    assert v.rig_contact["peak_rate_rad_s"] > 5.0
    assert any(e.startswith("the body rotated") for e in v.explanations)


def test_verify_exits_1_where_the_prediction_misses_the_rig(capsys):
    """A request for a 2 kg vehicle against the rig's 1.419 kg one: the prediction goes ~20 % too far."""
    assert main(["springs", "verify", "--mass", "2.0", "--recommended", "--json"]) == 1
    out = json.loads(capsys.readouterr().out)
    assert out["agrees"] is False and not out["hard_stop_reached_sim"]
    assert any(abs(r["diff_spec_cage"]) > 0.10 for r in out["rows"] if r["diff_spec_cage"] is not None)
