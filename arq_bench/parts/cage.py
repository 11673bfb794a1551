"""The cage as a designed part: its stiffness and breaking load at the tip, from its own section,
material and arc.

The structure, as :mod:`arq_bench.cad.parts` builds it (per arm): a band of rectangular section
(``geometry.cage_band_height_m`` out of the plane by ``geometry.cage_wall_m`` radially) on a
circular arc of outer radius ``geometry.cage_arc_radius_m`` covering ``+-cage_arc_half_angle_deg``
about the arm axis; its two ends are fused to the side spokes that run back to the motor, and its
tip, on the arm axis, to a third, radial spoke (section ``dimensions.cage_spoke_section_m``, width
in the plane by height) from the motor's edge (the hub). A wall square to the arm touches the tip
first and pushes it in along the arm axis: that is the load case.

The model (:class:`CageModel`)
------------------------------
* **The band**: a curved Euler-Bernoulli beam of centreline radius ``R = R_o - t/2``, in bending
  and extension, clamped at both ends (the side spokes taken as rigid). Castigliano's theorem gives
  the flexibility of one half, a cantilever from the tip (``psi = 0``) to its clamp
  (``psi = alpha``), under the tip loads ``(F_x, F_y, M)`` (``x`` along the arm axis outwards, ``y``
  tangential at the tip): ``C_ij = int_0^alpha (m_i m_j / EI + n_i n_j / EA) R dpsi``, with the
  moment and normal force of unit loads ``m = (R sin psi, R (1 - cos psi), 1)``,
  ``n = (-sin psi, cos psi, 0)`` (Gauss-Legendre quadrature, exact to rounding for these
  trigonometric integrands). By symmetry each half takes half the tip load with its tip's
  tangential displacement and rotation zero: its stiffness along the arm axis is ``(C^-1)_xx``, the
  band's twice that. Shear is left out: its share is ``(E / (kappa G)) (t/R)^2 / 12``, about
  ``4e-5`` for the paper ARQ's band.
* **The tip spoke**: a straight bar from the hub (clamped to the motor) to the tip, in compression,
  ``E A_s / L_s``, in parallel with the band (they share the tip's displacement). Without it
  (``spoke_length_m = 0``) the band alone holds the tip.
* **The breaking load**: the tip load at which the first of these is reached, the tip displacement
  shared: the band's largest stress ``|M| (t/2) / I + |N| / A`` reaches the material's strength;
  the spoke's compressive stress reaches it; the spoke buckles (Euler, out of the plane, about its
  thin side): clamped at the hub and pinned at the tip (effective length ``0.699 L_s``: the band
  holds the tip in place by its out-of-plane bending, but restrains the spoke's rotation there, by
  its torsion, with a few per cent of the spoke's own end stiffness).

Model tolerances (the model's own error, beside its inputs' spreads):
:data:`STIFFNESS_TOLERANCE` and :data:`BREAKING_TOLERANCE`.

The physics does not use these N/m as they stand: PyBullet's per-point soft contact and the
sizing's lumped cage are calibrated to the paper's one-arm wall test, and that calibration is a
factor measured on the paper's cage (``contact.cage_contact_factor``,
``contact.cage_series_factor``) applied to any cage's model: :func:`cage_contact`.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

QUADRATURE_POINTS = 64
"""Gauss-Legendre points over one half of the band (the integrands are smooth trigonometric
polynomials of low degree: 64 points are exact to rounding)."""

TIP_END_K = 0.699
"""Effective-length factor of the tip spoke's buckling: clamped at the hub, pinned at the tip."""

STIFFNESS_TOLERANCE = 0.15
"""The stiffness model's own relative error: the side spokes, the joints and the hub are taken as
rigid, and the tip spoke runs along the band's lower edge rather than its centre line (its
eccentric load bends it a little as it shortens). The paper ARQ's is absorbed by the calibration
(``contact.cage_contact_factor``), measured on that same model."""

BREAKING_TOLERANCE = 0.4
"""The breaking load's own relative error: a buckling load depends on the end conditions (pinned
at the tip, 0.699 L; clamped, 0.5 L: twice the load) and on the imperfection and eccentricity of
the column (the load 5 mm off the spoke's axis knocks a real strut down by tens of per cent); a
strength-governed break is better known (about +-15 %). ``contact.cage_strength_factor`` carries it
under uncertainty."""



@functools.cache
def _gauss_legendre(points: int):
    """Gauss-Legendre nodes and weights on [-1, 1] (computed once: a drawn robot's arms each load a
    spec, and each spec's cage is analysed three times)."""
    x, w = np.polynomial.legendre.leggauss(points)
    x.flags.writeable = w.flags.writeable = False
    return x, w

