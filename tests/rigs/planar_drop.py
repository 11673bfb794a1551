"""An independent reference for the drop: the robot as one rigid body in its roll plane.

For a drop tilted about body x only, the ARQ is symmetric about its y-z plane (arms at ±45° and
±135°), so its motion is planar: y, z and the roll angle. This model keeps only what that motion
needs, computed from the spec's numbers, not from PyBullet or the package's physics: the mass
and roll inertia of the locked robot, its cage spheres as circles at their y and band height, the
centre body's box as four corners. The cage spheres touch the floor with the model's own contact
law (a spring-damper per point, ``contact.stiffness_n_m`` and ``contact.damping_n_s_m``, the
force never pulling), the centre body as a rigid, perfectly plastic contact (a velocity-level
impulse per corner, no penetration recovery), both with Coulomb friction (Bullet multiplies the
two bodies' coefficients: the spec's cage friction times the floor's 0.5, and the PyBullet
default 0.5 for the centre body). Its own integrator: semi-implicit Euler at 5 µs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

FLOOR_FRICTION = 0.5
"""PyBullet's default lateral friction, which the floor and the centre body keep."""


@dataclass(frozen=True)
class RollPlane:
    mass_kg: float
    inertia_kg_m2: float  # about body x, through the centre of mass
    sphere_radius_m: float
    circles: np.ndarray  # (n, 2): the cage spheres' centres (y, z) from the centre of mass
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


def roll_plane_model(spec, variant: str = "rigid_no_battery", lowered_deg: float = -90.0) -> RollPlane:
    """The plane model of a variant of the robot (its arms at full length) for a tilt that lowers
    the body direction ``lowered_deg`` (-90°: a roll, lowering -y; an arm's angle: towards that
    arm). The robot is symmetric about that plane for either; its coordinate y is minus the
    projection on the lowered direction, so a positive "roll" lowers it."""
    from arq_bench.cad.parts import arm_layout
    from arq_bench.model.assembly import cage_spheres, vehicle_mass_properties

    mp = vehicle_mass_properties(spec, variant)
    z0 = mp.com[2]
    g, d = spec.geometry, spec.dimensions
    lo = math.radians(lowered_deg)
    ux, uy = math.cos(lo), math.sin(lo)
    r, r_centre, angles = cage_spheres(spec)
    x0 = arm_layout(spec).cage_centre_x
    circles = []
    for a in map(math.radians, g.arm_angles_deg):
        for t in angles:
            x, y = x0 + r_centre * math.cos(t), r_centre * math.sin(t)
            bx, by = math.cos(a) * x - math.sin(a) * y, math.sin(a) * x + math.cos(a) * y
            circles.append([-(ux * bx + uy * by), g.cage_band_centre_z_m - z0])
    hx, hy = (s / 2 for s in d.body_plate_size_m)
    hz = (d.body_plate_gap_m + 2 * d.body_plate_thickness_m) / 2
    corners = np.array([[-(ux * sx * hx + uy * sy * hy), sz * hz - z0]
                        for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    axis = np.array([-uy, ux, 0.0])  # the tilt's axis: a positive turn about it lowers (ux, uy)
    c = spec.contact
    return RollPlane(mp.mass, float(axis @ mp.inertia_matrix @ axis), r, np.array(circles), corners,
                     c.stiffness_n_m, c.damping_n_s_m, c.friction * FLOOR_FRICTION, FLOOR_FRICTION * FLOOR_FRICTION)


def _turned(points: np.ndarray, phi: float) -> np.ndarray:
    """Body (y, z) offsets in the world after a roll by ``phi`` (a positive roll lowers -y)."""
    c, s = math.cos(phi), math.sin(phi)
    return np.stack([c * points[:, 0] - s * points[:, 1], s * points[:, 0] + c * points[:, 1]], axis=1)


def plastic_drop(m: RollPlane, roll_deg: float, v0_m_s: float = math.sqrt(2 * 9.81 * 1.8), t_end: float = 0.03,
                 dt: float = 5e-6, gravity: float = 9.81, iterations: int = 20) -> Bounce:
    """Drop the model tilted by ``roll_deg``, its lowest point on the floor, falling at ``v0_m_s``;
    its state ``t_end`` later."""
    phi = math.radians(roll_deg)
    lowest = min((_turned(m.circles, phi)[:, 1] - m.sphere_radius_m).min(), _turned(m.corners, phi)[:, 1].min())
    z, vy, vz, om = -lowest, 0.0, -v0_m_s, 0.0
    inv_m, inv_i = 1.0 / m.mass_kg, 1.0 / m.inertia_kg_m2
    t = 0.0
    while t < t_end:
        # Cage spheres: spring-damper per point, at the bottom of each circle.
        w = _turned(m.circles, phi)
        ry, rz = w[:, 0], w[:, 1] - m.sphere_radius_m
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
    py, pz = m.circles[i, 0], m.circles[i, 1] - m.sphere_radius_m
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
    rad = np.r_[np.full(nc, m.sphere_radius_m), np.zeros(len(m.corners))]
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
