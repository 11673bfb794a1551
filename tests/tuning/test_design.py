"""Gains designed for a body meet the margins, and fly it; a spec with absurd gains is refused."""

from __future__ import annotations

import collections
import dataclasses
import json
import math

import numpy as np
import pytest
from specfiles import edit_spec, refused

from arq_bench.onboard import AttitudeRateController, GeometricController, Mixer, Odometry, TrackingReference
from arq_bench.onboard.params import from_spec
from arq_bench.physics.estimators import RateLowPass
from arq_bench.spec import load_spec
from arq_bench.tuning.check import MINIMUM, check_loops, loop_report, model_of
from arq_bench.tuning.design import DESIGN_TARGET, design_gains
from arq_bench.tuning.loops import Gains

MASS_FACTOR, INERTIA_FACTOR = 3.0, 2.0


@pytest.fixture(scope="module")
def paper():
    spec = load_spec()
    return spec, model_of(spec)


@pytest.fixture(scope="module")
def paper_designed(paper):
    spec, model = paper
    return design_gains(model, Gains.of(spec))


@pytest.fixture(scope="module", params=[1.0, 3.0], ids=["motor 20 ms", "motor 60 ms"])
def heavy(paper, request):
    """The paper ARQ with 3x the mass and 2x the inertia, its rotors and PWM cap scaled with the
    mass (so it can hover at the same throttle): the torque per unit of PX4's normalized torque
    grows 3x; its motors as the paper's or 3x slower (larger propellers)."""
    spec, model = paper
    m = dataclasses.replace(model, mass_kg=model.mass_kg * MASS_FACTOR,
                            motor_time_constant_s=model.motor_time_constant_s * request.param,
                            inertia_kg_m2=tuple(j * INERTIA_FACTOR for j in model.inertia_kg_m2),
                            torque_per_unit_n_m=tuple(t * MASS_FACTOR for t in model.torque_per_unit_n_m))
    designed, _ = design_gains(m, Gains.of(spec))
    return m, designed


def _meets(report, target=None):
    for lm in report:
        if lm.minimum is None:
            continue
        assert lm.stable, lm.name
        assert lm.failure() is None, (lm.name, lm.failure())
        if target is not None:
            assert lm.gain_margin_db >= target.gain_margin_db - 0.05, lm.name
            assert lm.phase_margin_deg >= target.phase_margin_deg - 0.5, lm.name


def test_the_paper_arqs_own_gains_pass_the_check_and_their_margins_are_reported(paper):
    spec, _ = paper
    report = check_loops(spec)
    by = {lm.name: lm for lm in report}
    # PX4's default rate gains on the paper's airframe: 6-8 dB and about 50 deg (see tuning/check.py).
    assert 6.0 < by["roll rate"].gain_margin_db < 8.0
    assert 40.0 < by["roll rate"].phase_margin_deg < 60.0
    # The spec's position gains sit below 30 deg: the minimum for position is 20 deg, stated.
    assert MINIMUM["position"].phase_margin_deg <= by["position x"].phase_margin_deg < 30.0


def test_designed_gains_for_the_paper_arq_meet_the_design_margins(paper, paper_designed):
    spec, model = paper
    designed, crossovers = paper_designed
    _meets(loop_report(model, designed), DESIGN_TARGET)
    # The design reproduces PX4's default rate P and D on the paper's airframe to about 30 %.
    assert designed.rate_p[0] == pytest.approx(spec.control.rate_p[0], rel=0.3)
    assert designed.rate_d[0] == pytest.approx(spec.control.rate_d[0], rel=0.4)
    assert crossovers["attitude"][0] <= crossovers["rate"][0] / 4 + 1e-6


def test_designed_gains_for_a_heavier_larger_body_meet_the_design_margins(heavy, paper, paper_designed):
    model, designed = heavy
    _meets(loop_report(model, designed), DESIGN_TARGET)
    base = paper_designed[0]
    if model.motor_time_constant_s > 1.5 * paper[1].motor_time_constant_s:
        # Slower motors: a slower rate loop.
        assert designed.rate_p[0] < base.rate_p[0] * INERTIA_FACTOR / MASS_FACTOR
        return
    # Same motors and timing: the rate loop's shape is the paper body's, its gain scaled by the
    # inverse of the authority b = torque / J (3x the torque, 2x the inertia).
    for axis in range(3):
        assert designed.rate_p[axis] == pytest.approx(base.rate_p[axis] * INERTIA_FACTOR / MASS_FACTOR, rel=0.03)
    # The position gains grow with the mass (k = m w^2 at the same attitude loop).
    assert designed.k_x[0] == pytest.approx(base.k_x[0] * MASS_FACTOR, rel=0.1)


