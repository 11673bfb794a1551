"""The onboard example of docs/onboard.md runs, and the docstring examples hold."""

from __future__ import annotations

import doctest

import pytest
from docs_examples import DOCS, runnable_blocks

import arq_bench.onboard.controller
import arq_bench.onboard.detector
import arq_bench.onboard.minsnap

DOC = DOCS / "onboard.md"


def test_docs_example_runs(tmp_path, monkeypatch):
    blocks = runnable_blocks(DOC)
    assert blocks
    monkeypatch.chdir(tmp_path)
    for block in blocks:
        exec(compile(block, str(DOC), "exec"), {})


@pytest.mark.parametrize("module", [arq_bench.onboard.controller, arq_bench.onboard.detector,
                                    arq_bench.onboard.minsnap])
def test_docstring_examples_hold(module):
    result = doctest.testmod(module)
    assert result.attempted > 0 and result.failed == 0
