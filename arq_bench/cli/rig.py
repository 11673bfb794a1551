"""``arq-bench rig run``: a campaign of one scenario on the virtual test rigs; ``rig list``: the rigs.

Neither names a rig: what a rig is and how a trial of it reads in a line are the rig's own
(:func:`arq_bench.rigs.kinds.rig_classes`, :meth:`~arq_bench.rigs.kinds.base.Rig.trial_line`)."""

from __future__ import annotations

import json
import sys
from typing import TYPE_CHECKING

from ..errors import ArqError
from .args import check_output, output_file, real, schema_field, whole
from .common import (
    _engine,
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

if TYPE_CHECKING:
    from ..rigs.run import StoredTrial


def _cmd_rig_list(args) -> int:
    """``rig list``: every rig a scenario can name (``rig = "..."``), with its one line."""
    from ..rigs.kinds import rig_classes

    rigs = rig_classes()
    width = max(map(len, rigs))
    for name, cls in sorted(rigs.items()):
        print(f"{name:{width}s}  {cls.description}")
    return 0


def _cmd_rig_run(args) -> int:
    from ..campaign import ResultStore
    from ..rigs.kinds import rig_classes
    from ..rigs.run import ScenarioCampaign
    from ..rigs.scenario import load_scenario, parse_override
    from ..rigs.trial import planned_contact_s

    ws = _workspace(args)
    overrides = dict(parse_override(o) for o in args.set or [])
    scenario = load_scenario(args.scenario, overrides, ws)
    prototype = _prototype(args, ws, scenario)
    # (refuses what cannot run, before the database is opened)
    campaign = ScenarioCampaign.of(scenario, overrides, prototype, args.trials, name=args.name)
    db = check_output(args.db or ws.results_dir / "rigs.sqlite", "--db")
    export = None
    if args.export:
        from ..logs.export import FORMATS

        fmt, folder = args.export
        if fmt not in FORMATS:
            raise ArqError(f"--export: unknown log format {fmt!r}; one of {', '.join(FORMATS)}")
        export = (fmt, check_output(folder, "--export", folder=True))
    replay = check_output(args.replay, "--replay", folder=True) if args.replay else None
    _reach(args)
    with ResultStore(db) as store, _engine(args) as engine:
        done = campaign.run(store, engine)
    name, summary, records = done.name, done.summary, done.trials
    if export is not None:
        from ..logs.export import export_trials

        requests = campaign.trials[:args.export_trials] if args.export_trials else campaign.trials
        export_trials(requests, export[0], export[1], records, on_written=lambda request, path: print(
            f"exported trial {request.key} ({export[0]}): {_rel(path)}", file=sys.stderr))
    if replay is not None:
        from ..report.replay import replay_request

        by_key = {t.key: t for t in records}
        requests = campaign.trials[:args.replay_trials] if args.replay_trials else campaign.trials
        for request in requests:
            path = replay_request(request, replay / replay_name(request.key), by_key.get(request.key),
                                  title=f"{name} · trial {request.key}")
            print(f"replay of trial {request.key}: {_rel(path)}", file=sys.stderr)
    note = no_contact_note(records, lambda variation: planned_contact_s(scenario, prototype.spec, variation,
                                                                          prototype.urdf_dir))
    if note:
        print(f"note: {note}", file=sys.stderr)
    status = _fail_under(records, args.fail_under)
    if args.json:
        print(json.dumps({"campaign": name, "db": str(db), "spec": prototype.spec.source_path,
                          "outcomes": summary.outcomes, "ran": summary.ran, "resumed": summary.resumed,
                          "trials": [{"key": t.key, "seed": t.seed, "outcome": t.outcome,
                                      "conditions": t.result.get("conditions"), "summary": t.result.get("summary"),
                                      "error": t.error, **({"draw": t.draw} if "draw" in t.result else {})}
                                     for t in records]}, indent=2))
        return status
    print(summary)
    rigs = rig_classes()
    for rec in records:
        if rec.errored:
            print(f"  trial {rec.key}: error: {rec.error}")
            continue
        print(f"  trial {rec.key}: {rigs[rec.summary.get('rig', scenario.rig)].trial_line(rec.outcome, rec.summary)}")
    masses = [t.conditions.get("vehicle_mass_kg") for t in records if not t.errored]
    masses = [m for m in masses if m]
    grams = "" if not masses else f", {min(masses) * 1e3:.0f} g" if max(masses) - min(masses) < 5e-4 else (
        f", {min(masses) * 1e3:.0f}-{max(masses) * 1e3:.0f} g")
    flown = f"{prototype.spec.name} ({_rel(prototype.spec.source_path)}{grams})"
    if prototype.uncertain:
        from ..uncertainty import own_numbers, uncertain_numbers

        own = len(own_numbers(prototype.spec))
        arms = (", the arms' parts alike" if prototype.parts_alike or not own else
                f", {own} of them each arm's own (spring, Hall chain, cage contact)")
        flown += (f" under uncertainty: {len(uncertain_numbers(prototype.spec))} numbers drawn per trial{arms} "
                  "(--json shows each draw)")
    print(f"flown: {flown}; results in {_rel(db)} (campaign {name!r})")
    return status


def replay_name(key: str) -> str:
    """The file name of a trial's replay page: ``trial-0000.html``."""
    return "trial-" + key.replace("/", "-") + ".html"


def _stored(args):
    """The stored trial ``rig replay`` / ``rig plot`` names, from the results database (which must exist)."""
    from ..campaign import ResultStore
    from ..rigs.run import stored_trial

    ws = _workspace(args)
    db = args.db or ws.results_dir / "rigs.sqlite"
    if not db.is_file():
        raise ArqError(f"{db}: no results database there (run `arq-bench rig run` first, or give --db)")
    with ResultStore(db) as store:
        return stored_trial(store, args.campaign, args.trial)


def _cmd_rig_replay(args) -> int:
    """``rig replay CAMPAIGN TRIAL -o PAGE``: re-fly a stored trial with a recorder, write its replay page."""
    from ..report.replay import replay_request
    from ..rigs.run import request_of

    stored = _stored(args)
    path = replay_request(request_of(stored), args.output, stored, title=f"{args.campaign} · trial {args.trial}")
    print(f"replay of trial {args.trial} ({stored.outcome}): {_rel(path)} ({path.stat().st_size / 1e6:.1f} MB)")
    return 0


def _cmd_rig_plot(args) -> int:
    """``rig plot CAMPAIGN TRIAL -o FIGURE``: re-fly a stored trial with a recorder, write its time series."""
    from ..report.trial_plot import write_trial_plot
    from ..rigs.record import Recorder
    from ..rigs.run import check_reflown, fly, request_of

    stored = _stored(args)
    result, _ = fly(request_of(stored), Recorder())
    check_reflown(result, stored, "re-flown for its plot")
    path = write_trial_plot(result.recording, args.output)
    print(f"time series of trial {args.trial} ({stored.outcome}): {_rel(path)}")
    return 0


def _fail_under(records: list[StoredTrial], rate: float | None) -> int:
    """``rig run --fail-under RATE``: 1 (and one line on stderr) when the campaign's success rate,
    the point rate successes / trials (a trial that errored counts as a failure), is below RATE;
    else 0."""
    from ..rigs.outcome import succeeded

    if rate is None:
        return 0
    k, n = sum(succeeded(t.outcome) for t in records), len(records)
    if n and k / n >= rate:
        return 0
    print(f"fail: success {k}/{n} ({k / n if n else 0.0:.2f}) is below --fail-under {rate:g}", file=sys.stderr)
    return 1


def no_contact_note(records: list[StoredTrial], planned_contact) -> str | None:
    """One line when no trial of a campaign touched the obstacle (each ended ``no_contact``, or
    ``false_detection`` with no contact at all), with what that usually means; None otherwise.
    ``planned_contact(variation)``: when a trial's approach was planned to reach the obstacle (s), to
    tell a detection before it."""
    from ..rigs.outcome import Outcome

    def untouched(r: StoredTrial) -> bool:
        return r.outcome == Outcome.NO_CONTACT or (r.outcome == Outcome.FALSE_DETECTION
                                                   and r.summary.get("contact_time_s") is None)

    if not records or not all(untouched(r) for r in records):
        return None
    early = []
    for r in records:
        t = r.summary.get("detection_time_s")
        if t is not None:
            early.append((t, planned_contact(r.variation)))
    text = (f"every trial ({len(records)}/{len(records)}) ended without touching the obstacle "
            f"({' or '.join(sorted({str(r.outcome) for r in records}))}): "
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


def add_parser(sub, parser_class) -> None:
    """Add these commands to the top-level sub-parsers."""
    from ..rigs.scenario import Trials

    rig = sub.add_parser("rig", help="run the virtual test rigs")
    rsub = rig.add_subparsers(dest="rig_command", required=True, parser_class=parser_class)
    r = rsub.add_parser("run", help="run a campaign of one scenario (testbench name or file)")
    r.add_argument("scenario", help="e.g. wall_one_arm, pole, passive_hit, or a path to a .toml")
    spec_arg(r, "the prototype to fly (default: the scenario's vehicle.spec, else the workspace's default)")
    project_arg(r)
    r.add_argument("--trials", type=schema_field(Trials, "count"), help="number of trials (default: the scenario's)")
    uncertain_arg(r, parts_alike=True)
    set_arg(r, "override a scenario field, e.g. conditions.speed_m_s=2.0 (repeatable)")
    db_arg(r)
    r.add_argument("--name", help="campaign name in the database (default: scenario/spec-hash of its configuration)")
    workers_arg(r)
    scheduler_arg(r)
    json_arg(r, "the trials' summaries as JSON on stdout")
    r.add_argument("--fail-under", type=real(ge=0, le=1), metavar="RATE",
                   help="exit 1 when the success rate (successes / trials, an errored trial a failure) is below "
                        "RATE (0 to 1)")
    r.add_argument("--export", nargs=2, metavar=("FORMAT", "DIR"),
                   help="also write the trials as logs into DIR: FORMAT ulog (PX4 ULog, trial-KEY.ulg: Flight "
                        "Review, PlotJuggler) or mcap (a ROS 2 bag folder trial-KEY/ with MCAP storage: Foxglove, "
                        "PlotJuggler); each trial is re-flown from its seed and variation with its sensors recorded "
                        "at their rates (the same trial: its numbers do not change); every trial of the run unless "
                        "--export-trials")
    r.add_argument("--export-trials", type=whole(1), metavar="N",
                   help="with --export: only the first N trials of the run (by key)")
    r.add_argument("--replay", metavar="DIR",
                   help="also write each trial's replay page into DIR (trial-KEY.html: its 3D scene and time "
                        "series, one file that opens from disk); re-flown from its seed as --export does; every "
                        "trial of the run unless --replay-trials")
    r.add_argument("--replay-trials", type=whole(1), metavar="N",
                   help="with --replay: only the first N trials (by key)")
    no_progress_arg(r)
    r.set_defaults(func=_cmd_rig_run)
    for name, func, what, default in (
            ("replay", _cmd_rig_replay, "write a stored trial's replay page: its 3D scene and time series in one "
             "HTML file that opens from disk", "trial.html"),
            ("plot", _cmd_rig_plot, "write a stored trial's time series as a figure (Hall d, compression, speed, "
             "tilt, thrusts, mode)", "trial.png")):
        p = rsub.add_parser(name, help=what)
        p.add_argument("campaign", help="the campaign's name in the database (rig run prints it)")
        p.add_argument("trial", help="the trial's key, e.g. 0000")
        p.add_argument("-o", "--output", type=output_file, default=default,
                       help=f"the file to write (default: {default})")
        db_arg(p)
        project_arg(p)
        p.set_defaults(func=func)
    rl = rsub.add_parser("list", help="list the rigs a scenario can name, one line each")
    rl.set_defaults(func=_cmd_rig_list)