def _fly(params, gains_spec, model, seconds, step_at, step_m):
    """A free flight of the vehicle of ``params`` on a rigid body integrated here (1 kHz, Euler on
    the body, exact first-order motors), the inner loop with PX4's gyro low-pass, odometry from
    the truth delayed by the model's odometry age. Returns (t, position) samples."""
    v = params.vehicle
    mass, j = v.mass_kg, np.array(v.inertia_kg_m2).reshape(3, 3)
    j_inv = np.linalg.inv(j)
    rotors = np.array(v.rotor_positions_m)
    spins, cf = np.array(v.spins), v.torque_to_thrust_m
    ctrl, mixer = GeometricController(params), Mixer(v)
    inner = AttitudeRateController(params, mixer)
    lp = RateLowPass(params.rates.inner_loop_hz, gains_spec.imu.gyro_cutoff_hz)
    dt = 1e-3
    sp_every = round(1.0 / (params.rates.setpoint_hz * dt))
    in_every = round(1.0 / (params.rates.inner_loop_hz * dt))
    lag = max(1, round(model.odometry_age_s / dt))
    p, vel, om = np.array([0.0, 0.0, 1.0]), np.zeros(3), np.zeros(3)
    rot = np.eye(3)
    hover = mass * 9.80665 / 4
    thrust = np.full(4, hover)
    cmd = thrust.copy()
    history = collections.deque(maxlen=lag + 1)
    out = []
    decay = math.exp(-dt / model.motor_time_constant_s)
    for k in range(int(seconds / dt)):
        t = k * dt
        w, x, y, z = _quat(rot)
        history.append(Odometry(t, tuple(p), tuple(vel), (w, x, y, z), tuple(om)))
        if k % sp_every == 0:
            target = (step_m if t >= step_at else 0.0, 0.0, 1.0)
            inner.set_attitude_setpoint(ctrl.attitude_setpoint(history[0], TrackingReference(t, target)))
        if k % in_every == 0:
            cmd = np.array(inner.update(t, (w, x, y, z), lp.apply(tuple(om))).thrust_n)
        thrust = cmd + (thrust - cmd) * decay
        moment = sum(np.cross(rotors[i], [0.0, 0.0, thrust[i]]) for i in range(4))
        moment[2] += float(-np.sum(spins * cf * thrust))
        acc = rot @ np.array([0.0, 0.0, thrust.sum()]) / mass - np.array([0.0, 0.0, 9.80665])
        om_dot = j_inv @ (moment - np.cross(om, j @ om))
        vel = vel + dt * acc
        p = p + dt * vel
        om = om + dt * om_dot
        wx, wy, wz = om * dt
        rot = rot @ _expm(np.array([[0, -wz, wy], [wz, 0, -wx], [-wy, wx, 0]]))
        out.append((t, *p))
    return np.array(out)


def _expm(a):
    th = math.sqrt(a[2, 1] ** 2 + a[0, 2] ** 2 + a[1, 0] ** 2)
    if th < 1e-12:
        return np.eye(3) + a
    return np.eye(3) + math.sin(th) / th * a + (1 - math.cos(th)) / th**2 * (a @ a)


def _quat(r):
    w = math.sqrt(max(0.0, 1.0 + r[0, 0] + r[1, 1] + r[2, 2])) / 2
    return (w, (r[2, 1] - r[1, 2]) / (4 * w), (r[0, 2] - r[2, 0]) / (4 * w), (r[1, 0] - r[0, 1]) / (4 * w))


