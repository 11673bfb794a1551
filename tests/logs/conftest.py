"""The logs the tests read: two real PX4 logs (tests/data/px4-logs, PX4's pyulog test logs,
BSD-3-Clause) and a synthetic collision written as CSV and as ROS 2 bags (logdata.py)."""

from __future__ import annotations

from pathlib import Path

import pytest
from logdata import PX4_LOGS, write_bag, write_csv


@pytest.fixture(scope="session")
def px4_events():
    return PX4_LOGS / "sample_px4_events.ulg"


@pytest.fixture(scope="session")
def px4_sample():
    return PX4_LOGS / "sample.ulg"


@pytest.fixture(scope="session")
def collision_logs(tmp_path_factory) -> dict[str, Path]:
    """The synthetic collision as ``csv``, ``sqlite3`` and ``mcap`` (ROS 2 bag folders), ``ros1`` (a ROS 1 bag)."""
    root = tmp_path_factory.mktemp("collision")
    return {"csv": write_csv(root / "collision.csv"),
            "sqlite3": write_bag(root / "bag_sqlite3", "sqlite3"),
            "mcap": write_bag(root / "bag_mcap", "mcap"),
            "ros1": write_bag(root / "collision.bag", "ros1")}
