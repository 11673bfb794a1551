"""One trial: world + vehicle + onboard stack + scenario + seed, run and measured.

``run_trial(scenario, seed)`` builds the rig's world (obstacles placed from the scenario's
conditions, varied by the seed), puts the hovering vehicle at its start, plans the mission as
the experimenter would (through the obstacle, which the robot does not know about), runs the
onboard stack in the loop on the physics schedule, and returns a :class:`TrialResult`: the
summary figures, the outcome from the one criterion, and a time series for the plots.
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..files import write_atomic
from ..model.obstacles import HITTER_SIZE_M, hitter_urdf, ladder_front_x, ladder_urdf, pole_urdf
from ..onboard import from_spec
from ..onboard.supervisor import HoverReference
from ..physics.hall import HallFault, bench_calibration
from ..physics.sim import Simulation
from ..physics.world import Obstacle, World, obstacle_urdf
from ..spec import PrototypeSpec, load_spec
from ..uncertainty import Draw
from ..workspace import urdf_dir_for
from .flight import OnboardFlight
from .mission import Approach
from .outcome import FIRST_IMPACT_S, Limits, TrialSummary, classify
from .scenario import Scenario, ScenarioError, to_raw

OBSTACLE_DIR = Path(tempfile.gettempdir()) / "arq_bench_obstacles"
"""Where generated obstacle URDFs are written (named by their parameters, shared by trials)."""
LOG_PERIOD_STEPS = 5
"""Time series sampled every 5 physics steps (200 Hz, the Hall rate)."""
WALL_X_M = 3.0
APPROACH_STANDOFF_M = 0.05
"""The approach's planned contact point is this far short of where the cage would touch."""
HIT_START_S = 0.5
"""When the board of the passive-hit rig starts moving (the robot hovers until then)."""
HIT_WINDOW_S = 0.6
"""The vehicle's speed after a hit is its peak within this time of the first contact."""
HITTER_MAX_FORCE_N = 2000.0
"""The most the passive-hit rig's drive pulls its board with (it keeps its speed through the hit)."""


@dataclass
class TrialResult:
    summary: TrialSummary
    series: dict[str, list] = field(default_factory=dict)
    conditions: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return {"summary": self.summary.as_dict(), "conditions": self.conditions}


@dataclass(frozen=True)
class _Varied:
    speed: float
    yaw: float
    lateral: float


def draw_variation(scenario: Scenario, rng: np.random.Generator | None) -> dict:
    """One trial's varied conditions: uniform within the scenario's half-widths (the nominal
    conditions for ``rng`` None)."""
    v = scenario.variation
    c = scenario.conditions
    u = rng.uniform(-1.0, 1.0, 3).tolist() if rng is not None else [0.0, 0.0, 0.0]
    return {"speed_m_s": c.speed_m_s * (1 + v.speed_rel * u[0]), "yaw_deg": c.yaw_deg + v.yaw_deg * u[1],
            "lateral_m": c.lateral_offset_m + v.lateral_m * u[2]}


def _vary(scenario: Scenario, seed: int, variation: dict | None) -> _Varied:
    if variation is None:
        variation = draw_variation(scenario, np.random.default_rng([seed, 7]))
    return _Varied(float(variation["speed_m_s"]), math.radians(float(variation["yaw_deg"])),
                   float(variation["lateral_m"]))


def _cage_reach(spec: PrototypeSpec, yaw: float, direction: float) -> float:
    """How far the cage reaches from the centre along the world direction ``direction``."""
    g = spec.geometry
    best = 0.0
    for a in g.arm_angles_deg:
        world = yaw + math.radians(a)
        off = math.cos(world - direction) * g.cage_centre_m
        if abs(math.remainder(direction - world, 2 * math.pi)) <= math.radians(g.cage_arc_half_angle_deg):
            best = max(best, off + g.cage_arc_radius_m)
    return best


def _obstacle_file(workdir: Path, name: str, text: str) -> str:
    """Write a generated obstacle URDF (atomically: parallel trials may write the same one)."""
    path = workdir / name
    write_atomic(path, text.encode())
    return str(path)


