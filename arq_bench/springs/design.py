"""Sizing the shock absorbers of a prototype: the request, its constraints and the recommendation.

A :class:`SizingRequest` holds what the sizing needs (masses, stroke, target speed, single- or
two-arm contact, the cage's compliance, the limits); :func:`request_from_spec` fills it from a
prototype spec. :func:`evaluate` runs the impact model for one spring ``(k, c, F0)`` and
checks every constraint; :func:`recommend` searches the springs that meet them all and picks
the one with the lowest peak deceleration of the body, naming the constraints that bind.

Two-arm contact (a wall square ahead, two arms each at ``alpha`` = half the angle between
arms to the impact): both cages slide along the obstacle as the arms compress, so a
compression ``q`` of each arm moves the body ``q cos(alpha)`` towards the wall and each
sliding part ``q sin(alpha)`` along it. Along the impact the two absorbers are then
``2 k / cos^2(alpha)`` (damping alike), the preload ``2 F0 / cos(alpha)``, the cages ``2 k_c``,
the sliding masses ``2 m_a`` and the stroke ``stroke cos(alpha)``; the sliding parts' motion
along the wall is the chain's sideways ratio ``tan(alpha)`` (their inertia ``2 m_a tan^2(alpha)``
on the compression, about one more sliding mass at 45 deg, and the wall's friction
``mu tan(alpha)`` times the cages' force against it). Compressions and forces are reported
per arm.

Free-flight load on the sliding part (what the preload must hold): in free flight thrust acts
along body z on body and rotors alike and gravity acts on every part, so a translation at the
thrust cap puts no axial load on an arm that lies in the body plane (its axial component is
``T_cap sin(cant)``, zero for motors parallel to body z). What remains is centrifugal:
``m_a |w_perp|^2 r`` with ``r`` the radius of the sliding part's centre of mass and
``|w_perp|^2 = w_yaw^2 + (w_roll sin a + w_pitch cos a)^2`` the largest rate perpendicular
to the arm (every axis at its rate limit at once).

Damping-ratio band: ``zeta`` of the free arms' return (``mu s^2 + c s + k`` per arm, the
absorber with the arm's share of the chain's return mass, :func:`reduced_mass`) in [0.2, 0.8]
by default: below it the arm rings on its stop (several Hall peaks), above it the damper force
``c v`` makes the first deceleration spike and the return slow.

Detection: the slowest collision that must still be detected (``detect_from_m_s``, one arm
head-on, :func:`detection_request`) must read ``detection_safety`` times the detector's
threshold through the prototype's Hall chain (:func:`detection_reading`): its peak compression as
the chain samples it at its rate (the worst phase of the 200 Hz samples against the peak),
noise-free but quantised to the ADC's counts, tared at rest, and turned into d by the bench
calibration (:mod:`arq_bench.parts.hall`). The constraint compares that sampled peak with the
compression whose count first reads the margin (continuous in the spring, so the search can
bind it) and reports the counts. A request without a chain (``hall`` None, made by hand) reads
d alone. The preload costs exactly that (the arm does not move until the push exceeds it), so the
search takes the preload up to where it binds, and every design reports the speeds it detects
from (:func:`detectable_range`). A chain that reads its own rest above the threshold (the motors'
ripple on too few counts per mm at the request's stroke) is the ``hall at rest`` constraint,
which no spring meets.
"""

from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from ..errors import ArqError
from ..parts.hall import HallChainDesign, calibration_table, hall_figures
from .model import ImpactChain, ImpactResponse, impact_response, modes

ZETA_GRID = 5
PRELOAD_FRACTIONS = (0.0, 0.1, 0.25, 0.5)
"""Preload searched as shares of ``max_preload_share x k x stroke`` (the spring's pre-compression)."""
K_RANGE_N_M = (10.0, 5e6)
BISECTION_STEPS = 16
BINDING_REL = 0.03
"""A constraint within 3 % of its limit at the recommended spring binds."""


