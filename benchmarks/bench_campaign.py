"""Campaign throughput (trials/s) with 1 and 2 local workers, and the speed-up of the pool.

Run: ``PYTHONPATH=. python benchmarks/bench_campaign.py [--trial module:function] [--n 8]``.

The default trial is a CPU-bound pure-Python loop of about 0.2 s
(``arq_bench.campaign._testing:cpu_trial``); point ``--trial`` at the real trial function to
measure a real rig. Each worker count runs the same seeded campaign into a fresh temporary
database, so the figures include everything a user waits for: pool start-up, pickling, and the
per-trial SQLite commit. ``workers=1`` runs in-process (no pool), the honest single-core
baseline. Target: 2 workers at least 1.8x the throughput of 1.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from arq_bench.campaign import ResultStore, run_campaign, seeded_trials  # noqa: E402
from arq_bench.errors import ArqError  # noqa: E402


def load_trial_fn(spec: str):
    module, _, name = spec.partition(":")
    if not name:
        raise ArqError(f"--trial {spec!r}: expected module:function")
    try:
        return getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as exc:
        raise ArqError(f"--trial {spec!r}: {exc}") from None


def measure(trial_fn, n: int, workers: int, params: dict) -> tuple[float, float]:
    """(wall_s, trials/s) of an n-trial campaign with ``workers`` local workers."""
    trials = seeded_trials(0, n, lambda i, rng: dict(params))
    with tempfile.TemporaryDirectory() as tmp, ResultStore(Path(tmp) / "bench.sqlite") as store:
        t0 = time.perf_counter()
        summary = run_campaign("bench", trials, trial_fn, store, workers=workers, progress=False)
        wall = time.perf_counter() - t0
    if summary.ran != n:
        raise ArqError(f"only {summary.ran} of {n} trials ran")
    return wall, n / wall


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--trial", default="arq_bench.campaign._testing:cpu_trial", help="module:function")
    parser.add_argument("--n", type=int, default=8, help="trials per campaign")
    parser.add_argument("--workers", default="1,2", help="comma-separated worker counts")
    parser.add_argument("--params", default="{}", help="JSON params given to every trial")
    parser.add_argument("--repeat", type=int, default=2, help="campaigns per worker count; the best is kept")
    args = parser.parse_args(argv)
    try:
        trial_fn = load_trial_fn(args.trial)
        counts = [int(w) for w in args.workers.split(",")]
        params = json.loads(args.params)
        print(f"{args.trial}: {args.n} trials per campaign, best of {args.repeat}")
        rates = {}
        for w in counts:
            wall, rate = min((measure(trial_fn, args.n, w, params) for _ in range(args.repeat)),
                             key=lambda r: r[0])
            rates[w] = rate
            print(f"  {w} worker{'s' if w > 1 else ' '}: {wall:6.2f} s  {rate:6.2f} trials/s")
        if 1 in rates:
            for w in counts:
                if w != 1:
                    print(f"  speed-up {w} vs 1 worker: {rates[w] / rates[1]:.2f}x")
    except ArqError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
