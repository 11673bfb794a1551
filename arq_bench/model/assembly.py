"""The kinematic tree of the ARQ: links, joints, mass properties, visuals and collisions.

Three variants come from one spec:

* ``compliant``  the base plus four sliding arm links on prismatic joints along the arm axes
  (compression positive, limits [0, stroke]); the motor, propeller and cage ride on the slider;
* ``rigid``      the same links with the joints fixed, plus the jigs that lock them;
* ``no_battery`` the compliant robot without its battery (the paper's drop test);
* ``rigid_no_battery`` the locked robot without its battery (the drop test's comparison).

Mass properties come from the part meshes and densities plus the lumped components, combined
per link with the parallel-axis theorem; nothing here is typed in.

Collision geometry is simplified on purpose and kept apart from the visual meshes: the centre
stack and the battery are boxes; each cage arc is a chain of :data:`CAGE_SEGMENTS` boxes
of spheres as tall as the band, inside its outer face (an odd count, so one sits on the
tip): each touches a wall, a pole or a ladder tread at a single point, so the contact of a
pressed hoop grows sphere by sphere, and PyBullet's per-point contact stiffness means the
same thing in every rig. The motor and the propeller disc are cylinders; the outer arm is a
box. Boxes and cylinders are exact convex
primitives for Bullet, where a moving concave mesh would collide as its convex hull.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..cad.mass import MassProperties, box_inertia, combine, rotation_z
from ..cad.meshes import ResolvedPart, resolve_parts
from ..cad.parts import OUTER_ARM_START_M, arm_layout
from ..parts.cage import CAGE_SEGMENTS, cage_spheres  # noqa: F401  (CAGE_SEGMENTS: the model's public name)
from ..spec import PrototypeSpec
from ..stamp import VARIANTS

JIG_SIZE_M = (0.020, 0.016, 0.012)
FRAME_MASS_KG = 1e-6
"""Mass given to the massless frame links (rotor, Hall, magnet): PyBullet gives a link with no
<inertial> a mass of 1 kg, so each frame carries a token mass instead (12 frames: 12 mg)."""

COLOURS = {
    "centre_body": (0.15, 0.15, 0.15, 1.0),
    "inner_arm": (0.2, 0.2, 0.2, 1.0),
    "outer_arm": (0.2, 0.2, 0.2, 1.0),
    "bolt_barrel": (0.8, 0.65, 0.25, 1.0),
    "bolt_rod": (0.85, 0.7, 0.3, 1.0),
    "shock_body": (0.75, 0.1, 0.1, 1.0),
    "shock_rod": (0.8, 0.8, 0.8, 1.0),
    "hall_sensor": (0.1, 0.1, 0.1, 1.0),
    "magnet": (0.6, 0.6, 0.7, 1.0),
    "motor": (0.35, 0.35, 0.4, 1.0),
    "propeller": (0.2, 0.45, 0.9, 0.6),
    "cage": (0.95, 0.95, 0.9, 1.0),
    "component": (0.2, 0.6, 0.3, 1.0),
    "battery": (0.9, 0.75, 0.1, 1.0),
    "jig": (1.0, 0.5, 0.0, 1.0),
}


@dataclass(frozen=True)
class Visual:
    name: str
    xyz: tuple[float, float, float]
    yaw: float
    rgba: tuple[float, float, float, float]
    mesh_part: str = ""  # a part mesh, drawn in its own frame
    box: tuple[float, float, float] | None = None


@dataclass(frozen=True)
class Collision:
    name: str
    kind: str  # "box", "cylinder" (axis z) or "sphere"
    size: tuple[float, ...]  # box extents, (radius, length) or (radius,)
    xyz: tuple[float, float, float]
    yaw: float = 0.0


@dataclass(frozen=True)
class Solid:
    """One solid a link's mass is made of, in the link's frame, with the spec fields that govern
    it: ``mass_field`` its mass (a density, a part's or a component's mass), ``position_field`` its
    place (a component's position, turned by ``yaw`` into the link frame; "" for none). The URDF
    records them so that a draw of those fields can be applied to the loaded model exactly
    (:mod:`arq_bench.uncertainty`)."""

    mass: MassProperties
    mass_field: str = ""
    position_field: str = ""
    yaw: float = 0.0


@dataclass(frozen=True)
class Link:
    name: str
    mass: MassProperties
    visuals: tuple[Visual, ...] = ()
    collisions: tuple[Collision, ...] = ()
    solids: tuple[Solid, ...] = ()


@dataclass(frozen=True)
class Joint:
    name: str
    kind: str  # "prismatic" or "fixed"
    parent: str
    child: str
    xyz: tuple[float, float, float]
    yaw: float
    axis: tuple[float, float, float] = (1.0, 0.0, 0.0)
    lower: float = 0.0
    upper: float = 0.0
    effort: float = 0.0
    velocity: float = 0.0


@dataclass(frozen=True)
class Assembly:
    name: str
    variant: str
    links: tuple[Link, ...]
    joints: tuple[Joint, ...]
    parts: dict[str, ResolvedPart] = field(repr=False)
    part_masses_kg: dict[str, float] = field(default_factory=dict)

    @property
    def total_mass_kg(self) -> float:
        return sum(link.mass.mass for link in self.links)

    def link(self, name: str) -> Link:
        return next(link for link in self.links if link.name == name)


def _frame_link(name: str) -> Link:
    return Link(name, MassProperties.of(FRAME_MASS_KG, (0, 0, 0), np.eye(3) * 1e-12))


def _box_body(mass: float, size, xyz) -> MassProperties:
    return MassProperties.of(mass, xyz, box_inertia(mass, size))


def _rot(yaw: float, xyz) -> tuple[float, float, float]:
    return tuple(float(v) for v in rotation_z(yaw) @ np.asarray(xyz, dtype=float))


def build_assembly(spec: PrototypeSpec, variant: str = "compliant",
                   parts: dict[str, ResolvedPart] | None = None) -> Assembly:
    """Build one variant of the robot from the spec (``parts`` may be passed in to reuse them)."""
    if variant not in VARIANTS:
        raise ValueError(f"unknown variant {variant!r}; expected one of {VARIANTS}")
    parts = parts if parts is not None else resolve_parts(spec)
    g, d = spec.geometry, spec.dimensions
    lay = arm_layout(spec)
    yaws = [float(np.radians(a)) for a in g.arm_angles_deg]
    j = lay.joint_x

    base_bodies: list[Solid] = []
    base_visuals: list[Visual] = []
    arm_bodies: list[Solid] = []  # in the arm link frame, identical for every arm
    arm_visuals: list[Visual] = []
    for name, part in parts.items():
        governs = _part_mass_field(spec, name)
        if part.carrier == "base":
            base_bodies.append(Solid(part.mass, governs))
            base_visuals.append(Visual(name, (0.0, 0.0, 0.0), 0.0, COLOURS[name], mesh_part=name))
        elif part.carrier == "base_per_arm":
            for i, yaw in enumerate(yaws):
                base_bodies.append(Solid(part.mass.moved(rotation_z(yaw), (0, 0, 0)), governs))
                base_visuals.append(Visual(f"{name}_{i + 1}", (0.0, 0.0, 0.0), yaw, COLOURS[name],
                                           mesh_part=name))
        else:
            arm_bodies.append(Solid(part.mass.moved(np.eye(3), (-j, 0.0, 0.0)), governs))
            arm_visuals.append(Visual(name, (-j, 0.0, 0.0), 0.0, COLOURS[name], mesh_part=name))

    for cname, comp in spec.components.items():
        if comp.battery and variant.endswith("no_battery"):
            continue
        colour = COLOURS["battery" if comp.battery else "component"]
        mass_field, place = f"components.{cname}.mass_kg", f"components.{cname}.position_m"
        if not comp.per_arm:
            base_bodies.append(Solid(_box_body(comp.mass_kg, comp.size_m, comp.position_m), mass_field, place))
            base_visuals.append(Visual(cname, comp.position_m, 0.0, colour, box=comp.size_m))
        elif comp.on == "arm":
            xyz = (comp.position_m[0] - j, comp.position_m[1], comp.position_m[2])
            arm_bodies.append(Solid(_box_body(comp.mass_kg, comp.size_m, xyz), mass_field, place))
            arm_visuals.append(Visual(cname, xyz, 0.0, colour, box=comp.size_m))
        else:
            for i, yaw in enumerate(yaws):
                xyz = _rot(yaw, comp.position_m)
                base_bodies.append(Solid(_box_body(comp.mass_kg, comp.size_m, comp.position_m).moved(
                    rotation_z(yaw), (0, 0, 0)), mass_field, place, yaw))
                base_visuals.append(Visual(f"{cname}_{i + 1}", xyz, yaw, colour, box=comp.size_m))
    rigid = variant.startswith("rigid")
    if rigid:
        jig_mass = spec.rigid.jig_mass_kg / len(yaws)
        for i, yaw in enumerate(yaws):
            xyz = _rot(yaw, (j, 0.0, 0.0))
            base_bodies.append(Solid(_box_body(jig_mass, JIG_SIZE_M, (j, 0, 0)).moved(rotation_z(yaw), (0, 0, 0)),
                                     "rigid.jig_mass_kg"))
            base_visuals.append(Visual(f"jig_{i + 1}", xyz, yaw, COLOURS["jig"], box=JIG_SIZE_M))

    base_collisions = [
        Collision("centre_body", "box",
                  (*d.body_plate_size_m, d.body_plate_gap_m + 2 * d.body_plate_thickness_m), (0, 0, 0)),
    ]
    for cname, comp in spec.components.items():
        if comp.battery and not variant.endswith("no_battery"):
            base_collisions.append(Collision(cname, "box", comp.size_m, comp.position_m))
    arm_collisions = _arm_collisions(spec)

    links = [Link("base", combine(b.mass for b in base_bodies), tuple(base_visuals), tuple(base_collisions),
                  tuple(base_bodies))]
    joints = []
    arm_mass = combine(b.mass for b in arm_bodies)
    stroke = g.stroke_m
    for i, yaw in enumerate(yaws):
        n = i + 1
        links.append(Link(f"arm_{n}", arm_mass, tuple(arm_visuals), arm_collisions, tuple(arm_bodies)))
        joints.append(Joint(
            f"arm_joint_{n}", "fixed" if rigid else "prismatic", "base", f"arm_{n}",
            _rot(yaw, (j, 0.0, 0.0)), yaw, axis=(-1.0, 0.0, 0.0), lower=0.0, upper=stroke,
            effort=spec.springs.hard_stop_load_limit_n, velocity=20.0,
        ))
        for frame, parent, xyz, fyaw in (
            (f"rotor_{n}", f"arm_{n}", (lay.motor_x - j, 0.0, lay.prop_z), 0.0),
            (f"magnet_{n}", f"arm_{n}",
             (lay.magnet_x - d.magnet_thickness_m / 2 - j, 0.0, lay.hall_z), 0.0),
            (f"hall_{n}", "base", _rot(yaw, (lay.hall_x, 0.0, lay.hall_z)), yaw),
        ):
            links.append(_frame_link(frame))
            joints.append(Joint(f"{frame}_frame", "fixed", parent, frame, xyz, fyaw))

    part_masses = {name: p.mass.mass for name, p in parts.items()}
    return Assembly(spec.name, variant, tuple(links), tuple(joints), parts, part_masses)


def _part_mass_field(spec: PrototypeSpec, name: str) -> str:
    """The spec field a part's mass follows: its given mass, else its material's density."""
    part = getattr(spec.parts, name)
    if part.mass_kg is not None:
        return f"parts.{name}.mass_kg"
    return f"materials.{part.material}.density_kg_m3" if part.material else ""


def _arm_collisions(spec: PrototypeSpec) -> tuple[Collision, ...]:
    g, d = spec.geometry, spec.dimensions
    lay = arm_layout(spec)
    j = lay.joint_x
    # Spheres as tall as the band, inside its outer face: each touches a wall, a pole or a
    # tread at one point, so a pressed hoop's contact patch grows sphere by sphere.
    r, r_centre, angles = cage_spheres(spec)
    out = []
    for k, a in enumerate(angles):
        xyz = (lay.cage_centre_x + r_centre * np.cos(a) - j, r_centre * np.sin(a), g.cage_band_centre_z_m)
        out.append(Collision(f"cage_{k}", "sphere", (r,), tuple(map(float, xyz)), float(a)))
    out.append(Collision("motor", "cylinder", (d.motor_radius_m, d.motor_height_m),
                         (lay.motor_x - j, 0.0, lay.motor_z)))
    out.append(Collision("propeller", "cylinder", (g.prop_radius_m, d.propeller_thickness_m),
                         (lay.motor_x - j, 0.0, lay.prop_z)))
    x0, x1 = j + OUTER_ARM_START_M, lay.motor_x + d.motor_radius_m
    out.append(Collision("outer_arm", "box", (x1 - x0, *d.arm_section_m),
                         ((x0 + x1) / 2 - j, 0.0, lay.arm_z)))
    return tuple(out)




def vehicle_mass_properties(spec: PrototypeSpec, variant: str = "compliant") -> MassProperties:
    """The whole vehicle as one rigid body at rest (arms at full length), in the body frame.

    This is what the onboard controller is given as m and J: the model's values, as a real
    robot would be given identified ones.
    """
    assembly = build_assembly(spec, variant)
    placed = {"base": (np.eye(3), np.zeros(3))}
    bodies = []
    for joint in assembly.joints:  # parents come before children
        r_parent, t_parent = placed[joint.parent]
        r = r_parent @ rotation_z(joint.yaw)
        placed[joint.child] = (r, t_parent + r_parent @ np.asarray(joint.xyz))
    for link in assembly.links:
        r, t = placed[link.name]
        bodies.append(link.mass.moved(r, t))
    return combine(bodies)
