"""The checks across the fields of a prototype spec: what no single field's bounds can say.

Each check raises :class:`~arq_bench.spec.schema.FieldError` naming the field to change and why,
so that a spec that could not be a robot (arms at one angle, rotors that cut into each other, a
battery outside the frame, a sensor rate the schedule cannot keep) is refused when it is loaded,
by every command, before anything is built or flown. None of them can be waived with
``beyond_plausible``: that lets one number leave its plausible range, never makes two numbers fit
together. They read the spec only (no CAD, no physics), so the geometry is the one at rest, from the
spec's own numbers.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable, Iterator

import numpy as np

from ..parts.rotor import no_load_speed_rad_s
from .schema import GRAVITY_M_S2, Component, FieldError, Geometry, Parts, PrototypeSpec

RATE_FIELDS: tuple[tuple[str, Callable[[PrototypeSpec], float]], ...] = (
    ("imu.rate_hz", lambda s: s.imu.rate_hz),
    ("hall.rate_hz", lambda s: s.hall.rate_hz),
    ("odometry.mocap_rate_hz", lambda s: s.odometry.mocap_rate_hz),
    ("rates.setpoint_hz", lambda s: s.rates.setpoint_hz),
    ("rates.inner_loop_hz", lambda s: s.rates.inner_loop_hz),
)
"""The periodic tasks of the schedule (``physics/schedule.py``), each of which must run once every
whole number of physics steps."""

ALLOCATION_RCOND = 1e-6
"""Below this ratio of smallest to largest singular value (rows scaled to unit size) the rotors
cannot set thrust, roll, pitch and yaw independently."""


def check_consistency(spec: PrototypeSpec, as_built: bool = False) -> None:
    """Refuse (``FieldError``) a spec whose fields do not fit together; the first misfit is named.

    ``as_built``: the spec is of a robot as built (a draw of a design's tolerances), not a design:
    the one margin a design must keep and a built robot simply has or has not (the Hall chain's
    rest reading below the threshold, :meth:`arq_bench.parts.hall.HallFigures.problem`) is left
    out; every other check stands."""
    hall_design = functools.partial(_hall_design, rest_margin=not as_built)
    for check in (_arm_layout, _cage_encloses_propeller, _parts_named, _hall_chain, hall_design, _dimensions,
                  _battery_count, _thrust, _arm_directions, _propellers_apart, _cages_apart, _spins,
                  _cage_covers_propeller, _components_in_frame, _rates, _springs, _reference, _lift):
        check(spec)


# -- the arm, along its axis ----------------------------------------------------------------------

def _arm_layout(spec: PrototypeSpec) -> None:
    g = spec.geometry
    if g.joint_radius_m >= g.motor_radius_m:
        raise FieldError("geometry.joint_radius_m", "the sliding joint must sit inside the motor radius")
    if g.stroke_m >= spec.sliding_arm_length_m:
        raise FieldError(
            "geometry.stroke_m",
            f"stroke {g.stroke_m * 1e3:.1f} mm is not shorter than the sliding arm "
            f"(joint to motor, {spec.sliding_arm_length_m * 1e3:.1f} mm)",
        )
    if g.hall_radius_m >= g.joint_radius_m:
        raise FieldError("geometry.hall_radius_m", f"the Hall sensor ({g.hall_radius_m * 1e3:.1f} mm) must sit on "
                         f"the fixed side of the sliding joint ({g.joint_radius_m * 1e3:.1f} mm)")


def _cage_encloses_propeller(spec: PrototypeSpec) -> None:
    g = spec.geometry
    prop_reach = abs(g.cage_centre_m - g.motor_radius_m) + g.prop_radius_m + g.cage_prop_clearance_m
    if prop_reach > g.cage_arc_radius_m - g.cage_wall_m:
        raise FieldError(
            "geometry.cage_arc_radius_m",
            f"cage does not enclose the propeller: the prop disc plus clearance reaches "
            f"{prop_reach * 1e3:.1f} mm from the cage centre, the cage's inner face is at "
            f"{(g.cage_arc_radius_m - g.cage_wall_m) * 1e3:.1f} mm",
        )
    if g.cage_tip_radius_m <= g.motor_radius_m + g.prop_radius_m:
        raise FieldError("geometry.cage_tip_to_tip_m", "cage tip must reach beyond the propeller tip")


def _cage_covers_propeller(spec: PrototypeSpec) -> None:
    g = spec.geometry
    low, high = g.cage_band_centre_z_m - g.cage_band_height_m / 2, g.cage_band_centre_z_m + g.cage_band_height_m / 2
    if not low <= g.prop_height_m <= high:
        raise FieldError("geometry.cage_band_centre_z_m",
                         f"the cage band ({low * 1e3:.1f} to {high * 1e3:.1f} mm) does not cover the propeller "
                         f"plane (geometry.prop_height_m, {g.prop_height_m * 1e3:.1f} mm): a wall would meet the "
                         f"propeller first")


def _parts_named(spec: PrototypeSpec) -> None:
    for name, part in _parts(spec):
        at = f"parts.{name}"
        if part.material and part.material not in spec.materials:
            raise FieldError(f"{at}.material", f"unknown material {part.material!r} (see [materials])")
        if not part.material and part.mass_kg is None:
            raise FieldError(at, "needs a material or a mass_kg")


def _parts(spec: PrototypeSpec):
    for f in dataclasses.fields(Parts):
        yield f.name, getattr(spec.parts, f.name)


def _hall_chain(spec: PrototypeSpec) -> None:
    h = spec.hall
    if h.output_min_v >= h.output_max_v or h.output_max_v > h.supply_v:
        raise FieldError("hall.output_max_v", "output swing must satisfy min < max <= supply")
    rest_v = h.quiescent_fraction * h.supply_v
    if not h.output_min_v < rest_v < h.output_max_v:
        raise FieldError("hall.quiescent_fraction", f"the output with no field ({rest_v:g} V) must lie inside the "
                         f"output swing ({h.output_min_v:g} to {h.output_max_v:g} V)")
    if rest_v >= h.adc_reference_v:
        raise FieldError("hall.adc_reference_v", f"{h.adc_reference_v:g} V is below the sensor's output with no "
                         f"field ({rest_v:g} V): the ADC would read full scale at rest")


def relative_tolerance(spec: PrototypeSpec, where: str) -> float:
    """The relative half-width of a number's tolerance, written or the default of its source (0: exact)."""
    from .tolerance import default_tolerance

    prov = spec.provenance.get(where)
    if prov is None:
        return 0.0
    tol = prov.tolerance or default_tolerance(where, prov.source)
    if tol is None:
        return 0.0
    value = spec
    for name in where.split("."):
        value = getattr(value, name)
    return tol.half_width(float(value)) / abs(float(value)) if value else 0.0


def hall_design_figures(spec: PrototypeSpec):
    """The Hall chain's design figures (:func:`arq_bench.parts.hall.hall_figures`) for a spec: its own
    chain, threshold and arms, the motors at the fastest they turn in flight (the PWM cap's speed,
    ``sqrt(rotors.pwm_cap_fraction)`` of the top speed: thrust goes with its square) and the sensor's
    tolerances."""
    from ..parts.hall import HallChainDesign, hall_figures

    return hall_figures(HallChainDesign.of_spec(spec), spec.geometry.arm_angles_deg, spec.detection.threshold,
                        math.sqrt(spec.rotors.pwm_cap_fraction),
                        relative_tolerance(spec, "hall.sensitivity_v_per_t"),
                        relative_tolerance(spec, "hall.quiescent_fraction"))


def _hall_design(spec: PrototypeSpec, rest_margin: bool = True) -> None:
    """A chain that cannot tell an arm at rest from a push (unless ``rest_margin`` is False: a robot
    as built), that saturates, or that no compression within the stroke takes above the threshold,
    is refused (:mod:`arq_bench.parts.hall`: what the tare removes and what remains)."""
    if rest_margin:
        problem = hall_design_figures(spec).problem()
    else:
        from ..parts.hall import HallChainDesign, hall_fit_problem

        problem = hall_fit_problem(HallChainDesign.of_spec(spec), spec.detection.threshold)
    if problem:
        raise FieldError("hall", problem)


def _dimensions(spec: PrototypeSpec) -> None:
    d, g = spec.dimensions, spec.geometry
    if d.bolt_rod_radius_m >= d.bolt_barrel_radii_m[0]:
        raise FieldError("dimensions.bolt_rod_radius_m", "the rod must fit inside the barrel bore")
    if d.bolt_barrel_radii_m[0] >= d.bolt_barrel_radii_m[1]:
        raise FieldError("dimensions.bolt_barrel_radii_m", "bore radius must be below the outer radius")
    if d.shock_rod_radius_m >= d.shock_body_radius_m:
        raise FieldError("dimensions.shock_rod_radius_m", "the piston rod must be thinner than the absorber body")
    if d.inner_arm_start_m >= g.joint_radius_m:
        raise FieldError("dimensions.inner_arm_start_m", f"the inner arm must start inside the sliding joint "
                         f"(geometry.joint_radius_m, {g.joint_radius_m * 1e3:.1f} mm)")
    inner_arm = g.joint_radius_m - d.inner_arm_start_m
    for name in ("bolt_barrel_length_m", "shock_body_length_m"):
        if getattr(d, name) > inner_arm:
            raise FieldError(f"dimensions.{name}", f"{getattr(d, name) * 1e3:.1f} mm is longer than the inner arm "
                             f"it is fixed on ({inner_arm * 1e3:.1f} mm, from dimensions.inner_arm_start_m to the "
                             f"joint)")
    for name in ("shock_body_length_m", "shock_rod_length_m", "bolt_rod_length_m"):
        if getattr(d, name) <= g.stroke_m:
            raise FieldError(f"dimensions.{name}", f"{getattr(d, name) * 1e3:.1f} mm cannot travel the stroke "
                             f"(geometry.stroke_m, {g.stroke_m * 1e3:.1f} mm)")
    # The CAD insets each of the four standoffs by three radii from the plate's edges (cad/parts.py).
    if 8 * d.body_standoff_radius_m >= min(d.body_plate_size_m):
        raise FieldError("dimensions.body_standoff_radius_m", "the four standoffs do not fit on the plates apart "
                         "(their radius must be below an eighth of the plate)")


def _battery_count(spec: PrototypeSpec) -> None:
    if sum(c.battery for c in spec.components.values()) > 1:
        raise FieldError("components", "more than one component is marked battery = true")


def _thrust(spec: PrototypeSpec) -> None:
    r = spec.rotors
    if (r.thrust_coefficient_n_s2_rad2 is None) == (r.max_thrust_n is None):
        raise FieldError("rotors.thrust_coefficient_n_s2_rad2", "give exactly one of it and rotors.max_thrust_n "
                         f"(a datasheet's thrust at rotors.max_speed_rad_s): {'both' if r.max_thrust_n else 'neither'}"
                         f" given")
    _top_speed(spec)
    if spec.fidelity.motor_electrical:
        _motors_reach_the_cap(spec)


def _top_speed(spec: PrototypeSpec) -> None:
    """The loaded top speed cannot exceed the no-load speed the motor's KV gives on the pack."""
    r = spec.rotors
    no_load = no_load_speed_rad_s(r.motor_kv_rpm_per_v, r.battery_voltage_v)
    if r.max_speed_rad_s > no_load:
        raise FieldError("rotors.max_speed_rad_s", f"{r.max_speed_rad_s:g} rad/s is above the no-load speed the pack "
                         f"allows, {no_load:.0f} rad/s (rotors.motor_kv_rpm_per_v {r.motor_kv_rpm_per_v:g} rpm/V x "
                         f"rotors.battery_voltage_v {r.battery_voltage_v:g} V x 2 pi / 60), by "
                         f"{(r.max_speed_rad_s / no_load - 1) * 100:.0f} %: a loaded motor turns slower than that")


def _motors_reach_the_cap(spec: PrototypeSpec) -> None:
    """With electric motors, the battery must hold every rotor at the PWM cap's speed with a duty of
    at most 1 (the same steady state as ``physics/rotors.py``'s ``ElectricMotor``).

    The cap's speed is ``omega_max sqrt(pwm_cap_fraction)``, so a miss says that the loaded top
    speed is more than this motor makes on this pack with its resistances: the top speed is named."""
    r = spec.rotors
    design = spec.rotor_design
    omega = design.cap_speed_rad_s
    k = 60.0 / (2.0 * math.pi * r.motor_kv_rpm_per_v)
    current = r.torque_to_thrust_m * design.cap_thrust_n / k
    v_motor = k * omega + r.motor_resistance_ohm * current
    disc = r.battery_voltage_v ** 2 - 4.0 * spec.arm_count * r.battery_resistance_ohm * v_motor * current
    v_bus = 0.5 * (r.battery_voltage_v + math.sqrt(disc)) if disc >= 0.0 else 0.0
    if v_bus < v_motor:
        holds = (f"{v_bus:.2f} V, {(1 - v_bus / v_motor) * 100:.0f} % short" if disc >= 0.0 else
                 "none: the pack cannot deliver that power through its resistance")
        raise FieldError("rotors.max_speed_rad_s", f"{r.max_speed_rad_s:g} rad/s puts the PWM cap at {omega:.0f} rad/s "
                         f"({current:.1f} A), where each motor needs {v_motor:.2f} V, more than the battery holds with "
                         f"all of them there ({holds}): lower the top speed, or raise rotors.battery_voltage_v or "
                         f"rotors.motor_kv_rpm_per_v, or lower the resistances")


# -- arms, rotors and cages around the body -------------------------------------------------------

def _arm_directions(spec: PrototypeSpec) -> None:
    """Arms distinct, numbered counter-clockwise going round once, arms 1 and 2 about body x."""
    angles = spec.geometry.arm_angles_deg
    n = len(angles)
    for i in range(n):
        for j in range(i + 1, n):
            if angles[i] == angles[j]:
                raise FieldError("geometry.arm_angles_deg",
                                 f"arms {i + 1} and {j + 1} are both at {angles[i]:g} deg: each arm needs its own "
                                 f"direction")
    turned = sum((angles[(i + 1) % n] - angles[i]) % 360.0 for i in range(n))
    if turned > 360.0 + 1e-9:
        raise FieldError("geometry.arm_angles_deg", f"{list(angles)} deg: the arms must be numbered "
                         f"counter-clockwise, each after the one before, going round once")
    # The body frame's x axis bisects arms 1 and 2 (arm 1 at -theta/2): the two-arm wall rig, the
    # spring sizing and the paper's characterization formulas read it so.
    if not (angles[0] < 0 < angles[1] and math.isclose(angles[0], -angles[1], rel_tol=1e-12, abs_tol=1e-9)):
        raise FieldError("geometry.arm_angles_deg", f"arms 1 and 2 at {angles[0]:g} and {angles[1]:g} deg: the body "
                         f"x axis must bisect them (arm 1 at -theta/2, arm 2 at +theta/2)")


def _motor_xy(spec: PrototypeSpec) -> list[tuple[float, float]]:
    r = spec.geometry.motor_radius_m
    return [(r * math.cos(math.radians(a)), r * math.sin(math.radians(a))) for a in spec.geometry.arm_angles_deg]


def _pairs(n: int) -> Iterator[tuple[int, int]]:
    return ((i, j) for i in range(n) for j in range(i + 1, n))


def _propellers_apart(spec: PrototypeSpec) -> None:
    motors = _motor_xy(spec)
    diameter = 2 * spec.geometry.prop_radius_m
    for i, j in _pairs(len(motors)):
        gap = math.dist(motors[i], motors[j])
        if gap < diameter:
            raise FieldError("geometry.prop_radius_m",
                             f"the propellers of arms {i + 1} and {j + 1} overlap: their axes are {gap * 1e3:.1f} mm "
                             f"apart, a propeller is {diameter * 1e3:.1f} mm across")


def _cages_apart(spec: PrototypeSpec) -> None:
    g = spec.geometry
    for i, j in _pairs(spec.arm_count):
        if cages_meet(g, i, j):
            raise FieldError("geometry.cage_arc_radius_m",
                             f"the cages of arms {i + 1} and {j + 1} overlap: their arcs "
                             f"({g.cage_arc_radius_m * 1e3:.1f} mm radius, +-{g.cage_arc_half_angle_deg:g} deg) "
                             f"meet between the arms")


def cages_meet(g: Geometry, i: int, j: int) -> bool:
    """Whether the cage arcs of arms ``i`` and ``j`` (from 0, at rest) share a point.

    The two arcs are mirror images about the line that bisects the two arms, and two connected
    mirror images meet if and only if one of them reaches that line (a point where they meet and
    its mirror image are both on the arc, which is connected, so it crosses the line; and a point
    of the arc on the line is its own mirror image). So it is enough to see whether the arc band
    of arm i has points on both sides of the bisector."""
    half = math.radians(g.cage_arc_half_angle_deg)
    outer, inner = g.cage_arc_radius_m, g.cage_arc_radius_m - g.cage_wall_m
    delta = math.radians(g.arm_angles_deg[i] - g.arm_angles_deg[j]) / 2  # arm i seen from the bisector
    # Signed distance from the bisector of a point of the band: c sin(delta) + r sin(theta), with
    # theta over [delta - half, delta + half] and r over [inner, outer].
    low, high = _sin_range(delta - half, delta + half)
    centre = g.cage_centre_m * math.sin(delta)
    return centre + (outer if low < 0 else inner) * low <= 0.0 <= centre + (outer if high > 0 else inner) * high


def _sin_range(lo: float, hi: float) -> tuple[float, float]:
    """Smallest and largest value of sin over [lo, hi] (radians)."""
    def contains(x: float) -> bool:
        k = math.ceil((lo - x) / (2 * math.pi))
        return x + 2 * math.pi * k <= hi

    ends = (math.sin(lo), math.sin(hi))
    return (-1.0 if contains(-math.pi / 2) else min(ends), 1.0 if contains(math.pi / 2) else max(ends))


def _spins(spec: PrototypeSpec) -> None:
    """Each rotor turns one way or the other, and together they can hold and steer the vehicle."""
    spins = spec.rotors.spin
    for i, s in enumerate(spins):
        if s not in (-1.0, 1.0):
            raise FieldError(f"rotors.spin[{i}]", f"must be +1 (counter-clockwise seen from above) or -1 "
                             f"(clockwise), got {s:g}")
    # The allocation of onboard/mixer.py: column i is (1, y_i, -x_i, -spin_i c_f); rows scaled to
    # unit size so that the rank test does not depend on the units of length.
    cf = spec.rotors.torque_to_thrust_m
    b = np.array([(1.0, y, -x, -s * cf) for (x, y), s in zip(_motor_xy(spec), spins, strict=True)]).T
    b = b / np.abs(b).max(axis=1, keepdims=True)
    sv = np.linalg.svd(b, compute_uv=False)
    # (Four distinct motors on a circle always span thrust, roll and pitch: what can be lost is yaw.)
    if sv[-1] < ALLOCATION_RCOND * sv[0]:
        raise FieldError("rotors.spin", f"{[int(s) for s in spins]} with arms at {list(spec.geometry.arm_angles_deg)} "
                         f"deg cannot control yaw independently of thrust, roll and pitch (the rotors' drag "
                         f"torques must be able to cancel: half of them each way, alternating round the frame)")
    hover = np.linalg.solve(b, np.array([1.0, 0.0, 0.0, 0.0]))
    if hover.min() <= 1e-9 * np.abs(hover).max():
        k = int(np.argmin(hover))
        raise FieldError("rotors.spin", f"{[int(s) for s in spins]}: hovering without turning needs rotor {k + 1} "
                         f"at zero or negative thrust")


# -- lumped components -----------------------------------------------------------------------------

def _corners(c: Component) -> list[tuple[float, float, float]]:
    (px, py, pz), (sx, sy, sz) = c.position_m, c.size_m
    return [(px + ex * sx / 2, py + ey * sy / 2, pz + ez * sz / 2)
            for ex in (-1, 1) for ey in (-1, 1) for ez in (-1, 1)]


def _box_cuts_disc(centre, size, axis_xy, disc_z: float, radius: float, thickness: float) -> bool:
    """Whether an axis-aligned box cuts into a horizontal disc (a propeller) around ``axis_xy``."""
    (px, py, pz), (sx, sy, sz) = centre, size
    if max(pz - sz / 2, disc_z - thickness / 2) >= min(pz + sz / 2, disc_z + thickness / 2):
        return False
    dx = max(abs(axis_xy[0] - px) - sx / 2, 0.0)
    dy = max(abs(axis_xy[1] - py) - sy / 2, 0.0)
    return math.hypot(dx, dy) < radius


def _components_in_frame(spec: PrototypeSpec) -> None:
    """Every lumped component inside the frame (within the cage tips) and clear of the propellers."""
    g, d = spec.geometry, spec.dimensions
    angles = [math.radians(a) for a in g.arm_angles_deg]
    reach = g.cage_tip_radius_m
    # The propeller discs seen from the centre body and from each arm's own frame (where a per-arm
    # component is placed; it is repeated on every arm).
    r = g.motor_radius_m
    body_view = [(k, (r * math.cos(a), r * math.sin(a))) for k, a in enumerate(angles)]
    arm_views = [(k, (r * math.cos(a - a0), r * math.sin(a - a0))) for a0 in angles for k, a in enumerate(angles)]
    plates = (0.0, 0.0, 0.0), (*d.body_plate_size_m, d.body_plate_gap_m + 2 * d.body_plate_thickness_m)
    for k, xy in body_view:
        if _box_cuts_disc(*plates, xy, g.prop_height_m, g.prop_radius_m, d.propeller_thickness_m):
            raise FieldError("geometry.prop_height_m", f"the propeller disc of arm {k + 1} cuts into the centre body")
    for name, c in spec.components.items():
        at = f"components.{name}"
        if c.on == "arm" and not c.per_arm:
            raise FieldError(f"{at}.on", 'on = "arm" needs per_arm = true (a component on the sliding arm is '
                             'repeated on every arm)')
        far = max(math.dist(p, (0.0, 0.0, 0.0)) for p in _corners(c))
        if far > reach:
            raise FieldError(f"{at}.position_m", f"the box reaches {far * 1e3:.0f} mm from the body centre, beyond the "
                             f"cage tips ({reach * 1e3:.0f} mm): a lumped component must sit inside the frame")
        for k, xy in arm_views if c.per_arm else body_view:
            if _box_cuts_disc(c.position_m, c.size_m, xy, g.prop_height_m, g.prop_radius_m, d.propeller_thickness_m):
                raise FieldError(f"{at}.position_m", f"the box cuts into the propeller disc of arm {k + 1}")


# -- rates, springs, masses ------------------------------------------------------------------------

def _rates(spec: PrototypeSpec) -> None:
    physics = spec.rates.physics_hz
    for where, rate_of in RATE_FIELDS:
        hz = rate_of(spec)
        ratio = physics / hz
        if hz > physics or abs(ratio - round(ratio)) > 1e-9:
            raise FieldError(where, f"{hz:g} Hz does not divide the physics rate (rates.physics_hz, {physics:g} Hz): "
                             f"every task runs once every whole number of physics steps")
    if spec.rates.setpoint_hz > spec.rates.inner_loop_hz:
        raise FieldError("rates.setpoint_hz", f"{spec.rates.setpoint_hz:g} Hz is faster than the inner loop it feeds "
                         f"(rates.inner_loop_hz, {spec.rates.inner_loop_hz:g} Hz)")


def _springs(spec: PrototypeSpec) -> None:
    s = spec.springs
    if s.preload_n >= s.hard_stop_load_limit_n:
        raise FieldError("springs.preload_n", f"{s.preload_n:g} N is not below the hard stop's load limit "
                         f"({s.hard_stop_load_limit_n:g} N): the arm could not move without counting as overloaded")


def _reference(spec: PrototypeSpec) -> None:
    ref = spec.reference
    if ref.mass_without_battery_kg >= ref.total_mass_kg:
        raise FieldError("reference.mass_without_battery_kg", f"{ref.mass_without_battery_kg:g} kg is not below the "
                         f"total mass ({ref.total_mass_kg:g} kg)")
    # (The figures as written must agree among themselves; against the model they are only checks.)
    if None not in (ref.thrust_cap_to_weight, ref.max_thrust_to_weight) and \
            ref.thrust_cap_to_weight > ref.max_thrust_to_weight:
        raise FieldError("reference.thrust_cap_to_weight", f"{ref.thrust_cap_to_weight:g} is above the maximum "
                         f"thrust-to-weight (reference.max_thrust_to_weight, {ref.max_thrust_to_weight:g})")


def _lift(spec: PrototypeSpec) -> None:
    """The masses the spec states (the CAD adds more) must not outweigh the rotors at the PWM cap."""
    n = spec.arm_count
    stated = sum(c.mass_kg * (n if c.per_arm else 1) for c in spec.components.values())
    stated += sum((p.mass_kg or 0.0) * (1 if name == "centre_body" else n) for name, p in _parts(spec))
    stated += spec.rigid.jig_mass_kg
    lift_kg = spec.rotor_thrust_limits_n[1] * n / GRAVITY_M_S2
    if stated >= lift_kg:
        raise FieldError("components", f"the components, the parts of given mass and the jigs alone weigh "
                         f"{stated:.3g} kg, more than the rotors lift at the PWM cap ({lift_kg:.3g} kg: "
                         f"rotors.pwm_cap_fraction of the rotors' maximum thrust)")
