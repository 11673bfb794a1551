"""Obstacle models for the rigs (urdf/obstacles/): floor, wall, pole, step ladder, hitter.

Every obstacle is generated from its parameters, so a rig can ask for a pole of another
diameter or a ladder of another seed; ``arq-bench urdf build`` writes the default ones.
Frames: the floor's top face is z = 0; the wall's and the ladder's contact face is the plane
x = 0 of their own frame, facing -x; the pole's axis is the z axis of its frame.
Static obstacles have zero mass (PyBullet fixes them in place).

Friction. Bullet combines the lateral friction of two touching bodies by their product. A
friction coefficient belongs to the pair (nylon cage on a painted wall), and the spec states it
once, as ``contact.friction`` on the cage; every obstacle therefore carries a lateral friction of
exactly :data:`NEUTRAL_FRICTION`, so that the product the engine applies is the spec's number
(left at PyBullet's default of 0.5 it halved it).
"""

from __future__ import annotations

import numpy as np

DEFAULT_POLE_DIAMETER_M = 0.300  # the paper's cylinder of 300 mm diameter
HITTER_MASS_KG = 1.5
HITTER_SIZE_M = (0.10, 0.40, 0.30)
NEUTRAL_FRICTION = 1.0
"""The lateral friction of every obstacle: the neutral factor of Bullet's product of frictions."""
_CONTACT = f'    <contact><lateral_friction value="{NEUTRAL_FRICTION:g}"/></contact>\n'


def _urdf(name: str, links: str) -> str:
    return f'<?xml version="1.0"?>\n<robot name="{name}">\n{links}</robot>\n'


def _box_link(name: str, size, xyz, mass: float = 0.0, rgba: str = "0.6 0.6 0.6 1",
              rpy=(0.0, 0.0, 0.0)) -> str:
    sx, sy, sz = size
    x, y, z = xyz
    inertia = (
        f'<inertia ixx="{mass * (sy**2 + sz**2) / 12:.9g}" ixy="0" ixz="0" '
        f'iyy="{mass * (sx**2 + sz**2) / 12:.9g}" iyz="0" izz="{mass * (sx**2 + sy**2) / 12:.9g}"/>'
    )
    origin = f'<origin xyz="{x:.6g} {y:.6g} {z:.6g}" rpy="{rpy[0]:.6g} {rpy[1]:.6g} {rpy[2]:.6g}"/>'
    geom = f'<geometry><box size="{sx:.6g} {sy:.6g} {sz:.6g}"/></geometry>'
    return (
        f'  <link name="{name}">\n'
        f"    <inertial>{origin}<mass value=\"{mass:.6g}\"/>{inertia}</inertial>\n"
        f'    <visual>{origin}{geom}<material name="{name}_m"><color rgba="{rgba}"/></material></visual>\n'
        f"    <collision>{origin}{geom}</collision>\n"
        f"{_CONTACT}"
        "  </link>\n"
    )


def floor_urdf() -> str:
    return _urdf("floor", _box_link("floor", (30.0, 30.0, 0.2), (0.0, 0.0, -0.1), rgba="0.5 0.5 0.45 1"))


WALL_THICKNESS_M = 1.0
"""The wall's depth behind its face: a building's wall to a cage, and deep enough that a cage's
soft contact (several cm in at 5 m/s) is pushed back out of the face it came through, never out
of the back (at 0.1 m it was at 5 m/s, and the trial an error: :class:`arq_bench.rigs.probes.TunnelledError`)."""


def wall_urdf(width_m: float = 4.0, height_m: float = 3.0, thickness_m: float = WALL_THICKNESS_M) -> str:
    """A vertical wall whose face is the plane x = 0, facing -x."""
    return _urdf("wall", _box_link("wall", (thickness_m, width_m, height_m),
                                   (thickness_m / 2, 0.0, height_m / 2), rgba="0.85 0.8 0.7 1"))


