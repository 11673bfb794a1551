"""The ``arq-bench spec`` commands: ``diff`` (what changed against another spec, and what a changed
spec still claims that is no longer true; ``--fix`` rewrites that) and ``summary`` (one page of
what the prototype is).

``spec diff`` exits 0 when nothing is flagged, 1 when something is (a finding, not bad input);
bad input is one line and exit 2 (``ArqError``), as everywhere.
"""

from __future__ import annotations

import json
import math

from .common import _rel, _workspace, json_arg, project_arg, spec_arg


def _clean(o):
    if isinstance(o, float) and not math.isfinite(o):
        return None
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    return o


def _cmd_diff(args) -> int:
    from ..spec import load_spec
    from ..spec.diff import diff_specs, fix, report_lines
    from ..workspace import packaged, workspace_of

    ws = _workspace(args)
    new_path = ws.spec_path(args.new)
    old_path = ws.spec_path(args.against) if args.against else packaged().default_spec
    old_label = _rel(old_path) if args.against else "the paper ARQ (arq_bench/paper_arq/cad/arq.toml)"
    new, old = load_spec(new_path), load_spec(old_path)
    result = diff_specs(new, old)
    rewritten = []
    if args.fix and result.flagged:
        home = workspace_of(new_path)
        if home is not None:
            home.check_writable(f"spec diff --fix {new_path}")
        rewritten = fix(new_path, result, old_label)
    if args.json:
        print(json.dumps(_clean({**result.as_dict(), "rewritten": [f for f, _ in rewritten]}), indent=2))
    else:
        print("\n".join(report_lines(result, _rel(new_path), old_label)))
        for f, note in rewritten:
            print(f"rewrote {f} as assumed: {note}")
        if rewritten:
            print(f"wrote {_rel(new_path)}: {len(rewritten)} numbers now assumed, their values unchanged")
    return 0 if not result.flagged or rewritten else 1


def _cmd_summary(args) -> int:
    from ..report.summary import summarise, summary_lines
    from ..spec import load_spec

    path = _workspace(args).spec_path(args.spec)
    s = summarise(load_spec(path))
    s["spec"] = _rel(path)
    if args.json:
        print(json.dumps(_clean(s), indent=2))
    else:
        print("\n".join(summary_lines(s)))
    return 0


def add_parser(sub, parser_class) -> None:
    """Add ``spec`` and its sub-commands to the top-level sub-parsers."""
    spec = sub.add_parser("spec", help="compare prototype specs and summarise one")
    ssub = spec.add_subparsers(dest="spec_command", required=True, parser_class=parser_class)
    d = ssub.add_parser("diff", help="every changed number with its source and tolerance; flags a changed number "
                        "that still claims its old provenance and a derived or calibrated one whose inputs changed")
    d.add_argument("new", metavar="NEW", help="the spec to check: a name in the workspace's cad/ or a path")
    d.add_argument("--against", metavar="OLD", help="the spec it was made from (default: the paper ARQ)")
    d.add_argument("--fix", action="store_true", help="rewrite NEW's flagged numbers as assumed, with a note "
                   "saying what they were (their values unchanged)")
    json_arg(d)
    project_arg(d)
    d.set_defaults(func=_cmd_diff)
    s = ssub.add_parser("summary", help="one page: mass properties, thrust, hover power and endurance, and the "
                        "designed parts' margins")
    spec_arg(s)
    json_arg(s)
    project_arg(s)
    s.set_defaults(func=_cmd_summary)
