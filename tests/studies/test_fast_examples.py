"""The two specs the 5 m/s search wrote (docs/examples/arq_5ms.toml, arq_pareto.toml; docs/beyond.md)
load in a workspace of the paper ARQ, as the search wrote them: their changed numbers derived, with
the command that found them, and their cages' strengths those of their own sections and materials."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from arq_bench.spec import load_spec

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def ws(paper_workspace):
    root = paper_workspace
    for name in ("arq_5ms", "arq_pareto"):
        shutil.copy(REPO / "docs" / "examples" / f"{name}.toml", root / "cad" / f"{name}.toml")
    return root


@pytest.mark.parametrize("name,material,spoke,load_n", [
    ("arq_5ms", "pa12_sls", (0.00693, 0.00505), 574.0),
    ("arq_pareto", "nylon", (0.00750, 0.00746), 2430.0),
])
def test_a_written_design_loads_with_its_own_cage(ws, name, material, spoke, load_n):
    base = load_spec(ws / "cad" / "arq.toml")
    spec = load_spec(ws / "cad" / f"{name}.toml")
    assert spec.parts.cage.material == material
    assert spec.dimensions.cage_spoke_section_m == pytest.approx(spoke, abs=1e-5)
    # (docs/beyond.md's figures: 300 N for the paper's nylon spoke, 6 x 4 mm)
    assert base.contact.cage_load_limit_n == pytest.approx(300.0, rel=1e-3)
    assert spec.contact.cage_load_limit_n == pytest.approx(load_n, rel=0.005)
    text = (ws / "cad" / f"{name}.toml").read_text()
    assert text.count('note = "arq-bench design pareto wall_one_arm --uncertain') >= 4  # (stroke, gap, spoke, spring)
