"""The impact model's interpolation of recorded samples, on data whose answer is known by hand."""

from __future__ import annotations

import numpy as np
import pytest

from arq_bench.springs.model import last_above


def test_last_above_interpolates_towards_a_sample_below_zero():
    # 4 -> -2 passes 1 half-way
    assert last_above(np.arange(5.0), np.array([0.0, 2.0, 0.0, 4.0, -2.0]), 1.0) == pytest.approx(3.5)


def test_last_above_interpolates_from_the_last_of_a_flat_top():
    # 4, 4 -> 0 passes 1 three quarters after the second 4
    assert last_above(np.arange(4.0), np.array([0.0, 4.0, 4.0, 0.0]), 1.0) == pytest.approx(2.75)
