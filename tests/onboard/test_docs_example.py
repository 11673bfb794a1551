"""The onboard example in README.md runs, and the docstring examples hold."""

from __future__ import annotations

import doctest
import re
from pathlib import Path

import pytest

import arq_bench.onboard.controller
import arq_bench.onboard.detector
import arq_bench.onboard.minsnap

DOC = Path(__file__).resolve().parents[2] / "README.md"


def test_docs_example_runs():
    blocks = re.findall(r"```python\n(.*?)```", DOC.read_text(encoding="utf-8"), re.S)
    assert blocks
    for block in blocks:
        exec(compile(block, str(DOC), "exec"), {})


@pytest.mark.parametrize("module", [arq_bench.onboard.controller, arq_bench.onboard.detector,
                                    arq_bench.onboard.minsnap])
def test_docstring_examples_hold(module):
    result = doctest.testmod(module)
    assert result.attempted > 0 and result.failed == 0