def build_rig(scenario: Scenario, seed: int, spec: PrototypeSpec, workdir: Path, variation: dict | None = None,
              urdf_dir: Path | None = None):
    """The world, the mission and what the measurement needs to know about the rig (``urdf_dir``:
    where the built obstacle models are, default the spec's workspace's)."""
    urdf_dir = urdf_dir or urdf_dir_for(spec.source_path)
    c = scenario.conditions
    var = _vary(scenario, seed, variation)
    height = c.height_m
    obstacles: list[Obstacle] = []
    rig = scenario.rig
    info: dict = {"speed": var.speed, "yaw": var.yaw}
    start = (0.0, var.lateral, height)
    yaw = var.yaw
    mission = None
    if rig in ("wall", "pole", "unstructured"):
        approach = math.radians(c.approach_angle_deg)
        if rig == "wall":
            # One arm: arm 1 (at -theta/2) points at the wall; two arms: the wall is square ahead.
            base_yaw = -math.radians(spec.geometry.arm_angles_deg[0]) if c.contact == "one_arm" else 0.0
            yaw = base_yaw + var.yaw
            obstacles.append(Obstacle(obstacle_urdf(urdf_dir, "wall.urdf"), (WALL_X_M, 0.0, 0.0)))
        elif rig == "pole":
            # The pole stands on the centre line; the flight path is offset from it (start y).
            path = _obstacle_file(workdir, f"pole_{c.pole_diameter_m:.4f}.urdf", pole_urdf(c.pole_diameter_m))
            obstacles.append(Obstacle(path, (WALL_X_M + c.pole_diameter_m / 2, 0.0, 0.0)))
        else:
            # A new ladder per trial; placed so that its front at flight height is at WALL_X_M.
            ladder_seed = c.ladder_seed + seed % 100_000
            path = _obstacle_file(workdir, f"ladder_{ladder_seed}.urdf", ladder_urdf(ladder_seed))
            x = WALL_X_M - ladder_front_x(height)
            obstacles.append(Obstacle(path, (x, 0.0, 0.0)))
            obstacles.append(Obstacle(obstacle_urdf(urdf_dir, "wall.urdf"), (x, 0.0, 0.0)))
        surface_x = WALL_X_M
        direction = (math.cos(approach), math.sin(approach), 0.0)
        reach = _cage_reach(spec, yaw, approach)
        run = (surface_x - start[0] - reach - APPROACH_STANDOFF_M) / max(direction[0], 1e-6)
        contact_point = tuple(s + run * d for s, d in zip(start, direction))
        run_up = c.run_up_m + c.cruise_m
        first = tuple(p - run_up * d for p, d in zip(contact_point, direction))
        start = first
        mission = Approach(start, contact_point, direction, var.speed, yaw, c.cruise_m)
        info.update(direction=direction, t_contact_planned=mission.t_contact_planned)
    elif rig == "hit":
        mission = HoverReference(start, yaw)
        path = _obstacle_file(workdir, "hitter.urdf", hitter_urdf())
        # The hitter comes along the chosen body direction (default: along arm 1).
        hit_dir_body = math.radians(spec.geometry.arm_angles_deg[0] + c.hit_angle_deg)
        a = yaw + hit_dir_body
        d = (math.cos(a), math.sin(a), 0.0)
        gap = _cage_reach(spec, yaw, a) + HITTER_SIZE_M[0] / 2 + 0.05  # the board's half depth + 5 cm of air
        p0 = tuple(s + gap * k for s, k in zip(start, d))
        obstacles.append(Obstacle(path, p0, yaw=a, fixed=False))
        info.update(hitter_start=p0, hit_direction=(-d[0], -d[1], 0.0), direction=(-d[0], -d[1], 0.0))
    elif rig == "drop":
        mission = HoverReference(start, yaw)
        info.update(direction=(0.0, 0.0, -1.0))
    return obstacles, start, yaw, mission, info


