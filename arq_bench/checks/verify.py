"""Closing the sizing against the rig: the wall test with a chosen spring, prediction beside simulation.

:func:`verify` runs one nominal trial of the wall rig (``testbench/wall_one_arm`` or
``wall_two_arms``: no variation, no sensor noise, the target speed) with the spring put into
the spec as an override, predicts the same impact with the linear model at the speed the
rig's vehicle actually had at contact, and compares peak compression, time to full stop and
the arm's return time.

Both sides measure the same things, from the same instant: the rig is read at every 1 ms
physics step (not from its 200 Hz log); its time origin is the cage's first touch, not the
step that first reports it (:func:`arq_bench.rigs.probes.first_touch`: PyBullet reports the
contact points of the collision pass that opens a step, so the first report comes up to a step
and the depth already reached after the touch, 1.3 ms at 1 kHz; the trial's own
``contact_time_s`` is corrected the same way). The time to
full stop is the first time the whole vehicle's centre of mass stops moving towards the
obstacle (interpolated between steps; the model's ``com_full_stop_s``), the return time the
last time the compression is above ``RETURN_TOLERANCE`` of the stroke (interpolated). The
prediction is given twice: with the sizing's cage (the whole-hoop series estimate, lossless)
and with the cage the spec itself makes (the 'spec cage': :func:`spec_cage`, the cage's
collision spheres, each a point of PyBullet's soft contact with the spec's per-point
``contact.stiffness_n_m`` and ``contact.damping_n_s_m``, touching one after the other as the
cage goes into the wall: a progressive piecewise-linear cage) and with the wall friction the
rig applies to it (``World.cage_friction``: PyBullet multiplies the cage's ``contact.friction``
by the obstacle's own, which two-arm cages sliding along the wall feel). Differences above the
tolerance (10 %) come with the reasons the two models differ, with the rig's own figures: the
hard stop reached, the cage, the wall's friction, the rotation of the body when there is one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import ArqError
from ..springs.design import SizingRequest, Spring, evaluate, spec_cage_points
from ..springs.model import RETURN_TOLERANCE, first_crossing, last_above

TOLERANCE = 0.10
NOMINAL = {"variation.speed_rel": 0.0, "variation.yaw_deg": 0.0, "variation.lateral_m": 0.0,
           "variation.sensor_noise": False}


class VerificationFailed(Exception):
    """The rig's flight gave nothing to compare (it never touched the wall): the verification
    fails (``springs verify`` exits 1 with this message), the input was not bad."""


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
    spec_cage: dict = field(default_factory=dict)
    rig_contact: dict = field(default_factory=dict)
    explanations: list[str] = field(default_factory=list)

    @property
    def agrees(self) -> bool:
        """Every quantity within the tolerance with the request's own cage (the 'predicted' column)."""
        return all(r["within"] for r in self.rows if r["diff"] is not None)

    @property
    def agrees_spec_cage(self) -> bool:
        """Every quantity within the tolerance with the cage of the spec's contact parameters."""
        return all(r["within_spec_cage"] for r in self.rows if r["diff_spec_cage"] is not None)

    def as_dict(self) -> dict:
        return {"spring": self.spring.__dict__, "speed_m_s": self.speed_m_s,
                "contact_speed_m_s": self.contact_speed_m_s, "rows": self.rows,
                "agrees": self.agrees_spec_cage, "agrees_request_cage": self.agrees,
                "tolerance": TOLERANCE, "hard_stop_reached_sim": self.hard_stop_sim,
                "hard_stop_reached_model": self.hard_stop_model, "max_tilt_deg": self.max_tilt_deg,
                "outcome": self.outcome, "spec_cage": self.spec_cage,
                "rig_contact": self.rig_contact, "explanations": self.explanations}


def spec_cage(spec, req: SizingRequest) -> dict:
    """The cage as the spec makes it, along the impact of ``req`` (head-on for one arm, at the
    contact angle to each arm for two): one arm's collision spheres as contact points.

    Returns ``points`` (``(gap_m, k, c)`` per sphere, :func:`~.design.spec_cage_points`), the
    per-point stiffness and damping, ``gaps_m`` (the distinct gaps, nearest first) and
    ``first_points`` (how many spheres touch at gap 0)."""
    angle = req.impact_angle_deg
    pts = spec_cage_points(spec, angle)
    gaps = sorted({round(p[0], 12) for p in pts})
    return {"points": pts, "angle_deg": angle, "per_point_stiffness_n_m": spec.contact.stiffness_n_m,
            "per_point_damping_n_s_m": spec.contact.damping_n_s_m, "gaps_m": gaps,
            "first_points": sum(1 for p in pts if p[0] <= 1e-12)}


