"""The ``arq-bench springs`` commands: size, chart, identify, verify.

Text tables by default, ``--json`` for machines. Bad input: one line naming the field, exit 2
(``ArqError``); a trace the fitted model does not explain (``identify --trace``: one line, no
number), no spring that meets every constraint (``size``) or a rig that disagrees
beyond the tolerance, where the hard stop is not reached, with the prediction of the linear model
on the cage of the spec's contact parameters (``verify``; the sizing's own whole-hoop cage is
shown beside it, on the safe side), or a verify flight that never touched the wall: exit 1.
``size``, ``chart`` and ``verify --recommended`` recommend by default the spring that keeps every
constraint over the spring's tolerance (:mod:`arq_bench.springs.robust`; ``--nominal``: at its
nominal values only), and say how far it may move.
"""

from __future__ import annotations

import json
import math
import shlex
import sys

from ..errors import ArqError
from ..spec.schema import GRAVITY_M_S2
from .args import output_file, real, whole
from .common import _rel, _workspace, json_arg, project_arg, spec_arg


def _json(obj) -> str:
    def default(o):
        if hasattr(o, "tolist"):
            return o.tolist()
        if hasattr(o, "item"):
            return o.item()
        return str(o)

    def clean(o):
        if isinstance(o, float) and not math.isfinite(o):
            return None
        if isinstance(o, dict):
            return {k: clean(v) for k, v in o.items()}
        if isinstance(o, (list, tuple)):
            return [clean(v) for v in o]
        return o

    return json.dumps(clean(json.loads(json.dumps(obj, default=default))), indent=2)


SPEED = real(gt=0, le=30)
"""A collision speed, m/s: beyond 30 m/s no multirotor flies into a wall to size a spring for."""


def add_request_args(p) -> None:
    """The sizing request's options (each overrides what the spec gives)."""
    spec_arg(p)
    project_arg(p)
    p.add_argument("--speed", type=SPEED,
                   help="target collision speed, m/s (default: the paper's wall test, 2.58 one arm, 1.92 two)")
    p.add_argument("--mass", type=real(gt=0, le=100), help="vehicle mass, kg (default: the spec's model)")
    p.add_argument("--sliding-mass", type=real(gt=0, le=10),
                   help="sliding part of one arm, kg (default: the spec's arm link)")
    p.add_argument("--stroke", type=real(gt=0, le=0.5), help="absorber travel, m (default: the spec's)")
    p.add_argument("--contact", choices=("one_arm", "two_arms"), help="arms in contact (default one_arm)")
    p.add_argument("--cage-stiffness", type=real(gt=0),
                   help="the cage's own stiffness in series, N/m (default: the series estimate, 4.4 kN/m)")
    p.add_argument("--cage-damping", type=real(ge=0),
                   help="the cage's damping in parallel, N s/m (default 0: a lossless cage)")
    p.add_argument("--spec-cage", action="store_true",
                   help="the cage as the rig builds it from the spec (its collision spheres, each a point of the "
                        "spec's contact stiffness and damping) instead of the whole-hoop estimate")
    p.add_argument("--wall-friction", type=real(ge=0, le=2),
                   help="friction of the cages on the wall against their sliding along it (two arms; default 0, "
                        "a slippery wall, where the arms go in furthest)")
    p.add_argument("--detect-from", type=real(gt=0, le=30),
                   help="slowest one-arm collision that must still be detected, m/s (default: the spec's "
                        "detection.detect_from_m_s, 0.5)")
    p.add_argument("--stroke-margin", type=real(ge=0, lt=1), help="share of the stroke kept free (default 0.1)")
    p.add_argument("--zeta", type=real(gt=0), nargs=2, metavar=("LOW", "HIGH"),
                   help="damping-ratio band (default 0.2 0.8)")
    p.add_argument("--preload-safety", type=real(gt=0), help="preload / largest free-flight axial load (default 2)")
    p.add_argument("--return-limit", type=real(gt=0), help="arm return time limit, s (default 1)")


def spec_path_of(args):
    """The workspace of the command and the spec file it names."""
    ws = _workspace(args)
    return ws, ws.spec_path(args.spec)


