"""A new rig is one module and its scenario file: the ceiling (arq_bench/rigs/kinds/ceiling.py,
testbench/ceiling.toml), found by the rig discovery, flown by the trial as every other rig."""

from __future__ import annotations

import math
import pkgutil

import pytest

from arq_bench.rigs import kinds
from arq_bench.rigs.kinds import rig_classes
from arq_bench.rigs.kinds.base import Rig
from arq_bench.rigs.scenario import load_scenario
from arq_bench.rigs.trial import run_trial
from arq_bench.workspace import packaged


def test_the_rig_discovery_lists_every_module_of_the_kinds_package():
    """Every module but the base defines a rig, and each is found (the next rig is one file)."""
    modules = {info.name for info in pkgutil.iter_modules(kinds.__path__)} - {"base"}
    found = {cls.__module__.rsplit(".", 1)[1] for cls in rig_classes().values()}
    assert found == modules
    assert "ceiling" in rig_classes()
    for name, cls in rig_classes().items():
        assert issubclass(cls, Rig) and cls.name == name and cls.description, name


@pytest.fixture(scope="module")
def ceiling_trial():
    scenario = load_scenario(packaged().scenario_path("ceiling"), {"trials.duration_s": 2.8})
    return run_trial(scenario, 0, record=False)


def test_the_ceiling_is_first_touched_on_top_of_the_robot_along_the_vertical(ceiling_trial):
    s = ceiling_trial.summary
    assert s.rig == "ceiling" and s.contact_time_s is not None
    nx, ny, nz = s.contact_normal
    assert nz == pytest.approx(1.0, abs=1e-6) and math.hypot(nx, ny) < 1e-6  # into the plate: straight up
    assert s.true_direction_deg is None  # (a vertical collision has no direction in the plane)
    assert s.contact_part.startswith(("cage", "body"))
    assert s.first_contact_above_com_m > 0.0  # the top of the robot, above its centre of mass
    assert s.contact_speed_m_s == pytest.approx(1.0, rel=0.1)  # the commanded climb
    assert ceiling_trial.conditions["ceiling_m"] > load_scenario("ceiling").conditions.height_m


def test_the_ceilings_own_figure_is_in_its_summary_and_no_other_rigs(ceiling_trial):
    assert "first_contact_above_com_m" in ceiling_trial.summary.as_dict()
    assert "first_contact_above_com_m" not in rig_classes()["wall"].summary(rig="wall", seed=0).as_dict()
