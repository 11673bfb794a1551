"""The loop models and their margins against independent facts: closed forms, a hand Bode case,
and a time-domain run of the onboard rate controller itself."""

from __future__ import annotations

import dataclasses
import math

import control as ct
import numpy as np
import pytest

from arq_bench.onboard.attitude import AttitudeRateController
from arq_bench.onboard.params import from_spec
from arq_bench.physics.estimators import RateLowPass
from arq_bench.spec import load_spec
from arq_bench.tuning.check import model_of
from arq_bench.tuning.loops import Gains, delay, discrete_rate_loop, margins

S = ct.tf("s")


@pytest.fixture(scope="module")
def paper():
    spec = load_spec()
    return spec, model_of(spec)


def test_pure_p_on_an_integrator_crosses_over_at_its_gain():
    for k in (0.7, 5.0, 40.0):
        m = margins(ct.ss(k / S))
        assert m["crossover_rad_s"] == pytest.approx(k, rel=2e-3)
        assert m["phase_margin_deg"] == pytest.approx(90.0, abs=0.1)
        assert m["stable"]


def test_delay_margin_is_the_phase_margin_over_the_crossover():
    # k e^{-s tau} / s: crossover k, PM = 90 deg - k tau (rad); the loop goes unstable at tau = pi / (2 k).
    k, tau = 10.0, 0.05
    m = margins(ct.ss(k / S) * delay(tau, order=8))
    pm_expected = 90.0 - math.degrees(k * tau)
    assert m["phase_margin_deg"] == pytest.approx(pm_expected, abs=0.3)
    assert m["delay_margin_s"] == pytest.approx(math.pi / (2 * k) - tau, rel=0.01)


def test_margins_match_a_hand_computed_bode_case():
    # L = K / (s (T s + 1)^2): phase -180 deg at w180 = 1/T, where |L| = K T / 2, so GM = 2 / (K T);
    # crossover where K = w (1 + (w T)^2), PM = 90 deg - 2 atan(w T).
    K, T = 20.0, 0.02
    m = margins(ct.ss(K / (S * (T * S + 1) ** 2)))
    w = float(np.real([r for r in np.roots([T * T, 0, 1, -K]) if abs(r.imag) < 1e-9 and r.real > 0][0]))
    assert m["crossover_rad_s"] == pytest.approx(w, rel=2e-3)
    assert m["phase_margin_deg"] == pytest.approx(90.0 - 2 * math.degrees(math.atan(w * T)), abs=0.2)
    assert m["gain_margin_db"] == pytest.approx(20 * math.log10(2 / (K * T)), abs=0.05)


def test_an_unstable_loop_is_found_unstable():
    # K / (s (T s + 1)^2) is unstable beyond K = 2 / T.
    m = margins(ct.ss(120.0 / (S * (0.02 * S + 1) ** 2)))
    assert not m["stable"]


def test_the_motor_lag_enters_the_rate_loop_as_a_first_order_lag(paper):
    # Only the motor differs: L_slow / L_fast = (tau_f s + 1) / (tau_s s + 1) at every frequency.
    spec, model = paper
    g = Gains.of(spec)
    fast = dataclasses.replace(model, motor_time_constant_s=0.005).rate_loop(0, g)
    slow = dataclasses.replace(model, motor_time_constant_s=0.060).rate_loop(0, g)
    for w in (3.0, 20.0, 80.0):
        ratio = complex(slow(1j * w)) / complex(fast(1j * w))
        assert ratio == pytest.approx((0.005j * w + 1) / (0.060j * w + 1), rel=1e-6)


def test_discrete_rate_loop_steps_as_the_onboard_controller_flies(paper):
    """The discrete model's step response against the real rate controller (PX4's PID as coded in
    onboard/attitude.py, the gyro biquad of physics/estimators.py) on a body integrated here in
    fine steps with a first-order motor."""
    spec, model = paper
    axis, rate_sp, t_end = 0, 0.5, 0.3  # 0.5 rad/s: far from saturation and from the integrator fade
    params = from_spec(spec, model.mass_kg, [model.inertia_kg_m2[0], 0, 0, 0, model.inertia_kg_m2[1], 0, 0, 0,
                                             model.inertia_kg_m2[2]])
    ctrl = AttitudeRateController(params)
    lp = RateLowPass(spec.rates.inner_loop_hz, spec.imu.gyro_cutoff_hz)
    t_i, sub = model.inner_period_s, 20
    h = t_i / sub
    b, tau = model.authority(axis), model.motor_time_constant_s
    omega, u_motor, rates = 0.0, 0.0, []
    for _ in range(int(round(t_end / t_i))):
        rates.append(omega)
        filtered = lp.apply((omega, 0.0, 0.0))
        u = ctrl.rate_control((rate_sp, 0.0, 0.0), filtered)[0]
        for _ in range(sub):  # the command held over the period
            u_motor += h / tau * (u - u_motor)
            omega += h * b * u_motor
    sim = np.array(rates)
    g = Gains.of(spec)
    closed = discrete_rate_loop(model, axis, g.rate_p[0], g.rate_i[0], g.rate_d[0])
    _, y = ct.step_response(closed * rate_sp, T=np.arange(len(sim)) * t_i)
    y = np.ravel(y)
    assert np.max(np.abs(y - sim)) < 0.01 * rate_sp
    # and the continuous model (Padé delays) is close to both at the rate loop's bandwidth
    _, t_cont = model.rate_parts(axis, g.rate_p[0], g.rate_i[0], g.rate_d[0])
    _, yc = ct.step_response(t_cont * rate_sp, T=np.arange(len(sim)) * t_i)
    assert np.max(np.abs(np.ravel(yc) - sim)) < 0.08 * rate_sp
