"""Running a campaign: N seeded trials on a local process pool or a Dask cluster, each committed as it ends.

A campaign is a name, a list of trials (:class:`TrialSpec`, or any :class:`Trial`) and a trial
function. :func:`run_campaign` skips the keys the :class:`~arq_bench.campaign.store.ResultStore`
already holds (that is the resume), runs the rest on an :class:`Engine`, and commits each result
in the parent process the moment it arrives, in whatever order trials finish. Results depend only
on each trial (its seed and params), never on the worker count, the engine or the order.

An :class:`Engine` is opened once per command or study and reused by all its campaigns:

* ``workers=1``: in this process, one trial after another (debugging, profiling);
* default: a ``concurrent.futures.ProcessPoolExecutor`` of ``os.cpu_count()`` workers, started by
  the first batch that needs it and kept until the engine closes. On Linux, when the campaign
  process has no thread but its main one, they are forked from it (the progress bar's and the
  lease's threads start after), so a worker starts with everything imported instead of paying
  the imports (about 0.4 s each, which halved the gain of a second worker on a short campaign); a
  worker drops the PyBullet clients it inherits (``arq_bench.physics.client``) and never touches
  the results database (only the campaign process writes it). Elsewhere ``forkserver``, or
  ``spawn`` where there is none;
* ``scheduler="tcp://host:port"``: an existing Dask distributed cluster (the ``cluster`` extra).
  Its workers must be able to import the trial function's module.
"""

from __future__ import annotations

import multiprocessing
import os
import sys
import threading
import time
import traceback
import uuid
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, Literal, Protocol

from ..errors import ArqError
from .store import ERROR_OUTCOME, LEASE_BEAT_S, ResultStore, to_json

TrialFn = Callable[[Any], dict[str, Any]]
"""A trial function: a :class:`Trial` in, its JSON-serializable result (with ``"outcome"``) out."""

CLUSTER_EXTRA_MESSAGE = "the cluster engine needs the 'cluster' extra: pip install arq-bench[cluster]"
CONNECT_TIMEOUT_S = 5.0


@dataclass(frozen=True)
class TrialSpec:
    """One trial of a campaign: everything that decides its result.

    Attributes
    ----------
    key
        Unique within the campaign; the resume key (e.g. ``"0007"``).
    seed
        The trial's random seed (non-negative, below 2**63 so SQLite stores it exactly).
    params
        The trial's varied conditions (speed, yaw, lateral offset, sensor noise, ...), JSON-serializable.
    """

    key: str
    seed: int
    params: dict[str, Any] = field(default_factory=dict)


class Trial(Protocol):
    """What the engine needs of a trial: its key, its seed and the params stored with it (JSON).
    The trial function gets the trial object itself, so a trial may carry typed inputs beside
    them (``arq_bench.rigs.run.TrialRequest``: the loaded scenario and prototype). An optional
    ``weight`` (expected relative cost) sends heavier trials first."""

    key: str
    seed: int

    @property
    def params(self) -> dict[str, Any]: ...


@dataclass(frozen=True)
class CampaignSummary:
    """What a :func:`run_campaign` call did.

    Attributes
    ----------
    name
        The campaign.
    total
        Trials in the campaign.
    resumed
        Trials found already stored and skipped.
    ran
        Trials run and committed by this call.
    outcomes
        Stored trials per outcome, for the whole campaign (earlier runs included).
    wall_s
        Wall time of this call, seconds.
    engine
        ``"in-process"``, ``"process pool (N workers)"`` or ``"dask tcp://..."``.
    """

    name: str
    total: int
    resumed: int
    ran: int
    outcomes: dict[str, int]
    wall_s: float
    engine: str

    def __str__(self) -> str:
        counts = ", ".join(f"{k} {v}" for k, v in sorted(self.outcomes.items())) or "none"
        return (f"campaign '{self.name}': {self.ran} trials run, {self.resumed} already stored, "
                f"{self.total} in all ({counts}); {self.wall_s:.1f} s on {self.engine}")


