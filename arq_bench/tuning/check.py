"""The margins of every loop a prototype flies, and the check that refuses a spec below the minimum.

:data:`MINIMUM` (a spec whose loops fall below it is refused by every command that flies it):

* rate and attitude loops: gain margin >= 6 dB (the gain may double), phase margin >= 30°, and a
  delay margin of at least one inner-loop period (one sample of extra delay must not destabilize
  the loop): the usual lowest acceptable values (Åström & Murray, *Feedback Systems*, §11.4;
  Skogestad & Postlethwaite: GM > 2, PM > 30°). PX4's default gains on the paper ARQ have 6.8 dB
  and 49° (roll rate).
* position loops: gain margin >= 6 dB, a delay margin of one set-point period, and a phase margin
  of at least **20°**, not 30°: the paper ARQ's own position gains (``control.k_x``, ``k_v``,
  assumed in cad/arq.toml, with which the bench flies every paper experiment) have 23.6°
  horizontally (the attitude loop inside crosses over at 6.7 rad/s, only 1.6 times above the
  position loop's 4.2 rad/s). 30° would refuse the paper's own robot; the minimum is the paper
  ARQ's value rounded down, stated here, not a standard one. ``control tune`` designs to 45°.
* the full-moment attitude loop (``k_r``, ``k_omega``) is reported, not checked: no rig flies it.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from ..errors import ArqError
from ..spec.schema import PrototypeSpec
from .loops import Gains, LoopModel, margins


@dataclass(frozen=True)
class Minimum:
    """Margins a flown loop must have: gain (dB), phase (deg), delay (in the loop's own periods)."""

    gain_margin_db: float
    phase_margin_deg: float
    delay_periods: float = 1.0


MINIMUM = {"rate": Minimum(6.0, 30.0), "attitude": Minimum(6.0, 30.0), "position": Minimum(6.0, 20.0)}
"""Per kind of loop (see the module docstring for the reasons)."""

LOOPS = (("roll rate", "rate", 0), ("pitch rate", "rate", 1), ("yaw rate", "rate", 2),
         ("roll attitude", "attitude", 0), ("pitch attitude", "attitude", 1), ("yaw attitude", "attitude", 2),
         ("position x", "position", 0), ("position y", "position", 1), ("position z", "position", 2),
         ("full-moment roll", "moment", 0), ("full-moment pitch", "moment", 1), ("full-moment yaw", "moment", 2))
"""Every loop: its name, its kind and its axis (0 x/roll, 1 y/pitch, 2 z/yaw)."""
_GAIN_NAMES = {"rate": ("rate_p", "rate_i", "rate_d"), "attitude": ("attitude_p",), "position": ("k_x", "k_v"),
               "moment": ("k_r", "k_omega")}


@dataclass(frozen=True)
class LoopMargins:
    """One loop's gains and margins (``minimum`` None: reported, not checked)."""

    name: str
    kind: str
    gains: dict
    crossover_rad_s: float
    gain_margin_db: float
    phase_margin_deg: float
    delay_margin_s: float
    stable: bool
    period_s: float
    minimum: Minimum | None

    def failure(self) -> str | None:
        """Why the loop is below its minimum (None if it is not, or is not checked)."""
        m = self.minimum
        if m is None:
            return None
        if not self.stable:
            return "unstable"
        if self.gain_margin_db < m.gain_margin_db:
            return f"gain margin {self.gain_margin_db:.1f} dB < {m.gain_margin_db:g} dB"
        if self.phase_margin_deg < m.phase_margin_deg:
            return f"phase margin {self.phase_margin_deg:.1f} deg < {m.phase_margin_deg:g} deg"
        if self.delay_margin_s < m.delay_periods * self.period_s:
            return (f"delay margin {self.delay_margin_s * 1e3:.1f} ms < {m.delay_periods * self.period_s * 1e3:g} ms "
                    "(its period)")
        return None

    def as_dict(self) -> dict:
        d = asdict(self)
        d["failure"] = self.failure()
        return d


def loop_report(model: LoopModel, gains: Gains, kinds=("rate", "attitude", "position", "moment")) -> list[LoopMargins]:
    """The gains and margins of every loop of :data:`LOOPS` of the ``kinds`` given."""
    out = []
    for name, kind, axis in LOOPS:
        if kind not in kinds:
            continue
        if kind == "rate":
            loop, period = model.rate_loop(axis, gains), model.inner_period_s
        elif kind == "attitude":
            loop, period = model.attitude_loop(axis, gains), model.inner_period_s
        elif kind == "position":
            loop, period = model.position_loop(axis, gains), model.setpoint_period_s
        else:
            loop, period = model.moment_loop(axis, gains), model.setpoint_period_s
        m = margins(loop)
        out.append(LoopMargins(name, kind, {g: getattr(gains, g)[axis] for g in _GAIN_NAMES[kind]},
                               m["crossover_rad_s"], m["gain_margin_db"], m["phase_margin_deg"], m["delay_margin_s"],
                               m["stable"], period, MINIMUM.get(kind)))
    return out


def model_of(spec: PrototypeSpec, mass_properties=None, variant: str = "compliant") -> LoopModel:
    """The loop model of ``spec`` with ``mass_properties`` ((mass, inertia) or a MassProperties;
    default: the URDF model's of ``variant``, as the rigs give the onboard controller)."""
    if mass_properties is None:
        from ..model.assembly import vehicle_mass_properties

        mass_properties = vehicle_mass_properties(spec, variant)
    if hasattr(mass_properties, "inertia_matrix"):
        mass, inertia = mass_properties.mass, mass_properties.inertia_matrix
    else:
        mass, inertia = mass_properties
    return LoopModel.of(spec, mass, inertia)


_CHECKED: dict = {}


def check_loops(spec: PrototypeSpec, mass_properties=None, variant: str = "compliant") -> list[LoopMargins]:
    """Refuse (:class:`~arq_bench.errors.ArqError`, one line naming the loop and the margin) a spec
    whose flown loops are unstable or below :data:`MINIMUM`; else return the report.

    Computed once per loop model and gains (a spec that differs in its springs only is not
    analysed again).
    """
    model = model_of(spec, mass_properties, variant)
    gains = Gains.of(spec)
    key = (model, gains)
    if key not in _CHECKED:
        _CHECKED[key] = loop_report(model, gains, kinds=tuple(MINIMUM))
    report = _CHECKED[key]
    for lm in report:
        why = lm.failure()
        if why:
            gains_text = ", ".join(f"{k} = {v:.4g}" for k, v in lm.gains.items())
            raise ArqError(f"{spec.source_path}: [control] {lm.name} loop: {why} ({gains_text}, crossover "
                           f"{lm.crossover_rad_s:.1f} rad/s); design gains for this body with `arq-bench control "
                           f"tune --spec {spec.source_path} --write`")
    return report


def fmt_db(v: float) -> str:
    return "inf" if math.isinf(v) else f"{v:.1f}"
