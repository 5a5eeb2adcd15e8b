"""Graded packings (source.grading, geoslope.RadiusField): fine in the fine region, coarse
outside, bonds scaled with the size, a slope that stands and carries its weight on its walls."""

import numpy as np
import pytest
from geoslope_dem.params import DemParams
from geoslope_dem.plugin import NumbaDem

import geoslope
from geoslope.study.config import StudyError, parse_study
from tests.dem.conftest import SMALL

FINE = [[0.6, 0.5], [3.2, 0.5], [3.2, 2.6], [0.6, 2.6]]
GRADING = {"fine_region": FINE, "coarse_factor": 2.0, "transition": 3.0}
CORE = geoslope.RadiusField(np.array([[0.8, 0.7], [3.0, 0.7], [3.0, 2.4], [0.8, 2.4]]), 2, 1)
"""The fine region less 0.2 m, more than a particle moves while the packing settles."""


@pytest.fixture(scope="module")
def graded(small_scene) -> geoslope.ParticleState:
    return NumbaDem(DemParams(grading=GRADING)).load(small_scene, seed=10007)


def test_radius_field_is_fine_inside_coarse_outside_and_smooth():
    field = geoslope.RadiusField(np.array(FINE), 2.0, 0.4)
    pts = np.array([[1.0, 1.0], [3.2 + 0.2, 1.0], [3.2 + 0.4, 1.0], [4.5, 1.0], [1.0, 0.5]])
    np.testing.assert_allclose(field.scale(pts), [1.0, 1.5, 2.0, 2.0, 1.0])
    x = np.linspace(3.0, 4.0, 201)
    s = field.scale(np.c_[x, np.full_like(x, 1.0)])
    assert np.all(np.diff(s) >= 0) and np.max(np.abs(np.diff(s, 2))) < 1e-3
    # ∫ s⁻² dA: the fine region's area plus the far field's over s² (a square around it)
    square = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 3.0]])
    sharp = geoslope.RadiusField(np.array(FINE), 2.0, 1e-6)
    inner, outer = 2.6 * 2.1, 12.0 - 2.6 * 2.1
    assert sharp.inverse_square_area(square, 0.01) == pytest.approx(inner + outer / 4, rel=1e-2)
    assert sharp.fine_area(square, 0.01) == pytest.approx(inner, rel=1e-2)


@pytest.mark.parametrize(("grading", "message"), [
    ({"fine_region": [[0, 0], [1, 1]]}, "fine_region"),
    ({"fine_region": [[0, 0], [1, 1], [2, 2]]}, "fine_region: the polygon has no area"),
    ({"fine_region": FINE, "coarse_factor": 0.5}, "coarse_factor"),
    ({"fine_region": FINE, "transition": 0}, "transition"),
])
def test_bad_grading_is_refused_naming_the_key(grading, message):
    with pytest.raises(ValueError, match=message):
        DemParams(grading=grading)


def test_the_former_key_band_is_read_as_fine_region():
    old = DemParams(grading={"band": FINE, "coarse_factor": 2.0, "transition": 3.0})
    assert old == DemParams(grading=GRADING)
    assert old.model_dump()["grading"]["fine_region"] == [tuple(p) for p in FINE]
    with pytest.raises(ValueError, match=r"grading\.band\s+Extra inputs are not permitted"):
        DemParams(grading={**GRADING, "band": FINE})


@pytest.mark.parametrize("key", ["fine_region", "band"])
def test_a_fine_region_outside_the_soil_is_refused_before_any_dem_work(small_scene, key):
    text = ("scene: {height: 1.5, angle: 60, toe: [1.0, 0.8], width: 5.0, base: 0.0,\n"
            "        material: {unit_weight: 18.5e3, cohesion: 20e3, friction_angle: 15}}\n"
            f"source: {{plugin: numba-dem, grading: {{{key}: [[10, 10], [11, 10], [11, 11]]}}}}\n"
            "surfaces: {plugin: circular, centers: {x: [0.5, 2.0, 0.5], y: [3.0, 4.0, 0.5]},\n"
            "           radii: {through_toe: true, extra: 2, step: 0.3}}\n")
    with pytest.raises(StudyError, match="grading.fine_region: the polygon covers none"):
        from geoslope.study.checks import preflight
        preflight(parse_study(text))


