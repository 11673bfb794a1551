"""The results database of campaigns: one embedded SQLite file, one row per finished trial.

Durability comes from committing each trial in its own transaction the moment it finishes: a
process killed at any point leaves every committed trial intact (SQLite's guarantee), and a
trial is either fully there or not there at all. The database runs in WAL mode so that a reader
(a report, a progress probe, a test) can look at it while a campaign is writing.

Only one process runs a campaign: it holds the campaign's *lease* in the database (its pid, host
and a heartbeat) while it runs, and a second process asking for the same campaign is refused
with one line naming the first; a lease whose process is gone (killed, crashed) is taken over.
Workers return results; they never open the database. Several processes may write different
campaigns to one database at once (an envelope's cells, several ``rig run``): every write is a
short ``BEGIN IMMEDIATE`` transaction that waits for the others, and creating the schema of a
new file tolerates a second creator. A trial that ended in an error (outcome ``"error"``) is not done: a resume runs it
again and its new result replaces the error. Any other trial key inserted twice is a bug in the
caller (a resume that repeated work), so the insert fails loudly instead of replacing the row.
"""

from __future__ import annotations

import json
import os
import socket
import sqlite3
import time
from collections.abc import Iterator
from contextlib import contextmanager
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from ..errors import ArqError

ERROR_OUTCOME = "error"
"""The outcome stored for a trial that raised (or returned no result): not done, a resume runs it
again (the rigs' :class:`arq_bench.rigs.outcome.Outcome` has it as ``ERROR``)."""

_SCHEMA = """
CREATE TABLE IF NOT EXISTS campaigns (
    id      INTEGER PRIMARY KEY,
    name    TEXT NOT NULL UNIQUE,
    created TEXT NOT NULL,
    config  TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS trials (
    campaign INTEGER NOT NULL REFERENCES campaigns(id),
    key      TEXT NOT NULL,
    seed     INTEGER NOT NULL,
    params   TEXT NOT NULL,
    result   TEXT NOT NULL,
    outcome  TEXT NOT NULL,
    wall_s   REAL NOT NULL,
    finished TEXT NOT NULL,
    PRIMARY KEY (campaign, key)
);
CREATE TABLE IF NOT EXISTS leases (
    campaign TEXT PRIMARY KEY,
    pid      INTEGER NOT NULL,
    host     TEXT NOT NULL,
    started  TEXT NOT NULL,
    beat     REAL NOT NULL
);
"""
BUSY_TIMEOUT_S = 60.0
"""How long a write waits for another process's transaction on the same database."""
LEASE_STALE_S = 60.0
"""A lease whose holder has not beaten for this long is taken to be dead (another host's, or a
reused pid); the holder beats every :data:`LEASE_BEAT_S`."""
LEASE_BEAT_S = 5.0


class DuplicateTrialError(ArqError):
    """A trial key was stored twice in one campaign: the caller repeated a finished trial."""


class CampaignBusyError(ArqError):
    """The campaign is being run by another live process (its lease is held)."""


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process: alive, but not ours to judge
        return True
    return True


def to_json(value: Any) -> str:
    """JSON text of ``value``, numpy scalars and arrays turned into plain numbers and lists.

    Keys are sorted so that equal dicts give equal text (the resume check compares text).
    """
    return json.dumps(value, sort_keys=True, default=_numpy_default)


def _numpy_default(obj: Any) -> Any:
    # numpy is optional here: only objects that quack like numpy values are converted.
    if hasattr(obj, "tolist") and hasattr(obj, "dtype"):
        return obj.tolist()
    raise TypeError(f"{type(obj).__name__} is not JSON-serializable")


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="milliseconds")


