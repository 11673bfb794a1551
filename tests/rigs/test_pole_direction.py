"""The pole's Ψ_B lies across the body's x axis from the contact normal: physics, not a sign
error. The pole is wider than the notch between two cages' arcs, so it first touches one cage on
its side: the normal there points from the touched point to the pole's axis (hand arithmetic
below), back across the axis, while the cage pushes its own arm in, on the touched point's side,
and Ψ_B follows that arm."""

from __future__ import annotations

import dataclasses
import math

import pytest

from arq_bench.report.compare import _pole_direction
from arq_bench.rigs.kinds.base import SURFACE_X_M
from arq_bench.rigs.scenario import load_scenario
from arq_bench.rigs.trial import run_trial

NOMINAL = {"variation.speed_rel": 0.0, "variation.yaw_deg": 0.0, "variation.lateral_m": 0.0,
           "variation.sensor_noise": False}


@pytest.mark.parametrize("offset", [0.04, -0.03])
def test_the_pole_touches_a_cage_on_its_side_and_psi_follows_that_arm_not_the_normal(offset):
    scenario = load_scenario("pole", {**NOMINAL, "conditions.lateral_offset_m": offset})
    first = {}

    def log(world):
        if not first:
            cps = world.touching(world.obstacles)
            if cps:
                p = max(cps, key=lambda c: c.penetration_m)
                first.update(position=p.position, yaw=math.atan2(world.state().rotation_rows[1][0],
                                                                 world.state().rotation_rows[0][0]))

    s = run_trial(scenario, 0, record=False, on_step=log, free_flight=True).summary
    assert s.intensity is not None and s.contact_part is not None
    # Hand arithmetic: on a cylinder the normal points from the surface point to its axis, across
    # the body's x axis from the touched point. (Bullet's normal, from EPA's polytope on the
    # implicit cylinder, leans a few degrees further: measured 28.1 deg against 23.0 at +4 cm.)
    d = scenario.conditions.pole_diameter_m
    axis = (SURFACE_X_M + d / 2, 0.0)
    x, y = first["position"][:2]
    to_axis = math.degrees(math.remainder(math.atan2(axis[1] - y, axis[0] - x) - first["yaw"], 2 * math.pi))
    assert to_axis * s.true_direction_deg > 0 and abs(s.true_direction_deg - to_axis) < 8.0
    # The robot flies left of the pole (offset > 0): the pole is on its right, it touches the right
    # arm's cage (arm 1, at -45 deg) on its side ...
    side = -1 if offset > 0 else 1
    assert s.contact_part == ("cage 1" if offset > 0 else "cage 2")
    assert side * s.contact_bearing_deg > 5.0
    # ... where the normal points back across the axis, and Ψ_B lies with the touched arm.
    assert side * s.true_direction_deg < 0.0
    assert side * s.direction_deg > 0.0
    assert _pole_direction({"summaries": [dataclasses.asdict(s)]})


def test_the_pole_note_counts_the_trials_and_says_why():
    # The six campaign trials of the paper ARQ (measured: Ψ_B, normal, bearing of the touched point)
    rows = [(-29.9, 28.0, -22.6, "cage 1"), (31.5, -15.4, 16.4, "cage 2"), (-45.0, 25.2, -22.6, "cage 1"),
            (-45.0, 12.0, -22.9, "cage 1"), (45.0, -26.3, 22.6, "cage 2"), (-6.2, -30.0, 16.1, "cage 2")]
    sums = [{"direction_deg": a, "true_direction_deg": b, "contact_bearing_deg": c, "contact_part": p}
            for a, b, c, p in rows]
    (note,) = _pole_direction({"summaries": sums})
    assert note.startswith("In 5/6 trials")  # the last: Ψ_B and the normal on the same side
    assert "on Ψ_B's side in 5 of them" in note  # (the sixth, -6.2 against -30.0, is not across)
    assert "cage 1, cage 2" in note
    assert _pole_direction({"summaries": sums[-1:]}) == []
