"""Gains designed for the prototype's body: loop shaping of each loop, inner to outer, to margins.

Method (loop shaping on the linearized cascade of :mod:`.loops`, one axis at a time, each
loop designed with the loops inside it closed):

1. **Rate PID** (roll, pitch): PX4's structure, K_i = K_p ω_c / 10 (the integral's corner a decade
   below the crossover: it costs about 6° of phase) and K_d = K_p T_d with T_d one of 0, ¼, ½, ¾
   or 1 motor time constant; for each T_d, K_p is set so that |L(jω_c)| = 1 at the crossover ω_c,
   and ω_c is the highest (bisection, up to a fifth of the inner loop's Nyquist frequency) at
   which the loop still has the :data:`DESIGN_TARGET` margins; the T_d with the highest ω_c wins.
   **Yaw rate**: PI (K_d = 0, as PX4's yaw), its crossover at most a quarter of the lower roll/pitch
   one (the drag torque's authority is several times smaller: a yaw loop as fast as roll
   saturates the mixer, which then gives up yaw first).
2. **Attitude P**: K_att the largest with the design margins and a crossover at most a quarter
   (:data:`SEPARATION`) of its rate loop's.
3. **Position PD** (x, y on the closed attitude loop; z on the motors): k_x = m ω_n²,
   k_v = 2 ζ m ω_n with ζ = :data:`POSITION_ZETA`, ω_n the largest with the design margins.
4. **Full-moment attitude** (``k_r``, ``k_omega``; not flown by the rigs): k_R = J ω_n²,
   k_Ω = 2 ζ J ω_n, ω_n the largest with the design margins.

The margins are the gain margin (by how much the loop gain may grow), the phase margin and
the delay margin (phase margin over crossover); the design asks for :data:`DESIGN_TARGET`,
stricter than the minimum :data:`~arq_bench.tuning.check.MINIMUM` the check refuses below, so
that a designed spec has room for what the linear model leaves out (saturation, the arms).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from .loops import Gains, LoopModel, margins


@dataclass(frozen=True)
class Target:
    """Margins a designed loop must have: gain (dB) and phase (deg), closed loop stable."""

    gain_margin_db: float
    phase_margin_deg: float

    def met(self, m: dict) -> bool:
        return m["stable"] and m["gain_margin_db"] >= self.gain_margin_db and \
            m["phase_margin_deg"] >= self.phase_margin_deg


DESIGN_TARGET = Target(gain_margin_db=8.0, phase_margin_deg=45.0)
"""What the design asks of every loop: 8 dB (a factor 2.5 of gain) and 45° (a step overshoot
near 20 % for a dominant second-order pair), the usual design values (Åström & Murray,
*Feedback Systems*, §11.4: phase margins of 30-60° and gain margins of 2-5)."""
SEPARATION = 4.0
"""Each attitude loop crosses over at most this factor below its rate loop."""
POSITION_ZETA = 0.8
"""Damping ratio of the position PD's pair (the paper ARQ's spec: 0.73 horizontal, 0.84 vertical)."""
MOMENT_ZETA = 0.7
INTEGRAL_FACTOR = 10.0
"""K_i / K_p = ω_c / this."""
D_FRACTIONS = (0.0, 0.25, 0.5, 0.75, 1.0)
"""T_d tried, in motor time constants."""
YAW_RATE_FRACTION = 0.25


def _largest(ok, lo: float, hi: float, iters: int = 10) -> float | None:
    """The largest x in [lo, hi] (log bisection) with ok(x), given ok is true up to some x; None
    if ok(lo) is false."""
    if not ok(lo):
        return None
    if ok(hi):
        return hi
    a, b = math.log(lo), math.log(hi)
    for _ in range(iters):
        mid = 0.5 * (a + b)
        if ok(math.exp(mid)):
            a = mid
        else:
            b = mid
    return math.exp(a)


def _rate_gains(model: LoopModel, axis: int, wc: float, td: float) -> tuple[float, float, float]:
    """(K_p, K_i, K_d) with |L(jω_c)| = 1 for the ratios of the method."""
    ki_ratio = wc / INTEGRAL_FACTOR
    unit, _ = model.rate_parts(axis, 1.0, ki_ratio, td)
    kp = 1.0 / abs(complex(unit(1j * wc)))
    return kp, kp * ki_ratio, kp * td


def design_rate(model: LoopModel, axis: int, wc_max: float | None = None, with_d: bool = True):
    """The rate PID of ``axis``: ((K_p, K_i, K_d), crossover) by the method of the module."""
    nyquist = math.pi / model.inner_period_s
    hi = wc_max if wc_max is not None else 0.2 * nyquist
    best = None
    for frac in (D_FRACTIONS if with_d else (0.0,)):
        td = frac * model.motor_time_constant_s

        def ok(wc, td=td):
            kp, ki, kd = _rate_gains(model, axis, wc, td)
            return DESIGN_TARGET.met(margins(model.rate_parts(axis, kp, ki, kd)[0]))

        wc = _largest(ok, 0.5, hi)
        if wc is not None and (best is None or wc > best[1] * 1.0001):
            best = (_rate_gains(model, axis, wc, td), wc)
    if best is None:
        raise ValueError(f"no rate gains about axis {axis} meet the design margins down to 0.5 rad/s")
    return best


def design_gains(model: LoopModel, current: Gains) -> tuple[Gains, dict]:
    """Gains for ``model`` by the method of the module, and the crossovers designed (rad/s).

    ``current`` gives what the design keeps (nothing today: every gain of :class:`Gains` is
    designed)."""
    rate = [design_rate(model, a) for a in (0, 1)]
    yaw_max = YAW_RATE_FRACTION * min(r[1] for r in rate)
    rate.append(design_rate(model, 2, wc_max=yaw_max, with_d=False))
    g = replace(current, rate_p=tuple(r[0][0] for r in rate), rate_i=tuple(r[0][1] for r in rate),
                rate_d=tuple(r[0][2] for r in rate))
    crossovers = {"rate": [r[1] for r in rate]}
    att = []
    for axis in range(3):
        cap = rate[axis][1] / SEPARATION

        def ok(k, axis=axis, cap=cap):
            m = margins(model.attitude_parts(axis, g, k)[0])
            return DESIGN_TARGET.met(m) and m["crossover_rad_s"] <= cap

        k = _largest(ok, 0.05, cap)
        if k is None:
            raise ValueError(f"no attitude gain about axis {axis} meets the design margins")
        att.append(k)
    g = replace(g, attitude_p=tuple(att))
    crossovers["attitude"] = [margins(model.attitude_loop(a, g))["crossover_rad_s"] for a in range(3)]
    kx, kv = [], []
    m_kg = model.mass_kg
    for axis in range(3):
        def ok(wn, axis=axis):
            return DESIGN_TARGET.met(margins(model.position_loop(
                axis, g, m_kg * wn * wn, 2 * POSITION_ZETA * m_kg * wn)))

        wn = _largest(ok, 0.05, 50.0)
        if wn is None:
            raise ValueError(f"no position gains along axis {axis} meet the design margins")
        kx.append(m_kg * wn * wn)
        kv.append(2 * POSITION_ZETA * m_kg * wn)
    g = replace(g, k_x=tuple(kx), k_v=tuple(kv))
    crossovers["position"] = [margins(model.position_loop(a, g))["crossover_rad_s"] for a in range(3)]
    kr, kw = [], []
    for axis in range(3):
        j = model.inertia_kg_m2[axis]

        def ok(wn, axis=axis, j=j):
            return DESIGN_TARGET.met(margins(model.moment_loop(axis, g, j * wn * wn, 2 * MOMENT_ZETA * j * wn)))

        wn = _largest(ok, 0.05, 200.0)
        if wn is None:
            raise ValueError(f"no full-moment gains about axis {axis} meet the design margins")
        kr.append(j * wn * wn)
        kw.append(2 * MOMENT_ZETA * j * wn)
    g = replace(g, k_r=tuple(kr), k_omega=tuple(kw))
    return g, crossovers