def request_of(args):
    from ..spec import load_spec
    from ..springs.design import request_from_spec

    _, path = spec_path_of(args)
    spec = load_spec(path)
    for name in ("speed", "mass", "sliding_mass", "stroke", "cage_stiffness", "detect_from"):
        v = getattr(args, name, None)
        if v is not None and not v > 0:
            raise ArqError(f"springs: --{name.replace('_', '-')} = {v!r}: must be positive")
    req = request_from_spec(spec, speed_m_s=args.speed, vehicle_mass_kg=args.mass, sliding_mass_kg=args.sliding_mass,
                            stroke_m=args.stroke, contact=args.contact, cage_stiffness_n_m=args.cage_stiffness,
                            cage_damping_n_s_m=args.cage_damping,
                            stroke_margin=args.stroke_margin, zeta_band=tuple(args.zeta) if args.zeta else None,
                            preload_safety=args.preload_safety, return_limit_s=args.return_limit,
                            wall_friction=args.wall_friction, detect_from_m_s=args.detect_from)
    if getattr(args, "spec_cage", False):
        if args.cage_stiffness is not None or args.cage_damping is not None:
            raise ArqError("springs: --spec-cage and --cage-stiffness/--cage-damping: choose one cage")
        from dataclasses import replace

        from ..springs.design import spec_cage_points

        req = replace(req, cage_points=spec_cage_points(spec, req.impact_angle_deg),
                      detection_cage_points=spec_cage_points(spec, 0.0) if req.impact_angle_deg else ())
    return spec, req


def _fmt(v, scale=1.0, f=".1f"):
    return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v * scale, f)


def recommendation_of(args, spec, req, suggest: bool = True):
    """The spring a command recommends: by default the one that keeps every constraint over the
    spring's tolerance (:func:`~arq_bench.springs.robust.recommend_robust`), with ``--nominal``
    the one that meets them at its nominal values only. Returns ``(recommendation, robust)``,
    ``robust`` None under ``--nominal``."""
    if getattr(args, "nominal", False):
        from ..springs.design import recommend

        return recommend(req, suggest=suggest), None
    from ..springs.robust import recommend_robust, spring_tolerance

    rr = recommend_robust(req, spring_tolerance(spec), suggest=suggest)
    return rr.recommendation, rr


def _pct(move: dict) -> str:
    return f"{move['rel'] * 100:.1f} % ({move['fails']} fails)"


def print_robustness(rr) -> None:
    """How far the recommended spring may be off (``springs size``, ``springs chart``)."""
    r, t = rr.robustness, rr.robustness.tolerance
    print(f"tolerance: stiffness ±{t.stiffness_rel * 100:g} % ({t.stiffness_from}), damping "
          f"±{t.damping_rel * 100:g} % ({t.damping_from})")
    for key, label in (("stiffness_n_m", "stiffness"), ("damping_n_s_m", "damping")):
        m = r.moves[key]
        down = "no limit within -95 %" if m["down"]["rel"] is None else _pct(m["down"])
        up = "no limit within +400 %" if m["up"]["rel"] is None else _pct(m["up"])
        print(f"  {label:9s} may move down {down}, up {up}")
    w = r.worst
    box = (f"every constraint holds at all {len(r.points)} points of the tolerance box (corners and edges); "
           f"the closest: {w['worst']} {w['margin'] * 100:+.1f} % at stiffness {w['stiffness_n_m']:.0f} N/m, "
           f"damping {w['damping_n_s_m']:.1f} N s/m") if r.holds else (
        f"{sum(not p['feasible'] for p in r.points)} of the {len(r.points)} points of the tolerance box fail; the "
        f"worst: {w['worst']} {w['margin'] * 100:+.1f} % at stiffness {w['stiffness_n_m']:.0f} N/m, damping "
        f"{w['damping_n_s_m']:.1f} N s/m")
    print(f"  {box}")
    if not rr.robust:
        n = rr.nominal.design.spring
        held = ("the spring that holds over the largest share of it" if rr.held_share else
                "the nominal optimum (no share of the tolerance can be held)")
        print(f"note: no spring keeps every constraint over the spring's tolerance ({rr.why}); recommended: {held} "
              f"(the nominal optimum, {n.stiffness_n_m:.0f} N/m, {n.damping_n_s_m:.1f} N s/m, {n.preload_n:.2f} N, "
              "sits on its constraints at +0 %: `--nominal`); a spring of a tighter tolerance (written in the spec: "
              "tolerance = ...) holds over more of its box")


