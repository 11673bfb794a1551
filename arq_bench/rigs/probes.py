"""Metric probes: each measures one thing of a trial and writes it into the trial's summary.

A probe is a :class:`Probe`: it overrides the hooks it needs (the others are no-ops), and the
trial loop calls it only on those, each at most once a step (:func:`hooks`):

* ``on_arms(arms)``: after a step in which an arm moved (not all on their outer stops);
* ``on_hall(d)``: after a step in which the flight software got a new Hall sample;
* ``on_contacts(contacts, before)``: after a step in which the vehicle touched something
  (``before``: the last velocity read before the step, the speed it arrived with);
* ``on_state(state, before, t_before)``: after a step whose state was read (the schedule reads
  it at the inner-loop rate), with the previous read;
* ``on_step()``: after every physics step, after the contact events (for a probe that reads the
  world at every step);
* ``finish()``: once, at the end.

Every probe is given the :class:`~arq_bench.rigs.outcome.TrialSummary` it fills and reads (the
first contact's time, set by :class:`Contacts`, is what the others measure from). The probes
here are the ones every trial has (:func:`common_probes`) and the ones several rigs share
(:class:`FullStop`); a rig's own probes live in its module (:meth:`arq_bench.rigs.kinds.base.Rig.probes`:
the drop's ``DropImpact``, the passive hit's ``SpeedAfterHit``).
"""

from __future__ import annotations

import math

from ..errors import ArqError
from .outcome import FIRST_IMPACT_S, TrialSummary

CAGE_MIN_RADIUS_M = 0.15
"""A contact farther than this from the body's z axis is on a cage (both variants)."""
FLOOR_GRACE_S = 0.05
"""Floor contacts in the first steps are the vehicle settling at its start, not a fall."""
IN_PLANE_MIN = 1e-9
"""A contact normal whose horizontal part is shorter than this (unit normal) is vertical: the
collision has no direction in the plane (``true_direction_deg`` is then ``None``). Round-off
leaves about 1e-14 there; a normal tilted by a microradian is still given its direction."""


class TunnelledError(ArqError):
    """A contact the engine pushes the wrong way (the trial is not a measurement: it ends in ``error``)."""


def _check_resolved(p, centre, slab, t: float) -> None:
    """Raise :class:`TunnelledError` for a penetrating contact with a slab (a wall, a plate:
    :meth:`arq_bench.physics.world.World.slab`, its thin axis and centre) whose normal (from the slab
    to the vehicle) points mostly along that axis towards the slab's other side than the vehicle's
    centre is on: the engine pushes a point out of a box through its nearest face, and a point driven
    deeper than half the box's thickness is nearest the far face, so it is pushed on through (or
    wedged in it) instead of back. A contact at the slab's edge (a fallen robot against the foot of
    the wall) turns the normal, but keeps it on the vehicle's side. (A bar narrower than the vehicle,
    a ladder's rail, can pass between the cage and the body and be touched from inside the cage: it
    is no slab, and not checked.)"""
    (ax, ay, az), (mx, my, mz) = slab
    n = p.normal
    along = n[0] * ax + n[1] * ay + n[2] * az
    side = (centre[0] - mx) * ax + (centre[1] - my) * ay + (centre[2] - mz) * az
    if (along if side > 0.0 else -along) < -0.5:
        raise TunnelledError(
            f"at t = {t:.3f} s the vehicle's link {p.link} is {p.penetration_m * 1000:.0f} mm into obstacle body "
            f"{p.other} (link {p.other_link}) and the engine pushes it on through, to the slab's far side: it "
            "went deeper than half the obstacle's thickness, and the trial's contact is not resolved (a thicker "
            "obstacle, or a stiffer contact: contact.cage_contact_factor)")


def first_touch(t_report: float, step_s: float, depth_m: float, speed_m_s: float) -> float:
    """When the cage first touched, from the first step that reports the contact.

    PyBullet reports the contact points found by the collision pass that opens a step (or its
    last sub-step), i.e. at the state ``step_s`` before the report at ``t_report`` (measured on
    the wall rig: the reported point on the cage keeps a fixed offset from the arm link's
    position at the previous step read, not at the current one); by then the cage was
    ``depth_m`` into the wall, reached at the approach speed: the touch was ``depth_m /
    speed_m_s`` earlier still."""
    return t_report - step_s - (depth_m / speed_m_s if speed_m_s > 0 else 0.0)