def test_graded_packing_is_fine_in_its_fine_region_and_coarse_outside(graded, small_scene):
    s, prov = graded, graded.provenance["grading"]
    field = geoslope.RadiusField(np.array(FINE), 2.0, 3.0 * 0.15)
    d = field.distance(s.xy)
    scale = graded.provenance["radius_scale"]  # the expansion's common shrink (<= 1)
    inner = CORE.distance(s.xy) == 0.0
    outer = d > field.transition + 0.2  # 0.2 m: more than the particles move settling
    assert inner.sum() > 100 and outer.sum() > 20
    assert s.radius[inner].max() <= 0.1 * (1 + 1e-9)
    assert s.radius[outer].min() >= 2.0 * 0.05 * scale * (1 - 1e-9)
    assert prov["fine_particles"] > prov["coarse_particles"] > 0
    # the number density falls as 1 / s² (porosity kept): coarse area holds ~1/4 the disks
    uniform = NumbaDem(DemParams()).load(small_scene, seed=10007)
    far = field.distance(uniform.xy) > field.transition + 0.2
    assert outer.sum() / far.sum() == pytest.approx(0.25, abs=0.08)
    assert s.n_particles < uniform.n_particles


def test_graded_bonds_scale_with_the_size_and_keep_the_fine_length_per_contact(graded, bonded):
    s = graded
    field = geoslope.RadiusField(np.array(FINE), 2.0, 3.0 * 0.15)
    d = field.distance(s.xy)
    core = CORE.distance(s.xy) == 0.0
    both_in = core[s.i] & core[s.j] & s.bonded
    both_out = (d[s.i] > field.transition + 0.2) & (d[s.j] > field.transition + 0.2) & s.bonded
    fine = s.provenance["length_per_contact_m"] * 20e3  # c ℓ: the fine bonds' strength
    # by the size factors of the drawn centres (a few particles settle across the lines)
    assert np.mean(np.isclose(s.nbs[both_in], fine, rtol=1e-12)) > 0.95
    assert np.mean(np.isclose(s.nbs[both_out], 2.0 * fine, rtol=1e-12)) > 0.95
    assert s.nbs[s.bonded].min() >= fine * (1 - 1e-12)
    assert s.nbs[s.bonded].max() <= 2.0 * fine * (1 + 1e-12)
    np.testing.assert_array_equal(s.nbs, s.sbs)
    # ℓ per unit size: the fine ℓ, that of the uniform packing of the fine radii
    assert s.provenance["length_per_contact_m"] == pytest.approx(
        bonded.provenance["length_per_contact_m"], rel=0.05)


def test_graded_slope_stands_and_its_walls_carry_its_weight(graded):
    s, prov = graded, graded.provenance
    assert prov["unbalanced_ratio"] < 1e-4
    assert prov["bonds_broken"] < 0.02 * prov["bonds_installed"]
    assert prov["p95_displacement_after_wall_removal_m"] < 0.015
    # the time step is the smallest (fine) disk's, as for the uniform packing
    assert prov["dt_s"] == pytest.approx(
        0.3 * np.sqrt(s.mass.min() / max(prov["kn"], prov["ks"], 2e7)), rel=1e-9)
    total = np.abs(s.weight.sum(axis=0)).max()
    np.testing.assert_allclose(s.walls.force.sum(axis=0), s.weight.sum(axis=0),
                               atol=1e-3 * total)
    force = s.contact_force_sum()
    interior = s.walls.distance(s.xy).min(1) > s.radius
    residual = np.linalg.norm(force + s.weight, axis=1)[interior]
    assert np.max(residual / np.linalg.norm(s.weight, axis=1)[interior]) < 0.02
    assert SMALL["height"] >= 10 * 0.1  # the fine radii fit the slope (pre-run checks)
