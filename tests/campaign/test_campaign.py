"""Campaigns: each trial stored exactly once, whatever the engine; a killed campaign resumes without repeats."""

from __future__ import annotations

import json
import os
import signal
import socket
import sqlite3
import subprocess
import sys
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import pytest

from arq_bench.campaign import DuplicateTrialError, Engine, ResultStore, TrialSpec, run_campaign, seeded_trials
from arq_bench.campaign._testing import EXECUTION_LOG_ENV, RUN_LABEL_ENV, sleepy_trial, wall_variation
from arq_bench.errors import ArqError

REPO = Path(__file__).resolve().parents[2]


def _env(**extra: str) -> dict[str, str]:
    # The worktree's arq_bench first, ahead of any installed copy.
    return {**os.environ, "PYTHONPATH": str(REPO), **extra}


def _trials(n: int, sleep_s: float = 0.02, **more) -> list[TrialSpec]:
    return seeded_trials(3, n, lambda i, rng: {**wall_variation(i, rng), "sleep_s": sleep_s, **more})


def _comparable(rows: list[dict]) -> list[tuple]:
    return [(r["key"], r["seed"], r["params"], r["result"]) for r in rows]


def _row_counts(db: Path, name: str) -> tuple[int, int]:
    with sqlite3.connect(db) as con:
        return con.execute("SELECT COUNT(*), COUNT(DISTINCT t.key) FROM trials t JOIN campaigns c "
                           "ON t.campaign = c.id WHERE c.name = ?", (name,)).fetchone()


def test_each_trial_is_stored_once_and_results_do_not_depend_on_the_worker_count(tmp_path):
    log = tmp_path / "executions.txt"
    trials = _trials(12, log=str(log))
    rows = {}
    for workers in (1, 2):
        db = tmp_path / f"w{workers}.sqlite"
        with ResultStore(db) as store:
            summary = run_campaign("wall", trials, sleepy_trial, store, workers=workers, progress=False)
            rows[workers] = store.results("wall")
        assert (summary.ran, summary.resumed, sum(summary.outcomes.values())) == (12, 0, 12)
        assert _row_counts(db, "wall") == (12, 12)
    assert _comparable(rows[1]) == _comparable(rows[2])
    executions = Counter(line.split()[1] for line in log.read_text().splitlines())
    assert executions == {t.key: 2 for t in trials}  # once per campaign, two campaigns


def test_seeded_trials_are_the_same_for_any_campaign_size():
    short, long = seeded_trials(5, 3, wall_variation), seeded_trials(5, 10, wall_variation)
    assert short == long[:3]
    assert len({t.seed for t in long}) == 10


def test_a_killed_campaign_resumes_without_losing_or_repeating_a_trial(tmp_path):
    db, log, n = tmp_path / "runs.sqlite", tmp_path / "executions.txt", 40
    cmd = [sys.executable, "-m", "arq_bench.campaign._testing", "--db", str(db), "--name", "wall",
           "--n", str(n), "--seed", "3", "--sleep", "0.05", "--workers", "2"]
    first = subprocess.Popen(cmd, env=_env(**{EXECUTION_LOG_ENV: str(log), RUN_LABEL_ENV: "first"}),
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
    try:
        deadline = time.monotonic() + 30
        while not (db.exists() and _committed(db) >= 8):
            assert first.poll() is None, first.stderr.read().decode()
            assert time.monotonic() < deadline, "the campaign committed no trials in 30 s"
            time.sleep(0.02)
        first.kill()  # SIGKILL to the campaign process alone: no chance to clean up
        first.wait()
        assert first.returncode == -signal.SIGKILL
        assert _group_ends(first.pid, within_s=5), "the pool workers outlived the killed campaign"
    finally:
        _kill_group(first.pid)
    with ResultStore(db) as store:
        before_kill = store.done_keys("wall")
    assert 8 <= len(before_kill) < n

    second = subprocess.run(cmd, env=_env(**{EXECUTION_LOG_ENV: str(log), RUN_LABEL_ENV: "second"}),
                            capture_output=True, text=True, timeout=60)
    assert second.returncode == 0, second.stderr
    assert f"{n - len(before_kill)} trials run, {len(before_kill)} already stored" in second.stdout

    assert _row_counts(db, "wall") == (n, n)
    runs = [line.split() for line in log.read_text().splitlines()]
    rerun = Counter(key for label, key, _ in runs if label == "second")
    assert not set(rerun) & before_kill, "a trial committed before the kill was run again"
    assert set(rerun) == {t.key for t in _trials(n)} - before_kill and set(rerun.values()) == {1}

    # And the resumed campaign holds what an uninterrupted one would.
    with ResultStore(db) as store, ResultStore(tmp_path / "straight.sqlite") as straight:
        trials = seeded_trials(3, n, lambda i, rng: {**wall_variation(i, rng), "sleep_s": 0.0})
        run_campaign("wall", trials, sleepy_trial, straight, workers=1, progress=False)
        assert [r["result"] for r in store.results("wall")] == [r["result"] for r in straight.results("wall")]


def _group_ends(pgid: int, within_s: float) -> bool:
    deadline = time.monotonic() + within_s
    while time.monotonic() < deadline:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.05)
    return False


