"""Parametric CAD of the ARQ: one watertight trimesh per part, drawn from the prototype spec.

Frames. ``centre_body`` is drawn in the body frame. Every per-arm part (fixed or sliding) is
drawn in the *arm-local* frame of an arm pointing along +x: origin at the body centre, x
outwards along the arm, z up. The URDF places one copy per arm by rotating it about z by the
arm angle, and shifts the sliding parts into the sliding link's frame. A user's STL that
replaces a part must be exported in the same frame, in metres (or say ``mesh_units = "mm"``).

Layout along an arm at rest (x in the arm-local frame, bolt axis at z = 0)::

    inner arm  [inner_arm_start, joint]       onyx bar under the bolt          (fixed)
    barrel     [joint - barrel_length, joint] brass tube of the surface bolt   (fixed)
    rod        [joint - 15 mm, joint + 30 mm] brass bolt sliding in the barrel (sliding)
    shock body [joint - body_length, joint]   at z = shock_offset_z            (fixed)
    shock rod  [joint - 5 mm, ...]            piston rod                       (sliding)
    outer arm  [joint + 10 mm, motor + r]     onyx bar carrying the motor      (sliding)
    motor, propeller disc, cage arc and spokes                                 (sliding)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import trimesh

from ..spec import PrototypeSpec

Carrier = Literal["base", "base_per_arm", "arm"]

SECTIONS = 48
"""Facets around a generated cylinder; the volume error is below 0.3 %, the trimesh mass
properties are exact for the faceted solid."""

PART_CARRIER: dict[str, Carrier] = {
    "centre_body": "base",
    "inner_arm": "base_per_arm",
    "bolt_barrel": "base_per_arm",
    "shock_body": "base_per_arm",
    "hall_sensor": "base_per_arm",
    "bolt_rod": "arm",
    "shock_rod": "arm",
    "outer_arm": "arm",
    "motor": "arm",
    "propeller": "arm",
    "cage": "arm",
    "magnet": "arm",
}
"""Which link carries each part: the centre body once, the centre body once per arm, or the
sliding arm link."""

ROD_BEHIND_JOINT_M = 0.015
SHOCK_ROD_BEHIND_JOINT_M = 0.005
OUTER_ARM_START_M = 0.010


@dataclass(frozen=True)
class ArmLayout:
    """Where the parts of one arm sit, in the arm-local frame at rest (derived from the spec)."""

    joint_x: float
    arm_z: float
    motor_x: float
    motor_z: float
    prop_z: float
    cage_centre_x: float
    hall_x: float
    hall_z: float
    magnet_x: float


def arm_layout(spec: PrototypeSpec) -> ArmLayout:
    g, d = spec.geometry, spec.dimensions
    arm_z = -(d.bolt_barrel_radii_m[1] + d.arm_section_m[1] / 2)
    motor_z = arm_z + d.arm_section_m[1] / 2 + d.motor_height_m / 2
    hall_z = d.bolt_barrel_radii_m[1] + d.magnet_radius_m
    return ArmLayout(
        joint_x=g.joint_radius_m,
        arm_z=arm_z,
        motor_x=g.motor_radius_m,
        motor_z=motor_z,
        prop_z=g.prop_height_m,
        cage_centre_x=g.cage_centre_m,
        hall_x=g.hall_radius_m,
        hall_z=hall_z,
        # Magnet face towards the sensor, so that the gap closes to hall_gap_at_full_stroke.
        magnet_x=g.hall_radius_m + g.hall_gap_at_full_stroke_m + g.stroke_m + d.magnet_thickness_m / 2,
    )


def _along_x(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """Turn a z-axis primitive so that its axis lies along x."""
    mesh.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]))
    return mesh


def _translate(mesh: trimesh.Trimesh, xyz) -> trimesh.Trimesh:
    mesh.apply_translation(xyz)
    return mesh


def _bar(x0: float, x1: float, section, z: float) -> trimesh.Trimesh:
    """A straight bar along x from x0 to x1 with a (width, height) section."""
    w, h = section
    return _translate(trimesh.creation.box(extents=[x1 - x0, w, h]), [(x0 + x1) / 2, 0.0, z])


def _rod_x(x0: float, x1: float, radius: float, z: float) -> trimesh.Trimesh:
    cyl = _along_x(trimesh.creation.cylinder(radius=radius, height=x1 - x0, sections=SECTIONS))
    return _translate(cyl, [(x0 + x1) / 2, 0.0, z])


def _strut(p0, p1, section, z: float) -> trimesh.Trimesh:
    """A box strut in the horizontal plane from point p0 to p1 (x, y)."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    length = float(np.linalg.norm(p1 - p0))
    box = trimesh.creation.box(extents=[length, section[0], section[1]])
    angle = float(np.arctan2(*(p1 - p0)[::-1]))
    box.apply_transform(trimesh.transformations.rotation_matrix(angle, [0, 0, 1]))
    mid = (p0 + p1) / 2
    return _translate(box, [mid[0], mid[1], z])