class Probe:
    """A probe: the summary it fills and its hooks, each a no-op here (see the module docstring);
    a probe overrides the ones it needs, and is called on those only."""

    HOOKS = ("on_arms", "on_hall", "on_contacts", "on_state", "on_step", "finish")
    """The hooks, in the order the trial loop calls them in a step (``finish`` once, at the end)."""

    def attach(self, s: TrialSummary, world, flight) -> None:
        """Before the first step: the summary to fill, the world and the flight software to read."""
        self.s, self.world, self.flight = s, world, flight

    def on_arms(self, arms) -> None:
        """After a step in which an arm moved (:class:`~arq_bench.physics.arm.CompliantArms`)."""

    def on_hall(self, d) -> None:
        """After a step in which the flight software got a Hall sample (``d`` per arm, as converted)."""

    def on_contacts(self, contacts, before) -> None:
        """After a step with contacts (``before``: the last velocity read before the step, or None)."""

    def on_state(self, state, before, t_before) -> None:
        """After a step whose state was read, with the previous read's velocity and time."""

    def on_step(self) -> None:
        """After every physics step (after the contact events)."""

    def finish(self) -> None:
        """Once, after the last step."""


def hooks(probes, name: str) -> list:
    """The bound ``name`` hooks of the probes that override it (the loop calls no no-op)."""
    base = getattr(Probe, name)
    return [getattr(p, name) for p in probes if getattr(type(p), name) is not base]


def common_probes(obstacle_ids, floor, direction) -> list[Probe]:
    """The probes every trial has: loads, Hall peaks, the first contact, its intensity, the motion."""
    return [ArmLoads(), HallPeaks(), Contacts(obstacle_ids, floor, direction), ContactIntensity(), Motion()]


def cage_of(point, state, arm_angles_rad) -> int | None:
    """Whose cage a contact point is on (0-based arm), or None for the centre body: in the body
    frame, so that it holds at any tilt (a tilted robot's cage tip can be nearer the world's
    vertical through the centre than the body's own width). The arm is the nearest in bearing
    (the rigid robot's cages share one link)."""
    centre, r = state.position, state.rotation_rows
    dx, dy, dz = point[0] - centre[0], point[1] - centre[1], point[2] - centre[2]
    bx = r[0][0] * dx + r[1][0] * dy + r[2][0] * dz
    by = r[0][1] * dx + r[1][1] * dy + r[2][1] * dz
    if math.hypot(bx, by) <= CAGE_MIN_RADIUS_M:
        return None
    bearing = math.atan2(by, bx)
    return min(range(len(arm_angles_rad)), key=lambda i: abs(math.remainder(bearing - arm_angles_rad[i], 2 * math.pi)))


def part_of(p, state, arm_angles_rad) -> str:
    """Which part of the vehicle a contact is on: ``body`` (the centre body's own shapes),
    ``cage k``, or ``arm k`` (its motor, propeller or outer arm: on the arm, inside the cage)."""
    if p.link == -1:
        return "body"
    arm = cage_of(p.position, state, arm_angles_rad)
    if arm is not None:
        return f"cage {arm + 1}"
    r = state.rotation_rows
    dx, dy, dz = (p.position[i] - state.position[i] for i in range(3))
    bearing = math.atan2(r[0][1] * dx + r[1][1] * dy + r[2][1] * dz, r[0][0] * dx + r[1][0] * dy + r[2][0] * dz)
    arm = min(range(len(arm_angles_rad)), key=lambda i: abs(math.remainder(bearing - arm_angles_rad[i], 2 * math.pi)))
    return f"arm {arm + 1}"


class ArmLoads(Probe):
    """Largest compression of each arm, largest spring-damper force and hard-stop force (the
    stop's impulse over the step): the loads the overload verdict judges."""

    def attach(self, s, world, flight) -> None:
        super().attach(s, world, flight)
        s.max_compression_m = [0.0] * world.spec.arm_count
        # At rest the arm pushes on its outer stop with the preload (each arm its own).
        s.peak_spring_force_n = s.peak_stop_force_n = max(world.arms.f0) if world.arm_joints else 0.0
        self._dt = world.dt

    def on_arms(self, arms) -> None:
        s = self.s
        for i, q in enumerate(arms.compression):
            if q > s.max_compression_m[i]:
                s.max_compression_m[i] = q
        fmax = max(arms.spring_force)
        if fmax > s.peak_spring_force_n:
            s.peak_spring_force_n = fmax
        smax = max(arms.stop_impulse) / self._dt
        if smax > s.peak_stop_force_n:
            s.peak_stop_force_n = smax


class HallPeaks(Probe):
    """The largest d each Hall channel read (as the companion computer converted it)."""

    def attach(self, s, world, flight) -> None:
        super().attach(s, world, flight)
        s.max_d = [0.0] * world.spec.arm_count

    def on_hall(self, d) -> None:
        peaks = self.s.max_d
        for i, di in enumerate(d):
            if di > peaks[i]:
                peaks[i] = di


