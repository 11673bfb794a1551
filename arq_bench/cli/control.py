"""``arq-bench control tune`` and ``control margins``: the loops of a prototype, its gains and designed ones."""

from __future__ import annotations

import json
import math
import sys

from .common import json_arg, project_arg, spec_arg

_WRITTEN = ("rate_p", "rate_i", "rate_d", "attitude_p", "k_x", "k_v", "k_r", "k_omega")
_DIGITS = 4


def _table(title: str, report) -> None:
    print(title)
    print(f"  {'loop':<18} {'gains':<48} {'crossover':>10} {'GM dB':>7} {'PM deg':>7} {'DM ms':>7}  check")
    for lm in report:
        gains = ", ".join(f"{k} {v:.4g}" for k, v in lm.gains.items())
        gm = "inf" if math.isinf(lm.gain_margin_db) else f"{lm.gain_margin_db:.1f}"
        verdict = ("not flown" if lm.minimum is None else (lm.failure() or
                   f"ok (min {lm.minimum.gain_margin_db:g} dB, {lm.minimum.phase_margin_deg:g} deg)"))
        if not lm.stable:
            verdict = "UNSTABLE" if lm.minimum is not None else "unstable, not flown"
        print(f"  {lm.name:<18} {gains:<48} {lm.crossover_rad_s:>7.1f} r/s {gm:>7} {lm.phase_margin_deg:>7.1f} "
              f"{lm.delay_margin_s * 1e3:>7.1f}  {verdict}")


def _json(obj) -> str:
    def clean(o):
        if isinstance(o, float) and not math.isfinite(o):
            return None
        if isinstance(o, dict):
            return {k: clean(v) for k, v in o.items()}
        if isinstance(o, (list, tuple)):
            return [clean(v) for v in o]
        return o
    return json.dumps(clean(obj), indent=2, default=lambda o: o.__dict__)


def _model(args):
    from ..spec import load_spec
    from ..tuning.check import model_of
    from .common import _workspace

    ws = _workspace(args)
    path = ws.spec_path(args.spec)
    spec = load_spec(path)
    return ws, path, spec, model_of(spec)


def cmd_margins(args) -> int:
    from ..tuning.check import loop_report
    from ..tuning.loops import Gains

    _, path, spec, model = _model(args)
    report = loop_report(model, Gains.of(spec))
    if args.json:
        print(_json({"spec": str(path), "model": model.__dict__, "loops": [lm.as_dict() for lm in report]}))
    else:
        _table(f"{path}: the spec's gains ({model.mass_kg:.3f} kg)", report)
    return 1 if any(lm.failure() for lm in report) else 0


def cmd_tune(args) -> int:
    from ..spec.writer import rewrite_numbers
    from ..tuning.check import loop_report
    from ..tuning.design import DESIGN_TARGET, design_gains
    from ..tuning.loops import Gains

    ws, path, spec, model = _model(args)
    if args.write:
        from ..workspace import home_of

        home_of(path).check_writable(f"control tune --write {path}")
    current = Gains.of(spec)
    before = loop_report(model, current)
    try:
        designed, crossovers = design_gains(model, current)
    except ValueError as exc:
        from ..errors import ArqError

        raise ArqError(f"{path}: control tune: {exc}") from None
    rounded = Gains(**{k: tuple(float(f"{v:.{_DIGITS}g}") for v in getattr(designed, k)) for k in _WRITTEN})
    after = loop_report(model, rounded)
    out = {"spec": str(path), "model": model.__dict__, "method": "loop shaping (arq_bench.tuning.design)",
           "design_target": DESIGN_TARGET.__dict__, "current": [lm.as_dict() for lm in before],
           "designed": [lm.as_dict() for lm in after], "designed_gains": rounded.as_dict()}
    if not args.json:
        _table(f"{path}: the spec's gains ({model.mass_kg:.3f} kg, motor {model.motor_time_constant_s * 1e3:.1f} ms)",
               before)
        _table(f"designed (loop shaping to GM >= {DESIGN_TARGET.gain_margin_db:g} dB, PM >= "
               f"{DESIGN_TARGET.phase_margin_deg:g} deg):", after)
    if args.write:
        bad = [lm.name for lm in after if lm.failure()]
        if bad:
            print(f"not written: the designed gains fail the check on {', '.join(bad)}", file=sys.stderr)
            return 1
        worst = {kind: min((lm for lm in after if lm.kind == kind), key=lambda lm: lm.phase_margin_deg)
                 for kind in ("rate", "attitude", "position", "moment")}
        notes = {}
        for k in _WRITTEN:
            kind = {"rate_p": "rate", "rate_i": "rate", "rate_d": "rate", "attitude_p": "attitude",
                    "k_x": "position", "k_v": "position"}.get(k, "moment")
            w = worst[kind]
            notes[k] = (f"arq-bench control tune: loop shaping of the linearized {kind} loops for "
                        f"{model.mass_kg:.3f} kg, J diag {', '.join(f'{j:.3g}' for j in model.inertia_kg_m2)} kg m2, "
                        f"motor {model.motor_time_constant_s * 1e3:.1f} ms, to GM >= {DESIGN_TARGET.gain_margin_db:g} "
                        f"dB and PM >= {DESIGN_TARGET.phase_margin_deg:g} deg; least: {w.name} GM "
                        f"{w.gain_margin_db:.1f} dB, PM {w.phase_margin_deg:.1f} deg, delay margin "
                        f"{w.delay_margin_s * 1e3:.1f} ms at {w.crossover_rad_s:.1f} rad/s")
        for k in _WRITTEN:  # one number a call: each with its own note
            rewrite_numbers(path, {f"control.{k}": list(getattr(rounded, k))}, "derived", notes[k])
        out["written"] = str(path)
        if not args.json:
            print(f"wrote [control] {', '.join(_WRITTEN)} into {path} (source = \"derived\")")
    if args.json:
        print(_json(out))
    return 0


def add_parser(sub, parser_class) -> None:
    """Add ``control`` and its sub-commands to the top-level sub-parsers."""
    control = sub.add_parser("control", help="the loops' margins and gains designed for the prototype's body")
    csub = control.add_subparsers(dest="control_command", required=True, parser_class=parser_class)
    for name, func, what in (("tune", cmd_tune, "design rate, attitude and position gains for the prototype; "
                                               "print the margins of the spec's gains and of the designed ones"),
                             ("margins", cmd_margins, "gain, phase and delay margins of the spec's loops "
                                                      "(exit 1 if one is below the minimum)")):
        p = csub.add_parser(name, help=what)
        spec_arg(p)
        project_arg(p)
        json_arg(p)
        if name == "tune":
            p.add_argument("--write", action="store_true", help="write the designed gains into --spec")
        p.set_defaults(func=func)
