"""The filters PX4 puts on what its controllers see, shared by the sensor models
(:mod:`arq_bench.physics.sensors`) and PX4's estimates (:mod:`arq_bench.physics.estimators`).

Per-sample work is plain float arithmetic.
"""

from __future__ import annotations

import math


class RateLowPass:
    """Second-order Butterworth low-pass on three rates (PX4's ``LowPassFilter2p``, direct form II).

    Parameters
    ----------
    sample_hz
        Rate at which :meth:`apply` is called.
    cutoff_hz
        The -3 dB frequency.
    """

    def __init__(self, sample_hz: float, cutoff_hz: float):
        fr = sample_hz / cutoff_hz
        ohm = math.tan(math.pi / fr)
        c = 1.0 + 2.0 * math.cos(math.pi / 4.0) * ohm + ohm * ohm
        self.b0 = ohm * ohm / c
        self.b1 = 2.0 * self.b0
        self.b2 = self.b0
        self.a1 = 2.0 * (ohm * ohm - 1.0) / c
        self.a2 = (1.0 - 2.0 * math.cos(math.pi / 4.0) * ohm + ohm * ohm) / c
        self._d1 = self._d2 = None  # the filter's delay elements, three axes each

    def apply(self, x):
        """Filter one sample of three rates; the first sample sets the filter at rest on it."""
        b0, b1, b2, a1, a2 = self.b0, self.b1, self.b2, self.a1, self.a2
        x0, x1, x2 = x
        if self._d1 is None:  # (PX4 resets the filter to the first value: no start-up transient)
            k = 1.0 / (1.0 + a1 + a2)
            self._d1 = self._d2 = (x0 * k, x1 * k, x2 * k)
        (p0, p1, p2), (q0, q1, q2) = self._d1, self._d2
        n0, n1, n2 = x0 - p0 * a1 - q0 * a2, x1 - p1 * a1 - q1 * a2, x2 - p2 * a1 - q2 * a2
        self._d2, self._d1 = self._d1, (n0, n1, n2)
        return (n0 * b0 + p0 * b1 + q0 * b2, n1 * b0 + p1 * b1 + q1 * b2, n2 * b0 + p2 * b1 + q2 * b2)
