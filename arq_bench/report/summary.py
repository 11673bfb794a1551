"""``arq-bench spec summary``: one page of what a prototype is, from its spec and its built model.

The vehicle: mass, centre of mass and inertia of the whole robot at rest (arms at full length),
from the same assembly its URDF is built from (:func:`~arq_bench.model.assembly.vehicle_mass_properties`;
no PyBullet). The rotors: thrust-to-weight, hover throttle as a share of the maximum thrust and of
the PWM cap (the PX4 linear thrust model: the command is the thrust over the cap's), disc loading
over the four discs, hover power and an endurance estimate from the battery. Then one section per
designed part, each from a small provider function returning a dict (:data:`PROVIDERS`), so that a
part's own analysis can replace today's figures: the Hall chain, the cage, the springs' margins
and the control loops' margins.

Hover power. With ``fidelity.motor_electrical`` on, from the spec's electric motor model
(:class:`~arq_bench.physics.rotors.ElectricMotor`): the winding current and voltage that hold the
hover speed, the battery's current through its internal resistance; else momentum theory, the
ideal induced power ``T^1.5 / sqrt(2 rho A)`` of each rotor over :data:`FIGURE_OF_MERIT` and
:data:`DRIVE_EFFICIENCY`. The summary says which. The momentum-theory figure is given beside the
motor model's as a check: the figure of merit the motor model implies (ideal over its shaft
power) must be below 1.

Endurance: :data:`USABLE_FRACTION` of ``rotors.battery_capacity_ah`` at the hover current
(none without a capacity).
"""

from __future__ import annotations

import math

from ..spec.schema import GRAVITY_M_S2, PrototypeSpec

AIR_DENSITY_KG_M3 = 1.225
"""ISA sea-level air density (15 deg C, 1013.25 hPa): the lab's air, near enough."""
FIGURE_OF_MERIT = 0.6
"""A small propeller's hover figure of merit (ideal induced power over shaft power; 0.5-0.7 for
5- to 10-inch props): for the momentum-theory power without the electric motor model."""
DRIVE_EFFICIENCY = 0.8
"""Motor and ESC together, shaft power over battery power near hover (0.75-0.85 for brushless
drives of this class): for the momentum-theory power without the electric motor model."""
USABLE_FRACTION = 0.8
"""Share of a LiPo's rated charge flown before landing (to about 3.5 V a cell under load)."""


def vehicle(spec: PrototypeSpec) -> dict:
    """Mass (kg), centre of mass (m, body frame) and inertia about it (kg m^2) of the whole vehicle."""
    from ..model.assembly import vehicle_mass_properties

    mp = vehicle_mass_properties(spec)
    return {"mass_kg": mp.mass, "com_m": list(mp.com), "inertia_kg_m2": [list(r) for r in mp.inertia]}


def rotors(spec: PrototypeSpec, mass_kg: float) -> dict:
    """Thrust, throttle, disc loading, hover power and endurance of a vehicle of ``mass_kg``."""
    n = spec.arm_count
    t_max, t_cap = spec.rotor_thrust_limits_n
    weight = mass_kg * GRAVITY_M_S2
    t_hover = weight / n
    area = math.pi * spec.geometry.prop_radius_m ** 2
    ideal_w = n * t_hover ** 1.5 / math.sqrt(2.0 * AIR_DENSITY_KG_M3 * area)
    out = {"rotor_count": n, "max_thrust_n": t_max, "cap_thrust_n": t_cap, "hover_thrust_n": t_hover,
           "thrust_to_weight": n * t_max / weight, "cap_to_weight": n * t_cap / weight,
           "hover_throttle_of_max": t_hover / t_max, "hover_throttle_of_cap": t_hover / t_cap,
           "disc_loading_n_m2": weight / (n * area), "ideal_hover_power_w": ideal_w}
    r = spec.rotors
    if spec.fidelity.motor_electrical:
        from ..physics.rotors import ElectricMotor, RotorModel

        model = RotorModel.from_spec(spec)
        motor = ElectricMotor.from_spec(spec, model)
        omega = math.sqrt(t_hover / model.k_f)
        i_motor, v_motor = motor.current_a(omega), motor.motor_voltage_v(omega)
        p_motors = n * v_motor * i_motor
        # The battery delivers p_motors at V_bus = V_oc - R_b I: R_b I^2 - V_oc I + p_motors = 0.
        rb, voc = r.battery_resistance_ohm, r.battery_voltage_v
        disc = voc * voc - 4.0 * rb * p_motors
        i_batt = (p_motors / voc if rb == 0 else (voc - math.sqrt(disc)) / (2.0 * rb)) if disc >= 0 else math.nan
        shaft_w = n * motor.c_q * omega ** 3
        out.update({"power_model": "electric motor model (fidelity.motor_electrical)", "hover_speed_rad_s": omega,
                    "motor_current_a": i_motor, "motor_voltage_v": v_motor, "shaft_power_w": shaft_w,
                    "hover_power_w": voc * i_batt, "battery_current_a": i_batt,
                    "implied_figure_of_merit": ideal_w / shaft_w})
    else:
        shaft_w = ideal_w / FIGURE_OF_MERIT
        p = shaft_w / DRIVE_EFFICIENCY
        out.update({"power_model": f"momentum theory: ideal power / figure of merit {FIGURE_OF_MERIT:g} / drive "
                                   f"efficiency {DRIVE_EFFICIENCY:g}", "shaft_power_w": shaft_w,
                    "hover_power_w": p, "battery_current_a": p / r.battery_voltage_v})
    cap = r.battery_capacity_ah
    out["battery_capacity_ah"] = cap
    out["usable_fraction"] = USABLE_FRACTION
    out["endurance_min"] = (None if cap is None or not math.isfinite(out["battery_current_a"])
                            else USABLE_FRACTION * cap / out["battery_current_a"] * 60.0)
    return out


