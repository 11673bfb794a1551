"""The accuracy table of docs/arm_formulation.md: the 27 corners of the spring range against
the closed form, for given sub-step criteria.

    PYTHONPATH=. python benchmarks/arm_accuracy.py [theta] [theta_c]

theta: ω·h per sub-step, theta_c: (c/m)·h per sub-step (defaults: the model's, 0.1 and 0.1;
a large value such as 100 means no sub-steps at 1 ms).
"""

from __future__ import annotations

import math
import sys
import time

import arq_bench.physics.arm as arm
from tests.physics.test_arm import F0, analytic_peak_and_return, simulate_hit


def main() -> None:
    if len(sys.argv) > 1:
        arm.THETA = float(sys.argv[1])
    if len(sys.argv) > 2:
        arm.THETA_C = float(sys.argv[2])
    print(f"theta = {arm.THETA}, theta_c = {arm.THETA_C}, F0 = {F0} N, hit at 2 m/s, dt = 1 ms")
    print("| k N/m | c N·s/m | m kg | n | peak mm | peak err % | return ms | return err % "
          "| wall ms |")
    print("|---|---|---|---|---|---|---|---|---|")
    worst = [0.0, 0.0]
    for k in (300.0, 2000.0, 50000.0):
        for c in (0.0, 20.0, 300.0):
            for m in (0.02, 0.1, 0.2):
                peak, t_ret = analytic_peak_and_return(k, c, m, F0)
                t0 = time.perf_counter()
                p, t_back, *_ = simulate_hit(k, c, m, F0)
                wall = time.perf_counter() - t0
                n = max(1, math.ceil(1e-3 * max(math.sqrt(k / m) / arm.THETA,
                                                c / m / arm.THETA_C)))
                ep = p / peak - 1
                et = t_back / t_ret - 1 if t_back else float("nan")
                worst = [max(worst[0], abs(ep)), max(worst[1], abs(et))]
                print(f"| {k:g} | {c:g} | {m:g} | {n} | {peak * 1e3:.4f} | {ep * 100:+.2f} "
                      f"| {t_ret * 1e3:.3f} | {et * 100:+.2f} | {wall * 1e3:.0f} |")
    print(f"worst: peak {worst[0] * 100:.2f} %, return {worst[1] * 100:.2f} %")


if __name__ == "__main__":
    main()
