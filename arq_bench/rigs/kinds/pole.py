"""The pole rig: a trajectory into a cylinder standing on the centre line (the paper's 300 mm)."""

from __future__ import annotations

import math

from ...model.obstacles import pole_urdf
from ...physics.world import Obstacle
from .base import SURFACE_X_M, ApproachRig


class PoleRig(ApproachRig):
    name = "pole"
    description = "a trajectory into a cylinder standing on the centre line (the paper's 300 mm pole)"

    def place(self) -> None:
        # The pole stands on the centre line; the flight path is offset from it (the start's y).
        d = self.scenario.conditions.pole_diameter_m
        path = self.obstacle_file(f"pole_{d:.4f}.urdf", pole_urdf(d))
        self.obstacles.append(Obstacle(path, (SURFACE_X_M + d / 2, 0.0, 0.0)))

    def arrival_distance_m(self, contact_point, direction) -> float:
        """Where the first cage circle (each arm's arc: radius ``cage_arc_radius_m`` about its
        centre on the arm) meets the pole's circle, going along the approach from the planned
        contact point: a lateral offset meets the round pole later than its front line, and the
        pole meets the cages at their sides, off the bisector (the smallest root of
        ``|p + s u - P| = R + r`` over the arms whose arc faces the pole)."""
        g, d = self.spec.geometry, self.scenario.conditions.pole_diameter_m
        pole = (SURFACE_X_M + d / 2, 0.0)
        reach = d / 2 + g.cage_arc_radius_m
        best = math.inf
        for a in g.arm_angles_deg:
            w = self.yaw + math.radians(a)
            cx = contact_point[0] + g.cage_centre_m * math.cos(w) - pole[0]
            cy = contact_point[1] + g.cage_centre_m * math.sin(w) - pole[1]
            b = cx * direction[0] + cy * direction[1]
            c = cx * cx + cy * cy - reach * reach
            disc = b * b - c
            if disc < 0:
                continue
            s = -b - math.sqrt(disc)  # (entering the pole's reach)
            # the arc must face the pole where they meet
            mx, my = -(cx + s * direction[0]), -(cy + s * direction[1])
            if abs(math.remainder(math.atan2(my, mx) - w, 2 * math.pi)) <= math.radians(g.cage_arc_half_angle_deg):
                best = min(best, max(s, 0.0))
        return best if math.isfinite(best) else super().arrival_distance_m(contact_point, direction)