@dataclass(frozen=True)
class SizingRequest:
    """What the sizing needs, SI units (one arm's absorber; ``contact`` says how many meet the obstacle)."""

    vehicle_mass_kg: float
    sliding_mass_kg: float
    stroke_m: float
    speed_m_s: float
    contact: str = "one_arm"
    contact_angle_deg: float = 45.0
    cage_stiffness_n_m: float = 4400.0
    cage_damping_n_s_m: float = 0.0
    """The cage's damping: 0, a lossless cage, as the series estimate assumes (an upper bound on rebound)."""
    cage_points: tuple = ()
    """A progressive cage instead of ``cage_stiffness_n_m``, ``cage_damping_n_s_m``: one arm's contact
    points ``(gap_m, stiffness_n_m, damping_n_s_m)`` along the impact (:func:`spec_cage_points`);
    empty, the single lumped spring."""
    hard_stop_load_limit_n: float = 400.0
    cage_load_limit_n: float = 300.0
    sliding_com_radius_m: float = 0.16
    max_rate_rad_s: tuple[float, float, float] = (3.84, 3.84, 3.49)
    arm_angle_deg: float = -45.0
    thrust_cap_n: float = 6.96
    motor_cant_deg: float = 0.0
    stroke_margin: float = 0.1
    return_limit_s: float = 1.0
    zeta_band: tuple[float, float] = (0.2, 0.8)
    preload_safety: float = 2.0
    detection_threshold: float = 0.1
    detection_safety: float = 1.5
    """The reading of the slowest collision to detect (``detect_from_m_s``, one arm) must be this many
    times the detector's threshold. The 200 Hz sampling of the peak and the ADC's counts are in the
    reading itself (:func:`detection_reading`); what the margin is for is what it leaves out: the
    motors' ripple (1.7 counts at the PWM cap's speed on the default ARQ, d 0.08 near rest, either way),
    the noise, and a sensor whose sensitivity is not the bench calibration's (the A1302's +-23 %: a
    push reads up to 23 % short through the calibration until the robot is calibrated again)."""
    detect_from_m_s: float = 0.5
    """The slowest one-arm collision that must still be detected (the spec's ``detection.detect_from_m_s``)."""
    detection_cage_points: tuple = ()
    """The cage head-on, for that one-arm collision, when ``cage_points`` are taken at another angle (two
    arms); empty: ``cage_points``."""
    max_preload_share: float = 0.5
    """Largest pre-compression of the spring as a share of the stroke (F0 <= share k stroke)."""
    wall_friction: float = 0.0
    """Coulomb friction of the cages on the obstacle against their motion along it (two arms; head-on
    it does no work). 0: a slippery wall, where the arms go in furthest (the stroke's worst case)."""
    hall: HallChainDesign | None = None
    """The prototype's Hall chain (:mod:`arq_bench.parts.hall`; its stroke is the request's): the
    detection constraint reads through it. None: d alone (a request made without a spec)."""
    hall_motor_fraction: float = 0.6608
    """The fastest the motors turn in flight over their top speed, for the ripple (``sqrt(pwm_cap_fraction)``)."""
    arm_angles_deg: tuple[float, ...] = (-45.0, 45.0, 135.0, -135.0)

    def __post_init__(self):
        checks = [("vehicle_mass_kg", self.vehicle_mass_kg > 0, "must be positive"),
                  ("sliding_mass_kg", self.sliding_mass_kg > 0, "must be positive"),
                  ("stroke_m", self.stroke_m > 0, "must be positive"),
                  ("speed_m_s", self.speed_m_s > 0, "must be positive"),
                  ("cage_stiffness_n_m", self.cage_stiffness_n_m > 0, "must be positive"),
                  ("cage_damping_n_s_m", self.cage_damping_n_s_m >= 0, "must be non-negative"),
                  ("cage_points", all(len(p) == 3 and p[0] >= 0 and p[1] > 0 and p[2] >= 0 for p in self.cage_points),
                   "must be (gap >= 0, stiffness > 0, damping >= 0) per point"),
                  ("contact", self.contact in ("one_arm", "two_arms"), "must be one_arm or two_arms"),
                  ("contact_angle_deg", 0 <= self.contact_angle_deg < 89, "must be in [0, 89) deg"),
                  ("hard_stop_load_limit_n", self.hard_stop_load_limit_n > 0, "must be positive"),
                  ("cage_load_limit_n", self.cage_load_limit_n > 0, "must be positive"),
                  ("stroke_margin", 0 <= self.stroke_margin < 1, "must be in [0, 1)"),
                  ("return_limit_s", self.return_limit_s > 0, "must be positive"),
                  ("zeta_band", 0 < self.zeta_band[0] <= self.zeta_band[1], "must be 0 < low <= high"),
                  ("preload_safety", self.preload_safety >= 1, "must be at least 1"),
                  ("max_preload_share", 0 <= self.max_preload_share <= 1, "must be in [0, 1]"),
                  ("wall_friction", self.wall_friction >= 0, "must be non-negative"),
                  ("detect_from_m_s", self.detect_from_m_s > 0, "must be positive"),
                  ("detection_safety", self.detection_safety >= 1, "must be at least 1")]
        for name, ok, why in checks:
            if not ok:
                raise ArqError(f"springs: {name} = {getattr(self, name)!r}: {why}")
        n = self.arms_in_contact
        lock = self.wall_friction * math.tan(math.radians(self.impact_angle_deg))
        body_share = 1 - n * self.sliding_mass_kg / self.vehicle_mass_kg
        if body_share > 0 and lock >= body_share:  # the push on the arms, N M_b / M, never beats mu tan(a) N
            raise ArqError(f"springs: wall_friction = {self.wall_friction!r}: the cages would lock on the wall "
                           f"(mu tan(alpha) = {lock:.2f} is at least the body's share of the mass, "
                           f"{body_share:.2f}): the arms never go in")
        if n * self.sliding_mass_kg >= self.vehicle_mass_kg:
            raise ArqError(f"springs: sliding_mass_kg = {self.sliding_mass_kg!r}: the sliding part(s) in contact "
                           f"({n} x {self.sliding_mass_kg:g} kg) must weigh less than the vehicle "
                           f"({self.vehicle_mass_kg:g} kg)")

    @property
    def arms_in_contact(self) -> int:
        return 2 if self.contact == "two_arms" else 1

    @property
    def impact_angle_deg(self) -> float:
        """The impact's angle to each arm in contact: head-on (0) for one arm, the contact angle for two."""
        return self.contact_angle_deg if self.contact == "two_arms" else 0.0

    @property
    def cos_alpha(self) -> float:
        return math.cos(math.radians(self.impact_angle_deg))