def pole_urdf(diameter_m: float = DEFAULT_POLE_DIAMETER_M, height_m: float = 3.0) -> str:
    if not diameter_m > 0:
        raise ValueError(f"pole diameter must be positive, got {diameter_m}")
    r = diameter_m / 2
    geom = f'<geometry><cylinder radius="{r:.6g}" length="{height_m:.6g}"/></geometry>'
    origin = f'<origin xyz="0 0 {height_m / 2:.6g}" rpy="0 0 0"/>'
    link = (
        '  <link name="pole">\n'
        f'    <inertial>{origin}<mass value="0"/>'
        '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>\n'
        f'    <visual>{origin}{geom}<material name="pole_m"><color rgba="0.3 0.5 0.7 1"/></material></visual>\n'
        f"    <collision>{origin}{geom}</collision>\n"
        f"{_CONTACT}"
        "  </link>\n"
    )
    return _urdf("pole", link)


LADDER_HEIGHT_M = 2.0
LADDER_LEAN_DEG = 15.0
LADDER_MAX_PROTRUSION_M = 0.16
"""How far in front of its rails' line a tread can stand out (offset, jitter and depth)."""


def ladder_front_x(z: float, lean_deg: float = LADDER_LEAN_DEG, height: float = LADDER_HEIGHT_M) -> float:
    """The farthest the ladder can reach towards -x at height ``z``, in its own frame."""
    foot_x = -height * np.tan(np.radians(lean_deg))
    return float(foot_x * (1 - z / height) - LADDER_MAX_PROTRUSION_M)


def ladder_urdf(seed: int = 0, steps: int = 5, lean_deg: float = LADDER_LEAN_DEG) -> str:
    """A metal step ladder leaning against a wall: rails and treads with seeded irregularity.

    The ladder stands in front of the plane x = 0 (where the wall behind it would be) and
    leans back against it; treads get random depth, height and tilt from ``seed``, so every
    seed is a different unstructured surface.
    """
    rng = np.random.default_rng(seed)
    height = LADDER_HEIGHT_M
    lean = np.radians(lean_deg)
    foot_x = -height * np.tan(lean)  # the foot stands out from the wall
    links = []
    joints = []
    links.append(_box_link("root", (0.01, 0.01, 0.01), (0.0, 0.0, -5.0)))
    for side, y in (("left", 0.22), ("right", -0.22)):
        mid = (foot_x / 2 - 0.02, y, height / 2)
        links.append(_box_link(f"rail_{side}", (0.04, 0.03, height / np.cos(lean)), mid,
                               rgba="0.7 0.72 0.75 1", rpy=(0.0, -lean, 0.0)))
    for k in range(steps):
        z = height * (k + 1) / (steps + 1) + rng.uniform(-0.05, 0.05)
        x = foot_x * (1 - z / height) - 0.06 + rng.uniform(-0.03, 0.03)
        depth = 0.08 + rng.uniform(0.0, 0.06)
        tilt = rng.uniform(-0.15, 0.15)
        links.append(_box_link(f"tread_{k}", (depth, 0.44, 0.03), (x, 0.0, z),
                               rgba="0.65 0.65 0.68 1", rpy=(0.0, tilt, 0.0)))
    for link in links[1:]:
        name = link.split('"')[1]
        joints.append(
            f'  <joint name="{name}_fix" type="fixed"><parent link="root"/><child link="{name}"/>'
            '<origin xyz="0 0 0" rpy="0 0 0"/></joint>\n'
        )
    return _urdf(f"ladder_seed{seed}", "".join(links) + "".join(joints))


def hitter_urdf(mass_kg: float = HITTER_MASS_KG) -> str:
    """A moving obstacle for the passive-hit rig: a padded board driven by the rig."""
    return _urdf("hitter", _box_link("hitter", HITTER_SIZE_M, (0.0, 0.0, 0.0), mass=mass_kg,
                                     rgba="0.8 0.3 0.2 1"))


def obstacle_files() -> dict[str, str]:
    """The default obstacle models, by file name."""
    return {
        "floor.urdf": floor_urdf(),
        "wall.urdf": wall_urdf(),
        "pole.urdf": pole_urdf(),
        "ladder.urdf": ladder_urdf(),
        "hitter.urdf": hitter_urdf(),
    }
