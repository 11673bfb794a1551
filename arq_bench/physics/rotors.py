"""Rotors: from the normalized motor command to thrust and drag torque, with motor lag.

Command. Each rotor takes ``u`` in [0, 1], the normalized output of the mixer, where 1 is the
PWM cap (``rotors.pwm_cap_fraction`` of the maximum thrust; for the paper ARQ its thrust-to-weight
2). The ESC and
motor are modelled with PX4's linear thrust model (THR_MDL_FAC = 1): the commanded speed is
``omega_cmd = omega_cap * sqrt(u)``, so the steady thrust is ``u * T_cap``.

Motor lag. The speed follows the command with a first-order lag of time constant ``tau``,
integrated exactly over each step: ``omega += (omega_cmd - omega) * (1 - exp(-dt / tau))``.

Thrust and torque. ``T = k_f omega^2`` with ``k_f`` the rotor's thrust coefficient, or
``T_max / omega_max^2`` from a datasheet's maximum thrust (``arq_bench/parts/rotor.py``): the
motors are a property of the prototype, not of whatever it carries. The drag torque on the body
is ``-spin * c_f * T`` about the rotor axis: a propeller turning counter-clockwise seen from
above (spin +1) pushes the body clockwise.

Electric motors (``fidelity.motor_electrical``, :class:`ElectricRotors`). In place of the
first-order lag, each rotor is a DC machine (brushless motor and ESC: back-EMF and torque constant
``K = 60 / (2 pi KV)``, winding resistance ``R``) turning its propeller (inertia ``J``, drag torque
``c_f k_f omega^2``) from a battery of open-circuit voltage ``V_oc`` and internal resistance
``R_b``: ``J omega' = K i - c_f k_f omega^2`` with ``i = (d V_bus - K omega) / R`` and
``V_bus = V_oc - R_b sum(d_i i_i)``. The ESC's duty ``d`` is the one that holds the speed the
command asks for (the same linear thrust model) at the bus voltage of all four rotors at the cap,
so that the cap is the PWM cap's thrust when all four are there; the command 1 is that
duty, the PWM cap. An ESC with active braking lets the current reverse (it brakes a rotor it
slows); without, ``i >= 0`` and a rotor slows under its propeller's drag alone. Near hover the
linearised time constant is ``J / (2 c_f k_f omega + K^2 / R)`` (about the first-order model's).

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
        d = spec.rotor_design
        return RotorModel(d.thrust_coefficient_n_s2_rad2, r.torque_to_thrust_m, r.motor_time_constant_s,
                          d.max_speed_rad_s, d.cap_speed_rad_s, tuple(r.spin))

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
        # (The step's constants, flat: the rotors' own positions and spins.)
        self._own = tuple(c for xy in self._positions for c in xy) + tuple(model.spin)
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
        self.wrench = self._own_wrench()

    def _own_wrench(self) -> tuple[float, float, float, float]:
        """:meth:`net_wrench` at the rotors' own positions (the step's: its constants unpacked once)."""
        k = self._k_f
        w0, w1, w2, w3 = self.omega
        f0, f1, f2, f3 = k * w0 * w0, k * w1 * w1, k * w2 * w2, k * w3 * w3
        x0, y0, x1, y1, x2, y2, x3, y3, s0, s1, s2, s3 = self._own
        return (0.0 + f0 + f1 + f2 + f3, 0.0 + y0 * f0 + y1 * f1 + y2 * f2 + y3 * f3,
                0.0 - x0 * f0 - x1 * f1 - x2 * f2 - x3 * f3,
                (0.0 - s0 * f0 - s1 * f1 - s2 * f2 - s3 * f3) * self._c_f)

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


@dataclass(frozen=True)
class ElectricMotor:
    """The constants of the electric motor model (see the module docstring), from the spec."""

    k_e: float  # V s/rad = N m/A
    resistance_ohm: float
    inertia_kg_m2: float
    c_q: float  # N m per (rad/s)^2: the propeller's drag torque
    v_open_v: float
    r_battery_ohm: float
    v_cap_v: float  # bus voltage with all four rotors at the cap, steady
    braking: bool

    @staticmethod
    def from_spec(spec: PrototypeSpec, model: RotorModel) -> ElectricMotor:
        r = spec.rotors
        k_e = 60.0 / (2.0 * math.pi * r.motor_kv_rpm_per_v)
        c_q = model.c_f * model.k_f
        motor = ElectricMotor(k_e, r.motor_resistance_ohm, r.rotor_inertia_kg_m2, c_q, r.battery_voltage_v,
                              r.battery_resistance_ohm, r.battery_voltage_v, r.esc_active_braking)
        v_cap = motor.cap_bus_voltage(model.omega_cap, len(model.spin))
        return ElectricMotor(k_e, r.motor_resistance_ohm, r.rotor_inertia_kg_m2, c_q, r.battery_voltage_v,
                             r.battery_resistance_ohm, v_cap, r.esc_active_braking)

    def current_a(self, omega: float) -> float:
        """The winding current that holds ``omega`` against the propeller, steady."""
        return self.c_q * omega * omega / self.k_e

    def motor_voltage_v(self, omega: float) -> float:
        """The voltage across the motor that holds ``omega``, steady."""
        return self.k_e * omega + self.resistance_ohm * self.current_a(omega)

    def cap_bus_voltage(self, omega_cap: float, n: int) -> float:
        """The bus voltage with ``n`` rotors held at ``omega_cap``: the root of
        ``V^2 - V_oc V + n R_b V_m i = 0`` near ``V_oc`` (the battery delivers ``n d i``, ``d = V_m / V``);
        NaN when the battery cannot hold them there."""
        vm, i = self.motor_voltage_v(omega_cap), self.current_a(omega_cap)
        disc = self.v_open_v ** 2 - 4.0 * n * self.r_battery_ohm * vm * i
        return 0.5 * (self.v_open_v + math.sqrt(disc)) if disc >= 0.0 else math.nan

    def duty(self, omega: float) -> float:
        """The ESC duty that holds ``omega`` at the cap's bus voltage."""
        return self.motor_voltage_v(omega) / self.v_cap_v

    def time_constant_s(self, omega: float) -> float:
        """The linearised time constant of the speed at ``omega`` (fixed duty and bus voltage)."""
        return self.inertia_kg_m2 / (2.0 * self.c_q * omega + self.k_e * self.k_e / self.resistance_ohm)