def planned_contact_s(scenario: Scenario, spec: PrototypeSpec | None = None, variation: dict | None = None,
                      urdf_dir: Path | None = None) -> float:
    """When the approach of a scenario plans to reach the obstacle (s from the start; 0 for the
    rigs without an approach), for a variation (default: none, the nominal conditions)."""
    variation = variation or draw_variation(scenario, None)
    return build_rig(scenario, 0, spec or load_spec(), OBSTACLE_DIR, variation,
                     urdf_dir)[4].get("t_contact_planned", 0.0)


MIN_AFTER_CONTACT_S = 0.5
"""A trial must run at least this long past its planned contact."""


def check_duration(scenario: Scenario, t_contact: float, speed: float) -> None:
    """Refuse a trial that would end before its approach reaches the obstacle (one line)."""
    if scenario.trials.duration_s < t_contact + MIN_AFTER_CONTACT_S:
        raise ScenarioError(
            f"{scenario.source_path}: trials.duration_s = {scenario.trials.duration_s:g} s ends before the approach "
            f"reaches the obstacle at {t_contact:.1f} s (+{MIN_AFTER_CONTACT_S:g} s) at {speed:.2f} m/s; "
            "raise trials.duration_s or shorten conditions.run_up_m / conditions.cruise_m")


def run_trial(scenario: Scenario, seed: int, spec: PrototypeSpec | None = None,
              workdir: str | Path | None = None, record: bool = True, variation: dict | None = None,
              on_step=None, free_flight: bool | None = None, urdf_dir: str | Path | None = None,
              draw: Draw | None = None) -> TrialResult:
    """Run one trial of a scenario with a seed; deterministic for a given (scenario, seed).

    ``variation`` (speed_m_s, yaw_deg, lateral_m) is drawn from the seed when not given (a
    campaign draws it from its own seed sequence and passes it in, so campaign trial k and
    ``run_trial(scenario, seed_k)`` fly the same only when the variation is passed).
    ``on_step(world)`` (optional) is called after every physics step (snapshots).
    ``free_flight``: step the vehicle as one rigid body while nothing is near (default: yes, unless
    ``on_step`` is given, which may read the articulated body at any step; a callback that reads
    it only near a contact, as the snapshots do, may pass True and get the campaign's numbers).
    ``urdf_dir``: where the spec's URDFs are (default: its workspace's ``urdf/``).
    ``draw``: fly the robot of this draw of ``spec`` (:mod:`arq_bench.uncertainty`) instead of
    the nominal one; the onboard software stays configured from ``spec``."""
    spec = spec or load_spec()
    workdir = Path(workdir) if workdir else OBSTACLE_DIR
    urdf_dir = Path(urdf_dir) if urdf_dir else urdf_dir_for(spec.source_path)
    obstacles, start, yaw, mission, info = build_rig(scenario, seed, spec, workdir, variation, urdf_dir)
    if "t_contact_planned" in info:
        check_duration(scenario, info["t_contact_planned"], info["speed"])
    variant = scenario.vehicle.variant
    if free_flight is None:
        free_flight = on_step is None
    world = World(spec, variant=variant, urdf_dir=urdf_dir, obstacles=tuple(obstacles), start_position=start,
                  start_yaw=yaw, hover_start=scenario.rig != "drop", free_flight=free_flight, draw=draw)
    try:
        return _run(scenario, seed, world.spec, world, mission, info, record, on_step)
    finally:
        world.close()