class Contacts(Probe):
    """The first contact (when the cage first touched, :func:`first_touch`; the arrival speed
    along the rig's direction; the contact normal and the true direction in the body frame), the
    cage and body loads, and touching the fall surface."""

    def __init__(self, obstacle_ids, floor, direction):
        self.obstacle_ids, self.floor, self.direction = obstacle_ids, floor, direction

    def on_contacts(self, contacts, before) -> None:
        s, world = self.s, self.world
        per_cage: dict[int, float] = {}
        body = 0.0
        touching = None
        deepest = 0.0
        state = None
        for p in contacts:
            other = p.other
            if other == self.floor:
                if world.t > FLOOR_GRACE_S and not s.touched_floor:
                    s.touched_floor = True
                    s.floor_time_s = world.t
                continue
            if other in self.obstacle_ids:
                state = state or world.state()
                if p.distance_m < 0.0:
                    slab = world.slab(other, p.other_link)
                    if slab is not None:
                        _check_resolved(p, state.position, slab, world.t)
                arm = cage_of(p.position, state, world.arm_angles_rad)
                if arm is not None:
                    per_cage[arm] = per_cage.get(arm, 0.0) + p.normal_force_n
                else:
                    body += p.normal_force_n
                if touching is None or p.penetration_m > deepest:
                    touching, deepest = p, p.penetration_m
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
            v = before or state.velocity
            if self.direction is not None:
                s.contact_speed_m_s = abs(sum(a * k for a, k in zip(v, self.direction)))
            # The contact normal points from the obstacle to the robot: the collision lies along
            # its opposite (into the obstacle), expressed in the body frame (yaw only, as the
            # detector's Ψ_B).
            into = tuple(-c for c in touching.normal)
            s.contact_normal = list(into)
            speed_in = sum(a * k for a, k in zip(v, into))
            s.contact_time_s = first_touch(world.t, world.dt, deepest, speed_in)
            nx, ny = into[0], into[1]
            r = state.rotation_rows
            yaw = math.atan2(r[1][0], r[0][0])
            # (a vertical normal, a plate above or the floor, has no direction in the plane: its
            # horizontal part is round-off, whose angle would change from one build to the next)
            s.true_direction_deg = (math.degrees(math.remainder(math.atan2(ny, nx) - yaw, 2 * math.pi))
                                    if math.hypot(nx, ny) > IN_PLANE_MIN else None)
            # Where the robot is touched (the bearing of the point, not of the normal: on a cage's
            # side the two differ, see the pole row of the report)
            dx, dy, dz = (touching.position[i] - state.position[i] for i in range(3))
            s.contact_bearing_deg = math.degrees(math.atan2(r[0][1] * dx + r[1][1] * dy + r[2][1] * dz,
                                                            r[0][0] * dx + r[1][0] * dy + r[2][0] * dz))
            s.contact_part = part_of(touching, state, world.arm_angles_rad)


class ContactIntensity(Probe):
    """The largest C_B the detector saw from the first contact until the robot touched the floor
    (if it did): the collision's own intensity, whether or not it was detected (a fall's floor
    impact is not the collision)."""

    def on_hall(self, d) -> None:
        s = self.s
        if s.contact_time_s is not None and not s.touched_floor:
            c = self.flight.supervisor.detector.status.intensity
            if c > (s.contact_intensity or 0.0):
                s.contact_intensity = c


class Motion(Probe):
    """Peak deceleration after the first contact, largest tilt, lowest altitude of the vehicle's
    lowest point."""

    def attach(self, s, world, flight) -> None:
        super().attach(s, world, flight)
        self._lowest = world.state().position[2] - world.lowest_point()  # centre of mass above the lowest point
        self._min_cos_tilt = 1.0

    def on_state(self, state, before, t_before) -> None:
        s = self.s
        v = state.velocity
        if before is not None and s.contact_time_s is not None:
            acc = math.dist(v, before) / (state.t_s - t_before)
            if acc > s.peak_deceleration_m_s2:
                s.peak_deceleration_m_s2 = acc
        cos_tilt = state.rotation_rows[2][2]
        if cos_tilt < self._min_cos_tilt:  # the largest tilt (converted once, at the end)
            self._min_cos_tilt = cos_tilt
        alt = state.position[2] - self._lowest
        if alt < s.min_altitude_m:
            s.min_altitude_m = alt

    def finish(self) -> None:
        self.s.max_tilt_deg = math.degrees(math.acos(max(-1.0, min(1.0, self._min_cos_tilt))))


class FullStop(Probe):
    """Time from the first contact until the vehicle no longer moves into the obstacle along the
    first contact's normal (along the rig's direction if it has none; interpolated between
    state reads): an oblique contact that slides along a wall has stopped when it no longer
    goes into it."""

    def __init__(self, direction):
        self.direction = direction
        self._found = False

    def on_state(self, state, before, t_before) -> None:
        s = self.s
        if self._found or s.contact_time_s is None:
            return
        d = s.contact_normal or self.direction
        v, t = state.velocity, state.t_s
        toward = v[0] * d[0] + v[1] * d[1] + v[2] * d[2]
        if toward <= 0.0:  # no longer moving towards it: between this read and the last
            before_toward = sum(a * k for a, k in zip(before, d)) if before is not None else 0.0
            t_stop = t if before_toward <= 0.0 else t_before + (t - t_before) * before_toward / (before_toward - toward)
            s.full_stop_after_contact_s = max(t_stop, s.contact_time_s) - s.contact_time_s
            self._found = True
