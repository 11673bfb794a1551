"""Identifying the absorber (and the cage) from a measured contact.

Two kinds of measurement:

* the figures of a wall test (speed, time to full stop, peak intensity): the **series
  estimate** (:func:`series_estimate`) stops the whole vehicle in a quarter period of the
  absorber and cage in series, ``k_eff = M (pi / (2 t))^2``, peak force ``v sqrt(k_eff M)``;
  the absorber reaching ``intensity x stroke`` under that force (less its preload) gives
  ``k_s``, and the cage is what is left in series, ``1/k_c = 1/k_eff - 1/k_s``. This is the
  one implementation (``arq_bench.rigs.calibration`` imports it). :func:`identify_from_figures`
  then refines ``(k_s, k_c)`` so that the piecewise-linear model (sliding mass, preload
  phase) reproduces the two figures exactly (``scipy.optimize.least_squares``);
* a logged compression trace ``q(t)`` at a known speed: :func:`fit_trace` fits ``(k, c)``
  by least squares of the model's compression against the trace.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from ..errors import ArqError
from .model import ImpactChain, impact_response


def series_estimate(mass_kg: float, speed: float, stop_s: float, intensity: float, stroke_m: float,
                    preload_n: float) -> dict:
    """The linear series-spring estimate of absorber and cage from a wall test's figures.

    Parameters
    ----------
    mass_kg : vehicle mass
    speed : impact speed (m/s)
    stop_s : time from contact to full stop (s)
    intensity : peak compression as a share of the stroke
    stroke_m, preload_n : the absorber's travel and preload

    Returns
    -------
    dict with ``k_eff``, ``peak_force``, ``k_spring``, ``k_cage`` (N/m, N)

    Examples
    --------
    >>> round(series_estimate(1.419, 2.58, 0.032, 0.97, 0.012, 4.0)["k_spring"])
    15119
    """
    k_eff = mass_kg * (math.pi / (2 * stop_s)) ** 2
    force = speed * math.sqrt(k_eff * mass_kg)
    k_s = (force - preload_n) / (intensity * stroke_m)
    if 1.0 / k_eff - 1.0 / k_s <= 0:
        raise ArqError(f"springs identify: intensity {intensity:g} at {speed:g} m/s and a {stop_s * 1e3:g} ms stop "
                       "need an absorber softer than the whole chain: no cage compliance fits")
    k_c = 1.0 / (1.0 / k_eff - 1.0 / k_s)
    return {"k_eff": k_eff, "peak_force": force, "k_spring": k_s, "k_cage": k_c}


@dataclass
class Identification:
    """Absorber (and cage) stiffness identified from a wall test's figures."""

    figures: dict
    series: dict
    model: dict
    spec_value: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return {"figures": self.figures, "series_estimate": self.series, "model_fit": self.model,
                "spec": self.spec_value}


def identify_from_figures(speed_m_s: float | None = None, full_stop_s: float | None = None,
                          intensity: float | None = None, spec=None, refine: bool = True) -> Identification:
    """Absorber and cage stiffness from (speed, full stop time, intensity) of a one-arm wall test.

    Defaults: the paper's figures, from ``testbench/wall_one_arm.toml`` ``[paper]``, and the
    default spec (mass, sliding mass, stroke, preload, damping). With ``refine`` the series
    estimate is the start of a least-squares fit of ``(k_s, k_c)`` in which the
    piecewise-linear model itself reproduces the time to full stop and the intensity.
    """
    from ..model.assembly import build_assembly, vehicle_mass_properties
    from ..rigs.scenario import load_scenario
    from ..spec import load_spec

    paper = load_scenario("wall_one_arm").paper
    v = speed_m_s if speed_m_s is not None else paper.speed_m_s
    t_stop = full_stop_s if full_stop_s is not None else paper.full_stop_s
    c_b = intensity if intensity is not None else paper.intensity
    for name, val in (("speed_m_s", v), ("full_stop_s", t_stop), ("intensity", c_b)):
        if not val > 0:
            raise ArqError(f"springs identify: {name} = {val!r}: must be positive")
    if c_b > 1:
        raise ArqError(f"springs identify: intensity = {c_b!r}: above 1 means the hard stop was reached; "
                       "the absorber cannot be identified from it")
    spec = spec or load_spec()
    mass = vehicle_mass_properties(spec).mass
    m_arm = build_assembly(spec).link("arm_1").mass.mass
    stroke, f0, c = spec.geometry.stroke_m, spec.springs.preload_n, spec.springs.damping_n_s_m
    series = series_estimate(mass, v, t_stop, c_b, stroke, f0)
    figures = {"speed_m_s": v, "full_stop_s": t_stop, "intensity": c_b, "vehicle_mass_kg": mass,
               "sliding_mass_kg": m_arm, "stroke_m": stroke, "preload_n": f0, "damping_n_s_m": c}
    model: dict = {}
    if refine:
        def predict(p):
            ks, kc = np.exp(p)
            r = impact_response(ImpactChain(mass - m_arm, m_arm, ks, c, f0, kc, stroke), v)
            return r

        def resid(p):
            r = predict(p)
            stop = r.full_stop_s if r.full_stop_s is not None else 10 * t_stop
            return [stop / t_stop - 1, min(r.peak_compression_m / stroke, 1.0) / c_b - 1]

        sol = least_squares(resid, np.log([series["k_spring"], series["k_cage"]]), diff_step=1e-4, xtol=1e-10)
        r = predict(sol.x)
        model = {"k_spring": float(np.exp(sol.x[0])), "k_cage": float(np.exp(sol.x[1])),
                 "full_stop_s": r.full_stop_s, "intensity": r.peak_compression_m / stroke,
                 "residual": float(np.max(np.abs(sol.fun)))}
    prov = spec.provenance.get("springs.stiffness_n_m")
    spec_value = {"path": spec.source_path, "stiffness_n_m": spec.springs.stiffness_n_m,
                  "source": prov.source if prov else "", "note": prov.note if prov else "",
                  "cage_contact_stiffness_per_point_n_m": spec.contact.stiffness_n_m}
    return Identification(figures, series, model, spec_value)


