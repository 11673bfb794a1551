"""The multi-rate schedule: which periodic task runs at which physics step, in one place.

Every rate of the bench is an integer divisor of the physics rate, so each task runs every
``period`` physics steps, at step 0 and every period after; a rate that does not divide the
physics rate is refused rather than rounded. Within one physics step the tasks run in the
fixed order of :data:`ORDER`: sensors sample the state first, then the companion computer's
50 Hz set-point, then the inner attitude/rate loop, then the physics step itself.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import ArqError
from ..spec import PrototypeSpec

ORDER = ("imu", "hall", "mocap", "setpoint", "inner_loop")


@dataclass(frozen=True)
class Schedule:
    """Physics time step and the period of every task, in physics steps."""

    dt_s: float
    periods: dict[str, int]

    @staticmethod
    def from_spec(spec: PrototypeSpec, physics_hz: float | None = None) -> Schedule:
        physics_hz = physics_hz or spec.rates.physics_hz
        rates = {
            "imu": spec.imu.rate_hz,
            "hall": spec.hall.rate_hz,
            "mocap": spec.odometry.mocap_rate_hz,
            "setpoint": spec.rates.setpoint_hz,
            "inner_loop": spec.rates.inner_loop_hz,
        }
        periods = {}
        for task, hz in rates.items():
            ratio = physics_hz / hz
            if hz > physics_hz or abs(ratio - round(ratio)) > 1e-9:
                raise ArqError(f"rates: {task} at {hz:g} Hz does not divide the physics rate of {physics_hz:g} Hz")
            periods[task] = int(round(ratio))
        return Schedule(1.0 / physics_hz, periods)

    def due(self, step: int) -> tuple[str, ...]:
        """The tasks that run at physics step ``step``, in their order."""
        return tuple(t for t in ORDER if step % self.periods[t] == 0)

    def rate_hz(self, task: str) -> float:
        return 1.0 / (self.dt_s * self.periods[task])