def arc_band(
    radius_outer: float, wall: float, height: float, half_angle: float, sections: int = 64
) -> trimesh.Trimesh:
    """A watertight band of rectangular section swept along a circular arc about +x.

    The arc is centred on the origin in the xy plane, spans [-half_angle, +half_angle] about
    the +x axis (a full ring is not allowed: half_angle < pi), and its section is ``wall``
    radially by ``height`` in z, centred on z = 0.
    """
    r_in, r_out = radius_outer - wall, radius_outer
    angles = np.linspace(-half_angle, half_angle, sections + 1)
    corners = [(r_in, -height / 2), (r_out, -height / 2), (r_out, height / 2), (r_in, height / 2)]
    verts = np.array(
        [[r * np.cos(a), r * np.sin(a), z] for a in angles for (r, z) in corners], dtype=float
    )
    faces = []
    for k in range(sections):
        a, b = 4 * k, 4 * (k + 1)
        for c in range(4):
            c2 = (c + 1) % 4
            faces += [[a + c, b + c, b + c2], [a + c, b + c2, a + c2]]
    last = 4 * sections
    faces += [[0, 2, 1], [0, 3, 2], [last, last + 1, last + 2], [last, last + 2, last + 3]]
    mesh = trimesh.Trimesh(verts, np.array(faces), process=True)
    trimesh.repair.fix_normals(mesh)
    return mesh


def generate_part(name: str, spec: PrototypeSpec) -> trimesh.Trimesh:
    """The parametric mesh of one part, in its frame (see the module docstring)."""
    g, d = spec.geometry, spec.dimensions
    lay = arm_layout(spec)
    j = lay.joint_x
    if name == "centre_body":
        sx, sy = d.body_plate_size_m
        t, gap, rs = d.body_plate_thickness_m, d.body_plate_gap_m, d.body_standoff_radius_m
        pieces = [
            _translate(trimesh.creation.box(extents=[sx, sy, t]), [0, 0, s * (gap + t) / 2])
            for s in (-1, 1)
        ]
        inset = 3 * rs
        for px in (-1, 1):
            for py in (-1, 1):
                pieces.append(
                    _translate(
                        trimesh.creation.cylinder(radius=rs, height=gap, sections=SECTIONS),
                        [px * (sx / 2 - inset), py * (sy / 2 - inset), 0.0],
                    )
                )
        return trimesh.util.concatenate(pieces)
    if name == "inner_arm":
        return _bar(d.inner_arm_start_m, j, d.arm_section_m, lay.arm_z)
    if name == "bolt_barrel":
        r_in, r_out = d.bolt_barrel_radii_m
        tube = trimesh.creation.annulus(r_min=r_in, r_max=r_out, height=d.bolt_barrel_length_m,
                                        sections=SECTIONS)
        return _translate(_along_x(tube), [j - d.bolt_barrel_length_m / 2, 0.0, 0.0])
    if name == "bolt_rod":
        x0 = j - ROD_BEHIND_JOINT_M
        return _rod_x(x0, x0 + d.bolt_rod_length_m, d.bolt_rod_radius_m, 0.0)
    if name == "shock_body":
        return _rod_x(j - d.shock_body_length_m, j, d.shock_body_radius_m, d.shock_offset_z_m)
    if name == "shock_rod":
        x0 = j - SHOCK_ROD_BEHIND_JOINT_M
        return _rod_x(x0, x0 + d.shock_rod_length_m, d.shock_rod_radius_m, d.shock_offset_z_m)
    if name == "outer_arm":
        return _bar(j + OUTER_ARM_START_M, lay.motor_x + d.motor_radius_m, d.arm_section_m, lay.arm_z)
    if name == "motor":
        cyl = trimesh.creation.cylinder(radius=d.motor_radius_m, height=d.motor_height_m,
                                        sections=SECTIONS)
        return _translate(cyl, [lay.motor_x, 0.0, lay.motor_z])
    if name == "propeller":
        disc = trimesh.creation.cylinder(radius=g.prop_radius_m, height=d.propeller_thickness_m,
                                         sections=SECTIONS)
        return _translate(disc, [lay.motor_x, 0.0, lay.prop_z])
    if name == "cage":
        half = np.radians(g.cage_arc_half_angle_deg)
        band = _translate(
            arc_band(g.cage_arc_radius_m, g.cage_wall_m, g.cage_band_height_m, half),
            [lay.cage_centre_x, 0.0, g.cage_band_centre_z_m],
        )
        r_in = g.cage_arc_radius_m - g.cage_wall_m
        spoke_z = g.cage_band_centre_z_m - g.cage_band_height_m / 2 + d.cage_spoke_section_m[1] / 2
        hub = (lay.motor_x + d.motor_radius_m, 0.0)
        ends = [(lay.cage_centre_x + r_in * np.cos(a), r_in * np.sin(a)) for a in (-half, half)]
        tip = (lay.cage_centre_x + r_in, 0.0)
        spokes = [_strut((lay.motor_x, 0.0), e, d.cage_spoke_section_m, spoke_z) for e in ends]
        spokes.append(_strut(hub, tip, d.cage_spoke_section_m, spoke_z))
        return trimesh.util.concatenate([band, *spokes])
    if name == "hall_sensor":
        # A1302 "UA" package: 4 x 3 x 1.6 mm, branded face towards the magnet (+x).
        return _translate(trimesh.creation.box(extents=[0.0016, 0.004, 0.003]),
                          [lay.hall_x - 0.0008, 0.0, lay.hall_z])
    if name == "magnet":
        return _rod_x(
            lay.magnet_x - d.magnet_thickness_m / 2,
            lay.magnet_x + d.magnet_thickness_m / 2,
            d.magnet_radius_m,
            lay.hall_z,
        )
    raise KeyError(f"no parametric model for part {name!r}")
