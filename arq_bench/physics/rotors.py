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
    """State of the four motors: speeds, and the thrust and drag torque they make.

    ``positions_xy``: where each rotor's thrust acts, (x, y) in the frame the net wrench is
    wanted in (default: all at the origin). After every :meth:`step`, :attr:`wrench` holds
    :meth:`net_wrench` there. The step loop runs :meth:`command` at the inner-loop rate and
    :meth:`step` at every physics step, so they are written out for the four rotors the spec
    fixes (``geometry.arm_angles_deg`` has four entries).
    """

    def __init__(self, model: RotorModel, dt: float, initial_thrust_n: float = 0.0,
                 positions_xy: tuple[tuple[float, float], ...] | None = None):
        if len(model.spin) != 4 or (positions_xy is not None and len(positions_xy) != 4):
            raise ValueError("rotors: a quadrotor has four rotors")
        self.model = model
        self._alpha = 1.0 - math.exp(-dt / model.tau_s)
        self._k_f, self._c_f = model.k_f, model.c_f
        self._positions = tuple(positions_xy or ((0.0, 0.0),) * 4)
        omega0 = math.sqrt(max(initial_thrust_n, 0.0) / model.k_f)
        self.omega = [omega0] * 4
        self._target = list(self.omega)
        self.wrench = self.net_wrench(self._positions)

    def command(self, u) -> None:
        """Set the normalized commands (clipped to [0, 1], NaN treated as 0)."""
        cap, sqrt = self.model.omega_cap, math.sqrt
        u0, u1, u2, u3 = u
        self._target = [cap * sqrt(min(1.0, u0)) if u0 > 0.0 else 0.0, cap * sqrt(min(1.0, u1)) if u1 > 0.0 else 0.0,
                        cap * sqrt(min(1.0, u2)) if u2 > 0.0 else 0.0, cap * sqrt(min(1.0, u3)) if u3 > 0.0 else 0.0]

    def step(self) -> None:
        a = self._alpha
        w0, w1, w2, w3 = self.omega
        t0, t1, t2, t3 = self._target
        self.omega = [w0 + (t0 - w0) * a, w1 + (t1 - w1) * a, w2 + (t2 - w2) * a, w3 + (t3 - w3) * a]
        self.wrench = self.net_wrench(self._positions)

    def net_wrench(self, positions_xy) -> tuple[float, float, float, float]:
        """The four rotors' net wrench at the present speeds with their thrusts at
        ``positions_xy``: total thrust, the thrusts' moments about x and y, the drag torque about z.

        (Summed from 0.0 in rotor order, as a loop would: the same bits, the sign of a zero included.)"""
        k = self._k_f
        w0, w1, w2, w3 = self.omega
        f0, f1, f2, f3 = k * w0 * w0, k * w1 * w1, k * w2 * w2, k * w3 * w3
        (x0, y0), (x1, y1), (x2, y2), (x3, y3) = positions_xy
        s0, s1, s2, s3 = self.model.spin
        return (0.0 + f0 + f1 + f2 + f3, 0.0 + y0 * f0 + y1 * f1 + y2 * f2 + y3 * f3,
                0.0 - x0 * f0 - x1 * f1 - x2 * f2 - x3 * f3,
                (0.0 - s0 * f0 - s1 * f1 - s2 * f2 - s3 * f3) * self._c_f)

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