def _print_design(rec) -> None:
    d, r, req = rec.design, rec.design.response, rec.request
    sp, pa, m = d.spring, d.per_arm, d.modes
    print(f"request: {req.vehicle_mass_kg:.3f} kg vehicle, {req.sliding_mass_kg * 1e3:.1f} g sliding per arm, "
          f"stroke {req.stroke_m * 1e3:.1f} mm, {req.speed_m_s:.2f} m/s, {req.contact.replace('_', ' ')}, "
          + (f"the spec's cage ({len(req.cage_points)} contact points)" if req.cage_points else
             f"cage {req.cage_stiffness_n_m / 1e3:.2f} kN/m, {req.cage_damping_n_s_m:g} N s/m in series"))
    head = "recommended spring" if rec.feasible else "no spring meets every constraint; least bad"
    print(f"{head}: stiffness {sp.stiffness_n_m:.0f} N/m, damping {sp.damping_n_s_m:.1f} N s/m, "
          f"preload {sp.preload_n:.2f} N")
    ar = m["arm_return"]
    print(f"  arm return mode        wn {ar['wn_rad_s']:.0f} rad/s ({ar['wn_rad_s'] / 2 / math.pi:.1f} Hz), "
          f"zeta {ar['zeta']:.2f}, 2 % settling {ar['settling_time_s'] * 1e3:.1f} ms (control.step_info)")
    cm = ", ".join(f"{x['wn_rad_s']:.0f} rad/s zeta {x['zeta']:.2f}" for x in m["contact"])
    print(f"  contact modes          {cm} (control.damp)")
    print(f"  peak compression       {pa['peak_compression_m'] * 1e3:.2f} mm of {req.stroke_m * 1e3:.1f} mm "
          f"(margin {pa['stroke_margin_m'] * 1e3:.2f} mm){'  HARD STOP REACHED' if r.hard_stop_reached else ''}")
    print(f"  peak absorber force    {pa['peak_absorber_force_n']:.1f} N;  "
          f"peak cage force {pa['peak_cage_force_n']:.1f} N")
    g = r.peak_deceleration_m_s2 / GRAVITY_M_S2
    print(f"  peak body deceleration {r.peak_deceleration_m_s2:.1f} m/s2 ({g:.1f} g)")
    print(f"  time to full stop      {_fmt(r.full_stop_s, 1e3)} ms;  "
          f"contact duration {_fmt(r.contact_duration_s, 1e3)} ms")
    print(f"  rebound                {_fmt(r.rebound_speed_m_s, 1, '.2f')} m/s "
          f"(restitution {_fmt(r.restitution, 1, '.2f')}"
          + ("; a lossless cage is an upper bound)" if not req.cage_points and not req.cage_damping_n_s_m else ")"))
    print(f"  arm back at nominal    {_fmt(r.return_time_s, 1e3)} ms after contact")
    dr = pa["detectable"]
    print(f"  detected               one arm from {_fmt(dr['from_m_s'], 1, '.2f')} m/s (d {dr['threshold']:g}), "
          f"with margin from {_fmt(dr['with_margin_from_m_s'], 1, '.2f')} m/s (d {dr['margin_threshold']:g}); "
          f"hard stop from {_fmt(dr['hard_stop_from_m_s'], 1, '.2f')} m/s ({req.contact.replace('_', ' ')})")
    hr = pa.get("detection_reading")
    if hr and hr["count"] is not None:
        print(f"  Hall chain reading     a {req.detect_from_m_s:g} m/s one-arm bump peaks at "
              f"{hr['peak_compression_m'] * 1e3:.2f} mm, {hr['sampled_peak_m'] * 1e3:.2f} mm as sampled: count "
              f"{hr['count']} (rest {hr['rest_count']} + {hr['counts_above_rest']}), d {hr['d']:.3f}")
    ff = rec.free_flight
    print(f"  free-flight axial load {ff['total_n']:.3f} N (centrifugal at {ff['rate_perp_rad_s']:.2f} rad/s; "
          f"thrust-cap axial {ff['thrust_cap_axial_n']:.2f} N): "
          f"preload margin x{sp.preload_n / max(ff['total_n'], 1e-12):.1f}")
    print("constraints:")
    for c in d.constraints:
        mark = "ok  " if c.ok else "FAIL"
        tag = "  <- binds" if c in d.binding else ""
        print(f"  {mark} {c.name:20s} {c.value:10.4g} {c.sense} {c.limit:<10.4g} {c.unit:2s} "
              f"({c.margin * 100:+.1f} %) {c.what}{tag}")
    if rec.feasible:
        names = ", ".join(c.name for c in d.binding) or "none within 3 %"
        print(f"binding: {names}")


