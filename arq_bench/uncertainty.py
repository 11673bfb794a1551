"""Model uncertainty: every toleranced number of a spec, drawn per trial from the trial's seed.

A trial *under uncertainty* flies a robot whose toleranced numbers (:mod:`arq_bench.spec.tolerance`:
written, or the default of their source) are each drawn uniformly within their ± tolerance, from a
stream of the trial's seed and the number's name alone (the same seed gives the same draw; adding
a tolerance elsewhere changes no other number's draw). A :class:`Draw` is those numbers; it is
stored with the trial and flown in two ways:

* the numbers the URDF's links are made of (:data:`~arq_bench.spec.tolerance.INERTIAL_FIELDS`:
  materials' densities, parts' and components' masses, components' positions, the jigs) change
  the links' masses, centres of mass and inertias. The URDF records what each link is made of
  (its metadata's ``inertial_contributions``: each solid with the spec fields that govern its
  mass and its place, its mass, centre of mass and inertia), so a draw is applied to the loaded
  model by recombining them (:func:`link_inertials`, the parallel-axis theorem), exactly, without
  rebuilding the URDF. The shape (geometry, collision shapes, dimensions) stays nominal;
* every other drawn number is a spec override (:attr:`Draw.spec`): springs, contact, rotors,
  Hall chain, odometry, IMU, limits. They leave the URDF as it is.

Like parts differ: the numbers of an arm's own parts (:data:`PER_ARM_FIELDS`: its shock absorber,
its Hall chain's magnet and sensor, its cage's contact) are drawn for each arm on its own
(:func:`draw_arm_values`, :attr:`Draw.arm_values`), each arm's robot a spec of its own
(:attr:`Draw.arm_specs`) that the physics reads that arm's parts from; ``parts_alike`` draws them
once for all arms (:func:`draw_values`), as before.

The onboard software stays configured from the nominal spec and the nominal URDF (its mass,
inertia and rotor constants, :meth:`arq_bench.physics.world.World.model_mass_properties`), as a
real robot's software is configured from its model; the bench calibration of the Hall chain is
measured on the drawn robot, as it would be on a real one.

A drawn robot is a built one, not a design: it is checked like any spec (bounds, plausible ranges,
the checks across fields: one that could not be built refuses the campaign, naming its seed), but
for the one margin a design must keep and a built robot has or has not, the Hall chain's tared rest
reading below the threshold (:meth:`arq_bench.parts.hall.HallFigures.problem`; the nominal spec is
refused for it). Such a robot is flown, as the real one from that batch would be, and its trial
records what its detector does (``false_detection`` when it fires before any contact,
:mod:`arq_bench.rigs.outcome`).

A :class:`Draw` may also be given its numbers (``values``), as the sensitivity study sets them
at its sample points.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import math
import zlib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from .errors import ArqError
from .spec import PrototypeSpec, load_spec
from .spec.tolerance import INERTIAL_FIELDS, Tolerance, default_tolerance, matches, never_drawn

STREAM = b"uncertainty"
"""Mixed into each draw's seed, so that the draws are independent of the trial's other streams
(its variation, its sensor noise)."""

Value = float | tuple[float, ...]


@dataclass(frozen=True)
class Uncertain:
    """One toleranced number of a spec: where it is, its value, its tolerance and where it acts."""

    field: str
    value: Value
    tolerance: Tolerance
    source: str
    unit: str

    @property
    def inertial(self) -> bool:
        """Whether it is one of the numbers the URDF's links are made of."""
        return matches(self.field, INERTIAL_FIELDS)

    @property
    def entries(self) -> tuple[float, ...]:
        return self.value if isinstance(self.value, tuple) else (self.value,)

    def bounds(self) -> list[tuple[float, float]]:
        """The interval each entry is drawn from."""
        return [(v - self.tolerance.half_width(v), v + self.tolerance.half_width(v)) for v in self.entries]

    def at(self, entries) -> Value:
        """This number with the given entries (a float for a scalar)."""
        entries = [float(e) for e in entries]
        return tuple(entries) if isinstance(self.value, tuple) else entries[0]


