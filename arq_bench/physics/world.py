"""A PyBullet world with the floor, the rig's obstacles and one ARQ, stepped at a fixed rate.

The world owns the client and the vehicle's body: loading (with the URDF's own inertia),
deterministic engine settings, PyBullet's default damping switched off (it quietly slows a
flying body), the cage's contact parameters, the rotors, and the compliant arms. It knows
nothing of the onboard software: it takes normalized motor commands and gives back states.

Under model uncertainty it flies a drawn robot (``draw``, :mod:`arq_bench.uncertainty`): the
drawn spec for everything the physics reads, and the drawn masses, centres of mass and inertias
written into the ``<inertial>`` of its frame-less copy of the URDF before loading; the URDF
itself (and its shape) is the nominal spec's, and :meth:`World.model_mass_properties` gives the
nominal model's mass properties, which the onboard software is configured from.

Rotor wrench. The thrust of each rotor acts on its sliding arm at the rotor frame, along body
z, and the drag torque about body z. A prismatic joint along a horizontal arm transmits every
force component across the arm axis and every torque, and thrust has no component along the
arm, so the same force at the same point applied to the base gives the same generalized
forces (the Jacobians of the point on the slider and on the base differ only in the column of
the joint coordinate, which multiplies a zero axial component). The world therefore applies
the net rotor wrench to the base in two calls per step, with each rotor's moment arm moved in
by its arm's compression: thrust moves with the arm, at a fraction of the cost of four
forces on four links (tests/physics/test_world.py checks the equivalence).

Rotor drag (``fidelity.rotor_drag``). Each rotor pushes back against the air's velocity in its
plane, ``f_i = -k_d omega_i v_perp`` (body frame; Faessler, Franchi & Scaramuzza 2018, per rotor as
in RotorPy), at the rotor: so it also pitches the body (the rotors sit above the centre of mass).
:meth:`World.set_rotor_drag` sets it from a state read (the step loop does at every inner-loop
tick), and every step applies it with the thrust until the next, as the motor commands are held;
the velocity the rotors see is the base's (the body's turning adds a few per cent at the rotors).
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

from ..files import write_atomic
from ..model.frames import fixed_frames
from ..spec import PrototypeSpec
from ..spec.schema import GRAVITY_M_S2
from ..stamp import fresh_urdf, read_metadata
from ..uncertainty import Draw, link_inertials, set_inertials, urdf_mass_properties
from ..workspace import urdf_dir_for
from .arm import CompliantArms
from .client import connect, load_urdf, pb
from .contacts import Contact, from_pybullet
from .free_flight import FreeFlightBody, _vehicle_inertia
from .rotors import ElectricMotor, ElectricRotors, RotorModel, Rotors
from .schedule import Schedule

GRAVITY = GRAVITY_M_S2
CONTACT_ERP = 0.01
"""How much of a rigid contact's penetration PyBullet's solver removes per step (its contactERP;
the cage's contacts have their own, from contact.stiffness_n_m and damping_n_s_m). The removal
is a velocity: PyBullet's default adds enough of it to a rigid part's impact to throw a robot
dropped at a 20° roll over its far cage, where a plastic impact does not (docs/fidelity.md,
"The drop rig"); 0.01 still clears a resting penetration within a second."""
CLEARANCE_MARGIN_M = 0.05
"""Air the clearance check leaves beyond the vehicle's bounding sphere (PyBullet reports contact
points a little before the shapes touch)."""
CLEAR_HORIZON_STEPS = 20
"""Most steps one clearance check vouches for."""
FREE_ENTER_STEPS = 10
"""The vehicle goes over to the rigid free-flight body only when the clearance vouches for at
least this many more steps (so that it does not hand over and back at every check)."""
FREE_LEAVE_STEPS = 2
"""... and comes back to the articulated body this many steps before the clearance runs out."""


@dataclass(frozen=True)
class Obstacle:
    """An obstacle URDF placed in the world (yaw about z)."""

    urdf: str
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    yaw: float = 0.0
    fixed: bool = True


class VehicleState(NamedTuple):
    """The true state of the vehicle: centre of mass, body orientation, body rates.

    (A NamedTuple: made at every inner-loop tick, where a frozen dataclass costs microseconds.)
    """

    t_s: float
    position: tuple[float, float, float]
    quaternion_wxyz: tuple[float, float, float, float]
    velocity: tuple[float, float, float]
    rates_body: tuple[float, float, float]
    rotation_rows: tuple[tuple[float, float, float], ...]  # R, body to world


_new_tuple = tuple.__new__
"""A NamedTuple made from a tuple of its fields without its ``__new__``'s Python frame (per-step records)."""


