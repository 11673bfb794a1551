"""Calibrate the two impact parameters of the default ARQ against the paper's one-arm wall test.

The paper gives, for the single-arm wall collision at 2.58 m/s: a full stop 32 ms after
contact and a collision intensity of 0.97. Two parameters of the model are unknown and set
what those two figures come out as: the shock absorber's stiffness (how far the arm goes in
under the impact force: the intensity) and the cage's contact stiffness (how soft the whole
impact is: the stop time). Everything else is fixed beforehand.

Procedure (run once; the result is written into cad/arq.toml by hand, with this module named
in the provenance):

1. a series-spring estimate to start from: the body (the model's 1.419 kg) stopped in a quarter period
   of 32 ms needs an effective stiffness k = m (pi / (2 t))^2 = 3.4 kN/m and a peak force
   v sqrt(k m) = 180 N; the absorber reaching 0.97 of its 12 mm stroke under that force
   (with its 4 N preload) needs k_s = 15.1 kN/m; in series with it the cage is 4.4 kN/m;
2. a grid of (k_s, per-point contact stiffness) around it, each point one nominal trial of
   testbench/wall_one_arm.toml (no variation, no sensor noise), measuring the full stop and
   the intensity the detector reports;
3. the point closest to (32 ms, 0.97) in relative terms.

The contact stiffness is written as the factor that gives it on the paper's cage's model
(``contact.cage_contact_factor``: 800 N/m over the model's 313,886 N/m at the tip, one sphere
engaged), so that another cage's contact follows its own model (:mod:`arq_bench.parts.cage`).

The cage's contact damping is assumed, not calibrated: 15 N s/m per contact point. (It was
30 N s/m while the approach still arrived braking and pitched back; in steady, level flight
at 2.58 m/s a 30 N s/m damper alone stops the vehicle in 29 ms whatever the contact stiffness
(200 to 1200 N/m), so no point of the grid could reach the paper's 32 ms.)

    python -m arq_bench.checks.calibration
"""

from __future__ import annotations

import itertools
import math

from ..errors import ArqError
from ..model.assembly import vehicle_mass_properties
from ..parts.cage import cage_contact
from ..rigs.scenario import load_scenario
from ..rigs.trial import run_trial
from ..spec import load_spec
from ..springs.identify import series_estimate  # the one implementation (re-exported here)

STIFFNESS_GRID_N_M = (9000.0, 10500.0, 12000.0, 13500.0, 15000.0)
CONTACT_GRID_N_M = (450.0, 600.0, 800.0, 1000.0, 1200.0)
__all__ = ["calibrate", "series_estimate"]


def calibrate() -> list[dict]:
    scenario = load_scenario("wall_one_arm", {"variation.speed_rel": 0.0, "variation.yaw_deg": 0.0,
                                              "variation.lateral_m": 0.0, "variation.sensor_noise": False})
    if scenario.paper.full_stop_s is None or scenario.paper.intensity is None:
        raise ArqError(f"{scenario.source_path}: [paper] needs full_stop_s and intensity to calibrate against")
    paper = scenario.paper
    rows = []
    # The per-point contact stiffness is derived from the cage's model (arq_bench/parts/cage.py):
    # each grid point is the calibration factor that gives it, k_c x engaged points / tip stiffness.
    nominal = load_spec()
    cage = cage_contact(nominal, 1.0, 1.0, 1.0)
    for k_s, k_c in itertools.product(STIFFNESS_GRID_N_M, CONTACT_GRID_N_M):
        factor = k_c * cage.engaged_points / cage.tip_stiffness_n_m
        spec = load_spec(overrides={"springs.stiffness_n_m": k_s, "contact.cage_contact_factor": factor})
        s = run_trial(scenario, 0, spec=spec, record=False).summary
        stop, intensity = s.full_stop_after_contact_s, s.intensity
        if stop is None or intensity is None:  # never stopped, or never detected: no fit here
            err = math.inf
        else:
            err = math.hypot(stop / paper.full_stop_s - 1, intensity / paper.intensity - 1)
        rows.append({"k_spring": k_s, "k_contact": k_c, "full_stop_s": stop, "intensity": intensity,
                     "error": err, "outcome": s.outcome})
    return sorted(rows, key=lambda r: r["error"])


def main() -> None:
    spec = load_spec()
    sc = load_scenario("wall_one_arm")
    est = series_estimate(vehicle_mass_properties(spec).mass, sc.paper.speed_m_s, sc.paper.full_stop_s,
                          sc.paper.intensity, spec.geometry.stroke_m, spec.springs.preload_n)
    print("series estimate: " + ", ".join(f"{k} {v:.1f}" for k, v in est.items()))
    print("k_spring N/m  k_contact N/m  full stop ms  intensity  error")
    for r in calibrate():
        stop = "-" if r["full_stop_s"] is None else f"{r['full_stop_s'] * 1e3:.1f}"
        intensity = "-" if r["intensity"] is None else f"{r['intensity']:.3f}"
        print(f"{r['k_spring']:11.0f}  {r['k_contact']:13.0f}  {stop:>12s}  {intensity:>9s}  {r['error']:.3f}  "
              f"{r['outcome']}")


if __name__ == "__main__":
    main()
