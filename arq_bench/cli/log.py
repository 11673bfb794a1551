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
from .common import json_arg, project_arg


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
