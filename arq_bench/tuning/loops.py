"""Linearized models of the flight path's loops, per axis, as python-control transfer functions.

The path is SPEC.md §2's: the companion's Lee controller (position PD, ``control.k_x``, ``k_v``)
sends thrust and attitude at ``rates.setpoint_hz``; PX4's attitude P loop
(``control.attitude_p``) and rate PID (``rate_p``, ``rate_i``, ``rate_d``; normalized torque)
run at ``rates.inner_loop_hz``; the motors lag by ``rotors.motor_time_constant_s``. Linearized
about hover, each axis is a cascade (s is the Laplace variable):

* rate loop (roll, pitch, yaw), broken at the plant input::

      L_rate = C_pid(s) · F_g(s) · e^(-s T_i/2) · M(s) · b / s
      C_pid  = K_p + K_i / s + K_d · s · D(s) · e^(-s T_i/2)

  b = (N·m per unit normalized torque, :func:`~arq_bench.onboard.mixer.px4_torque_scale`) / J_axis,
  M = 1 / (τ_m s + 1) the motor, F_g PX4's 2nd-order Butterworth gyro low-pass at
  ``imu.gyro_cutoff_hz`` (with ``fidelity.gyro_lowpass``; else 1), D = 1 / (s / ω_d + 1) the
  D-term filter at ``control.rate_d_cutoff_hz``, the backward difference of the D term and the
  inner loop's zero-order hold each half a period T_i. The rate set-point enters through
  K_p + K_i/s only (PX4 differentiates the measurement).
* attitude loop, broken at the attitude error: ``L_att = K_att / s · T_rate(s)`` with T_rate the
  closed rate loop (set-point to true rate). For small errors PX4's yaw weighting cancels
  (it divides MC_YAW_P by MC_YAW_WEIGHT and weights the error by it), so the yaw gain is
  MC_YAW_P.
* position loop (x on pitch, y on roll), broken at the position error::

      L_pos = (k_x + k_v s) / m · T_att(s) · e^(-s τ_p) / s²

  (the tilt set-point is the horizontal force over m g and tilts the thrust m g: the horizontal
  acceleration is the force over m), τ_p the odometry's age (below) plus half a set-point period
  (the set-point is held between updates).
* vertical loop: ``L_z = (k_x,z + k_v,z s) / m · M(s) · e^(-s (τ_p + T_i/2)) / s²`` (PX4 passes the
  normalized thrust straight to the mixer).
* full-moment attitude (``control.k_r``, ``k_omega``; the Lee controller's own moment, which the
  rigs do not fly): ``L = (k_R + k_Ω s) / J · M(s) · e^(-s τ_p) / s²``.

The odometry's age: with ``fidelity.ekf_odometry`` PX4's local position (its EKF compensates the
motion capture's latency) published at ``odometry.local_position_rate_hz`` (half a period, as a
hold) plus ``odometry.mavlink_delay_s``; without it, the motion capture's
``mocap_latency_s`` (+ ``mocap_jitter_s`` with ``fidelity.mocap_link``) plus half its period.

Delays are Padé approximants (order :data:`PADE_ORDER`) in the transfer functions, and exact in the
delay margin (phase margin / crossover). :func:`discrete_rate_loop` gives the rate loop in
discrete time at the inner-loop rate, as the onboard code runs it (ZOH plant, PX4's biquad, the
D term's difference and filter), for a check of the continuous model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import control as ct
import numpy as np

from ..onboard.mixer import Mixer
from ..onboard.params import from_spec as onboard_from_spec
from ..spec.schema import PrototypeSpec

PADE_ORDER = 4
"""Order of the Padé approximant of each loop's total delay (accurate in phase to well past the
crossovers here: at 4th order the phase error is below 1° up to ω τ = 4)."""

_S = ct.tf("s")


@dataclass(frozen=True)
class Gains:
    """The gains the loops use, as in ``[control]`` (three per name: x/roll, y/pitch, z/yaw)."""

    rate_p: tuple[float, float, float]
    rate_i: tuple[float, float, float]
    rate_d: tuple[float, float, float]
    attitude_p: tuple[float, float, float]
    k_x: tuple[float, float, float]
    k_v: tuple[float, float, float]
    k_r: tuple[float, float, float]
    k_omega: tuple[float, float, float]

    @classmethod
    def of(cls, spec: PrototypeSpec) -> Gains:
        c = spec.control
        return cls(**{f.name: tuple(float(v) for v in getattr(c, f.name)) for f in fields(cls)})

    def as_dict(self) -> dict[str, list[float]]:
        return {f.name: list(getattr(self, f.name)) for f in fields(self)}


@dataclass(frozen=True)
class LoopModel:
    """What the loops need from the prototype: its body, its motors and its timing.

    Attributes
    ----------
    mass_kg, inertia_kg_m2
        From the model (the URDF's), as the onboard controller is given them; the inertia's
        diagonal (roll, pitch, yaw axes).
    torque_per_unit_n_m
        N·m per unit of PX4's normalized torque (roll, pitch, yaw).
    motor_time_constant_s, inner_period_s, setpoint_period_s, odometry_age_s
        τ_m, T_i, the set-point period and the odometry's age (module docstring).
    gyro_cutoff_hz
        PX4's gyro low-pass, or None when ``fidelity.gyro_lowpass`` is off.
    d_cutoff_hz
        The D term's low-pass.
    """

    mass_kg: float
    inertia_kg_m2: tuple[float, float, float]
    torque_per_unit_n_m: tuple[float, float, float]
    motor_time_constant_s: float
    inner_period_s: float
    setpoint_period_s: float
    odometry_age_s: float
    gyro_cutoff_hz: float | None
    d_cutoff_hz: float

    @classmethod
    def of(cls, spec: PrototypeSpec, mass_kg: float, inertia) -> LoopModel:
        """The loops of ``spec`` flown with the model's mass (kg) and inertia (3x3 or 9, kg m²)."""
        params = onboard_from_spec(spec, mass_kg, inertia)
        j = params.vehicle.inertia_kg_m2
        mixer = Mixer(params.vehicle)
        o, fid = spec.odometry, spec.fidelity
        if fid.ekf_odometry:
            age = 0.5 / o.local_position_rate_hz + o.mavlink_delay_s
        else:
            age = o.mocap_latency_s + (o.mocap_jitter_s if fid.mocap_link else 0.0) + 0.5 / o.mocap_rate_hz
        return cls(mass_kg=float(mass_kg), inertia_kg_m2=(j[0], j[4], j[8]),
                   torque_per_unit_n_m=tuple(mixer.normalized_torque_scale_n_m),
                   motor_time_constant_s=spec.rotors.motor_time_constant_s,
                   inner_period_s=1.0 / spec.rates.inner_loop_hz, setpoint_period_s=1.0 / spec.rates.setpoint_hz,
                   odometry_age_s=age, gyro_cutoff_hz=spec.imu.gyro_cutoff_hz if fid.gyro_lowpass else None,
                   d_cutoff_hz=spec.control.rate_d_cutoff_hz)

    # -- elements (state space: products and feedbacks of transfer functions lose digits) ---
    def authority(self, axis: int) -> float:
        """b: angular acceleration per unit normalized torque about ``axis`` (rad/s² per unit)."""
        return self.torque_per_unit_n_m[axis] / self.inertia_kg_m2[axis]

    def motor(self) -> ct.StateSpace:
        return ct.ss(1 / (self.motor_time_constant_s * _S + 1))

    def gyro_filter(self) -> ct.StateSpace:
        if self.gyro_cutoff_hz is None:
            return ct.ss([], [], [], 1.0)
        w = 2 * math.pi * self.gyro_cutoff_hz
        return ct.ss(ct.tf([w * w], [1, math.sqrt(2) * w, w * w]))

    def d_filter(self) -> ct.StateSpace:
        """s D(s): the D term's filtered derivative."""
        wd = 2 * math.pi * self.d_cutoff_hz
        return ct.ss(ct.tf([wd, 0], [1, wd]))

    @property
    def position_delay_s(self) -> float:
        """τ_p: the odometry's age plus half a set-point period."""
        return self.odometry_age_s + 0.5 * self.setpoint_period_s

    # -- loops --------------------------------------------------------------------------------
    def rate_parts(self, axis: int, kp: float, ki: float, kd: float):
        """(L, T): the rate loop's open loop at the plant input and its closed loop (set-point to
        true rate), state space."""
        half = delay(0.5 * self.inner_period_s)
        plant = half * self.motor() * ct.ss(self.authority(axis) / _S)
        c_ref = ct.ss(kp + ki / _S) if ki > 0 else ct.ss([], [], [], kp)
        c_fb = ct.parallel(c_ref, kd * self.d_filter() * half) if kd > 0 else c_ref
        h = c_fb * self.gyro_filter()
        return h * plant, ct.feedback(plant, h) * c_ref

    def rate_loop(self, axis: int, gains: Gains) -> ct.StateSpace:
        return self.rate_parts(axis, gains.rate_p[axis], gains.rate_i[axis], gains.rate_d[axis])[0]

    def attitude_parts(self, axis: int, gains: Gains, k_att: float | None = None):
        """(L, T) of the attitude loop of ``axis`` (the rate loop closed inside)."""
        _, t_rate = self.rate_parts(axis, gains.rate_p[axis], gains.rate_i[axis], gains.rate_d[axis])
        k = gains.attitude_p[axis] if k_att is None else k_att
        loop = t_rate * ct.ss(k / _S)
        return loop, ct.feedback(loop, 1)

    def attitude_loop(self, axis: int, gains: Gains) -> ct.StateSpace:
        return self.attitude_parts(axis, gains)[0]

    def position_loop(self, axis: int, gains: Gains, k_x: float | None = None,
                      k_v: float | None = None) -> ct.StateSpace:
        """Position loop: axis 0 (x, on pitch), 1 (y, on roll), 2 (z, on the thrust)."""
        kx = gains.k_x[axis] if k_x is None else k_x
        kv = gains.k_v[axis] if k_v is None else k_v
        pd = ct.ss((kx + kv * _S) / self.mass_kg / _S**2)
        if axis == 2:
            return pd * self.motor() * delay(self.position_delay_s + 0.5 * self.inner_period_s)
        tilt_axis = 1 if axis == 0 else 0
        _, t_att = self.attitude_parts(tilt_axis, gains)
        return pd * t_att * delay(self.position_delay_s)

    def moment_loop(self, axis: int, gains: Gains, k_r: float | None = None,
                    k_omega: float | None = None) -> ct.StateSpace:
        """The Lee controller's own attitude loop (full-moment mode) about ``axis``."""
        kr = gains.k_r[axis] if k_r is None else k_r
        kw = gains.k_omega[axis] if k_omega is None else k_omega
        pd = ct.ss((kr + kw * _S) / self.inertia_kg_m2[axis] / _S**2)
        return pd * self.motor() * delay(self.position_delay_s)


def delay(seconds: float, order: int = PADE_ORDER) -> ct.StateSpace:
    """e^(-s·seconds) as a Padé approximant (1 for no delay), state space."""
    if seconds <= 0.0:
        return ct.ss([], [], [], 1.0)
    num, den = ct.pade(seconds, order)
    return ct.ss(ct.tf(num, den))


def discrete_rate_loop(model: LoopModel, axis: int, kp: float, ki: float, kd: float) -> ct.TransferFunction:
    """The closed rate loop (set-point to true rate) in discrete time at the inner-loop rate.

    As :meth:`~arq_bench.onboard.attitude.AttitudeRateController.rate_control` runs it: the gyro
    through PX4's biquad (``LowPassFilter2p``, the same coefficients as
    :class:`~arq_bench.physics.estimators.RateLowPass`), the D term the backward difference of the
    filtered rate through the first-order filter ``acc += α (Δω/T - acc)``, the integrator
    advanced after the output (forward Euler), and the command held over the period (the plant,
    motor and body, discretized with a zero-order hold). No saturation, no integrator fade.
    """
    t = model.inner_period_s
    z = ct.tf([1, 0], [1], t)
    plant = ct.c2d(model.motor() * model.authority(axis) / _S, t, "zoh")
    if model.gyro_cutoff_hz is None:
        gyro = ct.tf([1], [1], t)
    else:
        fr = 1.0 / (t * model.gyro_cutoff_hz)
        ohm = math.tan(math.pi / fr)
        c = 1.0 + 2.0 * math.cos(math.pi / 4.0) * ohm + ohm * ohm
        b0 = ohm * ohm / c
        a1 = 2.0 * (ohm * ohm - 1.0) / c
        a2 = (1.0 - 2.0 * math.cos(math.pi / 4.0) * ohm + ohm * ohm) / c
        gyro = ct.tf([b0, 2 * b0, b0], [1, a1, a2], t)
    tau = 1.0 / (2.0 * math.pi * model.d_cutoff_hz)
    alpha = t / (t + tau)
    # acc_k = (1 - α) acc_{k-1} + α (ω_k - ω_{k-1}) / T
    d_term = alpha * (1 - z**-1) / t / (1 - (1 - alpha) * z**-1)
    # I_k = I_{k-1} + K_i T e_k, applied from the next tick: u_k = K_p e_k + I_{k-1}
    integ = ki * t * z**-1 / (1 - z**-1)
    c_ref = kp + integ
    c_fb = c_ref + kd * d_term
    return ct.minreal(c_ref * plant / (1 + c_fb * gyro * plant), verbose=False)


FREQUENCIES_RAD_S = np.logspace(-3, 4, 500)
"""Where the margins are read (python-control's ``stability_margins`` on the frequency response:
a state-space cascade of this order loses digits as a polynomial)."""


def margins(loop) -> dict:
    """Gain margin (dB), phase margin (deg), delay margin (s), crossover (rad/s) and stability.

    Read by python-control (``stability_margins``) on the loop's frequency response
    (:data:`FREQUENCIES_RAD_S`). The delay margin is the smallest phase margin over its crossover
    frequency, over every gain crossover; the gain margin the smallest one above 1 (by how much
    the gain may grow). ``stable``: every eigenvalue of the closed loop ``L / (1 + L)`` in the
    open left half-plane (inside the unit circle in discrete time).
    """
    w = FREQUENCIES_RAD_S
    if loop.isdtime(strict=True):
        w = w[w < math.pi / loop.dt]
    gm, pm, _sm, _wpc, wgc, _wms = ct.stability_margins(ct.frd(loop, w), returnall=True)
    gm, pm, wgc = (np.atleast_1d(np.asarray(a, dtype=float)) for a in (gm, pm, wgc))
    up = [g for g in gm if g > 1.0]
    gm_db = 20 * math.log10(min(up)) if up else math.inf
    keep = [(p, x) for p, x in zip(pm, wgc, strict=True) if x > 0 and math.isfinite(p)]
    if keep:
        pm_deg = min(p for p, _ in keep)
        dm = min((math.radians(p) / x if p > 0 else 0.0) for p, x in keep)
        wc = max(x for _, x in keep)
    else:
        pm_deg, dm, wc = math.inf, math.inf, 0.0
    poles = ct.feedback(ct.ss(loop), 1).poles()
    # A pole at the origin to round-off is a cancelled one (a state-space product keeps an
    # integrator that a zero of the next element cancels; python-control's minreal needs slycot).
    tol = 1e-8 * max(1.0, float(np.max(np.abs(poles)))) if len(poles) else 0.0
    if loop.isdtime(strict=True):
        stable = bool(np.all(np.abs(poles) < 1.0 + tol))
    else:
        stable = bool(np.all(np.real(poles) < tol))
    return {"crossover_rad_s": float(wc), "gain_margin_db": float(gm_db), "phase_margin_deg": float(pm_deg),
            "delay_margin_s": float(dm), "stable": stable}
