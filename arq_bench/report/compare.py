"""Row by row: a verdict and the reasons, from the numbers.

The paper's ARQ (a prototype whose values hash is the packaged cad/arq.toml's) is judged against
the paper: a success rate agrees when the paper's rate lies inside the simulation's 95 % interval
(or, where the paper only says "recovers", when the simulation recovers in most trials); an
intensity when it is within 0.1 of the paper's; a stop time within 30 %. Each note says what
the numbers show and, where they differ, the reasons the model gives for it.

Any other prototype is another robot: the paper's figures are shown beside it but are not its
verdict. With a baseline (``validate --baseline``) each row is judged against the baseline's
campaign of the same row (:func:`compare_with_baseline`): *better* or *worse* when the 95 %
interval of the difference of the success rates (Newcombe's hybrid score interval, built from
the two Wilson intervals) lies wholly above or below zero, else *same*: not distinguishable
with those trials. The trials of the two are paired by seed, which this unpaired interval does
not use: it is conservative, a "same" may hide a difference more trials would show. The row's
figures (C_B, stop time, hovering again) are given as a difference with its 95 % interval
(Welch's, where both have several trials). Without a baseline such a row is not judged.
"""

from __future__ import annotations

import math

from ..rigs.outcome import Outcome
from ..stats import mean_difference, rate_difference

INTENSITY_TOLERANCE = 0.1
STOP_TOLERANCE = 0.3


def _m(r: dict, key: str):
    s = r["stats"].get(key)
    return s["mean"] if s else None


def compare_rows(results: dict) -> dict:
    """Each row's verdict and notes: against the paper for the paper's ARQ, else against the
    baseline (:func:`compare_with_baseline`), else not judged."""
    if not results.get("prototype", {}).get("paper_arq", True):
        if "baseline" in results:
            return compare_with_baseline(results)
        return {name: {"verdict": "not judged", "against": None, "verdict_text": "not judged (no baseline)",
                       "notes": [_not_the_paper(results)] + _stuck(r)
                       + ([f"{len(r['errors'])} trial(s) failed with an error: {r['errors'][0]}"]
                          if r.get("errors") else [])}
                for name, r in results["rows"].items()}
    return compare_with_paper(results)


def _not_the_paper(results: dict) -> str:
    proto = results.get("prototype", {})
    return (f"{proto.get('spec', 'This prototype')} is not the paper's ARQ (values hash {proto.get('spec_sha')}): "
            "the paper's figures are for another robot, shown for reference, not as a verdict; validate it with "
            "--baseline SPEC to judge each row against a prototype of your own.")


