"""The IMU-based baseline detector the paper argues against, behind the Hall detector's interface.

This module owns a threshold detector on the accelerometer, as in the IMU-based collision
literature the paper cites (Dicker, Chui & Nguyen-Tuong 2017/2018: a collision is declared when
the horizontal acceleration departs from its recent value by more than a threshold): each
sample's horizontal specific force (body x, y) is compared with the mean over the preceding
window (``detection.imu_window_s``); a jump larger than ``detection.imu_threshold_m_s2`` raises
the flag on that very sample. The collision pushes the vehicle away from the obstacle, so the
direction reported is that of minus the jump, Ψ = atan2(-Δa_y, -Δa_x). The accelerometer says
nothing about arm compression, so the intensity reported is the fixed
``detection.imu_intensity`` (the supervisor backs off that far). A non-finite sample is
dropped and reported; it never enters the window.
"""

from __future__ import annotations

import math
from collections import deque

from .messages import CollisionEvent, DetectorStatus, ImuSample


class ImuCollisionDetector:
    """Acceleration-jump threshold over a short window.

    Parameters
    ----------
    threshold_m_s2
        Jump of horizontal specific force that declares a collision.
    window_samples
        Length of the reference window, in samples (window seconds x IMU rate).
    intensity
        Intensity reported with the event (the recovery distance, m).
    """

    source = "imu"

    def __init__(self, threshold_m_s2: float, window_samples: int, intensity: float) -> None:
        if window_samples < 1:
            raise ValueError("the window needs at least one sample")
        self.threshold = float(threshold_m_s2)
        self.window_samples = int(window_samples)
        self.intensity = float(intensity)
        self.reset()

    @classmethod
    def from_params(cls, params, imu_rate_hz: float) -> ImuCollisionDetector:
        """Build from onboard parameters and the IMU rate (``spec.imu.rate_hz``)."""
        det = params.detection
        n = max(1, round(det.imu_window_s * imu_rate_hz))
        return cls(det.imu_threshold_m_s2, n, det.imu_intensity)

    def reset(self) -> None:
        """Clear the window and lower the flag."""
        self._window: deque[tuple[float, float]] = deque(maxlen=self.window_samples)
        self._sum_x = 0.0
        self._sum_y = 0.0
        self.detected = False
        self.event: CollisionEvent | None = None
        self.status = DetectorStatus(math.nan, 0.0, 0.0, False, False)

    @property
    def in_contact(self) -> bool:
        return False  # a threshold detector has no "contact, not yet decided" phase

    def update(self, sample: ImuSample) -> CollisionEvent | None:
        """Feed one IMU sample; returns the event on the sample that crosses the threshold."""
        ax, ay = sample.specific_force[0], sample.specific_force[1]
        if not (math.isfinite(ax) and math.isfinite(ay)):
            self.status = DetectorStatus(sample.t, 0.0, 0.0, False, self.detected,
                                         ((0, "non-finite accelerometer sample dropped"),))
            return None
        win = self._window
        jump = 0.0
        psi = 0.0
        event = None
        if len(win) == self.window_samples:
            jx = ax - self._sum_x / len(win)
            jy = ay - self._sum_y / len(win)
            jump = math.hypot(jx, jy)
            if jump > 0.0:
                psi = math.atan2(-jy, -jx)
                if psi <= -math.pi:
                    psi = math.pi
            if not self.detected and jump > self.threshold:
                self.detected = True
                event = CollisionEvent(sample.t, sample.t, self.intensity, psi, self.source)
                self.event = event
        if len(win) == win.maxlen:
            ox, oy = win[0]
            self._sum_x -= ox
            self._sum_y -= oy
        win.append((ax, ay))
        self._sum_x += ax
        self._sum_y += ay
        self.status = DetectorStatus(sample.t, jump, psi, False, self.detected)
        return event