@dataclass(frozen=True)
class CageModel:
    """One cage arc with its tip spoke, SI units (module docstring for the model).

    Parameters
    ----------
    arc_outer_radius_m : outer radius of the band (``geometry.cage_arc_radius_m``)
    half_angle_rad : half the angle the band covers about the arm axis
    band_height_m : the band's size out of the plane (``geometry.cage_band_height_m``)
    wall_m : the band's radial thickness (``geometry.cage_wall_m``)
    youngs_modulus_pa, strength_pa : the material's
    spoke_width_m, spoke_height_m : the tip spoke's section, in the plane and out of it
    spoke_length_m : hub to the band's inner face at the tip; 0: no tip spoke
    """

    arc_outer_radius_m: float
    half_angle_rad: float
    band_height_m: float
    wall_m: float
    youngs_modulus_pa: float
    strength_pa: float
    spoke_width_m: float = 0.0
    spoke_height_m: float = 0.0
    spoke_length_m: float = 0.0

    @property
    def centreline_radius_m(self) -> float:
        return self.arc_outer_radius_m - self.wall_m / 2

    @property
    def band_area_m2(self) -> float:
        return self.band_height_m * self.wall_m

    @property
    def band_inertia_m4(self) -> float:
        """Second moment of the band's section for bending in the plane of the arc."""
        return self.band_height_m * self.wall_m ** 3 / 12

    @property
    def spoke_area_m2(self) -> float:
        return self.spoke_width_m * self.spoke_height_m

    def _quadrature(self, half_angle_rad: float | None = None):
        a = self.half_angle_rad if half_angle_rad is None else half_angle_rad
        x, w = _gauss_legendre(QUADRATURE_POINTS)
        return a * (x + 1) / 2, w * a / 2

    def unit_actions(self, psi):
        """Moment and normal force along one half, per unit tip load ``(F_x, F_y, M)``: arrays (3, n)."""
        r = self.centreline_radius_m
        psi = np.asarray(psi, float)
        m = np.array([r * np.sin(psi), r * (1 - np.cos(psi)), np.ones_like(psi)])
        n = np.array([-np.sin(psi), np.cos(psi), np.zeros_like(psi)])
        return m, n

    def half_flexibility(self, half_angle_rad: float | None = None) -> np.ndarray:
        """Castigliano's flexibility of one half as a cantilever from its clamp, at the tip
        (``x`` along the arm axis, ``y`` tangential, rotation; m/N, 1/N, 1/(N m))."""
        psi, w = self._quadrature(half_angle_rad)
        m, n = self.unit_actions(psi)
        ei, ea, r = self.youngs_modulus_pa * self.band_inertia_m4, self.youngs_modulus_pa * self.band_area_m2, \
            self.centreline_radius_m
        return (m * w) @ m.T * r / ei + (n * w) @ n.T * r / ea

    @property
    def band_stiffness_n_m(self) -> float:
        """The band's stiffness at its tip along the arm axis, both halves, tip rotation and
        tangential displacement held by symmetry."""
        return 2 * float(np.linalg.inv(self.half_flexibility())[0, 0])

    @property
    def spoke_stiffness_n_m(self) -> float:
        if self.spoke_length_m <= 0:
            return 0.0
        return self.youngs_modulus_pa * self.spoke_area_m2 / self.spoke_length_m

    @property
    def tip_stiffness_n_m(self) -> float:
        """The cage's stiffness at its tip along the arm axis: the band and the tip spoke in parallel."""
        return self.band_stiffness_n_m + self.spoke_stiffness_n_m

    def band_stress_per_m(self) -> float:
        """The band's largest stress per metre of tip displacement (Pa/m)."""
        k = np.linalg.inv(self.half_flexibility())
        loads = k[:, 0]  # the tip loads of one half that move its tip by 1 m along x, nothing else
        psi = np.linspace(0.0, self.half_angle_rad, 721)
        m, n = self.unit_actions(psi)
        moment, normal = loads @ m, loads @ n
        sigma = np.abs(moment) * (self.wall_m / 2) / self.band_inertia_m4 + np.abs(normal) / self.band_area_m2
        return float(sigma.max())

    @property
    def spoke_buckling_load_n(self) -> float:
        """Euler load of the tip spoke about its thin side (inf without a spoke)."""
        if self.spoke_length_m <= 0:
            return math.inf
        thin, wide = sorted((self.spoke_width_m, self.spoke_height_m))
        inertia = wide * thin ** 3 / 12
        return math.pi ** 2 * self.youngs_modulus_pa * inertia / (TIP_END_K * self.spoke_length_m) ** 2

    def breaking(self) -> tuple[float, str]:
        """The tip load (N) at which the cage breaks, and how: ``band`` (its stress reaches the
        strength), ``spoke`` (the spoke's compressive stress does) or ``spoke buckling``."""
        k = self.tip_stiffness_n_m
        limits = {"band": self.strength_pa / self.band_stress_per_m()}
        if self.spoke_length_m > 0:
            ks = self.spoke_stiffness_n_m
            limits["spoke"] = self.strength_pa * self.spoke_area_m2 / ks
            limits["spoke buckling"] = self.spoke_buckling_load_n / ks
        mode = min(limits, key=limits.get)
        return k * limits[mode], mode

    @property
    def breaking_load_n(self) -> float:
        return self.breaking()[0]

    @property
    def breaking_deflection_m(self) -> float:
        return self.breaking_load_n / self.tip_stiffness_n_m


