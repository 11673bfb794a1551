"""A command that fails before any trial is stored leaves no database behind (nor the folders
made for it); one that stored a trial, or a database that was there before, is kept."""

from __future__ import annotations

import pytest

from arq_bench.campaign import ResultStore
from arq_bench.errors import ArqError


def test_a_failure_before_any_trial_removes_the_database_and_its_new_folders(tmp_path):
    db = tmp_path / "new" / "deeper" / "rigs.sqlite"
    with pytest.raises(ArqError):
        with ResultStore(db) as store:
            store.open_campaign("c", {"a": 1})
            raise ArqError("cannot reach the Dask scheduler")
    assert list(tmp_path.iterdir()) == []


def test_a_stored_trial_keeps_the_database(tmp_path):
    db = tmp_path / "rigs.sqlite"
    with pytest.raises(KeyboardInterrupt):
        with ResultStore(db) as store:
            store.open_campaign("c", {})
            store.add_result("c", "0000", 1, {}, {"outcome": "recovered"}, 0.1)
            raise KeyboardInterrupt
    with ResultStore(db) as store:
        assert store.done_keys("c") == {"0000"}


def test_a_database_that_was_there_is_never_removed(tmp_path):
    db = tmp_path / "rigs.sqlite"
    ResultStore(db).close()
    with pytest.raises(ArqError):
        with ResultStore(db):
            raise ArqError("later check")
    assert db.exists()


def test_success_keeps_even_an_empty_database(tmp_path):
    db = tmp_path / "rigs.sqlite"
    with ResultStore(db) as store:
        store.open_campaign("c", {})
    assert db.exists()