def _field_meta(spec: PrototypeSpec, where: str) -> tuple[Any, dict]:
    """The value of a dotted field of the spec and its schema metadata."""
    node: Any = spec
    meta: dict = {}
    for key in where.split("."):
        if dataclasses.is_dataclass(node):
            f = next(f for f in dataclasses.fields(node) if f.name == key)
            meta = dict(f.metadata)
            node = getattr(node, key)
        else:
            node = node[key]
    return node, meta


def number(spec: PrototypeSpec, where: str) -> Value:
    """The value of the number at a dotted field path (``components.battery.mass_kg``)."""
    value = _field_meta(spec, where)[0]
    return tuple(float(v) for v in value) if isinstance(value, tuple) else float(value)


@dataclass(frozen=True)
class SpecContent:
    """What a spec's uncertain numbers and its drawn robots are made of, as a cache key: its file
    (a draw is loaded from it), its values (``canonical_json``) and every number's provenance (its
    source and tolerance, which the values' hash leaves out); never the object's identity."""

    source_path: str
    values: str
    provenance: tuple

    @classmethod
    def of(cls, spec: PrototypeSpec) -> SpecContent:
        return cls(spec.source_path, spec.canonical_json, tuple(sorted(spec.provenance.items(), key=lambda i: i[0])))


_NUMBERS: dict[SpecContent, tuple[Uncertain, ...]] = {}


def _uncertain_numbers(spec: PrototypeSpec) -> tuple[Uncertain, ...]:
    out = []
    for where, prov in spec.provenance.items():
        value, meta = _field_meta(spec, where)
        if value is None or isinstance(value, int):
            continue  # whole numbers are never drawn (the loader refuses a tolerance on one)
        tol = prov.tolerance or default_tolerance(where, prov.source)
        if tol is None:
            continue
        value = tuple(float(v) for v in value) if isinstance(value, tuple) else float(value)
        if tol.default:
            tol = _fitted(tol, value, meta, plausible=not prov.beyond_plausible)
        if all(tol.half_width(v) == 0.0 for v in (value if isinstance(value, tuple) else (value,))):
            continue
        out.append(Uncertain(where, value, tol, prov.source, meta.get("unit", "")))
    return tuple(sorted(out, key=lambda u: u.field))


def uncertain_numbers(spec: PrototypeSpec) -> tuple[Uncertain, ...]:
    """Every number of the spec that is drawn under uncertainty, by field path.

    A default tolerance that would take a number past its bounds or its plausible range is
    narrowed, symmetrically, to the widest that keeps it inside (a written one that would is
    refused when the spec is loaded)."""
    key = SpecContent.of(spec)
    if key not in _NUMBERS:
        if len(_NUMBERS) >= 32:
            _NUMBERS.clear()
        _NUMBERS[key] = _uncertain_numbers(spec)
    return _NUMBERS[key]


def _fitted(tol: Tolerance, value: Value, meta: dict, plausible: bool) -> Tolerance:
    """The widest tolerance not beyond ``tol`` that keeps every entry inside its limits."""
    lows = [meta[k] for k in ("gt", "ge") if k in meta]
    highs = [meta[k] for k in ("lt", "le") if k in meta]
    if plausible and "plausible" in meta:
        lows.append(meta["plausible"][0])
        highs.append(meta["plausible"][1])
    strict = ("gt" in meta or "lt" in meta)
    scale = 1.0
    for v in value if isinstance(value, tuple) else (value,):
        h = tol.half_width(v)
        if h == 0.0:
            continue
        room = min([v - lo for lo in lows] + [hi - v for hi in highs] + [h])
        if room < h:
            scale = min(scale, max(room, 0.0) / h * (1 - 1e-9 if strict else 1.0))
    if scale == 1.0:
        return tol
    if tol.relative is not None:
        return Tolerance(relative=tol.relative * scale, default=True)
    return Tolerance(absolute=tol.absolute * scale, default=True)