def _kill_group(pgid: int) -> None:
    try:
        os.killpg(pgid, signal.SIGKILL)
    except ProcessLookupError:
        pass


def _committed(db: Path) -> int:
    try:
        with sqlite3.connect(db, timeout=1) as con:
            return con.execute("SELECT COUNT(*) FROM trials").fetchone()[0]
    except sqlite3.OperationalError:  # the schema is not there yet
        return 0


def test_a_trial_that_raises_is_stored_as_an_error_and_the_others_complete(tmp_path):
    trials = [TrialSpec(t.key, t.seed, {**t.params, "fail": t.key == "0003"}) for t in _trials(6)]
    with ResultStore(tmp_path / "r.sqlite") as store:
        summary = run_campaign("wall", trials, sleepy_trial, store, workers=2, progress=False)
        rows = {r["key"]: r for r in store.results("wall")}
    assert summary.outcomes.get("error") == 1 and sum(summary.outcomes.values()) == 6
    assert rows["0003"]["outcome"] == "error"
    assert rows["0003"]["result"]["error"] == "RuntimeError: trial 0003 failed on purpose"
    assert all(r["outcome"] != "error" for k, r in rows.items() if k != "0003")


def test_a_trial_that_ended_in_an_error_is_run_again_on_resume(tmp_path):
    flag = tmp_path / "broken"
    flag.touch()
    log = tmp_path / "runs.log"
    trials = [TrialSpec(t.key, t.seed, {**t.params, "log": str(log), **({"fail_while": str(flag)} if t.key == "0002"
                                                                          else {})}) for t in _trials(4)]
    with ResultStore(tmp_path / "r.sqlite") as store:
        first = run_campaign("wall", trials, sleepy_trial, store, workers=1, progress=False)
        assert first.outcomes.get("error") == 1
        flag.unlink()  # the cause is mended
        again = run_campaign("wall", trials, sleepy_trial, store, workers=1, progress=False)
        rows = {r["key"]: r for r in store.results("wall")}
    assert (again.ran, again.resumed) == (1, 3)
    assert "error" not in again.outcomes and sum(again.outcomes.values()) == 4
    assert rows["0002"]["outcome"] != "error" and "error" not in rows["0002"]["result"]
    assert sorted(line.split()[1] for line in log.read_text().splitlines()) == ["0000", "0001", "0002", "0002",
                                                                                 "0003"]


def test_a_trial_stored_twice_is_refused(tmp_path):
    with ResultStore(tmp_path / "r.sqlite") as store:
        store.open_campaign("wall", {})
        store.add_result("wall", "0000", 1, {}, {"outcome": "recovered"}, 0.1)
        with pytest.raises(DuplicateTrialError, match="'0000'"):
            store.add_result("wall", "0000", 1, {}, {"outcome": "recovered"}, 0.1)


