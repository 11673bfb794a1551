"""The ``arq-bench log`` commands: inspect and events, on a robot's log (PX4 ULog, ROS 1 / ROS 2
bag, CSV).

``inspect`` lists the topics (or the CSV's columns) with their message types, rates, time spans
and gaps, and which topic and fields the mapping found for each bench channel; ``events`` lists
the collisions, free falls, landings, hovers and arming changes (:mod:`arq_bench.logs.events`).
The mapping is ``--mapping FILE``, else the workspace's ``[log.mapping]``, else the defaults
(:mod:`arq_bench.logs.mapping`). Text by default, ``--json`` for machines; a bad log or mapping:
one line naming the file and the topic or field, exit 2.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from ..logs.events import Thresholds, find_events
from ..logs.mapping import QUANTITIES, Mapping, load_mapping, resolve
from ..logs.read import GAP_PERIODS, Log, read_log
from ..workspace import MARKER, current, find_root
from .args import check_output, output_dir, real, whole
from .common import _prototype, _rel, _workspace, json_arg, project_arg, set_arg, spec_arg


def _mapping(args) -> Mapping:
    """``--mapping``, else the ``[log.mapping]`` of the workspace (``--project``, else found from the
    current folder up; no workspace: the defaults, and no note: a log needs none)."""
    marker = None
    if args.mapping is None:
        if args.project is not None:
            marker = current(args.project).root / MARKER
        elif (root := find_root(Path.cwd())) is not None:
            marker = root / MARKER
    return load_mapping(args.mapping, workspace_marker=marker)


def _read(args) -> tuple[Log, Mapping]:
    mapping = _mapping(args)
    return read_log(args.file, time_column=mapping.time_column), mapping


def _num(x, nd=3):
    return None if x is None or (isinstance(x, float) and not math.isfinite(x)) else round(float(x), nd)


def _fields_text(fields: list[str]) -> str:
    if len(fields) <= 4:
        return ", ".join(fields)
    return f"{fields[0]} .. {fields[-1]} ({len(fields)})"


def inspect_data(log: Log, mapping: Mapping) -> dict:
    """What ``log inspect`` prints, as a dict (the ``--json`` output)."""
    channels = resolve(log, mapping)
    lo, hi = log.span_s
    topics = []
    for t in log.topics:
        gap, n_gaps = t.gaps()
        topics.append({"name": t.name, "instance": t.instance, "type": t.type, "messages": t.count,
                       "rate_hz": _num(t.rate_hz, 2), "start_s": _num(t.t[0]), "end_s": _num(t.t[-1]),
                       "largest_gap_s": _num(gap, 4), "gaps": n_gaps, "fields": len(t.fields)})
    return {"file": str(log.path), "format": log.format, "origin_s": log.origin_s,
            "start_s": _num(lo), "end_s": _num(hi), "notes": list(log.notes), "mapping": mapping.source,
            "gap_periods": GAP_PERIODS, "topics": topics,
            "channels": {name: ({"topic": c.topic, "type": c.type, "rate_hz": _num(c.rate_hz, 2), "frame": c.frame,
                                 "fields": c.fields} if (c := channels.get(name)) is not None else None)
                         for name in QUANTITIES}}


def cmd_inspect(args) -> int:
    log, mapping = _read(args)
    data = inspect_data(log, mapping)
    if args.json:
        print(json.dumps(data, indent=2))
        return 0
    print(f"{data['file']}: {log.format}, {len(log.topics)} topics, {data['start_s']:.3f} .. {data['end_s']:.3f} s")
    for note in log.notes:
        print(f"note: {note}")
    w = max(len(t["name"]) + (4 if t["instance"] else 0) for t in data["topics"])
    show_type = any(t["type"] != t["name"] for t in data["topics"])  # a ULog's type is its topic's name
    wt = max(len(t["type"]) for t in data["topics"]) if show_type else 0
    head = f"{'type':<{wt}}  " if show_type else ""
    print(f"{'topic':<{w}}  {head}{'msgs':>7}  {'rate Hz':>8}  {'start s':>9}  {'end s':>9}  "
          f"{'max gap s':>9}  gaps>{GAP_PERIODS:g}T")
    for t in data["topics"]:
        name = t["name"] + (f" [{t['instance']}]" if t["instance"] else "")
        rate = f"{t['rate_hz']:.2f}" if t["rate_hz"] is not None else "-"
        gap = f"{t['largest_gap_s']:.4f}" if t["largest_gap_s"] is not None else "-"
        kind = f"{t['type']:<{wt}}  " if show_type else ""
        print(f"{name:<{w}}  {kind}{t['messages']:>7}  {rate:>8}  {t['start_s']:>9.3f}  "
              f"{t['end_s']:>9.3f}  {gap:>9}  {t['gaps']:>6}")
    print(f"bench channels ({mapping.source}; ENU world, FLU body):")
    for name, c in data["channels"].items():
        if c is None:
            print(f"  {name:<13} not found")
            continue
        what = "; ".join(f"{q}: {_fields_text(f)}" for q, f in c["fields"].items())
        frame = f", from {c['frame']}" if c["frame"] else ""
        print(f"  {name:<13} {c['topic']} ({what}){frame}, {c['rate_hz']} Hz")
    return 0


def cmd_events(args) -> int:
    log, mapping = _read(args)
    thresholds = Thresholds.from_mapping(mapping)
    events = find_events(log, mapping, thresholds)
    if args.json:
        print(json.dumps({"file": str(log.path), "mapping": mapping.source,
                          "thresholds": thresholds.__dict__, "events": [e.as_dict() for e in events]}, indent=2))
        return 0
    print(f"{log.path}: {len(events)} events ({mapping.source})")
    print(f"{'#':>3}  {'event':<10} {'t s':>9} {'end s':>9}  {'speed m/s':>9}  {'direction (ENU)':<24} "
          f"{'peak m/s2':>9}  sources; detail")
    for i, e in enumerate(events, start=1):
        speed = f"{e.approach_speed_m_s:.3f}" if e.approach_speed_m_s is not None else "-"
        direction = ("(" + ", ".join(f"{c:+.2f}" for c in e.approach_direction) + ")"
                     if e.approach_direction is not None else "-")
        peak = f"{e.peak_accel_m_s2:.2f}" if e.peak_accel_m_s2 is not None else "-"
        extra = "; ".join(x for x in (e.detail, f"peak force {e.peak_force_n:.1f} N" if e.peak_force_n else "") if x)
        print(f"{i:>3}  {e.kind:<10} {e.t_s:>9.3f} {e.end_s:>9.3f}  {speed:>9}  {direction:<24} {peak:>9}  "
              f"{'+'.join(e.sources)}" + (f"; {extra}" if extra else ""))
    return 0


def _figure_text(value, unit: str, figure: str, signed: bool = False) -> str:
    if value is None:
        return "-"
    sign = "+" if signed else ""
    if figure == "stop_time_s":
        return f"{value * 1e3:{sign}.1f} ms"
    if unit == "s":
        return f"{value:{sign}.3f} s"
    return f"{value:{sign}.3f}" if unit == "" else f"{value:{sign}.2f} {unit}"


def cmd_compare(args) -> int:
    """``log compare``: the log's collision beside the bench's trial under its conditions
    (:mod:`arq_bench.logs.compare`); the figure and the table's JSON into ``-o DIR``."""
    from ..logs.compare import check_approach, compare_log, plot_comparison
    from ..rigs.scenario import load_scenario, parse_override

    ws = _workspace(args)
    scenario = load_scenario(args.scenario, dict(parse_override(o) for o in args.set or []), ws)
    check_approach(scenario)
    prototype = _prototype(args, ws, scenario)
    prototype.check_built(scenario.vehicle.variant, scenario)
    log, mapping = _read(args)
    out = check_output(args.out or ws.results_dir / f"compare-{Path(args.file).stem}-event{args.event}", "-o",
                       folder=True)
    cmp = compare_log(log, args.event, scenario, prototype.spec, mapping=mapping, mass_kg=args.mass, seed=args.seed,
                      urdf_dir=prototype.urdf_dir)
    data = cmp.as_dict()
    out.mkdir(parents=True, exist_ok=True)
    figure = plot_comparison(cmp, out / "compare.png")
    data["figure"] = str(figure)
    (out / "compare.json").write_text(json.dumps(data, indent=2) + "\n")
    if args.json:
        print(json.dumps(data, indent=2))
        return 0
    lc, bc, o = cmp.log_conditions, cmp.bench_conditions, cmp.overrides
    print(f"{log.path}: event #{args.event}, a collision at {lc.t_contact_s:.3f} s "
          f"(the normal from the {lc.normal_from}'s deceleration)")
    print(f"  log:   approach {lc.speed_m_s:.3f} m/s at {lc.approach_angle_deg:+.1f} deg from the deceleration's "
          f"direction, heading {lc.yaw_deg if lc.yaw_deg is not None else float('nan'):+.1f} deg from it")
    print(f"  flown: {cmp.scenario} (seed {cmp.seed}, {cmp.mass_kg:.3f} kg): "
          f"speed {o['conditions.speed_m_s']:.3f} m/s, "
          f"approach_angle {o['conditions.approach_angle_deg']:+.2f} deg, yaw "
          f"{o.get('conditions.yaw_deg', scenario.conditions.yaw_deg):+.2f} deg "
          f"(the normal's bias {cmp.normal_bias_deg:+.2f} deg; {len(cmp.normal_biases)} short "
          f"trial{'s' if len(cmp.normal_biases) != 1 else ''})")
    print(f"  bench: approach {bc.speed_m_s:.3f} m/s at {bc.approach_angle_deg:+.1f} deg from the deceleration's "
          f"direction, heading {bc.yaw_deg if bc.yaw_deg is not None else float('nan'):+.1f} deg from it; "
          f"outcome {cmp.outcome}")
    print(f"  {'figure':<18} {'log':>11} {'bench':>11} {'bench-log':>11} {'relative':>9}   bench's own summary")
    for r in data["figures"]:
        rel = f"{r['relative'] * 100:+.1f} %" if r["relative"] is not None else "-"
        f, u = r["figure"], r["unit"]
        print(f"  {r['label']:<18} {_figure_text(r['log'], u, f):>11} {_figure_text(r['bench'], u, f):>11} "
              f"{_figure_text(r['difference'], u, f, True):>11} {rel:>9}   {_figure_text(r['bench_summary'], u, f)}")
    print("  largest d per arm: log " + " ".join(f"{d:.3f}" for d in cmp.log_figures.max_d)
          + ", bench " + " ".join(f"{d:.3f}" for d in cmp.bench_figures.max_d))
    print(f"figure: {_rel(figure)}")
    return 0