def tolerance_digest(spec: PrototypeSpec, parts_alike: bool = False) -> str:
    """A short hash of what is drawn and how far, and of which numbers are drawn per arm (none with
    ``parts_alike``): a campaign under uncertainty is tied to it."""
    table: list = [(u.field, u.tolerance.relative, u.tolerance.absolute) for u in uncertain_numbers(spec)]
    if not parts_alike:
        table.append(("per arm", list(own_numbers(spec))))
    return hashlib.sha256(json.dumps(table).encode()).hexdigest()[:16]


PER_ARM_FIELDS = (
    "springs.stiffness_n_m", "springs.damping_n_s_m", "springs.preload_n",
    "hall.magnet_remanence_t", "hall.sensitivity_v_per_t", "hall.quiescent_fraction",
    "hall.output_min_v", "hall.output_max_v", "hall.noise_rms_v",
    "contact.cage_contact_factor", "contact.damping_n_s_m", "contact.friction", "contact.restitution",
)
"""The numbers each arm has a part of its own for, drawn per arm (unless the parts are drawn alike):
its shock absorber (spring stiffness, damper, preload), its Hall chain's magnet (remanence) and
sensor (sensitivity, quiescent output, output swing, noise), its cage's contact (stiffness through
``cage_contact_factor``, damping, friction, restitution: PyBullet's, set per cage link).

Shared by the four arms, drawn once: the Hall chain's supply and ADC reference (one rail, one ADC
board), the UART delay and the motors' ripple on the sensors (the paper's one measurement); the
load limits (``springs.hard_stop_load_limit_n``, the cage's strength ``contact.cage_strength_factor``
and ``materials.nylon.strength_pa``: a trial's overload is judged on its largest load over the arms
against one limit); every mass and position (the URDF's links, drawn per spec number); the rotors."""


def per_arm(field: str) -> bool:
    """Whether a spec number is drawn per arm (:data:`PER_ARM_FIELDS`)."""
    return field in PER_ARM_FIELDS


def own_numbers(spec: PrototypeSpec) -> tuple[str, ...]:
    """The toleranced numbers of ``spec`` that each arm draws its own (:data:`PER_ARM_FIELDS` with a tolerance)."""
    return tuple(u.field for u in uncertain_numbers(spec) if per_arm(u.field))


def _drawn(u: Uncertain, seed: int, arm: int) -> Value:
    """One number drawn from its stream: the trial's seed and its name (``arm`` 0: the stream a
    number drawn once for the robot has; arm ``i`` > 0: its own)."""
    import numpy as np

    key = [int(seed), *STREAM, zlib.crc32(u.field.encode())] + ([arm] if arm else [])
    unit = np.random.default_rng(key).uniform(-1.0, 1.0, len(u.entries))
    return u.at(v + u.tolerance.half_width(v) * float(x) for v, x in zip(u.entries, unit))


def draw_values(spec: PrototypeSpec, seed: int) -> dict[str, Value]:
    """Each toleranced number of ``spec`` drawn uniformly within its ± tolerance, from ``seed``
    (one draw per number: the four arms' parts alike)."""
    return {u.field: _drawn(u, seed, 0) for u in uncertain_numbers(spec)}


def draw_arm_values(spec: PrototypeSpec, seed: int) -> tuple[dict[str, Value], ...]:
    """Each arm's own parts (:data:`PER_ARM_FIELDS` that are toleranced) drawn from ``seed``, one
    dict per arm: each number of arm ``i`` from a stream of its own (arm 1's is the stream of
    :func:`draw_values`, so arm 1 has the parts a robot drawn alike has), each with the number's
    distribution (uniform within its ± tolerance), independent of the other arms'."""
    numbers = [u for u in uncertain_numbers(spec) if per_arm(u.field)]
    return tuple({u.field: _drawn(u, seed, i) for u in numbers} for i in range(spec.arm_count))


