"""``arq-bench envelope``, ``design search`` and ``sensitivity``: studies made of rig campaigns."""

from __future__ import annotations

import json
import shlex
import sys
from pathlib import Path

from ..errors import ArqError
from .args import check_output, globs, output_dir, power_of_two, real, schema_field, whole
from .common import (
    _engine,
    _note,
    _prototype,
    _reach,
    _rel,
    _workspace,
    db_arg,
    json_arg,
    no_progress_arg,
    project_arg,
    scheduler_arg,
    set_arg,
    spec_arg,
    uncertain_arg,
    workers_arg,
)


def _cmd_envelope(args) -> int:
    from ..campaign import ResultStore
    from ..rigs.scenario import load_scenario, parse_override
    from ..stats import wilson_bounds
    from ..studies.envelope import (
        Axis,
        check_envelope,
        min_trials_to_meet,
        needed_text,
        run_envelope,
        write_envelope,
    )

    ws = _workspace(args)
    overrides = dict(parse_override(o) for o in args.set or [])
    axes = [Axis.parse(v) for v in args.vary]
    scenario = load_scenario(args.scenario, overrides, ws)
    prototype = _prototype(args, ws, scenario)
    prototype.check_built(scenario.vehicle.variant, scenario)
    out = check_output(args.out or ws.results_dir / f"envelope-{scenario.name}-{prototype.name}", "--out",
                       folder=True)
    db = check_output(args.db or ws.results_dir / "rigs.sqlite", "--db")
    check_envelope(args.scenario, axes, prototype, ws, overrides, trials=args.trials)  # before anything is opened
    _reach(args)
    n = args.trials or scenario.trials.count
    least = min_trials_to_meet(args.target)
    if least is None or n < least:
        _note(f"no cell of {n} trials can meet --target {args.target:g}: a cell meets it only when its 95 % "
              f"interval's lower bound does, and {n}/{n} gives {wilson_bounds(1.0, n)[0]:.2f}; "
              + (f"it takes --trials {least} or more" if least else "none can meet a target of 1")
              + " (the cells will be misses or undecided)")
    with ResultStore(db) as store, _engine(args) as engine:
        env = run_envelope(args.scenario, axes, prototype, ws, store, overrides, target=args.target,
                           trials=args.trials, adaptive=args.adaptive, along=args.along, engine=engine)
    written = write_envelope(env, out)
    if args.json:
        print(json.dumps(env.as_dict(), indent=2))
        return 0
    names = [a.name for a in env.axes]
    print(f"envelope of {env.scenario} flown by {prototype.name}{' under uncertainty' if prototype.uncertain else ''}, "
          f"target {env.target:g}, "
          f"{env.trials_per_cell} trials a cell{' (adaptive)' if env.adaptive else ''}")
    print("  " + "  ".join(f"{n:>18s}" for n in names) + "   success (95 % CI)   limiting")
    for c in env.cells:
        vals = "  ".join(f"{str(c.values[a.field]):>18s}" for a in env.axes)
        lo, hi = c.ci95
        why = c.limiting or "" if c.meets is not None else f"({needed_text(c.needed)})"
        print(f"  {vals}   {c.successes:3d}/{c.trials:<3d} ({lo:.2f}-{hi:.2f}) {c.verdict:9s} {why}")
    for lim in env.limits:
        where = ", ".join(f"{k.rsplit('.', 1)[-1]} {v}" for k, v in lim["fixed"].items()) or "all"
        speed = lim["limit_speed_m_s"]
        said = (f"{lim['bound']} {speed:g}" if speed is not None and lim["bound"] else
                f"{speed:g}" if speed is not None else "unknown" if lim["bound"] == "undecided" else lim["bound"])
        limit = f"; limited by {lim['limiting_quantity']}" if lim["limiting_quantity"] else ""
        if "undecided_speed_m_s" in lim:
            limit += (f"; the cell at {lim['undecided_speed_m_s']:g} is undecided: "
                      f"{needed_text(lim['trials_needed'])}")
        print(f"limit speed ({where}): {said}{limit}")
    print(f"{sum(c.trials for c in env.cells)} trials; wrote {', '.join(_rel(p) for p in written)}; "
          f"campaigns in {_rel(db)}")
    return 0


