"""The one success criterion (SPEC.md §3), for every rig, and the figures it is judged on.

A trial **succeeds** when the robot *survives* (no structural overload: hard-stop and cage
loads at most the spec's limits; the spring's force is reported, no limit for it is known) and
*sustains flight* (it is hovering again near its recovery target within the time limit, held
for ``hover_hold_s``, never touched the floor and never tilted beyond ``max_tilt_deg``). A rig
with no flight to sustain (the drop: its summary class sets ``sustains_flight = False``) succeeds
by surviving.

"Hovering again" is :class:`HoverWatch`, fed by the trial loop with every state read: closer
than ``hover_radius_m`` to the recovery target and slower than ``hover_speed_m_s`` (both
strict), without a break, for at least ``hover_hold_s``, a hover that began at most
``time_limit_s`` after the first contact; a new recovery target starts the count again. The
hover-again time is when that hover began, from the first contact.

The outcome names the first thing that went wrong, in this order:

    overload    a hard-stop or cage load above its limit
    false_detection  a collision detected before any contact (and before any fall): the detector
                fired with nothing touching, e.g. a drawn robot whose tared Hall rest reading is
                over the threshold (:mod:`arq_bench.uncertainty`); a failure
    undetected  in contact, but no collision was detected (before any fall: a collision missed
                that then made the robot fall is undetected, with the C_B it did read,
                ``contact_intensity``, not a floor impact's)
    fell        touched the floor, or tilted beyond the limit
    no_contact  the trial never reached the obstacle (a rig problem, not a robot failure)
    stuck       detected (or recovery off) but not hovering again in time
    recovered   success (rigs with flight)
    survived    success (a rig with no flight to sustain: the drop)

and ``error`` for a trial that did not run to its end (it raised; the campaign runner records it).
The outcome is an :class:`Outcome`, a ``str`` enum: ``outcome == "recovered"``, JSON and the
result store see the plain string.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from enum import Enum
from typing import ClassVar

from ..campaign.store import ERROR_OUTCOME


class Outcome(str, Enum):
    """A trial's outcome (see the module docstring); a ``str``, so stored, compared, printed and
    formatted as its value (``enum.StrEnum`` does this from Python 3.11; the package supports 3.10)."""

    __str__ = str.__str__
    __format__ = str.__format__

    OVERLOAD = "overload"
    FALSE_DETECTION = "false_detection"
    UNDETECTED = "undetected"
    FELL = "fell"
    NO_CONTACT = "no_contact"
    STUCK = "stuck"
    RECOVERED = "recovered"
    SURVIVED = "survived"
    ERROR = ERROR_OUTCOME


SUCCESS = (Outcome.RECOVERED, Outcome.SURVIVED)
FIRST_IMPACT_S = 0.1
OUTCOMES = tuple(o for o in Outcome if o is not Outcome.ERROR)
"""The outcomes :func:`classify` gives (a trial that errored is the campaign runner's :attr:`Outcome.ERROR`)."""


@dataclass
class TrialSummary:
    """Every figure of one trial (SI units; times from the start of the trial unless noted).

    A rig with figures of its own declares a subclass with them (:attr:`arq_bench.rigs.kinds.base.Rig.summary`,
    e.g. the drop's :class:`~arq_bench.rigs.kinds.drop.DropSummary`); :meth:`as_dict` holds them too."""

    sustains_flight: ClassVar[bool] = True
    """Whether the trial is judged on flying on after the collision (False: surviving is success, the drop)."""

    rig: str
    seed: int
    speed_m_s: float = 0.0  # commanded collision speed (after variation)
    contact_time_s: float | None = None
    contact_speed_m_s: float | None = None  # speed towards the obstacle at first contact
    full_stop_after_contact_s: float | None = None
    detection_time_s: float | None = None
    detection_delay_s: float | None = None  # from first contact
    intensity: float | None = None  # C_B reported by the detector
    contact_intensity: float | None = None  # the largest C_B seen from the first contact to any floor touch
    direction_deg: float | None = None  # Ψ_B reported
    true_direction_deg: float | None = None  # contact direction in the body frame
    contact_normal: list[float] | None = None  # the first contact's normal, into the obstacle (world)
    contact_bearing_deg: float | None = None  # where on the robot the first contact is: its bearing, body frame
    contact_part: str | None = None  # what it touched first: "cage k", "arm k" or "body"
    max_compression_m: list[float] = field(default_factory=list)
    max_d: list[float] = field(default_factory=list)
    target: list[float] | None = None
    hover_again_s: float | None = None  # from first contact
    min_altitude_m: float = float("inf")
    max_tilt_deg: float = 0.0
    touched_floor: bool = False
    in_contact_at_end: bool = False
    end_position_m: list[float] | None = None  # centre of mass at the end of the trial
    end_time_s: float | None = None  # when the trial ended (its outcome settled, or its duration)
    peak_spring_force_n: float = 0.0
    peak_stop_force_n: float = 0.0
    peak_cage_force_n: float = 0.0
    peak_body_force_n: float = 0.0  # contacts on the centre body (reported; no limit is known)
    first_impact_cage_force_n: float = 0.0  # peak cage load within FIRST_IMPACT_S of first contact
    floor_time_s: float | None = None  # first touch of the floor (a fall), from the start
    peak_deceleration_m_s2: float = 0.0
    detected_by: str | None = None  # whose event was first: "hall", "imu", or the IMU as the Hall's fallback
    channel_faults: dict = field(default_factory=dict)  # Hall channels refused: arm -> first time, reason
    overload: str = ""
    outcome: str = ""

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class Limits:
    """Structural limits (from the spec) and the criterion's thresholds (from the scenario)."""

    stop_n: float
    cage_n: float
    max_tilt_deg: float


class HoverWatch:
    """The "sustains flight" rule: is the robot hovering again at its recovery target?

    Parameters
    ----------
    radius_m, speed_m_s
        Closer than ``radius_m`` to the target and slower than ``speed_m_s`` (both strict)
        counts as hovering (``criterion.hover_radius_m``, ``criterion.hover_speed_m_s``).
    hold_s
        The hover must last at least this long without a break (``criterion.hover_hold_s``).
    time_limit_s
        ... and begin at most this long after the first contact (``criterion.time_limit_s``).

    Notes
    -----
    After :meth:`update` has seen such a hover, :attr:`hover_again_s` is when it began, from
    the first contact (None until then; once set it does not change).
    """

    def __init__(self, radius_m: float, speed_m_s: float, hold_s: float, time_limit_s: float) -> None:
        self.radius_m = radius_m
        self.speed_m_s = speed_m_s
        self.hold_s = hold_s
        self.time_limit_s = time_limit_s
        self.hover_again_s: float | None = None
        self._since: float | None = None  # when the present unbroken hover began
        self._target = None  # the target it is counted against

    def update(self, t: float, position, velocity, target, contact_time_s: float | None) -> float | None:
        """Feed one state read (every physics step in the trial loop).

        Parameters
        ----------
        t
            Time of the read (s).
        position, velocity
            World position (m) and velocity (m/s) of the centre of mass.
        target
            The recovery target being flown to (the supervisor's; the very same object until
            a new plan replaces it), or None before any recovery.
        contact_time_s
            The first contact (s), or None before it.

        Returns
        -------
        float or None
            :attr:`hover_again_s`.
        """
        if target is not self._target:  # a new recovery plan: start counting again
            self._target, self._since = target, None
        if target is not None and self.hover_again_s is None:
            if math.dist(position, target) < self.radius_m and math.hypot(*velocity) < self.speed_m_s:
                since = self._since
                if since is None:
                    self._since = since = t
                if t - since >= self.hold_s and contact_time_s is not None and \
                        since - contact_time_s <= self.time_limit_s:
                    self.hover_again_s = since - contact_time_s
            else:
                self._since = self._target = None
        return self.hover_again_s


SETTLE_AFTER_FLOOR_S = 0.3
"""A trial that touched the floor is decided this long after (the tumble's last loads)."""
NO_CONTACT_MARGIN_S = 2.0
"""An approach that has not touched its obstacle this long after the planned contact never will."""


def decided(s: TrialSummary, limits: Limits, t: float, time_limit_s: float, hold_s: float,
            t_contact_planned: float) -> bool:
    """Whether the trial's outcome is settled at time ``t``, so that it may stop there (the exit
    predicate the trial loop checks at every state read): an overload is final; a hover held long
    enough is a recovery; the floor touched (and the tumble over) is a fall; past the time limit
    without a hover the trial is stuck (or undetected); an approach long past its planned contact
    never touched. A trial not judged on flight (``sustains_flight`` False: the drop) runs its
    whole duration: what it is for (the loads of the impacts after the first, as the spin the
    first one gave brings the centre body and the other cages down; the tilt it comes to rest at)
    is still to come when its first overload or its first landing is over (docs/fidelity.md, "The
    drop rig")."""
    if not s.sustains_flight:
        return False
    if s.peak_stop_force_n > limits.stop_n or s.peak_cage_force_n > limits.cage_n:
        return True
    if s.hover_again_s is not None:
        return True
    if s.touched_floor and t > s.floor_time_s + SETTLE_AFTER_FLOOR_S:
        return True
    if s.contact_time_s is not None:
        return t > s.contact_time_s + time_limit_s + hold_s
    return t_contact_planned > 0.0 and t > t_contact_planned + NO_CONTACT_MARGIN_S


def classify(s: TrialSummary, limits: Limits) -> Outcome:
    """The outcome of a trial (see the module docstring); also sets ``s.overload``."""
    over = []
    if s.peak_stop_force_n > limits.stop_n:
        over.append(f"hard stop {s.peak_stop_force_n:.0f} N > {limits.stop_n:.0f} N")
    if s.peak_cage_force_n > limits.cage_n:
        over.append(f"cage {s.peak_cage_force_n:.0f} N > {limits.cage_n:.0f} N")
    s.overload = "; ".join(over)
    if over:
        return Outcome.OVERLOAD
    if not s.sustains_flight:
        return Outcome.SURVIVED
    if s.detection_time_s is not None and (s.contact_time_s is None or s.detection_time_s < s.contact_time_s):
        return Outcome.FALSE_DETECTION
    if s.contact_time_s is not None and s.detection_time_s is None:
        return Outcome.UNDETECTED  # (not detected before any fall: the fall is its consequence)
    if s.touched_floor or s.max_tilt_deg > limits.max_tilt_deg:
        return Outcome.FELL
    if s.contact_time_s is None:
        return Outcome.NO_CONTACT
    if s.hover_again_s is None:
        return Outcome.STUCK
    return Outcome.RECOVERED


def succeeded(outcome: str) -> bool:
    return outcome in SUCCESS
