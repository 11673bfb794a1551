"""The spec's ``[reference]`` figures as checks on the model: never an input to it.

Each figure measured on the real robot is compared with the same figure of the model, computed
from the prototype's own parts (the masses are the sum of the parts, as the URDF is built from
them, without building one; the thrust ratios are the rotors' own thrust over that weight). A
figure the model misses is reported; the model stays as its parts make it.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, fields

from ..parts.rotor import thrust_to_weight
from ..spec import PrototypeSpec
from ..spec.schema import GRAVITY_M_S2, Reference
from ..spec.tolerance import DEFAULT_TOLERANCE
from .assembly import build_assembly


@dataclass(frozen=True)
class ReferenceCheck:
    """One ``[reference]`` figure against the model's value of it."""

    field: str
    """Its dotted name, ``reference.<name>``."""
    model: float
    reference: float
    tolerance: float
    """The relative difference allowed: the default tolerance of the figure's source (a paper's
    figure is a measurement rounded to its last digit, +-2 %)."""
    unit: str
    how: str
    """How the model's value is computed."""

    @property
    def relative_error(self) -> float:
        return self.model / self.reference - 1.0

    @property
    def passed(self) -> bool:
        return abs(self.relative_error) <= self.tolerance

    def line(self) -> str:
        """One line naming the figure, the model's value and the reference's."""
        unit = f" {self.unit}" if self.unit else ""
        verdict = "within" if self.passed else "outside"
        return (f"{self.field}: the model's {self.model:.4g}{unit} ({self.how}) is {self.relative_error * 100:+.2f} % "
                f"from the reference's {self.reference:g}{unit}, {verdict} its +-{self.tolerance * 100:g} %")


def model_masses_kg(spec: PrototypeSpec) -> dict[str, float]:
    """The model's total mass with and without the battery: the sum of its parts (no jigs)."""
    return {"total_mass_kg": build_assembly(spec, "compliant").total_mass_kg,
            "mass_without_battery_kg": build_assembly(spec, "no_battery").total_mass_kg}


def reference_checks(spec: PrototypeSpec) -> tuple[ReferenceCheck, ...]:
    """Every ``[reference]`` figure the spec gives, against the model's own value of it.

    Raises
    ------
    NotImplementedError
        A field of :class:`~arq_bench.spec.schema.Reference` this function has no model value for
        (a new figure must come with its check).
    """
    masses = model_masses_kg(spec)
    n = spec.arm_count
    t_max, t_cap = spec.rotor_thrust_limits_n
    m = masses["total_mass_kg"]
    model = {
        "total_mass_kg": (m, "kg", "the sum of its parts"),
        "mass_without_battery_kg": (masses["mass_without_battery_kg"], "kg", "the sum of its parts, no battery"),
        "max_thrust_to_weight": (thrust_to_weight(t_max, n, m, GRAVITY_M_S2), "",
                                 f"{n} x {t_max:.4g} N over the weight of its {m:.4g} kg"),
        "thrust_cap_to_weight": (thrust_to_weight(t_cap, n, m, GRAVITY_M_S2), "",
                                 f"{n} x {t_cap:.4g} N at the PWM cap over the weight of its {m:.4g} kg"),
    }
    out = []
    for f in fields(Reference):
        value = getattr(spec.reference, f.name)
        if value is None:
            continue
        if f.name not in model:
            raise NotImplementedError(f"reference.{f.name}: no model value to check it against")
        where = f"reference.{f.name}"
        source = spec.provenance[where].source if where in spec.provenance else "paper"
        got, unit, how = model[f.name]
        out.append(ReferenceCheck(where, got, float(value), DEFAULT_TOLERANCE.get(source, 0.02), unit, how))
    return tuple(out)


def report_reference(spec: PrototypeSpec, stream=None, passed_too: bool = False) -> list[ReferenceCheck]:
    """Write one line on ``stream`` (stderr) for each reference figure the model misses (and, with
    ``passed_too``, each it meets); return the misses. The model is left as it is."""
    stream = sys.stderr if stream is None else stream
    missed = []
    for check in reference_checks(spec):
        if not check.passed:
            missed.append(check)
            print(f"note: reference check failed: {check.line()}", file=stream)
        elif passed_too:
            print(f"reference check: {check.line()}", file=stream)
    return missed
