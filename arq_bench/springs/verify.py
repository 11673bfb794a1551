"""Closing the sizing against the rig: the wall test with a chosen spring, prediction beside simulation.

:func:`verify` runs one nominal trial of the wall rig (``testbench/wall_one_arm`` or
``wall_two_arms``: no variation, no sensor noise, the target speed) with the spring put into
the spec as an override, predicts the same impact with the linear model at the speed the
rig's vehicle actually had at contact, and compares peak compression, time to full stop and
the arm's return time. Differences above the tolerance (10 %) come with the reasons the two
models differ: the hard stop reached (the linear prediction is not valid beyond the stroke),
the cage (PyBullet's soft contact on the cage's collision spheres against the model's one
whole-hoop spring), the rotation of the body (the rig's body pitches and yaws, the model's
moves in a line), and the rig's 200 Hz log (5 ms resolution on the return time).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ArqError
from .design import SizingRequest, Spring, chain_of, evaluate
from .identify import fit_trace
from .model import RETURN_TOLERANCE

TOLERANCE = 0.10
NOMINAL = {"variation.speed_rel": 0.0, "variation.yaw_deg": 0.0, "variation.lateral_m": 0.0,
           "variation.sensor_noise": False}


@dataclass
class Verification:
    """Prediction and simulation side by side (``rows``: quantity, predicted, simulated, relative difference)."""

    spring: Spring
    speed_m_s: float
    contact_speed_m_s: float
    rows: list[dict]
    hard_stop_sim: bool
    hard_stop_model: bool
    max_tilt_deg: float
    outcome: str
    rig_cage: dict = field(default_factory=dict)
    explanations: list[str] = field(default_factory=list)

    @property
    def agrees(self) -> bool:
        return all(r["within"] for r in self.rows if r["diff"] is not None)

    def as_dict(self) -> dict:
        return {"spring": self.spring.__dict__, "speed_m_s": self.speed_m_s,
                "contact_speed_m_s": self.contact_speed_m_s, "rows": self.rows, "agrees": self.agrees,
                "tolerance": TOLERANCE, "hard_stop_reached_sim": self.hard_stop_sim,
                "hard_stop_reached_model": self.hard_stop_model, "max_tilt_deg": self.max_tilt_deg,
                "outcome": self.outcome, "rig_cage": self.rig_cage, "explanations": self.explanations}


def _return_time(t, q, t_contact, stroke):
    """Last time after contact the compression is above the return tolerance (from the 200 Hz log)."""
    t, q = np.asarray(t), np.asarray(q)
    after = t >= t_contact
    above = np.flatnonzero(after & (q > RETURN_TOLERANCE * stroke))
    if not above.size:
        return 0.0
    i = above[-1]
    if i + 1 >= len(t):
        return None
    return float(t[i + 1] - t_contact)


_RIG_CAGE: dict = {}


def _trace_after_contact(res, arms, window_s=0.15):
    s = res.summary
    t = np.asarray(res.series["t"]) - s.contact_time_s
    q = np.max([res.series[f"q{i + 1}"] for i in arms], axis=0)
    m = (t >= 0) & (t <= window_s)
    return t[m], q[m]


DURATION_S = 3.5
"""Simulated time of a verify trial: the two-arm approach touches at about 2.5 s, the one-arm at 1.9 s."""


def rig_cage(req: SizingRequest, spec_path=None, duration_s: float = DURATION_S) -> dict:
    """The rig's cage as the linear model sees it: ``(k_c, c_c)`` fitted to a reference trial.

    The reference is one nominal wall trial at the request's speed with the spec's own
    spring; the cage stiffness and damping are fitted (``fit_trace``) to its compression
    trace. PyBullet's soft contact (per-point stiffness and damping on the cage's collision
    boxes) is damper-dominated at impact speeds, which a single whole-hoop spring is not.
    Cached per spec and request."""
    from ..rigs.scenario import load_scenario
    from ..rigs.trial import run_trial
    from ..spec import DEFAULT_SPEC, load_spec

    spec = load_spec(spec_path or DEFAULT_SPEC)
    key = (spec.canonical_json, req)
    if key in _RIG_CAGE:
        return _RIG_CAGE[key]
    name = "wall_two_arms" if req.contact == "two_arms" else "wall_one_arm"
    scenario = load_scenario(name, {**NOMINAL, "conditions.speed_m_s": req.speed_m_s, "trials.duration_s": duration_s})
    res = run_trial(scenario, 0, spec=spec, record=True)
    s = res.summary
    if s.contact_time_s is None:
        raise ArqError(f"springs verify: the reference trial of {name} never touched the wall within {duration_s:g} s")
    sp = Spring(spec.springs.stiffness_n_m, spec.springs.damping_n_s_m, spec.springs.preload_n)
    t, q = _trace_after_contact(res, [0, 1] if req.contact == "two_arms" else [0])
    from dataclasses import replace

    ca = req.cos_alpha
    start = replace(chain_of(req, sp), cage_stiffness_n_m=1000.0, cage_damping_n_s_m=100.0)
    fit = fit_trace(t, q * ca, s.contact_speed_m_s, start, params=("k_c", "c_c"))
    n = req.arms_in_contact
    out = {"cage_stiffness_n_m": fit.values["cage_stiffness_n_m"] / n,
           "cage_damping_n_s_m": fit.values["cage_damping_n_s_m"] / n,
           "rms_residual_m": fit.rms_residual_m, "reference_spring": sp.__dict__,
           "reference_contact_speed_m_s": s.contact_speed_m_s}
    _RIG_CAGE[key] = out
    return out


def verify(req: SizingRequest, spring: Spring, spec_path=None, duration_s: float = DURATION_S) -> Verification:
    """Run the wall rig with ``spring`` at the request's speed and compare with the linear model.

    Parameters
    ----------
    req : SizingRequest (its speed, contact, stroke; its cage stiffness for the prediction)
    spring : the absorber to put into the spec
    spec_path : the prototype spec (default ``cad/arq.toml``)
    duration_s : simulated time (the impact and the arm's return are over within it)

    Returns
    -------
    Verification
    """
    from ..rigs.scenario import load_scenario
    from ..rigs.trial import run_trial
    from ..spec import DEFAULT_SPEC, load_spec

    spec = load_spec(spec_path or DEFAULT_SPEC, {"springs.stiffness_n_m": spring.stiffness_n_m,
                                                 "springs.damping_n_s_m": spring.damping_n_s_m,
                                                 "springs.preload_n": spring.preload_n})
    name = "wall_two_arms" if req.contact == "two_arms" else "wall_one_arm"
    scenario = load_scenario(name, {**NOMINAL, "conditions.speed_m_s": req.speed_m_s,
                                    "trials.duration_s": duration_s})
    res = run_trial(scenario, 0, spec=spec, record=True)
    s = res.summary
    if s.contact_time_s is None:
        raise ArqError(f"springs verify: the {name} trial never touched the wall within {duration_s:g} s")
    stroke = spec.geometry.stroke_m
    arms = [0, 1] if req.contact == "two_arms" else [0]
    q_sim = max(s.max_compression_m[i] for i in arms)
    v_contact = s.contact_speed_m_s or req.speed_m_s
    # The model compares at the speed the rig's vehicle had when the cage touched.
    d = evaluate(req, spring, speed_m_s=v_contact, analyse=False)
    r = d.response
    from dataclasses import replace

    cage = rig_cage(req, spec_path, duration_s)
    d2 = evaluate(replace(req, cage_stiffness_n_m=cage["cage_stiffness_n_m"],
                          cage_damping_n_s_m=cage["cage_damping_n_s_m"]), spring, speed_m_s=v_contact, analyse=False)
    r2 = d2.response
    ret_sim = None
    if s.contact_time_s is not None:
        q_log = np.max([res.series[f"q{i + 1}"] for i in arms], axis=0)
        ret_sim = _return_time(res.series["t"], q_log, s.contact_time_s, stroke)

    def rel(pred, sim):
        return None if pred is None or sim is None or sim == 0 else (pred - sim) / sim

    def row(name, pred, pred2, sim, unit):
        diff, diff2 = rel(pred, sim), rel(pred2, sim)
        return {"quantity": name, "predicted": pred, "predicted_rig_cage": pred2, "simulated": sim, "unit": unit,
                "diff": diff, "within": diff is not None and abs(diff) <= TOLERANCE,
                "diff_rig_cage": diff2, "within_rig_cage": diff2 is not None and abs(diff2) <= TOLERANCE}

    rows = [row("peak compression", d.per_arm["peak_compression_m"], d2.per_arm["peak_compression_m"], q_sim, "m"),
            row("time to full stop", r.full_stop_s, r2.full_stop_s, s.full_stop_after_contact_s, "s"),
            row("return time", r.return_time_s, r2.return_time_s, ret_sim, "s")]
    rebound_sim = None
    if s.contact_time_s is not None:
        a = math.radians(scenario.conditions.approach_angle_deg)
        t = np.asarray(res.series["t"])
        toward = np.cos(a) * np.asarray(res.series["vx"]) + np.sin(a) * np.asarray(res.series["vy"])
        win = (t >= s.contact_time_s) & (t <= s.contact_time_s + 0.1)
        rebound_sim = float(max(0.0, -toward[win].min())) / v_contact if win.any() else None
    info = row("restitution", r.restitution, r2.restitution, rebound_sim, "")
    info.update(diff=None, within=True, diff_rig_cage=None, within_rig_cage=True, informative=True)
    hard_sim = q_sim >= stroke * 0.999
    hard_model = r.hard_stop_reached
    v = Verification(spring, req.speed_m_s, v_contact, rows + [info], hard_sim, hard_model, s.max_tilt_deg, s.outcome,
                     rig_cage=cage)
    ex = v.explanations
    if hard_sim or hard_model:
        who = " and ".join(w for w, f in (("the rig", hard_sim), ("the model", hard_model)) if f)
        ex.append(f"hard stop reached in {who}: beyond the stroke the absorber is a rigid link, the linear "
                  "prediction of compression and timing no longer applies")
    else:
        ex.append("hard stop not reached in the rig or the model: the 10 % tolerance applies")
    if abs(v_contact - req.speed_m_s) > 0.01 * req.speed_m_s:
        ex.append(f"the rig's vehicle touched at {v_contact:.2f} m/s (target {req.speed_m_s:.2f}): the approach "
                  "controller overshoots; the prediction uses the contact speed")
    if s.max_tilt_deg > 5.0:
        ex.append(f"the body rotated (tilt up to {s.max_tilt_deg:.0f} deg): part of the energy goes into rotation "
                  "and the arm's axis turns away from the wall normal; the model moves in a line")
    ex.append(f"cage: the sizing's whole-hoop spring {req.cage_stiffness_n_m / 1e3:.1f} kN/m (series estimate) with "
              f"{req.cage_damping_n_s_m:g} N s/m against PyBullet's soft contact ({spec.contact.stiffness_n_m:g} N/m "
              f"per contact point, damping {spec.contact.damping_n_s_m:g} N s/m) on the cage's collision boxes, which "
              f"is damper-dominated: fitted to a reference trial with the spec's spring it is "
              f"{cage['cage_stiffness_n_m']:.0f} N/m with {cage['cage_damping_n_s_m']:.0f} N s/m "
              "(the 'rig cage' column)")
    if info["predicted"] is not None and info["simulated"] is not None and info["predicted"] > info["simulated"] + 0.2:
        ex.append(f"the rig's contact dissipates (restitution {info['simulated']:.2f} against the model's "
                  f"{info['predicted']:.2f}): the model pushes the vehicle back out over a longer, symmetric "
                  "rebound, so its arm comes back later; a damped cage (--cage-damping) shortens both")
    if req.contact == "two_arms":
        ex.append(f"two arms: the model lets both cages slide freely along the wall (each absorber k / cos^2 "
                  f"{req.contact_angle_deg:g} deg along the impact, each arm compressed x / cos "
                  f"{req.contact_angle_deg:g} deg); the rig's cages have friction {spec.contact.friction:g} and "
                  "partly stick, so its arms go in less")
    ex.append("the rig logs compression at 200 Hz: return times are resolved to 5 ms")
    for rw in rows:
        if rw["diff"] is not None and not rw["within"]:
            ex.append(f"{rw['quantity']} differs by {rw['diff'] * 100:+.0f} % (more than {TOLERANCE * 100:.0f} %)")
    if not math.isfinite(q_sim):
        ex.append("the rig reported no compression")
    return v
