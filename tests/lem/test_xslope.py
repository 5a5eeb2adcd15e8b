"""Same geometry, same fixed circles: within 0.5 % of xslope (test-only dependency), also with
the tension crack full of water (xslope's ``tcrack_water``)."""

import numpy as np
import pytest
from geoslope_lem.methods import (
    DEFAULT_REJECT,
    Solver,
    circle_search,
    evaluate_surfaces,
    reject_mask,
)

import geoslope
from tests.lem import cases

pytest.importorskip("xslope")
from tests.lem.xslope_bridge import (  # noqa: E402
    xslope_fs,
    xslope_model,
    xslope_polyline_fs,
    xslope_search,
)

C = geoslope.CircularSurface
PAPER = [C((4.0, 9.4), 6.4), C((3.8, 10.8), 7.8), C((5.0, 11.0), 8.0),
         C((3.0, 11.0), 8.0)]
LAYERED = [C((35, 45), 26), C((38, 40), 22), C((33, 50), 32), C((40, 38), 16)]
METHODS = ["ordinary", "bishop", "janbu", "spencer", "morgenstern-price"]


CRACK = 2 * 20e3 / 18.5e3 * np.tan(np.radians(45 + 15 / 2))  # 2c/γ √Kp, ≈ 2.8 m


@pytest.fixture(scope="module")
def models():
    scene, lines = cases.layered_water()
    paper = geoslope.slope_scene()
    wet = geoslope.slope_scene(tension_crack_depth=CRACK, tension_crack_water=1.0,
                               tension_crack_steps=0)   # xslope's crack: this depth alone
    return {"paper": (paper, xslope_model(paper), PAPER),
            "layered": (scene, xslope_model(scene, lines), LAYERED),
            "crack-water": (wet, xslope_model(wet), PAPER)}


@pytest.mark.parametrize("name", ["paper", "layered", "crack-water"])
@pytest.mark.parametrize("method", METHODS)
def test_fixed_circles_match_xslope(models, name, method):
    scene, model, circles = models[name]
    ours, flags, _ = evaluate_surfaces(scene, circles, Solver(method))
    ours = np.where(flags & reject_mask(DEFAULT_REJECT), np.nan, ours)
    theirs = np.array([xslope_fs(model, c, method) for c in circles])
    both = np.isfinite(ours) & np.isfinite(theirs)
    rigorous = method in ("spencer", "morgenstern-price")
    assert both.sum() >= (0 if rigorous and name == "paper" else len(circles) // 2 + 1)
    if name == "crack-water":  # xslope's own tension-crack water force (its slice ``t``)
        assert model["tcrack_water"] == pytest.approx(CRACK)
    np.testing.assert_allclose(ours[both], theirs[both], rtol=5e-3)
    # where xslope finds no admissible solution, neither do we (no number is invented)
    assert np.isnan(ours[np.isnan(theirs)]).all()


def test_paper_bishop_critical_matches_xslope(models):
    scene, model, _ = models["paper"]
    ours = circle_search(scene, Solver("bishop")).fs
    theirs, _ = xslope_search(model, "bishop")
    assert ours == pytest.approx(theirs, rel=0.01)


@pytest.mark.parametrize("method", ["janbu", "spencer", "morgenstern-price"])
def test_weak_seam_polylines_match_xslope(method):
    """ACADS 3: the published 3(b) polyline and our searched 3(a) critical polyline, both
    through the 0.5 m seam, within 0.5 % of xslope on the same polyline."""
    from geoslope_lem.noncircular import noncircular_search

    scene = cases.acads_3a()
    model = xslope_model(scene)
    solver = Solver(method)
    searched = noncircular_search(scene, solver, circle_search(scene, solver).critical)
    for vertices in (cases.ACADS_3_SURFACE, searched.critical.vertices):
        ours = evaluate_surfaces(scene, [geoslope.PolylineSurface(vertices)], solver)[0][0]
        assert ours == pytest.approx(xslope_polyline_fs(model, vertices, method), rel=5e-3)
