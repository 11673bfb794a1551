"""Write the URDFs of a prototype, rebuild only what is stale, and say what changed.

Each URDF records, in a comment, the SHA-256 of everything it was made from (the parsed spec,
the user's mesh files, the variant and the generator's own source), plus the masses and
inertias it holds and what each link's mass is made of (``inertial_contributions``: every solid
with the spec fields that govern its mass and place, its mass, centre of mass and inertia).
``build`` compares that digest with the inputs of today: a URDF whose digest matches is left
alone; ``check`` only reports.
"""

from __future__ import annotations

import json
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from ..files import write_atomic
from ..spec import PrototypeSpec
from ..stamp import input_digest, read_metadata, variant_filename
from ..version import __version__
from ..workspace import mesh_dir_for, urdf_dir_for
from .obstacles import obstacle_files

if TYPE_CHECKING:
    from .assembly import Assembly


def metadata_of(assembly: Assembly, digest: str) -> dict:  # noqa: F821 (typing only)
    return {
        "generator": f"arq-bench {__version__}",
        "inputs_sha256": digest,
        "variant": assembly.variant,
        "total_mass_kg": round(assembly.total_mass_kg, 9),
        "parts_kg": {k: round(v, 9) for k, v in assembly.part_masses_kg.items()},
        "links": {
            link.name: {
                "mass_kg": round(link.mass.mass, 9),
                "inertia_diag": [round(link.mass.inertia[i][i], 12) for i in range(3)],
            }
            for link in assembly.links
            if link.name == "base" or link.name.startswith("arm_")
        },
        # What each link's mass is made of, so that a draw of the spec fields that govern a solid
        # can be applied to the loaded model without a rebuild (arq_bench/uncertainty.py).
        "inertial_contributions": {
            link.name: [_solid(s) for s in link.solids] for link in assembly.links if link.solids
        },
    }


def _solid(solid) -> dict:
    m = solid.mass
    i = m.inertia
    return {"mass_field": solid.mass_field, "position_field": solid.position_field, "yaw": solid.yaw,
            "mass_kg": m.mass, "com_m": list(m.com),
            "inertia_kg_m2": [i[0][0], i[0][1], i[0][2], i[1][1], i[1][2], i[2][2]]}


def describe_changes(old: dict | None, new: dict) -> list[str]:
    """Human-readable differences between two metadata records (part masses, link inertias)."""
    if old is None:
        return ["new file"]
    out = []
    for part, mass in new["parts_kg"].items():
        before = old.get("parts_kg", {}).get(part)
        if before is None or abs(before - mass) > 5e-5:
            b = "-" if before is None else f"{before * 1e3:.1f} g"
            out.append(f"{part.replace('_', ' ')} mass {b} -> {mass * 1e3:.1f} g")
    for link, props in new["links"].items():
        before = old.get("links", {}).get(link)
        if before is None:
            continue
        for axis, now, was in zip("xyz", props["inertia_diag"], before["inertia_diag"]):
            if was > 0 and abs(now / was - 1) > 0.005:
                out.append(f"{link} I{axis}{axis} {100 * (now / was - 1):+.1f} %")
    if abs(new["total_mass_kg"] - old.get("total_mass_kg", 0.0)) > 5e-5:
        out.append(f"total {old.get('total_mass_kg', 0) * 1e3:.1f} g -> {new['total_mass_kg'] * 1e3:.1f} g")
    return out or ["generator or inputs changed; masses and inertias unchanged"]


def _fmt(values) -> str:
    return " ".join(f"{float(v):.9g}" for v in values)


def _origin(parent: ET.Element, xyz, yaw: float = 0.0) -> None:
    ET.SubElement(parent, "origin", xyz=_fmt(xyz), rpy=_fmt((0.0, 0.0, yaw)))


def _geometry(parent: ET.Element, kind: str, size, mesh: str = "") -> None:
    geom = ET.SubElement(parent, "geometry")
    if kind == "mesh":
        ET.SubElement(geom, "mesh", filename=mesh)
    elif kind == "box":
        ET.SubElement(geom, "box", size=_fmt(size))
    elif kind == "sphere":
        ET.SubElement(geom, "sphere", radius=f"{size[0]:.9g}")
    else:
        ET.SubElement(geom, "cylinder", radius=f"{size[0]:.9g}", length=f"{size[1]:.9g}")