FIELDS = {"k": "stiffness_n_m", "c": "damping_n_s_m", "k_c": "cage_stiffness_n_m", "c_c": "cage_damping_n_s_m"}


@dataclass
class TraceFit:
    """Parameters of the chain fitted to a compression trace (``values``: chain field -> value)."""

    values: dict
    rms_residual_m: float
    samples: int
    cost: float

    @property
    def stiffness_n_m(self) -> float:
        return self.values["stiffness_n_m"]

    @property
    def damping_n_s_m(self) -> float:
        return self.values["damping_n_s_m"]

    def as_dict(self) -> dict:
        return {**self.values, "rms_residual_m": self.rms_residual_m, "samples": self.samples, "cost": self.cost}


def fit_trace(t_s, q_m, speed_m_s: float, chain: ImpactChain, params: tuple[str, ...] = ("k", "c"),
              guess: dict | None = None) -> TraceFit:
    """Fit chain parameters (default the absorber's stiffness and damping) to a compression trace.

    Parameters
    ----------
    t_s, q_m : times from first contact (s) and compressions (m) of the arm
    speed_m_s : impact speed
    chain : the impact chain; what is not fitted is taken as known, what is fitted starts
        from its value here (or from ``guess``)
    params : which of ``k``, ``c`` (absorber), ``k_c``, ``c_c`` (cage) to fit

    Returns
    -------
    TraceFit

    The residual is the model's compression (``impact_response``, linearly interpolated to
    the trace's times) minus the trace, fitted in log parameters with
    ``scipy.optimize.least_squares`` (soft-L1 loss against outliers).
    """
    from dataclasses import replace

    t = np.asarray(t_s, dtype=float)
    q = np.asarray(q_m, dtype=float)
    if t.shape != q.shape or t.size < 5:
        raise ArqError("springs identify: trace: need at least 5 samples of t and q of the same length")
    if not speed_m_s > 0:
        raise ArqError(f"springs identify: speed_m_s = {speed_m_s!r}: must be positive")
    names = [FIELDS[p] for p in params]
    x0 = [max((guess or {}).get(n, getattr(chain, n)), 1e-3) for n in names]

    def model_q(p):
        ch = replace(chain, **dict(zip(names, np.exp(p))))
        r = impact_response(ch, speed_m_s)
        return np.interp(t, r.t, r.q, right=0.0)

    scale = max(float(np.max(np.abs(q))), 1e-9)
    sol = least_squares(lambda p: (model_q(p) - q) / scale, np.log(x0), loss="soft_l1", f_scale=0.05,
                        diff_step=1e-3)
    values = {n: float(getattr(chain, n)) for n in FIELDS.values()}
    values.update({n: float(v) for n, v in zip(names, np.exp(sol.x))})
    res = model_q(sol.x) - q
    return TraceFit(values, float(np.sqrt(np.mean(res ** 2))), int(t.size), float(sol.cost))