@dataclass(frozen=True)
class Spring:
    """One absorber: stiffness (N/m), damping (N s/m), preload (N)."""

    stiffness_n_m: float
    damping_n_s_m: float
    preload_n: float

    @classmethod
    def of_spec(cls, spec) -> Spring:
        """The absorber a prototype spec has (its ``springs`` section)."""
        s = spec.springs
        return cls(s.stiffness_n_m, s.damping_n_s_m, s.preload_n)


@dataclass
class Constraint:
    """One requirement at one spring: ``value`` against ``limit`` (``sense`` '<=' or '>=')."""

    name: str
    value: float
    limit: float
    sense: str
    unit: str
    what: str

    @property
    def ok(self) -> bool:
        return self.value <= self.limit * (1 + 1e-9) if self.sense == "<=" else self.value >= self.limit * (1 - 1e-9)

    @property
    def margin(self) -> float:
        """Relative margin: positive when met, negative (the shortfall) when not."""
        if self.sense == "<=":
            return (self.limit - self.value) / abs(self.limit) if self.limit else -self.value
        return (self.value - self.limit) / abs(self.limit) if self.limit else self.value

    def as_dict(self) -> dict:
        return {"name": self.name, "value": self.value, "limit": self.limit, "sense": self.sense, "unit": self.unit,
                "ok": self.ok, "margin": self.margin, "what": self.what}


@dataclass
class Design:
    """A spring, what the model predicts for it and the constraints checked against it."""

    spring: Spring
    response: ImpactResponse
    per_arm: dict
    modes: dict
    constraints: list[Constraint] = field(default_factory=list)

    @property
    def feasible(self) -> bool:
        return all(c.ok for c in self.constraints)

    @property
    def violated(self) -> list[Constraint]:
        return [c for c in self.constraints if not c.ok]

    @property
    def binding(self) -> list[Constraint]:
        return [c for c in self.constraints if c.ok and c.margin < BINDING_REL]

    def as_dict(self) -> dict:
        r = self.response
        return {"spring": asdict(self.spring), "feasible": self.feasible,
                "prediction": {"natural_frequencies": self.modes, **self.per_arm,
                               "peak_deceleration_m_s2": r.peak_deceleration_m_s2,
                               "contact_duration_s": r.contact_duration_s, "full_stop_s": r.full_stop_s,
                               "rebound_speed_m_s": r.rebound_speed_m_s, "restitution": r.restitution,
                               "return_time_s": r.return_time_s, "hard_stop_reached": r.hard_stop_reached,
                               "pieces": r.pieces},
                "constraints": [c.as_dict() for c in self.constraints],
                "binding": [c.name for c in self.binding], "violated": [c.name for c in self.violated]}


def request_from_spec(spec, **overrides) -> SizingRequest:
    """The sizing request of a prototype spec, with any field overridden (``None`` keeps the spec's).

    Vehicle mass and sliding mass come from the model (``vehicle_mass_properties``, the
    ``arm_1`` link), the stroke, limits, body rates, thrust cap, detection threshold and the
    slowest collision to detect from the spec, the cage stiffness from the prototype's own cage
    (``contact.cage_series_stiffness_n_m``: its model, :mod:`arq_bench.parts.cage`, with the paper ARQ's series
    calibration), the speed from the paper's wall test for the contact (:func:`paper_speed`)."""
    from ..model.assembly import build_assembly, vehicle_mass_properties

    assembly = build_assembly(spec)
    arm = assembly.link("arm_1")
    joint = next(j for j in assembly.joints if j.child == "arm_1")
    angles = spec.geometry.arm_angles_deg
    base = dict(
        vehicle_mass_kg=vehicle_mass_properties(spec).mass, sliding_mass_kg=arm.mass.mass,
        stroke_m=spec.geometry.stroke_m,
        speed_m_s=overrides["speed_m_s"] if overrides.get("speed_m_s") is not None else
        paper_speed(overrides.get("contact") or "one_arm"),  # (the scenario files only when needed: they load the rigs)
        contact_angle_deg=abs(angles[1] - angles[0]) / 2,
        cage_stiffness_n_m=spec.contact.cage_series_stiffness_n_m,
        hard_stop_load_limit_n=spec.springs.hard_stop_load_limit_n, cage_load_limit_n=spec.contact.cage_load_limit_n,
        sliding_com_radius_m=math.hypot(joint.xyz[0], joint.xyz[1]) + arm.mass.com[0],
        max_rate_rad_s=tuple(spec.control.max_rate_rad_s), arm_angle_deg=angles[0],
        thrust_cap_n=spec.rotor_thrust_limits_n[1], detection_threshold=spec.detection.threshold,
        detect_from_m_s=spec.detection.detect_from_m_s, hall=HallChainDesign.of_spec(spec),
        hall_motor_fraction=math.sqrt(spec.rotors.pwm_cap_fraction), arm_angles_deg=tuple(angles))
    base.update({k: v for k, v in overrides.items() if v is not None})
    return SizingRequest(**base)


