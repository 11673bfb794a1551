"""The ``arq-bench`` command line.

Every command prints what it did and where it wrote it. Bad input gets one line,
``error: <file or field>: <reason>``, and exit status 2; a stale URDF under ``--check`` exits 1, and
so does a ``rig run`` whose success rate is below its ``--fail-under``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from .cliargs import check_output
from .errors import ArqError


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, no usage dump
        raise ArqError(f"{self.prog}: {message}")


def _rel(path: str | Path) -> str:
    try:
        return os.path.relpath(path)
    except ValueError:
        return str(path)


def _note(message: str) -> None:
    print(f"note: {message}", file=sys.stderr)


def _workspace(args):
    """The workspace a command works in (``--project``, else found from the current directory,
    else the packaged paper ARQ, which a note on stderr names, once)."""
    from .workspace import current

    if getattr(args, "workspace", None) is None:
        args.workspace = current(getattr(args, "project", None), note=_note)
    return args.workspace


def _prototype(args, ws, scenario=None):
    """The prototype a command flies (``--spec``), drawn per trial with ``--uncertain``."""
    from .rigs.run import Prototype

    prototype = Prototype.of(ws, scenario, getattr(args, "spec", None), uncertain=getattr(args, "uncertain", False))
    _report_reference(prototype.spec)
    return prototype


def _report_reference(spec) -> None:
    """One line on stderr for each ``[reference]`` figure the model misses (never changes the model)."""
    from .model.reference import report_reference

    try:
        report_reference(spec)
    except ArqError:  # a part that cannot be read: the command refuses it itself, in its own words
        pass


def _cmd_init(args) -> int:
    from .init import init_workspace

    made = init_workspace(Path(args.dir), args.from_spec)
    for where, note in made.rewritten:
        print(f"rewrote {where} as assumed: {note}")
    print(f"made workspace {_rel(made.root)}: {', '.join(made.written)}")
    print(f"next: cd {_rel(made.root)} && arq-bench rig run wall_one_arm --trials 3 "
          f"(more in {_rel(made.root)}/README.md)")
    return 0


def _cmd_urdf_build(args) -> int:
    from .model.urdf import build
    from .spec import load_spec

    ws = _workspace(args)
    path = ws.spec_path(args.spec)
    spec = load_spec(path)
    from .workspace import mesh_dir_for, urdf_dir_for, workspace_of

    out = Path(args.out) if args.out else urdf_dir_for(path)
    meshes = Path(args.meshes) if args.meshes else mesh_dir_for(path)
    home = workspace_of(path)
    if not args.check and home is not None and home.packaged and not args.out:
        args.check = True  # the packaged ARQ's URDFs ship built: report on them, write nothing
        _note("the packaged paper ARQ is read-only: checking its URDFs instead of building them")
    report = build(spec, out, meshes, check=args.check, force=args.force)
    ref = spec.reference
    for variant, (urdf, total) in report.totals_kg.items():
        # The reference mass for this variant: with or without the battery, plus the jigs if rigid.
        paper = ref.mass_without_battery_kg if variant.endswith("no_battery") else ref.total_mass_kg
        paper += spec.rigid.jig_mass_kg if variant.startswith("rigid") else 0.0
        print(f"{_rel(urdf)}: total mass {total * 1e3:.1f} g (reference: {paper * 1e3:.1f} g)")
    from .model.reference import reference_checks

    for check in reference_checks(spec):  # checks only: a miss is told, the model stays its parts'
        if check.passed:
            print(f"reference check: {check.line()}")
        else:
            _note(f"reference check failed: {check.line()}")
    if args.check:
        if report.stale:
            for urdf, changes in report.stale.items():
                print(f"stale: {_rel(urdf)}: {', '.join(changes)}")
            print(f"run `arq-bench urdf build --spec {_rel(path)}` to regenerate")
            return 1
        print(f"up to date: {len(report.fresh)} files")
        return 0
    for urdf, changes in report.written.items():
        print(f"wrote {_rel(urdf)}: {', '.join(changes)}")
    if report.written:
        print(f"wrote part meshes to {_rel(meshes)}/")
    if report.fresh:
        print(f"up to date, left alone: {len(report.fresh)} files")
    return 0


def _urdf_of(args) -> Path:
    """The URDF a command looks at: the one given, else the spec's (``--spec``, ``--variant``),
    which must be built and current."""
    if args.urdf:
        return Path(args.urdf)
    from .spec import load_spec
    from .stamp import fresh_urdf
    from .workspace import urdf_dir_for

    path = _workspace(args).spec_path(args.spec)
    return fresh_urdf(load_spec(path), args.variant, urdf_dir_for(path))


def _cmd_urdf_inspect(args) -> int:
    from .physics.inspect import inspect_urdf

    report = inspect_urdf(_urdf_of(args))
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

    out = render_model(_urdf_of(args), args.output, args.width, args.height)
    print(f"wrote {_rel(out)}")
    return 0


def _report_dir(args, ws, prototype) -> Path:
    if args.out:
        return Path(args.out)
    default = Path(prototype.spec.source_path).resolve() == ws.default_spec.resolve()
    return ws.results_dir / ("report" if default else f"report-{prototype.name}")


def _cmd_validate(args) -> int:
    from .report.validate import run_validation
    from .rigs.run import Prototype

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
    results = run_validation(out, prototype, ws, quick=args.quick, workers=args.workers, scheduler=args.scheduler,
                             progress=not args.no_progress, baseline=baseline, uncertain=args.uncertain)
    if baseline is None and not prototype.is_paper_arq:  # said once the campaign ran: a refusal stays one line
        _note(f"{prototype.name} is not the paper's ARQ (values hash {prototype.digest}): its rows are not judged "
              "against the paper's figures (another robot's); give --baseline SPEC to judge them against a "
              "prototype of your own")
    rows = results["rows"]
    from .report.compare import compare_rows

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


def _reach(args) -> None:
    """``--scheduler``: it must answer before anything is opened or written."""
    from .campaign import reach_scheduler

    reach_scheduler(getattr(args, "scheduler", None))


def _num(v, scale: float = 1.0, fmt: str = ".2f") -> str:
    return "-" if v is None else format(v * scale, fmt)


def _cmd_rig_run(args) -> int:
    from .campaign import ResultStore
    from .rigs.run import campaign_trials, run_scenario_campaign
    from .rigs.scenario import load_scenario, parse_override
    from .rigs.trial import planned_contact_s

    ws = _workspace(args)
    overrides = dict(parse_override(o) for o in args.set or [])
    scenario = load_scenario(args.scenario, overrides, ws)
    prototype = _prototype(args, ws, scenario)
    trials = campaign_trials(scenario, overrides, prototype, args.trials)  # refuses what cannot run
    db = check_output(args.db or ws.results_dir / "rigs.sqlite", "--db")
    _reach(args)
    with ResultStore(db) as store:
        name, summary = run_scenario_campaign(args.name, scenario, overrides, store, prototype,
                                              workers=args.workers, scheduler=args.scheduler,
                                              progress=not args.no_progress, trials=trials)
        wanted = {t.key for t in trials}
        records = [r for r in store.results(name) if r["key"] in wanted]
    note = no_contact_note(records, lambda variation: planned_contact_s(scenario, prototype.spec, variation,
                                                                          prototype.urdf_dir))
    if note:
        print(f"note: {note}", file=sys.stderr)
    status = _fail_under(records, args.fail_under)
    if args.json:
        print(json.dumps({"campaign": name, "db": str(db), "spec": prototype.spec.source_path,
                          "outcomes": summary.outcomes, "ran": summary.ran, "resumed": summary.resumed,
                          "trials": [{"key": r["key"], "seed": r["seed"], "outcome": r["outcome"],
                                      "conditions": r["result"].get("conditions"),
                                      "summary": r["result"].get("summary"), "error": r["result"].get("error"),
                                      **({"draw": r["result"]["draw"]} if "draw" in r["result"] else {})}
                                     for r in records]}, indent=2))
        return status
    print(summary)
    for rec in records:
        s = rec["result"].get("summary", {})
        if rec["outcome"] == "error":
            print(f"  trial {rec['key']}: error: {rec['result'].get('error')}")
            continue
        if s.get("rig") == "drop":
            q = max(s.get("max_compression_m") or [0.0])
            print(f"  trial {rec['key']}: {rec['outcome']:10s} first on the floor {s.get('first_contact_part')} at "
                  f"{_num(s.get('contact_speed_m_s'))} m/s, arm in {q * 1e3:.1f} mm, "
                  f"hard stop {_num(s.get('peak_stop_impulse_n_s'), fmt='.3f')} N s, "
                  f"cage {_num(s.get('peak_cage_force_n'), fmt='.0f')} N, "
                  f"body {_num(s.get('first_impact_peak_acc_m_s2'), 1 / 9.81, '.0f')} g before it touches, "
                  f"meets the floor at {_num(s.get('body_touchdown_speed_m_s'))} m/s, "
                  f"{_num(s.get('peak_body_acc_m_s2'), 1 / 9.81, '.0f')} g, "
                  f"end tilt {_num(s.get('end_tilt_deg'), fmt='.0f')} deg")
            continue
        print(f"  trial {rec['key']}: {rec['outcome']:10s} speed {_num(s.get('contact_speed_m_s'))} m/s, "
              f"C_B {_num(s.get('intensity'))}, Psi_B {_num(s.get('direction_deg'), fmt='.0f')} deg "
              f"(true {_num(s.get('true_direction_deg'), fmt='.0f')}), "
              f"stop {_num(s.get('full_stop_after_contact_s'), 1e3, '.0f')} ms, "
              f"hover again {_num(s.get('hover_again_s'))} s, "
              f"max tilt {_num(s.get('max_tilt_deg'), fmt='.0f')} deg")
    masses = [r["result"]["conditions"].get("vehicle_mass_kg") for r in records if r["outcome"] != "error"]
    masses = [m for m in masses if m]
    grams = "" if not masses else f", {min(masses) * 1e3:.0f} g" if max(masses) - min(masses) < 5e-4 else (
        f", {min(masses) * 1e3:.0f}-{max(masses) * 1e3:.0f} g")
    flown = f"{prototype.spec.name} ({_rel(prototype.spec.source_path)}{grams})"
    if prototype.uncertain:
        from .uncertainty import uncertain_numbers

        flown += (f" under uncertainty: {len(uncertain_numbers(prototype.spec))} numbers drawn per trial "
                  "(--json shows each draw)")
    print(f"flown: {flown}; results in {_rel(db)} (campaign {name!r})")
    return status


def _fail_under(records: list[dict], rate: float | None) -> int:
    """``rig run --fail-under RATE``: 1 (and one line on stderr) when the campaign's success rate,
    the point rate successes / trials (a trial that errored counts as a failure), is below RATE;
    else 0."""
    from .rigs.outcome import succeeded

    if rate is None:
        return 0
    k, n = sum(succeeded(r["outcome"]) for r in records), len(records)
    if n and k / n >= rate:
        return 0
    print(f"fail: success {k}/{n} ({k / n if n else 0.0:.2f}) is below --fail-under {rate:g}", file=sys.stderr)
    return 1


def no_contact_note(records: list[dict], planned_contact) -> str | None:
    """One line when every trial of a campaign ended ``no_contact`` (the robot never touched the
    obstacle), with what that usually means; None otherwise. ``planned_contact(variation)``: when
    a trial's approach was planned to reach the obstacle (s), to tell a detection before it."""
    if not records or any(r["outcome"] != "no_contact" for r in records):
        return None
    early = []
    for r in records:
        t = (r["result"].get("summary") or {}).get("detection_time_s")
        if t is not None:
            early.append((t, planned_contact(r["result"].get("variation"))))
    text = (f"every trial ({len(records)}/{len(records)}) ended without touching the obstacle (no_contact): "
            "the robot never reached it, so nothing here measures a collision")
    if early:
        first = min(early)
        text += (f"; {len(early)} of them detected a collision before any contact (the earliest at {first[0]:.2f} s, "
                 f"{first[1] - first[0]:.2f} s before the approach was planned to reach the obstacle): a false "
                 "detection turned the robot back (the detector's threshold against the Hall noise, or the "
                 "approach's own accelerations)")
    else:
        text += ("; no collision was detected either: the approach stopped short of the obstacle or missed it "
                 "(its speed, run-up, approach angle or lateral offset: the scenario's [conditions])")
    return text