def to_urdf(assembly: Assembly, mesh_files: dict[str, str], metadata: dict) -> str:
    """The URDF text of an assembly. ``mesh_files`` maps part names to paths relative to the URDF."""
    robot = ET.Element("robot", name=f"{assembly.name}_{assembly.variant}")
    materials = {}
    for link in assembly.links:
        el = ET.SubElement(robot, "link", name=link.name)
        inertial = ET.SubElement(el, "inertial")
        _origin(inertial, link.mass.com)
        ET.SubElement(inertial, "mass", value=f"{link.mass.mass:.9g}")
        i = link.mass.inertia
        ET.SubElement(inertial, "inertia", ixx=f"{i[0][0]:.9g}", ixy=f"{i[0][1]:.9g}",
                      ixz=f"{i[0][2]:.9g}", iyy=f"{i[1][1]:.9g}", iyz=f"{i[1][2]:.9g}",
                      izz=f"{i[2][2]:.9g}")
        for v in link.visuals:
            vis = ET.SubElement(el, "visual", name=v.name)
            _origin(vis, v.xyz, v.yaw)
            if v.mesh_part:
                _geometry(vis, "mesh", None, mesh_files[v.mesh_part])
            else:
                _geometry(vis, "box", v.box)
            key = _fmt(v.rgba)
            mat_name = materials.setdefault(key, f"colour_{len(materials)}")
            mat = ET.SubElement(vis, "material", name=mat_name)
            ET.SubElement(mat, "color", rgba=key)
        for c in link.collisions:
            col = ET.SubElement(el, "collision", name=c.name)
            _origin(col, c.xyz, c.yaw)
            _geometry(col, c.kind, c.size)
    for jn in assembly.joints:
        el = ET.SubElement(robot, "joint", name=jn.name, type=jn.kind)
        _origin(el, jn.xyz, jn.yaw)
        ET.SubElement(el, "parent", link=jn.parent)
        ET.SubElement(el, "child", link=jn.child)
        if jn.kind == "prismatic":
            ET.SubElement(el, "axis", xyz=_fmt(jn.axis))
            ET.SubElement(el, "limit", lower=f"{jn.lower:.9g}", upper=f"{jn.upper:.9g}",
                          effort=f"{jn.effort:.9g}", velocity=f"{jn.velocity:.9g}")
            ET.SubElement(el, "dynamics", damping="0", friction="0")
    ET.indent(robot)
    body = ET.tostring(robot, encoding="unicode")
    head = (
        '<?xml version="1.0"?>\n'
        f"<!-- Generated by arq-bench from {Path(metadata.get('spec', '')).name or 'a spec'}: "
        "do not edit; run `arq-bench urdf build`. -->\n"
        f"<!-- arq-bench metadata {json.dumps(metadata, sort_keys=True)} -->\n"
    )
    return head + body + "\n"


@dataclass
class BuildReport:
    """What ``build`` found and did, one entry per output file."""

    written: dict[str, list[str]] = field(default_factory=dict)  # path -> what changed
    fresh: list[str] = field(default_factory=list)
    stale: dict[str, list[str]] = field(default_factory=dict)  # for check=True
    totals_kg: dict[str, tuple[str, float]] = field(default_factory=dict)  # variant -> (path, kg)


def build(spec: PrototypeSpec, out_dir: Path | None = None, mesh_dir: Path | None = None,
          check: bool = False, force: bool = False) -> BuildReport:
    """Build (or, with ``check``, only compare) every URDF variant of a spec.

    ``out_dir`` and ``mesh_dir`` default to the ``urdf/`` and ``cad/meshes/`` of the workspace
    that holds the spec (:class:`arq_bench.workspace.Workspace`). Everything is computed in
    memory first, so a failure writes nothing. Meshes are written only when some URDF needs
    writing.
    """
    out_dir = Path(out_dir or urdf_dir_for(spec.source_path))
    mesh_dir = Path(mesh_dir or mesh_dir_for(spec.source_path))
    stem = Path(spec.source_path).stem
    # The CAD (trimesh) is imported here, not at the top: a worker process that only checks
    # a URDF's stamp should not pay for trimesh.
    from ..cad.meshes import resolve_parts
    from .assembly import VARIANTS, build_assembly

    parts = resolve_parts(spec)
    mesh_paths = {name: mesh_dir / f"{stem}_{name}.stl" for name in parts}
    rel = {name: os.path.relpath(p, out_dir) for name, p in mesh_paths.items()}

    report = BuildReport()
    pending: dict[Path, bytes] = {}
    for variant in VARIANTS:
        assembly = build_assembly(spec, variant, parts)
        digest = input_digest(spec, parts, variant)
        meta = metadata_of(assembly, digest)
        meta["spec"] = os.path.relpath(spec.source_path, out_dir)
        path = out_dir / variant_filename(stem, variant)
        report.totals_kg[variant] = (str(path), assembly.total_mass_kg)
        old = read_metadata(path)
        meshes_missing = any(not p.exists() for p in mesh_paths.values())
        if old is not None and old.get("inputs_sha256") == digest and not force and not meshes_missing:
            report.fresh.append(str(path))
            continue
        changes = describe_changes(old, meta)
        if meshes_missing and old is not None and old.get("inputs_sha256") == digest:
            changes = ["meshes missing"]
        if check:
            report.stale[str(path)] = changes
            continue
        pending[path] = to_urdf(assembly, rel, meta).encode()
        report.written[str(path)] = changes
    for name, obstacle_text in obstacle_files().items():
        path = out_dir / "obstacles" / name
        try:
            same = path.read_text(encoding="utf-8") == obstacle_text
        except OSError:
            same = False
        if same and not force:
            report.fresh.append(str(path))
        elif check:
            report.stale[str(path)] = ["obstacle model out of date"]
        else:
            pending[path] = obstacle_text.encode()
            report.written[str(path)] = ["obstacle model"]
    if pending:
        for name, part in parts.items():
            pending[mesh_paths[name]] = part.mesh.export(file_type="stl")
    for path, data in pending.items():
        write_atomic(path, data)
    return report