def test_resuming_with_other_trials_or_config_is_refused(tmp_path):
    with ResultStore(tmp_path / "r.sqlite") as store:
        run_campaign("wall", _trials(2, 0.0), sleepy_trial, store, workers=1, progress=False, config={"rig": "a"})
        with pytest.raises(ArqError, match="different config .*rig"):
            run_campaign("wall", _trials(2, 0.0), sleepy_trial, store, workers=1, progress=False,
                         config={"rig": "b"})
        with pytest.raises(ArqError, match="'0000' has a different seed or params"):
            run_campaign("wall", _trials(2, 0.01), sleepy_trial, store, workers=1, progress=False,
                         config={"rig": "a"})


def test_an_unreachable_scheduler_is_one_clear_line_and_fast(tmp_path):
    pytest.importorskip("distributed", reason="dask[distributed] (the 'cluster' extra) is not installed")
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    t0 = time.monotonic()
    with ResultStore(tmp_path / "r.sqlite") as store, pytest.raises(ArqError) as err:
        run_campaign("wall", _trials(2), sleepy_trial, store, scheduler=f"tcp://127.0.0.1:{port}",
                     progress=False, connect_timeout_s=3)
    assert time.monotonic() - t0 < 10
    message = str(err.value)
    assert "\n" not in message and f"tcp://127.0.0.1:{port}" in message and "cannot reach" in message


def test_without_dask_the_cluster_engine_names_the_extra(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "dask.distributed", None)  # import fails as if not installed
    with ResultStore(tmp_path / "r.sqlite") as store, pytest.raises(ArqError, match=r"arq-bench\[cluster\]"):
        run_campaign("wall", _trials(2), sleepy_trial, store, scheduler="tcp://127.0.0.1:1", progress=False)


@pytest.fixture
def dask_cluster(tmp_path):
    """A real scheduler and two single-thread workers on 127.0.0.1, in their own processes."""
    pytest.importorskip("distributed", reason="dask[distributed] (the 'cluster' extra) is not installed")
    from distributed import Client

    sched_file = tmp_path / "scheduler.json"
    common = {"env": _env(), "cwd": tmp_path, "stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL,
              "start_new_session": True}
    procs = [subprocess.Popen([sys.executable, "-m", "dask", "scheduler", "--host", "127.0.0.1", "--port", "0",
                               "--no-dashboard", "--scheduler-file", str(sched_file)], **common)]
    try:
        deadline = time.monotonic() + 30
        while not sched_file.exists():
            assert time.monotonic() < deadline and procs[0].poll() is None, "the dask scheduler did not start"
            time.sleep(0.05)
        time.sleep(0.1)  # the file is written in one go, but give the writer a moment to close it
        address = json.loads(sched_file.read_text())["address"]
        procs.append(subprocess.Popen([sys.executable, "-m", "dask", "worker", address, "--nworkers", "2",
                                       "--nthreads", "1", "--no-dashboard", "--host", "127.0.0.1"], **common))
        with Client(address, timeout=10) as client:
            client.wait_for_workers(2, timeout=30)
        yield address
    finally:
        for p in reversed(procs):
            os.killpg(p.pid, signal.SIGTERM)
        for p in reversed(procs):
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()


def test_a_dask_cluster_gives_the_same_results_as_the_local_pool(tmp_path, dask_cluster):
    assert dask_cluster.startswith("tcp://127.0.0.1:")
    trials = _trials(8)
    with ResultStore(tmp_path / "dask.sqlite") as on_dask, ResultStore(tmp_path / "local.sqlite") as local:
        summary = run_campaign("wall", trials, sleepy_trial, on_dask, scheduler=dask_cluster, progress=False)
        run_campaign("wall", trials, sleepy_trial, local, workers=2, progress=False)
        assert summary.engine == f"dask {dask_cluster}" and summary.ran == 8
        assert _comparable(on_dask.results("wall")) == _comparable(local.results("wall"))
        # Resuming on the cluster runs nothing more.
        assert run_campaign("wall", trials, sleepy_trial, on_dask, scheduler=dask_cluster, progress=False).ran == 0
    assert _row_counts(tmp_path / "dask.sqlite", "wall") == (8, 8)


def test_a_forced_progress_bar_shows_trials_done_of_total_on_stderr(tmp_path, capsys):
    with ResultStore(tmp_path / "r.sqlite") as store:
        run_campaign("wall", _trials(3, 0.0), sleepy_trial, store, workers=1, progress="force")
        run_campaign("quiet", _trials(3, 0.0), sleepy_trial, store, workers=1, progress=False)
    out, err = capsys.readouterr()
    assert out == "" and "wall" in err and "3/3" in err and "trial/s" in err and "quiet" not in err


