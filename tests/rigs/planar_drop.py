"""An independent reference for the drop: the robot as one rigid body in its roll plane.

For a drop tilted about body x only, the ARQ is symmetric about its y-z plane (arms at ±45° and
±135°), so its motion is planar: y, z and the roll angle. This model keeps only what that motion
needs, computed from the spec's numbers and the model's shapes, not from PyBullet or the
package's physics: the mass and roll inertia of the locked robot, the collision shapes of its arm
links (the cage spheres as circles, the motor's cylinder by its rims, the outer arm's box by its
corners), the centre body's box by its corners. The arm links' shapes touch the floor with the
model's own contact law (a spring-damper per point, ``contact.stiffness_n_m`` and
``contact.damping_n_s_m``, the force never pulling), the centre body as a rigid, perfectly
plastic contact (a velocity-level impulse per corner, no penetration recovery), both with
Coulomb friction. Bullet multiplies the two bodies' coefficients, so each is the product the
simulation has: the spec's cage friction times the floor's, and the centre body's times the
floor's, the floor's and the centre body's read from the URDFs the world loads (PyBullet's
default where one states none). Its own integrator: semi-implicit Euler at 5 µs.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

PYBULLET_DEFAULT_FRICTION = 0.5
"""The lateral friction PyBullet gives a link whose URDF states none."""


def urdf_friction(path: Path, link: str) -> float:
    """The lateral friction a URDF states for ``link`` (its ``<contact><lateral_friction>``), or
    PyBullet's default where it states none."""
    el = ET.parse(path).getroot().find(f"./link[@name='{link}']/contact/lateral_friction")
    return PYBULLET_DEFAULT_FRICTION if el is None else float(el.get("value"))


@dataclass(frozen=True)
class RollPlane:
    mass_kg: float
    inertia_kg_m2: float  # about body x, through the centre of mass
    radii: np.ndarray  # (n,): each soft point's radius (a cage sphere's; 0 for a corner or a rim)
    circles: np.ndarray  # (n, 2): the arms' soft points (y, z) from the centre of mass
    corners: np.ndarray  # (4, 2): the centre box's corners (y, z) from the centre of mass
    cage_k_n_m: float
    cage_c_n_s_m: float
    cage_mu: float
    body_mu: float


@dataclass(frozen=True)
class Bounce:
    vz: float  # vertical velocity of the centre of mass, m/s
    roll_rate: float  # rad/s
    roll_deg: float


def _outline(kind: str, size, xyz, yaw: float) -> list[tuple[float, float, float, float]]:
    """A collision shape (in its arm link's frame) as the points (x, y, z, radius) that can touch
    a floor: a sphere's centre and radius, a box's eight corners, a cylinder's (axis z) two rims
    at their extremes along the link's x and y."""
    x, y, z = xyz
    if kind == "sphere":
        return [(x, y, z, size[0])]
    c, s = math.cos(yaw), math.sin(yaw)
    if kind == "box":
        hx, hy, hz = (e / 2 for e in size)
        return [(x + c * a * hx - s * b * hy, y + s * a * hx + c * b * hy, z + h * hz, 0.0)
                for a in (-1, 1) for b in (-1, 1) for h in (-1, 1)]
    r, half = size[0], size[1] / 2
    return [(x + dx, y + dy, z + h * half, 0.0) for dx, dy in ((r, 0), (-r, 0), (0, r), (0, -r)) for h in (-1, 1)]


