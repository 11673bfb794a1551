"""Test helper: a small plane-frame finite-element model, independent of arq_bench.parts.cage.

Straight two-node Euler-Bernoulli beam elements with extension (3 degrees of freedom a node:
u, v, rotation), the textbook 6 x 6 stiffness matrix rotated into the plane; nodes clamped by
removing their degrees of freedom. Used to check the curved-beam (Castigliano) model of the cage
by a second method: the arc as many short chords.
"""

from __future__ import annotations

import math

import numpy as np


def element_stiffness(p0, p1, e_pa: float, area_m2: float, inertia_m4: float, local: bool = False):
    """Global 6 x 6 stiffness of a straight beam element from p0 to p1 (x, y); with ``local``, the
    local stiffness and the rotation to it (``(k, T)``: local end forces ``k T u``)."""
    dx, dy = p1[0] - p0[0], p1[1] - p0[1]
    length = math.hypot(dx, dy)
    c, s = dx / length, dy / length
    a, b = e_pa * area_m2 / length, e_pa * inertia_m4 / length ** 3
    k = np.array([
        [a, 0, 0, -a, 0, 0],
        [0, 12 * b, 6 * b * length, 0, -12 * b, 6 * b * length],
        [0, 6 * b * length, 4 * b * length ** 2, 0, -6 * b * length, 2 * b * length ** 2],
        [-a, 0, 0, a, 0, 0],
        [0, -12 * b, -6 * b * length, 0, 12 * b, -6 * b * length],
        [0, 6 * b * length, 2 * b * length ** 2, 0, -6 * b * length, 4 * b * length ** 2]])
    t = np.zeros((6, 6))
    rot = np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]])
    t[:3, :3] = t[3:, 3:] = rot
    return (k, t) if local else t.T @ k @ t


def solve_frame(nodes, elements, clamped, loads):
    """Displacements of a plane frame.

    nodes: [(x, y)]; elements: [(i, j, E, A, I)]; clamped: node indices; loads: {node: (Fx, Fy, M)}.
    Returns an (n, 3) array of (u, v, rotation) per node."""
    n = len(nodes)
    k = np.zeros((3 * n, 3 * n))
    for i, j, e, a, inertia in elements:
        ke = element_stiffness(nodes[i], nodes[j], e, a, inertia)
        idx = [3 * i, 3 * i + 1, 3 * i + 2, 3 * j, 3 * j + 1, 3 * j + 2]
        k[np.ix_(idx, idx)] += ke
    f = np.zeros(3 * n)
    for node, load in loads.items():
        f[3 * node:3 * node + 3] += load
    free = [d for d in range(3 * n) if d // 3 not in set(clamped)]
    u = np.zeros(3 * n)
    u[free] = np.linalg.solve(k[np.ix_(free, free)], f[free])
    return u.reshape(n, 3)


def cage_tip_stiffness(radius_m: float, half_angle_rad: float, e_pa: float, band_area_m2: float,
                       band_inertia_m4: float, elements: int, spoke: tuple[float, float, float] | None = None,
                       spoke_elements: int = 4) -> float:
    """Tip stiffness along the arm axis (x) of an arc of centreline radius ``radius_m`` about the
    origin from ``-half_angle`` to ``+half_angle``, clamped at both ends, as ``elements`` chords;
    ``spoke = (length, area, inertia)``: a straight bar along x from the tip inwards, clamped at its
    far end. Load 1 N inwards at the tip."""
    angles = np.linspace(-half_angle_rad, half_angle_rad, elements + 1)
    nodes = [(radius_m * math.cos(a), radius_m * math.sin(a)) for a in angles]
    elems = [(i, i + 1, e_pa, band_area_m2, band_inertia_m4) for i in range(elements)]
    tip = elements // 2
    assert abs(angles[tip]) < 1e-12, "an even element count puts a node on the tip"
    clamped = [0, elements]
    if spoke is not None:
        length, area, inertia = spoke
        prev = tip
        for k in range(1, spoke_elements + 1):
            nodes.append((radius_m - length * k / spoke_elements, 0.0))
            elems.append((prev, len(nodes) - 1, e_pa, area, inertia))
            prev = len(nodes) - 1
        clamped.append(prev)
    u = solve_frame(nodes, elems, clamped, {tip: (-1.0, 0.0, 0.0)})
    return 1.0 / -u[tip, 0]


def cantilever_tip_flexibility(radius_m: float, angle_rad: float, e_pa: float, area_m2: float, inertia_m4: float,
                               elements: int) -> np.ndarray:
    """3 x 3 tip flexibility of an arc from its tip at (R, 0) (free) to angle ``angle_rad`` (clamped)."""
    angles = np.linspace(0.0, angle_rad, elements + 1)
    nodes = [(radius_m * math.cos(a), radius_m * math.sin(a)) for a in angles]
    elems = [(i, i + 1, e_pa, area_m2, inertia_m4) for i in range(elements)]
    out = np.zeros((3, 3))
    for j in range(3):
        load = [0.0, 0.0, 0.0]
        load[j] = 1.0
        out[:, j] = solve_frame(nodes, elems, [elements], {0: tuple(load)})[0]
    return out


def band_stress_per_m(radius_m: float, half_angle_rad: float, e_pa: float, band_area_m2: float,
                      band_inertia_m4: float, wall_m: float, elements: int) -> float:
    """The largest ``|M| (t/2) / I + |N| / A`` at the element ends of the arc clamped at both ends
    (no spoke), per metre of tip travel along the arm axis."""
    angles = np.linspace(-half_angle_rad, half_angle_rad, elements + 1)
    nodes = [(radius_m * math.cos(a), radius_m * math.sin(a)) for a in angles]
    elems = [(i, i + 1, e_pa, band_area_m2, band_inertia_m4) for i in range(elements)]
    tip = elements // 2
    u = solve_frame(nodes, elems, [0, elements], {tip: (-1.0, 0.0, 0.0)})
    travel = -u[tip, 0]
    worst = 0.0
    for i, j, e, a, inertia in elems:
        k, t = element_stiffness(nodes[i], nodes[j], e, a, inertia, local=True)
        f = k @ t @ np.concatenate([u[i], u[j]])
        for n_force, moment in ((f[0], f[2]), (f[3], f[5])):
            worst = max(worst, abs(moment) * (wall_m / 2) / inertia + abs(n_force) / a)
    return worst / travel