def drawn_robot(spec: PrototypeSpec, seed: int, parts_alike: bool = False
                ) -> tuple[dict[str, Value], tuple[dict[str, Value], ...]]:
    """A trial's robot drawn from ``seed``: the numbers drawn once for the robot, and each arm's
    own (empty with ``parts_alike``: then every number is drawn once, the arms alike)."""
    values = draw_values(spec, seed)
    if parts_alike:
        return values, ()
    arms = draw_arm_values(spec, seed)
    return {k: v for k, v in values.items() if not per_arm(k)}, arms


@dataclass(frozen=True)
class Draw:
    """The numbers of one trial's robot that differ from the nominal spec.

    Attributes
    ----------
    nominal
        The spec as written (what the URDF was built from and the software is configured from),
        loaded with ``base_overrides``.
    values
        Field path to the drawn (or set) value: a float, or a tuple for a vector.
    base_overrides
        The overrides the nominal spec was loaded with (a design candidate's numbers): the drawn
        robot is the file with these, then the drawn numbers.
    """

    nominal: PrototypeSpec
    values: Mapping[str, Value]
    base_overrides: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    arm_values: tuple[Mapping[str, Value], ...] = ()
    """Each arm's own numbers (:data:`PER_ARM_FIELDS`), one mapping per arm in the spec's order of
    arms; empty: the arms are alike (their parts are :attr:`values`' or the nominal ones)."""

    def __post_init__(self) -> None:
        if self.arm_values:
            if len(self.arm_values) != self.nominal.arm_count:
                raise ArqError(f"{self.nominal.source_path}: a draw of {len(self.arm_values)} arms for a robot of "
                               f"{self.nominal.arm_count}")
            for arm in self.arm_values:
                for where in arm:
                    if not per_arm(where):
                        raise ArqError(f"{self.nominal.source_path}: {where}: not a number of an arm's own parts "
                                       f"(those are {', '.join(PER_ARM_FIELDS)})")
                    if where in self.values:
                        raise ArqError(f"{self.nominal.source_path}: {where}: drawn for the robot and for its arms")
        for where in [*self.values, *(k for arm in self.arm_values for k in arm)]:
            if where not in self.nominal.provenance:
                raise ArqError(f"{self.nominal.source_path}: {where}: no such number in the spec")
            why = never_drawn(where) or ("a whole number" if isinstance(_field_meta(self.nominal, where)[0], int)
                                         else "")
            if why:
                raise ArqError(f"{self.nominal.source_path}: {where}: cannot be drawn or set for a trial ({why})")

    @property
    def inertial(self) -> dict[str, Value]:
        """The drawn numbers the URDF's links are made of."""
        return {k: v for k, v in self.values.items() if matches(k, INERTIAL_FIELDS)}

    @functools.cached_property
    def spec(self) -> PrototypeSpec:
        """The spec of the robot flown: the nominal one with every number drawn for the robot in it
        (an arm's own numbers, :attr:`arm_values`, at their nominal values: :attr:`arm_specs` has
        them), checked like any spec (bounds, plausible ranges, the checks across fields) as a robot
        as built (the Hall chain's rest-reading margin left out: module docstring)."""
        path = self.nominal.source_path
        if load_spec(path, dict(self.base_overrides)).canonical_json != self.nominal.canonical_json:
            raise ArqError(f"{path}: a draw is made of the spec as its file and its overrides say (it was loaded "
                           "with other overrides, or the file changed)")
        return self._load(self.values, "the drawn robot")

    @functools.cached_property
    def arm_specs(self) -> tuple[PrototypeSpec, ...]:
        """Each arm's robot: :attr:`spec` with that arm's own numbers in it (its springs, Hall chain
        and cage contact are that spec's), each checked like any spec; all :attr:`spec` when the
        arms are alike."""
        spec = self.spec
        if not self.arm_values:
            return (spec,) * spec.arm_count
        return tuple(self._load({**self.values, **arm}, f"arm {i + 1} of the drawn robot")
                     for i, arm in enumerate(self.arm_values))

    def _load(self, values: Mapping[str, Value], what: str) -> PrototypeSpec:
        overrides = {**dict(self.base_overrides),
                     **{k: list(v) if isinstance(v, tuple) else v for k, v in values.items()}}
        try:
            return load_spec(self.nominal.source_path, overrides, as_built=True)
        except ArqError as exc:
            raise ArqError(f"{what} does not fit together ({exc}); narrow the tolerances of the numbers "
                           "it names") from None

    def as_record(self) -> dict[str, Any]:
        """The draw as stored with a trial (JSON: vectors as lists): each number drawn for the robot
        by its field path and, when the arms' parts were drawn each their own, ``"arms"``: each arm's
        numbers (a list in the spec's order of arms, arm 1 first)."""
        def plain(values):
            return {k: list(v) if isinstance(v, tuple) else v for k, v in sorted(values.items())}

        out = plain(self.values)
        if self.arm_values:
            out["arms"] = [plain(arm) for arm in self.arm_values]
        return out