def _cmd_design_search(args) -> int:
    from ..campaign import ResultStore
    from ..rigs.scenario import parse_override
    from ..studies.design import DesignAxis, Study
    from ..studies.envelope import Axis

    ws = _workspace(args)
    overrides = dict(parse_override(o) for o in args.set or [])
    axes = [DesignAxis.parse(v) for v in args.vary]
    speeds = Axis.parse(f"conditions.speed_m_s={args.speeds}") if args.speeds else None
    if args.write:
        ws.check_writable(f"--write {args.write}")
        if Path(args.write).exists():
            raise ArqError(f"--write {args.write}: already exists; give a new name")
        check_output(args.write, "--write")
    if args.objective == "limit-speed":
        _limit_speed_target(args)
    check_output(ws.results_dir, "the study's folder (under results/)", folder=True)
    db = check_output(args.db or ws.results_dir / "rigs.sqlite", "--db")
    # (the study refuses what cannot run before the database is opened)
    study = Study(args.scenario, axes, args.objective, ws, None, base_spec=args.spec, base_overrides=overrides,
                  trials=args.trials, speeds=speeds, target=args.target, max_mass_gain=args.max_mass_gain,
                  seed=args.seed, uncertain=args.uncertain)
    _reach(args)
    command = "arq-bench design search " + " ".join(shlex.quote(a) for a in sys.argv[3:] if a)
    with ResultStore(db) as store, _engine(args) as engine:
        study.store, study.engine = store, engine
        result = study.run(args.budget, write=args.write, command=command)
    figures = result["figures"]
    if args.json:
        print(json.dumps(result, indent=2, default=str))
        return 0
    print(f"design search {study.name}: {result['finished']} trials ({result['refused']} refused), "
          f"objective {args.objective} ({result['direction']})")
    for label in ("baseline", "best"):
        r = result[label]
        if r is None:
            print(f"  {label}: none")
            continue
        vals = ", ".join(f"{k} {v:.4g}" for k, v in r["values"].items())
        print(f"  {label:8s} {r['value']:.4g}   ({vals}; trial {r['number']})")
        if r.get("replay"):
            print(f"           replay: {_rel(study.folder / r['replay']['page'])} (trial {r['replay']['trial']}, "
                  f"{r['replay']['outcome']})")
    if result["importances"]:
        print("  importance: " + ", ".join(f"{k} {v:.2f}" for k, v in result["importances"].items()))
    elif result.get("importances_withheld"):
        print(f"  importance: not ranked: {result['importances_withheld']}")
    if "written" in result:
        w = result["written"]
        print(f"wrote {_rel(w['spec'])} and its URDFs; on seeds the search never saw: {w['held_out']} "
              f"(baseline {w['baseline_held_out']})")
    print(f"wrote {_rel(study.folder / 'design.json')}, " + ", ".join(_rel(f) for f in figures)
          + f"; the study in {_rel(study.folder / 'optuna.sqlite')}, campaigns in {_rel(db)}")
    return 0


def _limit_speed_target(args) -> None:
    """A limit-speed search's --target: the one given, else 0.95 or the most a cell of --trials can
    meet; refused (one line) when no cell could meet it."""
    from ..studies.design import check_meetable, meetable_target
    from ..studies.envelope import min_trials_to_meet

    if args.target is None:
        args.target = min(0.95, meetable_target(args.trials))
        if args.target < 0.95:
            _note(f"--target not given: {args.target:g}, the most a cell of --trials {args.trials} can meet (its "
                  f"95 % interval's lower bound at {args.trials}/{args.trials}); 0.95 takes --trials "
                  f"{min_trials_to_meet(0.95)}")
    check_meetable(args.target, args.trials)  # before the database is opened