ROTATION_TILT_DEG = 3.0
ROTATION_RATE_RAD_S = 1.0
"""Above either, the body's rotation at the wall is named as a reason the line model may differ."""

AFTER_CONTACT_S = 2.0
"""A verify trial runs at least this long past its planned contact (the impact and the arm's
return are over well within it), and long enough for the rig's criterion to judge the outcome."""


class _StepLog:
    """What verify reads from the rig at every physics step (``run_trial``'s ``on_step``)."""

    def __init__(self, arms, direction):
        self.arms, self.direction = arms, direction
        self.rows: list[tuple] = []
        self.first_contact: dict | None = None
        """The first step that reports a contact: its time, the length of the step the report belongs
        to, where the strongest point sits above the centre of mass, the tilt."""

    def __call__(self, world) -> None:
        com, v = world.vehicle_com()
        toward = sum(d * x for d, x in zip(self.direction, v))
        positions = world.arm_positions()
        q = max(positions[i] for i in self.arms)
        cps = world.touching(world.obstacles)
        fn = sum(pt.normal_force_n for pt in cps)
        ft = sum(math.hypot(*pt.friction_force_n) for pt in cps)
        state = world.state()
        tilt = math.degrees(math.acos(max(-1.0, min(1.0, state.rotation_rows[2][2]))))
        if cps and self.first_contact is None:
            pt = max(cps, key=lambda x: x.normal_force_n)
            self.first_contact = {"t": world.t, "step_s": world.dt, "height_above_com_m": pt.position[2] - com[2],
                                  "tilt_deg": tilt, "friction": world.cage_friction(pt.other)}
        depth = max((pt.penetration_m for pt in cps), default=0.0)
        self.rows.append((world.t, q, toward, len(cps), fn, ft, tilt, math.hypot(*state.rates_body), depth))