def _run(scenario, seed, spec, world, mission, info, record, on_step) -> TrialResult:
    cond = scenario.conditions
    rig = scenario.rig
    mass, inertia = world.model_mass_properties()
    params = from_spec(world.model_spec, mass, inertia)
    calibration = _calibration_of(spec)
    flight = OnboardFlight(params, mission, calibration, scenario.vehicle.detector,
                           scenario.vehicle.recovery, spec.imu.rate_hz, motors=rig != "drop")
    sim = Simulation(world, flight, seed=seed, noise=scenario.variation.sensor_noise,
                     hall_faults=hall_faults(scenario, spec.arm_count))
    dt = world.dt
    if rig == "drop":
        # Tilt as asked, then lift the robot until its lowest point is at the drop height.
        pos = world.state().position
        rpy = (math.radians(cond.drop_roll_deg), math.radians(cond.drop_pitch_deg), world_yaw(world))
        world.place(pos, rpy=rpy)
        lo = world.lowest_point()
        world.place((pos[0], pos[1], pos[2] - lo + cond.drop_height_m), rpy=rpy)
    is_hit = rig == "hit"
    s = TrialSummary(rig=rig, seed=seed, speed_m_s=info["speed"])
    n_arms = spec.arm_count
    s.max_compression_m = [0.0] * n_arms
    s.max_d = [0.0] * n_arms
    s.peak_spring_force_n = s.peak_stop_force_n = spec.springs.preload_n if world.arm_joints else 0.0
    hall_seen = 0
    # The drop's obstacle is the floor itself; elsewhere touching the floor is a fall.
    obstacle_ids = [world.floor] if rig == "drop" else world.obstacles
    floor = None if rig == "drop" else world.floor
    series = {k: [] for k in ("t", "x", "y", "z", "vx", "vy", "vz", "x_d", "y_d", "z_d", "vx_d", "vy_d",
                              "d1", "d2", "d3", "d4", "c_b", "mode", "q1", "q2", "q3", "q4", "tilt_deg")}
    direction = info.get("direction")
    stop_found = False
    hit_t0 = HIT_START_S
    hover_since = hover_target = None
    lowest = world.state().position[2] - world.lowest_point()  # centre of mass above the lowest point
    steps = int(round(scenario.trials.duration_s / dt))
    prev_v, prev_t = None, 0.0
    min_cos_tilt = 1.0
    sim_step, contacts_of, arms, compliant = sim.step, world.contacts, world.arms, bool(world.arm_joints)
    sup, crit = flight.supervisor, scenario.criterion
    hover_radius, hover_speed, hover_hold, time_limit = (crit.hover_radius_m, crit.hover_speed_m_s, crit.hover_hold_s,
                                                         crit.time_limit_s)
    for n in range(steps):
        t = world.t
        if is_hit:
            u = cond.hitter_speed_m_s
            travel = min(max(t - hit_t0, 0.0) * u, cond.hitter_stroke_m)
            hd = info["hit_direction"]
            world.move_obstacle(0, tuple(p0i + travel * k for p0i, k in zip(info["hitter_start"], hd)),
                                HITTER_MAX_FORCE_N)
        state = sim_step()
        if compliant and not arms.all_rest:  # at rest: no compression, the preload
            for i, q in enumerate(arms.compression):
                if q > s.max_compression_m[i]:
                    s.max_compression_m[i] = q
            fmax = max(arms.spring_force)
            if fmax > s.peak_spring_force_n:
                s.peak_spring_force_n = fmax
            smax = max(arms.stop_impulse) / dt
            if smax > s.peak_stop_force_n:
                s.peak_stop_force_n = smax
        if flight.hall_samples != hall_seen:
            hall_seen = flight.hall_samples
            for i, d in enumerate(flight.last_d):
                if d > s.max_d[i]:
                    s.max_d[i] = d
        contacts = contacts_of()
        if contacts:
            _contacts(s, world, contacts, obstacle_ids, floor, direction, prev_v)
        if state is not None:
            v = state.velocity
            if prev_v is not None and s.contact_time_s is not None:
                acc = math.dist(v, prev_v) / (state.t_s - prev_t)
                if acc > s.peak_deceleration_m_s2:
                    s.peak_deceleration_m_s2 = acc
            cos_tilt = state.rotation_rows[2][2]
            if cos_tilt < min_cos_tilt:  # the largest tilt (converted once, at the end)
                min_cos_tilt = cos_tilt
            alt = state.position[2] - lowest
            if alt < s.min_altitude_m:
                s.min_altitude_m = alt
            if s.contact_time_s is not None and direction is not None and not stop_found and not is_hit:
                toward = sum(a * k for a, k in zip(v, direction))
                if toward <= 0.0:  # no longer moving towards it: between this read and the last
                    before = sum(a * k for a, k in zip(prev_v, direction)) if prev_v is not None else 0.0
                    t_stop = t if before <= 0.0 else prev_t + (t - prev_t) * before / (before - toward)
                    s.full_stop_after_contact_s = max(t_stop, s.contact_time_s) - s.contact_time_s
                    stop_found = True
            if is_hit and s.contact_time_s is not None and t - s.contact_time_s <= HIT_WINDOW_S:
                # The paper: the norm of the vehicle's velocity after the collision; its peak.
                speed = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
                s.vehicle_speed_after_hit_m_s = max(s.vehicle_speed_after_hit_m_s or 0.0, speed)
            target = sup.target
            if target is not hover_target:  # a new recovery plan: start counting again
                hover_target, hover_since = target, None
            if target is not None and s.hover_again_s is None:
                near = math.dist(state.position, target) < hover_radius
                slow = math.hypot(*v) < hover_speed
                if near and slow:
                    hover_since = t if hover_since is None else hover_since
                    if t - hover_since >= hover_hold and s.contact_time_s is not None:
                        if hover_since - s.contact_time_s <= time_limit:
                            s.hover_again_s = hover_since - s.contact_time_s
                else:
                    hover_since = hover_target = None
            prev_v, prev_t = v, state.t_s
        if record and n % LOG_PERIOD_STEPS == 0:
            _log(series, world, flight, state or world.state(), mission)
        if on_step is not None:
            on_step(world)
    s.max_tilt_deg = math.degrees(math.acos(max(-1.0, min(1.0, min_cos_tilt))))
    if sup.events:
        ev = sup.events[0]
        s.detection_time_s = ev.t_detect
        s.intensity = ev.intensity
        s.direction_deg = math.degrees(ev.direction_rad)
        s.detected_by = ev.source
        if s.contact_time_s is not None:
            s.detection_delay_s = ev.t_detect - s.contact_time_s
    s.channel_faults = {f"arm {i + 1}": {"first_s": t, "reason": why} for i, (t, why) in
                        sorted(sup.channel_faults.items())}
    if sup.target is not None:
        s.target = list(sup.target)
    s.in_contact_at_end = bool(world.touching(obstacle_ids))
    s.end_position_m = list(world.state().position)
    limits = Limits(spec.springs.hard_stop_load_limit_n, spec.contact.cage_load_limit_n,
                    crit.max_tilt_deg)
    s.outcome = classify(s, limits)
    conditions = {"speed_m_s": info["speed"], "yaw_deg": math.degrees(info["yaw"]), "seed": seed,
                  "spec": Path(spec.source_path).stem, "variant": scenario.vehicle.variant,
                  "vehicle_mass_kg": world.mass_kg}
    if scenario.faults.kind != "none":
        conditions["fault"] = to_raw(scenario.faults)
    return TrialResult(s, series if record else {}, conditions)


