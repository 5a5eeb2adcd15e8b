"""Noncircular surfaces: the slice kernels on a published polyline, and the polyline search
against the ACADS weak-seam referee (docs/lem-verification.md, "Noncircular search")."""

import dataclasses

import numpy as np
import pytest
from geoslope_lem import kernels as K
from geoslope_lem.geometry import pack_scene, pack_surfaces
from geoslope_lem.methods import Solver, circle_search, evaluate_surfaces
from geoslope_lem.noncircular import NoncircularSearch, admissible, noncircular_search
from geoslope_lem.plugin import Bishop, Janbu, Spencer
from pydantic import ValidationError

import geoslope
from tests.lem import cases

P = geoslope.PolylineSurface

# ACADS 3(b), the specified four-point surface: Spencer and Janbu corrected from the Slide2
# verification manual (problem #8), Morgenstern–Price from the SLOPE/W manual (§2.8)
ACADS_3B = [(Solver("spencer"), 1.277), (Solver("janbu"), 1.294),
            (Solver("morgenstern-price"), 1.261)]
# ACADS 3(a) referee band of the critical noncircular FS (Giam & Donald 1989)
BAND = (1.24, 1.27)


@pytest.mark.parametrize("solver, published", ACADS_3B, ids=["spencer", "janbu", "m-p"])
def test_acads_3b_specified_surface_matches_the_manuals(solver, published):
    """A polyline ending on the ground, through a 0.5 m seam: within 0.2 % of the manuals."""
    fs, flags, _ = evaluate_surfaces(cases.acads_3a(), [P(cases.ACADS_3_SURFACE)], solver)
    assert fs[0] == pytest.approx(published, rel=2e-3)
    assert flags[0] & 0b1111 == 0


@pytest.mark.parametrize("crack_water", [0.0, 1.0])
def test_spencer_on_a_polyline_does_not_depend_on_the_moment_point(crack_water):
    """Force and moment equilibrium both closed: the same (F, λ) about any point, also with
    the thrust of a water-filled 3 m crack (its moment and its force agree)."""
    scene = cases.acads_3a()
    if crack_water:
        scene = dataclasses.replace(scene, tension_crack_depth=3.0, tension_crack_water=1.0)
    packed = pack_scene(scene)
    kind, par, npar = pack_surfaces([P(cases.ACADS_3_SURFACE)], packed.mirror)
    nb, xs, w, alpha, length, c, tp, u, xm, ym, pw, yq = K.build_slices(
        kind[0], par[0], npar[0], *packed.args(), 50)
    assert pw == pytest.approx(0.5 * scene.gamma_water * 9.0 * crack_water)
    n = nb - 1
    fb = np.ones(n + 1)
    out = [K._newton_fl(1.2, fb, n, w, alpha, length, c, tp, u, xm, ym, ox, oy, pw, yq, 1e-10,
                        200, 5.0)
           for ox, oy in [(55.0, 60.0), (40.0, 100.0), (70.0, 45.0)]]
    assert all(r[2] and r[3] for r in out)
    np.testing.assert_allclose([r[0] for r in out], out[0][0], rtol=1e-7)
    np.testing.assert_allclose([r[1] for r in out], out[0][1], rtol=1e-6)


def test_admissibility_rules():
    packed = pack_scene(cases.acads_3a())
    opt = NoncircularSearch(kink_limit=10.0, max_inclination=65.0)
    good = cases.ACADS_3_SURFACE
    # the base rises 7.8°, then falls at -6.7°: a 14.5° kink back at (55, 28)
    kinked = np.array([(41.85, 27.75), (44.0, 26.5), (55.0, 28.0), (63.5, 27.0),
                       (73.31, 40.0)])
    above = good.copy()
    above[1, 1] = 28.5  # an interior vertex above the ground (28.25 there)
    # vertices below the ground, but the segment passes over the toe corner (43, 27.75)
    toe = np.array([(38.0, 27.75), (40.0, 27.7), (50.0, 31.2), (73.31, 40.0)])
    steep = np.array([(41.85, 27.75), (44.0, 26.5), (68.0, 27.0), (72.0, 40.0)])  # 73°
    ok = [bool(admissible(v[None], packed, opt)[0]) for v in (good, kinked, above, toe, steep)]
    assert ok == [True, False, False, False, False]
    assert admissible(kinked[None], packed, NoncircularSearch(kink_limit=20.0))[0]
    assert admissible(steep[None], packed, NoncircularSearch(max_inclination=75.0))[0]


