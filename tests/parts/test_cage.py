"""The cage as a designed part: the curved-beam model against closed forms and a finite-element
frame model, and the spec's contact numbers following the cage's own section, material and arc."""

from __future__ import annotations

import math

import pytest
from frame_fe import band_stress_per_m, cage_tip_stiffness, cantilever_tip_flexibility
from specfiles import edit_spec

from arq_bench.parts.cage import CageModel, cage_contact, cage_model
from arq_bench.spec import SpecError, load_spec

E, R_O, T, B = 2.0e9, 0.12, 0.0015, 0.015


def band(half_angle_deg: float = 120.0, **kw) -> CageModel:
    return CageModel(arc_outer_radius_m=R_O, half_angle_rad=math.radians(half_angle_deg), band_height_m=B, wall_m=T,
                     youngs_modulus_pa=E, strength_pa=60e6, **kw)


def test_a_quarter_circle_cantilever_has_castiglianos_closed_form():
    """Roark / Timoshenko: a quarter circle clamped at one end, a load at the other along the
    tangent at the clamp moves it pi P R^3 / (4 EI), across R^3 (3 pi / 4 - 2) / EI, with extension
    pi R / (4 EA) and the like beside (at t/R = 0.0125 a share of 1e-5)."""
    m = band()
    r, ei, ea = m.centreline_radius_m, E * m.band_inertia_m4, E * m.band_area_m2
    c = m.half_flexibility(math.pi / 2)
    assert c[0, 0] == pytest.approx(math.pi * r ** 3 / (4 * ei) + math.pi * r / (4 * ea), rel=1e-12)
    assert c[1, 1] == pytest.approx(r ** 3 * (3 * math.pi / 4 - 2) / ei + math.pi * r / (4 * ea), rel=1e-12)
    assert c[0, 1] == pytest.approx(r ** 3 / (2 * ei) - r / (2 * ea), rel=1e-12)
    assert c[2, 2] == pytest.approx(math.pi * r / (2 * ei), rel=1e-12)
    assert c[0, 0] == pytest.approx(math.pi * r ** 3 / (4 * ei), rel=1e-4)  # the textbook's bending alone


def test_a_semicircle_cantilever_loaded_across_its_diameter_moves_three_pi_p_r3_over_2ei():
    m = band()
    r, ei, ea = m.centreline_radius_m, E * m.band_inertia_m4, E * m.band_area_m2
    c = m.half_flexibility(math.pi)
    assert c[1, 1] == pytest.approx(3 * math.pi * r ** 3 / (2 * ei) + math.pi * r / (2 * ea), rel=1e-12)
    assert c[0, 0] == pytest.approx(math.pi * r ** 3 / (2 * ei) + math.pi * r / (2 * ea), rel=1e-12)


@pytest.mark.parametrize("angle_deg", [60.0, 120.0])
def test_the_castigliano_flexibility_is_the_finite_element_arcs(angle_deg):
    """Straight chords converge on the curved beam as 1/n^2: 400 of them to 1e-4."""
    m = band()
    fe = cantilever_tip_flexibility(m.centreline_radius_m, math.radians(angle_deg), E, m.band_area_m2,
                                    m.band_inertia_m4, 400)
    c = m.half_flexibility(math.radians(angle_deg))
    assert fe == pytest.approx(c, rel=2e-4, abs=1e-4 * abs(c).max())


def test_the_band_clamped_at_both_ends_converges_to_the_models_tip_stiffness():
    m = band()
    errors = []
    for n in (50, 100, 200, 400):
        fe = cage_tip_stiffness(m.centreline_radius_m, m.half_angle_rad, E, m.band_area_m2, m.band_inertia_m4, n)
        errors.append(abs(fe / m.band_stiffness_n_m - 1))
    assert errors[-1] < 1e-4
    assert all(b < a / 3 for a, b in zip(errors, errors[1:]))  # second-order convergence (1/4 a halving)
    assert m.tip_stiffness_n_m == m.band_stiffness_n_m  # no tip spoke: the band alone holds the tip