def _cmd_design_pareto(args) -> int:
    from ..campaign import ResultStore
    from ..rigs.scenario import parse_override
    from ..studies.envelope import Axis
    from ..studies.pareto import TradeStudy, parse_axis

    ws = _workspace(args)
    overrides = dict(parse_override(o) for o in args.set or [])
    axes = [parse_axis(v) for v in args.vary]
    speeds = Axis.parse(f"conditions.speed_m_s={args.speeds}") if args.speeds else None
    if (args.pick is not None or args.mass_budget is not None) and not args.write:
        raise ArqError("--pick and --mass-budget choose the point --write writes: give --write SPEC")
    if args.pick is not None and args.mass_budget is not None:
        raise ArqError("--pick and --mass-budget: give one (a trial of the front, or a budget to pick within)")
    if args.write:
        ws.check_writable(f"--write {args.write}")
        if Path(args.write).exists():
            raise ArqError(f"--write {args.write}: already exists; give a new name")
        check_output(args.write, "--write")
    _limit_speed_target(args)
    check_output(ws.results_dir, "the study's folder (under results/)", folder=True)
    db = check_output(args.db or ws.results_dir / "rigs.sqlite", "--db")
    study = TradeStudy(args.scenario, axes, ws, None, base_spec=args.spec, base_overrides=overrides,
                       trials=args.trials, speeds=speeds, target=args.target, max_mass_gain=args.max_mass_gain,
                       seed=args.seed, uncertain=args.uncertain, sampler=args.sampler, population=args.population)
    _reach(args)
    command = "arq-bench design pareto " + " ".join(shlex.quote(a) for a in sys.argv[3:] if a)
    with ResultStore(db) as store, _engine(args) as engine:
        study.store, study.engine = store, engine
        result = study.run(args.budget, write=args.write, command=command, pick=args.pick,
                           mass_budget_kg=None if args.mass_budget is None else args.mass_budget / 1e3)
    if args.json:
        print(json.dumps(result, indent=2, default=str))
        return 0

    def point(r) -> str:
        vals = ", ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}" for k, v in r["values"].items())
        trial = "" if r.get("number") is None else f"trial {r['number']}; "
        return f"{r['limit_speed_m_s']:.4g} m/s, {r['added_mass_kg'] * 1e3:+.1f} g   ({trial}{vals})"

    print(f"design pareto {study.name}: {result['finished']} trials ({result['refused']} refused), "
          f"limit speed (max) against added mass (min), sampler {result['sampler']}")
    if result["baseline"] is not None:
        print(f"  baseline {point(result['baseline'])}")
    print(f"  front ({len(result['front'])}):")
    for r in result["front"]:
        print(f"    {point(r)}")
    for r in result["trials"]:
        if not r["feasible"]:
            worst = max(r["constraints"], key=lambda k: r["constraints"][k])
            print(f"  refused trial {r['number']} ({worst} {r['constraints'][worst]:.3g}): {r['refused'][:160]}")
    if "written" in result:
        w = result["written"]
        print(f"wrote {_rel(w['spec'])} (trial {result['picked']['number']}: {w['rule']}) and its URDFs; on seeds "
              f"the search never saw: {w['held_out']} (baseline {w['baseline_held_out']})")
    print(f"wrote {_rel(study.folder / 'design.json')}, " + ", ".join(_rel(f) for f in result["figures"])
          + f"; the study in {_rel(study.folder / 'optuna.sqlite')}, campaigns in {_rel(db)}")
    return 0


SENSITIVITY_ROWS = 15
"""The ranked numbers the sensitivity command prints (all of them are in sensitivity.json)."""


