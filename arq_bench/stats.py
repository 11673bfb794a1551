"""The statistics of success rates and figures, in one place: what campaigns' results are judged
with by the validation report (:mod:`arq_bench.report`) and the studies (:mod:`arq_bench.studies`).

* :func:`wilson_interval`: the 95 % Wilson score interval of k successes in n trials (scipy's);
* :func:`wilson_bounds`: the same interval in closed form for a rate held over n trials (n need
  not be whole), :data:`Z95` its normal quantile;
* :func:`rate_difference`: Newcombe's hybrid score interval of the difference of two rates;
* :func:`mean_difference`: Welch's interval of the difference of two figures' means.

A leaf module: it imports nothing of arq_bench.
"""

from __future__ import annotations

import math


def wilson_interval(k: int, n: int) -> tuple[float, float]:
    """95 % Wilson score interval of a success rate k/n (scipy's binomial test); (0, 1) for no trials."""
    if n == 0:
        return (0.0, 1.0)
    from scipy.stats import binomtest

    ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    return (float(ci.low), float(ci.high))


Z95 = 1.959963984540054
"""The normal quantile of a two-sided 95 % interval (what scipy's Wilson interval uses)."""


def wilson_bounds(rate: float, n: float) -> tuple[float, float]:
    """The 95 % Wilson score interval of an observed rate over n trials (n need not be whole:
    the rate held over more trials)."""
    z2 = Z95 * Z95
    centre = (rate + z2 / (2 * n)) / (1 + z2 / n)
    half = Z95 / (1 + z2 / n) * math.sqrt(rate * (1 - rate) / n + z2 / (4 * n * n))
    return max(0.0, centre - half), min(1.0, centre + half)


def rate_difference(k1: int, n1: int, k2: int, n2: int) -> tuple[float, float, float] | None:
    """The difference of two success rates k1/n1 - k2/n2 and its 95 % interval: Newcombe's
    hybrid score interval (his method 10), from the two rates' Wilson intervals; None without
    trials on either side."""
    if not n1 or not n2:
        return None
    p1, p2 = k1 / n1, k2 / n2
    (l1, u1), (l2, u2) = wilson_interval(k1, n1), wilson_interval(k2, n2)
    d = p1 - p2
    return d, d - math.sqrt((p1 - l1) ** 2 + (u2 - p2) ** 2), d + math.sqrt((u1 - p1) ** 2 + (p2 - l2) ** 2)


def mean_difference(a: dict | None, b: dict | None) -> dict | None:
    """The difference of two figures' means (``_stats`` dicts: mean, population sd, n) and, when
    both have at least two trials, its 95 % Welch interval; None when either is missing."""
    if not a or not b:
        return None
    d = a["mean"] - b["mean"]
    if a["n"] < 2 or b["n"] < 2:
        return {"difference": d, "ci95": None}
    va, vb = (s["sd"] ** 2 * s["n"] / (s["n"] - 1) / s["n"] for s in (a, b))  # squared standard errors
    se = math.sqrt(va + vb)
    if se == 0.0:
        return {"difference": d, "ci95": [d, d]}
    from scipy.stats import t

    dof = se ** 4 / (va ** 2 / (a["n"] - 1) + vb ** 2 / (b["n"] - 1))
    half = float(t.ppf(0.975, dof)) * se
    return {"difference": d, "ci95": [d - half, d + half]}