def verify(req: SizingRequest, spring: Spring, spec_path=None, duration_s: float | None = None,
           spec_overrides: dict | None = None, workspace=None) -> Verification:
    """Run the wall rig with ``spring`` at the request's speed and compare with the linear model.

    Parameters
    ----------
    req : SizingRequest (its speed, contact, stroke; its cage stiffness for the prediction)
    spring : the absorber to put into the spec
    spec_path : the prototype spec (default: the paper's ARQ packaged with arq-bench)
    workspace : where the wall scenarios are (default: the packaged paper ARQ)
    duration_s : simulated time (default: the planned contact plus ``AFTER_CONTACT_S``)
    spec_overrides : further spec values for the rig and the spec cage (dotted names, e.g.
        ``{"contact.friction": 0.0}``)

    Returns
    -------
    Verification
    """
    from ..rigs.probes import first_touch
    from ..rigs.scenario import load_scenario
    from ..rigs.trial import planned_arrival_s, planned_contact_s, run_trial
    from ..spec import load_spec
    from ..workspace import packaged

    workspace = workspace or packaged()

    spec = load_spec(spec_path, {**(spec_overrides or {}),
                                 "springs.stiffness_n_m": spring.stiffness_n_m,
                                                 "springs.damping_n_s_m": spring.damping_n_s_m,
                                                 "springs.preload_n": spring.preload_n})
    name = "wall_two_arms" if req.contact == "two_arms" else "wall_one_arm"
    overrides = {**NOMINAL, "conditions.speed_m_s": req.speed_m_s}
    if duration_s is None:
        base = load_scenario(name, overrides, workspace)
        judge = base.criterion.time_limit_s + base.criterion.hover_hold_s
        arrival = planned_arrival_s(base, spec)
        if not math.isfinite(arrival):
            raise ArqError(f"springs verify: at {req.speed_m_s:g} m/s the {name} approach stops short of the wall "
                           "(its commanded trajectory never reaches it): give a higher --speed")
        duration_s = max(planned_contact_s(base, spec), arrival) + max(AFTER_CONTACT_S, judge)
    scenario = load_scenario(name, {**overrides, "trials.duration_s": duration_s}, workspace)
    a = math.radians(scenario.conditions.approach_angle_deg)
    arms = [0, 1] if req.contact == "two_arms" else [0]
    log = _StepLog(arms, (math.cos(a), math.sin(a), 0.0))
    from ..tuning.check import check_loops

    check_loops(spec, variant=scenario.vehicle.variant)
    res = run_trial(scenario, 0, spec=spec, record=False, on_step=log)
    s = res.summary
    if s.contact_time_s is None:  # a flight that failed: the verification's failure (exit 1), not bad input
        raise VerificationFailed(f"springs verify: the {name} trial never touched the wall within {duration_s:g} s "
                                 f"(outcome {s.outcome}): nothing to compare")
    stroke = spec.geometry.stroke_m
    rows_log = np.array(log.rows)
    v_contact = s.contact_speed_m_s or req.speed_m_s
    first = log.first_contact
    t_report, step_s = (first["t"], first["step_s"]) if first else (s.contact_time_s, 0.0)
    i_report = int(np.flatnonzero(rows_log[:, 0] >= t_report - 1e-12)[0])
    t0 = first_touch(t_report, step_s, float(rows_log[i_report, 8]), v_contact)
    t = rows_log[:, 0] - t0
    after = t >= -1e-9
    ta, qa, va = t[after], rows_log[after, 1], rows_log[after, 2]
    q_sim = max(s.max_compression_m[i] for i in arms)
    stop_sim = first_crossing(ta, va)
    back = RETURN_TOLERANCE * stroke  # (never in: 0; still in at the end of the trial: unknown)
    ret_sim = 0.0 if not np.any(qa > back) else None if qa[-1] > back else last_above(ta, qa, back)
    # The model compares at the speed the rig's vehicle had when the cage touched.
    d = evaluate(req, spring, speed_m_s=v_contact, analyse=False)
    r = d.response
    cage = spec_cage(spec, req)
    cage["friction"] = first["friction"] if first else spec.contact.friction  # what the rig's wall applies
    d2 = evaluate(replace(req, cage_points=cage["points"], wall_friction=cage["friction"],
                          detection_cage_points=spec_cage_points(spec) if req.impact_angle_deg else ()), spring,
                  speed_m_s=v_contact, analyse=False)
    r2 = d2.response
    cage["engaged_points_max"] = sum(1 for p in cage["points"] if p[0] <= r2.deepest_engaged_gap_m + 1e-12) * len(arms)
    cage["peak_force_n"] = r2.peak_cage_force_n

    def rel(pred, sim):
        return None if pred is None or sim is None or sim == 0 else (pred - sim) / sim

    def row(name, pred, pred2, sim, unit):
        diff, diff2 = rel(pred, sim), rel(pred2, sim)
        return {"quantity": name, "predicted": pred, "predicted_spec_cage": pred2, "simulated": sim, "unit": unit,
                "diff": diff, "within": diff is not None and abs(diff) <= TOLERANCE,
                "diff_spec_cage": diff2, "within_spec_cage": diff2 is not None and abs(diff2) <= TOLERANCE}

    rows = [row("peak compression", d.per_arm["peak_compression_m"], d2.per_arm["peak_compression_m"], q_sim, "m"),
            row("time to full stop", r.com_full_stop_s, r2.com_full_stop_s, stop_sim, "s"),
            row("return time", r.return_time_s, r2.return_time_s, ret_sim, "s")]
    win = (ta <= 0.1)
    rebound_sim = float(max(0.0, -va[win].min())) / v_contact if win.any() else None
    info = row("restitution", r.restitution, r2.restitution, rebound_sim, "")
    info.update(diff=None, within=True, diff_spec_cage=None, within_spec_cage=True, informative=True)
    # The rig's contact, from the step log: while the wall pushes, within the first 100 ms.
    touch = after & (t <= 0.1) & (rows_log[:, 4] > 0)  # pushing (points may linger unloaded)
    fc = log.first_contact or {}
    end = float(t[touch][-1]) if touch.any() else 0.0
    during = after & (t <= end)
    rig = {"points_max": int(rows_log[touch, 3].max()) if touch.any() else 0,
           "peak_normal_force_n": float(rows_log[touch, 4].max()) if touch.any() else 0.0,
           "friction_share": float(rows_log[touch, 5].sum() / max(rows_log[touch, 4].sum(), 1e-9)),
           "tilt_at_contact_deg": fc.get("tilt_deg"), "contact_height_above_com_m": fc.get("height_above_com_m"),
           "tilt_at_separation_deg": float(rows_log[during, 6][-1]) if during.any() else None,
           "peak_rate_rad_s": float(rows_log[during, 7].max()) if during.any() else 0.0,
           "contact_end_s": end, "contact_time_s": s.contact_time_s, "first_touch_s": t0, "reported_s": t_report,
           "report_lag_s": t_report - t0}
    hard_sim = q_sim >= stroke * 0.999
    hard_model = r.hard_stop_reached
    v = Verification(spring, req.speed_m_s, v_contact, rows + [info], hard_sim, hard_model, s.max_tilt_deg, s.outcome,
                     spec_cage=cage, rig_contact=rig)
    ex = v.explanations
    if hard_sim or hard_model:
        who = " and ".join(w for w, f in (("the rig", hard_sim), ("the model", hard_model)) if f)
        ex.append(f"hard stop reached in {who}: beyond the stroke the absorber is a rigid link, the linear "
                  "prediction of compression and timing no longer applies")
    else:
        ex.append("hard stop not reached in the rig or the model: the 10 % tolerance applies")
    if abs(v_contact - req.speed_m_s) > 0.01 * req.speed_m_s:
        ex.append(f"the rig's vehicle touched at {v_contact:.2f} m/s (target {req.speed_m_s:.2f}): the approach "
                  "controller's speed at the wall; the prediction uses the contact speed")
    ex.append(f"time origin: the cage's first touch, {rig['report_lag_s'] * 1e3:.2f} ms before the step that "
              "reports it: PyBullet reports the contact found when that step began, already that deep into the "
              "wall (the trial's contact time is corrected the same way)")
    if fc:
        rotated = abs(fc["tilt_deg"]) > ROTATION_TILT_DEG or rig["peak_rate_rad_s"] > ROTATION_RATE_RAD_S
        if rotated:
            ex.append(f"the body rotated: it touched tilted {fc['tilt_deg']:.0f} deg (the approach "
                      f"controller's attitude), the contact point {fc['height_above_com_m'] * 1e3:.0f} mm above the "
                      f"centre of mass; during the contact it pitched at up to {rig['peak_rate_rad_s']:.1f} rad/s to "
                      f"{rig['tilt_at_separation_deg']:.0f} deg, the cage sliding up the wall (friction "
                      f"{rig['friction_share']:.2f} of the normal force): the arm swings away from the wall and the "
                      "contact unloads early, which the model, moving in a line, does not do "
                      f"(tilt up to {s.max_tilt_deg:.0f} deg later in the trial)")
        else:
            ex.append(f"the body arrived level and hardly turned (tilted {fc['tilt_deg']:.1f} deg at contact, the "
                      f"contact {fc['height_above_com_m'] * 1e3:.0f} mm above the centre of mass, pitch rate up to "
                      f"{rig['peak_rate_rad_s']:.1f} rad/s during it): the model's straight line holds")
    groups = [(g, sum(1 for p in cage["points"] if abs(p[0] - g) <= 1e-12)) for g in cage["gaps_m"][:5]]
    ladder = ", ".join(f"{n} at {g * 1e3:.1f} mm" for g, n in groups)
    where = "head-on" if not cage["angle_deg"] else f"at {cage['angle_deg']:g} deg to each arm"
    mine = ("the request's is the spec's own (both columns)" if req.cage_points else
            f"the request's is a whole-hoop spring {req.cage_stiffness_n_m / 1e3:.1f} kN/m with "
            f"{req.cage_damping_n_s_m:g} N s/m (the sizing's series estimate unless given)")
    ex.append(f"cage: {mine}; the spec's (the 'spec cage' column) is the cage's collision "
              f"spheres, each a point of PyBullet's soft contact ({spec.contact.stiffness_n_m:g} N/m, "
              f"{spec.contact.damping_n_s_m:g} N s/m, pushing k (x - gap) + c x' and never pulling), touching one "
              f"after the other as the cage goes into the wall ({where}: {ladder}): damper-dominated at impact "
              f"speeds; the model engages up to {cage['engaged_points_max']} spheres, {cage['peak_force_n']:.0f} N "
              f"at most, the rig had up to {rig['points_max']} contact points, {rig['peak_normal_force_n']:.0f} N")
    if info["predicted"] is not None and info["simulated"] is not None and info["predicted"] > info["simulated"] + 0.2:
        ex.append(f"the rig's contact dissipates (restitution {info['simulated']:.2f} against the sizing cage's "
                  f"{info['predicted']:.2f}): the lossless cage pushes the vehicle back out over a longer, symmetric "
                  "rebound, so its arm comes back later; the spec cage's damping shortens both "
                  f"(restitution {info['predicted_spec_cage']:.2f})")
    if req.contact == "two_arms":
        ex.append(f"two arms: each cage slides along the wall by q sin {req.contact_angle_deg:g} deg as its arm goes "
                  f"in by q; the model carries that motion's inertia and the wall's Coulomb friction against it: "
                  f"{req.wall_friction:g} with the sizing cage, the rig's {cage['friction']:g} with the spec cage "
                  f"(PyBullet multiplies the cage's contact.friction {spec.contact.friction:g} by the wall's own "
                  f"lateral friction); the rig's cages had friction {rig['friction_share']:.2f} of the normal "
                  "force while they pushed, less where they stuck")
    for rw in rows:
        for key, label in (("diff", "with the sizing cage"), ("diff_spec_cage", "with the spec cage")):
            if rw[key] is not None and abs(rw[key]) > TOLERANCE:
                ex.append(f"{rw['quantity']} differs by {rw[key] * 100:+.0f} % {label} (more than "
                          f"{TOLERANCE * 100:.0f} %)")
    if not math.isfinite(q_sim):
        ex.append("the rig reported no compression")
    return v