def paper_speed(contact: str) -> float:
    """The paper's wall-test speed for a contact (from ``testbench/wall_one_arm`` or ``wall_two_arms`` ``[paper]``)."""
    from ..rigs.scenario import load_scenario

    return load_scenario("wall_two_arms" if contact == "two_arms" else "wall_one_arm").paper.speed_m_s


def default_cage_stiffness() -> float:
    """The whole-hoop cage stiffness of the default ARQ: the series estimate from the paper's one-arm wall test
    (what ``contact.cage_series_factor`` is measured against; a prototype's sizing uses its own cage,
    ``contact.cage_series_stiffness_n_m``)."""
    from .identify import identify_from_figures

    return identify_from_figures(refine=False).series["k_cage"]


def free_flight_load(req: SizingRequest) -> dict:
    """The largest axial load on one sliding part in free flight (N), by cause (module docstring)."""
    wr, wp, wy = req.max_rate_rad_s
    a = math.radians(req.arm_angle_deg)
    w_perp2 = wy ** 2 + (abs(wr * math.sin(a)) + abs(wp * math.cos(a))) ** 2
    centrifugal = req.sliding_mass_kg * w_perp2 * req.sliding_com_radius_m
    thrust = req.thrust_cap_n * math.sin(math.radians(req.motor_cant_deg))
    return {"centrifugal_n": centrifugal, "thrust_cap_axial_n": thrust, "total_n": centrifugal + thrust,
            "rate_perp_rad_s": math.sqrt(w_perp2)}


def chain_of(req: SizingRequest, spring: Spring) -> ImpactChain:
    """The one-dimensional impact chain of a request and one spring (two-arm contact projected)."""
    n, ca = req.arms_in_contact, req.cos_alpha
    return ImpactChain(body_mass_kg=req.vehicle_mass_kg - n * req.sliding_mass_kg,
                       sliding_mass_kg=n * req.sliding_mass_kg,
                       stiffness_n_m=n * spring.stiffness_n_m / ca ** 2,
                       damping_n_s_m=n * spring.damping_n_s_m / ca ** 2,
                       preload_n=n * spring.preload_n / ca, cage_stiffness_n_m=n * req.cage_stiffness_n_m,
                       stroke_m=req.stroke_m * ca, cage_damping_n_s_m=n * req.cage_damping_n_s_m,
                       cage_points=tuple((g, n * kc, n * cc) for g, kc, cc in req.cage_points),
                       sideways_ratio=math.tan(math.radians(req.impact_angle_deg)), wall_friction=req.wall_friction)


def spec_cage_points(spec, angle_deg: float = 0.0) -> tuple[tuple[float, float, float], ...]:
    """One cage's contact points as the spec makes them: ``(gap_m, k, c)`` per collision sphere.

    The cage is ``CAGE_SEGMENTS`` spheres of radius ``r`` (half the band height) on a circle of
    radius ``R = cage_arc_radius - r`` (``arq_bench.parts.cage``), at angles ``a_i`` to the
    arm axis. Against a wall square to a direction at ``angle_deg`` to the arm, sphere ``i``
    reaches ``R (1 - cos(a_i - angle))`` less far than a sphere at that angle would: its gap
    behind the first sphere to touch is that less the smallest. Each sphere is one point of
    PyBullet's soft contact, ``contact.stiffness_n_m`` and ``contact.damping_n_s_m``: it pushes
    with ``k (x - gap) + c x'`` once the cage is ``x`` into the wall and never pulls."""
    from ..parts.cage import cage_spheres

    _, big_r, angles = cage_spheres(spec)
    th = math.radians(angle_deg)
    reach = [big_r * (1 - math.cos(a - th)) for a in angles]
    g0 = min(reach)
    k, c = spec.contact.stiffness_n_m, spec.contact.damping_n_s_m
    return tuple(sorted((x - g0, k, c) for x in reach))


def reduced_mass(req: SizingRequest) -> float:
    """One arm's mass in the free return of the arms in contact: ``m_a (1 - n m_a cos^2(alpha) / M)`` (kg).

    The chain's return mass (:attr:`~.model.ImpactChain.return_mass_kg`, the reduced mass and
    the sideways inertia) per arm: ``n`` arms returning together at ``alpha`` to the impact;
    ``m_a (M - m_a) / M`` for one arm."""
    n, ca = req.arms_in_contact, req.cos_alpha
    return req.sliding_mass_kg * (1.0 - n * req.sliding_mass_kg * ca ** 2 / req.vehicle_mass_kg)


def damping_for(req: SizingRequest, stiffness_n_m: float, zeta: float) -> float:
    """Damping (N s/m) that gives the free arm's return the damping ratio ``zeta``."""
    return 2 * zeta * math.sqrt(stiffness_n_m * reduced_mass(req))


def detection_request(req: SizingRequest) -> SizingRequest:
    """The request's one-arm, head-on counterpart: the collision the detection check is made on."""
    if req.contact == "one_arm":
        return req
    return replace(req, contact="one_arm", cage_points=req.detection_cage_points or req.cage_points,
                   detection_cage_points=())


