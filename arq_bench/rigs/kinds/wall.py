"""The wall rig: a trajectory into an unknown vertical wall, one arm or two in contact."""

from __future__ import annotations

import math

from ...physics.world import Obstacle
from .base import SURFACE_X_M, ApproachRig


class WallRig(ApproachRig):
    name = "wall"
    description = "a trajectory into an unknown vertical wall, one arm or two in contact"

    def place(self) -> None:
        # One arm: arm 1 (at -theta/2) points at the wall; two arms: the wall is square ahead.
        if self.scenario.conditions.contact == "one_arm":
            self.yaw += -math.radians(self.spec.geometry.arm_angles_deg[0])
        self.obstacles.append(Obstacle(self.built_obstacle("wall.urdf"), (SURFACE_X_M, 0.0, 0.0)))
