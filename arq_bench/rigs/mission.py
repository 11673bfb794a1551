"""Mission trajectories: what the experimenter commands before anything goes wrong.

As in the paper's experiments, the robot does not know the obstacle is there: the approach is
a trajectory that runs *through* the obstacle's position. It hovers at the start, accelerates
along a minimum-snap segment to the collision speed (rest to ``v``, zero acceleration at the
end), cruises at that speed for ``cruise_m``, then follows a second minimum-snap segment that
would bring it to rest: it cruises on for ``CRUISE_THROUGH_S`` past the planned contact point and
stops ``OVERRUN_M`` further, inside the obstacle. The paper commands a
collision speed; the run-up and the cruise (the scenario's ``conditions.run_up_m`` and
``conditions.cruise_s``, a time: the position loop settles in time, at any speed) are long enough
for the vehicle to meet the obstacle in steady flight at that speed: level, and within about 1 %
of it (a 2 m cruise, 0.4 s at 5 m/s, still left it 6 % short there; a 1.5 m run-up and a 0.8 m cruise left the
position loop still settling: the one-arm wall trial overshot to 3.2 m/s and touched at
2.69 m/s, pitched back 15 degrees). The hover and passive-hit rigs just hold a position.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..onboard import min_snap_waypoints
from ..onboard.messages import TrackingReference

OVERRUN_M = 2.0
"""How far the commanded trajectory takes to stop once it stops cruising."""
CRUISE_THROUGH_S = 0.5
"""How long the commanded trajectory cruises on past the planned contact point before it starts
to slow down: the vehicle trails its reference (by about 0.1 m at 2.58 m/s and 0.4 m at 5 m/s
here), so a reference that slowed down at the contact point had the vehicle meet the obstacle
slower than commanded (1 % short at 2.58 m/s, 2.4 % at 3, 5 % at 4, 6 % at 5 m/s, measured)."""


@dataclass(frozen=True)
class Approach:
    """Hover, run up to ``speed``, cruise to ``contact_point``, overrun into the obstacle.

    ``start`` is where the run-up begins; the cruise is the last ``cruise_m`` before the
    contact point (the run-up covers the rest)."""

    start: tuple[float, float, float]
    contact_point: tuple[float, float, float]
    direction: tuple[float, float, float]
    speed: float
    yaw: float
    cruise_m: float
    t_start: float = 0.5
    warm: bool = False
    """Start in the cruise, at speed (no hover, no run-up): the vehicle is put there at speed."""

    def __post_init__(self):
        d = self.direction
        total = sum((c - s) ** 2 for c, s in zip(self.contact_point, self.start)) ** 0.5
        cruise = min(self.cruise_m, total)
        run_up = total - cruise
        cruise_start = tuple(p - cruise * k for p, k in zip(self.contact_point, d))
        # A rest-to-speed min-snap segment averages about half the end speed.
        t_a = 2.0 * run_up / self.speed
        t_c = cruise / self.speed
        t_b = 2.0 * OVERRUN_M / self.speed
        v = tuple(self.speed * c for c in d)
        through = tuple(p + CRUISE_THROUGH_S * k for p, k in zip(self.contact_point, v))
        end = tuple(p + OVERRUN_M * c for p, c in zip(through, d))
        if self.warm:  # the run-up is taken as flown: the trajectory starts in the cruise, at t = 0
            object.__setattr__(self, "t_start", -t_a)
        seg_a = min_snap_waypoints([self.start, cruise_start], [t_a], v0=0.0, a0=0.0, v_end=v,
                                   a_end=0.0, t_start=self.t_start, yaw=self.yaw)
        seg_b = min_snap_waypoints([through, end], [t_b], v0=v, a0=0.0, v_end=0.0,
                                   a_end=0.0, t_start=self.t_start + t_a + t_c + CRUISE_THROUGH_S, yaw=self.yaw)
        object.__setattr__(self, "_segments", (seg_a, seg_b))
        object.__setattr__(self, "_cruise", (cruise_start, v, self.t_start + t_a))
        object.__setattr__(self, "t_contact_planned", self.t_start + t_a + t_c)

    def t_travelled(self, distance_m: float) -> float:
        """When the reference has gone ``distance_m`` along the approach past the planned contact
        point (``math.inf`` if it stops short of it: it cruises on for ``CRUISE_THROUGH_S`` and
        stops ``OVERRUN_M`` further)."""
        import math

        v = self.speed
        if distance_m <= CRUISE_THROUGH_S * v:
            return self.t_contact_planned + distance_m / v
        if distance_m >= CRUISE_THROUGH_S * v + OVERRUN_M:
            return math.inf
        seg_b = self._segments[1]
        c0 = self.contact_point

        def gone(t: float) -> float:
            p = seg_b.reference(t).position
            return sum((a - b) * k for a, b, k in zip(p, c0, self.direction))

        lo, hi = seg_b.t_start, seg_b.t_start + seg_b.duration  # (the stopping segment moves on monotonically)
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if gone(mid) < distance_m else (lo, mid)
        return hi

    def reference(self, t: float) -> TrackingReference:
        seg_a, seg_b = self._segments
        if t < self.t_start:
            return TrackingReference(t, self.start, yaw=self.yaw)
        p0, v, t0 = self._cruise
        if t < t0:
            return seg_a.reference(t)
        if t < seg_b.t_start:
            tau = t - t0
            return TrackingReference(t, tuple(p + tau * k for p, k in zip(p0, v)), v, yaw=self.yaw)
        return seg_b.reference(t)
