"""Resolve every part to a checked mesh and its mass properties.

A part is either drawn by :mod:`arq_bench.cad.parts` or replaced by the user's STL (named in
``[parts.<name>] mesh = "..."``, relative to the spec file). A user mesh must be in metres
(``mesh_units = "mm"`` scales it explicitly; an unannounced millimetre mesh is refused, not
silently scaled) and watertight, unless its mass is given: then the mass is used as given and
the inertia is that of its convex hull with that mass.
"""

from __future__ import annotations

import dataclasses
import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from ..errors import ArqError
from ..spec import PrototypeSpec
from ..spec.schema import Part
from .mass import MassProperties
from .parts import PART_CARRIER, generate_part

LARGEST_PART_M = 1.0
"""No single part of a quadrotor of this class is a metre across: a mesh larger than this in
metres was almost certainly exported in millimetres."""


class MeshError(ArqError):
    pass


@dataclass(frozen=True)
class ResolvedPart:
    """One part, ready for the URDF: its mesh, mass properties and where they came from."""

    name: str
    carrier: str
    mesh: trimesh.Trimesh
    mass: MassProperties
    origin: str  # "generated" or the user's file
    digest: str  # sha256 of the user's file ("" for generated parts)


def resolve_parts(spec: PrototypeSpec) -> dict[str, ResolvedPart]:
    """Every part of the spec, generated or loaded, checked, with its mass properties."""
    out = {}
    for f in dataclasses.fields(spec.parts):
        part: Part = getattr(spec.parts, f.name)
        out[f.name] = resolve_part(f.name, part, spec)
    return out


def resolve_part(name: str, part: Part, spec: PrototypeSpec) -> ResolvedPart:
    where = f"{spec.source_path}: parts.{name}"
    if part.mesh:
        path = (Path(spec.source_path).parent / part.mesh).resolve()
        mesh, digest = load_user_mesh(path, part.mesh_units, where)
        origin = str(path)
    else:
        mesh, digest, origin = generate_part(name, spec), "", "generated"
    if not mesh.is_watertight:
        if part.mass_kg is None:
            raise MeshError(
                f"{where}.mesh: {origin} is not watertight ({_open_edges(mesh)} open edges), so its "
                f"volume and mass are undefined; repair it or give parts.{name}.mass_kg"
            )
        mass = _solid_properties(mesh.convex_hull, 1.0).scaled_to(part.mass_kg)
    else:
        density = spec.materials[part.material].density_kg_m3 if part.material else 1.0
        mass = _solid_properties(mesh, density)
        if part.mass_kg is not None:
            mass = mass.scaled_to(part.mass_kg)
    if not mass.mass > 0:
        raise MeshError(f"{where}: {origin} encloses no volume")
    return ResolvedPart(name, PART_CARRIER[name], mesh, mass, origin, digest)


def load_user_mesh(path: Path, units: str, where: str) -> tuple[trimesh.Trimesh, str]:
    """Load a user's STL, check its units, and return it in metres with its content hash."""
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise MeshError(f"{where}.mesh: {path}: file not found") from None
    except OSError as exc:
        raise MeshError(f"{where}.mesh: {path}: cannot read ({exc.strerror})") from None
    try:
        mesh = trimesh.load_mesh(trimesh.util.wrap_as_stream(data), file_type=path.suffix[1:].lower())
    except Exception as exc:  # trimesh raises many types for a corrupt file
        raise MeshError(f"{where}.mesh: {path}: not a readable mesh ({exc})") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise MeshError(f"{where}.mesh: {path}: contains no triangles")
    if units == "mm":
        mesh.apply_scale(1e-3)
    extent = float(np.max(mesh.extents))
    if extent > LARGEST_PART_M:
        hint = (
            "it looks like millimetres: export in metres or set mesh_units = \"mm\""
            if units == "m"
            else "too large even in millimetres"
        )
        raise MeshError(f"{where}.mesh: {path}: part is {extent:.3g} m across; {hint}")
    return mesh, hashlib.sha256(data).hexdigest()


def _solid_properties(mesh: trimesh.Trimesh, density: float) -> MassProperties:
    solid = mesh.copy()
    solid.density = density
    props = solid.mass_properties
    return MassProperties.of(props["mass"], props["center_mass"], props["inertia"])


def _open_edges(mesh: trimesh.Trimesh) -> int:
    edges = mesh.edges_sorted
    _, counts = np.unique(edges, axis=0, return_counts=True)
    return int(np.sum(counts != 2))
