"""How far a recommended spring may be off before a constraint fails, and the spring that holds
every constraint over the spring's tolerance.

A spring bought from a catalogue is its nominal rate and damping within a tolerance (the spec's
``springs.stiffness_n_m`` and ``springs.damping_n_s_m``: the tolerance written there, else its
source's default, :mod:`arq_bench.spec.tolerance`). The nominal search of
:func:`~arq_bench.springs.design.recommend` puts the spring on its constraints (the stroke, the
damping ratio, the detection: each at +0 %), so any spring off its nominal values fails one.
Here:

* :func:`robustness`: for one spring, how far its stiffness and its damping can each move, down
  and up, the other held, before any constraint fails (and which one), and every combination of
  the two at their tolerance ends (the *box*: its four corners and four edge middles) with the
  worst constraint there;
* :func:`recommend_robust`: the nominal search again, with every constraint checked over the box
  instead of at the nominal spring: the damping-ratio band narrowed by what the tolerances do to
  ``zeta = c / (2 sqrt(k mu))``, the softest spring whose *worst* box point keeps to the stroke,
  the largest preload that every box point still detects with. Among the springs whose whole box
  is feasible, the lowest nominal peak deceleration. When there is none, said so: the spring that
  holds over the largest share of the tolerance (the same search over a smaller box), with its
  margins against the whole tolerance.

(The constraints themselves are :func:`~arq_bench.springs.design.evaluate`'s; this module only
searches and reports.)
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field, replace

import numpy as np

from .design import (
    BISECTION_STEPS,
    K_RANGE_N_M,
    PRELOAD_FRACTIONS,
    ZETA_GRID,
    Recommendation,
    SizingRequest,
    Spring,
    _reads,
    chain_of,
    damping_for,
    evaluate,
    free_flight_load,
    recommend,
    settle_preload,
)
from .model import impact_response

MOVE_LIMIT_REL = (0.95, 4.0)
"""How far :func:`robustness` looks: down to 5 % of the nominal value, up to 5 times it."""
MOVE_STEPS = 24
"""Bisection steps of a move (on ``log`` of the factor: 1e-6 of it)."""


@dataclass(frozen=True)
class SpringTolerance:
    """The relative tolerance (±) of the spring's stiffness and damping, and where each comes from."""

    stiffness_rel: float
    damping_rel: float
    stiffness_from: str = ""
    damping_from: str = ""

    def as_dict(self) -> dict:
        return {"stiffness_rel": self.stiffness_rel, "damping_rel": self.damping_rel,
                "stiffness_from": self.stiffness_from, "damping_from": self.damping_from}


def spring_tolerance(spec) -> SpringTolerance:
    """The tolerance the spec gives its spring's stiffness and damping (written, else its source's
    default; a number the spec makes exact: 0)."""
    from ..uncertainty import uncertain_numbers

    found = {u.field: u for u in uncertain_numbers(spec)}
    out = {}
    for key in ("stiffness_n_m", "damping_n_s_m"):
        u = found.get(f"springs.{key}")
        if u is None:
            out[key] = (0.0, "exact in the spec")
            continue
        t = u.tolerance
        rel = t.relative if t.relative is not None else (t.half_width(u.value) / abs(u.value) if u.value else 0.0)
        how = (f"the default of its source ({u.source})" if t.default else "written in the spec")
        out[key] = (float(rel), f"springs.{key}: {how}")
    return SpringTolerance(out["stiffness_n_m"][0], out["damping_n_s_m"][0], out["stiffness_n_m"][1],
                           out["damping_n_s_m"][1])


def box(spring: Spring, tol: SpringTolerance) -> list[tuple[int, int, Spring]]:
    """The springs of the tolerance box: ``(a, b, spring)`` with stiffness ``k (1 + a tk)`` and
    damping ``c (1 + b tc)``, ``a, b`` in -1, 0, 1 (the nominal spring first)."""
    out = []
    for a in (0, -1, 1):
        for b in (0, -1, 1):
            out.append((a, b, replace(spring, stiffness_n_m=spring.stiffness_n_m * (1 + a * tol.stiffness_rel),
                                      damping_n_s_m=spring.damping_n_s_m * (1 + b * tol.damping_rel))))
    return out


def _first_failure(req: SizingRequest, spring: Spring) -> str | None:
    d = evaluate(req, spring, analyse=False)
    bad = d.violated
    return min(bad, key=lambda c: c.margin).name if bad else None


def _move(req: SizingRequest, spring: Spring, which: str, sign: int) -> dict:
    """How far (relative) ``which`` (``stiffness_n_m`` or ``damping_n_s_m``) moves in direction
    ``sign`` before a constraint fails; ``None``: not within :data:`MOVE_LIMIT_REL`."""
    nominal = getattr(spring, which)

    def at(rel):
        return replace(spring, **{which: nominal * (1 + sign * rel)})

    if _first_failure(req, spring) is not None:
        return {"rel": 0.0, "fails": _first_failure(req, spring)}
    far = MOVE_LIMIT_REL[0] if sign < 0 else MOVE_LIMIT_REL[1]
    if _first_failure(req, at(far)) is None:
        return {"rel": None, "fails": None}
    lo, hi = 0.0, far
    for _ in range(MOVE_STEPS):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _first_failure(req, at(mid)) is None else (lo, mid)
    return {"rel": lo, "fails": _first_failure(req, at(hi))}