def test_a_second_process_on_a_running_campaign_is_refused_naming_the_first(tmp_path):
    db = tmp_path / "runs.sqlite"
    cmd = [sys.executable, "-m", "arq_bench.campaign._testing", "--db", str(db), "--name", "wall",
           "--n", "12", "--sleep", "0.15", "--workers", "1"]
    first = subprocess.Popen(cmd, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 30
        while not (db.exists() and _committed(db) >= 1):
            assert first.poll() is None and time.monotonic() < deadline, first.stderr.read()
            time.sleep(0.02)
        second = subprocess.run(cmd, env=_env(), capture_output=True, text=True, timeout=60)
        assert first.poll() is None, "the first campaign ended before the second asked"
    finally:
        out, err = first.communicate(timeout=60)
    assert second.returncode == 2 and second.stdout == ""
    lines = [line for line in second.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and f"being run by process {first.pid}" in lines[0], second.stderr
    assert first.returncode == 0 and "12 trials run, 0 already stored" in out, err
    # Once the first is done, the same command finds every trial stored.
    again = subprocess.run(cmd, env=_env(), capture_output=True, text=True, timeout=60)
    assert again.returncode == 0 and "0 trials run, 12 already stored" in again.stdout
    assert _row_counts(db, "wall") == (12, 12)


def test_different_campaigns_started_at_once_on_a_new_database_all_finish(tmp_path):
    db = tmp_path / "new.sqlite"
    procs = [subprocess.Popen([sys.executable, "-m", "arq_bench.campaign._testing", "--db", str(db),
                               "--name", f"cell_{k}", "--n", "6", "--sleep", "0.0", "--workers", "1"],
                              env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for k in range(6)]
    results = [p.communicate(timeout=120) for p in procs]
    assert [p.returncode for p in procs] == [0] * 6, [err for _, err in results]
    for k in range(6):
        assert _row_counts(db, f"cell_{k}") == (6, 6)


def test_one_engine_serves_every_campaign_of_a_study_with_the_same_workers(tmp_path):
    """A study's batches reuse the engine's pool: the second campaign runs in the processes that ran
    the first (no pool started per batch), and gives what a campaign on its own engine gives."""
    log = tmp_path / "executions.txt"
    with ResultStore(tmp_path / "study.sqlite") as store, Engine(workers=2, progress=False) as engine:
        first = run_campaign("cell-a", _trials(4, log=str(log)), sleepy_trial, store, engine)
        second = run_campaign("cell-b", _trials(4, log=str(log)), sleepy_trial, store, engine)
        together = store.results("cell-b")
    assert first.ran == second.ran == 4 and first.engine == second.engine == "process pool (2 workers)"
    pids = [line.split()[2] for line in log.read_text().splitlines()]
    assert len(pids) == 8 and len(set(pids)) <= 2 and str(os.getpid()) not in pids
    with ResultStore(tmp_path / "alone.sqlite") as store:
        run_campaign("cell-b", _trials(4, log=str(log)), sleepy_trial, store, workers=2, progress=False)
        alone = store.results("cell-b")
    assert _comparable(together) == _comparable(alone)


@dataclass(frozen=True)
class _Weighted:
    key: str
    seed: int
    params: dict
    weight: float = 0.0


def test_the_heaviest_trials_are_started_first(tmp_path):
    log = tmp_path / "executions.txt"
    trials = [_Weighted(f"{i:04d}", i, {"sleep_s": 0.0, "log": str(log)}, weight=float(i == 2)) for i in range(4)]
    with ResultStore(tmp_path / "w.sqlite") as store, Engine(workers=1, progress=False) as engine:
        run_campaign("weighted", trials, sleepy_trial, store, engine)
        assert [r["key"] for r in store.results("weighted")] == ["0000", "0001", "0002", "0003"]
    assert [line.split()[1] for line in log.read_text().splitlines()] == ["0002", "0000", "0001", "0003"]
