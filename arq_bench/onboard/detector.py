"""Collision characterization and detection from the four Hall channels (paper, Section IV).

This module owns:

* :func:`characterize`: project each arm's compression d_i onto body x/y by its arm angle α_i,
  (d_i cos α_i, d_i sin α_i) — for arm 1 at α_1 = -θ/2 that is the paper's
  d_1x = d_1 cos(θ/2), d_1y = -d_1 sin(θ/2) — sum to (d_x, d_y), and return the intensity
  C_B = √(d_x² + d_y²) and direction Ψ_B = atan2(d_y, d_x) in (-π, π], CCW positive;
* :class:`HallCollisionDetector`: the paper's algorithm. C_max starts at 0 and the flag false;
  samples with C_B below the threshold (0.1) are ignored; above it the sample with the largest
  C_B is kept; every later sample that does not beat it counts (an equal one does not beat it:
  the paper saves the value "if the current collision magnitude is greater", so on a plateau,
  an ADC count that holds or an arm bottomed at d = 1, the maximum is its first sample), and
  N (= 5) samples after the maximum the flag rises, reporting the characterization at the
  maximum. The flag stays up until :meth:`HallCollisionDetector.reset`.

Bad samples are handled explicitly, channel by channel, and reported in the status: a NaN or
infinite value, a value outside [-tol, 1 + tol] (``detection.range_tolerance``), a channel the
transport flagged invalid, and a *stuck* channel (bit-identical for ``detection.stuck_samples``
samples while its own d is above the threshold: a resting arm legitimately reads a constant
0). An invalid channel contributes nothing to the sum for that sample; values within the
tolerance band are clipped to [0, 1]. A channel that gave a bad reading is *held out* until it
has read well for ``detection.fault_hold_samples`` samples in a row (a noisy or intermittent
channel reads in range between its bad samples, and those readings are no better), and a
maximum the detector is tracking is dropped when a channel that made it turns bad before the
flag rises: a collision is never declared on a reading its own channel disowns.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from .messages import CollisionEvent, DetectorStatus, HallSample

_new_tuple = tuple.__new__
"""A NamedTuple made from a tuple of all its fields without its ``__new__``'s Python frame (per-sample messages)."""


def characterize(d: Sequence[float], arm_angles: Sequence[float]) -> tuple[float, float]:
    """Collision intensity C_B and direction Ψ_B from the arm compressions.

    Parameters
    ----------
    d
        Compression of each arm, d_i in [0, 1].
    arm_angles
        Angle α_i of each arm in the body frame (rad), CCW from body x; the ARQ's are
        (-45°, 45°, 135°, -135°).

    Returns
    -------
    (C_B, Ψ_B)
        Intensity (≥ 0) and direction in (-π, π] (0 when C_B is 0).

    Examples
    --------
    >>> import math
    >>> from arq_bench import characterize
    >>> angles = [math.radians(a) for a in (-45, 45, 135, -135)]
    >>> c, psi = characterize([0.5, 0.5, 0.0, 0.0], angles)   # arms 1 and 2: straight ahead
    >>> round(c, 6), round(psi, 6)
    (0.707107, 0.0)
    """
    if len(d) != len(arm_angles):
        raise ValueError(f"{len(d)} compressions for {len(arm_angles)} arms")
    dx = 0.0
    dy = 0.0
    for di, a in zip(d, arm_angles, strict=True):
        dx += di * math.cos(a)
        dy += di * math.sin(a)
    return _intensity_direction(dx, dy)


def _intensity_direction(dx: float, dy: float) -> tuple[float, float]:
    c = math.sqrt(dx * dx + dy * dy)
    if c == 0.0:
        return 0.0, 0.0
    psi = math.atan2(dy, dx)
    if psi <= -math.pi:  # atan2(-0.0, -x) = -π; the paper's range is (-π, π]
        psi = math.pi
    return c, psi