def detection_intensity(req: SizingRequest, spring: Spring, speed_m_s: float) -> float:
    """Peak intensity ``d`` (compression over stroke) of a one-arm, head-on collision at ``speed_m_s``."""
    one = detection_request(req)
    return impact_response(chain_of(one, spring), speed_m_s).peak_compression_m / one.stroke_m


SAMPLE_PHASES = 16
"""Phases of the Hall samples against the impact swept for the worst-sampled peak."""


@functools.lru_cache(maxsize=256)
def _chain_calibration(chain: HallChainDesign):
    table = calibration_table(chain)
    if table is None:
        raise ArqError("springs: the Hall sensor does not see the arm move over the stroke (the count is "
                       "constant): check geometry.hall_gap_at_full_stroke_m and the magnet")
    return table


@functools.lru_cache(maxsize=256)
def _reading_compression_m(chain: HallChainDesign, level: float) -> float | None:
    """The smallest compression whose noise-free count reads at least ``level`` through the bench
    calibration, tared at rest (bisection to 1e-7 of the stroke; None if none within the stroke)."""
    cal = _chain_calibration(chain)

    def reads(q):
        return cal.to_d(chain.counts_at(q)) >= level

    if not reads(chain.stroke_m):
        return None
    lo, hi = 0.0, chain.stroke_m
    while hi - lo > 1e-7 * chain.stroke_m:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if reads(mid) else (mid, hi)
    return hi


def request_chain(req: SizingRequest) -> HallChainDesign | None:
    """The request's Hall chain at the request's stroke (None without one)."""
    return None if req.hall is None else replace(req.hall, stroke_m=req.stroke_m)


@functools.lru_cache(maxsize=64)
def _hall_figures(chain: HallChainDesign, angles: tuple, threshold: float, motor_fraction: float):
    return hall_figures(chain, angles, threshold, motor_fraction)


def hall_rest(req: SizingRequest):
    """The chain's design figures at the request's stroke (:func:`arq_bench.parts.hall.hall_figures`;
    None without a chain)."""
    chain = request_chain(req)
    return None if chain is None else _hall_figures(chain, tuple(req.arm_angles_deg), req.detection_threshold,
                                                     req.hall_motor_fraction)


def sampled_peak_m(response: ImpactResponse, period_s: float, phases: int = SAMPLE_PHASES) -> float:
    """The peak compression as samples every ``period_s`` see it, at their worst phase against the
    impact: the smallest over ``phases`` phases of the largest sample (linear between the model's points)."""
    t, q = np.asarray(response.t), np.asarray(response.q)
    worst = math.inf
    for k in range(phases):
        ts = np.arange(t[0] + period_s * k / phases, t[-1], period_s)
        if len(ts):
            worst = min(worst, float(np.interp(ts, t, q).max()))
    return worst if math.isfinite(worst) else float(q.max())


def detection_reading(req: SizingRequest, spring: Spring, speed_m_s: float) -> dict:
    """What the Hall chain reads of a one-arm, head-on collision at ``speed_m_s``.

    Returns ``peak_compression_m`` (the model's), ``sampled_peak_m`` (:func:`sampled_peak_m` at the
    chain's rate), ``count`` and ``rest_count`` (noise-free, quantised; the tare zeroes the rest),
    ``counts_above_rest`` and ``d`` (through the bench calibration: one arm head-on, C_B = d).
    Without a chain: the peak's d alone (``count`` None)."""
    one = detection_request(req)
    r = impact_response(chain_of(one, spring), speed_m_s)
    chain = request_chain(one)
    if chain is None:
        return {"peak_compression_m": r.peak_compression_m, "sampled_peak_m": r.peak_compression_m,
                "count": None, "rest_count": None, "counts_above_rest": None,
                "d": r.peak_compression_m / one.stroke_m}
    q = sampled_peak_m(r, 1.0 / chain.rate_hz)
    cal = _chain_calibration(chain)
    count = chain.counts_at(q)
    return {"peak_compression_m": r.peak_compression_m, "sampled_peak_m": q, "count": count,
            "rest_count": int(cal.rest_count), "counts_above_rest": count - int(cal.rest_count),
            "d": cal.to_d(count)}


def detection_margin(req: SizingRequest, spring: Spring, speed_m_s: float, level: float) -> tuple[float, float]:
    """(value, limit) of the detection at ``level``: the sampled peak compression against the
    compression whose count first reads ``level`` (m; with a chain), or the peak d against ``level``
    (without one)."""
    reading = detection_reading(req, spring, speed_m_s)
    chain = request_chain(req)
    if chain is None:
        return reading["d"], level
    need = _reading_compression_m(chain, level)
    return reading["sampled_peak_m"], (math.inf if need is None else need)


def _reads(req: SizingRequest, spring: Spring, speed_m_s: float, level: float) -> bool:
    value, limit = detection_margin(req, spring, speed_m_s, level)
    return value >= limit * (1 - 1e-9)


SPEED_BISECTION_REL = 1e-3


