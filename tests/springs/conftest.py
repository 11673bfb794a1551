"""Each test computes the impact model's transition matrices itself.

``springs.model`` keeps the discretised pieces in a module-level cache. mutmut runs each
mutant's tests in a process forked from one that has already run them, so a cached matrix
would hand the unmutated discretisation to every mutant of ``_expm`` and ``_transition_stack``
(docs/mutation.md, "Two traps for tests")."""

from __future__ import annotations

import pytest

from arq_bench.springs import model


@pytest.fixture(autouse=True)
def _fresh_transition_cache():
    model._PHI_CACHE.clear()
    yield
