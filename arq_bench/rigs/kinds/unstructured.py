"""The unstructured-surface rig: a seeded step ladder leaning against a wall (a new one per trial)."""

from __future__ import annotations

from ...model.obstacles import ladder_front_x, ladder_urdf
from ...physics.world import Obstacle
from .base import SURFACE_X_M, ApproachRig


class UnstructuredRig(ApproachRig):
    name = "unstructured"
    description = "a trajectory into a seeded step ladder leaning against a wall (a new one per trial)"

    def place(self) -> None:
        # A new ladder per trial, placed so that its front at flight height is at SURFACE_X_M.
        c = self.scenario.conditions
        ladder_seed = c.ladder_seed + self.seed % 100_000
        path = self.obstacle_file(f"ladder_{ladder_seed}.urdf", ladder_urdf(ladder_seed))
        x = SURFACE_X_M - ladder_front_x(c.height_m)
        self.obstacles.append(Obstacle(path, (x, 0.0, 0.0)))
        self.obstacles.append(Obstacle(self.built_obstacle("wall.urdf"), (x, 0.0, 0.0)))