def compare_with_paper(results: dict) -> dict:
    """The paper's ARQ, row by row, against the paper's figures (see the module docstring)."""
    rows, paper = results["rows"], results["paper"]
    out = {}
    for name, r in rows.items():
        p = paper[name]
        notes: list[str] = []
        agree: list[bool] = []
        n, k = r["trials"], r["successes"]
        lo, hi = r["ci95"]
        if p.get("successes") is not None:
            rate = p["successes"] / p["trials"]
            ok = lo <= rate <= hi
            agree.append(ok)
            notes.append(f"Success {k}/{n} against the paper's {p['successes']}/{p['trials']}: "
                         f"{'inside' if ok else 'outside'} the simulation's interval ({lo:.2f}–{hi:.2f}).")
        elif r.get("group") == "faults":
            # Beyond the paper: nothing to agree with; what the robot did, and by which detector.
            notes.append(f"The robot with a sensor fault, which the paper did not test: it succeeds in {k}/{n} "
                         f"({lo:.2f}–{hi:.2f}).")
        elif name in ("ablation_b", "ablation_c"):
            # The paper: neither sustains flight, both end on the floor; (b) after seconds, (c) at once.
            fell = r["outcomes"].get("fell", 0) + r["outcomes"].get("overload", 0)
            ok = k == 0 and fell > 0
            agree.append(ok)
            outcomes = ", ".join(f"{o} {c}" for o, c in sorted(r["outcomes"].items()))
            notes.append("The paper's robot did not sustain flight in this configuration and fell; the simulated "
                         f"one sustained it in {k}/{n} ({outcomes}).")
            if name == "ablation_b":
                b_aloft = _aloft(results, "ablation_b")
                c_aloft = _aloft(results, "ablation_c")
                if b_aloft is not None and c_aloft is not None:
                    ok = b_aloft > c_aloft + 1.0
                    agree.append(ok)
                    tail = "" if ok else ": the paper saw seconds against at once, the simulation does not"
                    notes.append(f"It stays up {b_aloft:.1f} s after the first contact against {c_aloft:.1f} s for "
                                 f"the rigid robot{tail}.")
        else:
            ok = n > 0 and k / n >= 0.8
            agree.append(ok)
            notes.append(f"The paper reports: {p.get('result') or 'success'}; the simulation succeeds in {k}/{n}.")
        intensity = _m(r, "intensity")
        if p.get("intensity") is not None and intensity is not None:
            ok = abs(intensity - p["intensity"]) <= INTENSITY_TOLERANCE
            agree.append(ok)
            notes.append(f"Intensity {intensity:.2f} against {p['intensity']:.2f}"
                         f"{'' if ok else ' (outside ±0.1)'}.")
        stop = _m(r, "full_stop_after_contact_s")
        if p.get("full_stop_s") is not None and stop is not None:
            ok = abs(stop / p["full_stop_s"] - 1) <= STOP_TOLERANCE
            agree.append(ok)
            notes.append(f"Full stop {stop * 1e3:.0f} ms after contact against {p['full_stop_s'] * 1e3:.0f} ms.")
        hover = _m(r, "hover_again_s")
        if p.get("hover_again_s") is not None and hover is not None:
            notes.append(f"Hovering again {hover:.2f} s after contact against the paper's {p['hover_again_s']:.2f} s "
                         "(one trial in the paper; the simulation's criterion asks for 1 s of steady hover, "
                         "the paper's figure marks the first frame that looks stable).")
        notes += _reasons(name, r, p, results)
        verdict = ("beyond the paper" if r.get("group") == "faults" else
                   "agrees" if all(agree) else "differs" if agree else "—")
        out[name] = {"verdict": verdict, "against": "the paper", "verdict_text": verdict, "notes": notes}
    return out


BASELINE_FIGURES = (("intensity", 1.0, "", 2, "C_B"), ("full_stop_after_contact_s", 1e3, " ms", 1, "Full stop"),
                    ("hover_again_s", 1.0, " s", 2, "Hovering again"))
"""The figures of a row compared with the baseline's: key, scale, unit, digits, name."""


def _trials_phrase(n1: int, n2: int) -> str:
    return f"{n1} trials each" if n1 == n2 else f"{n1} and {n2} trials"


def compare_with_baseline(results: dict) -> dict:
    """Each row of a prototype against the same row of the baseline (see the module docstring)."""
    rows, base, paper = results["rows"], results["baseline"]["rows"], results.get("paper", {})
    other = results["baseline"]["prototype"].get("spec", "the baseline")
    out = {}
    for name, r in rows.items():
        b = base.get(name)
        if b is None:
            out[name] = {"verdict": "—", "against": other, "verdict_text": f"— ({other} has no such row)",
                         "notes": [f"{other} did not fly this row."]}
            continue
        n1, k1, n2, k2 = r["trials"], r["successes"], b["trials"], b["successes"]
        diff = rate_difference(k1, n1, k2, n2)
        notes = []
        if diff is None:
            verdict, text = "—", "— (no trials)"
        else:
            d, lo, hi = diff
            verdict = "better" if lo > 0 else "worse" if hi < 0 else "same"
            text = (f"{verdict} than {other}" if verdict != "same" else
                    f"same as {other}: not distinguishable with {_trials_phrase(n1, n2)}")
            notes.append(f"Success {k1}/{n1} ({r['ci95'][0]:.2f}–{r['ci95'][1]:.2f}) against {other}'s {k2}/{n2} "
                         f"({b['ci95'][0]:.2f}–{b['ci95'][1]:.2f}): difference {d:+.2f}, 95 % interval "
                         f"{lo:+.2f} to {hi:+.2f}"
                         + (f": not distinguishable with {_trials_phrase(n1, n2)}." if verdict == "same" else
                            f": {verdict}."))
        figures = {}
        for key, scale, unit, digits, label in BASELINE_FIGURES:
            m = mean_difference(r["stats"].get(key), b["stats"].get(key))
            if m is None:
                continue
            figures[key] = m
            mine, theirs = r["stats"][key]["mean"], b["stats"][key]["mean"]
            spread = (f" (95 % interval {m['ci95'][0] * scale:+.{digits}f} to {m['ci95'][1] * scale:+.{digits}f})"
                      if m["ci95"] is not None else " (one trial on a side: no spread)")
            notes.append(f"{label} {mine * scale:.{digits}f}{unit} against {theirs * scale:.{digits}f}{unit}: "
                         f"{m['difference'] * scale:+.{digits}f}{unit}{spread}.")
        p = paper.get(name) or {}
        said = [f"{p['successes']}/{p['trials']}" if p.get("successes") is not None else (p.get("result") or ""),
                f"C_B {p['intensity']}" if p.get("intensity") is not None else "",
                f"full stop {p['full_stop_s'] * 1e3:.0f} ms" if p.get("full_stop_s") is not None else ""]
        if any(said):
            notes.append("The paper's ARQ (for reference, not the verdict): " + ", ".join(x for x in said if x) + ".")
        notes += _stuck(r)
        if r.get("errors"):
            notes.append(f"{len(r['errors'])} trial(s) failed with an error: {r['errors'][0]}")
        out[name] = {"verdict": verdict, "against": other, "verdict_text": text, "notes": notes,
                     "success_difference": None if diff is None else {"difference": diff[0],
                                                                      "ci95": [diff[1], diff[2]]},
                     "figures": figures}
    return out