class ElectricRotors(Rotors):
    """The four rotors as DC motors on one sagging battery (``fidelity.motor_electrical``).

    Written out for the four rotors (it runs at every physics step): the back-EMF's damping is
    taken implicitly (``omega' = (w + h (K v / R - c_q w^2)) / (1 + h K^2 / R)``, ``h = dt / J``:
    the electrical pole is stiff at a propeller's small inertia); a rotor whose current would
    reverse without a braking ESC coasts explicitly under its propeller's drag."""

    def __init__(self, model: RotorModel, motor: ElectricMotor, dt: float, initial_thrust_n: float = 0.0,
                 positions_xy: tuple[tuple[float, float], ...] | None = None):
        super().__init__(model, dt, initial_thrust_n, positions_xy)
        self.motor = motor
        k, r = motor.k_e, motor.resistance_ohm
        self._h = h = dt / motor.inertia_kg_m2
        self._gain = h * k / r  # per volt applied
        self._drag = h * motor.c_q
        self._implicit = 1.0 / (1.0 + h * k * k / r)
        # The duty for a command u: (K w + R c_q w^2 / K) / V_cap with w = w_cap sqrt(u).
        cap, v = model.omega_cap, motor.v_cap_v
        self._duty_a, self._duty_b = k * cap / v, r * motor.c_q * cap * cap / (k * v)
        w0 = self.omega[0]
        self._duty = [motor.duty(w0) if w0 > 0.0 else 0.0] * 4
        # The bus at the start: the battery's current for four rotors held at w0 at that duty.
        self.bus_v = motor.v_open_v - motor.r_battery_ohm * 4 * self._duty[0] * motor.current_a(w0)
        self.currents = [motor.current_a(w0)] * 4

    def command(self, u) -> None:
        """Set the duties for normalized commands (clipped to [0, 1], NaN treated as 0; 1 = the PWM cap)."""
        a, b, sqrt = self._duty_a, self._duty_b, math.sqrt
        u0, u1, u2, u3 = u
        u0 = (1.0 if u0 > 1.0 else u0) if u0 > 0.0 else 0.0  # (min(1.0, u): u > 0.0 is a number)
        u1 = (1.0 if u1 > 1.0 else u1) if u1 > 0.0 else 0.0
        u2 = (1.0 if u2 > 1.0 else u2) if u2 > 0.0 else 0.0
        u3 = (1.0 if u3 > 1.0 else u3) if u3 > 0.0 else 0.0
        self._duty = [a * sqrt(u0) + b * u0, a * sqrt(u1) + b * u1, a * sqrt(u2) + b * u2, a * sqrt(u3) + b * u3]

    def _rotor(self, w: float, v: float) -> tuple[float, float]:
        """One rotor's next speed and its winding current at the applied voltage ``v``."""
        m = self.motor
        k, r = m.k_e, m.resistance_ohm
        if v - k * w >= 0.0 or m.braking:
            w = (w + self._gain * v - self._drag * w * w) * self._implicit
            return (w if w > 0.0 else 0.0), (v - k * w) / r
        return w - self._drag * w * w, 0.0

    def step(self) -> None:
        # :meth:`_rotor` written out for the four rotors, in its operations (the physics rate).
        v_bus = self.bus_v
        m = self.motor
        k, r, braking = m.k_e, m.resistance_ohm, m.braking
        gain, drag, implicit = self._gain, self._drag, self._implicit
        d0, d1, d2, d3 = self._duty
        w0, w1, w2, w3 = self.omega
        v = d0 * v_bus
        if v - k * w0 >= 0.0 or braking:
            w0 = (w0 + gain * v - drag * w0 * w0) * implicit
            i0 = (v - k * w0) / r
            if not w0 > 0.0:
                w0 = 0.0
        else:
            w0, i0 = w0 - drag * w0 * w0, 0.0
        v = d1 * v_bus
        if v - k * w1 >= 0.0 or braking:
            w1 = (w1 + gain * v - drag * w1 * w1) * implicit
            i1 = (v - k * w1) / r
            if not w1 > 0.0:
                w1 = 0.0
        else:
            w1, i1 = w1 - drag * w1 * w1, 0.0
        v = d2 * v_bus
        if v - k * w2 >= 0.0 or braking:
            w2 = (w2 + gain * v - drag * w2 * w2) * implicit
            i2 = (v - k * w2) / r
            if not w2 > 0.0:
                w2 = 0.0
        else:
            w2, i2 = w2 - drag * w2 * w2, 0.0
        v = d3 * v_bus
        if v - k * w3 >= 0.0 or braking:
            w3 = (w3 + gain * v - drag * w3 * w3) * implicit
            i3 = (v - k * w3) / r
            if not w3 > 0.0:
                w3 = 0.0
        else:
            w3, i3 = w3 - drag * w3 * w3, 0.0
        self.omega = [w0, w1, w2, w3]
        self.currents = [i0, i1, i2, i3]
        self.bus_v = m.v_open_v - m.r_battery_ohm * (d0 * i0 + d1 * i1 + d2 * i2 + d3 * i3)
        # (:meth:`_own_wrench`, on the speeds at hand)
        kf = self._k_f
        f0, f1, f2, f3 = kf * w0 * w0, kf * w1 * w1, kf * w2 * w2, kf * w3 * w3
        x0, y0, x1, y1, x2, y2, x3, y3, s0, s1, s2, s3 = self._own
        self.wrench = (0.0 + f0 + f1 + f2 + f3, 0.0 + y0 * f0 + y1 * f1 + y2 * f2 + y3 * f3,
                       0.0 - x0 * f0 - x1 * f1 - x2 * f2 - x3 * f3,
                       (0.0 - s0 * f0 - s1 * f1 - s2 * f2 - s3 * f3) * self._c_f)
