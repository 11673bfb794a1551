"""``arq-bench init DIR``: a new prototype workspace, ready to fly.

The workspace gets the marker file, a prototype spec in ``cad/`` (the paper's ARQ, or the spec
given with ``--from`` together with the meshes it names), the paper's rig scenarios in
``testbench/``, the spec's URDFs built into ``urdf/``, an empty ``results/`` and a README of the
next commands. A ``--from`` spec's numbers that still claim the paper ARQ's provenance for a value
they do not have (a changed paper or datasheet figure, a derived or calibrated number whose inputs
changed) are rewritten as ``assumed`` in the copy, with a note saying from what
(:mod:`arq_bench.spec.diff`). Everything is prepared in a temporary folder beside DIR and moved into place at
the end, so a failure leaves nothing behind.
"""

from __future__ import annotations

import dataclasses
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from .errors import ArqError
from .files import write_atomic
from .workspace import MARKER, Workspace, packaged

README = """# {name}: an arq-bench workspace

    cad/{spec}.toml   the prototype: every number with its provenance (edit it, or copy it to a new name)
    cad/meshes/       the part meshes built from it (and any of your own the spec names)
    urdf/             its URDFs, rebuilt by `arq-bench urdf build`
    testbench/        the rig scenarios (the paper's experiments); add your own
    results/          what the rigs, the validation and the sizing write

Commands run inside this folder (or anywhere with `--project {name}`) find it by its
`{marker}`. Next:

    arq-bench urdf inspect                          # masses, inertias, joints, extents as simulated
    cp cad/{spec}.toml cad/heavy.toml                # a variant: edit a number, then
    arq-bench urdf build --spec cad/heavy.toml       # regenerate its URDFs
    arq-bench springs size --spec cad/heavy.toml --write    # size its shock absorbers
    arq-bench rig run wall_one_arm --spec cad/heavy.toml --trials 3
    arq-bench validate --quick --spec cad/heavy.toml --baseline cad/{spec}.toml
"""


@dataclass
class Made:
    """What :func:`init_workspace` made: the workspace's root and the files it wrote (relative)."""

    root: Path
    written: list[str] = field(default_factory=list)
    rewritten: list[tuple[str, str]] = field(default_factory=list)
    """The numbers of a ``--from`` spec rewritten as ``assumed`` (field, new note): those that
    claimed the paper ARQ's provenance for a value it does not have (:mod:`arq_bench.spec.diff`)."""


def _user_meshes(spec_path: Path) -> list[str]:
    """The mesh files a spec names (relative to its folder), checked to stay inside it."""
    from .spec import load_spec

    spec = load_spec(spec_path)
    out = []
    for f in dataclasses.fields(spec.parts):
        mesh = getattr(spec.parts, f.name).mesh
        if not mesh:
            continue
        rel = Path(mesh)
        if rel.is_absolute() or ".." in rel.parts:
            raise ArqError(f"{spec_path}: parts.{f.name}.mesh = {mesh!r}: init copies a spec's meshes beside it; "
                           "give a path inside the spec's folder")
        if not (spec_path.parent / rel).is_file():
            raise ArqError(f"{spec_path}: parts.{f.name}.mesh: {spec_path.parent / rel}: file not found")
        out.append(str(rel))
    return out


def init_workspace(target: Path, from_spec: str | Path | None = None) -> Made:
    """Make a workspace at ``target`` (which must not exist or be an empty folder).

    Parameters
    ----------
    target
        The folder to make.
    from_spec
        The prototype to start from (a spec file; default: the paper's ARQ). It is copied as
        ``cad/<its name>.toml`` with the meshes it names.

    Returns
    -------
    Made
    """
    target = Path(target)
    if target.exists() and (not target.is_dir() or any(target.iterdir())):
        raise ArqError(f"{target}: already exists and is not an empty folder; give a new folder")
    source = packaged()
    spec_src = Path(from_spec) if from_spec else source.default_spec
    if not spec_src.is_file():
        raise ArqError(f"--from {spec_src}: file not found")
    meshes = _user_meshes(spec_src)
    parent = target.resolve().parent
    if not parent.is_dir():
        raise ArqError(f"{target}: its parent folder {parent} does not exist")
    try:
        stage = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=parent))
    except OSError as exc:  # (root under /proc, a read-only mount: the permission bits do not tell)
        raise ArqError(f"{target}: cannot write in {parent} ({exc.strerror or exc})") from None
    try:
        made = Made(stage)
        name = target.name
        write_atomic(stage / MARKER, (f"# An arq-bench workspace (arq-bench init).\n[workspace]\nname = \"{name}\"\n"
                                      f"default_spec = \"{spec_src.stem}\"\n").encode())
        shutil.copyfile(spec_src, _made(stage / "cad" / spec_src.name))
        for rel in meshes:
            shutil.copyfile(spec_src.parent / rel, _made(stage / "cad" / rel))
        if from_spec:
            made.rewritten = _honest_provenance(stage / "cad" / spec_src.name, source.default_spec)
        for scenario in sorted(source.testbench_dir.iterdir()):
            if scenario.is_file():
                shutil.copyfile(scenario, _made(stage / "testbench" / scenario.name))
        (stage / "results").mkdir()
        write_atomic(stage / "README.md", README.format(name=name, spec=spec_src.stem, marker=MARKER).encode())
        from .model.urdf import build
        from .spec import load_spec

        ws = Workspace(stage)
        build(load_spec(ws.default_spec), ws.urdf_dir, ws.cad_dir / "meshes")
        made.written = sorted(f"{p.name}/" if p.is_dir() else p.name for p in stage.iterdir())
        if target.exists():
            target.rmdir()
        stage.rename(target)
        made.root = target
        return made
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise


def _honest_provenance(spec_path: Path, paper: Path) -> list[tuple[str, str]]:
    """Rewrite the numbers of the copied spec that still claim the paper ARQ's provenance for a
    value they do not have (``spec diff --fix`` against the paper ARQ)."""
    from .spec import load_spec
    from .spec.diff import diff_specs, fix

    result = diff_specs(load_spec(spec_path), load_spec(paper))
    return fix(spec_path, result, "the paper ARQ (arq_bench/paper_arq/cad/arq.toml)")


def _made(path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    return path
