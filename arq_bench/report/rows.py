"""What the validation runs (:mod:`arq_bench.report.validate`): its rows, and the trials per row
of its quick mode, which the report's text (:mod:`arq_bench.report.write`) also states."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class Row:
    """One row of the validation: a scenario, a configuration, how many trials."""

    name: str
    title: str
    scenario: str
    overrides: dict = field(default_factory=dict)
    trials: int | None = None  # default: the scenario's count
    group: str = ""


ROWS = (
    Row("passive_hit", "Passive hit (Hall detector)", "passive_hit", group="detectors"),
    Row("passive_hit_imu", "Passive hit (IMU detector)", "passive_hit", {"vehicle.detector": "imu"},
        group="detectors"),
    Row("wall_one_arm", "Wall, one arm", "wall_one_arm"),
    Row("wall_two_arms", "Wall, two arms", "wall_two_arms"),
    Row("pole", "Pole, 300 mm", "pole"),
    Row("unstructured", "Unstructured surface (step ladder)", "unstructured"),
    Row("drop", "Free fall 1.8 m onto one arm's cage, compliant, no battery", "drop", group="drop"),
    Row("drop_rigid", "Free fall 1.8 m onto one arm's cage, rigid, no battery", "drop",
        {"vehicle.variant": "rigid_no_battery"}, group="drop"),
    Row("ablation_a", "Ablation (a): compliant + recovery", "ablation", group="ablation"),
    Row("ablation_b", "Ablation (b): compliant, no recovery", "ablation", {"vehicle.recovery": False},
        group="ablation"),
    Row("ablation_c", "Ablation (c): rigid (+25 g), no recovery", "ablation",
        {"vehicle.recovery": False, "vehicle.variant": "rigid"}, group="ablation"),
    Row("wall_one_arm_hall_lost", "Wall, one arm, its Hall channel lost (beyond the paper)", "wall_one_arm_hall_lost",
        group="faults"),
)
QUICK_TRIALS = 2
