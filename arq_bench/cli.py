"""The ``arq-bench`` command line.

Every command prints what it did and where it wrote it. Bad input gets one line,
``error: <file or field>: <reason>``, and exit status 2; a stale URDF under ``--check`` exits 1.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from .errors import ArqError


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, no usage dump
        raise ArqError(f"{self.prog}: {message}")


def _rel(path: str | Path) -> str:
    try:
        return os.path.relpath(path)
    except ValueError:
        return str(path)


def _cmd_urdf_build(args) -> int:
    from .model.urdf import build, default_output_dirs
    from .spec import load_spec

    spec = load_spec(args.spec)
    report = build(spec, args.out, args.meshes, check=args.check, force=args.force)
    ref = spec.reference
    for variant, (path, total) in report.totals_kg.items():
        # The paper's mass for this variant: with or without the battery, plus the jigs if rigid.
        paper = ref.mass_without_battery_kg if variant.endswith("no_battery") else ref.total_mass_kg
        paper += spec.rigid.jig_mass_kg if variant.startswith("rigid") else 0.0
        print(f"{_rel(path)}: total mass {total * 1e3:.1f} g (paper: {paper * 1e3:.1f} g)")
    if args.check:
        if report.stale:
            for path, changes in report.stale.items():
                print(f"stale: {_rel(path)}: {', '.join(changes)}")
            print("run `arq-bench urdf build` to regenerate")
            return 1
        print(f"up to date: {len(report.fresh)} files")
        return 0
    for path, changes in report.written.items():
        print(f"wrote {_rel(path)}: {', '.join(changes)}")
    if report.written:
        mesh_dir = Path(args.meshes) if args.meshes else default_output_dirs(spec)[1]
        print(f"wrote part meshes to {_rel(mesh_dir)}/")
    if report.fresh:
        print(f"up to date, left alone: {len(report.fresh)} files")
    return 0


def _cmd_urdf_inspect(args) -> int:
    from .model.inspect import inspect_urdf

    report = inspect_urdf(args.urdf)
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    print(f"{report['urdf']}: total mass {report['total_mass_kg'] * 1e3:.1f} g")
    for link in report["links"]:
        if link["mass_kg"] > 1e-5:
            diag = [link["inertia_kg_m2"][i][i] for i in range(3)]
            print(f"  link {link['name']:8s} {link['mass_kg'] * 1e3:8.1f} g  "
                  f"Ixx Iyy Izz = {diag[0]:.3e} {diag[1]:.3e} {diag[2]:.3e} kg m2")
    for joint in report["joints"]:
        if joint["type"] == "prismatic":
            print(f"  joint {joint['name']}: prismatic, axis {joint['axis_in_body']}, "
                  f"limits [{joint['lower_m']}, {joint['upper_m']}] m")
    for rotor in report["rotors"]:
        print(f"  {rotor['name']} at {rotor['position_m']} m")
    ext = report["extents"]
    print(f"  propeller tip to tip {ext['prop_tip_to_tip_m'] * 1e3:.1f} mm, "
          f"cage tip to tip {ext['cage_tip_to_tip_m'] * 1e3:.1f} mm")
    return 0


def _cmd_urdf_show(args) -> int:
    from .physics.render import render_model

    out = render_model(args.urdf, args.output, args.width, args.height)
    print(f"wrote {_rel(out)}")
    return 0


def _cmd_validate(args) -> int:
    from .report.validate import run_validation

    out = Path(args.out)
    if args.fresh and (out / "results.sqlite").exists():
        for suffix in ("", "-wal", "-shm"):
            p = out / f"results.sqlite{suffix}"
            if p.exists():
                p.unlink()
    results = run_validation(out, quick=args.quick, workers=args.workers, scheduler=args.scheduler,
                             progress=not args.no_progress)
    rows = results["rows"]
    from .report.compare import compare_rows

    verdicts = compare_rows(results)
    for name, r in rows.items():
        print(f"{r['title']:45s} {r['successes']}/{r['trials']}  {verdicts[name]['verdict']}")
    print(f"wrote {_rel(out / 'report.md')}, {_rel(out / 'results.json')} and figures "
          f"({results['wall_s']:.0f} s)")
    return 0


def _num(v, scale: float = 1.0, fmt: str = ".2f") -> str:
    return "-" if v is None else format(v * scale, fmt)


def _cmd_rig_run(args) -> int:
    from .campaign import ResultStore
    from .rigs.run import campaign_trials, run_scenario_campaign
    from .rigs.scenario import load_scenario, parse_override

    overrides = dict(parse_override(o) for o in args.set or [])
    scenario = load_scenario(args.scenario, overrides)
    trials = campaign_trials(scenario, overrides, args.trials)  # refuses what cannot run, before anything is written
    name = args.name or scenario.name
    db = Path(args.db)
    db.parent.mkdir(parents=True, exist_ok=True)
    with ResultStore(db) as store:
        summary = run_scenario_campaign(name, scenario, overrides, store, workers=args.workers,
                                        scheduler=args.scheduler, progress=not args.no_progress, trials=trials)
        print(summary)
        for rec in store.results(name):
            s = rec["result"].get("summary", {})
            if rec["outcome"] == "error":
                print(f"  trial {rec['key']}: error: {rec['result'].get('error')}")
                continue
            print(f"  trial {rec['key']}: {rec['outcome']:10s} speed {_num(s.get('contact_speed_m_s'))} m/s, "
                  f"C_B {_num(s.get('intensity'))}, Psi_B {_num(s.get('direction_deg'), fmt='.0f')} deg "
                  f"(true {_num(s.get('true_direction_deg'), fmt='.0f')}), "
                  f"stop {_num(s.get('full_stop_after_contact_s'), 1e3, '.0f')} ms, "
                  f"hover again {_num(s.get('hover_again_s'))} s, "
                  f"max tilt {_num(s.get('max_tilt_deg'), fmt='.0f')} deg")
    print(f"results in {_rel(db)} (campaign {name!r})")
    return 0


def build_parser() -> argparse.ArgumentParser:
    from .spec import DEFAULT_SPEC

    parser = _Parser(prog="arq-bench", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    urdf = sub.add_parser("urdf", help="build, check, inspect and picture the robot's URDFs")
    usub = urdf.add_subparsers(dest="urdf_command", required=True, parser_class=_Parser)
    b = usub.add_parser("build", help="regenerate the URDFs and meshes that are stale")
    b.add_argument("--spec", default=str(DEFAULT_SPEC), help="prototype spec (TOML)")
    b.add_argument("--out", help="URDF directory (default: ../urdf beside the spec)")
    b.add_argument("--meshes", help="mesh directory (default: meshes/ beside the spec)")
    b.add_argument("--check", action="store_true", help="only report; exit 1 if anything is stale")
    b.add_argument("--force", action="store_true", help="rebuild even what is up to date")
    b.set_defaults(func=_cmd_urdf_build)
    i = usub.add_parser("inspect", help="masses, inertias, joints, rotors and extents as loaded")
    i.add_argument("urdf")
    i.add_argument("--json", action="store_true", help="machine-readable output")
    i.set_defaults(func=_cmd_urdf_inspect)
    s = usub.add_parser("show", help="render the model to a PNG, offscreen")
    s.add_argument("urdf")
    s.add_argument("-o", "--output", required=True, help="PNG file to write")
    s.add_argument("--width", type=int, default=900)
    s.add_argument("--height", type=int, default=700)
    s.set_defaults(func=_cmd_urdf_show)

    v = sub.add_parser("validate", help="run the paper's experiments and write the validation report")
    v.add_argument("--quick", action="store_true", help="2 trials per row: a first look")
    v.add_argument("--out", default="report", help="report directory (default: report/)")
    v.add_argument("--workers", type=int, help="local worker processes (default: all cores)")
    v.add_argument("--scheduler", help="tcp://HOST:PORT of a Dask distributed scheduler")
    v.add_argument("--fresh", action="store_true", help="discard stored trials and start again")
    v.add_argument("--no-progress", action="store_true", help="no progress bar")
    v.set_defaults(func=_cmd_validate)

    rig = sub.add_parser("rig", help="run the virtual test rigs")
    rsub = rig.add_subparsers(dest="rig_command", required=True, parser_class=_Parser)
    r = rsub.add_parser("run", help="run a campaign of one scenario (testbench name or file)")
    r.add_argument("scenario", help="e.g. wall_one_arm, pole, passive_hit, or a path to a .toml")
    r.add_argument("--trials", type=int, help="number of trials (default: the scenario's)")
    r.add_argument("--set", action="append", metavar="SECTION.FIELD=VALUE",
                   help="override a scenario field, e.g. conditions.speed_m_s=2.0 (repeatable)")
    r.add_argument("--db", default="results/rigs.sqlite", help="results database (default: results/rigs.sqlite)")
    r.add_argument("--name", help="campaign name in the database (default: the scenario's)")
    r.add_argument("--workers", type=int, help="local worker processes (default: all cores)")
    r.add_argument("--scheduler", help="tcp://HOST:PORT of a Dask distributed scheduler")
    r.add_argument("--no-progress", action="store_true", help="no progress bar")
    r.set_defaults(func=_cmd_rig_run)

    from .springs.cli import add_parser as add_springs_parser

    add_springs_parser(sub, _Parser)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run one command; return its exit status (0 ok, 1 check failed, 2 bad input)."""
    try:
        args = build_parser().parse_args(argv)
        return args.func(args)
    except ArqError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


def console_main() -> None:
    """Entry point of the ``arq-bench`` script."""
    from .physics.client import reserve_stdout_for_python

    reserve_stdout_for_python()
    try:
        status = main()
        sys.stdout.flush()
    except BrokenPipeError:  # e.g. piped into `head`: stop quietly
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 (lives until exit)
        status = 0
    sys.exit(status)
