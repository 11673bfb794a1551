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

import collections
import math
from dataclasses import dataclass
from typing import ClassVar

from ...model.assembly import build_assembly
from ...onboard.supervisor import HoverReference
from ...physics.world import World
from ...spec import PrototypeSpec
from ...spec.schema import GRAVITY_M_S2
from ..outcome import TrialSummary
from ..probes import FullStop, Probe, part_of
from .base import Rig, num

ACC_WINDOW_S = 1e-3
"""The drop's body acceleration is the velocity change over this window (the bench's physics step),
whatever the physics step: a stiff contact stops its part within one step, so the same figure per
step would grow as the step shrinks."""


@dataclass
class DropSummary(TrialSummary):
    """The drop's figures on top of every trial's (:class:`DropImpact` fills them). The centre
    body's acceleration is what an accelerometer on it reads, averaged over each physics step."""

    sustains_flight: ClassVar[bool] = False  # (no flight to sustain: surviving is success)
    first_contact_part: str | None = None  # what met the floor first: "cage 1".."cage 4" or "body"
    first_impact_peak_acc_m_s2: float | None = None  # centre body, from first contact until the body touches
    peak_body_acc_m_s2: float = 0.0  # centre body, from first contact to the end
    body_touchdown_speed_m_s: float | None = None  # the centre body's speed into the floor when it first touches
    peak_stop_impulse_n_s: float = 0.0  # largest hard-stop impulse in one physics step (the preload's F0 dt at rest)
    end_tilt_deg: float | None = None  # tilt at the end of the trial (over 90: landed upside down)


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
    description = "free fall from a height, motors off, onto the floor (surviving is success)"
    hover_start = False
    motors = False
    summary = DropSummary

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
        return [FullStop(self.direction), DropImpact()]  # (the fall stopped by the floor)

    @classmethod
    def trial_line(cls, outcome: str, s: dict) -> str:
        q = max(s.get("max_compression_m") or [0.0])
        return (f"{outcome:10s} first on the floor {s.get('first_contact_part')} at "
                f"{num(s.get('contact_speed_m_s'))} m/s, arm in {q * 1e3:.1f} mm, "
                f"hard stop {num(s.get('peak_stop_impulse_n_s'), fmt='.3f')} N s, "
                f"cage {num(s.get('peak_cage_force_n'), fmt='.0f')} N, "
                f"body {num(s.get('first_impact_peak_acc_m_s2'), 1 / 9.81, '.0f')} g before it touches, "
                f"meets the floor at {num(s.get('body_touchdown_speed_m_s'))} m/s, "
                f"{num(s.get('peak_body_acc_m_s2'), 1 / 9.81, '.0f')} g, "
                f"end tilt {num(s.get('end_tilt_deg'), fmt='.0f')} deg")


class DropImpact(Probe):
    """The drop's impact, read at every physics step: what met the floor first (:func:`part_of`),
    the centre body's acceleration (its velocity change over :data:`ACC_WINDOW_S`, gravity taken
    out: what an accelerometer on it reads) over the first impact (until the centre body itself
    touches) and over the whole trial, the speed at which the centre body meets the floor (its
    contact point's, from the step before), the largest hard-stop impulse in one step, and the
    tilt at the end.

    Impulses and speeds are the figures that hold at any step size: a hard stop or the centre
    body's contact stops its part within one step, so a load read as force (impulse over the step)
    grows as the step shrinks (docs/fidelity.md, "The drop rig")."""

    def attach(self, s, world, flight) -> None:
        super().attach(s, world, flight)
        self._prev = world.state()
        self._window = collections.deque([(self._prev.t_s, self._prev.velocity)])
        self._body_seen = False

    def on_contacts(self, contacts, before) -> None:
        s, world = self.s, self.world
        floor = [p for p in contacts if p.distance_m <= 0.0 or p.normal_force_n > 0.0]
        if not floor:
            return
        prev = self._prev
        if s.first_contact_part is None:
            s.first_contact_part = part_of(min(floor, key=lambda p: p.distance_m), prev, world.arm_angles_rad)
        if self._body_seen:
            return
        body = [p for p in floor if p.link == -1]
        if body:
            self._body_seen = True
            s.body_touchdown_speed_m_s = max(_speed_into(p, prev) for p in body)

    def on_arms(self, arms) -> None:
        j = max(arms.stop_impulse)
        if j > self.s.peak_stop_impulse_n_s:
            self.s.peak_stop_impulse_n_s = j

    def on_step(self) -> None:
        s, window = self.s, self._window
        state = self._prev = self.world.state()
        t = state.t_s
        window.append((t, state.velocity))
        while len(window) > 2 and t - window[1][0] >= ACC_WINDOW_S - 1e-9:
            window.popleft()
        if s.contact_time_s is None:
            return
        t0, u = window[0]
        h, v = t - t0, state.velocity
        acc = math.sqrt((v[0] - u[0]) ** 2 + (v[1] - u[1]) ** 2 + (v[2] - u[2] + GRAVITY_M_S2 * h) ** 2) / h
        if acc > s.peak_body_acc_m_s2:
            s.peak_body_acc_m_s2 = acc
        if not self._body_seen and acc > (s.first_impact_peak_acc_m_s2 or 0.0):
            s.first_impact_peak_acc_m_s2 = acc

    def finish(self) -> None:
        self.s.end_tilt_deg = math.degrees(math.acos(max(-1.0, min(1.0, self.world.state().rotation_rows[2][2]))))


def _speed_into(p, state) -> float:
    """How fast the vehicle's material point at contact ``p`` moved into the other body, from a
    state read before the contact (rigid-body velocity at the point: v + omega x r)."""
    r, w = state.rotation_rows, state.rates_body
    wx, wy, wz = (r[i][0] * w[0] + r[i][1] * w[1] + r[i][2] * w[2] for i in range(3))
    dx, dy, dz = (p.position[i] - state.position[i] for i in range(3))
    vx = state.velocity[0] + wy * dz - wz * dy
    vy = state.velocity[1] + wz * dx - wx * dz
    vz = state.velocity[2] + wx * dy - wy * dx
    n = p.normal
    return -(vx * n[0] + vy * n[1] + vz * n[2])


def tilt_toward(tilt_deg: float, toward_deg: float) -> tuple[float, float]:
    """The roll and pitch (deg) that tilt the robot by ``tilt_deg`` towards the body direction
    ``toward_deg`` (from body x, counter-clockwise: an arm's angle tilts that arm down by
    ``tilt_deg`` and leaves the two arms beside it level)."""
    b, a = math.radians(tilt_deg), math.radians(toward_deg)
    # World up in the body frame, (-sin p, cos p sin r, cos p cos r), leans away from the lowered side.
    pitch = math.asin(math.sin(b) * math.cos(a))
    roll = math.atan2(-math.sin(b) * math.sin(a), math.cos(b))
    return math.degrees(roll), math.degrees(pitch)