class HallCollisionDetector:
    """The paper's maximum-tracking detector on 200 Hz Hall samples.

    Parameters
    ----------
    arm_angles
        Arm angles (rad), body frame.
    threshold
        C_B below it is ignored (``detection.threshold``, 0.1 in the paper).
    samples_after_max
        N: the flag rises N samples after the maximum (``detection.samples_after_max``, 5).
    range_tolerance
        d in [-tol, 1 + tol] is clipped to [0, 1]; outside, the channel is invalid.
    stuck_samples
        Bit-identical readings above the threshold for this many samples mark a stuck channel.
    fault_hold_samples
        A channel that gave a bad reading stays out of the sum until it has read well for this
        many samples.
    """

    source = "hall"

    def __init__(
        self,
        arm_angles: Sequence[float],
        threshold: float,
        samples_after_max: int,
        range_tolerance: float = 0.05,
        stuck_samples: int = 100,
        fault_hold_samples: int = 100,
    ) -> None:
        self.cos = tuple(math.cos(a) for a in arm_angles)
        self.sin = tuple(math.sin(a) for a in arm_angles)
        self.n_arms = len(self.cos)
        self.threshold = float(threshold)
        self.samples_after_max = int(samples_after_max)
        self.tol = float(range_tolerance)
        if not 0.0 <= self.tol < 1.0:  # (as the spec bounds it; the range test also refuses NaN and inf)
            raise ValueError(f"detector: range_tolerance = {range_tolerance!r} is outside [0, 1)")
        self.stuck_samples = int(stuck_samples)
        self.fault_hold_samples = int(fault_hold_samples)
        self._last_raw = [math.nan] * self.n_arms
        self._same_count = [0] * self.n_arms
        self._held = [0] * self.n_arms  # samples a channel stays held out for
        self._why = [""] * self.n_arms  # its last bad reading
        self.reset()

    @classmethod
    def from_params(cls, params) -> HallCollisionDetector:
        """Build from :class:`~arq_bench.onboard.params.OnboardParams`."""
        det = params.detection
        return cls(params.arm_angles_rad, det.threshold, det.samples_after_max,
                   det.range_tolerance, det.stuck_samples, det.fault_hold_samples)

    def reset(self) -> None:
        """Back to C_max = 0, flag false (the stuck-channel watch carries on)."""
        self.c_max = 0.0
        self.psi_at_max = 0.0
        self.t_at_max = math.nan
        self.count_after_max = 0
        self._max_channels = 0  # bit i: channel i made the maximum
        self.detected = False
        self.event: CollisionEvent | None = None
        self.status = DetectorStatus(math.nan, 0.0, 0.0, False, False)

    @property
    def in_contact(self) -> bool:
        """A maximum above the threshold is being tracked and the flag is not up yet."""
        return self.c_max > 0.0 and not self.detected

    def update(self, sample: HallSample) -> CollisionEvent | None:
        """Feed one Hall sample.

        Parameters
        ----------
        sample
            The four compressions and transport validity flags.

        Returns
        -------
        CollisionEvent or None
            The event on the sample where the flag rises, else None. :attr:`status` always
            holds the sample's C_B, Ψ_B and the invalid channels with their reasons.
        """
        dx = 0.0
        dy = 0.0
        invalid: list[tuple[int, str]] = []
        # The per-channel loop runs at 200 Hz: everything it reads is bound to a local first.
        thr, stuck, isfinite = self.threshold, self.stuck_samples, math.isfinite
        lo, hi = -self.tol, 1.0 + self.tol
        last, same, cos, sin, held = self._last_raw, self._same_count, self.cos, self.sin, self._held
        d, valid = sample.d, sample.valid
        made = 0  # the channels that push in this sample (bit i)
        turned_bad = 0  # the channels that read badly in this sample
        for i in range(self.n_arms):
            raw = d[i]
            # The common case first: one range test also refuses NaN and infinities (the reasons
            # are told apart below, in the order they are checked: transport, NaN, range).
            if valid[i] and lo <= raw <= hi:
                n_same = same[i] + 1 if raw > thr and raw == last[i] else 1
                same[i] = n_same
                last[i] = raw
                if n_same < stuck:
                    if held[i]:  # read well, but lately badly: not trusted yet
                        held[i] -= 1
                        invalid.append((i, f"held out after a bad reading ({self._why[i]})"))
                        continue
                    # A good reading: clipped to [0, 1] and summed.
                    di = 0.0 if raw < 0.0 else (1.0 if raw > 1.0 else raw)
                    if di > 0.0:
                        made |= 1 << i
                    dx += di * cos[i]
                    dy += di * sin[i]
                    continue
                why = f"stuck at {raw:.3g}"
            elif not valid[i]:
                why = "flagged invalid by the transport"
            elif not isfinite(raw):
                why = "not a number"
            else:
                why = f"out of range ({raw:.3g})"
            invalid.append((i, why))
            held[i] = self.fault_hold_samples
            self._why[i] = why
            turned_bad |= 1 << i
        c, psi = _intensity_direction(dx, dy)
        event = None
        if turned_bad & self._max_channels and not self.detected:
            # A channel that made the maximum disowns it: not a collision to declare.
            self.c_max, self.count_after_max, self._max_channels = 0.0, 0, 0
        if not self.detected:
            c_max = self.c_max
            if c > thr and c > c_max:
                self.c_max = c
                self.psi_at_max = psi
                self.t_at_max = sample.t
                self.count_after_max = 0
                self._max_channels = made
            elif c_max > 0.0:
                self.count_after_max += 1
                if self.count_after_max >= self.samples_after_max:
                    self.detected = True
                    event = CollisionEvent(sample.t, self.t_at_max, self.c_max, self.psi_at_max,
                                           self.source, tuple(i for i, _ in invalid))
                    self.event = event
            # N = 0: the flag rises on the maximum itself (the first sample above threshold).
            if not self.detected and self.c_max > 0.0 and self.samples_after_max == 0:
                self.detected = True
                event = CollisionEvent(sample.t, self.t_at_max, self.c_max, self.psi_at_max,
                                       self.source, tuple(i for i, _ in invalid))
                self.event = event
        self.status = _new_tuple(DetectorStatus, (sample.t, c, psi, self.in_contact, self.detected, tuple(invalid)))
        return event