@pytest.fixture(scope="module")
def acads_3a_search():
    scene = cases.acads_3a()
    out = {}
    for name, solver in [("spencer", Solver("spencer")), ("janbu", Solver("janbu")),
                         ("m-p", Solver("morgenstern-price"))]:
        circle = circle_search(scene, solver)
        out[name] = (solver, circle, noncircular_search(scene, solver, circle.critical))
    return scene, out


@pytest.mark.parametrize("name", ["spencer", "janbu", "m-p"])
def test_acads_3a_search_finds_the_seam_within_the_referee_band(acads_3a_search, name):
    scene, out = acads_3a_search
    solver, circle, res = out[name]
    lo, hi = BAND
    assert lo * 0.97 <= res.fs <= hi * 1.03  # the band, ± 3 %
    assert res.fs < 0.9 * circle.fs  # far below the best circle (1.50)
    assert np.all(np.diff(res.history[:, 1]) < 0) and res.history[-1, 1] == res.fs
    # the reported polyline has the reported FS, and is admissible
    fs, flags, _ = evaluate_surfaces(scene, [res.critical], solver)
    assert fs[0] == pytest.approx(res.fs, rel=1e-9)
    assert admissible(res.critical.vertices[None], pack_scene(scene), NoncircularSearch())[0]
    # it slides along the seam (26.5 <= y <= 27) over most of its horizontal length
    x = np.linspace(*res.critical.vertices[[0, -1], 0], 2001)
    y = np.interp(x, *res.critical.vertices.T)
    assert np.mean((y >= 26.5 - 1e-6) & (y <= 27.0 + 1e-6)) > 0.5


def test_homogeneous_slope_critical_surface_is_near_the_circle():
    """ACADS 1(a): no weak zone, the 7-vertex polyline ends within 0.5 % of the circle
    (above it by at most what an inscribed polygon loses, below it by little)."""
    scene, solver = cases.acads_1a(), Solver("spencer")
    circle = circle_search(scene, solver)
    res = noncircular_search(scene, solver, circle.critical)
    assert res.fs < res.seed_fs
    assert 0.97 * circle.fs <= res.fs <= 1.005 * circle.fs


def test_search_is_mirror_symmetric():
    left = cases.acads_3a()
    g = left.ground * np.array([-1.0, 1.0])
    flip = lambda a: None if a is None else (a * np.array([-1.0, 1.0]))[::-1]  # noqa: E731
    right = geoslope.Scene(
        ground=flip(left.ground), base=left.base, facing=1, toe=g[1], crest=g[2],
        water_table=flip(left.water_table),
        layers=[geoslope.Layer(la.material, flip(la.top), la.name) for la in left.layers])
    solver = Solver("spencer")
    a = noncircular_search(left, solver, circle_search(left, solver).critical)
    b = noncircular_search(right, solver, circle_search(right, solver).critical)
    assert b.fs == pytest.approx(a.fs, rel=1e-6)
    np.testing.assert_allclose(b.critical.vertices, flip(a.critical.vertices), atol=1e-6)


def test_plugin_option_reports_the_polyline():
    scene = cases.acads_3a()
    p = Spencer.Params(noncircular=True, grid_nx=8, grid_ny=8, n_radii=8)
    res = Spencer(p).evaluate(scene, [], None, 0)
    assert isinstance(res.critical, P) and "noncircular" in res.notes
    circle = Spencer(Spencer.Params(grid_nx=8, grid_ny=8, n_radii=8)).evaluate(scene, [], None, 0)
    assert isinstance(circle.critical, geoslope.CircularSurface)
    assert res.fs_min < 0.9 * circle.fs_min
    assert Janbu.Params().noncircular is False  # off by default: existing studies unchanged
    with pytest.raises(ValidationError, match="noncircular"):
        Spencer.Params(noncircular=True, search=False)
    with pytest.raises(ValidationError, match="extra"):
        Bishop.Params(noncircular=True)  # moments about an arbitrary point on a polyline