def _pole_direction(r: dict) -> list[str]:
    """Why the pole's Ψ_B lies across the body's x axis from the contact normal, from the trials'
    own figures: where the robot was touched (the contact's bearing) against the normal there."""
    sums = [x for x in r.get("summaries", []) if None not in (x.get("direction_deg"), x.get("true_direction_deg"),
                                                               x.get("contact_bearing_deg"))]
    across = [x for x in sums if x["direction_deg"] * x["true_direction_deg"] < 0]
    if not across:
        return []
    side = [x for x in across if x["direction_deg"] * x["contact_bearing_deg"] > 0]

    def mean(key, rows):
        return sum(abs(x[key]) for x in rows) / len(rows)

    parts = sorted({x.get("contact_part") for x in across if x.get("contact_part")})
    psi, normal = mean("direction_deg", across), mean("true_direction_deg", across)
    text = (f"In {len(across)}/{len(sums)} trials Ψ_B lies across the body's x axis from the contact normal "
            f"(|Ψ_B| {psi:.0f}° on one side, the normal {normal:.0f}° on the other, on average). Measured: the "
            "pole, wider than the notch between two cages' arcs, first "
            f"touches one cage on its side ({', '.join(parts) or 'a cage'}), at a bearing of "
            f"{mean('contact_bearing_deg', across):.0f}° on Ψ_B's side in {len(side)} of them, where the normal "
            "points back across the axis towards the pole's centre. The Hall sensors see only along the arms: Ψ_B "
            "follows the arm the touched cage pushes in, not the normal (physics, not a sign error: the "
            "projection is checked against the paper's arithmetic in tests/onboard/test_characterize.py).")
    return [text]