def seeded_trials(base_seed: int, n: int,
                  make_params: Callable[[int, Any], dict[str, Any]] | None = None) -> list[TrialSpec]:
    """``n`` trials with seeds and params derived from ``base_seed`` alone, keys ``"0000"``, ``"0001"``, ...

    Each trial gets its own child of ``numpy.random.SeedSequence(base_seed)``; that child is split
    in two, one stream for the trial's seed and one for drawing its params, so the params and
    the trial's own noise are independent. Trial ``i`` is the same whatever ``n`` is.

    Parameters
    ----------
    base_seed
        The campaign's seed.
    n
        Number of trials.
    make_params
        ``make_params(i, rng) -> dict``: the varied conditions of trial ``i``, drawn from the
        ``numpy.random.Generator`` ``rng``. Numpy scalars are turned into plain numbers.

    Examples
    --------
    >>> trials = seeded_trials(1, 3, lambda i, rng: {"speed_m_s": 2.58 + 0.05 * rng.standard_normal()})
    >>> [t.key for t in trials]
    ['0000', '0001', '0002']
    """
    import json

    import numpy as np

    trials = []
    for i, child in enumerate(np.random.SeedSequence(base_seed).spawn(n)):
        params_seq, trial_seq = child.spawn(2)
        seed = int(trial_seq.generate_state(1, np.uint64)[0] >> np.uint64(1))
        params = make_params(i, np.random.default_rng(params_seq)) if make_params else {}
        trials.append(TrialSpec(f"{i:04d}", seed, json.loads(to_json(params))))
    return trials


# ---- running one trial (in a worker) ------------------------------------------------------------
@dataclass(frozen=True)
class _Done:
    """A finished trial as it travels back: its outcome and its result already as JSON text (the
    worker encodes it once, which also checks it; the campaign process stores the text as it is)."""

    outcome: str
    result_json: str
    wall_s: float


def _run_one(trial_fn: TrialFn, spec: Trial) -> _Done:
    """One trial's :class:`_Done`; a trial that raises or returns a bad result gives outcome "error".

    Runs where the trial runs (worker, cluster node or this process), so the traceback and the
    JSON encoding happen there and only plain text travels back.
    """
    t0 = time.perf_counter()
    try:
        result = trial_fn(spec)
        if not isinstance(result, dict) or not isinstance(result.get("outcome"), str):
            raise TypeError(f"the trial function returned {type(result).__name__} without a str 'outcome'")
        text = to_json(result)
    except Exception as exc:  # the campaign goes on; the error is stored with the trial
        result = {"outcome": ERROR_OUTCOME, "error": f"{type(exc).__name__}: {exc}",
                  "traceback": traceback.format_exc()}
        text = to_json(result)
    return _Done(str(result["outcome"]), text, time.perf_counter() - t0)


def _qualname(fn: Callable) -> str:
    return f"{getattr(fn, '__module__', '?')}:{getattr(fn, '__qualname__', repr(fn))}"


def _exit_with_campaign(campaign_pid: int, period_s: float = 1.0) -> None:
    """Pool-worker initializer: exit when the campaign process is gone.

    A campaign killed with SIGKILL cannot shut its pool down, and an idle worker would wait on
    its queue forever; this daemon thread ends it within ``period_s``. (Workers never write the
    database, so an orphan could do no harm to the results, only waste a core.)
    """

    def watch() -> None:
        while True:
            time.sleep(period_s)
            try:
                os.kill(campaign_pid, 0)
            except ProcessLookupError:
                os._exit(1)
            except PermissionError:  # the pid was reused by another user's process: ours is gone
                os._exit(1)

    threading.Thread(target=watch, name="arq-campaign-watchdog", daemon=True).start()


def _pool_context() -> multiprocessing.context.BaseContext:
    methods = multiprocessing.get_all_start_methods()
    if sys.platform.startswith("linux") and "fork" in methods and threading.active_count() == 1:
        return multiprocessing.get_context("fork")  # (a process with threads of its own forks no child)
    return multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")


# ---- the engine: where a command's campaigns run ---------------------------------------------------
def _weight(trial) -> float:
    return float(getattr(trial, "weight", 0.0))