def trial_draw(spec: PrototypeSpec, seed: int, uncertain: bool = False, numbers: Mapping[str, Any] | None = None,
               base_overrides: Mapping[str, Any] | None = None, parts_alike: bool = False) -> Draw | None:
    """The draw a trial flies: every toleranced number drawn from ``seed`` (``uncertain``: each arm's
    own parts, :data:`PER_ARM_FIELDS`, per arm, unless ``parts_alike``), then ``numbers`` set as
    given (a sensitivity study's sample point: on every arm alike); None when neither changes
    anything (the nominal robot). ``base_overrides``: those ``spec`` was loaded with."""
    values: dict[str, Value]
    arms: tuple[dict[str, Value], ...]
    values, arms = drawn_robot(spec, seed, parts_alike) if uncertain else ({}, ())
    for k, v in (numbers or {}).items():
        values[k] = tuple(float(x) for x in v) if isinstance(v, (list, tuple)) else float(v)
        for arm in arms:
            arm.pop(k, None)
    if not any(arms):
        arms = ()
    return Draw(spec, values, dict(base_overrides or {}), arms) if values or arms else None


def check_drawable(spec: PrototypeSpec, base_overrides: Mapping[str, Any] | None = None) -> None:
    """Refuse (one line) a spec whose drawn robots could not fit together: the robot with every
    toleranced number at the low end of its range, and at the high end, must load. (A quick check
    of the coarsest misfits; :func:`check_drawn_robots` checks the robots a campaign will fly.)
    ``base_overrides``: those ``spec`` was loaded with."""
    for side in (0, 1):
        corner = {u.field: u.at(b[side] for b in u.bounds()) for u in uncertain_numbers(spec)}
        if corner:
            _ = Draw(spec, corner, dict(base_overrides or {})).spec


_CHECKED: dict[tuple[SpecContent, str, bool], set] = {}


def check_drawn_robots(spec: PrototypeSpec, seeds, base_overrides: Mapping[str, Any] | None = None,
                       parts_alike: bool = False) -> None:
    """Refuse (one line, naming the seed) a campaign under uncertainty one of whose trials would fly
    a robot that does not fit together (a check across fields fails for its draw, or for one of its
    arms'; not the Hall chain's rest-reading margin: such a robot is flown, module docstring), before
    any of them runs; each seed is checked once per process. ``base_overrides``:
    those ``spec`` was loaded with; ``parts_alike``: the arms' parts drawn alike."""
    key = (SpecContent.of(spec), repr(sorted((base_overrides or {}).items())), parts_alike)
    if key not in _CHECKED:
        if len(_CHECKED) >= 32:
            _CHECKED.clear()
        _CHECKED[key] = set()
    checked = _CHECKED[key]
    for seed in seeds:
        if seed in checked:
            continue
        try:
            values, arms = drawn_robot(spec, seed, parts_alike)
            _ = Draw(spec, values, dict(base_overrides or {}), arms).arm_specs
        except ArqError as exc:
            raise ArqError(f"the trial of seed {seed}: {exc}") from None
        checked.add(seed)


# -- the URDF's inertials under a draw ------------------------------------------------------------

def _rz(yaw: float):
    import numpy as np

    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _inertia_matrix(six) -> list[list[float]]:
    ixx, ixy, ixz, iyy, iyz, izz = six
    return [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]