def obstacle_urdf(urdf_dir: str | Path, name: str) -> str:
    """The path of a built obstacle model (``urdf build`` writes them into ``urdf/obstacles/``)."""
    return str(Path(urdf_dir) / "obstacles" / name)


def _quat_rows(x, y, z, w):
    return ((1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)),
            (2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)),
            (2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)))


_FRAMES: dict[bytes, dict] = {}


def _frames_of(urdf: Path) -> dict:
    """:func:`~arq_bench.model.frames.fixed_frames` of a URDF, parsed once per content (every
    trial's world reads them; the file is some 50 kB of XML)."""
    key = hashlib.sha1(str(Path(urdf).resolve()).encode() + b"\0" + Path(urdf).read_bytes()).digest()
    frames = _FRAMES.get(key)
    if frames is None:
        if len(_FRAMES) >= 16:
            _FRAMES.clear()
        frames = _FRAMES[key] = fixed_frames(urdf)
    return dict(frames)  # (the frames are frozen; the mapping is the caller's)


def load_without_frames(urdf: Path, frames: set[str], client: int, position, yaw: float,
                        inertials: dict | None = None) -> int:
    """Load a URDF without the given fixed frame links (from a copy with mesh paths made absolute,
    written once per content: see :func:`_frameless_copy`); ``inertials`` (link name to
    :class:`~arq_bench.cad.mass.MassProperties`) replace those links' ``<inertial>`` in the copy."""
    path = _frameless_copy(Path(urdf), frames, inertials)
    try:
        return load_urdf(path, client, basePosition=position, baseOrientation=pb.getQuaternionFromEuler((0, 0, yaw)))
    finally:
        if inertials:  # one trial's robot: not kept
            Path(path).unlink(missing_ok=True)


def _frameless_copy(urdf: Path, frames: set[str], inertials: dict | None = None) -> str:
    """The copy's path, named by what it is made from (the file's place and bytes, the frames
    left out, the inertials put in) and kept (a few tens of kB; a forked worker never runs atexit),
    so that it is written once and PyBullet, which remembers a file by its path, never reads a
    stale one. A copy with ``inertials`` (a drawn robot, one per trial) is named for this process
    too, for its loader to delete once loaded."""
    import os
    import tempfile
    import xml.etree.ElementTree as ET

    text = urdf.read_bytes()
    drawn = json.dumps({k: [m.mass, m.com, m.inertia] for k, m in sorted((inertials or {}).items())})
    digest = hashlib.sha1(str(urdf.resolve()).encode() + b"\0" + text + b"\0"
                          + "\0".join(sorted(frames)).encode() + b"\0" + drawn.encode()).hexdigest()[:16]
    owner = f"_{os.getpid()}" if inertials else ""
    path = Path(tempfile.gettempdir()) / "arq_bench_urdf" / f"{urdf.stem}_{digest}{owner}.urdf"
    if path.exists():
        return str(path)
    root = ET.fromstring(text)
    for link in [e for e in root.findall("link") if e.get("name") in frames]:
        root.remove(link)
    for joint in [e for e in root.findall("joint") if e.find("child").get("link") in frames]:
        root.remove(joint)
    for mesh in root.iter("mesh"):
        mesh.set("filename", str((urdf.parent / mesh.get("filename")).resolve()))
    if inertials:
        set_inertials(root, inertials)
    write_atomic(path, ET.tostring(root, encoding="unicode").encode())  # (parallel workers may race)
    return str(path)