class Engine:
    """Where a command's campaigns run: this process, a local process pool or a Dask cluster.

    Opened once per command or study and passed to every :func:`run_campaign` it makes, so a
    study of many small batches (an envelope's cells, a design search's candidates) starts its
    workers once, not per batch::

        with Engine(workers=2) as engine:
            run_campaign("a", trials_a, trial_fn, store, engine)
            run_campaign("b", trials_b, trial_fn, store, engine)

    The pool is started by the first batch that needs it (more than one trial to run, ``workers``
    above 1) and shut down when the engine closes; a batch of one trial before that runs in this
    process. On Linux, when this process has no thread but its main one, the workers are forked
    from it (see the module docstring). Trials are submitted heaviest first (a trial's optional
    ``weight``: the recorded trial, which runs its whole duration, before the early-stopped ones),
    so a slow trial does not start last and leave the other workers idle. Results depend only on
    each trial, never on the engine, the worker count or the order.

    Parameters
    ----------
    workers
        Local processes; default ``os.cpu_count()``. ``1`` runs every trial in this process.
    scheduler
        ``"tcp://host:port"`` of a Dask distributed scheduler: run there instead of locally.
    progress
        A progress bar per campaign on stderr when stderr is a terminal; ``"force"`` shows it
        anyway, ``False`` never.
    connect_timeout_s
        How long to try reaching ``scheduler``.
    """

    def __init__(self, workers: int | None = None, scheduler: str | None = None,
                 progress: bool | Literal["force"] = True, connect_timeout_s: float = CONNECT_TIMEOUT_S):
        if scheduler is not None:
            _check_scheduler(scheduler)
        workers = (os.cpu_count() or 1) if workers is None else workers
        if workers < 1:
            raise ArqError(f"workers={workers}: need at least 1")
        self.workers, self.scheduler, self.progress = workers, scheduler, progress
        self.connect_timeout_s = connect_timeout_s
        self._pool: ProcessPoolExecutor | None = None
        self._client = None
        self._closed = False

    def __enter__(self) -> Engine:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close()

    def close(self) -> None:
        """Shut the pool down (the trials running finish first) or leave the cluster; the engine
        runs nothing more."""
        self._closed = True
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
        if self._client is not None:
            self._client.close()
            self._client = None

    def start(self) -> Engine:
        """Start the workers now rather than at the first batch that needs them: a caller about to
        start threads of its own (Optuna's heartbeat, in a design search) calls it first, so the
        workers are still forked from a single-threaded process. Nothing for one worker or Dask."""
        self._check_open()
        if self._pool is None and self.workers > 1 and self.scheduler is None:
            self._pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=_pool_context(),
                                             initializer=_exit_with_campaign, initargs=(os.getpid(),))
        return self

    def describe(self, todo: int) -> str:
        """What runs a batch of ``todo`` trials: ``"in-process"``, ``"process pool (N workers)"``
        or ``"dask tcp://..."``."""
        if self.scheduler is not None:
            return f"dask {self.scheduler}"
        if self._in_process(todo):
            return "in-process"
        return f"process pool ({self.workers} workers)"

    def _check_open(self) -> None:
        if self._closed:
            raise ArqError("the campaign engine is closed: open a new Engine to run more trials")

    def _in_process(self, todo: int) -> bool:
        return self.workers == 1 or (self._pool is None and todo <= 1)

    def run(self, trial_fn: TrialFn, todo: Sequence[Any]) -> Iterator[tuple[Any, _Done]]:
        """Submit ``todo`` to the pool now (before the caller starts its progress bar's and
        heartbeat's threads, so a new pool's workers are forked from a single-threaded process; in
        this process, each trial runs as the iterator reaches it); the returned iterator yields
        ``(trial, done)`` as trials finish. Closing it early cancels the trials not started."""
        self._check_open()
        todo = sorted(todo, key=_weight, reverse=True)  # (stable: equal weights keep their order)
        if not todo:
            return iter(())
        if self.scheduler is not None:
            return self._dask(trial_fn, todo)
        if self._in_process(len(todo)):
            return ((trial, _run_one(trial_fn, trial)) for trial in todo)
        self.start()
        try:
            futures = {self._pool.submit(_run_one, trial_fn, trial): trial for trial in todo}
        except BaseException:
            self._broken()
            raise
        return self._pool_results(futures)

    def _broken(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = None

    def _pool_results(self, futures: dict) -> Iterator[tuple[Any, _Done]]:
        try:
            for fut in as_completed(futures):
                try:
                    done = fut.result()
                except BrokenProcessPool as exc:
                    # A worker died (a segfault in native code, the OOM killer). Which trial killed it
                    # is unknown, so nothing more is recorded; the finished trials are committed.
                    self._broken()
                    raise ArqError("a campaign worker process died (a crash in the trial code or out of "
                                   "memory); the finished trials are stored, run the campaign again to "
                                   "resume") from exc
                yield futures[fut], done
        finally:
            for fut in futures:  # (interrupted: the trials not started are not run)
                fut.cancel()

    def _dask(self, trial_fn: TrialFn, todo: Sequence[Any]) -> Iterator[tuple[Any, _Done]]:
        if self._client is None:
            self._client = _dask_client(self.scheduler, self.connect_timeout_s)
        client = self._client
        # pure=False: never let Dask hand back a cached result in place of running the trial.
        run = uuid.uuid4().hex[:8]
        futures = {client.submit(_run_one, trial_fn, trial, pure=False, key=f"arq-trial-{trial.key}-{run}"): trial
                   for trial in todo}
        return self._dask_results(futures)

    def _dask_results(self, futures: dict) -> Iterator[tuple[Any, _Done]]:
        from dask.distributed import as_completed as dask_as_completed

        client = self._client
        try:
            # loop=: the client is not the process-wide default, so as_completed must be told its loop.
            for fut in dask_as_completed(list(futures), loop=client.loop):
                try:
                    done = fut.result()
                except Exception as exc:
                    # _run_one catches what the trial raises, so this is the cluster's own verdict:
                    # KilledWorker (the trial took its worker down on every allowed try) is the
                    # trial's fault and is stored; a lost scheduler stops the campaign.
                    if type(exc).__name__ != "KilledWorker":
                        raise ArqError(f"the Dask cluster at {self.scheduler} failed: {type(exc).__name__}: "
                                       f"{exc}; the finished trials are stored, run the campaign again to "
                                       "resume") from exc
                    killed = {"outcome": ERROR_OUTCOME, "error": f"KilledWorker: {exc}"}
                    done = _Done(ERROR_OUTCOME, to_json(killed), 0.0)
                yield futures[fut], done
                fut.release()
        finally:
            left = [f for f in futures if not f.done()]
            if left:
                client.cancel(left)


@contextmanager
def opened(engine: Engine | None) -> Iterator[Engine]:
    """``engine`` as it is (its owner closes it), or, for None, a default :class:`Engine` (all cores,
    a progress bar) closed at the end of the block: what a library study does when its caller
    gives it no engine."""
    if engine is not None:
        yield engine
        return
    with Engine() as own:
        yield own


def _dask_client(scheduler: str, connect_timeout_s: float):
    try:
        from dask.distributed import Client
    except ImportError as exc:
        raise ArqError(CLUSTER_EXTRA_MESSAGE) from exc
    try:
        return Client(scheduler, timeout=connect_timeout_s, set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise ArqError(f"cannot reach the Dask scheduler at {scheduler} within {connect_timeout_s:g} s "
                       f"({type(exc).__name__}); is it running and is the address right?") from None


def reach_scheduler(scheduler: str | None, connect_timeout_s: float = CONNECT_TIMEOUT_S) -> None:
    """Refuse (one line) a Dask scheduler that does not answer, before a command opens or writes
    anything (a study would otherwise find it out campaign by campaign). None: nothing to reach."""
    if scheduler is None:
        return
    _check_scheduler(scheduler)
    _dask_client(scheduler, connect_timeout_s).close()


def _check_scheduler(scheduler: str) -> None:
    if "://" not in scheduler or not scheduler.split("://", 1)[1]:
        raise ArqError(f"--scheduler {scheduler!r}: expected an address like tcp://HOST:PORT")


# ---- the campaign ----------------------------------------------------------------------------------
def run_campaign(name: str, trials: Iterable[Trial], trial_fn: TrialFn, store: ResultStore,
                 engine: Engine | None = None, *, config: dict[str, Any] | None = None,
                 workers: int | None = None, scheduler: str | None = None,
                 progress: bool | Literal["force"] = True,
                 connect_timeout_s: float = CONNECT_TIMEOUT_S) -> CampaignSummary:
    """Run the trials of campaign ``name`` not yet in ``store``, committing each as it finishes.

    Parameters
    ----------
    name
        The campaign; running the same name again resumes it.
    trials
        The campaign's trials (:class:`TrialSpec`, or any :class:`Trial`: a key, a seed and the
        JSON params stored with it); keys must be unique.
    trial_fn
        A module-level (picklable) function ``trial_fn(trial) -> dict`` whose dict is
        JSON-serializable and holds ``"outcome"`` (str). A trial that raises is stored with
        outcome ``"error"`` and the exception text; it is not retried.
    store
        Where results go; only this process writes to it.
    engine
        Where the trials run (:class:`Engine`), opened by the caller and reused for its other
        campaigns; None: an engine of ``workers``, ``scheduler``, ``progress`` and
        ``connect_timeout_s``, for this campaign alone (those four are ignored when ``engine``
        is given).
    config
        What defines the campaign beyond its trials (rig file, spec hash, ...); stored with it,
        and a resume under a different config is refused.

    Returns
    -------
    CampaignSummary
        Counts per outcome over the whole campaign, trials run now and skipped, wall time.

    Raises
    ------
    ArqError
        Duplicate keys, params that are not JSON, a stored trial whose seed or params differ
        from its spec, an unreachable scheduler, Dask missing, or a worker process that died.
    """
    if engine is None:
        with Engine(workers, scheduler, progress, connect_timeout_s) as own:
            return run_campaign(name, trials, trial_fn, store, own, config=config)
    t0 = time.perf_counter()
    trials = list(trials)
    _check_trials(trials)
    store.open_campaign(name, {"trial_fn": _qualname(trial_fn), **(config or {})})
    store.claim(name)  # one process runs a campaign: a second is refused while this one lives
    try:
        return _run_claimed(name, trials, trial_fn, store, engine, t0)
    finally:
        store.release(name)


def _run_claimed(name, trials, trial_fn, store, engine: Engine, t0):
    _check_stored_match(name, trials, store)
    done = store.done_keys(name)
    todo = [t for t in trials if t.key not in done]
    described = engine.describe(len(todo))
    finished = engine.run(trial_fn, todo)
    # (Threads only now: a new pool's workers are forked from a single-threaded process.)
    heart = _Heartbeat(store, name)
    bar = _progress_bar(name, len(trials), len(trials) - len(todo), engine.progress)
    ran = 0
    try:
        for trial, done in finished:
            store.add_encoded(name, trial.key, trial.seed, trial.params, done.outcome, done.result_json, done.wall_s)
            ran += 1
            bar.update(1)
    finally:
        close = getattr(finished, "close", None)
        if close is not None:
            close()  # cancels what has not started even when a commit or Ctrl-C interrupted us
        bar.close()
        heart.stop()
    return CampaignSummary(name, len(trials), len(trials) - len(todo), ran, store.outcome_counts(name),
                           time.perf_counter() - t0, described)


class _Heartbeat:
    """Keeps this process's lease on a campaign fresh while it runs (a thread with a connection of
    its own: a trial may take longer than the lease's staleness)."""

    def __init__(self, store: ResultStore, campaign: str):
        self._stop = threading.Event()
        self._thread = None
        if isinstance(store.path, os.PathLike):
            self._thread = threading.Thread(target=self._run, args=(store.path, campaign), daemon=True,
                                            name="arq-campaign-lease")
            self._thread.start()

    def _run(self, path, campaign: str) -> None:
        with ResultStore(path) as mine:
            while not self._stop.wait(LEASE_BEAT_S):
                mine.beat(campaign)

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()


def _check_trials(trials: Sequence[TrialSpec]) -> None:
    seen: set[str] = set()
    for t in trials:
        if t.key in seen:
            raise ArqError(f"trial key '{t.key}' appears twice in the campaign; keys must be unique")
        seen.add(t.key)
        if not 0 <= int(t.seed) < 2**63:
            raise ArqError(f"trial '{t.key}': seed {t.seed} is outside 0 .. 2**63-1")
        try:
            to_json(t.params)
        except (TypeError, ValueError) as exc:
            raise ArqError(f"trial '{t.key}': params are not JSON-serializable ({exc})") from None


def _check_stored_match(name: str, trials: Sequence[TrialSpec], store: ResultStore) -> None:
    """A resume must describe the same trials: a stored key with another seed or params is refused."""
    import json

    stored = {r["key"]: r for r in store.results(name)}
    for t in trials:
        row = stored.get(t.key)
        if row is not None and (row["seed"] != t.seed or row["params"] != json.loads(to_json(t.params))):
            raise ArqError(f"campaign '{name}': stored trial '{t.key}' has a different seed or params "
                           f"than now; use a new campaign name")


class _NoBar:
    def update(self, n: int) -> None:
        pass

    def close(self) -> None:
        pass


def _progress_bar(name: str, total: int, initial: int, progress: bool | Literal["force"]):
    if progress is False:
        return _NoBar()
    from tqdm import tqdm

    # disable=None: tqdm turns itself off when stderr is not a terminal.
    return tqdm(total=total, initial=initial, desc=name, unit="trial", file=sys.stderr,
                disable=False if progress == "force" else None, smoothing=0.1)