def _options_of(args) -> list[str]:
    """The request options given on the command line, for the provenance note."""
    out = []
    for name in ("speed", "mass", "sliding_mass", "stroke", "contact", "cage_stiffness", "cage_damping",
                 "wall_friction", "detect_from", "stroke_margin", "preload_safety", "return_limit"):
        v = getattr(args, name, None)
        if v is not None:
            out += [f"--{name.replace('_', '-')}", shlex.quote(str(v))]
    if getattr(args, "zeta", None):
        out += ["--zeta", *map(str, args.zeta)]
    if getattr(args, "spec_cage", False):
        out.append("--spec-cage")
    return out


def cmd_size(args) -> int:
    from ..model.urdf import build
    from ..springs.chart import design_grid, plot_chart
    from ..springs.specfile import write_springs

    spec, req = request_of(args)
    if args.write:  # refused before the work if the spec may not be written
        from ..workspace import home_of
        from .args import check_output

        path = spec_path_of(args)[1]
        home_of(path).check_writable(f"springs size --write {path}")
        check_output(path, "springs size --write")
    rec, rr = recommendation_of(args, spec, req)
    out = rec.as_dict()
    if rr is not None:
        out["robustness"] = rr.as_dict()
    if args.chart:
        grid = design_grid(rec)
        path = plot_chart(rec, grid, args.chart)
        out["chart"] = str(path)
    if not args.json:
        _print_design(rec)
        if rr is not None:
            print_robustness(rr)
    if not rec.feasible:
        worst = min(rec.design.violated, key=lambda c: c.margin)
        s = rec.suggestions
        fix = []
        if s.get("stroke_m"):
            fix.append(f"a stroke of {s['stroke_m'] * 1e3:.1f} mm (now {req.stroke_m * 1e3:.1f})")
            rest_d = s.get("stroke_hall_rest_d")
            if rest_d is not None and rest_d >= req.detection_threshold:
                fix[-1] += (f" with a Hall chain redesigned for it (at that stroke it reads d {rest_d:.3f} at rest, "
                            f"not below the threshold {req.detection_threshold:g}: a larger magnet or a smaller "
                            "geometry.hall_gap_at_full_stroke_m)")
        if s.get("speed_m_s"):
            fix.append(f"a speed of at most {s['speed_m_s']:.2f} m/s (now {req.speed_m_s:.2f})")
        if s.get("detect_from_m_s"):
            fix.append(f"detecting from {s['detect_from_m_s']:.2f} m/s (now {req.detect_from_m_s:.2f})")
        msg = (f"infeasible: {', '.join(c.name for c in rec.design.violated)} violated; worst: {worst.name} "
               f"{worst.value:.4g} {worst.unit} against {worst.sense} {worst.limit:.4g} ({worst.margin * 100:+.0f} %)")
        rest = next((c for c in rec.design.violated if c.name == "hall at rest"), None)
        if rest is not None:  # no spring, stroke of its own or speed makes the chain read its rest
            msg += (f"; the Hall chain reads d {rest.value:.3f} at rest at this stroke, not below the threshold "
                    f"{rest.limit:g}: it needs a larger magnet, a smaller geometry.hall_gap_at_full_stroke_m or a "
                    "shorter stroke before any spring")
        if fix:
            msg += ("; then would work: " if rest is not None else "; would work: ") + " or ".join(fix)
        else:
            msg += "; neither 10x the stroke, 5 % of the speed nor detecting only at the speed itself helps"
        out["message"] = msg
        if args.json:
            print(_json(out))
        else:
            print(msg, file=sys.stderr)
        if args.write:
            print("not written: no feasible spring", file=sys.stderr)
        return 1
    if args.write:
        sp = rec.design.spring
        cmd = "arq-bench springs size " + " ".join(_options_of(args))
        note = (f"{cmd}: {req.speed_m_s:g} m/s {req.contact}, {req.vehicle_mass_kg:.3f} kg; binding: "
                f"{', '.join(c.name for c in rec.design.binding) or 'none'}")
        tolerances = None
        if rr is not None:  # the tolerance it was sized for, written with it (else "derived"'s default)
            from ..spec.tolerance import Tolerance

            t = rr.robustness.tolerance
            tolerances = {"stiffness_n_m": Tolerance(relative=t.stiffness_rel),
                          "damping_n_s_m": Tolerance(relative=t.damping_rel)}
        new = write_springs(path, {"stiffness_n_m": round(sp.stiffness_n_m, 1),
                                   "damping_n_s_m": round(sp.damping_n_s_m, 2),
                                   "preload_n": round(sp.preload_n, 2)}, "derived", note, tolerances)
        report = build(new)
        out["written"] = {"spec": str(path), "urdf": list(report.written)}
        if not args.json:
            print(f"wrote springs into {_rel(path)} (source = \"derived\")")
            for path in report.written:
                print(f"wrote {_rel(path)}")
    if args.json:
        print(_json(out))
    elif args.chart:
        print(f"wrote {_rel(out['chart'])}")
    return 0