# -- the designed parts: one provider each (swap in a part's own analysis here) -----------------

def hall_section(spec: PrototypeSpec) -> dict:
    """The Hall chain as a designed part (:func:`~arq_bench.spec.consistency.hall_design_figures`):
    its readings at rest and full stroke, its resolution over the travel, and the tared rest
    reading's margin to the detection threshold over the sensor's tolerance, noise and ripple."""
    from ..spec.consistency import hall_design_figures

    f = hall_design_figures(spec)
    return {"rest_count": f.rest_count, "full_stroke_count": f.full_count, "saturation": f.saturation,
            "counts_per_mm": {"rest": f.counts_per_mm_rest, "mid": f.counts_per_mm_mid, "full": f.counts_per_mm_full},
            "noise_counts": f.noise_counts, "ripple_flight_counts": f.ripple_flight_counts,
            "rest_d_worst": f.rest_d_worst, "threshold": f.threshold, "margin": f.margin,
            "source": "parts.hall"}


def cage_section(spec: PrototypeSpec) -> dict:
    """The cage as a designed part (:mod:`arq_bench.parts.cage`): the model's tip stiffness and
    breaking load from its section and material, and what the rig flies with the paper ARQ's
    calibration factors applied."""
    from ..parts.cage import cage_contact

    c = spec.contact
    cc = cage_contact(spec, c.cage_contact_factor, c.cage_series_factor, c.cage_strength_factor)
    return {"tip_stiffness_n_m": cc.tip_stiffness_n_m, "breaking_load_n": cc.breaking_load_n, "breaks_by": cc.mode,
            "stiffness_n_m": c.stiffness_n_m, "engaged_points": cc.engaged_points,
            "contact_factor": c.cage_contact_factor, "damping_n_s_m": c.damping_n_s_m,
            "load_limit_n": c.cage_load_limit_n, "strength_factor": c.cage_strength_factor,
            "source": "parts.cage (factors: the paper ARQ's calibration)"}


def springs_section(spec: PrototypeSpec) -> dict:
    """The springs' margins: the sizing's constraints on the spec's spring at the paper's one-arm
    wall speed (:func:`~arq_bench.springs.design.evaluate`)."""
    from ..springs.design import Spring, evaluate, request_from_spec

    req = request_from_spec(spec)
    d = evaluate(req, Spring.of_spec(spec), analyse=False)
    return {"speed_m_s": req.speed_m_s, "feasible": d.feasible,
            "constraints": [{"name": c.name, "value": c.value, "limit": c.limit, "sense": c.sense, "unit": c.unit,
                             "margin": c.margin, "ok": c.ok} for c in d.constraints],
            "source": "springs.design.evaluate"}


def control_section(spec: PrototypeSpec) -> dict:
    """The control loops' margins (:func:`~arq_bench.tuning.check.loop_report`) for the spec's gains
    on its own body, each against its minimum."""
    from ..tuning.check import loop_report, model_of
    from ..tuning.loops import Gains

    report = loop_report(model_of(spec), Gains.of(spec), kinds=("rate", "attitude", "position"))
    return {"loops": [{"name": lm.name, "crossover_rad_s": lm.crossover_rad_s, "gain_margin_db": lm.gain_margin_db,
                       "phase_margin_deg": lm.phase_margin_deg, "delay_margin_s": lm.delay_margin_s,
                       "failure": lm.failure()} for lm in report], "source": "tuning.check"}


PROVIDERS = {"hall": hall_section, "cage": cage_section, "springs": springs_section, "control": control_section}
"""The designed parts' sections of the summary, each a function of the spec returning a dict."""


def summarise(spec: PrototypeSpec) -> dict:
    """Every figure of the summary, as plain data (``--json``)."""
    body = vehicle(spec)
    return {"name": spec.name, "spec": spec.source_path, "vehicle": body, "rotors": rotors(spec, body["mass_kg"]),
            **{name: provide(spec) for name, provide in PROVIDERS.items()}}