def _reasons(name: str, r: dict, p: dict, results: dict) -> list[str]:
    """What the model itself says about this row: each sentence follows from the row's figures."""
    s = r["stats"]
    why = []
    if name == "wall_one_arm":
        why.append("Stop time and intensity were calibrated on this row's nominal trial (no variation), so their "
                   "agreement there is by construction (see the calibration section); over the trials the seeded "
                   "variation of speed, yaw and lateral offset spreads them.")
        tilt = s["max_tilt_deg"]
        fell = r["outcomes"].get("fell", 0)
        if tilt:
            why.append(f"The largest tilt after the hit is {tilt['mean']:.0f}° on average (worst {tilt['max']:.0f}°)"
                       + (f"; the {fell} failure(s) fell after a large inclination, the failure the paper reports."
                          if fell else "."))
    if name == "wall_two_arms":
        det, n = r["detected"], r["trials"]
        why.append(f"Detected in {det}/{n} trials (the paper's one failure was an undetected collision); each arm is "
                   f"pushed in by up to {_dmax(results, name)} of its stroke in the featured trial"
                   + (", well above the threshold: a miss would need a softer hit." if det == n else "."))
    if name == "pole":
        wall = results["rows"].get("wall_one_arm", {}).get("stats", {}).get("intensity")
        if s["intensity"] and wall:
            smaller = s["intensity"]["mean"] < 0.6 * wall["mean"]
            why.append(f"Intensity {s['intensity']['mean']:.2f} against {wall['mean']:.2f} on the wall"
                       + (": much smaller, as in the paper, since the pole meets the cages between two arms and at "
                          "an angle." if smaller else ": not much smaller than the wall's, unlike the paper."))
        why += _pole_direction(r)
    if name.startswith("passive_hit"):
        v = s["vehicle_speed_after_hit_m_s"]
        if v:
            why.append(f"Peak vehicle speed after the hit {v['mean']:.2f} m/s (paper {p.get('impact_speed_m_s')} m/s; "
                       "the board's speed was chosen to give it).")
        if name == "passive_hit_imu":
            hall = results["rows"].get("passive_hit", {})
            why.append(f"The IMU baseline detected {r['detected']}/{r['trials']} hits, the Hall detector "
                       f"{hall.get('detected', 0)}/{hall.get('trials', 0)} (the same trials)"
                       + (": the paper argues IMU detection misses passive collisions; here the hit is hard enough "
                          "for the acceleration jump to show." if r["detected"] == r["trials"] else "."))
    if name.startswith("drop"):
        why += _drop_notes(name, r, results)
    if name == "ablation_b":
        why.append("Without recovery the mission trajectory keeps pulling the robot into the wall: the controller "
                   "tilts into it at its tilt limit and the contact tips it over.")
    if name == "ablation_c":
        cage = s["first_impact_cage_force_n"]
        b = results["rows"].get("ablation_b", {}).get("stats", {}).get("first_impact_cage_force_n")
        if cage and b:
            worse = cage["mean"] > b["mean"]
            tail = ": the worse impact the paper saw." if worse else ": not worse, unlike the paper."
            why.append(f"Cage load at the first impact {cage['mean']:.0f} N against {b['mean']:.0f} N for the "
                       f"compliant robot{tail}")
    if r.get("group") == "faults":
        why += _fault_notes(r)
    why += _stuck(r)
    if r.get("errors"):
        why.append(f"{len(r['errors'])} trial(s) failed with an error: {r['errors'][0]}")
    return why


def _drop_notes(name: str, r: dict, results: dict) -> list[str]:
    """What the drop landed on, what the arms took, and the compliant robot against the rigid one
    (docs/fidelity.md, "The drop rig")."""
    sums = r.get("summaries", [])
    out = []
    first: dict[str, int] = {}
    for x in sums:
        first[x.get("first_contact_part") or "nothing"] = first.get(x.get("first_contact_part") or "nothing", 0) + 1
    if first:
        out.append("First on the floor: " + ", ".join(f"{k} in {v}" for k, v in sorted(first.items()))
                   + " of the trials (the paper does not give the orientation at impact; level, the robot lands on "
                   "its centre body and the arms take nothing).")
    q = [max(x["max_compression_m"]) for x in sums if x.get("max_compression_m")]
    if q and max(q) > 0.0:
        out.append(f"The lowered arm went in by {sum(q) / len(q) * 1e3:.1f} mm on average (at most "
                   f"{max(q) * 1e3:.1f} mm); its largest hard-stop impulse {_m(r, 'peak_stop_impulse_n_s'):.3f} N·s.")
    other = "drop_rigid" if name == "drop" else "drop"
    theirs = results["rows"].get(other)
    if theirs:
        label = "rigid" if name == "drop" else "compliant"
        for key, what, scale, unit, digits in (
                ("first_impact_peak_acc_m_s2", "the centre body's acceleration before it touches", 1 / 9.81, " g", 0),
                ("peak_cage_force_n", "the largest cage load", 1.0, " N", 0),
                ("body_touchdown_speed_m_s", "the centre body's speed into the floor when it touches", 1.0, " m/s", 2),
                ("peak_body_acc_m_s2", "its acceleration then (its own stiff contact, per 1 ms)", 1 / 9.81, " g", 0)):
            mine, other_mean = _m(r, key), _m(theirs, key)
            if mine is not None and other_mean is not None:
                out.append(f"{what[0].upper()}{what[1:]}: {mine * scale:.{digits}f}{unit} against "
                           f"{other_mean * scale:.{digits}f}{unit} for the {label} robot.")
    over = [x["peak_cage_force_n"] for x in sums if x.get("outcome") == Outcome.OVERLOAD and x.get("peak_cage_force_n")]
    if over:
        out.append(f"{len(over)}/{len(sums)} trial(s) overloaded a cage ({min(over):.0f}–{max(over):.0f} N): at a "
                   "later impact, of a cage the spin from the first one swung down (docs/fidelity.md).")
    flipped = sum(1 for x in sums if (x.get("end_tilt_deg") or 0.0) > 90.0)
    if flipped:
        out.append(f"{flipped}/{len(sums)} trial(s) ended upside down: the centre body's impacts after the cage's "
                   "can throw the robot over its far cage (docs/fidelity.md).")
    return out