def link_inertials(metadata: dict, nominal: PrototypeSpec, values: Mapping[str, Value]) -> dict:
    """The links whose mass properties a draw changes, each recombined from the solids it is made
    of (the URDF metadata's ``inertial_contributions``): a solid whose mass field is drawn keeps its
    shape and centre of mass and scales its mass and inertia by the drawn/nominal ratio (for a
    density, by the density's ratio); one whose place is drawn moves by the drawn offset (turned by
    the yaw it was placed with). Returns ``{link name: MassProperties}`` (only the changed links)."""
    import numpy as np

    from .cad.mass import MassProperties, combine

    contributions = metadata.get("inertial_contributions")
    if contributions is None:
        raise ArqError("the URDF records no inertial contributions (built by an older arq-bench); run "
                       "`arq-bench urdf build`")
    wanted = {k: v for k, v in values.items() if matches(k, INERTIAL_FIELDS)}
    out = {}
    for link, solids in contributions.items():
        bodies, changed = [], False
        for c in solids:
            mass, com = c["mass_kg"], np.asarray(c["com_m"], dtype=float)
            inertia = np.asarray(_inertia_matrix(c["inertia_kg_m2"]), dtype=float)
            field = c.get("mass_field", "")
            if field in wanted:
                ratio = float(wanted[field]) / float(number(nominal, field))
                mass, inertia, changed = mass * ratio, inertia * ratio, True
            place = c.get("position_field", "")
            if place in wanted:
                delta = np.subtract(wanted[place], number(nominal, place))
                com, changed = com + _rz(c.get("yaw", 0.0)) @ delta, True
            bodies.append(MassProperties.of(mass, com, inertia))
        if changed:
            out[link] = combine(bodies)
    return out


def set_inertials(root, inertials: Mapping) -> None:
    """Write mass properties into the ``<inertial>`` of the named links of a URDF tree."""
    for el in root.findall("link"):
        mp = inertials.get(el.get("name"))
        if mp is None:
            continue
        inertial = el.find("inertial")
        inertial.find("origin").set("xyz", " ".join(repr(float(v)) for v in mp.com))
        inertial.find("mass").set("value", repr(float(mp.mass)))
        i = mp.inertia
        for key, (r, c) in zip(("ixx", "ixy", "ixz", "iyy", "iyz", "izz"),
                               ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))):
            inertial.find("inertia").set(key, repr(float(i[r][c])))


def urdf_mass_properties(root, exclude: set[str] = frozenset()):
    """Mass, centre of mass and inertia about it (body frame) of a URDF tree's links at rest
    (every joint at zero, yaw-only joint origins as the generator writes them), without the
    links in ``exclude``: :class:`~arq_bench.cad.mass.MassProperties`."""
    import numpy as np

    from .cad.mass import MassProperties, combine

    joints = {j.find("child").get("link"): j for j in root.findall("joint")}
    placed: dict[str, tuple] = {}

    def place(link: str):
        if link not in placed:
            joint = joints.get(link)
            if joint is None:
                placed[link] = (np.eye(3), np.zeros(3))
            else:
                r_parent, t_parent = place(joint.find("parent").get("link"))
                origin = joint.find("origin")
                xyz = np.array([float(v) for v in origin.get("xyz", "0 0 0").split()])
                yaw = float(origin.get("rpy", "0 0 0").split()[2])
                placed[link] = (r_parent @ _rz(yaw), t_parent + r_parent @ xyz)
        return placed[link]

    bodies = []
    for el in root.findall("link"):
        name = el.get("name")
        inertial = el.find("inertial")
        if name in exclude or inertial is None:
            continue
        com = [float(v) for v in inertial.find("origin").get("xyz").split()]
        i = inertial.find("inertia")
        six = [float(i.get(k)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")]
        r, t = place(name)
        bodies.append(MassProperties.of(float(inertial.find("mass").get("value")), com,
                                        _inertia_matrix(six)).moved(r, t))
    return combine(bodies)

