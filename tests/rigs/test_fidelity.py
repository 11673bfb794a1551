"""The fidelity effects in closed loop: what the flying robot shows of each, against closed forms."""

from __future__ import annotations

import math
import statistics

import pytest
from scipy.optimize import brentq
from specfiles import effects_off

from arq_bench.model.assembly import vehicle_mass_properties
from arq_bench.rigs.scenario import load_scenario
from arq_bench.rigs.trial import run_trial
from arq_bench.spec.schema import GRAVITY_M_S2

NOMINAL = {"variation.speed_rel": 0.0, "variation.yaw_deg": 0.0, "variation.lateral_m": 0.0,
           "variation.sensor_noise": False, "trials.warm_start": False}


def _cruise(spec):
    """The thrust's tilt towards the motion (rad) and the speed at every inner-loop tick of the
    last 0.8 s of the nominal one-arm wall approach's cruise (from its full run-up), up to 50 ms
    before the contact."""
    ticks = []

    def probe(world):
        if world.steps % 2 == 0 and world.t > 1.0:  # (the loop's own reads: no side effect)
            st = world.state()
            r, v = st.rotation_rows, st.velocity
            sp = math.hypot(v[0], v[1])
            ticks.append((world.t, math.asin((r[0][2] * v[0] + r[1][2] * v[1]) / sp), sp))

    scenario = load_scenario("wall_one_arm", NOMINAL)
    out = run_trial(scenario, 0, spec=spec, record=False, on_step=probe, free_flight=True).summary
    assert out.contact_time_s > 0.85 + 1.0
    cruise = [(a, sp) for t, a, sp in ticks if out.contact_time_s - 0.85 <= t < out.contact_time_s - 0.05]
    return [a for a, _ in cruise], [sp for _, sp in cruise]


def _tilt_against_drag(spec, v: float) -> float:
    """The steady cruise at v against the rotors' drag: thrust T along body z tilted by theta,
    drag k_d sum(omega) v cos(theta) in the rotor plane, sum(omega) = 4 sqrt(T / (4 k_f)):
    T sin = D cos^2 and T cos + D cos sin = m g; theta from the first with T from the second."""
    r = spec.rotors
    m = vehicle_mass_properties(spec).mass
    k_f = spec.rotor_design.thrust_coefficient_n_s2_rad2
    k_d = r.drag_coefficient_kg_rad

    def residual(theta):
        # T from the vertical balance by fixed-point (D depends on T through the rotor speeds).
        t = m * GRAVITY_M_S2 / math.cos(theta)
        for _ in range(50):
            d = k_d * 4 * math.sqrt(t / (4 * k_f)) * v
            t = (m * GRAVITY_M_S2 - d * math.cos(theta) * math.sin(theta)) / math.cos(theta)
        return t * math.sin(theta) - d * math.cos(theta) ** 2

    return brentq(residual, 0.0, 0.5)


def test_cruising_against_rotor_drag_the_robot_tilts_as_the_force_balance_says():
    """The approach still swings by about a degree after its run-up; the same run without drag
    swings the same way, so the drag's tilt is the difference of the two (averaged over the cruise)."""
    drag = effects_off({"fidelity.rotor_drag": True})
    with_drag, speed = _cruise(drag)
    without, _ = _cruise(effects_off())
    extra = statistics.fmean(a - b for a, b in zip(with_drag, without))
    assert extra == pytest.approx(_tilt_against_drag(drag, statistics.fmean(speed)), rel=0.05)
    assert math.degrees(extra) > 3.0  # (4.4 deg at 2.55 m/s: the drag is no rounding error)
