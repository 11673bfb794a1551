"""How uncertain each number of a prototype spec is: its tolerance, written or by default.

A number may carry a tolerance beside its provenance, relative or in the field's unit::

    damping_n_s_m = { value = 15.0, source = "assumed", tolerance = 0.5 }
    position_m = { value = [0.0, 0.0, -0.0365], source = "assumed", tolerance_abs = 0.003 }

(``tolerance = 0`` makes a number exact.) A number without one gets the default of its source,
:data:`DEFAULT_TOLERANCE` (a place, ``components.*.position_m``, gets
:data:`DEFAULT_POSITION_TOLERANCE_M` instead: a relative spread of a coordinate that may be zero
means nothing). Under uncertainty (``--uncertain``, :mod:`arq_bench.uncertainty`) every toleranced
number is drawn per trial, uniformly within its ± tolerance.

Some numbers are never drawn (:func:`never_drawn`): the shape of the robot (``[geometry]``,
``[dimensions]``, the components' ``size_m``: the URDF's geometry stays nominal), the reference
figures the model is checked against, the rotors' spin directions, the rates of the multi-rate
schedule, the flight software's settings of its sensors and estimator (full scales, filter cut-off,
stream rate, EKF tuning), and every whole number. The onboard software's own parameters (``[control]``,
``[detection]``, ``[recovery]``, ``[rates]``) are the designer's choice and configure the software
from the nominal spec: exact, and a tolerance written for one is refused.

This module owns those rules and the defaults, with the reasons for them; the loader checks a
written tolerance against them, and :mod:`arq_bench.uncertainty` draws.
"""

from __future__ import annotations

import fnmatch
import functools
from dataclasses import dataclass

TOLERANCE = "tolerance"
TOLERANCE_ABS = "tolerance_abs"
"""The keys of a number's table that give its tolerance: relative, or in the field's unit."""

DEFAULT_TOLERANCE: dict[str, float] = {
    # A figure the paper states is a measurement rounded to its last digit: 25 g is 25 +- 0.5 g, and
    # the scale or the thrust stand behind it adds as much again. +-2 % covers a two-digit figure.
    "paper": 0.02,
    # A datasheet gives a typical value of a spread it states: +-5 % is the usual spread of a
    # component's mass, a magnet grade's remanence, a supply rail or a material's density. A number
    # whose datasheet states a wider one writes it (the A1302's sensitivity: 1.0-1.6 mV/G, +-23 %).
    "datasheet": 0.05,
    # Arithmetic on other numbers (mostly the paper's and datasheets'): as uncertain as the
    # larger of theirs.
    "derived": 0.05,
    # A value fitted to a measured figure is as uncertain as the figure and the fit: the one-arm
    # wall stop (32 ms, given to the millisecond) and intensity (0.97, two digits) trade the
    # absorber's stiffness against the cage's contact stiffness, and the simulation meets them to
    # 31.6 ms and 0.972; +-10 % of either moves the stop by about 1.5 ms.
    "calibrated": 0.10,
    # An assumption is a reasonable value for the part, not a measurement: +-30 % (a factor of
    # 1.9 between the ends) is the spread between like parts of its class (oil dampers, motor
    # lags, printed parts' strength, a Wi-Fi link's latency).
    "assumed": 0.30,
}
"""The relative tolerance of a number that does not write its own, by its source."""

DEFAULT_POSITION_TOLERANCE_M: dict[str, float] = {
    "paper": 0.001, "datasheet": 0.001, "derived": 0.002,
    # Where a part is strapped or stacked on the frame, measured or fitted to a few millimetres.
    "calibrated": 0.005, "assumed": 0.005,
}
"""The tolerance (m, each coordinate) of a place that does not write its own, by its source."""

POSITION_FIELDS = ("components.*.position_m",)
"""Fields that are a place (signed coordinates, metres): their default tolerance is absolute."""

