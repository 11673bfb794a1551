"""Mission trajectories: what the experimenter commands before anything goes wrong.

As in the paper's experiments, the robot does not know the obstacle is there: the approach is
a trajectory that runs *through* the obstacle's position. It hovers at the start, accelerates
along a minimum-snap segment to the collision speed (rest to ``v``, zero acceleration at the
end), cruises at that speed for ``cruise_m``, then follows a second minimum-snap segment that
would bring it to rest ``OVERRUN_M`` further on, inside the obstacle. The paper commands a
collision speed; the run-up and the cruise (the scenario's ``conditions.run_up_m`` and
``conditions.cruise_m``) are long enough for the vehicle to meet the obstacle in steady flight
at that speed: level, and within about 1 % of it (a 1.5 m run-up and a 0.8 m cruise left the
position loop still settling: the one-arm wall trial overshot to 3.2 m/s and touched at
2.69 m/s, pitched back 15 degrees). The hover and passive-hit rigs just hold a position.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..onboard import min_snap_waypoints
from ..onboard.messages import TrackingReference

OVERRUN_M = 2.0
"""How far beyond the collision point the commanded trajectory would stop."""


@dataclass(frozen=True)
class Approach:
    """Hover, run up to ``speed``, cruise to ``contact_point``, overrun into the obstacle.

    ``start`` is where the run-up begins; the cruise is the last ``cruise_m`` before the
    contact point (at most half the way; the run-up covers the rest)."""

    start: tuple[float, float, float]
    contact_point: tuple[float, float, float]
    direction: tuple[float, float, float]
    speed: float
    yaw: float
    cruise_m: float
    t_start: float = 0.5

    def __post_init__(self):
        d = self.direction
        total = sum((c - s) ** 2 for c, s in zip(self.contact_point, self.start)) ** 0.5
        cruise = min(self.cruise_m, 0.5 * total)
        run_up = total - cruise
        cruise_start = tuple(p - cruise * k for p, k in zip(self.contact_point, d))
        # A rest-to-speed min-snap segment averages about half the end speed.
        t_a = 2.0 * run_up / self.speed
        t_c = cruise / self.speed
        t_b = 2.0 * OVERRUN_M / self.speed
        v = tuple(self.speed * c for c in d)
        end = tuple(p + OVERRUN_M * c for p, c in zip(self.contact_point, d))
        seg_a = min_snap_waypoints([self.start, cruise_start], [t_a], v0=0.0, a0=0.0, v_end=v,
                                   a_end=0.0, t_start=self.t_start, yaw=self.yaw)
        seg_b = min_snap_waypoints([self.contact_point, end], [t_b], v0=v, a0=0.0, v_end=0.0,
                                   a_end=0.0, t_start=self.t_start + t_a + t_c, yaw=self.yaw)
        object.__setattr__(self, "_segments", (seg_a, seg_b))
        object.__setattr__(self, "_cruise", (cruise_start, v, self.t_start + t_a))
        object.__setattr__(self, "t_contact_planned", self.t_start + t_a + t_c)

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
