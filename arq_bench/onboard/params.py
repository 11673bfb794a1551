"""Vehicle parameters the onboard stack needs, and gains, as plain frozen data.

The mass properties are passed in explicitly (:func:`from_spec`): they come from the URDF
model that ``arq_bench.model`` builds from the prototype spec, and the onboard stack must not
import that module (it pulls in the mesh and physics tooling).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from ..spec.schema import GRAVITY_M_S2, Control, Detection, PrototypeSpec, Rates, Recovery

"""Standard gravity used by the onboard stack (PX4 uses CONSTANTS_ONE_G = 9.80665; the 0.03 %
difference is absorbed by the position loop)."""


@dataclass(frozen=True)
class VehicleParams:
    """What the flight software knows about the airframe.

    Attributes
    ----------
    mass_kg
        Total mass.
    inertia_kg_m2
        Inertia about the centre of mass in the body frame, row-major 3x3.
    rotor_positions_m
        Rotor hubs in the body frame, one (x, y, z) per rotor, arm order.
    spins
        +1 counter-clockwise seen from above, -1 clockwise.
    torque_to_thrust_m
        c_f of the paper's eq. (1): reaction torque per newton of thrust.
    max_thrust_per_rotor_n
        What a rotor can make (max thrust-to-weight x m g / 4).
    thrust_cap_per_rotor_n
        The PWM cap: the most any rotor is ever asked for (cap-to-weight x m g / 4).
    """

    mass_kg: float
    inertia_kg_m2: tuple[float, ...]
    rotor_positions_m: tuple[tuple[float, float, float], ...]
    spins: tuple[float, ...]
    torque_to_thrust_m: float
    max_thrust_per_rotor_n: float
    thrust_cap_per_rotor_n: float
    gravity_m_s2: float = GRAVITY_M_S2

    def __post_init__(self) -> None:
        if not (self.mass_kg > 0 and math.isfinite(self.mass_kg)):
            raise ValueError(f"mass_kg must be positive and finite, got {self.mass_kg}")
        if len(self.inertia_kg_m2) != 9 or not all(math.isfinite(v) for v in self.inertia_kg_m2):
            raise ValueError("inertia_kg_m2 must be 9 finite numbers (row-major 3x3)")
        if len(self.rotor_positions_m) != len(self.spins):
            raise ValueError("one spin per rotor position")
        if self.thrust_cap_per_rotor_n > self.max_thrust_per_rotor_n:
            raise ValueError("the thrust cap cannot exceed the maximum rotor thrust")

    @property
    def weight_n(self) -> float:
        return self.mass_kg * self.gravity_m_s2

    @property
    def arm_length_m(self) -> float:
        """Nominal centre-to-rotor distance in the x-y plane (mean over rotors)."""
        arms = [math.hypot(p[0], p[1]) for p in self.rotor_positions_m]
        return sum(arms) / len(arms)


@dataclass(frozen=True)
class OnboardParams:
    """Everything the onboard stack reads: the airframe plus the spec sections it owns."""

    vehicle: VehicleParams
    control: Control
    detection: Detection
    recovery: Recovery
    rates: Rates
    arm_angles_rad: tuple[float, ...]


def from_spec(
    spec: PrototypeSpec, mass_kg: float, inertia: Sequence[float] | Sequence[Sequence[float]]
) -> OnboardParams:
    """Build the onboard parameters from the prototype spec and the model's mass properties.

    Parameters
    ----------
    spec
        The prototype spec (``arq_bench.spec.load_spec()``).
    mass_kg
        Total mass of the vehicle, from the URDF model.
    inertia
        Inertia about the centre of mass, body frame: a 3x3 nested sequence or 9 numbers
        row-major (kg m²).

    Returns
    -------
    OnboardParams
        Rotor positions at ``geometry.motor_radius_m`` along each arm angle and at
        ``geometry.prop_height_m``; spins from ``rotors.spin``; per-rotor maximum thrust and
        PWM cap from ``spec.rotor_thrust_limits_n`` (the rotors' own parts and the PWM cap).
    """
    flat: list[float] = []
    for row in inertia:
        if isinstance(row, (int, float)):
            flat.append(float(row))
        else:
            flat.extend(float(v) for v in row)
    g = spec.geometry
    r = g.motor_radius_m
    angles = tuple(math.radians(a) for a in g.arm_angles_deg)
    positions = tuple((r * math.cos(a), r * math.sin(a), g.prop_height_m) for a in angles)
    max_thrust, thrust_cap = spec.rotor_thrust_limits_n
    vehicle = VehicleParams(
        mass_kg=float(mass_kg),
        inertia_kg_m2=tuple(flat),
        rotor_positions_m=positions,
        spins=tuple(float(s) for s in spec.rotors.spin),
        torque_to_thrust_m=spec.rotors.torque_to_thrust_m,
        max_thrust_per_rotor_n=max_thrust,
        thrust_cap_per_rotor_n=thrust_cap,
    )
    return OnboardParams(
        vehicle=vehicle,
        control=spec.control,
        detection=spec.detection,
        recovery=spec.recovery,
        rates=spec.rates,
        arm_angles_rad=angles,
    )


STAND_IN_MASS_KG = 1.419
"""The paper's total mass; with :data:`STAND_IN_INERTIA` a stand-in for the URDF model's mass
properties in tests and examples (the model module computes the real ones)."""
STAND_IN_INERTIA = ((0.0095, 0.0, 0.0), (0.0, 0.0095, 0.0), (0.0, 0.0, 0.017))


def default_params(spec: PrototypeSpec | None = None) -> OnboardParams:
    """Onboard parameters of the spec with the stand-in mass properties (1.419 kg, diag J).

    For tests and examples only; the rigs pass the URDF model's mass and inertia to
    :func:`from_spec`.
    """
    if spec is None:
        from ..spec import load_spec

        spec = load_spec()
    return from_spec(spec, STAND_IN_MASS_KG, STAND_IN_INERTIA)
