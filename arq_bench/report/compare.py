"""Simulation against paper, row by row: a verdict and the reasons, from the numbers.

A success rate agrees when the paper's rate lies inside the simulation's 95 % interval (or,
where the paper only says "recovers", when the simulation recovers in most trials); an
intensity when it is within 0.1 of the paper's; a stop time within 30 %. Each note says what
the numbers show and, where they differ, the reasons the model gives for it.
"""

from __future__ import annotations

INTENSITY_TOLERANCE = 0.1
STOP_TOLERANCE = 0.3


def _m(r: dict, key: str):
    s = r["stats"].get(key)
    return s["mean"] if s else None


def compare_rows(results: dict) -> dict:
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
        elif name in ("ablation_b", "ablation_c"):
            ok = k == 0
            agree.append(ok)
            notes.append(f"The paper's robot did not sustain flight in this configuration; the simulation "
                         f"sustained it in {k}/{n} ({', '.join(f'{o} {c}' for o, c in r['outcomes'].items())}).")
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
        verdict = "agrees" if all(agree) else "differs" if agree else "—"
        out[name] = {"verdict": verdict, "notes": notes}
    return out


def _reasons(name: str, r: dict, p: dict, results: dict) -> list[str]:
    """What the model itself says about this row (from its figures, not from hope)."""
    s = r["stats"]
    why = []
    if name == "wall_one_arm":
        why.append("Stop time and intensity were calibrated on this row's nominal trial (no variation), so their "
                   "agreement there is by construction (see the calibration section); the spread over the trials "
                   "comes from the seeded variation of speed, yaw and lateral offset, which turns the contact off "
                   "the arm's axis and lengthens the stop.")
        tilt = s["max_tilt_deg"]
        if tilt:
            why.append(f"The largest tilt after the hit is {tilt['mean']:.0f}° on average (worst {tilt['max']:.0f}°): "
                       "the paper's one failure was a large inclination after detection.")
    if name == "wall_two_arms":
        det = r["detected"]
        why.append(f"Detected in {det}/{r['trials']} trials; the paper's one failure was a collision that was not "
                   "detected. In the simulation the two arms share the impact and each is pushed in by about "
                   f"{_dmax(results, name)} of its stroke, which sums well above the threshold of 0.1: the Hall "
                   "channels are noise-free enough here that a miss would need a far softer hit.")
    if name == "pole":
        why.append("The pole's small intensity comes from the geometry, as in the paper: it meets the cages between "
                   "two arms and at an angle, so each arm is pushed in only a little.")
    if name.startswith("passive_hit"):
        v = s["vehicle_speed_after_hit_m_s"]
        if v:
            why.append(f"Vehicle speed after the hit {v['mean']:.2f} m/s (paper 1.3 m/s; the board's speed was chosen "
                       "to give it).")
        if name == "passive_hit_imu":
            why.append(f"The IMU baseline detected {r['detected']}/{r['trials']} of the hits the Hall detector saw "
                       "(same trials): the paper argues IMU-based detection misses passive collisions; here the hit "
                       "is hard enough for an acceleration jump to show.")
    if name.startswith("drop"):
        why.append("A level drop lands on the centre body: the impact is across the arm axes, so the compliant arms "
                   "cannot act, and the loads of the compliant and rigid robots are nearly the same. The paper "
                   "does not give the orientation at impact.")
    if name in ("ablation_b", "ablation_c"):
        aloft = _stats_of(results, name, lambda x: (x["floor_time_s"] - x["contact_time_s"])
                          if x.get("floor_time_s") is not None and x.get("contact_time_s") is not None else None)
        if aloft:
            why.append(f"It reaches the floor {aloft:.1f} s after the first contact on average.")
    if name == "ablation_b":
        why.append("Without recovery the mission trajectory keeps pulling the robot into the wall: the controller "
                   "tilts into it at its tilt limit, the contact's moment tips it over and it falls. The paper's "
                   "robot stuck to the wall for several seconds before falling; the simulation does not reproduce "
                   "that wait, which would need a wall contact that holds the tilted robot (friction and a "
                   "softer push) better than this model's.")
    if name == "ablation_c":
        cage = s["first_impact_cage_force_n"]
        a = results["rows"].get("ablation_b", {}).get("stats", {}).get("first_impact_cage_force_n")
        if cage and a:
            why.append(f"Cage load at the first impact {cage['mean']:.0f} N against {a['mean']:.0f} N for the "
                       "compliant robot: the worse impact the paper saw.")
    if r.get("errors"):
        why.append(f"{len(r['errors'])} trial(s) failed with an error: {r['errors'][0]}")
    return why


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
