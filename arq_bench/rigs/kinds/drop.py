"""The drop rig: free fall from a height, motors off, onto the floor (the paper's 1.8 m test).

The robot is released at rest, tilted by the scenario's roll and pitch (``conditions.drop_roll_deg``,
``conditions.drop_pitch_deg``, varied per trial by ``[variation]``), with its lowest point at
``conditions.drop_height_m``. What meets the floor first is geometry: :func:`touch_order` ranks
the collision shapes of the model (:mod:`arq_bench.model.assembly`) by how low they reach at an
orientation, and :func:`axial_share` says how much of a vertical floor force on an arm's cage
pushes that arm in (the one direction in which the arm is compliant: the sine of the angle by
which the arm points below the horizon). Level, the centre body's box reaches lowest and the arms
take nothing; see docs/fidelity.md ("The drop rig") for the orientations that load them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ...model.assembly import build_assembly
from ...onboard.supervisor import HoverReference
from ...physics.world import World
from ...spec import PrototypeSpec
from .base import Rig


@dataclass(frozen=True)
class Touch:
    """How low one part of the robot reaches at an orientation."""

    part: str
    """``centre body``, ``battery``, ``cage 2``, ``motor 2``, ``propeller 2``, ``outer arm 2``."""
    height_m: float
    """Its lowest point, relative to the body frame's origin (world z, m)."""


def _down(roll_deg: float, pitch_deg: float) -> tuple[float, float, float]:
    """World z of the body axes for PyBullet's roll-pitch-yaw (R = Rz Ry Rx; yaw changes no height)."""
    r, p = math.radians(roll_deg), math.radians(pitch_deg)
    return (-math.sin(p), math.cos(p) * math.sin(r), math.cos(p) * math.cos(r))


_SHAPES: dict = {}


def _shapes(spec: PrototypeSpec, variant: str):
    """The collision shapes of a variant in the body frame (arms at full length), each as
    (part, kind, size, centre, yaw), and the base link's centre of mass; built once per process."""
    key = (spec.canonical_json, variant)
    if key not in _SHAPES:
        assembly = build_assembly(spec, variant)
        placed = {"base": ((0.0, 0.0, 0.0), 0.0)}
        placed.update({j.child: (j.xyz, j.yaw) for j in assembly.joints if j.parent == "base"})
        shapes = []
        for link in assembly.links:
            if link.name not in placed:
                continue
            (ox, oy, oz), link_yaw = placed[link.name]
            arm = link.name.split("_")[1] if link.name.startswith("arm_") else ""
            c, s = math.cos(link_yaw), math.sin(link_yaw)
            for shape in link.collisions:
                x, y, z = shape.xyz
                name = "cage" if shape.name.startswith("cage_") else shape.name.replace("_", " ")
                shapes.append((f"{name} {arm}" if arm else name, shape.kind, shape.size,
                               (ox + c * x - s * y, oy + s * x + c * y, oz + z), link_yaw + shape.yaw))
        _SHAPES[key] = (tuple(shapes), assembly.link("base").mass.com)
    return _SHAPES[key]


def touch_order(spec: PrototypeSpec, variant: str, roll_deg: float, pitch_deg: float) -> list[Touch]:
    """The robot's parts ordered by how low they reach when tilted by ``roll_deg`` and
    ``pitch_deg`` (the arms at full length): the first is what a drop lands on.

    From the collision shapes alone (spheres, boxes, cylinders along body z), exactly, and
    independently of the physics engine (whose bounding boxes of a tilted link reach lower than
    its shapes do). Each arm's cage is one part (the lowest of its spheres).
    """
    e = _down(roll_deg, pitch_deg)
    lowest: dict[str, float] = {}
    for part, kind, size, centre, yaw in _shapes(spec, variant)[0]:
        h = sum(a * b for a, b in zip(e, centre))
        if kind == "sphere":
            h -= size[0]
        elif kind == "box":
            axes = ((math.cos(yaw), math.sin(yaw), 0.0), (-math.sin(yaw), math.cos(yaw), 0.0), (0.0, 0.0, 1.0))
            h -= sum(abs(sum(a * b for a, b in zip(e, ax))) * extent / 2 for ax, extent in zip(axes, size))
        else:  # a cylinder along body z: (radius, length)
            h -= size[1] / 2 * abs(e[2]) + size[0] * math.hypot(e[0], e[1])
        lowest[part] = min(lowest.get(part, math.inf), h)
    return sorted((Touch(p, h) for p, h in lowest.items()), key=lambda t: t.height_m)


def axial_share(spec: PrototypeSpec, roll_deg: float, pitch_deg: float, arm: int) -> float:
    """The share of a vertical floor force on the cage of ``arm`` (1-based) that pushes the arm in
    (negative: it pulls the arm out, onto its stop): the sine of the angle by which the arm points
    below the horizon."""
    e = _down(roll_deg, pitch_deg)
    a = math.radians(spec.geometry.arm_angles_deg[arm - 1])
    return -(e[0] * math.cos(a) + e[1] * math.sin(a))


class DropRig(Rig):
    name = "drop"
    hover_start = False
    motors = False

    def build(self) -> None:
        self.mission = HoverReference(self.start, self.yaw)
        self.direction = (0.0, 0.0, -1.0)
        c = self.scenario.conditions
        self.roll_deg = float(self.variation.get("drop_roll_deg", c.drop_roll_deg))
        self.pitch_deg = float(self.variation.get("drop_pitch_deg", c.drop_pitch_deg))

    def setup(self, world: World) -> None:
        # Tilted as asked, the lowest point of its shapes at the drop height. (The world places the
        # base's centre of mass, which sits above the body frame's origin.)
        spec, variant = self.spec, self.scenario.vehicle.variant
        lowest = touch_order(spec, variant, self.roll_deg, self.pitch_deg)[0].height_m
        com = _shapes(spec, variant)[1]
        above = sum(a * b for a, b in zip(_down(self.roll_deg, self.pitch_deg), com))
        x, y, _ = world.state().position
        world.place((x, y, self.scenario.conditions.drop_height_m - lowest + above),
                    rpy=(math.radians(self.roll_deg), math.radians(self.pitch_deg), self.yaw))

    def conditions(self) -> dict:
        return {"drop_roll_deg": self.roll_deg, "drop_pitch_deg": self.pitch_deg}

    def obstacle_ids(self, world: World) -> list[int]:
        return [world.floor]  # the drop's obstacle is the floor itself

    def fall_surface(self, world: World) -> int | None:
        return None

    def probes(self) -> list:
        from ..probes import DropImpact, FullStop

        return [FullStop(self.direction), DropImpact()]  # (the fall stopped by the floor)


def tilt_toward(tilt_deg: float, toward_deg: float) -> tuple[float, float]:
    """The roll and pitch (deg) that tilt the robot by ``tilt_deg`` towards the body direction
    ``toward_deg`` (from body x, counter-clockwise: an arm's angle tilts that arm down by
    ``tilt_deg`` and leaves the two arms beside it level)."""
    b, a = math.radians(tilt_deg), math.radians(toward_deg)
    # World up in the body frame, (-sin p, cos p sin r, cos p cos r), leans away from the lowered side.
    pitch = math.asin(math.sin(b) * math.cos(a))
    roll = math.atan2(-math.sin(b) * math.sin(a), math.cos(b))
    return math.degrees(roll), math.degrees(pitch)