def test_the_tip_spoke_acts_in_parallel_with_the_band_as_the_frame_model_says():
    m = band(spoke_width_m=0.006, spoke_height_m=0.004, spoke_length_m=0.153)
    assert m.spoke_stiffness_n_m == pytest.approx(E * 24e-6 / 0.153)
    fe = cage_tip_stiffness(m.centreline_radius_m, m.half_angle_rad, E, m.band_area_m2, m.band_inertia_m4, 400,
                            spoke=(0.153, m.spoke_area_m2, 0.004 * 0.006 ** 3 / 12))
    assert fe == pytest.approx(m.tip_stiffness_n_m, rel=1e-6)


def test_the_band_breaks_where_its_largest_stress_reaches_the_strength():
    """The band alone: the largest stress per metre of tip travel, checked against the frame model's
    largest element-end moment (M c / I dominates: the normal force's share is small)."""
    m = band()
    p, mode = m.breaking()
    assert mode == "band"
    assert m.band_stress_per_m() * m.breaking_deflection_m == pytest.approx(m.strength_pa, rel=1e-9)
    fe = band_stress_per_m(m.centreline_radius_m, m.half_angle_rad, E, m.band_area_m2, m.band_inertia_m4, T, 400)
    assert fe == pytest.approx(m.band_stress_per_m(), rel=1e-3)
    # Scaling: at twice the strength, twice the load; at twice the modulus, the same load.
    assert band().breaking_load_n == pytest.approx(p)
    stronger = CageModel(R_O, m.half_angle_rad, B, T, E, 120e6)
    stiffer = CageModel(R_O, m.half_angle_rad, B, T, 2 * E, 60e6)
    assert stronger.breaking_load_n == pytest.approx(2 * p) and stiffer.breaking_load_n == pytest.approx(p)


def test_a_slender_tip_spoke_buckles_first_at_eulers_load():
    m = band(spoke_width_m=0.006, spoke_height_m=0.004, spoke_length_m=0.153)
    p, mode = m.breaking()
    assert mode == "spoke buckling"
    euler = math.pi ** 2 * E * (0.006 * 0.004 ** 3 / 12) / (0.699 * 0.153) ** 2
    # The band carries its share at the same tip travel: a few hundredths of a per cent more.
    assert p == pytest.approx(euler * m.tip_stiffness_n_m / m.spoke_stiffness_n_m, rel=1e-12)
    assert p == pytest.approx(euler, rel=1e-3)
    stout = band(spoke_width_m=0.02, spoke_height_m=0.02, spoke_length_m=0.05)
    assert stout.breaking()[1] == "spoke" and stout.breaking_load_n == pytest.approx(
        60e6 * 4e-4 * stout.tip_stiffness_n_m / stout.spoke_stiffness_n_m)


# The spec's cage.

def _contact(spec):
    c = spec.contact
    return cage_contact(spec, c.cage_contact_factor, c.cage_series_factor, c.cage_strength_factor)


def test_the_paper_arqs_cage_gives_back_its_calibration():
    from arq_bench.springs.design import default_cage_stiffness

    spec = load_spec()
    assert spec.contact.stiffness_n_m == 800.0  # exactly: its trials stay the same
    assert spec.contact.cage_load_limit_n == pytest.approx(300.0, rel=1e-7)
    assert spec.contact.cage_series_stiffness_n_m == pytest.approx(default_cage_stiffness(), rel=1e-7)
    cage = _contact(spec)
    assert cage.engaged_points == 1 and cage.mode == "spoke buckling"
    # By hand: the tip spoke (6 x 4 mm, 295 - 1.5 - 126.5 - 14 = 153 mm long) in compression,
    # E A / L, with the band's 0.05 % beside it; its Euler load clamped-pinned, 0.699 L.
    assert cage.tip_stiffness_n_m == pytest.approx(2.0e9 * 24e-6 / 0.153, rel=1e-3)
    assert cage.breaking_load_n == pytest.approx(math.pi ** 2 * 2.0e9 * (6 * 4 ** 3 / 12 * 1e-12)
                                                 / (0.699 * 0.153) ** 2, rel=1e-3)