def roll_plane_model(spec, variant: str = "rigid_no_battery", lowered_deg: float = -90.0) -> RollPlane:
    """The plane model of a variant of the robot (its arms at full length) for a tilt that lowers
    the body direction ``lowered_deg`` (-90°: a roll, lowering -y; an arm's angle: towards that
    arm). The robot is symmetric about that plane for either; its coordinate y is minus the
    projection on the lowered direction, so a positive "roll" lowers it.

    Every collision shape of the arm links touches with the cage's contact law (PyBullet sets
    contact parameters per link): the cage's spheres, and, reached once the soft cage has sunk
    in, the motor's and the outer arm's."""
    from arq_bench.model.assembly import build_assembly, vehicle_mass_properties
    from arq_bench.stamp import fresh_urdf
    from arq_bench.workspace import urdf_dir_for

    mp = vehicle_mass_properties(spec, variant)
    z0 = mp.com[2]
    d = spec.dimensions
    lo = math.radians(lowered_deg)
    ux, uy = math.cos(lo), math.sin(lo)
    assembly = build_assembly(spec, variant)
    mounts = {j.child: j for j in assembly.joints if j.parent == "base" and j.child.startswith("arm_")}
    circles, radii = [], []
    for link in assembly.links:
        if link.name not in mounts:
            continue
        j = mounts[link.name]
        c, s = math.cos(j.yaw), math.sin(j.yaw)
        for shape in link.collisions:
            for x, y, z, r in _outline(shape.kind, shape.size, shape.xyz, shape.yaw):
                bx, by = j.xyz[0] + c * x - s * y, j.xyz[1] + s * x + c * y
                circles.append([-(ux * bx + uy * by), j.xyz[2] + z - z0])
                radii.append(r)
    hx, hy = (s / 2 for s in d.body_plate_size_m)
    hz = (d.body_plate_gap_m + 2 * d.body_plate_thickness_m) / 2
    corners = np.array([[-(ux * sx * hx + uy * sy * hy), sz * hz - z0]
                        for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    axis = np.array([-uy, ux, 0.0])  # the tilt's axis: a positive turn about it lowers (ux, uy)
    c = spec.contact
    urdf = urdf_dir_for(spec.source_path)
    floor_mu = urdf_friction(urdf / "obstacles" / "floor.urdf", "floor")
    body_mu = urdf_friction(fresh_urdf(spec, variant, urdf), "base") * floor_mu
    return RollPlane(mp.mass, float(axis @ mp.inertia_matrix @ axis), np.array(radii), np.array(circles), corners,
                     c.stiffness_n_m, c.damping_n_s_m, c.friction * floor_mu, body_mu)


def _turned(points: np.ndarray, phi: float) -> np.ndarray:
    """Body (y, z) offsets in the world after a roll by ``phi`` (a positive roll lowers -y)."""
    c, s = math.cos(phi), math.sin(phi)
    return np.stack([c * points[:, 0] - s * points[:, 1], s * points[:, 0] + c * points[:, 1]], axis=1)


def plastic_drop(m: RollPlane, roll_deg: float, v0_m_s: float = math.sqrt(2 * 9.81 * 1.8), t_end: float = 0.03,
                 dt: float = 5e-6, gravity: float = 9.81, iterations: int = 20) -> Bounce:
    """Drop the model tilted by ``roll_deg``, its lowest point on the floor, falling at ``v0_m_s``;
    its state ``t_end`` later."""
    phi = math.radians(roll_deg)
    lowest = min((_turned(m.circles, phi)[:, 1] - m.radii).min(), _turned(m.corners, phi)[:, 1].min())
    z, vy, vz, om = -lowest, 0.0, -v0_m_s, 0.0
    inv_m, inv_i = 1.0 / m.mass_kg, 1.0 / m.inertia_kg_m2
    t = 0.0
    while t < t_end:
        # The arms' shapes: spring-damper per point, at the bottom of each circle.
        w = _turned(m.circles, phi)
        ry, rz = w[:, 0], w[:, 1] - m.radii
        pen = -(z + rz)
        vpy, vpz = vy - om * rz, vz + om * ry
        fn = np.where(pen > 0.0, np.maximum(0.0, m.cage_k_n_m * pen - m.cage_c_n_s_m * vpz), 0.0)
        ft = -m.cage_mu * fn * np.clip(vpy / 1e-3, -1.0, 1.0)
        vy += dt * ft.sum() * inv_m
        vz += dt * (fn.sum() * inv_m - gravity)
        om += dt * (ry * fn - rz * ft).sum() * inv_i
        # Centre body: rigid, plastic; sequential impulses at the corners that touch.
        touching = [(py, pz) for py, pz in _turned(m.corners, phi) if z + pz <= 0.0]
        jn, jt = [0.0] * len(touching), [0.0] * len(touching)
        for _ in range(iterations):
            for i, (py, pz) in enumerate(touching):
                new = max(0.0, jn[i] - (vz + om * py) / (inv_m + py * py * inv_i))
                vz += (new - jn[i]) * inv_m
                om += py * (new - jn[i]) * inv_i
                jn[i] = new
                lim = m.body_mu * jn[i]
                new = max(-lim, min(lim, jt[i] - (vy - om * pz) / (inv_m + pz * pz * inv_i)))
                vy += (new - jt[i]) * inv_m
                om -= pz * (new - jt[i]) * inv_i
                jt[i] = new
        z += dt * vz
        phi += dt * om
        t += dt
    return Bounce(vz, om, math.degrees(phi))


def tip_over_rate(m: RollPlane, roll_deg: float) -> float:
    """The roll rate (rad/s, magnitude) that carries the robot, pivoting on the bottom of its far
    (+y) cage at roll ``roll_deg``, over that cage: its kinetic energy about the pivot,
    ½ (I + m d²) ω², must lift the centre of mass to the height d of the pivot's distance."""
    i = int(np.argmax(m.circles[:, 0]))
    py, pz = m.circles[i, 0], m.circles[i, 1] - m.radii[i]
    d = math.hypot(py, pz)
    phi = math.radians(roll_deg)
    height = -(math.sin(phi) * py + math.cos(phi) * pz)  # centre of mass above the pivot now
    return math.sqrt(2 * m.mass_kg * 9.81 * (d - height) / (m.inertia_kg_m2 + m.mass_kg * d * d))


def penalty_drop(m: RollPlane, roll_deg: float, v0_m_s: float = math.sqrt(2 * 9.81 * 1.8), t_end: float = 0.03,
                 dt: float = 2e-6, gravity: float = 9.81, body_k_n_m: float = 1e7, body_zeta: float = 4.0) -> Bounce:
    """As :func:`plastic_drop`, but the centre body's corners touch through a stiff, heavily damped
    spring each (``body_k_n_m``, damping ``body_zeta`` times critical for half the mass), all at
    once: the regularised contact of a real, slightly compliant body. Where the body lands flat
    while it spins, sequential plastic impulses and this give different outcomes (rigid
    multi-contact impact is not unique)."""
    phi = math.radians(roll_deg)
    pts = np.vstack([m.circles, m.corners])
    nc = len(m.circles)
    k = np.r_[np.full(nc, m.cage_k_n_m), np.full(len(m.corners), body_k_n_m)]
    c = np.r_[np.full(nc, m.cage_c_n_s_m),
              np.full(len(m.corners), 2 * body_zeta * math.sqrt(body_k_n_m * m.mass_kg / 2))]
    mu = np.r_[np.full(nc, m.cage_mu), np.full(len(m.corners), m.body_mu)]
    rad = np.r_[m.radii, np.zeros(len(m.corners))]
    w = _turned(pts, phi)
    z, vy, vz, om = -(w[:, 1] - rad).min(), 0.0, -v0_m_s, 0.0
    t = 0.0
    while t < t_end:
        w = _turned(pts, phi)
        ry, rz = w[:, 0], w[:, 1] - rad
        pen = -(z + rz)
        vpy, vpz = vy - om * rz, vz + om * ry
        fn = np.where(pen > 0.0, np.maximum(0.0, k * pen - c * vpz), 0.0)
        ft = -mu * fn * np.clip(vpy / 1e-3, -1.0, 1.0)
        vy += dt * ft.sum() / m.mass_kg
        vz += dt * (fn.sum() / m.mass_kg - gravity)
        om += dt * (ry * fn - rz * ft).sum() / m.inertia_kg_m2
        z += dt * vz
        phi += dt * om
        t += dt
    return Bounce(vz, om, math.degrees(phi))