def hall_faults(scenario: Scenario, arms: int) -> tuple[HallFault, ...]:
    """The scenario's ``[faults]`` as the Hall chain's faults (none for ``kind = "none"``)."""
    f = scenario.faults
    if f.kind == "none":
        return ()
    if f.arm > arms:
        raise ScenarioError(f"{scenario.source_path}: faults.arm = {f.arm}: the prototype has {arms} arms")
    end = math.inf if f.duration_s is None else f.start_s + f.duration_s
    return (HallFault(f.kind, f.arm - 1, f.start_s, end, f.value),)


_CALIBRATIONS: dict = {}


def _calibration_of(spec: PrototypeSpec):
    """The bench calibration of a spec's Hall chain, once per process."""
    key = spec.canonical_json
    if key not in _CALIBRATIONS:
        if len(_CALIBRATIONS) >= 64:  # (drawn robots: one each)
            _CALIBRATIONS.clear()
        _CALIBRATIONS[key] = bench_calibration(spec)
    return _CALIBRATIONS[key]


def world_yaw(world: World) -> float:
    r = world.state().rotation_rows
    return math.atan2(r[1][0], r[0][0])


CAGE_MIN_RADIUS_M = 0.15
"""A contact farther than this from the body's vertical axis is on a cage (both variants)."""