def _cmd_sensitivity(args) -> int:
    from ..campaign import ResultStore
    from ..rigs.run import ScenarioCampaign
    from ..rigs.scenario import load_scenario, parse_override
    from ..studies.sensitivity import NOISE, OUTCOMES, factors_of, run_sensitivity, write_sensitivity

    ws = _workspace(args)
    overrides = dict(parse_override(o) for o in args.set or [])
    scenario = load_scenario(args.scenario, overrides, ws)
    prototype = _prototype(args, ws, scenario)
    factors_of(prototype.spec, args.params)  # refuse what cannot run before the database is opened
    ScenarioCampaign.of(scenario, overrides, prototype, args.trials)
    out = check_output(args.out or ws.results_dir / f"sensitivity-{scenario.name}-{prototype.name}", "--out",
                       folder=True)
    db = check_output(args.db or ws.results_dir / "rigs.sqlite", "--db")
    _reach(args)
    with ResultStore(db) as store, _engine(args) as engine:
        result = run_sensitivity(args.scenario, prototype, ws, store, overrides, params=args.params,
                                 method=args.method, trials=args.trials, trajectories=args.trajectories,
                                 samples=args.samples, keep=args.keep, engine=engine)
    written = write_sensitivity(result, out)
    if args.json:
        print(json.dumps(result.as_dict(), indent=2))
        return 0
    m = result.screening
    shown = [o for o in OUTCOMES if o.key in m.indices]
    print(f"sensitivity of {result.scenario} flown by {prototype.name}: Morris screening of {len(m.factors)} "
          f"toleranced numbers, {m.points} points x {result.trials_per_point} trials (campaign {m.campaign!r})")
    print("score: an outcome's change across the number's tolerance range (Morris mu*, the low end of its 95 % "
          f"interval) in units of the noise floor ({NOISE}: what re-seeding the trials does), the largest over the "
          "outcomes; below 1: not told from noise")
    print(f"  {'':4s}{'number':44s}{'tolerance':>11s}{'score':>7s}" + "".join(f"{o.short:>10s}" for o in shown)
          + "   moves (mu*) most")
    for rank, f in enumerate(m.ranking()[:SENSITIVITY_ROWS], 1):
        cells = "".join(f"{m.indices[o.key][f.field]['score']:>10.2f}" for o in shown)
        top = max(shown, key=lambda o: m.indices[o.key][f.field]["score"], default=None)
        best = m.indices[top.key][f.field] if top is not None else None
        most = "" if best is None else (f"   {top.label} {best['mu_star']:.3g} ± {best['mu_star_conf']:.2g}"
                                        f"{' ' + top.unit if top.unit else ''}")
        print(f"  {rank:<4d}{f.field:44s}{f.tolerance:>11s}{m.score(f.field):>7.2f}{cells}{most}")
    if len(m.factors) > SENSITIVITY_ROWS:
        print(f"  ... {len(m.factors) - SENSITIVITY_ROWS} more in sensitivity.json")
    for key, why in m.skipped.items():
        print(f"  (not ranked on {key}: {why})")
    if result.sobol is not None:
        s = result.sobol
        shown = [o for o in OUTCOMES if o.key in s.indices]
        print(f"Sobol' indices of the {len(s.factors) - 1} numbers that stood out, and of the noise: {s.points} "
              f"points (campaign {s.campaign!r}); each cell S1 / ST")
        print(f"  {'number':44s}" + "".join(f"{o.short:>14s}" for o in shown))
        for f in s.ranking():
            cells = "".join(f"{s.indices[o.key][f.field]['S1']:>8.2f} /{s.indices[o.key][f.field]['ST']:>5.2f}"
                            for o in shown)
            print(f"  {f.field:44s}{cells}")
    first = [f.field for f in (result.sobol or m).ranking() if f.field != NOISE][:3]
    print(f"measure first: {', '.join(first)}; "
          f"wrote {', '.join(_rel(p) for p in written)}; campaigns in {_rel(db)}")
    return 0