def test_study_config_is_the_helper_scene():
    """configs/acads-3a-weak-seam.yaml (``scene.weak_layer``) writes the scene
    `cases.acads_3a` builds."""
    from pathlib import Path

    from geoslope.study.config import load_study

    study = load_study(Path(__file__).resolve().parents[2] / "configs" /
                       "acads-3a-weak-seam.yaml")
    a, b = cases.acads_3a(), study.scene
    np.testing.assert_allclose(b.ground, a.ground)
    np.testing.assert_allclose(b.water_table, a.water_table)
    np.testing.assert_allclose([b.toe, b.crest, (b.base, 0)], [a.toe, a.crest, (a.base, 0)])
    assert [la.material for la in b.layers] == [la.material for la in a.layers]
    for la, lb in zip(a.layers, b.layers, strict=True):
        np.testing.assert_allclose(lb.top, la.top)
    assert all(r.params.noncircular for r in study.references)


def test_thin_weak_layer_dips_and_checks_its_input():
    soil, weak = geoslope.Material(), geoslope.Material(cohesion=0.0, friction_angle=10.0)
    ground = [(0.0, 10.0), (10.0, 10.0), (20.0, 20.0), (40.0, 20.0)]
    scene = cases.thin_weak_layer(ground, 0.0, soil, weak, elevation=8.0, thickness=0.4,
                                  dip=5.0)
    top, bottom = scene.layers[1].top, scene.layers[2].top
    # facing -x: dipping toward the face, the seam descends toward -x
    assert np.degrees(np.arctan2(top[-1, 1] - top[0, 1], top[-1, 0] - top[0, 0])) == \
        pytest.approx(5.0)
    assert np.interp(10.0, *top.T) == pytest.approx(8.0)  # elevation at the toe's x
    np.testing.assert_allclose((top[:, 1] - bottom[:, 1]) * np.cos(np.radians(5.0)), 0.4)
    np.testing.assert_allclose([scene.toe, scene.crest], [(10.0, 10.0), (20.0, 20.0)])
    # a point in the seam belongs to the weak layer, just below it to the soil again
    assert scene.layer_index(np.array([(10.0, 7.8), (10.0, 7.5)])).tolist() == [1, 2]
    with pytest.raises(ValueError, match="thickness"):
        cases.thin_weak_layer(ground, 0.0, soil, weak, 8.0, 0.0)
    with pytest.raises(ValueError, match="base"):
        cases.thin_weak_layer(ground, 0.0, soil, weak, 8.0, 0.4, dip=-25.0)


def test_lem_only_study_stores_the_critical_polylines(tmp_path):
    """The study config runs without a packing; each reference's polyline survives the
    results file (kind and vertices) and has the stored FS."""
    from pathlib import Path

    from geoslope.io.output import write_results
    from geoslope.io.results import load_results
    from geoslope.study.config import load_study
    from geoslope.study.run import run_study

    study = load_study(Path(__file__).resolve().parents[2] / "configs" /
                       "acads-3a-weak-seam.yaml")
    res = run_study(study)
    assert not res.variants and res.state is None
    back = load_results(write_results(res, tmp_path / "acads.h5"))
    for name, ref in res.references.items():
        surface = back.reference_critical(name)
        assert isinstance(surface, P) and ref.fs_min < 1.3
        np.testing.assert_allclose(surface.vertices, ref.critical.vertices)
        solver = Solver(name, f_function="half-sine")
        assert evaluate_surfaces(study.scene, [surface], solver)[0][0] == \
            pytest.approx(ref.fs_min, rel=1e-9)


@pytest.mark.parametrize("method", ["janbu", "spencer"])
def test_with_a_tension_crack_the_polyline_ends_at_its_depth(method):
    """Paper slope with the crack z = 2c/γ tan(45° + φ/2): the search starts and ends on the
    crack line, finds an admissible mechanism (λ ≥ 0, no flag) a little below the circle."""
    crack = 2 * 20e3 / 18.5e3 * np.tan(np.radians(45 + 15 / 2))
    scene, solver = geoslope.slope_scene(tension_crack_depth=crack), Solver(method)
    circle = circle_search(scene, solver)
    res = noncircular_search(scene, solver, circle.critical)
    end = res.critical.vertices[-1]  # facing -x: the crest end is the last vertex
    assert end[1] == pytest.approx(scene.ground_y(np.array([end[0]]))[0] - crack, abs=1e-9)
    assert 0.9 * circle.fs < res.fs < circle.fs
    fs, flags, lam = evaluate_surfaces(scene, [res.critical], solver)
    assert fs[0] == pytest.approx(res.fs, rel=1e-9) and flags[0] == 0 and lam[0] >= 0
