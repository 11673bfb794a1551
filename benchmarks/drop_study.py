"""The drop rig, studied: which orientation loads the arms, compliant against rigid, and the 20° flip.

Every figure comes from the drop rig itself (the campaigns `arq-bench rig run drop --set ...`
would run, the scenario's seeded variation included) or, for the flip, from the world stepped as
the rig sets it up; docs/fidelity.md ("The drop rig") keeps the tables.

    python benchmarks/drop_study.py geometry       # what lands first, and each arm's share, per orientation
    python benchmarks/drop_study.py orientations   # compliant vs rigid per orientation (campaigns)
    python benchmarks/drop_study.py steps          # the scenario's drop at 1, 2 and 4 kHz
    python benchmarks/drop_study.py flip           # the 20° roll: flips, bounce, threshold, reference
    python benchmarks/drop_study.py diagonal       # tilted towards an arm: the rig against the reference
    python benchmarks/drop_study.py recovery       # ... with PyBullet's penetration recovery changed
    python benchmarks/drop_study.py cage           # ... the reference with the cage's contact law changed
    python benchmarks/drop_study.py all
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import tempfile
from pathlib import Path

from arq_bench.campaign import Engine, ResultStore
from arq_bench.physics.world import CONTACT_ERP
from arq_bench.rigs.kinds.drop import axial_share, tilt_toward, touch_order
from arq_bench.rigs.run import Prototype, ScenarioCampaign
from arq_bench.rigs.scenario import load_scenario
from arq_bench.spec import load_spec
from arq_bench.workspace import Workspace, packaged

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "rigs"))
from drop_trials import AFTER_S, bounce, drop_summary  # noqa: E402
from planar_drop import penalty_drop, plastic_drop, roll_plane_model, tip_over_rate  # noqa: E402  (the independent reference)

G = 9.81
VARIANTS = (("compliant", "no_battery"), ("rigid", "rigid_no_battery"))
ORIENTATIONS = (("level (the paper's figure)", (0.0, 0.0)),
                ("roll 20° (two cages, issue 14)", (20.0, 0.0)),
                *((f"{b}° towards arm 1", tilt_toward(b, -45.0)) for b in (15, 30, 35, 45, 60, 90)))


def _workspace() -> Workspace:
    return packaged()  # the paper's ARQ as this checkout ships it (tools/sync_paper_arq.py)


def _mean(xs, scale=1.0, fmt=".0f") -> str:
    xs = [x for x in xs if x is not None]
    if not xs:
        return "–"
    m = statistics.fmean(xs) * scale
    sd = statistics.pstdev(xs) * scale if len(xs) > 1 else 0.0
    return f"{m:{fmt}} ± {sd:{fmt}}"


def geometry() -> None:
    spec = load_spec()
    print("What meets the floor first (touch_order: the lowest point of each part below the body frame's origin) "
          "and the share of a vertical floor force each arm's cage takes along its arm (axial_share)\n")
    print("| orientation (roll, pitch) | first | second | shares, arms 1-4 |")
    print("|---|---|---|---|")
    cases = (("level", (0.0, 0.0)), ("roll 2°", (2.0, 0.0)), ("roll 8°", (8.0, 0.0)), ("roll 14°", (14.0, 0.0)),
             ("roll 20°", (20.0, 0.0)),
             *((f"{b}° towards arm 1", tilt_toward(b, -45.0)) for b in (2, 8, 15, 30, 35, 45, 60, 90)))
    for label, (roll, pitch) in cases:
        order = touch_order(spec, "no_battery", roll, pitch)
        shares = ", ".join(f"{round(axial_share(spec, roll, pitch, a), 2) + 0.0:.2f}" for a in range(1, 5))
        print(f"| {label} ({roll:.2f}, {pitch:.2f}) | {order[0].part}, {order[0].height_m * 1e3:.1f} mm "
              f"| {order[1].part}, {order[1].height_m * 1e3:.1f} mm | {shares} |")


def orientations(trials: int, workers: int) -> None:
    ws = _workspace()
    spec = load_spec()
    print(f"{trials} trials per cell, the scenario's variation (testbench/drop.toml); mean ± sd\n")
    print("| orientation (roll, pitch) | first touch (geometry) | robot | first contact | lowered arm in, mm "
          "(bottomed) | hard stop N (N·s) | cage N | body, 1st impact g | body meets floor m/s | body peak g "
          "| outcomes | upside down |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp, ResultStore(Path(tmp) / "drop.sqlite") as store, \
            Engine(workers, progress=False) as engine:
        for label, (roll, pitch) in ORIENTATIONS:
            first = touch_order(spec, "no_battery", roll, pitch)[0].part
            arm = max(range(1, 5), key=lambda a: axial_share(spec, roll, pitch, a))
            share = axial_share(spec, roll, pitch, arm)
            for name, variant in VARIANTS:
                overrides = {"conditions.drop_roll_deg": round(roll, 2), "conditions.drop_pitch_deg": round(pitch, 2),
                             "vehicle.variant": variant, "trials.count": trials}
                scenario = load_scenario("drop", overrides, ws)
                prototype = Prototype.of(ws, scenario)
                done = ScenarioCampaign.of(scenario, overrides, prototype).run(store, engine)
                sums = [t.summary for t in done.trials if not t.errored]
                outcomes: dict[str, int] = {}
                for s in sums:
                    outcomes[s["outcome"]] = outcomes.get(s["outcome"], 0) + 1
                firsts: dict[str, int] = {}
                for s in sums:
                    firsts[s["first_contact_part"]] = firsts.get(s["first_contact_part"], 0) + 1
                q = [s["max_compression_m"][arm - 1] if s["max_compression_m"] else None for s in sums]
                stroke = spec.geometry.stroke_m
                bottomed = sum(1 for x in q if x is not None and x > stroke - 2e-4)
                compliant = name == "compliant"
                print(f"| {label} ({roll:.1f}, {pitch:.1f}) | {first}; arm {arm} share {share:.2f} | {name} | "
                      + ", ".join(f"{k} {v}" for k, v in sorted(firsts.items())) + " | "
                      + (f"{_mean(q, 1e3, '.1f')} ({bottomed})" if compliant else "locked") + " | "
                      + (f"{_mean([s['peak_stop_force_n'] for s in sums])} "
                         f"({_mean([s['peak_stop_impulse_n_s'] for s in sums], 1, '.3f')})" if compliant else "–")
                      + f" | {_mean([s['peak_cage_force_n'] for s in sums])}"
                      f" | {_mean([s['first_impact_peak_acc_m_s2'] for s in sums], 1 / G)}"
                      f" | {_mean([s['body_touchdown_speed_m_s'] for s in sums], 1, '.2f')}"
                      f" | {_mean([s['peak_body_acc_m_s2'] for s in sums], 1 / G)}"
                      f" | " + ", ".join(f"{k} {v}" for k, v in sorted(outcomes.items()))
                      + f" | {sum(1 for s in sums if (s['end_tilt_deg'] or 0) > 90)}/{len(sums)} |", flush=True)


def steps() -> None:
    print("The scenario's drop, nominal orientation (no variation), at three physics rates\n")
    print("| robot | physics | lowered arm in, mm | hard stop N (N·s) | cage N | body, 1st impact g "
          "| body meets floor m/s | body peak g | end tilt ° |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, variant in VARIANTS:
        for hz in (1000.0, 2000.0, 4000.0):
            s = drop_summary({"vehicle.variant": variant}, physics_hz=hz)
            q = max(s.max_compression_m) if s.max_compression_m else 0.0
            print(f"| {name} | {hz / 1e3:.0f} kHz | {q * 1e3:.1f} | {s.peak_stop_force_n:.0f} "
                  f"({s.peak_stop_impulse_n_s:.3f}) | {s.peak_cage_force_n:.0f} | "
                  f"{(s.first_impact_peak_acc_m_s2 or 0) / G:.0f} | {s.body_touchdown_speed_m_s or float('nan'):.2f} | "
                  f"{s.peak_body_acc_m_s2 / G:.0f} | {s.end_tilt_deg:.0f} |", flush=True)


def flip() -> None:
    spec = load_spec()
    print("1. The flip's map: tilt 1.5 s after release (over 90°: upside down), roll-only drops, with the world's "
          "penetration recovery and PyBullet's default; the largest roll rate 30 ms after the first contact as a "
          "share of the tip-over rate\n")
    rolls = range(12, 29)
    print("| contactERP | robot | physics | " + " | ".join(f"{r}°" for r in rolls)
          + " | upside down | rate / tip-over |")
    print("|---|---|---|" + "---|" * (len(rolls) + 2))
    for erp in (CONTACT_ERP, 0.2):
        for name, variant in VARIANTS:
            model = roll_plane_model(spec, variant)
            for hz in (1000.0, 4000.0, 10000.0):
                bs = [bounce(variant, r, hz, engine={"contactERP": erp}) for r in rolls]
                ends = [b["end_tilt"] for b in bs]
                share = max(abs(b["roll_rate"]) / tip_over_rate(model, b["roll_deg"]) for b in bs)
                print(f"| {erp:g} | {name} | {hz / 1e3:.0f} kHz | " + " | ".join(f"{e:.0f}" for e in ends)
                      + f" | {sum(e > 90 for e in ends)}/{len(ends)} | {share:.2f} |", flush=True)
    print(f"\n2. The bounce at roll 20°, {AFTER_S * 1e3:.0f} ms after the first contact, against the roll rate "
          "that tips the robot over its far cage (tests/rigs/planar_drop.py tip_over_rate)\n")
    print("| robot | physics | vertical velocity m/s | roll rate rad/s | tip-over rate rad/s | largest tilt ° |")
    print("|---|---|---|---|---|---|")
    for name, variant in VARIANTS:
        model = roll_plane_model(spec, variant)
        for hz in (1000.0, 2000.0, 4000.0, 10000.0, 20000.0, 40000.0):
            b = bounce(variant, 20.0, hz)
            print(f"| {name} | {hz / 1e3:.0f} kHz | {b['vz']:.2f} | {b['roll_rate']:.2f} | "
                  f"{tip_over_rate(model, b['roll_deg']):.2f} | {b['max_tilt']:.0f} |", flush=True)
    print("\n3. Against the independent roll-plane reference (rigid body, plastic centre-body contact, the "
          "model's cage contact law), and the roll rate that tips the robot over its far cage\n")
    print("| roll | reference vz m/s | reference roll rate rad/s | PyBullet 10 kHz, rigid: vz, roll rate "
          "| tip-over rate rad/s |")
    print("|---|---|---|---|---|")
    model = roll_plane_model(spec, "rigid_no_battery")
    for roll in (10.0, 15.0, 20.0, 25.0, 30.0):
        ref = plastic_drop(model, roll, t_end=AFTER_S)
        b = bounce("rigid_no_battery", roll, 10000.0)
        print(f"| {roll:.0f}° | {ref.vz:.2f} | {ref.roll_rate:.2f} | {b['vz']:.2f}, {b['roll_rate']:.2f} "
              f"| {tip_over_rate(model, ref.roll_deg):.2f} |", flush=True)


def diagonal() -> None:
    spec = load_spec()
    print(f"6. Tilted towards arm 1 (turning about the axis across it), {AFTER_S * 1e3:.0f} ms after the first "
          "contact: the rig against the plane reference along that arm, with the centre body's contact plastic "
          "and sequential, or stiff, damped and simultaneous (planar_drop.penalty_drop)\n")
    print("| tilt | reference, plastic: vz, rate | reference, damped spring | robot | 1 kHz: vz, rate (largest tilt °) "
          "| 10 kHz: vz, rate (largest tilt °) |")
    print("|---|---|---|---|---|---|")
    for tilt in (10.0, 15.0, 20.0, 30.0):
        roll, pitch = tilt_toward(tilt, -45.0)
        model = roll_plane_model(spec, "rigid_no_battery", lowered_deg=-45.0)
        ref, soft = plastic_drop(model, tilt, t_end=AFTER_S), penalty_drop(model, tilt, t_end=AFTER_S)
        for name, variant in VARIANTS:
            cells = []
            for hz in (1000.0, 10000.0):
                b = bounce(variant, roll, hz, pitch_deg=pitch, lowered_deg=-45.0)
                cells.append(f"{b['vz']:.2f}, {b['roll_rate']:.2f} ({b['max_tilt']:.0f})")
            print(f"| {tilt:.0f}° | {ref.vz:.2f}, {ref.roll_rate:.2f} | {soft.vz:.2f}, {soft.roll_rate:.2f} | {name} "
                  f"| {cells[0]} | {cells[1]} |", flush=True)


def recovery() -> None:
    print("4. The solver's penetration recovery (PyBullet's contactERP) at roll 20°, 4 kHz\n")
    print("| contactERP | robot | vz m/s | roll rate rad/s | largest tilt ° | tilt at 1.5 s ° |")
    print("|---|---|---|---|---|---|")
    for erp in (CONTACT_ERP, 0.2, 0.8):
        for name, variant in VARIANTS:
            b = bounce(variant, 20.0, 4000.0, engine={"contactERP": erp})
            label = f"{erp:g} (the world's)" if erp == CONTACT_ERP else f"{erp:g}"
            print(f"| {label} | {name} | {b['vz']:.2f} | {b['roll_rate']:.2f} | {b['max_tilt']:.0f} "
                  f"| {b['end_tilt']:.0f} |", flush=True)


def cage_law() -> None:
    spec = load_spec()
    model = roll_plane_model(spec, "rigid_no_battery")
    print(f"5. The reference at roll 20° with the cage's contact law changed ({AFTER_S * 1e3:.0f} ms after the "
          "first contact; the spec's law is 600 N/m and 15 N s/m per point)\n")
    print("| cage stiffness N/m | cage damping N s/m | friction | vz m/s | roll rate rad/s | tip-over rate rad/s |")
    print("|---|---|---|---|---|---|")
    for k, c, mu in ((600.0, 15.0, None), (6000.0, 15.0, None), (600.0, 150.0, None), (60.0, 1.5, None),
                     (600.0, 15.0, 0.0)):
        m = dataclasses.replace(model, cage_k_n_m=k, cage_c_n_s_m=c,
                                **({} if mu is None else {"cage_mu": mu, "body_mu": mu}))
        b = plastic_drop(m, 20.0, t_end=AFTER_S)
        print(f"| {k:g} | {c:g} | {'as modelled' if mu is None else mu} | {b.vz:.2f} | {b.roll_rate:.2f} "
              f"| {tip_over_rate(m, b.roll_deg):.2f} |", flush=True)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("part", choices=("geometry", "orientations", "steps", "flip", "diagonal", "recovery", "cage", "all"))
    p.add_argument("--trials", type=int, default=10, help="trials per cell (orientations)")
    p.add_argument("--workers", type=int, default=None)
    args = p.parse_args()
    if args.part in ("geometry", "all"):
        geometry()
    if args.part in ("orientations", "all"):
        orientations(args.trials, args.workers)
    if args.part in ("steps", "all"):
        steps()
    if args.part in ("flip", "all"):
        flip()
    if args.part in ("diagonal", "all"):
        diagonal()
    if args.part in ("recovery", "all"):
        recovery()
    if args.part in ("cage", "all"):
        cage_law()
    return 0


if __name__ == "__main__":
    sys.exit(main())