@pytest.mark.parametrize("edit,moves", [
    ([(r'(cage_wall_m = \{ value = )0.0015', r'\g<1>0.003')], {"stiffness": +1}),
    # A 140 mm arc over +-80 deg (so that neighbouring cages do not meet): a stiffer band, the
    # shorter band held closer to its tip (the tip spoke, as long as before, carries the rest).
    ([(r'(cage_arc_radius_m = \{ value = )0.120', r'\g<1>0.140'),
      (r'(cage_arc_half_angle_deg = \{ value = )120.0', r'\g<1>80.0')], {"stiffness": +1}),
    ([(r'(cage_spoke_section_m = \{ value = )\[0.006, 0.004\]', r'\g<1>[0.006, 0.006]')],
     {"stiffness": +1, "limit": +1}),
    ([(r'(youngs_modulus_pa = \{ value = )2.0e9', r'\g<1>1.0e9')], {"stiffness": -1, "limit": -1}),
])
def test_changing_the_cage_changes_the_contact_the_world_uses(tmp_path, edit, moves):
    paper = load_spec()
    mine = load_spec(edit_spec(tmp_path, *edit))
    for what, attr in (("stiffness", "stiffness_n_m"), ("limit", "cage_load_limit_n")):
        a, b = getattr(paper.contact, attr), getattr(mine.contact, attr)
        sign = moves.get(what, 0)
        if sign == 0:
            assert b == pytest.approx(a, rel=0.05), what
        else:
            assert (b - a) * sign > 0, (what, a, b)
    assert mine.contact.cage_series_stiffness_n_m != paper.contact.cage_series_stiffness_n_m


def test_the_modulus_scales_the_contact_and_the_buckling_load_in_proportion(tmp_path):
    paper = load_spec()
    mine = load_spec(edit_spec(tmp_path, (r'(youngs_modulus_pa = \{ value = )2.0e9', r'\g<1>1.0e9')))
    assert mine.contact.stiffness_n_m == pytest.approx(400.0, abs=0.1)
    assert mine.contact.cage_load_limit_n == pytest.approx(paper.contact.cage_load_limit_n / 2, rel=1e-9)
    assert mine.contact.cage_series_stiffness_n_m == pytest.approx(paper.contact.cage_series_stiffness_n_m / 2)


def test_springs_size_uses_the_prototypes_own_cage(tmp_path):
    from arq_bench.springs.design import request_from_spec

    paper = request_from_spec(load_spec())
    thin = request_from_spec(load_spec(edit_spec(
        tmp_path, (r'(cage_spoke_section_m = \{ value = )\[0.006, 0.004\]', r'\g<1>[0.003, 0.004]'))))
    assert paper.cage_stiffness_n_m == pytest.approx(4420.42, rel=1e-5)
    assert thin.cage_stiffness_n_m == pytest.approx(paper.cage_stiffness_n_m / 2, rel=1e-3)


@pytest.mark.parametrize("edit,says", [
    ((r'^(restitution = .*)$', r'\1\nstiffness_n_m = { value = 800.0, source = "calibrated" }'),
     "contact.stiffness_n_m: derived now"),
    ((r'^(restitution = .*)$', r'\1\ncage_load_limit_n = { value = 300.0, source = "assumed" }'),
     "contact.cage_load_limit_n: derived now"),
    ((r', youngs_modulus_pa = \{ value = 2.0e9, source = "datasheet", tolerance = 0, note = "[^"]*" \}', ''),
     "materials.nylon: the cage's material needs youngs_modulus_pa and strength_pa"),
])
def test_a_spec_that_writes_a_derived_number_or_lacks_the_cages_material_is_refused(tmp_path, edit, says):
    with pytest.raises(SpecError, match=says) as err:
        load_spec(edit_spec(tmp_path, edit))
    assert "\n" not in str(err.value)


def test_an_override_of_a_derived_number_is_refused():
    with pytest.raises(SpecError, match="override contact.stiffness_n_m: derived"):
        load_spec(None, {"contact.stiffness_n_m": 900.0})
    factor = load_spec().contact.cage_contact_factor
    assert load_spec(None, {"contact.cage_contact_factor": factor * 1.1}).contact.stiffness_n_m == \
        pytest.approx(880.0, rel=1e-9)


def test_the_model_reads_the_spoke_as_the_cad_draws_it():
    spec = load_spec()
    m = cage_model(spec)
    g, d = spec.geometry, spec.dimensions
    assert m.spoke_length_m == pytest.approx(g.cage_tip_radius_m - g.cage_wall_m - g.motor_radius_m
                                             - d.motor_radius_m)
    assert (m.spoke_width_m, m.spoke_height_m) == tuple(d.cage_spoke_section_m)