def _search_args(p) -> None:
    """The flags ``design search`` and ``design pareto`` share: the search's budget, seed and speeds,
    the prototype, the workspace, the scenario's overrides, where the trials are stored and run, and
    the output."""
    p.add_argument("--budget", type=whole(1, 10000), default=20, help="trials of the search (default 20)")
    p.add_argument("--seed", type=whole(0), default=0, help="the sampler's seed (default 0)")
    p.add_argument("--speeds", metavar="LO:HI:STEP", help="the speeds of the limit speed's envelope (default: "
                   "0.75 to 2.25 times the scenario's by 0.125)")
    uncertain_arg(p, "measure every candidate (and the held-out check) with its toleranced numbers drawn per trial")
    spec_arg(p, "the prototype to start from")
    project_arg(p)
    set_arg(p, "override a scenario field")
    db_arg(p)
    workers_arg(p)
    scheduler_arg(p)
    json_arg(p, "the result as JSON on stdout")
    no_progress_arg(p, "no progress bars")


def add_parser(sub, parser_class) -> None:
    """Add these commands to the top-level sub-parsers."""
    from ..rigs.scenario import Trials

    e = sub.add_parser("envelope", help="success over a grid of scenario fields; the highest speed meeting a target")
    e.add_argument("scenario", help="a scenario of the workspace (wall_one_arm, pole, ...) or a .toml")
    e.add_argument("--vary", action="append", required=True, metavar="FIELD=LO:HI[:STEP]",
                   help="a scenario field and its values (LO:HI[:STEP], or A,B,C); repeat for more axes")
    spec_arg(e, "the prototype to fly")
    project_arg(e)
    e.add_argument("--target", type=real(gt=0, le=1), default=0.95, help="success rate a cell must meet (0.95)")
    uncertain_arg(e, parts_alike=True)
    e.add_argument("--trials", type=schema_field(Trials, "count"), help="trials per cell (default: the scenario's)")
    e.add_argument("--adaptive", action="store_true",
                   help="find the limit speed by bisection, deciding each cell with as few trials as its verdict needs")
    e.add_argument("--along", metavar="FIELD", help="the speed axis for --adaptive (default: the varied speed)")
    set_arg(e, "override a scenario field in "
                   "every cell (repeatable)")
    e.add_argument("-o", "--out", type=output_dir, help="folder for envelope.json and envelope.png (default: "
                   "results/envelope-SCENARIO-SPEC/)")
    db_arg(e)
    workers_arg(e)
    scheduler_arg(e)
    json_arg(e, "envelope.json on stdout")
    no_progress_arg(e, "no progress bars")
    e.set_defaults(func=_cmd_envelope)

    d = sub.add_parser("design", help="search for a design that goes further (Optuna)")
    dsub = d.add_subparsers(dest="design_command", required=True, parser_class=parser_class)
    ds = dsub.add_parser("search", help="spec numbers within buildable bounds, measured by campaigns")
    ds.add_argument("scenario", help="a scenario of the workspace (wall_one_arm, ...) or a .toml")
    ds.add_argument("--vary", action="append", required=True, metavar="FIELD=LO:HI[:log]",
                    help="a spec number and its buildable range, e.g. springs.stiffness_n_m=3000:20000:log (repeat)")
    ds.add_argument("--objective", choices=("limit-speed", "success", "peak-load"), default="limit-speed",
                    help="limit-speed (default: the highest speed meeting --target), success, peak-load")
    ds.add_argument("--trials", type=schema_field(Trials, "count"), default=10,
                    help="rig trials per measurement (default 10)")
    ds.add_argument("--target", type=real(gt=0, le=1), default=None,
                    help="success rate for limit-speed (default: 0.95, or the most a cell of --trials can meet)")
    ds.add_argument("--max-mass-gain", type=real(ge=0), help="refuse candidates heavier than this share over the "
                    "prototype (e.g. 0.15)")
    ds.add_argument("--write", metavar="SPEC", help="save the best design as this new spec (cad/NAME.toml), build its "
                    "URDFs and measure it on seeds the search never saw")
    _search_args(ds)
    ds.set_defaults(func=_cmd_design_search)
    dp = dsub.add_parser("pareto", help="trade limit speed against added mass (Optuna, multi-objective, the "
                         "spec's checks as constraints)")
    dp.add_argument("scenario", help="a scenario of the workspace (wall_one_arm, ...) or a .toml")
    dp.add_argument("--vary", action="append", required=True, metavar="FIELD=LO:HI[:log] | FIELD[i]=LO:HI | "
                    "parts.cage.material=A,B", help="a spec number and its buildable range, a vector's entry "
                    "(dimensions.cage_spoke_section_m[0]=0.004:0.012), or the cage's material from a list "
                    "(the spec's own, or arq_bench/parts/materials.py's: cfrp_ud, cfrp_fabric, gfrp_fabric, "
                    "pa12_sls, petg, al6061_t6) (repeat)")
    dp.add_argument("--trials", type=schema_field(Trials, "count"), default=10,
                    help="rig trials per cell of the limit speed's envelope (default 10)")
    dp.add_argument("--target", type=real(gt=0, le=1), default=None,
                    help="success rate a cell must meet (default: 0.95, or the most a cell of --trials can meet)")
    dp.add_argument("--max-mass-gain", type=real(ge=0), help="a constraint: at most this share over the prototype's "
                    "mass (e.g. 0.15)")
    dp.add_argument("--sampler", choices=("tpe", "nsga2"), default="tpe",
                    help="Optuna's multi-objective TPE (default) or NSGA-II")
    dp.add_argument("--population", type=whole(2, 1000), default=8, help="NSGA-II's generation (default 8)")
    dp.add_argument("--write", metavar="SPEC", help="save a point of the front as this new spec (cad/NAME.toml), "
                    "build its URDFs and measure it on seeds the search never saw (default point: the fastest)")
    pick = dp.add_mutually_exclusive_group()
    pick.add_argument("--pick", type=whole(0), metavar="N", help="with --write: the front's trial N")
    pick.add_argument("--mass-budget", type=real(ge=0), metavar="GRAMS", help="with --write: the fastest point of "
                      "the front adding at most this many grams (ties to the lighter)")
    _search_args(dp)
    dp.set_defaults(func=_cmd_design_pareto)
    sn = sub.add_parser("sensitivity", help="rank the toleranced numbers of a prototype by their effect on a "
                       "scenario's outcomes (SALib: Morris screening, Sobol' on the survivors)")
    sn.add_argument("scenario", help="a scenario of the workspace (wall_one_arm, pole, ...) or a .toml")
    sn.add_argument("--params", type=globs, metavar="GLOB,...",
                   help="vary only the toleranced numbers whose field matches, e.g. 'springs.*,contact.*' "
                        "(default: every one)")
    sn.add_argument("--method", choices=("morris", "sobol"), default="morris",
                   help="morris: screening (default); sobol: the screening, then Sobol' indices on its survivors")
    spec_arg(sn, "the prototype whose numbers are varied")
    project_arg(sn)
    sn.add_argument("--trials", type=schema_field(Trials, "count"), default=2,
                   help="seeded trials per sample point (default 2; the same seeds at every point)")
    sn.add_argument("--trajectories", type=whole(2, 1000), default=4,
                   help="Morris trajectories: (numbers + 1) points each (default 4)")
    sn.add_argument("--samples", type=power_of_two(4, 65536), default=32,
                   help="Sobol' base sample, a power of two: samples x (survivors + 2) points (default 32)")
    sn.add_argument("--keep", type=whole(1, 50), default=4, help="at most this many survivors go to Sobol' (4)")
    set_arg(sn, "override a scenario field at every point (repeatable)")
    sn.add_argument("-o", "--out", type=output_dir, help="folder for sensitivity.json and sensitivity.png (default: "
                   "results/sensitivity-SCENARIO-SPEC/)")
    db_arg(sn)
    workers_arg(sn)
    scheduler_arg(sn)
    json_arg(sn, "sensitivity.json on stdout")
    no_progress_arg(sn, "no progress bars")
    sn.set_defaults(func=_cmd_sensitivity)
