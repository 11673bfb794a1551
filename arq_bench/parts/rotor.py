"""A rotor as a designed part: its thrust limits from its motor, propeller and battery.

A rotor's static thrust is ``T = k_T omega^2`` (momentum theory for a fixed-pitch propeller in
hover: ``k_T`` [N/(rad/s)^2] is the propeller's, measured on a thrust stand or taken from its
maker's table). Its maximum is the thrust at the loaded top speed ``omega_max`` its motor reaches
on the pack at full throttle, which cannot exceed the no-load speed the pack allows,
``KV V_battery 2 pi / 60`` (the back-EMF alone equals the pack's voltage there; under load the
winding and the pack drop some of it). A spec gives either ``k_T`` or a datasheet's maximum thrust
in newtons at that speed, never both: each gives the other (``k_T = T_max / omega_max^2``).

The PWM cap is a setting of the flight controller, not of the rotor: the share of the maximum thrust
its output limit lets each rotor make (``rotors.pwm_cap_fraction``). With PX4's linear thrust
model (THR_MDL_FAC = 1) the output is proportional to thrust, so a cap on the output is a cap on
this share: it keeps its meaning when the motors change, where a cap in newtons would not.

Pure arithmetic on the rotor's own figures; nothing here reads a reference figure of the robot it
flies on (its weight, its measured thrust-to-weight).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

RAD_S_PER_RPM = 2.0 * math.pi / 60.0
"""One revolution per minute in rad/s."""


def no_load_speed_rad_s(kv_rpm_per_v: float, battery_voltage_v: float) -> float:
    """The speed at which the motor's back-EMF equals the pack's voltage: ``KV V 2 pi / 60``.

    Parameters
    ----------
    kv_rpm_per_v
        The motor's speed constant, rpm/V.
    battery_voltage_v
        The pack's open-circuit voltage, V.

    Returns
    -------
    float
        rad/s; no propeller on any real pack turns faster.

    Examples
    --------
    >>> round(no_load_speed_rad_s(700.0, 14.8), 1)
    1084.9
    """
    return kv_rpm_per_v * battery_voltage_v * RAD_S_PER_RPM


@dataclass(frozen=True)
class RotorDesign:
    """The design figures of one rotor, from its own parts and the flight controller's cap."""

    thrust_coefficient_n_s2_rad2: float
    """``k_T``: thrust per (rad/s)^2, N s^2/rad^2."""
    max_speed_rad_s: float
    """The loaded top speed at full throttle."""
    max_thrust_n: float
    """``k_T omega_max^2`` (or the datasheet's thrust there)."""
    pwm_cap_fraction: float
    """The flight controller's cap, a share of :attr:`max_thrust_n`."""

    @property
    def cap_thrust_n(self) -> float:
        """The thrust of one rotor at the PWM cap: ``pwm_cap_fraction x max_thrust_n``."""
        return self.pwm_cap_fraction * self.max_thrust_n

    @property
    def cap_speed_rad_s(self) -> float:
        """The speed at the PWM cap: ``sqrt(T_cap / k_T)``."""
        return math.sqrt(self.cap_thrust_n / self.thrust_coefficient_n_s2_rad2)

    @staticmethod
    def of(max_speed_rad_s: float, pwm_cap_fraction: float, thrust_coefficient_n_s2_rad2: float | None = None,
           max_thrust_n: float | None = None) -> RotorDesign:
        """The rotor from its top speed, its cap and exactly one of ``k_T`` and the maximum thrust.

        Parameters
        ----------
        max_speed_rad_s
            Loaded top speed, rad/s.
        pwm_cap_fraction
            The flight controller's cap, a share of the maximum thrust (0 to 1].
        thrust_coefficient_n_s2_rad2
            ``k_T``, N s^2/rad^2; the maximum thrust is ``k_T omega_max^2``.
        max_thrust_n
            A datasheet's (or thrust stand's) thrust at ``omega_max``, N; ``k_T`` is
            ``T_max / omega_max^2``.

        Raises
        ------
        ValueError
            Both or neither of ``thrust_coefficient_n_s2_rad2`` and ``max_thrust_n`` given.

        Examples
        --------
        >>> a = RotorDesign.of(2400.0, 0.5, thrust_coefficient_n_s2_rad2=2.5e-6)
        >>> b = RotorDesign.of(2400.0, 0.5, max_thrust_n=a.max_thrust_n)
        >>> round(a.max_thrust_n, 3), round(b.thrust_coefficient_n_s2_rad2 * 1e6, 6), round(b.cap_thrust_n, 3)
        (14.4, 2.5, 7.2)
        """
        if (thrust_coefficient_n_s2_rad2 is None) == (max_thrust_n is None):
            raise ValueError("give exactly one of the thrust coefficient and the maximum thrust")
        if thrust_coefficient_n_s2_rad2 is not None:
            k_t = thrust_coefficient_n_s2_rad2
            t_max = k_t * max_speed_rad_s ** 2
        else:
            t_max = max_thrust_n
            k_t = t_max / max_speed_rad_s ** 2
        return RotorDesign(k_t, max_speed_rad_s, t_max, pwm_cap_fraction)


def thrust_to_weight(thrust_per_rotor_n: float, rotor_count: int, mass_kg: float, gravity_m_s2: float) -> float:
    """``n T / (m g)``: what the rotors lift over the weight of a body of ``mass_kg``.

    Examples
    --------
    >>> thrust_to_weight(5.0, 4, 1.0, 10.0)
    2.0
    """
    return rotor_count * thrust_per_rotor_n / (mass_kg * gravity_m_s2)
