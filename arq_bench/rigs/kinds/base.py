"""What every rig is: its world, how the robot meets it, what it moves, what it measures.

A :class:`Rig` is built from a scenario, the prototype's spec and one trial's seed and varied
conditions. It says where the obstacles stand (:attr:`Rig.obstacles`), where and how the
vehicle starts (:attr:`Rig.start`, :attr:`Rig.yaw`, :attr:`Rig.hover_start`), what the
experimenter commands (:attr:`Rig.mission`), anything it does to the world once it exists
(:meth:`Rig.setup`) or at every step (:meth:`Rig.actuate`, None for a rig that moves nothing),
which bodies are its obstacles and which touch is a fall, and the metric probes it adds to the
trial's common ones (:meth:`Rig.probes`). The trial loop (:mod:`arq_bench.rigs.trial`) knows no
rig by name.

:class:`ApproachRig` is the common case: the robot flies into an obstacle whose face is at
:data:`SURFACE_X_M`, along the scenario's approach angle, on a trajectory that runs through it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import ClassVar

import numpy as np

from ...files import write_atomic
from ...physics.world import Obstacle, World, obstacle_urdf
from ...spec import PrototypeSpec
from ..mission import Approach
from ..outcome import TrialSummary
from ..probes import FullStop, Probe
from ..schema import Scenario

SURFACE_X_M = 3.0
"""Where an approach rig's obstacle face stands (the robot starts its run-up behind x = 0)."""
APPROACH_STANDOFF_M = 0.05
"""The approach's planned contact point is this far short of where the cage would touch."""


def draw_variation(scenario: Scenario, rng: np.random.Generator | None) -> dict:
    """One trial's varied conditions: uniform within the scenario's half-widths (the nominal
    conditions for ``rng`` None). The drop's roll and pitch are drawn after the others, so the
    speed, yaw and lateral offset of a trial are what they were before the drop had any."""
    v = scenario.variation
    c = scenario.conditions
    u = rng.uniform(-1.0, 1.0, 5).tolist() if rng is not None else [0.0] * 5
    return {"speed_m_s": c.speed_m_s * (1 + v.speed_rel * u[0]), "yaw_deg": c.yaw_deg + v.yaw_deg * u[1],
            "lateral_m": c.lateral_offset_m + v.lateral_m * u[2],
            "drop_roll_deg": c.drop_roll_deg + v.drop_roll_deg * u[3],
            "drop_pitch_deg": c.drop_pitch_deg + v.drop_pitch_deg * u[4]}


def num(v, scale: float = 1.0, fmt: str = ".2f") -> str:
    """A figure of a stored summary for a line of text: ``-`` for None."""
    return "-" if v is None else format(v * scale, fmt)


def cage_reach(spec: PrototypeSpec, yaw: float, direction: float) -> float:
    """How far the cage reaches from the centre along the world direction ``direction``."""
    g = spec.geometry
    best = 0.0
    for a in g.arm_angles_deg:
        world = yaw + math.radians(a)
        off = math.cos(world - direction) * g.cage_centre_m
        if abs(math.remainder(direction - world, 2 * math.pi)) <= math.radians(g.cage_arc_half_angle_deg):
            best = max(best, off + g.cage_arc_radius_m)
    return best