def _slowest(pred, v_start: float, v_max: float) -> float | None:
    """The slowest speed in ``(0, v_max]`` at which ``pred(v)`` holds (it holds from there on), or None."""
    hi = v_start
    while not pred(hi):
        if hi >= v_max:
            return None
        hi = min(2.0 * hi, v_max)
    lo = 0.0
    while hi - lo > SPEED_BISECTION_REL * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if pred(mid) else (mid, hi)
    return hi


def detectable_range(req: SizingRequest, spring: Spring) -> dict:
    """The speeds at which a spring's collisions are detected, and where it reaches the hard stop.

    ``from_m_s``: the slowest one-arm collision whose reading (:func:`detection_reading`: through
    the Hall chain, sampled and quantised) reaches the detector's threshold;
    ``with_margin_from_m_s``: reaches ``detection_safety`` times it; ``hard_stop_from_m_s``: the
    slowest collision of the request's contact that reaches the hard stop (None below 20 times the
    request's speed). Collisions in ``[from_m_s, hard_stop_from_m_s)`` are detected without
    bottoming the arm (bisection, 0.1 % of the speed)."""
    top = 20.0 * req.speed_m_s
    thr, margin = req.detection_threshold, req.detection_safety * req.detection_threshold
    return {"from_m_s": _slowest(lambda v: _reads(req, spring, v, thr), req.detect_from_m_s, top),
            "with_margin_from_m_s": _slowest(lambda v: _reads(req, spring, v, margin), req.detect_from_m_s, top),
            "hard_stop_from_m_s": _slowest(lambda v: impact_response(chain_of(req, spring), v).hard_stop_reached,
                                           req.speed_m_s, top),
            "threshold": thr, "margin_threshold": margin}


def evaluate(req: SizingRequest, spring: Spring, speed_m_s: float | None = None, analyse: bool = True) -> Design:
    """Predict the impact with one spring and check every constraint.

    Parameters
    ----------
    req : SizingRequest
    spring : Spring
    speed_m_s : impact speed (default: the request's)
    analyse : also report the modes (``control.damp``, ``control.step_info``) and the
        detectable range (:func:`detectable_range`); the search leaves them out and analyses
        only the spring it picks

    Returns
    -------
    Design
    """
    chain = chain_of(req, spring)
    r = impact_response(chain, speed_m_s or req.speed_m_s)
    n, ca = req.arms_in_contact, req.cos_alpha
    per_arm = {"peak_compression_m": r.peak_compression_m / ca,
               "stroke_m": req.stroke_m,
               "stroke_margin_m": req.stroke_m - r.peak_compression_m / ca,
               "peak_absorber_force_n": r.peak_absorber_force_n * ca / n,
               "peak_cage_force_n": r.peak_cage_force_n / n}
    mu = reduced_mass(req)
    wn = math.sqrt(spring.stiffness_n_m / mu)
    zeta = spring.damping_n_s_m / (2 * math.sqrt(spring.stiffness_n_m * mu))
    m: dict = {"arm_return": {"wn_rad_s": wn, "zeta": zeta}}
    if analyse:
        full = modes(chain)
        m["arm_return"].update({k: v for k, v in full["absorber"].items() if k in ("settling_time_s", "overshoot_pct")})
        m["contact"] = [{"wn_rad_s": w, "zeta": z} for w, z in full["contact"]]
        m["free"] = [{"wn_rad_s": w, "zeta": z} for w, z in full["free"]]
        per_arm["detectable"] = detectable_range(req, spring)
        per_arm["detection_reading"] = detection_reading(req, spring, req.detect_from_m_s)
    load = free_flight_load(req)
    level = req.detection_safety * req.detection_threshold
    det_value, det_limit = detection_margin(req, spring, req.detect_from_m_s, level)
    chain = request_chain(req)
    ret = r.return_time_s if r.return_time_s is not None else math.inf
    cons = [
        Constraint("stroke", per_arm["peak_compression_m"], (1 - req.stroke_margin) * req.stroke_m, "<=", "m",
                   f"peak compression within {(1 - req.stroke_margin) * 100:.0f} % of the stroke "
                   "(hard stop not reached)"),
        Constraint("hard-stop load", per_arm["peak_absorber_force_n"], req.hard_stop_load_limit_n, "<=", "N",
                   "peak absorber force on the arm"),
        Constraint("cage load", per_arm["peak_cage_force_n"], req.cage_load_limit_n, "<=", "N",
                   "peak force on one cage"),
        Constraint("return time", ret, req.return_limit_s, "<=", "s",
                   "arm back at nominal length (the nominal model holds again)"),
        Constraint("damping ratio low", zeta, req.zeta_band[0], ">=", "", "free arm's return not ringing"),
        Constraint("damping ratio high", zeta, req.zeta_band[1], "<=", "", "free arm's return not sluggish"),
        Constraint("free-flight preload", spring.preload_n, req.preload_safety * load["total_n"], ">=", "N",
                   f"preload >= {req.preload_safety:g} x the largest free-flight axial load ({load['total_n']:.3f} N)"),
        Constraint("preload share", spring.preload_n / (spring.stiffness_n_m * req.stroke_m), req.max_preload_share,
                   "<=", "", "pre-compression of the spring as a share of the stroke"),
        Constraint("detection", det_value, det_limit, ">=", "" if chain is None else "m",
                   f"peak d of a {req.detect_from_m_s:g} m/s one-arm collision {req.detection_safety:g} x the "
                   "detector's threshold" if chain is None else
                   f"peak compression of a {req.detect_from_m_s:g} m/s one-arm collision as sampled at "
                   f"{chain.rate_hz:g} Hz reaches the compression whose count reads d {level:g} "
                   f"({req.detection_safety:g} x the detector's threshold) through the Hall chain"),
    ]
    rest = hall_rest(req)
    if rest is not None:
        cons.append(Constraint("hall at rest", rest.rest_d_worst, req.detection_threshold, "<=", "",
                               f"one arm at rest, tared, at the peak of the motors' ripple at the PWM cap and 5 sigma "
                               f"of noise, reads "
                               f"below the threshold ({rest.counts_per_mm_rest:.2f} counts per mm at rest)"))
    return Design(spring, r, per_arm, m, cons)