def cage_model(spec) -> CageModel:
    """The cage model of a prototype spec (its geometry, dimensions and the cage's material).

    Raises ``ValueError`` (the material's name) when the cage's material lacks the properties the
    model needs; the loader turns it into a one-line refusal."""
    g, d = spec.geometry, spec.dimensions
    name = spec.parts.cage.material
    mat = spec.materials.get(name) if name else None
    if mat is None or mat.youngs_modulus_pa is None or mat.strength_pa is None:
        raise ValueError(name)
    # The tip spoke, as the CAD draws it: from the motor's edge (the hub) to the band's inner face.
    hub_x = g.motor_radius_m + d.motor_radius_m
    tip_inner_x = g.cage_tip_radius_m - g.cage_wall_m
    width, height = d.cage_spoke_section_m
    return CageModel(arc_outer_radius_m=g.cage_arc_radius_m, half_angle_rad=math.radians(g.cage_arc_half_angle_deg),
                     band_height_m=g.cage_band_height_m, wall_m=g.cage_wall_m,
                     youngs_modulus_pa=mat.youngs_modulus_pa, strength_pa=mat.strength_pa,
                     spoke_width_m=width, spoke_height_m=height, spoke_length_m=max(tip_inner_x - hub_x, 0.0))


@dataclass(frozen=True)
class CageContact:
    """What the rigs and the sizing use of one cage: model numbers and their calibrated use.

    ``tip_stiffness_n_m``, ``breaking_load_n``, ``mode``: the model's (:class:`CageModel`);
    ``engaged_points``: the collision spheres a wall square to the arm touches before the cage
    breaks (the tip's, and any whose gap behind it is within the breaking deflection);
    ``per_point_stiffness_n_m``: what PyBullet's soft contact gets per sphere,
    ``cage_contact_factor x tip_stiffness / engaged_points`` (points touching push in parallel);
    ``series_stiffness_n_m``: the sizing's lumped cage, ``cage_series_factor x tip_stiffness``;
    ``load_limit_n``: ``cage_strength_factor x breaking_load``."""

    tip_stiffness_n_m: float
    breaking_load_n: float
    mode: str
    engaged_points: int
    per_point_stiffness_n_m: float
    series_stiffness_n_m: float
    load_limit_n: float


CAGE_SEGMENTS = 13
"""Collision spheres per cage arc (:func:`cage_spheres`; an odd count, so one sits on the tip)."""


def cage_spheres(spec) -> tuple[float, float, tuple[float, ...]]:
    """The cage's collision spheres: their radius (half the band height), the radius of the circle
    their centres lie on (inside the band's outer face) and their angles to the arm axis (rad)."""
    g = spec.geometry
    half = math.radians(g.cage_arc_half_angle_deg)
    step = 2 * half / CAGE_SEGMENTS
    r = g.cage_band_height_m / 2
    return r, g.cage_arc_radius_m - r, tuple(-half + (k + 0.5) * step for k in range(CAGE_SEGMENTS))


CONTACT_DIGITS = 10
"""The derived per-point contact stiffness is rounded to 10 significant digits (far below any
tolerance, far above the rounding of the model's arithmetic), so that the paper ARQ's calibration
gives back exactly its 800 N/m on any machine, and its trials stay the same."""


def cage_contact(spec, contact_factor: float, series_factor: float, strength_factor: float) -> CageContact:
    """The cage's model and its calibrated use (:class:`CageContact`) for a spec's cage."""
    model = cage_model(spec)
    k, (p_break, mode) = model.tip_stiffness_n_m, model.breaking()
    _, big_r, angles = cage_spheres(spec)
    gaps = sorted(big_r * (1 - math.cos(a)) for a in angles)
    engaged = sum(1 for x in gaps if x - gaps[0] <= p_break / k)
    return CageContact(tip_stiffness_n_m=k, breaking_load_n=p_break, mode=mode, engaged_points=engaged,
                       per_point_stiffness_n_m=float(f"{contact_factor * k / engaged:.{CONTACT_DIGITS}g}"),
                       series_stiffness_n_m=series_factor * k, load_limit_n=strength_factor * p_break)
