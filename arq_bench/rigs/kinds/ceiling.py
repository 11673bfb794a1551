"""The ceiling rig: the robot climbs straight up into a horizontal plate above it.

The collision's normal is vertical: the plate meets the top of the robot (its cages' upper edge,
the centre body or the propellers, whichever reaches highest), across the arms' axes, where no
arm is compliant. The climb is the approach of the wall rigs turned upwards: hover at
``conditions.height_m``, run up over ``conditions.run_up_m`` to ``conditions.speed_m_s``, cruise
for ``conditions.cruise_s``, through the plate, whose underside is where the robot's top is at
the end of the cruise plus the approach's standoff. The rig adds one figure to the summary
(:class:`CeilingSummary`): how far above the centre of mass the plate first touched.

This module is the whole rig (with ``testbench/ceiling.toml``): the rig discovery
(:func:`arq_bench.rigs.kinds.rig_classes`) finds it, and the trial and the CLI ask it what they
need (``rig run`` prints its trials' lines, ``rig list`` its description). The validation report
aggregates the figures of the paper's rows only: a new rig's own summary fields are in its trials'
JSON, not in the report's table.
"""

from __future__ import annotations

from dataclasses import dataclass

from ...physics.world import Obstacle
from ..mission import Approach
from ..outcome import TrialSummary
from ..probes import FullStop, Probe
from .base import APPROACH_STANDOFF_M, Rig
from .drop import _shapes, touch_order

PLATE_SIZE_M = (3.0, 3.0, 1.0)
"""The plate: 3 m square (the climb's lateral drift is centimetres), 1 m deep like the wall
(:data:`~arq_bench.model.obstacles.WALL_THICKNESS_M`): a thin box lets a fast enough cage past
its mid-plane, where PyBullet pushes a point out of the far face; only its underside is met."""
UPSIDE_DOWN_DEG = 180.0
"""The roll at which :func:`~arq_bench.rigs.kinds.drop.touch_order` ranks the parts by how high they reach."""


def plate_urdf(size_m=PLATE_SIZE_M) -> str:
    """A fixed horizontal plate whose underside is the plane z = 0 of its frame."""
    sx, sy, sz = size_m
    box = f'<geometry><box size="{sx:g} {sy:g} {sz:g}"/></geometry>'
    origin = f'<origin xyz="0 0 {sz / 2:g}"/>'
    return ('<?xml version="1.0"?>\n<robot name="ceiling">\n  <link name="plate">\n'
            f'    <inertial>{origin}<mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>'
            '</inertial>\n'
            f'    <visual>{origin}{box}<material name="plate_m"><color rgba="0.7 0.75 0.8 1"/></material></visual>\n'
            f'    <collision>{origin}{box}</collision>\n'
            '    <contact><lateral_friction value="1"/></contact>\n'
            '  </link>\n</robot>\n')


@dataclass
class CeilingSummary(TrialSummary):
    """Every trial's figures and the ceiling's own."""

    first_contact_above_com_m: float | None = None  # the first touch of the plate, above the centre of mass (m)


class CeilingContact(Probe):
    """Where the plate first touched the robot: the deepest point's height above the centre of mass."""

    def attach(self, s, world, flight) -> None:
        super().attach(s, world, flight)
        self.plate_ids = set(world.obstacles)  # (the rig's one obstacle)

    def on_contacts(self, contacts, before) -> None:
        s = self.s
        if s.first_contact_above_com_m is not None:
            return
        touching = [p for p in contacts if p.other in self.plate_ids]
        if touching:
            deepest = max(touching, key=lambda p: p.penetration_m)
            s.first_contact_above_com_m = deepest.position[2] - self.world.state().position[2]


class CeilingRig(Rig):
    name = "ceiling"
    description = "a vertical climb into a horizontal plate above the robot (the collision normal vertical)"
    summary = CeilingSummary

    def build(self) -> None:
        c = self.scenario.conditions
        up = (0.0, 0.0, 1.0)
        cruise_m = c.cruise_s * self.speed
        climb_m = c.run_up_m + cruise_m
        x, y, z = self.start
        contact_point = (x, y, z + climb_m)
        # The robot's top above its base's centre of mass (where the world puts the start): the
        # highest part when upright is the lowest when upside down, less the centre's height.
        variant = self.scenario.vehicle.variant
        top_m = -touch_order(self.spec, variant, UPSIDE_DOWN_DEG, 0.0)[0].height_m - _shapes(self.spec, variant)[1][2]
        self.plate_z = contact_point[2] + top_m + APPROACH_STANDOFF_M
        self.obstacles.append(Obstacle(self.obstacle_file("ceiling_plate.urdf", plate_urdf()), (x, y, self.plate_z)))
        self.mission = Approach(self.start, contact_point, up, self.speed, self.yaw, cruise_m)
        self.direction = up
        self.t_contact_planned = self.mission.t_contact_planned
        self.t_arrival_planned = self.mission.t_travelled(APPROACH_STANDOFF_M)
        self.mission_start_s = self.mission.t_start

    def probes(self) -> list[Probe]:
        return [FullStop(self.direction), CeilingContact()]

    def conditions(self) -> dict:
        return {"ceiling_m": self.plate_z}