@dataclass
class Robustness:
    """What :func:`robustness` found for one spring."""

    spring: Spring
    tolerance: SpringTolerance
    moves: dict
    """``{"stiffness_n_m": {"down": {"rel", "fails"}, "up": {...}}, "damping_n_s_m": {...}}``: the
    share each may move, the other held, before the constraint ``fails`` fails (``rel`` None:
    none fails within :data:`MOVE_LIMIT_REL`)."""
    points: list = field(default_factory=list)
    """Each box point: stiffness and damping, feasible, its worst constraint and that margin."""

    @property
    def holds(self) -> bool:
        """Every constraint met at every point of the tolerance box."""
        return all(p["feasible"] for p in self.points)

    @property
    def worst(self) -> dict:
        """The box point with the smallest constraint margin."""
        return min(self.points, key=lambda p: p["margin"])

    def as_dict(self) -> dict:
        return {"spring": self.spring.__dict__, "tolerance": self.tolerance.as_dict(), "holds": self.holds,
                "moves": self.moves, "box": self.points, "worst": self.worst}


def robustness(req: SizingRequest, spring: Spring, tol: SpringTolerance) -> Robustness:
    """How far ``spring`` may be off before a constraint fails (see the module docstring)."""
    moves = {w: {"down": _move(req, spring, w, -1), "up": _move(req, spring, w, 1)}
             for w in ("stiffness_n_m", "damping_n_s_m")}
    points = []
    for a, b, sp in box(spring, tol):
        d = evaluate(req, sp, analyse=False)
        worst = min(d.constraints, key=lambda c: c.margin)
        points.append({"stiffness_step": a, "damping_step": b, "stiffness_n_m": sp.stiffness_n_m,
                       "damping_n_s_m": sp.damping_n_s_m, "feasible": d.feasible, "worst": worst.name,
                       "margin": worst.margin, "violated": [c.name for c in d.violated]})
    return Robustness(spring, tol, moves, points)


def _box_feasible(req: SizingRequest, spring: Spring, tol: SpringTolerance) -> bool:
    return all(evaluate(req, sp, analyse=False).feasible for _, _, sp in box(spring, tol))


def _zeta_factors(tol: SpringTolerance) -> tuple[float, float]:
    """The least and the largest factor the tolerances put on ``zeta = c / (2 sqrt(k mu))``."""
    tk, tc = tol.stiffness_rel, tol.damping_rel
    return (1 - tc) / math.sqrt(1 + tk), (1 + tc) / math.sqrt(max(1 - tk, 1e-12))


def _corners(spring: Spring, tol: SpringTolerance) -> list[Spring]:
    return [sp for a, b, sp in box(spring, tol) if a and b]


def _robust_stroke_limited(req: SizingRequest, zeta: float, preload_of, tol: SpringTolerance) -> Spring:
    """The softest spring of damping ratio ``zeta`` whose every box corner keeps to the stroke margin."""
    target = (1 - req.stroke_margin) * req.stroke_m * req.cos_alpha

    def spring(k):
        return Spring(k, damping_for(req, k, zeta), preload_of(k))

    def too_soft(k):
        return any(impact_response(chain_of(req, sp), req.speed_m_s).peak_compression_m > target
                   for sp in _corners(spring(k), tol))

    lo, hi = math.log(K_RANGE_N_M[0]), math.log(K_RANGE_N_M[1])
    if not too_soft(math.exp(hi)):
        for _ in range(BISECTION_STEPS):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if too_soft(math.exp(mid)) else (lo, mid)
    return spring(math.exp(hi))


def _robust_detection_limited(req: SizingRequest, zeta: float, f0_min: float, start: Spring,
                              tol: SpringTolerance) -> Spring | None:
    """As :func:`~arq_bench.springs.design._detection_limited`, with the slowest collision detected
    at every box corner."""
    need = req.detection_safety * req.detection_threshold

    def detects(sp: Spring, f0: float) -> bool:  # (the nominal search's own reading of the detection)
        return all(_reads(req, c, req.detect_from_m_s, need) for c in _corners(replace(sp, preload_n=f0), tol))

    return settle_preload(f0_min, start, detects,
                          ceiling=lambda sp: req.max_preload_share * sp.stiffness_n_m * (1 - tol.stiffness_rel)
                          * req.stroke_m,
                          relimit=lambda f0: _robust_stroke_limited(req, zeta, lambda k: f0, tol))


