"""``arq-bench validate``: the paper's experiments, and the validation report."""

from __future__ import annotations

import json
from pathlib import Path

from .args import check_output, output_dir
from .common import (
    _engine,
    _note,
    _reach,
    _rel,
    _report_reference,
    _workspace,
    json_arg,
    no_progress_arg,
    project_arg,
    scheduler_arg,
    spec_arg,
    uncertain_arg,
    workers_arg,
)


def _report_dir(args, ws, prototype) -> Path:
    if args.out:
        return Path(args.out)
    default = Path(prototype.spec.source_path).resolve() == ws.default_spec.resolve()
    return ws.results_dir / ("report" if default else f"report-{prototype.name}")


def _cmd_validate(args) -> int:
    from ..report.validate import run_validation
    from ..rigs.run import Prototype

    ws = _workspace(args)
    prototype = Prototype.of(ws, spec=args.spec)
    baseline = Prototype.of(ws, spec=args.baseline) if args.baseline else None
    _report_reference(prototype.spec)
    out = _report_dir(args, ws, prototype)
    check_output(out, "--out", folder=True)  # (the default too: before any work)
    _reach(args)
    if args.fresh and (out / "results.sqlite").exists():
        for suffix in ("", "-wal", "-shm"):
            p = out / f"results.sqlite{suffix}"
            if p.exists():
                p.unlink()
    with _engine(args) as engine:
        results = run_validation(out, prototype, ws, quick=args.quick, engine=engine, baseline=baseline,
                                 uncertain=args.uncertain)
    if baseline is None and not prototype.is_paper_arq:  # said once the campaign ran: a refusal stays one line
        _note(f"{prototype.name} is not the paper's ARQ (values hash {prototype.digest}): its rows are not judged "
              "against the paper's figures (another robot's); give --baseline SPEC to judge them against a "
              "prototype of your own")
    rows = results["rows"]
    from ..report.compare import compare_rows

    verdicts = compare_rows(results)
    if args.json:
        data = json.loads((out / "results.json").read_text(encoding="utf-8"))
        data["report_dir"] = str(out)
        print(json.dumps(data, indent=2))
        return 0
    for name, r in rows.items():
        line = f"{r['title']:45s} {r['successes']}/{r['trials']}  {verdicts[name]['verdict_text']}"
        if args.uncertain:
            u = results["uncertain"]["rows"][name]
            line += f"   (uncertain: {u['successes']}/{u['trials']})"
        if baseline is not None:
            b = results["baseline"]["rows"][name]
            line += f"   ({baseline.name}: {b['successes']}/{b['trials']})"
        print(line)
    print(f"wrote {_rel(out / 'report.md')}, {_rel(out / 'results.json')} and figures "
          f"({results['wall_s']:.0f} s)")
    return 0


def add_parser(sub, parser_class) -> None:
    """Add these commands to the top-level sub-parsers."""
    v = sub.add_parser("validate", help="run the paper's experiments and write the validation report")
    spec_arg(v, "the prototype to validate")
    project_arg(v)
    v.add_argument("--baseline", metavar="SPEC", help="a second prototype, put beside the first row by row")
    uncertain_arg(v, "also fly every row with the prototype's toleranced numbers drawn per trial, beside the "
                      "nominal rows")
    v.add_argument("--quick", action="store_true", help="2 trials per row: a first look")
    v.add_argument("--out", type=output_dir, help="report directory (default: the workspace's results/report/, or "
                                 "results/report-NAME/ for a spec other than the default)")
    workers_arg(v)
    scheduler_arg(v)
    v.add_argument("--fresh", action="store_true", help="discard stored trials and start again")
    json_arg(v, "print results.json (rows, comparison) on stdout")
    no_progress_arg(v)
    v.set_defaults(func=_cmd_validate)