@dataclass
class Recommendation:
    """The outcome of :func:`recommend`: the best design (feasible or, failing that, the least bad)."""

    request: SizingRequest
    design: Design
    feasible: bool
    free_flight: dict
    candidates: int
    suggestions: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return {"request": asdict(self.request), "feasible": self.feasible, "free_flight_load": self.free_flight,
                "candidates": self.candidates, **self.design.as_dict(), "suggestions": self.suggestions}


def _violation(d: Design) -> float:
    return sum(-c.margin for c in d.violated if math.isfinite(c.margin)) + sum(10.0 for c in d.violated
                                                                                 if not math.isfinite(c.margin))


def _stroke_limited(req: SizingRequest, zeta: float, preload_of) -> Design:
    """The softest spring with damping ratio ``zeta`` and preload ``preload_of(k)`` that keeps to the stroke margin."""
    target = (1 - req.stroke_margin) * req.stroke_m * req.cos_alpha  # along the impact

    def spring(k):
        return Spring(k, damping_for(req, k, zeta), preload_of(k))

    def too_soft(k):
        return impact_response(chain_of(req, spring(k)), req.speed_m_s).peak_compression_m > target

    lo, hi = math.log(K_RANGE_N_M[0]), math.log(K_RANGE_N_M[1])
    if not too_soft(math.exp(hi)):
        for _ in range(BISECTION_STEPS):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if too_soft(math.exp(mid)) else (lo, mid)
    return evaluate(req, spring(math.exp(hi)), analyse=False)


def _share(req: SizingRequest, frac: float, f0_min: float):
    """The preload of a family: ``frac`` of the spring's travel, never below the free-flight minimum."""
    return lambda k: max(f0_min, frac * k * req.stroke_m)


DETECTION_ROUNDS = 4
DETECTION_PRELOAD_REL = 0.01
"""The detection-limited preload is taken once a round moves it by less than this share."""


def _detection_limited(req: SizingRequest, zeta: float, f0_min: float, design: Design) -> Design | None:
    """The stroke-limited spring with the largest preload that still detects the slowest collision.

    The preload costs detection at low speed and buys a little lower deceleration, so the best
    preload of a damping ratio lies where detection binds. From ``design`` (the stroke-limited
    spring of the smallest preload), alternately the preload (bisection) at which the slowest
    collision just reaches the margin and the stroke-limited ``k`` for it (softer for a larger
    preload, which lets the preload grow again), until the preload settles
    (``DETECTION_PRELOAD_REL``, at most ``DETECTION_ROUNDS`` rounds). None when the free-flight
    minimum already fails detection or the largest preload share passes it (the share
    families cover both)."""
    need = req.detection_safety * req.detection_threshold

    def detects(d: Design, f0: float) -> bool:
        return _reads(req, Spring(d.spring.stiffness_n_m, d.spring.damping_n_s_m, f0), req.detect_from_m_s, need)

    return settle_preload(f0_min, design, detects,
                          ceiling=lambda d: req.max_preload_share * d.spring.stiffness_n_m * req.stroke_m,
                          relimit=lambda f0: _stroke_limited(req, zeta, lambda k: f0))


def settle_preload(f0_min: float, start, detects, ceiling, relimit):
    """The detection-limited search shared by the nominal and the robust sizing.

    From ``start`` (a design), alternately the preload between ``f0_min`` and ``ceiling(design)``
    at which ``detects(design, preload)`` just holds (bisection, ``BISECTION_STEPS``) and the
    design ``relimit(preload)`` for it, until the preload settles (``DETECTION_PRELOAD_REL``, at
    most ``DETECTION_ROUNDS`` rounds). None when ``f0_min`` already fails or the ceiling passes."""
    last, design = None, start
    for _ in range(DETECTION_ROUNDS):
        lo, hi = f0_min, ceiling(design)
        if hi <= lo or not detects(design, lo) or detects(design, hi):
            return None
        for _ in range(BISECTION_STEPS):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if detects(design, mid) else (lo, mid)
        if last is not None and abs(lo - last) <= DETECTION_PRELOAD_REL * last:
            break
        design, last = relimit(lo), lo
    return design


