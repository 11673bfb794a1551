"""Rotors: from the normalized motor command to thrust and drag torque, with motor lag.

Command. Each rotor takes ``u`` in [0, 1], the normalized output of the mixer, where 1 is the
PWM cap the experiments used (thrust-to-weight 2 for the paper's 1.419 kg robot). The ESC and
motor are modelled with PX4's linear thrust model (THR_MDL_FAC = 1): the commanded speed is
``omega_cmd = omega_cap * sqrt(u)``, so the steady thrust is ``u * T_cap``.

Motor lag. The speed follows the command with a first-order lag of time constant ``tau``,
integrated exactly over each step: ``omega += (omega_cmd - omega) * (1 - exp(-dt / tau))``.

Thrust and torque. ``T = k_f omega^2`` with ``k_f = T_max / omega_max^2``, where ``T_max`` is a
quarter of the paper's maximum thrust-to-weight 4.58 times the weight of the paper's robot: the
motors are a property of the prototype, not of whatever it carries. The drag torque on the body
is ``-spin * c_f * T`` about the rotor axis: a propeller turning counter-clockwise seen from
above (spin +1) pushes the body clockwise.

Per-step work is plain float arithmetic on four rotors; this module knows nothing of PyBullet.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..spec import PrototypeSpec


@dataclass(frozen=True)
class RotorModel:
    """The constants of the four rotors, derived once from the spec."""

    k_f: float  # N / (rad/s)^2
    c_f: float  # m: drag torque per newton of thrust
    tau_s: float
    omega_max: float  # rad/s at full throttle
    omega_cap: float  # rad/s at the PWM cap
    spin: tuple[float, ...]

    @staticmethod
    def from_spec(spec: PrototypeSpec) -> RotorModel:
        r = spec.rotors
        t_max, t_cap = spec.rotor_thrust_limits_n
        k_f = t_max / r.max_speed_rad_s**2
        return RotorModel(k_f, r.torque_to_thrust_m, r.motor_time_constant_s, r.max_speed_rad_s,
                          math.sqrt(t_cap / k_f), tuple(r.spin))

    @property
    def thrust_cap_n(self) -> float:
        return self.k_f * self.omega_cap**2

    @property
    def thrust_max_n(self) -> float:
        return self.k_f * self.omega_max**2


class Rotors:
    """State of the four motors: speeds, and the thrust and drag torque they make."""

    def __init__(self, model: RotorModel, dt: float, initial_thrust_n: float = 0.0):
        self.model = model
        self._alpha = 1.0 - math.exp(-dt / model.tau_s)
        omega0 = math.sqrt(max(initial_thrust_n, 0.0) / model.k_f)
        self.omega = [omega0] * len(model.spin)
        self._target = list(self.omega)

    def command(self, u) -> None:
        """Set the normalized commands (clipped to [0, 1], NaN treated as 0)."""
        cap = self.model.omega_cap
        self._target = [cap * math.sqrt(min(1.0, v)) if v > 0.0 else 0.0 for v in u]

    def step(self) -> None:
        a = self._alpha
        self.omega = [w + (t - w) * a for w, t in zip(self.omega, self._target)]

    def thrusts(self) -> list[float]:
        k = self.model.k_f
        return [k * w * w for w in self.omega]

    def drag_torques(self) -> list[float]:
        """Reaction torque on the body about each rotor's axis (body z)."""
        c = self.model.c_f
        return [-s * c * t for s, t in zip(self.model.spin, self.thrusts())]

    def speed_fractions(self) -> list[float]:
        m = self.model.omega_max
        return [w / m for w in self.omega]
