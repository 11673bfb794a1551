"""What a robot drawn under ``--uncertain`` costs before it flies, against a design spec's load.

Run: ``PYTHONPATH=. python benchmarks/bench_draws.py [--robots 20]``. Prints, timed in the same run:

* **drawn robot**: ``Draw(...).arm_specs`` of the packaged paper ARQ for seeds 1 ... N (per-arm
  draws): the drawn robot and each of its four arms loaded as a spec and checked as a robot as
  built. A campaign under uncertainty does this once per trial in the campaign process (every
  drawn robot must fit together before any trial runs) and once more in the worker that flies it.
* **design spec** (the baseline): one ``load_spec`` of the same file with a new override each time
  (no cache), checked as a design (the Hall chain's full figures, its rest-reading margin included).
* **Hall check**: per arm, the as-built check (``hall_fit_problem``: saturation and the threshold's
  compression) against the design figures it used to compute (``hall_figures``), on the same chain.

Against an older package: copy this file into that tree's ``benchmarks/`` and run it there (it puts
its own tree first on the path); before ``32c60a2`` it prints the first two figures only.

Measured 2026-12-24 (2 cores, load average about 1; best of three rounds of 20 robots; two runs each):
a drawn robot 105-116 ms at ``e29d4bd`` (each of its five specs computed the Hall chain's full design
figures, the cage's quadrature nodes and the inputs' patterns again), 44-49 ms at ``32c60a2`` and 46-50
since its sweep calls the one field formula again instead of a written-out copy; a design spec's load 23 ms
before, 12 after; the Hall check of one arm 2.6-3.1 ms as built against 7.0-7.4 ms for the figures.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from arq_bench.parts import hall  # noqa: E402
from arq_bench.spec import load_spec  # noqa: E402
from arq_bench.uncertainty import Draw, drawn_robot  # noqa: E402
from arq_bench.workspace import packaged  # noqa: E402


def best(fn, rounds: int = 3) -> float:
    """The least wall time of ``fn(round)`` over the rounds (each round is given its own inputs:
    the loader and the Hall chain keep what they computed per input)."""
    times = []
    for r in range(rounds):
        t0 = time.perf_counter()
        fn(r)
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--robots", type=int, default=20, help="drawn robots (and design loads) per round")
    args = ap.parse_args()
    n = args.robots
    path = packaged().default_spec
    spec = load_spec(path)
    values, arms = drawn_robot(spec, 0, False)
    _ = Draw(spec, values, {}, arms).arm_specs  # (first-use costs)

    def drawn_robots(r):
        for seed in range(1 + r * n, 1 + (r + 1) * n):
            values, arms = drawn_robot(spec, seed, False)
            _ = Draw(spec, values, {}, arms).arm_specs

    drawn = best(drawn_robots) / n
    design = best(lambda r: [load_spec(path, {"hall.sensitivity_v_per_t": 13.0 * (1 + 1e-9 * (r * n + i + 1))})
                             for i in range(n)]) / n
    print(f"drawn robot (the paper ARQ, per-arm draws: five specs loaded and checked as built): {drawn * 1e3:.1f} ms")
    print(f"design spec (one load, a new Hall sensitivity each time, checked as a design; the baseline): "
          f"{design * 1e3:.1f} ms (a drawn robot is {drawn / design:.1f} of them)")
    if not hasattr(hall, "hall_fit_problem"):  # (run against a package from before 32c60a2)
        print("Hall check as built: not in this version (each arm computed the design figures)")
        return
    chains = [hall.HallChainDesign.of_spec(load_spec(path, {"hall.sensitivity_v_per_t": 13.0 * (1 + 1e-3 * k)}))
              for k in range(-10, 11)]
    angles, threshold = spec.geometry.arm_angles_deg, spec.detection.threshold
    cap = math.sqrt(spec.rotors.pwm_cap_fraction)
    fit = best(lambda r: [hall.hall_fit_problem.__wrapped__(c, threshold) for c in chains]) / len(chains)
    figures = best(lambda r: [hall.hall_figures.__wrapped__(c, angles, threshold, cap) for c in chains]) / len(chains)
    print(f"Hall check of one arm as built: {fit * 1e3:.2f} ms; the design figures of the same chain: "
          f"{figures * 1e3:.2f} ms ({figures / fit:.1f} x)")


if __name__ == "__main__":
    main()
