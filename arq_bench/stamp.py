"""The stamp a generated URDF carries, and whether it is still current.

Each URDF records, in a comment, the SHA-256 of everything it was made from (the spec's model
sections, the user's mesh files, the variant and the generator's own source), plus the masses
and inertias it holds. A URDF is fresh when that digest equals the digest of today's inputs.
The writer (:mod:`arq_bench.model.urdf`) and the readers (the physics, a campaign checking its
URDFs before it starts) share this module, which needs neither the CAD nor PyBullet.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import re
from pathlib import Path

from .errors import ArqError
from .spec import PrototypeSpec
from .version import __version__
from .workspace import package_sources_digest

_METADATA = re.compile(r"<!-- arq-bench metadata (\{.*?\}) -->", re.DOTALL)
GENERATOR_SOURCES = ("cad/mass.py", "cad/parts.py", "cad/meshes.py", "model/assembly.py", "parts/cage.py",
                     "model/urdf.py", "model/obstacles.py")
"""The modules a URDF's content depends on (their text is part of its digest)."""
VARIANTS = ("compliant", "rigid", "no_battery", "rigid_no_battery")
"""The URDFs built of every spec: the compliant robot, the rigid one (arms locked by jigs), each
with and without its battery."""
MODEL_SECTIONS = ("name", "geometry", "dimensions", "materials", "parts", "components", "rigid")
"""The spec sections a URDF is made from; a change elsewhere (gains, sensors, the spring's
stiffness, which the physics reads from the spec) leaves it fresh."""


def variant_filename(stem: str, variant: str) -> str:
    """``arq.urdf`` for the compliant robot, ``arq_rigid.urdf`` and so on for the others."""
    return f"{stem}.urdf" if variant == "compliant" else f"{stem}_{variant}.urdf"


_GENERATOR: list[str] = []


def generator_digest() -> str:
    """The digest of the generator's version and sources (computed once per process)."""
    if not _GENERATOR:
        _GENERATOR.append(hashlib.sha256((__version__ + package_sources_digest(GENERATOR_SOURCES)).encode())
                          .hexdigest())
    return _GENERATOR[0]


def input_digest(spec: PrototypeSpec, parts: dict, variant: str) -> str:
    """SHA-256 of what a URDF variant is made from (``parts``: name -> user mesh digest, or a
    part with a ``digest``)."""
    h = hashlib.sha256()
    values = json.loads(spec.canonical_json)
    model = {k: values.get(k) for k in MODEL_SECTIONS}
    model["joint_effort_n"] = spec.springs.hard_stop_load_limit_n  # the URDF's joint limit
    h.update(json.dumps(model, sort_keys=True).encode())
    h.update(variant.encode())
    for name in sorted(parts):
        digest = parts[name] if isinstance(parts[name], str) else parts[name].digest
        h.update(f"{name}:{digest}".encode())
    h.update(generator_digest().encode())
    return h.hexdigest()


def expected_digest(spec: PrototypeSpec, variant: str) -> str:
    """The digest a fresh URDF of this spec would record, without building any mesh."""
    digests = {}
    for f in dataclasses.fields(spec.parts):
        part = getattr(spec.parts, f.name)
        if part.mesh:
            path = (Path(spec.source_path).parent / part.mesh).resolve()
            try:
                digests[f.name] = hashlib.sha256(path.read_bytes()).hexdigest()
            except OSError:
                digests[f.name] = "missing"
        else:
            digests[f.name] = ""
    return input_digest(spec, digests, variant)


def read_metadata(path: Path) -> dict | None:
    """The metadata a URDF was written with, or None if it has none (or cannot be read)."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        return None
    match = _METADATA.search(text)
    return json.loads(match.group(1)) if match else None


def fresh_urdf(spec: PrototypeSpec, variant: str, urdf_dir: Path) -> Path:
    """The URDF of ``spec``'s ``variant`` in ``urdf_dir``; :class:`ArqError` (one line, with the
    command that mends it) when it is missing or was built from other inputs."""
    spec_path = Path(spec.source_path)
    urdf = Path(urdf_dir) / variant_filename(spec_path.stem, variant)
    build = f"`arq-bench urdf build --spec {spec_path}`"
    if not urdf.is_file():
        raise ArqError(f"{urdf}: not found; run {build}")
    meta = read_metadata(urdf)
    if meta is None or meta.get("inputs_sha256") != expected_digest(spec, variant):
        raise ArqError(f"{urdf}: stale for {spec_path.name} (the spec, a part mesh or arq-bench changed since it "
                       f"was built); run {build}")
    return urdf