def _families(req: SizingRequest):
    lo, hi = req.zeta_band
    zetas = np.linspace(lo, hi, ZETA_GRID) if hi > lo else np.array([lo])
    return [(float(z), f * req.max_preload_share / max(PRELOAD_FRACTIONS)) for z in zetas for f in PRELOAD_FRACTIONS]


def recommend(req: SizingRequest, suggest: bool = True) -> Recommendation:
    """Recommend stiffness, damping and preload for a request.

    For each damping ratio in the band and each preload share, the softest spring that keeps
    the peak compression within the stroke margin (bisection on ``log k``), and for each damping
    ratio the one whose preload is as large as detection allows (:func:`_detection_limited`);
    among those that meet every constraint, the lowest peak deceleration of the body. When none
    does, the least-violating one is returned with ``feasible = False`` and, with ``suggest``,
    the stroke, the speed and the slowest collision to detect that would make a spring feasible
    (:func:`suggestions`).

    Returns
    -------
    Recommendation
    """
    f0_min = req.preload_safety * free_flight_load(req)["total_n"]
    families = _families(req)
    designs = [_stroke_limited(req, z, _share(req, f, f0_min)) for z, f in families]
    limited = [_detection_limited(req, z, f0_min, start) for (z, f), start in zip(families, designs) if f == 0.0]
    limited = [d for d in limited if d is not None]
    ok = [d for d in designs + limited if d.feasible]
    count = len(designs) + len(limited)
    if ok:
        best = min(ok, key=lambda d: d.response.peak_deceleration_m_s2)
        return Recommendation(req, evaluate(req, best.spring), True, free_flight_load(req), count)
    i = min(range(len(designs)), key=lambda j: _violation(designs[j]))
    rec = Recommendation(req, evaluate(req, designs[i].spring), False, free_flight_load(req), count)
    if suggest:
        rec.suggestions = suggestions(req, *families[i])
    return rec


def _family_feasible(req: SizingRequest, zeta: float, frac: float) -> bool:
    """Whether the family's stroke-limited spring meets every constraint the spring can change (the
    Hall chain's rest reading, ``hall at rest``, is the chain's: :func:`suggestions` reports it)."""
    f0_min = req.preload_safety * free_flight_load(req)["total_n"]
    d = _stroke_limited(req, zeta, _share(req, frac, f0_min))
    return all(c.ok for c in d.constraints if c.name != "hall at rest")


def suggestions(req: SizingRequest, zeta: float | None = None, frac: float | None = None) -> dict:
    """What would make an infeasible request feasible: the shortest stroke, the highest speed, the
    slowest collision to detect (``detect_from_m_s``, bisection up to the request's speed; None when
    even that is not enough). With the stroke, ``stroke_hall_rest_d``: what the request's Hall chain
    would read at rest at that stroke (:func:`hall_rest`; at or above the threshold, the chain must be
    redesigned for it too).

    Bisection (7 steps, after a scan: up for the stroke, down for the speed) within the least-violating family
    of springs (its damping ratio and preload share, default the band's middle and half the largest share);
    ``None`` when no stroke up to 10 x (or speed down to 5 %) is enough."""
    zeta = 0.5 * sum(req.zeta_band) if zeta is None else zeta
    frac = 0.5 * req.max_preload_share if frac is None else frac
    out: dict = {}
    # A scan up to 10 x the stroke first (feasibility need not hold all the way: the Hall chain reads
    # less of a longer stroke, so the detection can fail again), then a bisection below the first hit.
    lo, hi = req.stroke_m, None
    for k in range(1, 8):
        cand = req.stroke_m * 10 ** (k / 7)
        if _family_feasible(replace(req, stroke_m=cand), zeta, frac):
            hi = cand
            break
        lo = cand
    if hi is not None:
        for _ in range(7):
            mid = math.sqrt(lo * hi)
            lo, hi = (lo, mid) if _family_feasible(replace(req, stroke_m=mid), zeta, frac) else (mid, hi)
        out["stroke_m"] = hi
        rest = hall_rest(replace(req, stroke_m=hi))
        out["stroke_hall_rest_d"] = None if rest is None else rest.rest_d_worst
    else:
        out["stroke_m"] = None
    out["speed_m_s"] = None
    hi = req.speed_m_s
    for f in (0.9, 0.75, 0.6, 0.45, 0.3, 0.15, 0.05):  # feasibility need not be monotonic at low speed
        lo = f * req.speed_m_s
        if _family_feasible(replace(req, speed_m_s=lo), zeta, frac):
            for _ in range(6):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if _family_feasible(replace(req, speed_m_s=mid), zeta, frac) else (lo, mid)
            out["speed_m_s"] = lo
            break
        hi = lo
    out["detect_from_m_s"] = None
    lo, hi = req.detect_from_m_s, req.speed_m_s
    if hi > lo and _family_feasible(replace(req, detect_from_m_s=hi), zeta, frac):
        for _ in range(7):
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if _family_feasible(replace(req, detect_from_m_s=mid), zeta, frac) else (mid, hi)
        out["detect_from_m_s"] = hi
    return out