def _cmd_envelope(args) -> int:
    from .campaign import ResultStore
    from .rigs.scenario import load_scenario, parse_override
    from .stats import wilson_bounds
    from .studies.envelope import (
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
    with ResultStore(db) as store:
        env = run_envelope(args.scenario, axes, prototype, ws, store, overrides, target=args.target,
                           trials=args.trials, adaptive=args.adaptive, along=args.along, workers=args.workers,
                           scheduler=args.scheduler, progress=not args.no_progress)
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
    from .campaign import ResultStore
    from .rigs.scenario import parse_override
    from .studies.design import HELD_OUT_SEED_OFFSET, DesignAxis, Study, summary, write_best
    from .studies.design import figures as study_figures
    from .studies.envelope import Axis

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
        from .studies.design import check_meetable, meetable_target
        from .studies.envelope import min_trials_to_meet

        if args.target is None:
            args.target = min(0.95, meetable_target(args.trials))
            if args.target < 0.95:
                _note(f"--target not given: {args.target:g}, the most a cell of --trials {args.trials} can meet (its "
                      f"95 % interval's lower bound at {args.trials}/{args.trials}); 0.95 takes --trials "
                      f"{min_trials_to_meet(0.95)}")
        check_meetable(args.target, args.trials)  # before the database is opened
    check_output(ws.results_dir, "the study's folder (under results/)", folder=True)
    db = check_output(args.db or ws.results_dir / "rigs.sqlite", "--db")
    # (the study refuses what cannot run before the database is opened)
    study = Study(args.scenario, axes, args.objective, ws, None, base_spec=args.spec, base_overrides=overrides,
                  trials=args.trials, speeds=speeds, target=args.target, max_mass_gain=args.max_mass_gain,
                  seed=args.seed, workers=args.workers, scheduler=args.scheduler, progress=not args.no_progress,
                  uncertain=args.uncertain)
    _reach(args)
    with ResultStore(db) as store:
        study.store = store
        opt = study.run(args.budget)
        result = summary(study, opt)
        if args.write and result["best"] is not None:
            import shlex

            command = "arq-bench design search " + " ".join(shlex.quote(a) for a in sys.argv[3:] if a)
            path = write_best(study, result["best"]["values"], Path(args.write), command)
            from .model.urdf import build
            from .spec import load_spec

            build(load_spec(path))
            held = study.evaluate(result["best"]["values"], seed_offset=HELD_OUT_SEED_OFFSET)
            base_held = study.evaluate(result["baseline"]["values"], seed_offset=HELD_OUT_SEED_OFFSET) \
                if result["baseline"] else None
            result["written"] = {"spec": str(path), "held_out": held.value, "held_out_details": held.details,
                                 "baseline_held_out": base_held.value if base_held else None}
    figures = study_figures(opt, study.folder, len(study.axes))
    result["figures"] = [str(f) for f in figures]
    from .files import write_atomic

    write_atomic(study.folder / "design.json", json.dumps(result, indent=2, default=str).encode())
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


SENSITIVITY_ROWS = 15
"""The ranked numbers the sensitivity command prints (all of them are in sensitivity.json)."""


def _cmd_sensitivity(args) -> int:
    from .campaign import ResultStore
    from .rigs.run import campaign_trials
    from .rigs.scenario import load_scenario, parse_override
    from .studies.sensitivity import NOISE, OUTCOMES, factors_of, run_sensitivity, write_sensitivity

    ws = _workspace(args)
    overrides = dict(parse_override(o) for o in args.set or [])
    scenario = load_scenario(args.scenario, overrides, ws)
    prototype = _prototype(args, ws, scenario)
    factors_of(prototype.spec, args.params)  # refuse what cannot run before the database is opened
    campaign_trials(scenario, overrides, prototype, args.trials)
    out = check_output(args.out or ws.results_dir / f"sensitivity-{scenario.name}-{prototype.name}", "--out",
                       folder=True)
    db = check_output(args.db or ws.results_dir / "rigs.sqlite", "--db")
    _reach(args)
    with ResultStore(db) as store:
        result = run_sensitivity(args.scenario, prototype, ws, store, overrides, params=args.params,
                                 method=args.method, trials=args.trials, trajectories=args.trajectories,
                                 samples=args.samples, keep=args.keep, workers=args.workers,
                                 scheduler=args.scheduler, progress=not args.no_progress)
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


def _project_arg(p) -> None:
    p.add_argument("--project", metavar="DIR", help="the workspace (default: found from the current directory up)")


def _uncertain_arg(p, what: str = "") -> None:
    p.add_argument("--uncertain", action="store_true", help=what or (
        "draw every toleranced number of the prototype per trial, from the trial's seed (tolerances as written, "
        "else the defaults by source: arq_bench/spec/tolerance.py), and store the draw with the trial"))


def _spec_arg(p, what: str = "prototype spec") -> None:
    p.add_argument("--spec", help=f"{what}: a name in the workspace's cad/ or a path to a .toml "
                                  "(default: the workspace's default spec)")


def build_parser() -> argparse.ArgumentParser:
    from .cliargs import globs, output_dir, output_file, power_of_two, real, scheduler_address, schema_field, whole
    from .rigs.scenario import Trials
    from .stamp import VARIANTS

    parser = _Parser(prog="arq-bench", description="A virtual hardware-design and test bench for the ARQ, the "
                     "compliant-arm quadrotor: URDFs from a prototype spec, test rigs, spring sizing, validation.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    n = sub.add_parser("init", help="make a new prototype workspace (cad/, urdf/, testbench/, results/)")
    n.add_argument("dir", help="the folder to make (must not exist, or be empty)")
    n.add_argument("--from", dest="from_spec", metavar="SPEC",
                   help="the prototype spec to start from (default: the paper's ARQ)")
    n.set_defaults(func=_cmd_init)

    urdf = sub.add_parser("urdf", help="build, check, inspect and picture the robot's URDFs")
    usub = urdf.add_subparsers(dest="urdf_command", required=True, parser_class=_Parser)
    b = usub.add_parser("build", help="regenerate the URDFs and meshes that are stale")
    _spec_arg(b)
    _project_arg(b)
    b.add_argument("--out", type=output_dir, help="URDF directory (default: the workspace's urdf/)")
    b.add_argument("--meshes", type=output_dir, help="mesh directory (default: the workspace's cad/meshes/)")
    b.add_argument("--check", action="store_true", help="only report; exit 1 if anything is stale")
    b.add_argument("--force", action="store_true", help="rebuild even what is up to date")
    b.set_defaults(func=_cmd_urdf_build)
    i = usub.add_parser("inspect", help="masses, inertias, joints, rotors and extents as loaded")
    i.add_argument("urdf", nargs="?", help="a URDF file (default: the spec's, --spec and --variant)")
    _spec_arg(i)
    _project_arg(i)
    i.add_argument("--variant", default="compliant", choices=VARIANTS, help="which URDF of the spec")
    i.add_argument("--json", action="store_true", help="machine-readable output")
    i.set_defaults(func=_cmd_urdf_inspect)
    s = usub.add_parser("show", help="render the model to a PNG, offscreen")
    s.add_argument("urdf", nargs="?", help="a URDF file (default: the spec's, --spec and --variant)")
    _spec_arg(s)
    _project_arg(s)
    s.add_argument("--variant", default="compliant", choices=VARIANTS, help="which URDF of the spec")
    s.add_argument("-o", "--output", required=True, type=output_file, help="PNG file to write")
    s.add_argument("--width", type=whole(16, 8192), default=900, help="pixels (default 900)")
    s.add_argument("--height", type=whole(16, 8192), default=700, help="pixels (default 700)")
    s.set_defaults(func=_cmd_urdf_show)

    v = sub.add_parser("validate", help="run the paper's experiments and write the validation report")
    _spec_arg(v, "the prototype to validate")
    _project_arg(v)
    v.add_argument("--baseline", metavar="SPEC", help="a second prototype, put beside the first row by row")
    _uncertain_arg(v, "also fly every row with the prototype's toleranced numbers drawn per trial, beside the "
                      "nominal rows")
    v.add_argument("--quick", action="store_true", help="2 trials per row: a first look")
    v.add_argument("--out", type=output_dir, help="report directory (default: the workspace's results/report/, or "
                                 "results/report-NAME/ for a spec other than the default)")
    v.add_argument("--workers", type=whole(1, 1024), help="local worker processes (default: all cores)")
    v.add_argument("--scheduler", type=scheduler_address, help="tcp://HOST:PORT of a Dask distributed scheduler")
    v.add_argument("--fresh", action="store_true", help="discard stored trials and start again")
    v.add_argument("--json", action="store_true", help="print results.json (rows, comparison) on stdout")
    v.add_argument("--no-progress", action="store_true", help="no progress bar")
    v.set_defaults(func=_cmd_validate)

    rig = sub.add_parser("rig", help="run the virtual test rigs")
    rsub = rig.add_subparsers(dest="rig_command", required=True, parser_class=_Parser)
    r = rsub.add_parser("run", help="run a campaign of one scenario (testbench name or file)")
    r.add_argument("scenario", help="e.g. wall_one_arm, pole, passive_hit, or a path to a .toml")
    _spec_arg(r, "the prototype to fly (default: the scenario's vehicle.spec, else the workspace's default)")
    _project_arg(r)
    r.add_argument("--trials", type=schema_field(Trials, "count"), help="number of trials (default: the scenario's)")
    _uncertain_arg(r)
    r.add_argument("--set", action="append", metavar="SECTION.FIELD=VALUE",
                   help="override a scenario field, e.g. conditions.speed_m_s=2.0 (repeatable)")
    r.add_argument("--db", type=output_file, help="results database (default: the workspace's results/rigs.sqlite)")
    r.add_argument("--name", help="campaign name in the database (default: scenario/spec-hash of its configuration)")
    r.add_argument("--workers", type=whole(1, 1024), help="local worker processes (default: all cores)")
    r.add_argument("--scheduler", type=scheduler_address, help="tcp://HOST:PORT of a Dask distributed scheduler")
    r.add_argument("--json", action="store_true", help="the trials' summaries as JSON on stdout")
    r.add_argument("--fail-under", type=real(ge=0, le=1), metavar="RATE",
                   help="exit 1 when the success rate (successes / trials, an errored trial a failure) is below "
                        "RATE (0 to 1)")
    r.add_argument("--no-progress", action="store_true", help="no progress bar")
    r.set_defaults(func=_cmd_rig_run)

    e = sub.add_parser("envelope", help="success over a grid of scenario fields; the highest speed meeting a target")
    e.add_argument("scenario", help="a scenario of the workspace (wall_one_arm, pole, ...) or a .toml")
    e.add_argument("--vary", action="append", required=True, metavar="FIELD=LO:HI[:STEP]",
                   help="a scenario field and its values (LO:HI[:STEP], or A,B,C); repeat for more axes")
    _spec_arg(e, "the prototype to fly")
    _project_arg(e)
    e.add_argument("--target", type=real(gt=0, le=1), default=0.95, help="success rate a cell must meet (0.95)")
    _uncertain_arg(e)
    e.add_argument("--trials", type=schema_field(Trials, "count"), help="trials per cell (default: the scenario's)")
    e.add_argument("--adaptive", action="store_true",
                   help="find the limit speed by bisection, deciding each cell with as few trials as its verdict needs")
    e.add_argument("--along", metavar="FIELD", help="the speed axis for --adaptive (default: the varied speed)")
    e.add_argument("--set", action="append", metavar="SECTION.FIELD=VALUE", help="override a scenario field in "
                   "every cell (repeatable)")
    e.add_argument("-o", "--out", type=output_dir, help="folder for envelope.json and envelope.png (default: "
                   "results/envelope-SCENARIO-SPEC/)")
    e.add_argument("--db", type=output_file, help="results database (default: the workspace's results/rigs.sqlite)")
    e.add_argument("--workers", type=whole(1, 1024), help="local worker processes (default: all cores)")
    e.add_argument("--scheduler", type=scheduler_address, help="tcp://HOST:PORT of a Dask distributed scheduler")
    e.add_argument("--json", action="store_true", help="envelope.json on stdout")
    e.add_argument("--no-progress", action="store_true", help="no progress bars")
    e.set_defaults(func=_cmd_envelope)

    d = sub.add_parser("design", help="search for a design that goes further (Optuna)")
    dsub = d.add_subparsers(dest="design_command", required=True, parser_class=_Parser)
    ds = dsub.add_parser("search", help="spec numbers within buildable bounds, measured by campaigns")
    ds.add_argument("scenario", help="a scenario of the workspace (wall_one_arm, ...) or a .toml")
    ds.add_argument("--vary", action="append", required=True, metavar="FIELD=LO:HI[:log]",
                    help="a spec number and its buildable range, e.g. springs.stiffness_n_m=3000:20000:log (repeat)")
    ds.add_argument("--objective", choices=("limit-speed", "success", "peak-load"), default="limit-speed",
                    help="limit-speed (default: the highest speed meeting --target), success, peak-load")
    ds.add_argument("--budget", type=whole(1, 10000), default=20, help="trials of the search (default 20)")
    ds.add_argument("--trials", type=schema_field(Trials, "count"), default=10,
                    help="rig trials per measurement (default 10)")
    ds.add_argument("--speeds", metavar="LO:HI:STEP", help="the speeds for limit-speed (default: 0.75 to 2.25 "
                    "times the scenario's by 0.125)")
    ds.add_argument("--target", type=real(gt=0, le=1), default=None,
                    help="success rate for limit-speed (default: 0.95, or the most a cell of --trials can meet)")
    ds.add_argument("--max-mass-gain", type=real(ge=0), help="refuse candidates heavier than this share over the "
                    "prototype (e.g. 0.15)")
    ds.add_argument("--seed", type=whole(0), default=0, help="the sampler's seed (default 0)")
    ds.add_argument("--write", metavar="SPEC", help="save the best design as this new spec (cad/NAME.toml), build its "
                    "URDFs and measure it on seeds the search never saw")
    _uncertain_arg(ds, "measure every candidate (and the held-out check) with its toleranced numbers drawn per trial")
    _spec_arg(ds, "the prototype to start from")
    _project_arg(ds)
    ds.add_argument("--set", action="append", metavar="SECTION.FIELD=VALUE", help="override a scenario field")
    ds.add_argument("--db", type=output_file, help="results database (default: the workspace's results/rigs.sqlite)")
    ds.add_argument("--workers", type=whole(1, 1024), help="local worker processes (default: all cores)")
    ds.add_argument("--scheduler", type=scheduler_address, help="tcp://HOST:PORT of a Dask distributed scheduler")
    ds.add_argument("--json", action="store_true", help="the result as JSON on stdout")
    ds.add_argument("--no-progress", action="store_true", help="no progress bars")
    ds.set_defaults(func=_cmd_design_search)
    sn = sub.add_parser("sensitivity", help="rank the toleranced numbers of a prototype by their effect on a "
                       "scenario's outcomes (SALib: Morris screening, Sobol' on the survivors)")
    sn.add_argument("scenario", help="a scenario of the workspace (wall_one_arm, pole, ...) or a .toml")
    sn.add_argument("--params", type=globs, metavar="GLOB,...",
                   help="vary only the toleranced numbers whose field matches, e.g. 'springs.*,contact.*' "
                        "(default: every one)")
    sn.add_argument("--method", choices=("morris", "sobol"), default="morris",
                   help="morris: screening (default); sobol: the screening, then Sobol' indices on its survivors")
    _spec_arg(sn, "the prototype whose numbers are varied")
    _project_arg(sn)
    sn.add_argument("--trials", type=schema_field(Trials, "count"), default=2,
                   help="seeded trials per sample point (default 2; the same seeds at every point)")
    sn.add_argument("--trajectories", type=whole(2, 1000), default=4,
                   help="Morris trajectories: (numbers + 1) points each (default 4)")
    sn.add_argument("--samples", type=power_of_two(4, 65536), default=32,
                   help="Sobol' base sample, a power of two: samples x (survivors + 2) points (default 32)")
    sn.add_argument("--keep", type=whole(1, 50), default=4, help="at most this many survivors go to Sobol' (4)")
    sn.add_argument("--set", action="append", metavar="SECTION.FIELD=VALUE",
                   help="override a scenario field at every point (repeatable)")
    sn.add_argument("-o", "--out", type=output_dir, help="folder for sensitivity.json and sensitivity.png (default: "
                   "results/sensitivity-SCENARIO-SPEC/)")
    sn.add_argument("--db", type=output_file, help="results database (default: the workspace's results/rigs.sqlite)")
    sn.add_argument("--workers", type=whole(1, 1024), help="local worker processes (default: all cores)")
    sn.add_argument("--scheduler", type=scheduler_address, help="tcp://HOST:PORT of a Dask distributed scheduler")
    sn.add_argument("--json", action="store_true", help="sensitivity.json on stdout")
    sn.add_argument("--no-progress", action="store_true", help="no progress bars")
    sn.set_defaults(func=_cmd_sensitivity)

    from .springs.cli import add_parser as add_springs_parser
    from .tuning.cli import add_parser as add_control_parser

    add_springs_parser(sub, _Parser)
    from .spec.cli import add_parser as add_spec_parser

    add_spec_parser(sub, _Parser)
    add_control_parser(sub, _Parser)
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
    from .physics.streams import reserve_stdout_for_python

    reserve_stdout_for_python()
    try:
        status = main()
        sys.stdout.flush()
    except BrokenPipeError:  # e.g. piped into `head`: stop quietly
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 (lives until exit)
        status = 0
    sys.exit(status)