def _add_compare(lsub, parser_class) -> None:
    p = lsub.add_parser("compare", help="fly the bench's trial under a log's collision (speed, approach angle, yaw, "
                                        "mass) and put the two side by side: a figure and the paper's figures")
    p.add_argument("file", metavar="FILE", help="a .ulg, a ROS 1 .bag, a ROS 2 bag (folder, .db3 or .mcap), a .csv")
    p.add_argument("--event", required=True, type=whole(1), metavar="N", help="the collision's number in `log events`")
    p.add_argument("--scenario", required=True, metavar="S",
                   help="an approach scenario (a rig of wall, pole, unstructured) by name or path")
    spec_arg(p, "the robot flown (and whose arm angles the log's C_B and Psi_B are computed with)")
    p.add_argument("--mass", type=real(gt=0), metavar="KG",
                   help="fly the spec's robot at this mass (its battery's mass changed; e.g. from `calibrate`)")
    p.add_argument("--seed", type=whole(0), help="the trial's seed (default: the scenario's trials.seed)")
    set_arg(p, "override a scenario field (e.g. trials.duration_s=4)")
    p.add_argument("-o", "--out", type=output_dir, metavar="DIR",
                   help="where compare.png and compare.json go (default: the workspace's results/compare-FILE-eventN)")
    p.add_argument("--mapping", metavar="TOML", help="the mapping ([log.mapping] table; default: the "
                                                     "workspace's arq-bench.toml, else the defaults)")
    project_arg(p)
    json_arg(p)
    p.set_defaults(func=cmd_compare)


def add_parser(sub, parser_class) -> None:
    """Add ``log`` and its sub-commands to the top-level sub-parsers."""
    log = sub.add_parser("log", help="a robot's log (PX4 ULog, ROS bag, CSV): its topics, channels and events")
    lsub = log.add_subparsers(dest="log_command", required=True, parser_class=parser_class)
    for name, func, what in (
            ("inspect", cmd_inspect, "the log's topics (types, rates, time span, gaps) and the bench channels the "
                                     "mapping finds in it"),
            ("events", cmd_events, "collisions, free falls, landings, hovers, arming: time, approach speed and "
                                   "direction, peak acceleration")):
        p = lsub.add_parser(name, help=what)
        p.add_argument("file", metavar="FILE", help="a .ulg, a ROS 1 .bag, a ROS 2 bag (folder, .db3 or .mcap), a .csv")
        p.add_argument("--mapping", metavar="TOML", help="the mapping ([log.mapping] table; default: the "
                                                         "workspace's arq-bench.toml, else the defaults)")
        project_arg(p)
        json_arg(p)
        p.set_defaults(func=func)
    _add_compare(lsub, parser_class)
