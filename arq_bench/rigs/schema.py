"""The scenario file's schema: the frozen dataclasses a scenario (testbench/<name>.toml) is read
into, apart from its loading (:mod:`arq_bench.rigs.scenario`), so that the rigs
(:mod:`arq_bench.rigs.kinds`) take the type from here while the loader checks a scenario's rig
against them."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from ..errors import ArqError
from ..spec.schema import num


class ScenarioError(ArqError):
    pass


@dataclass(frozen=True)
class Paper:
    """The paper's row for this experiment (SPEC.md §3); every field optional."""

    speed_m_s: float | None = field(default=None, metadata=num("m/s", gt=0))
    successes: int | None = field(default=None, metadata=num("", ge=0))
    trials: int | None = field(default=None, metadata=num("", ge=1))
    intensity: float | None = field(default=None, metadata=num("", ge=0))
    full_stop_s: float | None = field(default=None, metadata=num("s", gt=0))
    hover_again_s: float | None = field(default=None, metadata=num("s", gt=0))
    height_m: float | None = field(default=None, metadata=num("m", gt=0))
    impact_speed_m_s: float | None = field(default=None, metadata=num("m/s", gt=0))
    result: str = ""


@dataclass(frozen=True)
class Conditions:
    """What the experimenter sets up. Which fields matter depends on the rig."""

    speed_m_s: float = field(default=2.0, metadata=num("m/s", gt=0, le=10))
    contact: Literal["one_arm", "two_arms"] = "one_arm"
    approach_angle_deg: float = field(default=0.0, metadata=num("deg", gt=-60, lt=60))
    yaw_deg: float = field(default=0.0, metadata=num("deg", ge=-180, le=180))
    height_m: float = field(default=1.0, metadata=num("m", gt=0.3, le=5))
    run_up_m: float = field(default=4.0, metadata=num("m", gt=0.2, le=10))
    cruise_s: float = field(default=1.6, metadata=num("s", ge=0, le=10))
    pole_diameter_m: float = field(default=0.3, metadata=num("m", gt=0, le=3))
    lateral_offset_m: float = field(default=0.0, metadata=num("m", ge=-1, le=1))
    hit_angle_deg: float = field(default=0.0, metadata=num("deg", ge=-180, le=180))
    hitter_speed_m_s: float = field(default=1.0, metadata=num("m/s", gt=0, le=10))
    hitter_stroke_m: float = field(default=0.35, metadata=num("m", gt=0, le=2))
    drop_height_m: float = field(default=1.8, metadata=num("m", gt=0, le=20))
    drop_roll_deg: float = field(default=0.0, metadata=num("deg", ge=-180, le=180))
    drop_pitch_deg: float = field(default=0.0, metadata=num("deg", ge=-180, le=180))
    ladder_seed: int = field(default=0, metadata=num("", ge=0))


@dataclass(frozen=True)
class Vehicle:
    """Which robot flies: the prototype (a spec of the workspace's cad/ by name, e.g. ``heavy``;
    empty: the one the command is given, else the workspace's default), its variant, and the
    onboard configuration."""

    spec: str = ""
    variant: Literal["compliant", "rigid", "no_battery", "rigid_no_battery"] = "compliant"
    recovery: bool = True
    detector: Literal["hall", "imu"] = "hall"


@dataclass(frozen=True)
class Trials:
    count: int = field(default=5, metadata=num("", ge=1, le=10000))
    seed: int = field(default=0, metadata=num("", ge=0))
    duration_s: float = field(default=7.0, metadata=num("s", gt=0, le=120))
    warm_start: bool = False
    """An approach rig's trial starts in steady cruise (at the cruise's start, at speed, level)
    instead of hovering before the run-up: the same contact conditions, a few seconds less to
    simulate (tests/rigs/test_approach.py compares the two)."""


@dataclass(frozen=True)
class Variation:
    """Seeded variation between trials: uniform in ±half-width (relative for the speed; the drop's
    roll and pitch at release about ``conditions.drop_roll_deg`` and ``conditions.drop_pitch_deg``)."""

    speed_rel: float = field(default=0.0, metadata=num("", ge=0, lt=0.5))
    yaw_deg: float = field(default=0.0, metadata=num("deg", ge=0, le=45))
    lateral_m: float = field(default=0.0, metadata=num("m", ge=0, le=0.5))
    drop_roll_deg: float = field(default=0.0, metadata=num("deg", ge=0, le=45))
    drop_pitch_deg: float = field(default=0.0, metadata=num("deg", ge=0, le=45))
    sensor_noise: bool = True


@dataclass(frozen=True)
class Faults:
    """A fault on one arm's Hall channel, as data (``--set faults.kind=dropped``).

    ``kind``: ``none``; ``nan`` (the companion computer reads no number), ``dropped`` (the
    reading is lost), ``stuck`` (the ADC count freezes at ``value``, or at the last good count
    without one), ``stuck_at_rest`` (it freezes at the rest reading), ``noise`` (``value`` V rms
    added), ``offset`` (``value`` V added). From ``start_s`` for ``duration_s`` (to the end of
    the trial without one).
    """

    kind: Literal["none", "nan", "dropped", "stuck", "stuck_at_rest", "noise", "offset"] = "none"
    arm: int = field(default=1, metadata=num("", ge=1, le=8))
    start_s: float = field(default=0.0, metadata=num("s", ge=0))
    duration_s: float | None = field(default=None, metadata=num("s", gt=0))
    value: float | None = field(default=None, metadata=num(""))


@dataclass(frozen=True)
class Criterion:
    """The thresholds of the one success criterion (arq_bench/rigs/outcome.py)."""

    hover_radius_m: float = field(default=0.25, metadata=num("m", gt=0))
    hover_speed_m_s: float = field(default=0.15, metadata=num("m/s", gt=0))
    hover_hold_s: float = field(default=1.0, metadata=num("s", gt=0))
    max_tilt_deg: float = field(default=70.0, metadata=num("deg", gt=0, le=180))
    time_limit_s: float = field(default=6.0, metadata=num("s", gt=0))


@dataclass(frozen=True)
class Scenario:
    rig: str  # a rig of arq_bench/rigs/kinds (wall, pole, unstructured, hit, drop)
    name: str = ""
    description: str = ""
    paper: Paper = field(default_factory=Paper)
    conditions: Conditions = field(default_factory=Conditions)
    vehicle: Vehicle = field(default_factory=Vehicle)
    trials: Trials = field(default_factory=Trials)
    variation: Variation = field(default_factory=Variation)
    faults: Faults = field(default_factory=Faults)
    criterion: Criterion = field(default_factory=Criterion)
    source_path: str = field(default="", metadata={"internal": True})