class Rig:
    """One trial's rig (see the module docstring).

    Parameters
    ----------
    scenario, spec
        The experiment and the prototype.
    seed
        The trial's seed (a rig that generates its obstacle per trial draws from it).
    variation
        The trial's varied conditions (:func:`draw_variation`: ``speed_m_s``, ``yaw_deg``,
        ``lateral_m``, ``drop_roll_deg``, ``drop_pitch_deg``); drawn from the seed when None.
    urdf_dir
        Where the built obstacle models are (the workspace's ``urdf/``).
    workdir
        Where generated obstacle URDFs are written.
    """

    name: ClassVar[str] = ""
    """What a scenario names (``rig = "wall"``); a class without one is not a rig (a base)."""
    description: ClassVar[str] = ""
    """One line: what the rig does to the robot (``arq-bench rig list`` lists them)."""
    summary: ClassVar[type[TrialSummary]] = TrialSummary
    """The trial summary's class: a rig with figures of its own declares a subclass with them."""
    hover_start: ClassVar[bool] = True
    """The vehicle starts hovering (its rotors spun up); False: at rest, motors off."""
    motors: ClassVar[bool] = True
    """The onboard stack drives the motors (False: they stay off)."""
    actuate: Callable[[World, float], None] | None = None
    """Called before every physics step with the world and the time, for a rig that moves something."""

    def __init__(self, scenario: Scenario, spec: PrototypeSpec, seed: int, variation: dict | None,
                 urdf_dir: Path, workdir: Path):
        self.scenario, self.spec, self.seed = scenario, spec, seed
        self.urdf_dir, self.workdir = Path(urdf_dir), Path(workdir)
        if variation is None:
            variation = draw_variation(scenario, np.random.default_rng([seed, 7]))
        self.variation = variation
        self.speed = float(variation["speed_m_s"])
        self.yaw = math.radians(float(variation["yaw_deg"]))
        self.lateral = float(variation["lateral_m"])
        self.start = (0.0, self.lateral, scenario.conditions.height_m)
        self.obstacles: list[Obstacle] = []
        self.mission = None
        self.direction: tuple[float, float, float] | None = None
        """The collision's direction in the world (unit), where the rig has one."""
        self.t_contact_planned = 0.0
        """When the mission plans to reach the obstacle (0: no approach)."""
        self.t_arrival_planned = 0.0
        """When the commanded approach brings the cage to the obstacle's face (past the planned
        contact point by the standoff; ``math.inf`` if it stops short of it; 0: no approach)."""
        self.start_velocity = (0.0, 0.0, 0.0)
        """The vehicle's velocity at the start (a warm-started approach starts at speed)."""
        self.mission_start_s = 0.0
        """When the mission leaves the hover it starts in (trial time): the Hall channels are tared
        in that hover (:mod:`arq_bench.onboard.tare`); 0: the trial starts at its mission."""
        self.build()

    def build(self) -> None:
        """Set the obstacles, the start, the yaw, the mission and the collision direction."""
        raise NotImplementedError

    def setup(self, world: World) -> None:
        """Anything done to the world before the first step (nothing by default)."""

    def obstacle_ids(self, world: World) -> list[int]:
        """The bodies whose contacts are the collision (loads, first contact)."""
        return world.obstacles

    def fall_surface(self, world: World) -> int | None:
        """The body whose touch is a fall (the floor), or None."""
        return world.floor

    def probes(self) -> list[Probe]:
        """The metric probes this rig adds to the trial's common ones (:mod:`arq_bench.rigs.probes`)."""
        return []

    @classmethod
    def trial_line(cls, outcome: str, s: dict) -> str:
        """One stored trial in a line of ``rig run``'s text (``s``: its summary, as stored)."""
        return (f"{outcome:10s} speed {num(s.get('contact_speed_m_s'))} m/s, "
                f"C_B {num(s.get('intensity'))}, Psi_B {num(s.get('direction_deg'), fmt='.0f')} deg "
                f"(true {num(s.get('true_direction_deg'), fmt='.0f')}), "
                f"stop {num(s.get('full_stop_after_contact_s'), 1e3, '.0f')} ms, "
                f"hover again {num(s.get('hover_again_s'))} s, "
                f"max tilt {num(s.get('max_tilt_deg'), fmt='.0f')} deg")

    def conditions(self) -> dict:
        """The trial's conditions this rig adds to the stored ones (speed, yaw, seed, ...)."""
        return {}

    def obstacle_file(self, name: str, text: str) -> str:
        """Write a generated obstacle URDF (atomically: parallel trials may write the same one)."""
        path = self.workdir / name
        write_atomic(path, text.encode())
        return str(path)

    def built_obstacle(self, name: str) -> str:
        """A built obstacle model of the workspace (``urdf/obstacles/``)."""
        return obstacle_urdf(self.urdf_dir, name)


class ApproachRig(Rig):
    """The robot flies into an obstacle: hover, run up, cruise, through its face at x =
    :data:`SURFACE_X_M` (subclasses place the obstacle and choose the yaw in :meth:`place`)."""

    def build(self) -> None:
        self.place()
        c = self.scenario.conditions
        approach = math.radians(c.approach_angle_deg)
        direction = (math.cos(approach), math.sin(approach), 0.0)
        # Aimed at the obstacle's face at the trial's lateral offset, whatever the approach angle
        # (the face's normal is +x): the cage's reach across it says where the centre is then.
        reach = cage_reach(self.spec, self.yaw, 0.0)
        contact_point = (SURFACE_X_M - reach - APPROACH_STANDOFF_M, self.lateral, c.height_m)
        cruise_m = c.cruise_s * self.speed  # (a time: the position loop settles in time, whatever the speed)
        run_up = c.run_up_m + cruise_m
        self.start = tuple(p - run_up * d for p, d in zip(contact_point, direction))
        warm = self.scenario.trials.warm_start
        self.mission = Approach(self.start, contact_point, direction, self.speed, self.yaw, cruise_m, warm=warm)
        if warm:  # put where the cruise starts, at speed
            self.start = tuple(p - cruise_m * d for p, d in zip(contact_point, direction))
            self.start_velocity = tuple(self.speed * d for d in direction)
        self.direction = direction
        self.t_contact_planned = self.mission.t_contact_planned
        self.t_arrival_planned = self.mission.t_travelled(self.arrival_distance_m(contact_point, direction))
        self.mission_start_s = max(0.0, self.mission.t_start)  # (a warm start is in its cruise at t = 0)

    def place(self) -> None:
        """Put the obstacle in :attr:`obstacles` and set :attr:`yaw`."""
        raise NotImplementedError

    def arrival_distance_m(self, contact_point, direction) -> float:
        """How far past the planned contact point the cage meets the obstacle, along the approach:
        a face at x = :data:`SURFACE_X_M` (the cage's reach along x is the plan's), the standoff
        over the approach's cosine (a rig whose obstacle is not a plane says otherwise)."""
        return APPROACH_STANDOFF_M / max(direction[0], 1e-9)

    def probes(self) -> list[Probe]:
        return [FullStop(self.direction)]
