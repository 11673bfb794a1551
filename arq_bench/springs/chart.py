"""The design chart: where in (stiffness, damping) a spring meets every constraint, at one preload.

:func:`design_grid` evaluates the impact model over a log-spaced grid of stiffness and
damping (the recommended preload held, but never below the free-flight minimum) and returns
the peak deceleration, the return time and the constraints each point violates;
:func:`plot_chart` draws it: feasible region shaded, contours of peak deceleration and
return time, the recommended point marked.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ArqError
from ..spec.schema import GRAVITY_M_S2
from .design import Recommendation, Spring, evaluate


@dataclass
class DesignGrid:
    stiffness_n_m: np.ndarray
    damping_n_s_m: np.ndarray
    preload_n: float
    peak_deceleration_m_s2: np.ndarray  # (damping, stiffness)
    return_time_s: np.ndarray
    feasible: np.ndarray
    violated: list  # per point, names

    def as_dict(self) -> dict:
        return {"stiffness_n_m": self.stiffness_n_m.tolist(), "damping_n_s_m": self.damping_n_s_m.tolist(),
                "preload_n": self.preload_n, "peak_deceleration_m_s2": self.peak_deceleration_m_s2.tolist(),
                "return_time_s": np.where(np.isfinite(self.return_time_s), self.return_time_s, -1).tolist(),
                "feasible": self.feasible.tolist(), "violated": self.violated}


def design_grid(rec: Recommendation, n: int = 19, span: float = 4.0) -> DesignGrid:
    """Evaluate a ``n x n`` grid around the recommended spring (``1/span`` to ``span`` times each of k and c).

    With ``n`` odd the recommended spring is the centre point of the grid."""
    if n < 3:
        raise ArqError(f"springs chart: --n = {n}: need at least 3 points per axis")
    req, sp = rec.request, rec.design.spring
    ks = np.geomspace(sp.stiffness_n_m / span, sp.stiffness_n_m * span, n)
    cs = np.geomspace(max(sp.damping_n_s_m, 1e-3) / span, max(sp.damping_n_s_m, 1e-3) * span, n)
    acc = np.zeros((n, n))
    ret = np.zeros((n, n))
    feas = np.zeros((n, n), dtype=bool)
    viol = []
    for i, c in enumerate(cs):
        row = []
        for j, k in enumerate(ks):
            d = evaluate(req, Spring(float(k), float(c), sp.preload_n), analyse=False)
            acc[i, j] = d.response.peak_deceleration_m_s2
            ret[i, j] = d.response.return_time_s if d.response.return_time_s is not None else np.inf
            feas[i, j] = d.feasible
            row.append([v.name for v in d.violated])
        viol.append(row)
    return DesignGrid(ks, cs, sp.preload_n, acc, ret, feas, viol)


def plot_chart(rec: Recommendation, grid: DesignGrid, out: str | Path, tolerance=None) -> Path:
    """Draw the chart to a PNG and return its path (``tolerance``: a
    :class:`~arq_bench.springs.robust.SpringTolerance`, drawn as the box around the recommended
    spring that a spring of that tolerance may fall in)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    k, c = np.meshgrid(grid.stiffness_n_m / 1e3, grid.damping_n_s_m)
    fig, axes = plt.subplots(1, 2, figsize=(12, 5), constrained_layout=True)
    sp = rec.design.spring
    for ax, field, label in ((axes[0], grid.peak_deceleration_m_s2 / GRAVITY_M_S2, "peak body deceleration (g)"),
                             (axes[1], np.where(np.isfinite(grid.return_time_s), grid.return_time_s * 1e3, np.nan),
                              "arm return time (ms)")):
        ax.contourf(k, c, grid.feasible.astype(float), levels=[0.5, 1.5], colors=["#cfe8cf"])
        cs = ax.contour(k, c, field, levels=10, cmap="viridis")
        ax.clabel(cs, fontsize=7, fmt="%.0f")
        ax.contour(k, c, grid.feasible.astype(float), levels=[0.5], colors="green", linewidths=1.5)
        ax.plot(sp.stiffness_n_m / 1e3, sp.damping_n_s_m, "r*", ms=14, label="recommended")
        if tolerance is not None:
            k0, c0 = sp.stiffness_n_m / 1e3, sp.damping_n_s_m
            tk, tc = tolerance.stiffness_rel, tolerance.damping_rel
            ax.plot([k0 * (1 - tk), k0 * (1 + tk), k0 * (1 + tk), k0 * (1 - tk), k0 * (1 - tk)],
                    [c0 * (1 - tc), c0 * (1 - tc), c0 * (1 + tc), c0 * (1 + tc), c0 * (1 - tc)], "r--", lw=1,
                    label=f"its tolerance (±{tk * 100:g} %, ±{tc * 100:g} %)")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("stiffness (kN/m)")
        ax.set_ylabel("damping (N s/m)")
        ax.set_title(f"{label}; shaded: feasible (preload {grid.preload_n:.1f} N)", fontsize=9)
        ax.legend(loc="upper left", fontsize=8)
    req = rec.request
    fig.suptitle(f"spring design chart: {req.vehicle_mass_kg:.3f} kg at {req.speed_m_s:.2f} m/s, "
                 f"{req.contact.replace('_', ' ')}, stroke {req.stroke_m * 1e3:.1f} mm, "
                 f"cage {req.cage_stiffness_n_m / 1e3:.1f} kN/m")
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
