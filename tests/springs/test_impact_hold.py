"""The arm held on its outer stop gives way when the push it passes reaches its preload, with
cages whose push is not the spring's alone: a damped cage (``k_c x_a + c_c x_a'``) and a
progressive one (its deeper points' offsets)."""

from __future__ import annotations

import numpy as np
import pytest

from arq_bench.springs.model import ImpactChain, impact_response

HOLDING = {
    "damped cage": ImpactChain(1.32, 0.098, 12000.0, 15.0, 20.0, 4400.0, 0.012, 5.0),
    "progressive cage": ImpactChain(1.32, 0.098, 9480.0, 47.0, 56.9, 4400.0, 0.012,
                                    cage_points=((0.0, 1500.0, 0.0), (0.003, 1500.0, 0.0), (0.003, 1500.0, 0.0),
                                                 (0.008, 3000.0, 0.0))),
}


@pytest.mark.parametrize("chain", HOLDING.values(), ids=HOLDING.keys())
def test_the_arm_leaves_its_outer_stop_when_the_push_reaches_the_preload(chain):
    """``N M_b / M = F0`` at the switch (the first sample of the sliding piece, still at ``q = 0``),
    ``N`` the cage's recorded force; below it before."""
    r = impact_response(chain, 2.0)
    i = np.flatnonzero(r.q > 0.0)[0] - 1
    push = r.deflection * chain.body_mass_kg / chain.total_mass_kg
    assert i > 0 and np.all(push[:i] <= chain.preload_n + 1e-9)
    assert push[i] == pytest.approx(chain.preload_n, rel=1e-8)