def cmd_chart(args) -> int:
    from ..springs.chart import design_grid, plot_chart

    spec, req = request_of(args)
    rec, rr = recommendation_of(args, spec, req, suggest=False)
    grid = design_grid(rec, n=args.n)
    box = rr.robustness.tolerance if rr is not None else None
    path = plot_chart(rec, grid, args.output, tolerance=box)
    if args.json:
        print(_json({"chart": str(path), "recommended": rec.design.as_dict()["spring"], "grid": grid.as_dict(),
                     **({"robustness": rr.as_dict()} if rr is not None else {})}))
    else:
        print(f"{int(grid.feasible.sum())}/{grid.feasible.size} grid points feasible at preload {grid.preload_n:.2f} N")
        if rr is not None:
            print_robustness(rr)
        print(f"wrote {_rel(path)}")
    return 0


def _read_trace(path: str):
    import io

    import numpy as np

    from ..files import read_text

    text = read_text(path)
    try:
        data = np.genfromtxt(io.StringIO(text), delimiter=",", names=True)
    except ValueError as exc:
        raise ArqError(f"{path}: not a CSV of numbers ({exc})") from None
    names = data.dtype.names or ()
    if "t_s" not in names or "q_m" not in names:
        raise ArqError(f"{path}: needs columns t_s and q_m (time from contact, compression)")
    return data["t_s"], data["q_m"]