def _g(v, spec: str = ".3g") -> str:
    return "-" if v is None else format(v, spec)


def summary_lines(s: dict) -> list[str]:
    """The summary as a one-page table."""
    v, r, h, c, sp = s["vehicle"], s["rotors"], s["hall"], s["cage"], s["springs"]
    inertia = v["inertia_kg_m2"]
    lines = [f"{s['name']} ({s['spec']})", "",
             "vehicle (the URDF's assembly, arms at full length)",
             f"  mass                       {v['mass_kg'] * 1e3:.1f} g",
             f"  centre of mass             [{', '.join(f'{x * 1e3:.1f}' for x in v['com_m'])}] mm",
             f"  inertia Ixx Iyy Izz        {inertia[0][0]:.4g} {inertia[1][1]:.4g} {inertia[2][2]:.4g} kg m2",
             f"  products Ixy Ixz Iyz       {inertia[0][1]:.3g} {inertia[0][2]:.3g} {inertia[1][2]:.3g} kg m2",
             "", "rotors",
             f"  thrust max / cap / hover   {r['max_thrust_n']:.3g} / {r['cap_thrust_n']:.3g} / "
             f"{r['hover_thrust_n']:.3g} N per rotor",
             f"  thrust-to-weight           {r['thrust_to_weight']:.2f} (at the PWM cap {r['cap_to_weight']:.2f})",
             f"  hover throttle             {r['hover_throttle_of_max'] * 100:.1f} % of max thrust, "
             f"{r['hover_throttle_of_cap'] * 100:.1f} % of the PWM cap",
             f"  disc loading               {r['disc_loading_n_m2']:.0f} N/m2 over {r['rotor_count']} discs",
             f"  hover power                {r['hover_power_w']:.0f} W from the battery, {r['shaft_power_w']:.0f} W "
             f"at the shafts ({r['power_model']})",
             f"  ideal (momentum theory)    {r['ideal_hover_power_w']:.0f} W"
             + (f"; figure of merit the motor model implies {r['implied_figure_of_merit']:.2f}"
                if "implied_figure_of_merit" in r else ""),
             f"  battery current            {r['battery_current_a']:.1f} A"]
    if r["endurance_min"] is None:
        lines.append("  endurance                  - (no rotors.battery_capacity_ah in the spec)")
    else:
        lines.append(f"  endurance                  {r['endurance_min']:.1f} min hovering "
                     f"({r['usable_fraction']:.0%} of {r['battery_capacity_ah']:g} Ah)")
    cpm = h["counts_per_mm"]
    lines += ["", "hall chain",
              f"  rest / full stroke         {h['rest_count']} / {h['full_stroke_count']} counts "
              f"(saturation: {h['saturation'] or 'none'})",
              f"  resolution                 {cpm['rest']:.2f} / {cpm['mid']:.2f} / {cpm['full']:.2f} counts/mm "
              "at rest / mid / full stroke",
              f"  rest reading, tared        d {h['rest_d_worst']:.3f} at worst (noise {h['noise_counts']:.2f}, "
              f"ripple {h['ripple_flight_counts']:.2f} counts): margin {h['margin']:.3f} to the threshold "
              f"{h['threshold']:g}",
              "", "cage",
              f"  model                      {c['tip_stiffness_n_m'] / 1e3:.4g} kN/m at the tip, breaks at "
              f"{c['breaking_load_n']:.4g} N ({c['breaks_by']})",
              f"  contact (rig)              {c['stiffness_n_m']:.4g} N/m per point over {c['engaged_points']} "
              f"(x {c['contact_factor']:.4g}, the paper ARQ's calibration), damping {c['damping_n_s_m']:.3g} N s/m",
              f"  strength (rig)             {c['load_limit_n']:.4g} N (x {c['strength_factor']:.4g} the model's)",
              "", f"springs (at {sp['speed_m_s']:g} m/s, one arm: {'feasible' if sp['feasible'] else 'NOT feasible'})"]
    for k in sp["constraints"]:
        lines.append(f"  {k['name']:26s} {_g(k['value'])} {k['sense']} {_g(k['limit'])} {k['unit']}  "
                     f"margin {k['margin'] * 100:+.0f} %{'' if k['ok'] else '  VIOLATED'}")
    lines += ["", "control loops (the spec's gains on this body)"]
    for lm in s["control"]["loops"]:
        lines.append(f"  {lm['name']:18s} crossover {lm['crossover_rad_s']:5.1f} rad/s  "
                     f"GM {lm['gain_margin_db']:5.1f} dB  "
                     f"PM {lm['phase_margin_deg']:5.1f} deg  DM {lm['delay_margin_s'] * 1e3:6.1f} ms"
                     f"{'  BELOW: ' + lm['failure'] if lm['failure'] else ''}")
    return lines
