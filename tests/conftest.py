"""Shared fixtures: a default build of the ARQ's URDFs in a temporary directory."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from arq_bench.workspace import MARKER, default_spec_path

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def built(tmp_path_factory) -> Path:
    """A workspace in <tmp>: the paper's ARQ spec built into <tmp>/urdf and <tmp>/cad/meshes; returns <tmp>."""
    from arq_bench.model.urdf import build
    from arq_bench.spec import load_spec

    root = tmp_path_factory.mktemp("arq")
    (root / MARKER).write_text("")
    (root / "cad").mkdir()
    spec_path = root / "cad" / "arq.toml"
    shutil.copy(default_spec_path(), spec_path)
    build(load_spec(spec_path))
    return root


@pytest.fixture(scope="module")
def paper_workspace(tmp_path_factory) -> Path:
    """A workspace of the paper's ARQ as ``arq-bench init`` makes it, one per test module (its tests
    may add files to it)."""
    from arq_bench.cli import main

    root = tmp_path_factory.mktemp("ws") / "ws"
    assert main(["init", str(root)]) == 0
    return root