class World:
    """One client, one vehicle, its obstacles; ``step()`` advances one physics step."""

    def __init__(self, spec: PrototypeSpec, variant: str = "compliant", urdf_dir: str | Path | None = None,
                 obstacles: tuple[Obstacle, ...] = (), start_position=(0.0, 0.0, 1.0), start_yaw: float = 0.0,
                 physics_hz: float | None = None, gui: bool = False, floor: bool = True,
                 hover_start: bool = True, free_flight: bool = False, start_velocity=(0.0, 0.0, 0.0),
                 draw: Draw | None = None):
        # Under uncertainty the robot flown is the draw's (its spec, and its masses in the
        # URDF's inertials); the URDF, and the software's model, are the nominal spec's.
        self.model_spec = spec
        if draw is not None:
            if draw.nominal.canonical_json != spec.canonical_json:
                raise ValueError("World: the draw is of another spec")
            spec = draw.spec
        self.spec = spec
        self.arm_specs: tuple[PrototypeSpec, ...] = draw.arm_specs if draw is not None else (spec,) * spec.arm_count
        """Each arm's robot (arm 1 first): the spec its shock absorber, Hall chain and cage contact are
        of (a draw's arms, each its own parts; else :attr:`spec`, every arm alike)."""
        self.schedule = Schedule.from_spec(spec, physics_hz)
        self.dt = self.schedule.dt_s
        self.t = 0.0
        self.steps = 0
        self.urdf_dir = urdf_dir = Path(urdf_dir) if urdf_dir else urdf_dir_for(spec.source_path)
        urdf = fresh_urdf(self.model_spec, variant, urdf_dir)
        self._ctx = connect(gui, reuse=True)
        self.client = c = self._ctx.__enter__()
        pb.setPhysicsEngineParameter(fixedTimeStep=self.dt, deterministicOverlappingPairs=1, contactERP=CONTACT_ERP,
                                     physicsClientId=c)
        pb.setGravity(0, 0, -GRAVITY, physicsClientId=c)
        if floor:
            self.floor = load_urdf(obstacle_urdf(urdf_dir, "floor.urdf"), c, useFixedBase=True)
        self.obstacle_models = tuple(obstacles)
        """The obstacles as placed (their URDFs, positions, yaws), in the order of :attr:`obstacles`."""
        self.obstacles = [
            load_urdf(o.urdf, c, basePosition=o.position,
                      baseOrientation=pb.getQuaternionFromEuler((0, 0, o.yaw)), useFixedBase=o.fixed)
            for o in obstacles
        ]
        # The fixed frame links (rotor, Hall, magnet: massless markers) are left out of what
        # PyBullet steps: 12 links fewer; their poses are read from the file instead. (Not
        # URDF_MERGE_FIXED_LINKS: PyBullet 3.2.7 then drops the merged links' inertial offsets,
        # putting each arm's mass at its joint.)
        self.urdf = urdf
        self.frames = _frames_of(urdf)
        self._inertials = link_inertials(read_metadata(urdf) or {}, draw.nominal, draw.values) if (
            draw is not None and draw.inertial) else {}
        self.body = load_without_frames(urdf, set(self.frames), c, start_position, start_yaw, self._inertials)
        if any(start_velocity):  # (a vehicle already in flight: a warm-started approach)
            pb.resetBaseVelocity(self.body, start_velocity, (0.0, 0.0, 0.0), physicsClientId=c)
        self._links = {pb.getJointInfo(self.body, j, physicsClientId=c)[12].decode(): j
                       for j in range(pb.getNumJoints(self.body, physicsClientId=c))}
        sliding = [i for i in range(spec.arm_count) if f"arm_{i + 1}" in self._links and pb.getJointInfo(
            self.body, self._links[f"arm_{i + 1}"], physicsClientId=c)[2] == pb.JOINT_PRISMATIC]
        self.arm_joints = [self._links[f"arm_{i + 1}"] for i in sliding]
        self._configure_contact()
        self._measure_geometry()
        model = RotorModel.from_spec(spec)
        thrust0 = self.mass_kg * GRAVITY / spec.arm_count if hover_start else 0.0
        # (The rotors' own wrench: rotors at their nominal places.)
        self.rotors = (ElectricRotors(model, ElectricMotor.from_spec(spec, model), self.dt, thrust0, self._rotor_xy)
                       if spec.fidelity.motor_electrical else
                       Rotors(model, self.dt, initial_thrust_n=thrust0, positions_xy=self._rotor_xy))
        self._drag_k = spec.rotors.drag_coefficient_kg_rad if spec.fidelity.rotor_drag else 0.0
        self.rotor_drag: tuple | None = None
        """The rotors' drag force and its moment about the base's centre of mass (base inertial frame),
        as last set by :meth:`set_rotor_drag`; None: none."""
        # The arms' spring-damper-hard-stop model (it also switches off PyBullet's damping on
        # the whole body and its joint motors and limits).
        self.arms = CompliantArms(c, self.body, self.arm_joints, tuple(self.arm_specs[i].springs for i in sliding),
                                  spec.geometry.stroke_m, dt=self.dt)
        self.compression = (0.0,) * spec.arm_count
        self.compression_active = False
        self.arm_angles_rad = tuple(math.radians(a) for a in spec.geometry.arm_angles_deg)
        self._setup_clearance(obstacles, floor)
        self._slabs = self._find_slabs()
        # Free flight as one rigid body (arq_bench/physics/free_flight.py), where it is exact:
        # fixed obstacles only, and a preload that holds each arm on its stop under the largest
        # push along it that free flight can make (the sliding mass at the largest acceleration).
        self.free = False
        arm_mass = max((pb.getDynamicsInfo(self.body, j, physicsClientId=c)[0] for j in self.arm_joints), default=0.0)
        self._holds = arm_mass * self._a_max <= min(s.springs.preload_n for s in self.arm_specs)
        self._ff = (FreeFlightBody(c, self.body, self.dt, GRAVITY)
                    if free_flight and self._gated and self.arm_joints and self._holds else None)
        self.free_steps = 0
        self._link_masses: list[float] | None = None
        self._drives: dict[int, int] = {}

    # -- set-up ---------------------------------------------------------------------------
    def _configure_contact(self) -> None:
        c, b = self.client, self.body
        # The cage rides on the arm links (sliding, or fixed on the rigid robot); contact
        # parameters are per link, so the centre body keeps PyBullet's stiff default; each arm's
        # cage is of its own arm's spec (a drawn robot's arms, each its own parts).
        cage_links = [(self._links[n], self.arm_specs[int(n.split("_")[1]) - 1].contact) for n in self._links
                      if n.startswith("arm_")]
        for link, contact in cage_links:
            pb.changeDynamics(b, link, lateralFriction=contact.friction, restitution=contact.restitution,
                                  contactStiffness=contact.stiffness_n_m, contactDamping=contact.damping_n_s_m,
                                  physicsClientId=c)

    def _measure_geometry(self) -> None:
        """Mass, the base's inertial frame, and the rotor positions from the loaded model."""
        c, b = self.client, self.body
        dyn = pb.getDynamicsInfo(b, -1, physicsClientId=c)
        self.mass_kg = dyn[0] + sum(pb.getDynamicsInfo(b, j, physicsClientId=c)[0]
                                    for j in range(pb.getNumJoints(b, physicsClientId=c)))
        # Base inertial frame relative to the body (URDF base) frame.
        self._inertial_offset = dyn[3]
        self._inertial_orn = dyn[4]
        self._inertial_rows = _quat_rows(*dyn[4])
        self._inertial_inv_orn = pb.invertTransform((0, 0, 0), dyn[4])[1]
        self._inertial_is_body = max(abs(v) for v in dyn[4][:3]) < 1e-12
        # Rotor positions and arm axes in the base's inertial frame (where forces are applied).
        inv_pos, inv_orn = pb.invertTransform(dyn[3], dyn[4])
        self._rotor_p = []  # 3-D, in the inertial frame
        self._arm_axis = []
        r = self._inertial_rows  # R: inertial -> body; body -> inertial is R^T
        for i in range(self.spec.arm_count):
            in_body = self.frames[f"rotor_{i + 1}"].position_in_base
            p, _ = pb.multiplyTransforms(inv_pos, inv_orn, in_body, (0, 0, 0, 1))
            self._rotor_p.append(tuple(p))
            a = math.radians(self.spec.geometry.arm_angles_deg[i])
            ca, sa = math.cos(a), math.sin(a)
            self._arm_axis.append(tuple(r[0][k] * ca + r[1][k] * sa for k in range(3)))
        self._rotor_xy = [(p[0], p[1]) for p in self._rotor_p]
        self._arm_axis_xy = [(a[0], a[1]) for a in self._arm_axis]
        self._z_in_inertial = (r[2][0], r[2][1], r[2][2])

    def _setup_clearance(self, obstacles: tuple[Obstacle, ...], floor: bool) -> None:
        """What :meth:`contacts` needs to skip the contact query while nothing can touch: the
        radius of a sphere about the centre of mass that holds every collision shape of the
        vehicle in any orientation (from its links' bounding boxes as loaded; arms only shorten),
        the bounding boxes of the fixed obstacles and the floor, and the largest acceleration
        the vehicle can have in free flight (every rotor at the cap, plus gravity)."""
        c, b = self.client, self.body
        com = pb.getBasePositionAndOrientation(b, physicsClientId=c)[0]
        radius = 0.0
        for link in range(-1, pb.getNumJoints(b, physicsClientId=c)):
            lo, hi = pb.getAABB(b, link, physicsClientId=c)
            for corner in ((x, y, z) for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])):
                radius = max(radius, math.dist(corner, com))
        self._bound_r = radius + CLEARANCE_MARGIN_M
        boxes = []
        ids = ([self.floor] if floor else []) + [i for i, o in zip(self.obstacles, obstacles) if o.fixed]
        for body in ids:
            for link in range(-1, pb.getNumJoints(body, physicsClientId=c)):
                boxes.append(pb.getAABB(body, link, physicsClientId=c))
        self._static_boxes = tuple((tuple(lo), tuple(hi)) for lo, hi in boxes)
        # A moving obstacle could come to the vehicle: then every step is queried.
        self._gated = all(o.fixed for o in obstacles)
        self._a_max = self.spec.arm_count * self.spec.rotor_thrust_limits_n[1] / self.mass_kg + GRAVITY
        self._clear_until = -1

    def _find_slabs(self) -> dict[tuple[int, int], tuple[tuple[float, float, float], tuple[float, float, float]]]:
        """The fixed obstacles' boxes wider and taller than the vehicle (the second largest side, in the
        box's own frame, above the diameter of the sphere that holds the vehicle): a wall, a plate, which
        the vehicle meets from one side only and cannot reach around. (body, link) -> the box's thin
        axis (unit, world frame) and its centre (world frame)."""
        c = self.client
        out = {}
        for body, model in zip(self.obstacles, self.obstacle_models):
            if not model.fixed:
                continue
            for link in range(-1, pb.getNumJoints(body, physicsClientId=c)):
                for shape in pb.getCollisionShapeData(body, link, physicsClientId=c):
                    sides = shape[3]
                    if shape[2] != pb.GEOM_BOX or sorted(sides)[1] <= 2 * self._bound_r:
                        continue
                    frame = (pb.getBasePositionAndOrientation(body, physicsClientId=c) if link < 0 else
                             pb.getLinkState(body, link, physicsClientId=c)[:2])
                    centre, orn = pb.multiplyTransforms(frame[0], frame[1], shape[5], shape[6])
                    rows = pb.getMatrixFromQuaternion(orn)
                    k = min(range(3), key=lambda i: sides[i])
                    out[body, link] = ((rows[k], rows[3 + k], rows[6 + k]), tuple(centre))
        return out

    def slab(self, body: int, link: int = -1):
        """This link of an obstacle as a slab (:meth:`_find_slabs`: its thin axis and centre, world
        frame), or None when it is not one."""
        return self._slabs.get((body, link))

    def _update_clearance(self, pos, vel) -> None:
        """From a state read: until which step no contact is possible (the centre of mass moves
        at most (|v| + a_max t) t)."""
        px, py, pz = pos
        gap = math.inf
        for (lx, ly, lz), (hx, hy, hz) in self._static_boxes:
            dx = lx - px if px < lx else (px - hx if px > hx else 0.0)
            dy = ly - py if py < ly else (py - hy if py > hy else 0.0)
            dz = lz - pz if pz < lz else (pz - hz if pz > hz else 0.0)
            d = math.sqrt(dx * dx + dy * dy + dz * dz)
            if d < gap:
                gap = d
        gap -= self._bound_r
        if gap <= 0.0:
            self._clear_until = -1
            return
        if gap == math.inf:  # nothing in the world to touch
            self._clear_until = self.steps + CLEAR_HORIZON_STEPS
            return
        dt = self.dt
        v = math.sqrt(vel[0] * vel[0] + vel[1] * vel[1] + vel[2] * vel[2])
        reach = (v + self._a_max * CLEAR_HORIZON_STEPS * dt) * dt  # per step, over the horizon
        k = min(CLEAR_HORIZON_STEPS, int(gap / reach))
        self._clear_until = self.steps + k

    def contacts(self) -> tuple[Contact, ...]:
        """The vehicle's contact points after the last step, or none without asking PyBullet
        when the clearance gate (:meth:`advance_clearance`) proved that nothing can touch yet."""
        if self.free or self.steps <= self._clear_until:
            return ()
        points = pb.getContactPoints(self.body, physicsClientId=self.client)  # (keyword: see physics/client.py)
        return from_pybullet(points) if points else ()

    def touching(self, bodies) -> tuple[Contact, ...]:
        """The vehicle's contact points with these bodies now, asked of PyBullet whatever the
        clearance check says (for measurements outside the step loop's hot path)."""
        self.sync_articulated()
        c, b = self.client, self.body
        return tuple(x for o in bodies for x in from_pybullet(pb.getContactPoints(b, o, physicsClientId=c)))

    def lowest_point(self) -> float:
        """Height of the vehicle's lowest point (the bottom of its collision shapes' boxes), m."""
        self.sync_articulated()
        c, b = self.client, self.body
        return min(pb.getAABB(b, link, physicsClientId=c)[0][2] for link in range(-1, pb.getNumJoints(b, c)))

    def vehicle_com(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """Position and velocity of the whole vehicle's centre of mass (every link), world frame."""
        self.sync_articulated()
        c, b = self.client, self.body
        if self._link_masses is None:
            links = range(-1, pb.getNumJoints(b, c))
            self._link_masses = [pb.getDynamicsInfo(b, j, physicsClientId=c)[0] for j in links]
        pos, _ = pb.getBasePositionAndOrientation(b, c)
        vel, _ = pb.getBaseVelocity(b, c)
        m0 = self._link_masses[0]
        mass, p, v = m0, [m0 * x for x in pos], [m0 * x for x in vel]
        for j, mj in enumerate(self._link_masses[1:]):
            ls = pb.getLinkState(b, j, computeLinkVelocity=1, computeForwardKinematics=1, physicsClientId=c)
            mass += mj
            p = [a + mj * x for a, x in zip(p, ls[0])]
            v = [a + mj * x for a, x in zip(v, ls[6])]
        return tuple(x / mass for x in p), tuple(x / mass for x in v)

    def arm_positions(self) -> tuple[float, ...]:
        """Each compliant arm's joint position (its compression, m) as PyBullet holds it now."""
        if self.free or not self.arm_joints:
            return (0.0,) * len(self.arm_joints)
        return tuple(s[0] for s in pb.getJointStates(self.body, self.arm_joints, self.client))

    def move_obstacle(self, index: int, position, max_force_n: float) -> None:
        """Drive a free obstacle (``fixed=False``) to a position, as a fixed constraint that pulls
        with at most ``max_force_n`` (a rig's moving board); its orientation stays as placed."""
        c = self.client
        cid = self._drives.get(index)
        if cid is None:
            body = self.obstacles[index]
            _, orn = pb.getBasePositionAndOrientation(body, physicsClientId=c)
            cid = self._drives[index] = pb.createConstraint(body, -1, -1, -1, pb.JOINT_FIXED, (0, 0, 0), (0, 0, 0),
                                                            position, childFrameOrientation=orn, physicsClientId=c)
        pb.changeConstraint(cid, position, maxForce=max_force_n, physicsClientId=c)

    def obstacle_pose(self, index: int) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
        """Where obstacle ``index`` is now: its base's position and orientation (x, y, z, w), world
        frame (a pure read, for a replay of a moving obstacle)."""
        return pb.getBasePositionAndOrientation(self.obstacles[index], physicsClientId=self.client)

    @property
    def base_inertial_offset(self) -> tuple[float, float, float]:
        """Where the base's centre of mass (the position :meth:`state` reports) is in the base's
        URDF frame (m): a replay poses the URDF's links from it."""
        return tuple(self._inertial_offset)

    def cage_friction(self, obstacle: int) -> float:
        """The friction coefficient PyBullet applies between a cage and ``obstacle`` (a body id):
        Bullet combines two bodies' lateral friction by their product, so it is the spec's
        ``contact.friction`` times the obstacle's own: 1 for the obstacles arq-bench builds
        (``model/obstacles.py``), so the spec's number; PyBullet's default 0.5 for a URDF that sets none."""
        arm = next(j for n, j in self._links.items() if n.startswith("arm_"))
        mine = pb.getDynamicsInfo(self.body, arm, physicsClientId=self.client)[1]
        return mine * pb.getDynamicsInfo(obstacle, -1, physicsClientId=self.client)[1]

    def mass_properties(self):
        """Mass (kg) and inertia about the centre of mass in the body frame (3x3, kg m²) of the
        vehicle as loaded, arms at full length."""
        import numpy as np

        mass, _, inertia_bif = _vehicle_inertia(self.client, self.body)
        r = np.array(self._inertial_rows)  # inertial -> body
        return mass, r @ inertia_bif @ r.T

    def model_mass_properties(self):
        """The mass (kg) and inertia (body frame, about the centre of mass) the onboard controller
        is given: the nominal URDF's. They are the loaded robot's unless a draw changed its masses
        (the software is configured from the model, not from the robot drawn)."""
        if not self._inertials:
            return self.mass_properties()
        import xml.etree.ElementTree as ET

        mp = urdf_mass_properties(ET.parse(self.urdf).getroot(), exclude=set(self.frames))
        return mp.mass, mp.inertia_matrix

    # -- stepping -------------------------------------------------------------------------
    def command(self, u) -> None:
        """Normalized motor commands in [0, 1] (1 = PWM cap)."""
        self.rotors.command(u)

    def set_rotor_drag(self, state: VehicleState) -> None:
        """Set the rotors' drag from a state read (held until the next call; see the module docstring)."""
        k = self._drag_k
        if k == 0.0:
            return
        r, v = state.rotation_rows, state.velocity
        # The base's velocity in the body frame, and each rotor's in-plane share of it.
        vx = r[0][0] * v[0] + r[1][0] * v[1] + r[2][0] * v[2]
        vy = r[0][1] * v[0] + r[1][1] * v[1] + r[2][1] * v[2]
        ri = self._inertial_rows  # inertial -> body; a body vector b is sum_j ri[j][k] b_j in the inertial frame
        ux, uy, uz = (ri[0][0] * vx + ri[1][0] * vy, ri[0][1] * vx + ri[1][1] * vy, ri[0][2] * vx + ri[1][2] * vy)
        # Each rotor's force is -k w_i u: the sum is -k (sum w_i) u, its moment (sum w_i p_i) x (-k u).
        w0, w1, w2, w3 = self.rotors.omega
        (p0x, p0y, p0z), (p1x, p1y, p1z), (p2x, p2y, p2z), (p3x, p3y, p3z) = self._rotor_p
        sx = w0 * p0x + w1 * p1x + w2 * p2x + w3 * p3x
        sy = w0 * p0y + w1 * p1y + w2 * p2y + w3 * p3y
        sz = w0 * p0z + w1 * p1z + w2 * p2z + w3 * p3z
        gx, gy, gz = -k * ux, -k * uy, -k * uz
        s = w0 + w1 + w2 + w3
        self.rotor_drag = ((s * gx, s * gy, s * gz), (sy * gz - sz * gy, sz * gx - sx * gz, sx * gy - sy * gx))

    def _compressed_wrench(self) -> tuple[float, float, float, float]:
        """The rotors' net wrench with each thrust moved in along its arm by the compression."""
        return self.rotors.net_wrench([(x - q * ax, y - q * ay) for (x, y), (ax, ay), q in
                                       zip(self._rotor_xy, self._arm_axis_xy, self.compression)])

    def _apply_rotor_wrench(self, h: float | None = None) -> None:
        """Net thrust along body z and the rotor moments, on the base, in one or two calls.

        The roll and pitch moments of the thrusts are made by applying the net thrust at its
        centre of thrust (a force along z at (x, y) has moment (y F, -x F, 0)); a second call
        adds the yaw (drag) torque when there is any. With rotor drag, the force and the moment
        about the centre of mass go in two calls."""
        rot = self.rotors
        total, mx, my, yaw = self._compressed_wrench() if self.compression_active else rot.wrench
        c, b = self.client, self.body
        zx, zy, zz = self._z_in_inertial
        if self.rotor_drag is not None and self._inertial_is_body:
            (dfx, dfy, dfz), (dmx, dmy, dmz) = self.rotor_drag
            force, moment = (dfx, dfy, total + dfz), (mx + dmx, my + dmy, yaw + dmz)
            if self.free:
                self._ff.apply(force, moment)
                return
            pb.applyExternalForce(b, -1, force, (0.0, 0.0, 0.0), pb.LINK_FRAME, c)
            pb.applyExternalTorque(b, -1, moment, pb.LINK_FRAME, c)
            return
        if self._inertial_is_body:
            at = (-my / total, mx / total, 0.0) if total > 0.0 else (0.0, 0.0, 0.0)
            pb.applyExternalForce(b, -1, (0.0, 0.0, total), at, pb.LINK_FRAME, c)
            if yaw != 0.0:
                pb.applyExternalTorque(b, -1, (0.0, 0.0, yaw), pb.LINK_FRAME, c)
            return
        # General case (PyBullet turned the base's inertial frame to principal axes): the full
        # moment of each thrust t z about the centre of mass, from 3-D rotor positions.
        tx = ty = tz = 0.0
        thrusts = rot.thrusts()
        for t, p, a, q in zip(thrusts, self._rotor_p, self._arm_axis, self.compression):
            px, py, pz = p[0] - q * a[0], p[1] - q * a[1], p[2] - q * a[2]
            tx += t * (py * zz - pz * zy)
            ty += t * (pz * zx - px * zz)
            tz += t * (px * zy - py * zx)
        force, moment = (zx * total, zy * total, zz * total), (tx + zx * yaw, ty + zy * yaw, tz + zz * yaw)
        if self.rotor_drag is not None:
            (dfx, dfy, dfz), (dmx, dmy, dmz) = self.rotor_drag
            force = (force[0] + dfx, force[1] + dfy, force[2] + dfz)
            moment = (moment[0] + dmx, moment[1] + dmy, moment[2] + dmz)
        if self.free:
            self._ff.apply(force, moment)
            return
        pb.applyExternalForce(b, -1, force, (0.0, 0.0, 0.0), pb.LINK_FRAME, c)
        pb.applyExternalTorque(b, -1, moment, pb.LINK_FRAME, c)

    def step(self) -> None:
        """One physics step (sub-stepped by the arm model while an arm moves; as one rigid body
        in free flight)."""
        if self._ff is not None:
            if self.free:
                if self.steps + FREE_LEAVE_STEPS > self._clear_until:
                    self._leave_free_flight()
            elif self.steps + FREE_ENTER_STEPS <= self._clear_until and self.arms.settled():
                self._enter_free_flight()
        self.rotors.step()
        if self.free:
            # One step of the rigid free-flight body: the arms are on their stops, so the thrusts
            # act at the nominal rotor positions (the rotors' own wrench). (The common cases
            # written out here: the physics rate.)
            ff = self._ff
            if self._inertial_is_body:
                drag = self.rotor_drag
                if drag is None:
                    ff.step_thrust(*self.rotors.wrench)
                else:  # (:meth:`_apply_rotor_wrench`'s first case)
                    total, mx, my, yaw = (self.rotors.wrench if not self.compression_active else
                                          self._compressed_wrench())
                    (dfx, dfy, dfz), (dmx, dmy, dmz) = drag
                    ff.step_wrench(dfx, dfy, total + dfz, mx + dmx, my + dmy, yaw + dmz)
            else:
                self._apply_rotor_wrench()
                ff.step()
            self.arms.t += self.dt
            self.free_steps += 1
        else:
            self.arms.step(self._apply_rotor_wrench, self._holds and self.steps <= self._clear_until)
            if self.arm_joints:
                self.compression = self.arms.compression
                self.compression_active = not self.arms.all_rest
        self.steps += 1
        self.t = self.steps * self.dt

    def place(self, position, orientation_xyzw=None, rpy=None) -> None:
        """Put the vehicle at rest with its base's centre of mass at ``position`` and its body at
        an orientation: a rig setting up its start. The orientation is the body's (as
        :meth:`state` reads it), a quaternion (x, y, z, w) or roll, pitch and yaw (rad); where
        PyBullet turned the base's inertial frame to its principal axes (a drawn robot's masses
        off the symmetric places), that frame is set turned from the body as loaded. The clearance
        check starts again from there."""
        if self.free:
            self._leave_free_flight()
        c, b = self.client, self.body
        if orientation_xyzw is None:
            orientation_xyzw = pb.getQuaternionFromEuler(rpy)
        if not self._inertial_is_body:
            orientation_xyzw = pb.multiplyTransforms((0, 0, 0), orientation_xyzw, (0, 0, 0), self._inertial_orn)[1]
        pb.resetBasePositionAndOrientation(b, position, orientation_xyzw, physicsClientId=c)
        pb.resetBaseVelocity(b, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), physicsClientId=c)
        self._clear_until = -1

    def _enter_free_flight(self) -> None:
        """Hand the vehicle over to the rigid body: the arms are held still on their outer stops."""
        c, b = self.client, self.body
        pos, orn = pb.getBasePositionAndOrientation(b, physicsClientId=c)
        vel, omega = pb.getBaseVelocity(b, physicsClientId=c)
        self._ff.take(pos, orn, vel, omega)
        self.free = True

    def sync_articulated(self) -> None:
        """In free flight: put the articulated body (what renders and what contacts are asked of)
        where the rigid one is, arms on their stops. Nothing to do otherwise."""
        if not self.free:
            return
        c, b = self.client, self.body
        pos, orn, vel, omega = self._ff.base_state()
        pb.resetBasePositionAndOrientation(b, pos, orn, physicsClientId=c)
        pb.resetBaseVelocity(b, vel, omega, physicsClientId=c)
        for j in self.arm_joints:
            pb.resetJointState(b, j, 0.0, 0.0, physicsClientId=c)

    def _leave_free_flight(self) -> None:
        """Take the vehicle back: the articulated body where the rigid one is, arms on their stops."""
        self.sync_articulated()
        self.arms.resume()
        self.free = False

    def advance_clearance(self, state: VehicleState) -> None:
        """Advance the clearance gate from a state read at this step (the step loop does, after
        its reads and before :meth:`step`): until which step no contact can happen, which
        :meth:`contacts` and the free-flight switch read. A read alone (:meth:`state`) changes
        nothing; a check that still vouches for more than two steps is kept."""
        if self._gated and self.steps + 2 >= self._clear_until:  # (the last check still vouches)
            self._update_clearance(state.position, state.velocity)

    # -- reading --------------------------------------------------------------------------
    def state(self) -> VehicleState:
        """The vehicle's true state now (a pure read)."""
        if self.free:
            pos, orn, vel, omega = self._ff.base_state()
        else:
            c, b = self.client, self.body
            pos, orn = pb.getBasePositionAndOrientation(b, c)
            vel, omega = pb.getBaseVelocity(b, c)
        if self._inertial_is_body:
            x, y, z, w = orn
        else:
            x, y, z, w = pb.multiplyTransforms((0, 0, 0), orn, (0, 0, 0), self._inertial_inv_orn)[1]
        # (_quat_rows written out, element by element: this runs at the IMU and inner-loop rates.)
        r00, r01, r02 = 1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)
        r10, r11, r12 = 2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)
        r20, r21, r22 = 2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)
        ox, oy, oz = omega
        rates = (r00 * ox + r10 * oy + r20 * oz, r01 * ox + r11 * oy + r21 * oz, r02 * ox + r12 * oy + r22 * oz)
        return _new_tuple(VehicleState, (self.t, pos, (w, x, y, z), vel, rates,
                                         ((r00, r01, r02), (r10, r11, r12), (r20, r21, r22))))

    def close(self) -> None:
        if self._ff is not None:
            self._ff.close()
            self._ff = None
        if self._ctx is not None:
            self._ctx.__exit__(None, None, None)
            self._ctx = None

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