def _fault_notes(r: dict) -> list[str]:
    """Which channels the detector refused and why, and which detector met the collision."""
    sums = r.get("summaries", [])
    refused: dict[str, str] = {}
    for x in sums:
        for arm, f in (x.get("channel_faults") or {}).items():
            refused.setdefault(arm, f["reason"])
    by: dict[str, int] = {}
    for x in sums:
        key = "never detected" if x.get("detection_time_s") is None else (x.get("detected_by") or "?").split(" (")[0]
        by[key] = by.get(key, 0) + 1
    out = []
    if refused:
        out.append("The Hall detector refused " + ", ".join(f"{a} ({why})" for a, why in sorted(refused.items()))
                   + "; the supervisor listened to the IMU meanwhile.")
    if by:
        out.append("Detected by: " + ", ".join(f"{k} {v}" for k, v in sorted(by.items())) + ".")
    fell = r["outcomes"].get("fell", 0)
    tilt = r["stats"].get("max_tilt_deg")
    if fell and tilt:
        out.append(f"{fell} trial(s) fell (largest tilt {tilt['max']:.0f}°): the IMU fires within milliseconds of "
                   "the first contact, while the robot still moves towards the obstacle, so the recovery starts "
                   "before the arm has stopped it.")
    return out


def _stuck(r: dict) -> list[str]:
    """Why trials ended stuck, from their end states: still touching the obstacle, and how far from
    the recovery target (C_B metres back from the position at detection, SPEC.md §2)."""
    stuck = [x for x in r.get("summaries", []) if x.get("outcome") == Outcome.STUCK]
    if not stuck:
        return []
    touching = [x for x in stuck if x.get("in_contact_at_end")]
    miss = [math.dist(x["end_position_m"], x["target"]) for x in touching
            if x.get("end_position_m") and x.get("target")]
    cb = [x["intensity"] for x in stuck if x.get("intensity") is not None]
    text = f"{len(stuck)} trial(s) ended stuck"
    if touching:
        text += (f", {len(touching)} of them still touching the obstacle at the end"
                 + (f", {sum(miss) / len(miss):.2f} m on average from the recovery target they were flying to"
                    if miss else "")
                 + ": caught on the obstacle, not hovering short of the target")
    if cb:
        text += f" (their C_B {min(cb):.2f}–{max(cb):.2f}, so the target was only that far back)"
    return [text + "."]


def _aloft(results: dict, name: str) -> float | None:
    """Mean time from the first contact to the floor (trials that never reached it: to the end)."""
    return _stats_of(results, name, lambda x: (x["floor_time_s"] - x["contact_time_s"])
                     if x.get("floor_time_s") is not None and x.get("contact_time_s") is not None else None)


def _stats_of(results: dict, name: str, fn) -> float | None:
    """Mean of fn(summary) over the row's stored summaries (kept in the aggregate)."""
    vals = [v for v in (fn(s) for s in results["rows"][name].get("summaries", [])) if v is not None]
    return sum(vals) / len(vals) if vals else None


def _dmax(results: dict, name: str) -> str:
    feat = results["rows"][name].get("featured")
    if not feat:
        return "a part"
    d = feat["summary"].get("max_d") or []
    return f"{max(d):.2f}" if d else "a part"
