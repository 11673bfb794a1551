"""The passive-hit rig: the robot hovers and a moving board hits it along a chosen body direction."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ...model.obstacles import HITTER_SIZE_M, hitter_urdf
from ...onboard.supervisor import HoverReference
from ...physics.world import Obstacle, World
from ..outcome import TrialSummary
from ..probes import Probe
from .base import Rig, cage_reach

HIT_START_S = 0.5
"""When the board starts moving (the robot hovers until then)."""
HITTER_MAX_FORCE_N = 2000.0
"""The most the board's drive pulls it with (it keeps its speed through the hit)."""
AIR_GAP_M = 0.05
"""Air between the board and the cage at the start."""
HIT_WINDOW_S = 0.6
"""The vehicle's speed after a hit is its peak within this time of the first contact."""


@dataclass
class HitSummary(TrialSummary):
    """The hit's figure on top of every trial's (:class:`SpeedAfterHit` fills it)."""

    vehicle_speed_after_hit_m_s: float | None = None  # the vehicle's peak speed within HIT_WINDOW_S of the hit


class HitRig(Rig):
    name = "hit"
    description = "the robot hovers; a moving board hits it along a chosen body direction"
    summary = HitSummary

    def build(self) -> None:
        c = self.scenario.conditions
        self.mission = HoverReference(self.start, self.yaw)
        self.mission_start_s = HIT_START_S  # (it hovers until the board starts)
        path = self.obstacle_file("hitter.urdf", hitter_urdf())
        # The board comes along the chosen body direction (default: along arm 1).
        a = self.yaw + math.radians(self.spec.geometry.arm_angles_deg[0] + c.hit_angle_deg)
        d = (math.cos(a), math.sin(a), 0.0)
        gap = cage_reach(self.spec, self.yaw, a) + HITTER_SIZE_M[0] / 2 + AIR_GAP_M
        self.hitter_start = tuple(s + gap * k for s, k in zip(self.start, d))
        self.obstacles.append(Obstacle(path, self.hitter_start, yaw=a, fixed=False))
        self.direction = (-d[0], -d[1], 0.0)  # the board moves towards the robot

    def actuate(self, world: World, t: float) -> None:
        c = self.scenario.conditions
        travel = min(max(t - HIT_START_S, 0.0) * c.hitter_speed_m_s, c.hitter_stroke_m)
        world.move_obstacle(0, tuple(p + travel * k for p, k in zip(self.hitter_start, self.direction)),
                            HITTER_MAX_FORCE_N)

    def probes(self) -> list:
        return [SpeedAfterHit()]


class SpeedAfterHit(Probe):
    """The paper's "collision speed" of a passive hit: the peak norm of the vehicle's velocity
    within :data:`HIT_WINDOW_S` of the first contact."""

    def on_state(self, state, before, t_before) -> None:
        s = self.s
        if s.contact_time_s is not None and state.t_s - s.contact_time_s <= HIT_WINDOW_S:
            v = state.velocity
            speed = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
            s.vehicle_speed_after_hit_m_s = max(s.vehicle_speed_after_hit_m_s or 0.0, speed)
