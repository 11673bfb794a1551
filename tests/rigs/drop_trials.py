"""Drop trials as the tests and benchmarks/drop_study.py read them: the scenario's drop at a chosen
orientation and physics rate, without variation, and the robot's state a while after the first
contact (what the roll-plane reference in planar_drop.py is compared with)."""

from __future__ import annotations

import math

from arq_bench.physics.client import pb
from arq_bench.rigs.kinds.base import draw_variation
from arq_bench.rigs.scenario import load_scenario
from arq_bench.rigs.trial import run_trial
from arq_bench.spec import load_spec

AFTER_S = 0.030
"""The bounce is read this long after the first contact (the centre body's impacts are over)."""


def nominal_drop(overrides: dict | None = None):
    """The drop scenario without its variation (its nominal orientation unless overridden), and
    that variation."""
    scenario = load_scenario("drop", {"variation.drop_roll_deg": 0.0, "variation.drop_pitch_deg": 0.0,
                                      "variation.yaw_deg": 0.0, **(overrides or {})})
    return scenario, draw_variation(scenario, None)


def drop_summary(overrides: dict | None = None, physics_hz: float | None = None):
    """The summary of one nominal drop trial."""
    scenario, variation = nominal_drop(overrides)
    spec = load_spec(overrides={"rates.physics_hz": physics_hz} if physics_hz else None)
    return run_trial(scenario, 0, spec=spec, record=False, variation=variation).summary


def bounce(variant: str, roll_deg: float, physics_hz: float = 1000.0, engine: dict | None = None,
           after_s: float = AFTER_S, duration_s: float = 1.5, pitch_deg: float = 0.0,
           lowered_deg: float = -90.0) -> dict:
    """A nominal drop tilted by ``roll_deg`` and ``pitch_deg``, lowering the body direction
    ``lowered_deg`` (-90°: a roll): its vertical velocity, its rate of turn about the tilt's axis
    and its tilt (signed: positive while the lowered side is down) ``after_s`` after the first
    contact (``vz``, ``roll_rate``, ``roll_deg``, as planar_drop.plastic_drop gives them), the largest
    tilt and the tilt at the end (``max_tilt``, ``end_tilt``). ``engine``: PyBullet engine
    parameters set before the fall."""
    scenario, variation = nominal_drop({"vehicle.variant": variant, "conditions.drop_roll_deg": roll_deg,
                                        "conditions.drop_pitch_deg": pitch_deg, "trials.duration_s": duration_s})
    spec = load_spec(overrides={"rates.physics_hz": physics_hz})
    lo = math.radians(lowered_deg)
    ux, uy = math.cos(lo), math.sin(lo)
    out: dict = {}

    def watch(world) -> None:
        if engine and world.steps == 1:
            pb.setPhysicsEngineParameter(physicsClientId=world.client, **engine)
        if "first" not in out and world.contacts():
            out["first"] = world.t
        if "first" in out and "vz" not in out and world.t >= out["first"] + after_s - 1e-9:
            s = world.state()
            w, up = s.rates_body, s.rotation_rows[2]
            tilt = math.degrees(math.acos(max(-1.0, min(1.0, up[2]))))
            out.update(vz=s.velocity[2], roll_rate=-uy * w[0] + ux * w[1],
                       roll_deg=math.copysign(tilt, -(up[0] * ux + up[1] * uy)))

    summary = run_trial(scenario, 0, spec=spec, record=False, variation=variation, on_step=watch).summary
    out.update(max_tilt=summary.max_tilt_deg, end_tilt=summary.end_tilt_deg)
    return out