def cmd_identify(args) -> int:
    from ..spec import load_spec
    from ..springs.identify import RESIDUAL_LIMIT, fit_trace, identify_from_figures

    spec = load_spec(spec_path_of(args)[1])
    if args.trace:
        from ..springs.design import Spring, chain_of, request_from_spec

        if args.speed is None:
            raise ArqError("springs identify: --trace needs --speed (the impact speed)")
        if args.preload is not None and not args.preload >= 0:
            raise ArqError(f"springs identify: --preload = {args.preload!r}: must be non-negative")
        t, q = _read_trace(args.trace)
        req = request_from_spec(spec, speed_m_s=args.speed, cage_stiffness_n_m=args.cage_stiffness)
        sp = Spring.of_spec(spec)
        if args.preload is not None:
            sp = Spring(sp.stiffness_n_m, sp.damping_n_s_m, args.preload)
        chain = chain_of(req, sp)
        fit = fit_trace(t, q, args.speed, chain, params=("k", "c") if args.preload is not None else ("k", "c", "F0"))
        fit_what = (f"rms residual {fit.rms_residual_m * 1e3:.3f} mm, {fit.residual_ratio:.1f} x the trace's noise "
                    f"{fit.noise_m * 1e3:.3f} mm")
        if not fit.explained:
            msg = (f"{_rel(args.trace)}: refused: the model does not explain this trace ({fit_what}; more than "
                   f"{RESIDUAL_LIMIT:g} x): check --speed, --preload and --cage-stiffness")
            if args.json:
                out = {k: v for k, v in fit.as_dict().items() if k in (
                    "fitted", "rms_residual_m", "noise_m", "residual_ratio", "explained", "samples")}
                print(_json({"trace": args.trace, **out, "message": msg}))
            else:
                print(msg, file=sys.stderr)
            return 1
        if args.json:
            print(_json({"trace": args.trace, **fit.as_dict()}))
        else:
            se = fit.stderr
            f0 = (f"preload {fit.preload_n:.2f} N (+- {se['preload_n']:.2f})" if "preload_n" in se else
                  f"preload {fit.preload_n:.2f} N (given)")
            print(f"{_rel(args.trace)}: {fit.samples} samples at {args.speed:g} m/s")
            print(f"  stiffness {fit.stiffness_n_m:.0f} N/m (+- {se['stiffness_n_m']:.0f}), damping "
                  f"{fit.damping_n_s_m:.2f} N s/m (+- {se['damping_n_s_m']:.2f}), {f0}")
            print(f"  {fit_what}: explained")
        return 0
    idf = identify_from_figures(args.speed, args.stop_time, args.intensity, spec=spec)
    if args.json:
        print(_json(idf.as_dict()))
        return 0
    f, s, m, sv = idf.figures, idf.series, idf.model, idf.spec_value
    print(f"figures: {f['speed_m_s']:g} m/s, full stop {f['full_stop_s'] * 1e3:g} ms, intensity {f['intensity']:g} "
          f"({f['vehicle_mass_kg']:.3f} kg, stroke {f['stroke_m'] * 1e3:g} mm, preload {f['preload_n']:g} N)")
    print(f"series estimate: k_eff {s['k_eff']:.0f} N/m, peak force {s['peak_force']:.0f} N, "
          f"absorber {s['k_spring'] / 1e3:.1f} kN/m, cage {s['k_cage'] / 1e3:.2f} kN/m in series")
    if m:
        print(f"model fit (sliding mass, preload phase): absorber {m['k_spring'] / 1e3:.1f} kN/m, cage "
              f"{m['k_cage'] / 1e3:.2f} kN/m -> full stop {m['full_stop_s'] * 1e3:.1f} ms, "
              f"intensity {m['intensity']:.3f}")
    print("damping: not identifiable from a stop time and an intensity; the spec's "
          f"{f['damping_n_s_m']:g} N s/m is used")
    print(f"spec {_rel(sv['path'])}: springs.stiffness_n_m = {sv['stiffness_n_m']:g} ({sv['source']}: {sv['note']})")
    if "series estimate" in sv["note"]:
        print(f"  the spec's provenance names this series estimate; its value is the rig calibration started "
              f"from it (with contact.stiffness_n_m = {sv['cage_contact_stiffness_per_point_n_m']:g} N/m per point)")
    return 0


def cmd_verify(args) -> int:
    from ..checks.verify import VerificationFailed, verify
    from ..springs.design import Spring

    spec, req = request_of(args)
    sp = Spring(args.stiffness if args.stiffness is not None else spec.springs.stiffness_n_m,
                args.damping if args.damping is not None else spec.springs.damping_n_s_m,
                args.preload if args.preload is not None else spec.springs.preload_n)
    for name, v in (("stiffness", sp.stiffness_n_m), ("damping", sp.damping_n_s_m), ("preload", sp.preload_n)):
        if v < 0 or (name == "stiffness" and v == 0):
            need = "positive" if name == "stiffness" else "non-negative"
            raise ArqError(f"springs verify: --{name} = {v!r}: must be {need}")
    if args.recommended:
        rec, _ = recommendation_of(args, spec, req, suggest=False)
        sp = rec.design.spring
    ws, path = spec_path_of(args)
    try:
        v = verify(req, sp, spec_path=path, workspace=ws)
    except VerificationFailed as exc:  # a failed flight fails the verification: exit 1, not bad input's 2
        if args.json:
            print(_json({"spring": sp.__dict__, "speed_m_s": req.speed_m_s, "agrees": False, "message": str(exc)}))
        else:
            print(str(exc), file=sys.stderr)
        return 1
    if args.json:
        print(_json(v.as_dict()))
    else:
        print(f"wall rig ({req.contact.replace('_', ' ')}), nominal trial at {req.speed_m_s:.2f} m/s "
              f"(contact at {v.contact_speed_m_s:.2f} m/s), spring {sp.stiffness_n_m:.0f} N/m, "
              f"{sp.damping_n_s_m:.1f} N s/m, {sp.preload_n:.2f} N; outcome {v.outcome}")
        print(f"  {'quantity':18s} {'predicted':>10s} {'diff':>7s} {'spec cage':>10s} {'diff':>7s} {'simulated':>10s}")
        for r in v.rows:
            scale, unit = {"m": (1e3, "mm"), "s": (1e3, "ms")}.get(r["unit"], (1.0, ""))
            d = "-" if r["diff"] is None else f"{r['diff'] * 100:+.0f} %"
            d2 = "-" if r["diff_spec_cage"] is None else f"{r['diff_spec_cage'] * 100:+.0f} %"
            pred, sim = _fmt(r["predicted"], scale, ".2f"), _fmt(r["simulated"], scale, ".2f")
            pred2 = _fmt(r["predicted_spec_cage"], scale, ".2f")
            print(f"  {r['quantity']:18s} {pred:>10s} {d:>7s} {pred2:>10s} {d2:>7s} {sim:>10s} {unit}")
        for e in v.explanations:
            print(f"  - {e}")
    if not (v.hard_stop_sim or v.hard_stop_model) and not v.agrees_spec_cage:
        return 1
    return 0