def _contacts(s: TrialSummary, world: World, contacts, obstacle_ids, floor, direction, before) -> None:
    """Loads and the first contact from this step's contact points; ``before`` is the last
    velocity read before this step (the speed the robot arrived with)."""
    per_cage: dict[int, float] = {}
    body = 0.0
    touching = None
    centre = None
    for p in contacts:
        other = p.other
        if other == floor:
            if world.t > 0.05 and not s.touched_floor:
                s.touched_floor = True
                s.floor_time_s = world.t
            continue
        if other in obstacle_ids:
            if centre is None:
                state = world.state()
                centre, r = state.position, state.rotation_rows
                yaw = math.atan2(r[1][0], r[0][0])
            dx, dy = p.position[0] - centre[0], p.position[1] - centre[1]
            if math.hypot(dx, dy) > CAGE_MIN_RADIUS_M:
                # Whose cage: the arm nearest in bearing (the rigid robot's cages share one link).
                bearing = math.atan2(dy, dx) - yaw
                arm = min(range(len(world.arm_angles_rad)),
                          key=lambda i: abs(math.remainder(bearing - world.arm_angles_rad[i], 2 * math.pi)))
                per_cage[arm] = per_cage.get(arm, 0.0) + p.normal_force_n
            else:
                body += p.normal_force_n
            touching = p
    if per_cage:
        peak = max(per_cage.values())
        if peak > s.peak_cage_force_n:
            s.peak_cage_force_n = peak
        first = s.contact_time_s
        if (first is None or world.t - first <= FIRST_IMPACT_S) and peak > s.first_impact_cage_force_n:
            s.first_impact_cage_force_n = peak
    if body > s.peak_body_force_n:
        s.peak_body_force_n = body
    if touching is not None and s.contact_time_s is None:
        s.contact_time_s = world.t
        state = world.state()
        v = before or state.velocity
        if direction is not None:
            s.contact_speed_m_s = abs(sum(a * k for a, k in zip(v, direction)))
        # The contact normal points from the obstacle to the robot: the collision lies along
        # its opposite, expressed in the body frame (yaw only, as the detector's Ψ_B).
        nx, ny = -touching.normal[0], -touching.normal[1]
        r = state.rotation_rows
        yaw = math.atan2(r[1][0], r[0][0])
        s.true_direction_deg = math.degrees(math.remainder(math.atan2(ny, nx) - yaw, 2 * math.pi))


def _log(series, world, flight, state, mission) -> None:
    p, v = state.position, state.velocity
    ref = flight.last_reference
    series["t"].append(world.t)
    for k, val in zip(("x", "y", "z"), p):
        series[k].append(val)
    for k, val in zip(("vx", "vy", "vz"), v):
        series[k].append(val)
    rp = ref.position if ref is not None else p
    rv = ref.velocity if ref is not None else (0.0, 0.0, 0.0)
    for k, val in zip(("x_d", "y_d", "z_d"), rp):
        series[k].append(val)
    series["vx_d"].append(rv[0])
    series["vy_d"].append(rv[1])
    for i, d in enumerate(flight.last_d):
        series[f"d{i + 1}"].append(d)
    series["c_b"].append(flight.supervisor.detector.status.intensity)
    series["mode"].append(flight.supervisor.mode.value)
    comp = world.arms.compression if world.arm_joints else (0.0,) * 4
    for i, q in enumerate(comp):
        series[f"q{i + 1}"].append(q)
    series["tilt_deg"].append(math.degrees(math.acos(max(-1.0, min(1.0, state.rotation_rows[2][2])))))


