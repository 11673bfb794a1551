"""The Hall channels' tare: each channel zeroed in the hover before the mission, as a real robot
tares its sensors at arming.

The choice, stated:

* **window**: the last ``detection.tare_samples`` samples (40, 0.2 s at 200 Hz) sampled before
  the mission starts (``until_s``: when the mission leaves its hover; the rig says when). A trial
  that starts at the mission (a warm-started approach, which takes the hover and the run-up as
  flown; the drop) is tared on samples of its chain at rest taken before the trial, as the hover
  it takes as flown would have given them (:meth:`arq_bench.physics.hall.HallChain.rest_readings`);
* **zero**: the mean of each channel's counts over the window, less the bench calibration's rest
  count, rounded to a whole count (:func:`arq_bench.parts.hall.tare_shift`): the ADC's own
  resolution. Rounding keeps the tared counts on the calibration's staircase and leaves a chain
  that reads its bench rest count in hover exactly as it did (the mean of counts dithered by the
  motors' ripple sits up to half a count below the ripple's centre: that bias is rounded away);
* **detection**: d is measured from the tared zero through the calibration,
  ``d = calibration.to_d(count - shift)``. Until the tare is taken the detector is not fed: the
  robot is arming, no mission flies;
* a channel with no readable sample in the window (lost, not a number) is not tared (shift 0):
  the detector's own checks judge it as before.

What the tare removes: any constant offset (the sensor's quiescent spread, the field at rest
times a sensitivity other than the bench's, a supply or reference drift, an ``offset`` fault
present from the start), in whole counts. What it cannot: the ripple, the noise, the count's step
over the stroke, a saturated output; the spec check judges what remains
(:mod:`arq_bench.parts.hall`).
"""

from __future__ import annotations

import math
from collections import deque

from ..parts.hall import tare_shift


class HallTare:
    """Collects each channel's counts before ``until_s`` and, once asked, zeroes them.

    Parameters
    ----------
    channels
        Number of Hall channels.
    samples
        The window: this many of the last samples before ``until_s`` (``detection.tare_samples``).
    until_s
        When the mission starts (s, trial time): samples sampled before it are the hover's.
    rest_count
        The bench calibration's rest count (d = 0).
    """

    def __init__(self, channels: int, samples: int, until_s: float, rest_count: float):
        if samples < 1:
            raise ValueError(f"tare: samples = {samples!r} must be at least 1")
        self.until_s = float(until_s)
        self.rest_count = float(rest_count)
        self._window: deque = deque(maxlen=int(samples))
        self._channels = int(channels)
        self.taken = False
        self.shift: tuple[int, ...] = (0,) * self._channels
        """Counts subtracted from each channel (0 until taken)."""
        self.mean_counts: tuple[float, ...] = (math.nan,) * self._channels
        """Each channel's mean count over the window (NaN: no readable sample)."""

    def add(self, counts) -> None:
        """One sample's counts (None or NaN where a channel was not read)."""
        self._window.append(tuple(counts))

    def take(self) -> tuple[int, ...]:
        """Zero every channel on its window's mean (:func:`~arq_bench.parts.hall.tare_shift`)."""
        shift, means = [], []
        for i in range(self._channels):
            good = [s[i] for s in self._window if s[i] is not None and s[i] == s[i]]
            mean = sum(good) / len(good) if good else math.nan
            means.append(mean)
            shift.append(tare_shift(mean, self.rest_count) if good else 0)
        self.shift, self.mean_counts, self.taken = tuple(shift), tuple(means), True
        return self.shift

    @property
    def window_samples(self) -> int:
        """How many samples the window holds now."""
        return len(self._window)