@dataclass
class RobustRecommendation:
    """:func:`recommend_robust`'s answer: the recommendation, whether it holds over the tolerance,
    its robustness, and the nominal one beside it."""

    recommendation: Recommendation
    robust: bool
    """The recommended spring keeps every constraint over the tolerance box."""
    robustness: Robustness
    nominal: Recommendation
    why: str = ""
    """When ``robust`` is False: why no spring holds over the tolerance."""
    held_share: float = 1.0
    """The share of the tolerance (both ends alike) the recommended spring holds over: 1 when
    ``robust``; when not, the largest the search found (0: none, the nominal recommendation)."""

    def as_dict(self) -> dict:
        return {"robust": self.robust, "held_share_of_tolerance": self.held_share,
                "robustness": self.robustness.as_dict(), "why_not_robust": self.why or None,
                "nominal_spring": self.nominal.design.spring.__dict__, "nominal_feasible": self.nominal.feasible}


def _box_worst(req: SizingRequest, spring: Spring, tol: SpringTolerance) -> float:
    """The smallest constraint margin over the tolerance box (negative: something fails there)."""
    return min(min(c.margin for c in evaluate(req, sp, analyse=False).constraints) for _, _, sp in box(spring, tol))


def _held(req: SizingRequest, tol: SpringTolerance) -> tuple[list[Spring], int]:
    """The springs of the robust search that keep every constraint over the box of ``tol``, and
    how many it tried."""
    lo, hi = req.zeta_band
    fmin, fmax = _zeta_factors(tol)
    zlo, zhi = lo / fmin, hi / fmax
    found: list = []
    if zlo <= zhi:
        f0_min = req.preload_safety * free_flight_load(req)["total_n"]
        zetas = np.linspace(zlo, zhi, ZETA_GRID) if zhi > zlo else np.array([zlo])
        shares = [f * req.max_preload_share / max(PRELOAD_FRACTIONS) for f in PRELOAD_FRACTIONS]
        for z in map(float, zetas):
            for share in shares:
                sp = _robust_stroke_limited(req, z, lambda k, s=share: max(f0_min, s * k * req.stroke_m), tol)
                found.append(sp)
                if share == 0.0:
                    lim = _robust_detection_limited(req, z, f0_min, sp, tol)
                    if lim is not None:
                        found.append(lim)
    return [sp for sp in found if _box_feasible(req, sp, tol)], len(found)


def _gentlest(req: SizingRequest, springs: list[Spring]) -> Spring:
    return min(springs, key=lambda sp: evaluate(req, sp, analyse=False).response.peak_deceleration_m_s2)


SHARE_STEPS = 5
"""Bisection steps on the share of the tolerance a spring can hold over, when none holds over all
of it (to 1/32 of it)."""


# Keyed by the request's and the tolerance's numbers: the same sizing is not searched twice.
@functools.lru_cache(maxsize=32)
def recommend_robust(req: SizingRequest, tol: SpringTolerance, suggest: bool = True) -> RobustRecommendation:
    """The spring that keeps every constraint over the spring's tolerance (module docstring).

    When none does (``robust`` False, with the reason): the spring that holds over the largest share
    of the tolerance (both ends scaled alike, by bisection, :data:`SHARE_STEPS`), its robustness
    reported against the whole tolerance; the nominal recommendation when not even a small share
    can be held (or the nominal search finds no spring)."""
    nominal = recommend(req, suggest=suggest)
    held, tried = _held(req, tol)
    if held:
        best = _gentlest(req, held)
        rec = Recommendation(req, evaluate(req, best), True, free_flight_load(req), nominal.candidates + tried)
        return RobustRecommendation(rec, True, robustness(req, best, tol), nominal)
    lo, hi = req.zeta_band
    fmin, fmax = _zeta_factors(tol)
    why = (f"the damping-ratio band {lo:g}-{hi:g} is narrower than the tolerances spread zeta (x{fmin:.2f} to "
           f"x{fmax:.2f} of its nominal value)" if lo / fmin > hi / fmax else
           "no spring of the search keeps every constraint at every point of the tolerance box")
    best, share = None, 0.0
    if nominal.feasible:
        a, b = 0.0, 1.0
        for _ in range(SHARE_STEPS):
            mid = 0.5 * (a + b)
            part = SpringTolerance(tol.stiffness_rel * mid, tol.damping_rel * mid)
            ok, n = _held(req, part)
            tried += n
            if ok:
                a, best, share = mid, _gentlest(req, ok), mid
            else:
                b = mid
    if best is None:
        return RobustRecommendation(nominal, False, robustness(req, nominal.design.spring, tol), nominal, why, 0.0)
    why += (f"; the recommended spring holds over {share * 100:.0f} % of it (stiffness "
            f"±{tol.stiffness_rel * share * 100:.1f} %, damping ±{tol.damping_rel * share * 100:.1f} %)")
    rec = Recommendation(req, evaluate(req, best), True, free_flight_load(req), nominal.candidates + tried)
    return RobustRecommendation(rec, False, robustness(req, best, tol), nominal, why, share)
