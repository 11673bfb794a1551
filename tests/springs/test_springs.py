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
from arq_bench.spec import DEFAULT_SPEC, load_spec
from arq_bench.springs import design, identify, model
from arq_bench.springs.design import Spring, chain_of, evaluate, recommend, request_from_spec
from arq_bench.springs.model import ImpactChain, impact_response, msd_closed_form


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


def test_undamped_series_chain_stops_in_a_quarter_period():
    m, ks, kc, v = 1.4, 15000.0, 4400.0, 2.0
    keff = 1 / (1 / ks + 1 / kc)
    r = impact_response(ImpactChain(m, 1e-3 * m, ks, 0.0, 0.0, kc, 1.0), v)
    assert r.full_stop_s == pytest.approx(math.pi / 2 * math.sqrt(m / keff), rel=0.01)
    assert r.peak_cage_force_n == pytest.approx(v * math.sqrt(keff * m), rel=0.01)
    assert r.restitution == pytest.approx(1.0, abs=0.02)


def test_preload_holds_the_arm_until_the_cage_push_exceeds_it():
    r = impact_response(ImpactChain(1.3, 0.1, 10000.0, 20.0, 500.0, 4400.0, 0.012), 1.0)
    assert r.peak_compression_m == 0.0 and r.pieces == ["locked@rest"]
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
    assert main(["springs", "size", "--speed", "4.5", "--json"]) == 1
    out = json.loads(capsys.readouterr().out)
    assert not out["feasible"] and out["violated"] == ["cage load"]
    assert "cage load" in out["message"] and out["suggestions"]["stroke_m"] > 0.012
    assert out["suggestions"]["speed_m_s"] < 4.5


def test_two_arm_contact_projects_the_absorbers(req):
    two = design.replace(req, contact="two_arms")
    ch = chain_of(two, Spring(1000.0, 10.0, 5.0))
    assert ch.stiffness_n_m == pytest.approx(2 * 1000.0 / 0.5)
    assert ch.preload_n == pytest.approx(2 * 5.0 / math.sqrt(0.5))
    assert ch.stroke_m == pytest.approx(req.stroke_m * math.sqrt(0.5))
    assert ch.body_mass_kg == pytest.approx(req.vehicle_mass_kg - 2 * req.sliding_mass_kg)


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
    from arq_bench.rigs import calibration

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


def test_verify_says_when_the_hard_stop_is_reached(req, spec):
    from arq_bench.springs.verify import verify

    v = verify(req, Spring(spec.springs.stiffness_n_m, spec.springs.damping_n_s_m, spec.springs.preload_n),
               duration_s=5.0)
    assert v.hard_stop_sim and v.hard_stop_model
    assert any("hard stop reached" in e for e in v.explanations)
    stop = next(r for r in v.rows if r["quantity"] == "time to full stop")
    assert stop["within"]  # the calibration point: the stop time still matches


@pytest.fixture(scope="module")
def verified(req, rec):
    from arq_bench.springs.verify import verify

    return verify(req, rec.design.spring, duration_s=5.0)


def test_verify_explains_every_difference_beyond_the_tolerance(verified):
    v = verified
    assert not v.hard_stop_sim and not v.hard_stop_model
    assert any("hard stop not reached" in e for e in v.explanations)
    for r in v.rows:
        if r["diff"] is not None and not r["within"]:
            assert any(r["quantity"] in e for e in v.explanations)
    assert any("cage" in e for e in v.explanations) and any("rotated" in e for e in v.explanations)


@pytest.mark.xfail(strict=True, reason="issue 6 open: with the cage of the spec's own contact parameters and "
                   "both sides measured alike at 1 kHz, peak compression (-9 %) and time to full stop (-10 %) are "
                   "within 10 %, but the rig's arm is back 33.6 ms after contact against the model's 42.5 ms "
                   "(+27 %): the vehicle touches tilted 15 deg, the contact 82 mm above its centre of mass, pitches "
                   "at up to 9 rad/s and the contact unloads early; a model moving in a line does not")
def test_verify_agrees_with_the_rig_within_10_percent_without_the_hard_stop(verified):
    from arq_bench.springs.verify import TOLERANCE

    for r in verified.rows[:3]:
        assert abs(r["diff_spec_cage"]) <= TOLERANCE, r["quantity"]


def test_verify_measures_both_sides_alike(verified):
    v = verified
    stop = next(r for r in v.rows if r["quantity"] == "time to full stop")
    ret = next(r for r in v.rows if r["quantity"] == "return time")
    # 1 kHz and interpolated: not on the 200 Hz log's 5 ms grid, not on the 500 Hz state reads
    assert abs(ret["simulated"] * 200 - round(ret["simulated"] * 200)) > 1e-6
    assert abs(stop["simulated"] * 500 - round(stop["simulated"] * 500)) > 1e-6
    assert v.spec_cage["points"] == 3 and v.spec_cage["cage_damping_n_s_m"] == pytest.approx(90.0)
    assert v.rig_contact["points_max"] >= 3 and v.rig_contact["tilt_at_contact_deg"] > 5.0


def test_write_puts_the_spring_into_a_copy_and_regenerates_the_urdf(tmp_path, capsys):
    (tmp_path / "cad").mkdir()
    path = tmp_path / "cad" / "proto.toml"
    shutil.copy(DEFAULT_SPEC, path)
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


@pytest.mark.parametrize("argv,field", [
    (["--mass", "-1"], "mass"),
    (["--sliding-mass", "2.0"], "sliding_mass"),
    (["--stroke", "0"], "stroke"),
    (["--speed", "0"], "speed"),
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
    r = impact_response(ImpactChain(1.32, 0.098, 12000.0, 15.0, 4.0, 4400.0, 0.012), 2.0)
    t = np.arange(0.0, r.t[-1], 0.002)
    np.savetxt(trace, np.c_[t, np.interp(t, r.t, r.q)], delimiter=",", header="t_s,q_m", comments="")
    assert main(["springs", "identify", "--trace", str(trace), "--speed", "2.0", "--cage-stiffness", "4400",
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["stiffness_n_m"] == pytest.approx(12000.0, rel=0.02)


def test_verify_json_and_exit_status(capsys):
    # The default spring bottoms on the hard stop: reported, not a failure of the comparison.
    assert main(["springs", "verify", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["hard_stop_reached_sim"] and [r["quantity"] for r in out["rows"]][:3] == [
        "peak compression", "time to full stop", "return time"]