def _nominal_arg(p) -> None:
    p.add_argument("--nominal", action="store_true",
                   help="recommend the spring that meets every constraint at its nominal values only (default: the "
                        "one that keeps them over the spring's tolerance, the spec's on springs.stiffness_n_m and "
                        "damping_n_s_m)")


def add_parser(sub, parser_class) -> None:
    """Add ``springs`` and its sub-commands to the top-level sub-parsers."""
    springs = sub.add_parser("springs", help="size, chart, identify and verify the arms' shock absorbers")
    ssub = springs.add_subparsers(dest="springs_command", required=True, parser_class=parser_class)
    s = ssub.add_parser("size", help="recommend stiffness, damping and preload for a prototype and a speed")
    add_request_args(s)
    s.add_argument("--write", action="store_true", help="put the spring into --spec and regenerate its URDFs")
    _nominal_arg(s)
    s.add_argument("--chart", metavar="PNG", type=output_file, help="also draw the design chart")
    json_arg(s)
    s.set_defaults(func=cmd_size)
    c = ssub.add_parser("chart", help="feasible region of stiffness and damping, as a picture")
    add_request_args(c)
    c.add_argument("-o", "--output", default="springs_chart.png", type=output_file,
                   help="PNG to write (default springs_chart.png)")
    c.add_argument("--n", type=whole(3, 201), default=19, help="grid points per axis (default 19; odd: the recommended "
                   "spring is the centre point)")
    json_arg(c)
    _nominal_arg(c)
    c.set_defaults(func=cmd_chart)
    i = ssub.add_parser("identify", help="absorber (and cage) stiffness from a measured contact")
    spec_arg(i, "prototype spec (masses, stroke, preload)")
    project_arg(i)
    i.add_argument("--speed", type=SPEED, help="impact speed, m/s (default: the paper's one-arm wall test)")
    i.add_argument("--stop-time", type=real(gt=0, le=10),
                   help="time from contact to full stop, s (default: the paper's)")
    i.add_argument("--intensity", type=real(gt=0), help="peak intensity C_B (default: the paper's)")
    i.add_argument("--trace", help="CSV with columns t_s, q_m (compression from first contact): fit k, c and the "
                   "preload; refused (exit 1) when the fit does not explain the trace")
    i.add_argument("--preload", type=real(ge=0), help="the preload for --trace, N: given, not fitted")
    i.add_argument("--cage-stiffness", type=real(gt=0), help="cage stiffness for --trace, N/m")
    json_arg(i)
    i.set_defaults(func=cmd_identify)
    v = ssub.add_parser("verify", help="run the wall rig with a spring and compare with the prediction")
    add_request_args(v)
    v.add_argument("--stiffness", type=real(gt=0), help="N/m (default: the spec's)")
    v.add_argument("--damping", type=real(ge=0), help="N s/m (default: the spec's)")
    v.add_argument("--preload", type=real(ge=0), help="N (default: the spec's)")
    v.add_argument("--recommended", action="store_true", help="verify what `springs size` recommends instead")
    _nominal_arg(v)
    json_arg(v)
    v.set_defaults(func=cmd_verify)
