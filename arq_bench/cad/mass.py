"""Rigid-body mass properties and their combination (parallel-axis theorem).

Units: kg, m, kg m². An inertia tensor is always about the body's own centre of mass, in the
frame its ``com`` is expressed in.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class MassProperties:
    """Mass, centre of mass and inertia tensor about the centre of mass."""

    mass: float
    com: tuple[float, float, float]
    inertia: tuple[tuple[float, float, float], ...]

    @staticmethod
    def of(mass: float, com, inertia) -> MassProperties:
        inertia = np.asarray(inertia, dtype=float)
        inertia = 0.5 * (inertia + inertia.T)
        return MassProperties(
            float(mass), tuple(float(c) for c in com), tuple(tuple(map(float, r)) for r in inertia)
        )

    @property
    def inertia_matrix(self) -> np.ndarray:
        return np.array(self.inertia)

    def moved(self, rotation: np.ndarray, translation) -> MassProperties:
        """The same body after a rigid motion x -> R x + t."""
        r = np.asarray(rotation, dtype=float)
        com = r @ np.asarray(self.com) + np.asarray(translation, dtype=float)
        return MassProperties.of(self.mass, com, r @ self.inertia_matrix @ r.T)

    def scaled_to(self, mass: float) -> MassProperties:
        """Same shape and centre of mass, uniform density chosen to give ``mass``."""
        return MassProperties.of(mass, self.com, self.inertia_matrix * (mass / self.mass))


def combine(bodies: Iterable[MassProperties]) -> MassProperties:
    """Mass properties of rigidly joined bodies, by the parallel-axis theorem.

    Examples
    --------
    >>> a = MassProperties.of(1.0, (1, 0, 0), np.zeros((3, 3)))
    >>> b = MassProperties.of(1.0, (-1, 0, 0), np.zeros((3, 3)))
    >>> combine([a, b]).inertia_matrix[2, 2]
    2.0
    """
    bodies = list(bodies)
    if not bodies:
        raise ValueError("combine() needs at least one body")
    mass = sum(b.mass for b in bodies)
    com = sum(b.mass * np.asarray(b.com) for b in bodies) / mass
    inertia = np.zeros((3, 3))
    for b in bodies:
        d = np.asarray(b.com) - com
        inertia += b.inertia_matrix + b.mass * (d @ d * np.eye(3) - np.outer(d, d))
    return MassProperties.of(mass, com, inertia)


def box_inertia(mass: float, extents) -> np.ndarray:
    """Solid cuboid about its centre: I_xx = m (b² + c²) / 12, ..."""
    a, b, c = extents
    return mass / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])


def cylinder_inertia(mass: float, radius: float, height: float) -> np.ndarray:
    """Solid cylinder along z about its centre: I_zz = m r² / 2, I_xx = m (3 r² + h²) / 12."""
    ixx = mass * (3 * radius * radius + height * height) / 12.0
    return np.diag([ixx, ixx, mass * radius * radius / 2.0])


def rotation_z(angle_rad: float) -> np.ndarray:
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