class ResultStore:
    """Campaign results in the SQLite file at ``path`` (created with its parent folder if missing).

    Parameters
    ----------
    path
        The database file. ``":memory:"`` works for tests that need no durability.

    Examples
    --------
    >>> store = ResultStore(":memory:")
    >>> store.open_campaign("demo", {"rig": "pole"})
    >>> store.add_result("demo", "0000", 7, {"speed_m_s": 2.0}, {"outcome": "recovered"}, 0.5)
    >>> sorted(store.done_keys("demo"))
    ['0000']
    """

    def __init__(self, path: str | Path):
        self.path = path if str(path) == ":memory:" else Path(path)
        self._made: list[Path] = []
        self._opened: set[str] = set()
        """What opening the store created (the file, then its missing folders, nearest first): a
        command that fails before any trial is stored leaves none of it behind (``__exit__``)."""
        if isinstance(self.path, Path):
            if self.path.is_dir():
                raise ArqError(f"{self.path}: is a folder, not a results database")
            if not self.path.exists():
                self._made = [self.path, *(p for p in self.path.parents if not p.exists())]
                here = next(p for p in self.path.parents if p.exists())
                self._kept = (here, here.stat())  # (its time stamps, put back if what was made is removed)
            self.path.parent.mkdir(parents=True, exist_ok=True)
        self._db = self._connect()

    def _connect(self) -> sqlite3.Connection:
        """A connection with the schema in place. Two processes creating a new file at once may
        find it locked for a moment in ways SQLite's busy handler does not wait out (the switch
        to WAL, the first schema): those are retried until :data:`BUSY_TIMEOUT_S`."""
        deadline = time.monotonic() + BUSY_TIMEOUT_S
        pause = 0.01
        while True:
            db = None
            try:
                # isolation_level=None: no implicit transactions; each write below is one explicit one.
                db = sqlite3.connect(str(self.path), isolation_level=None, timeout=BUSY_TIMEOUT_S)
                db.execute(f"PRAGMA busy_timeout = {int(BUSY_TIMEOUT_S * 1000)}")
                db.execute("PRAGMA journal_mode=WAL")
                db.execute("BEGIN IMMEDIATE")
                for statement in _SCHEMA.split(";"):
                    if statement.strip():
                        db.execute(statement)
                db.execute("COMMIT")
                return db
            except sqlite3.OperationalError as exc:
                if db is not None:
                    db.close()
                locked = "locked" in str(exc) or "busy" in str(exc)
                if not locked or time.monotonic() > deadline:
                    raise ArqError(f"{self.path}: not a usable results database ({exc})") from exc
                time.sleep(pause)
                pause = min(pause * 2, 0.5)
            except sqlite3.DatabaseError as exc:
                if db is not None:
                    db.close()
                raise ArqError(f"{self.path}: not a usable results database ({exc})") from exc

    # ---- campaigns ---------------------------------------------------------------------------
    def open_campaign(self, name: str, config: dict[str, Any]) -> None:
        """Create campaign ``name`` with ``config``, or check that an existing one has the same config.

        Resuming under a different configuration would mix trials of two experiments in one
        table, so a mismatch is an error naming the campaign and the differing fields.
        """
        text = to_json(config)
        with self._transaction():  # (two processes opening a new campaign at once: one creates it)
            row = self._db.execute("SELECT config FROM campaigns WHERE name = ?", (name,)).fetchone()
            if row is None:
                self._db.execute("INSERT INTO campaigns (name, created, config) VALUES (?, ?, ?)",
                                 (name, _now(), text))
                self._opened.add(name)
                return
        if row[0] != text:
            old, new = json.loads(row[0]), json.loads(text)
            fields = sorted(k for k in old.keys() | new.keys() if old.get(k) != new.get(k))
            raise ArqError(f"campaign '{name}' in {self.path} was started with a different config "
                           f"(fields {', '.join(fields)}); use a new campaign name or the same config")

    # ---- the lease: one process runs a campaign ------------------------------------------------
    def claim(self, campaign: str) -> None:
        """Take the campaign's lease for this process, or refuse (:class:`CampaignBusyError`) when a
        live process holds it. A lease left by a process that is gone is taken over."""
        pid, host = os.getpid(), socket.gethostname()
        with self._transaction():
            row = self._db.execute("SELECT pid, host, started, beat FROM leases WHERE campaign = ?",
                                   (campaign,)).fetchone()
            if row is not None and (row[0], row[1]) != (pid, host):
                fresh = time.time() - row[3] < LEASE_STALE_S
                live = fresh and (_alive(row[0]) if row[1] == host else True)
                if live:
                    raise CampaignBusyError(
                        f"campaign '{campaign}' in {self.path} is being run by process {row[0]} on {row[1]} "
                        f"(since {row[2]}); wait for it to finish, or stop it, then run again to resume")
            self._db.execute("INSERT OR REPLACE INTO leases VALUES (?, ?, ?, ?, ?)",
                             (campaign, pid, host, _now(), time.time()))

    def beat(self, campaign: str) -> None:
        """Say this process still runs the campaign (its lease stays fresh)."""
        self._db.execute("UPDATE leases SET beat = ? WHERE campaign = ? AND pid = ? AND host = ?",
                         (time.time(), campaign, os.getpid(), socket.gethostname()))

    def release(self, campaign: str) -> None:
        """Give the campaign's lease back (if this process holds it)."""
        self._db.execute("DELETE FROM leases WHERE campaign = ? AND pid = ? AND host = ?",
                         (campaign, os.getpid(), socket.gethostname()))

    def campaigns(self) -> list[dict[str, Any]]:
        """Every campaign in the database: name, created (ISO time, UTC) and config."""
        rows = self._db.execute("SELECT name, created, config FROM campaigns ORDER BY id").fetchall()
        return [{"name": n, "created": c, "config": json.loads(cfg)} for n, c, cfg in rows]

    def _campaign_id(self, name: str) -> int:
        row = self._db.execute("SELECT id FROM campaigns WHERE name = ?", (name,)).fetchone()
        if row is None:
            raise ArqError(f"no campaign '{name}' in {self.path}")
        return row[0]

    # ---- trials ------------------------------------------------------------------------------
    def add_result(self, campaign: str, key: str, seed: int, params: dict[str, Any],
                   result: dict[str, Any], wall_s: float) -> None:
        """Commit one finished trial now, in its own transaction. ``result["outcome"]`` is its outcome.

        Raises
        ------
        DuplicateTrialError
            If ``key`` is already stored for ``campaign``.
        """
        cid = self._campaign_id(campaign)
        row = (cid, key, int(seed), to_json(params), to_json(result), str(result["outcome"]),
               float(wall_s), _now())
        try:
            with self._transaction():
                self._db.execute("DELETE FROM trials WHERE campaign = ? AND key = ? AND outcome = ?",
                                 (cid, key, ERROR_OUTCOME))
                self._db.execute("INSERT INTO trials VALUES (?, ?, ?, ?, ?, ?, ?, ?)", row)
        except sqlite3.IntegrityError as exc:
            raise DuplicateTrialError(f"trial '{key}' of campaign '{campaign}' is already in "
                                      f"{self.path}; a finished trial was run again") from exc

    @contextmanager
    def _transaction(self) -> Iterator[None]:
        self._db.execute("BEGIN IMMEDIATE")
        try:
            yield
        except BaseException:
            self._db.execute("ROLLBACK")
            raise
        self._db.execute("COMMIT")

    def done_keys(self, campaign: str) -> set[str]:
        """Keys of the trials of ``campaign`` stored with a result (empty if the campaign is new);
        a trial stored as an error is not done: a resume runs it again."""
        rows = self._db.execute(
            "SELECT t.key FROM trials t JOIN campaigns c ON t.campaign = c.id WHERE c.name = ? "
            "AND t.outcome != ?", (campaign, ERROR_OUTCOME)).fetchall()
        return {r[0] for r in rows}

    def results(self, campaign: str) -> list[dict[str, Any]]:
        """Stored trials of ``campaign``, ordered by key: key, seed, params, result, outcome,
        wall_s, finished (ISO time, UTC)."""
        cid = self._campaign_id(campaign)
        rows = self._db.execute(
            "SELECT key, seed, params, result, outcome, wall_s, finished FROM trials "
            "WHERE campaign = ? ORDER BY key", (cid,)).fetchall()
        return [{"key": k, "seed": s, "params": json.loads(p), "result": json.loads(r), "outcome": o,
                 "wall_s": w, "finished": f} for k, s, p, r, o, w, f in rows]

    def outcome_counts(self, campaign: str) -> dict[str, int]:
        """Number of stored trials of ``campaign`` per outcome."""
        cid = self._campaign_id(campaign)
        rows = self._db.execute("SELECT outcome, COUNT(*) FROM trials WHERE campaign = ? "
                                "GROUP BY outcome ORDER BY outcome", (cid,)).fetchall()
        return dict(rows)

    # ---- lifetime ----------------------------------------------------------------------------
    def close(self) -> None:
        self._db.close()

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        empty = exc_type is not None and bool(self._made) and self._empty()
        self.close()
        if empty:
            self.remove_made()

    def _empty(self) -> bool:
        try:  # (no trial, and no campaign but this store's: another process may have opened the new file too)
            names = {n for (n,) in self._db.execute("SELECT name FROM campaigns")}
            return self._db.execute("SELECT COUNT(*) FROM trials").fetchone()[0] == 0 and names <= self._opened
        except sqlite3.Error:
            return False

    def remove_made(self) -> None:
        """Remove the database this store created, and the folders made for it (once closed; a
        folder only if it is empty)."""
        file, *folders = self._made
        for suffix in ("", "-wal", "-shm", "-journal"):
            Path(f"{file}{suffix}").unlink(missing_ok=True)
        for folder in folders:
            try:
                folder.rmdir()
            except OSError:
                break
        else:
            here, st = self._kept
            try:
                os.utime(here, ns=(st.st_atime_ns, st.st_mtime_ns))
            except OSError:
                pass
        self._made = []