def test_the_heavier_body_hovers_and_follows_a_step_with_its_designed_gains(heavy, paper):
    spec, base = paper
    model, designed = heavy
    tuned = load_spec(None, {f"control.{k}": list(v) for k, v in designed.as_dict().items()})
    inertia = [model.inertia_kg_m2[0], 0, 0, 0, model.inertia_kg_m2[1], 0, 0, 0, model.inertia_kg_m2[2]]
    params = from_spec(tuned, model.mass_kg, inertia)
    cap, top = (x * MASS_FACTOR for x in tuned.rotor_thrust_limits_n)
    params = dataclasses.replace(params, vehicle=dataclasses.replace(
        params.vehicle, max_thrust_per_rotor_n=cap, thrust_cap_per_rotor_n=top))
    track = _fly(params, tuned, model, seconds=6.0, step_at=1.0, step_m=1.0)
    t, x, y, z = track.T
    before = t < 1.0
    assert np.max(np.abs(z[before] - 1.0)) < 0.02 and np.max(np.abs(x[before])) < 0.02  # hovers
    assert np.all(np.abs(z - 1.0) < 0.15)
    late = t > 5.0
    assert np.max(np.abs(x[late] - 1.0)) < 0.03  # followed the 1 m step
    assert np.max(x) < 1.0 + 0.35  # overshoot bounded (45 deg of phase margin)


def test_rig_run_refuses_a_spec_whose_rate_gains_are_absurd(tmp_path, capsys):
    from arq_bench.cli import main

    ws = tmp_path / "ws"
    assert main(["init", str(ws)]) == 0
    (tmp_path / "src").mkdir()
    edited = edit_spec(tmp_path / "src", (r"^rate_p = \{ value = \[0\.15, 0\.15, 0\.2\]",
                                          "rate_p = { value = [3.0, 3.0, 4.0]"))  # 20x PX4's
    path = ws / "cad" / "absurd.toml"
    path.write_text(edited.read_text())
    refused(ws, capsys, ["rig", "run", "wall_one_arm", "--spec", str(path), "--trials", "1"],
            "roll rate loop: unstable")
    capsys.readouterr()
    assert main(["control", "margins", "--spec", str(path), "--project", str(ws)]) == 1
    assert "UNSTABLE" in capsys.readouterr().out


def test_tune_write_puts_derived_gains_with_their_margins_into_the_spec(tmp_path, capsys):
    from arq_bench.cli import main
    from arq_bench.spec.loader import tomllib

    ws = tmp_path / "ws"
    assert main(["init", str(ws)]) == 0
    capsys.readouterr()
    assert main(["control", "tune", "--write", "--json", "--project", str(ws)]) == 0
    out = json.loads(capsys.readouterr().out)
    path = ws / "cad" / "arq.toml"
    raw = tomllib.loads(path.read_text())["control"]
    for name, values in out["designed_gains"].items():
        assert raw[name]["value"] == pytest.approx(values)
        assert raw[name]["source"] == "derived"
        assert "loop shaping" in raw[name]["note"] and "PM" in raw[name]["note"]
    assert raw["max_tilt_deg"]["source"] == "datasheet"  # the rest as it was
    spec = load_spec(path)
    _meets(check_loops(spec), None)
    assert all(lm["failure"] is None for lm in out["designed"])


def test_a_loop_below_its_minimum_is_named_with_its_margin():
    from arq_bench.errors import ArqError

    # 1.5x PX4's roll/pitch rate P (its gain margin is 6.8 dB): still stable, but the gain may no longer double.
    spec = load_spec(None, {"control.rate_p": [0.225, 0.225, 0.2]})
    with pytest.raises(ArqError, match=r"\[control\] roll rate loop: gain margin -?\d+\.\d dB < 6 dB"):
        check_loops(spec)


def test_the_check_runs_once_per_body_and_gains(monkeypatch):
    import arq_bench.tuning.check as check

    calls = []
    real = check.loop_report
    monkeypatch.setattr(check, "loop_report", lambda *a, **k: calls.append(1) or real(*a, **k))
    monkeypatch.setattr(check, "_CHECKED", {})
    check_loops(load_spec())
    check_loops(load_spec(None, {"springs.stiffness_n_m": 9000.0}))  # another spring, the same loops
    assert len(calls) == 1
    check_loops(load_spec(None, {"control.k_x": [10.0, 10.0, 16.0]}))
    assert len(calls) == 2