SOFTWARE_SECTIONS = ("control", "detection", "recovery", "rates")
"""The onboard software's own parameters: the designer's choice, exact (a written tolerance is refused)."""

INERTIAL_FIELDS = ("materials.*.density_kg_m3", "parts.*.mass_kg", "components.*.mass_kg",
                   "components.*.position_m", "rigid.jig_mass_kg")
"""The drawn numbers the URDF's links are made of: a draw of one changes the masses, centres of
mass and inertias of the links it governs (the URDF records which: ``inertial_contributions`` in
its metadata) and is applied to the loaded model, not rebuilt (:mod:`arq_bench.uncertainty`)."""

NEVER_DRAWN: tuple[tuple[str, str], ...] = (
    ("geometry.*", "the robot's shape: the URDF's geometry stays nominal"),
    ("dimensions.*", "the robot's shape: the URDF's geometry stays nominal"),
    ("components.*.size_m", "the robot's shape: the URDF's geometry stays nominal"),
    ("rotors.battery_capacity_ah", "the battery's charge: no trial flies long enough to drain it"),
    ("reference.*", "a figure measured on the real robot, which the model is checked against"),
    ("rotors.spin", "a direction of rotation"),
    ("rotors.pwm_cap_fraction", "a setting of the flight controller (its output limit)"),
    ("hall.rate_hz", "a rate of the multi-rate schedule (it must divide the physics rate)"),
    ("imu.rate_hz", "a rate of the multi-rate schedule (it must divide the physics rate)"),
    ("odometry.mocap_rate_hz", "a rate of the multi-rate schedule (it must divide the physics rate)"),
    ("rates.*", "a rate of the multi-rate schedule (it must divide the physics rate)"),
    ("imu.accel_range_m_s2", "a full scale the flight software programs into the sensor"),
    ("imu.gyro_range_rad_s", "a full scale the flight software programs into the sensor"),
    ("imu.gyro_cutoff_hz", "a parameter of the flight software (PX4's IMU_GYRO_CUTOFF)"),
    ("odometry.local_position_rate_hz", "a stream rate the flight software is configured for"),
    ("odometry.ekf_*", "a tuning parameter of the flight software's estimator (PX4's EKF2_*)"),
    ("odometry.attitude_aiding_time_s", "a tuning parameter of the flight software's estimator"),
)
"""Numbers that are never drawn, with the reason (a tolerance written for one is refused)."""


@dataclass(frozen=True)
class Tolerance:
    """How far a number may be from its value: ``relative`` (a share of it) or ``absolute`` (in
    its unit), exactly one of them; ``default``: from its source, not written."""

    relative: float | None = None
    absolute: float | None = None
    default: bool = False

    def half_width(self, value: float) -> float:
        """The ± of one entry of the number."""
        return abs(value) * self.relative if self.relative is not None else float(self.absolute or 0.0)

    def describe(self, unit: str = "") -> str:
        if self.relative is not None:
            return f"±{self.relative * 100:g} %"
        return f"±{self.absolute:g}{' ' + unit if unit else ''}"


def matches(where: str, patterns) -> bool:
    """Whether a dotted field path matches one of the glob patterns (``components.*.mass_kg``)."""
    return any(fnmatch.fnmatchcase(where, p) for p in patterns)


@functools.lru_cache(maxsize=4096)
def never_drawn(where: str) -> str:
    """Why the number at ``where`` is never drawn ("" if it may be)."""
    return next((why for pattern, why in NEVER_DRAWN if fnmatch.fnmatchcase(where, pattern)), "")


def default_tolerance(where: str, source: str) -> Tolerance | None:
    """The tolerance a number gets when it writes none (None: exact)."""
    if never_drawn(where) or where.split(".", 1)[0] in SOFTWARE_SECTIONS:
        return None
    if matches(where, POSITION_FIELDS):
        return Tolerance(absolute=DEFAULT_POSITION_TOLERANCE_M[source], default=True)
    return Tolerance(relative=DEFAULT_TOLERANCE[source], default=True)
