"""circular surface generator: grids, radius rules, dropped circles, config errors."""

from __future__ import annotations

import logging

import numpy as np
import pytest
from geoslope_surfaces.plugin import Circular

import geoslope

SCENE = geoslope.slope_scene()


def make(**kw) -> Circular:
    return Circular(Circular.Params(**kw))


def exits_inside(cx: float, cy: float, r: float) -> bool:
    """Analytic: the lower arc is above the ground at both domain edges and above the base."""
    def arc_y(x):
        h = r * r - (x - cx) ** 2
        return np.inf if h < 0 else cy - np.sqrt(h)

    return (arc_y(SCENE.xmin) > SCENE.ground_y(SCENE.xmin)
            and arc_y(SCENE.xmax) > SCENE.ground_y(SCENE.xmax) and cy - r > SCENE.base)


def test_list_of_radii_on_a_grid():
    gen = make(centers={"x": [3.0, 5.0, 0.5], "y": [10.0, 11.0, 0.5]}, radii=[7.0, 8.0])
    circles = gen.generate(SCENE, None)
    grid = [(x, y, r) for x in (3.0, 3.5, 4.0, 4.5, 5.0) for y in (10.0, 10.5, 11.0)
            for r in (7.0, 8.0)]
    expected = {g for g in grid if exits_inside(*g)}
    assert 0 < len(expected) < len(grid)  # some leave the domain under ground at x = 0
    assert {(*c.center, c.radius) for c in circles} == expected
    for c in circles:
        crest, toe = c.ground_crossings(SCENE)
        assert crest[0] > toe[0]  # facing -x: the crest side is on the right
        assert SCENE.xmin < toe[0] and crest[0] < SCENE.xmax
        step = np.pi * c.radius / 1999  # ground_crossings samples the arc 2000 times
        np.testing.assert_allclose(np.hypot(*(np.array([crest, toe]) - c.center).T),
                                   c.radius, atol=2 * step)


def test_radius_range_is_inclusive():
    gen = make(centers={"x": [4.0, 4.0, 1.0], "y": [10.0, 10.0, 1.0]},
               radii={"range": [6.5, 8.0, 0.5]})
    assert [c.radius for c in gen.generate(SCENE, None)] == pytest.approx([6.5, 7.0, 7.5, 8.0])


def test_through_toe_plus_extra():
    gen = make(centers={"x": [3.0, 5.0, 1.0], "y": [10.0, 12.0, 1.0]},
               radii={"through_toe": True, "extra": 4, "step": 0.3})
    circles = gen.generate(SCENE, None)
    by_center: dict = {}
    for c in circles:
        by_center.setdefault(c.center, []).append(c.radius)
    assert len(by_center) == 9
    for (cx, cy), radii in by_center.items():
        r0 = np.hypot(cx - SCENE.toe[0], cy - SCENE.toe[1])
        tried = r0 + 0.3 * np.arange(5)
        assert radii == pytest.approx([r for r in tried if exits_inside(cx, cy, r)])
        assert radii[0] == pytest.approx(r0)


def test_circles_not_cutting_the_slope_are_dropped_and_counted(caplog):
    # centre (1, 9.5) through the toe leaves the domain under ground at x = 0;
    # radius 2 about (5, 12) stays in the air; (12, 5) lies below the crest.
    gen = make(centers={"x": [1.0, 12.0, 11.0], "y": [5.0, 9.5, 4.5]},
               radii={"through_toe": True, "extra": 0, "step": 0.1})
    with caplog.at_level(logging.INFO), pytest.raises(ValueError, match="no circle"):
        gen.generate(SCENE, None)
    assert "0 circles kept, 4 dropped" in caplog.text
    air = make(centers={"x": [5.0, 5.0, 1.0], "y": [12.0, 12.0, 1.0]}, radii=[2.0, 9.5])
    with caplog.at_level(logging.INFO):
        kept = air.generate(SCENE, None)
    assert [c.radius for c in kept] == [9.5] and "1 dropped" in caplog.text


@pytest.mark.parametrize("bad, key", [
    ({"centers": {"x": [3, 5, 0], "y": [10, 11, 0.5]}, "radii": [7.0]}, "centers.x"),
    ({"centers": {"x": [3, 5, 1], "y": [12, 11, 0.5]}, "radii": [7.0]}, "centers.y"),
    ({"centers": {"x": [3, 5, 1], "y": [10, 11, 0.5]}, "radii": [-1.0]}, "radii"),
    ({"centers": {"x": [3, 5, 1], "y": [10, 11, 0.5]}, "radii": {"range": [5, 6, -1]}}, "radii"),
    ({"centers": {"x": [3, 5, 1], "y": [10, 11, 0.5]}, "radii": [7.0], "spacing": 1}, "spacing"),
])
def test_bad_config_names_the_key(bad, key):
    with pytest.raises(ValueError, match=key.replace(".", r"\.")):
        Circular.Params(**bad)


def test_registered_through_entry_points():
    from geoslope.roles.registry import get_registry

    assert get_registry().get("surfaces", "circular") is Circular


def test_polyline_surfaces_cut_the_slope_reproducibly():
    from geoslope_surfaces.polyline import Polyline

    gen = Polyline(Polyline.Params(count=60, seed=3, toe_window=0.4))
    a, b = gen.generate(SCENE, None), gen.generate(SCENE, None)
    assert len(a) == 60
    assert all(np.array_equal(p.vertices, q.vertices) for p, q in zip(a, b, strict=True))
    other = Polyline(Polyline.Params(count=60, seed=4)).generate(SCENE, None)
    assert not np.array_equal(a[0].vertices, other[0].vertices)
    h = SCENE.height
    for p in a:
        crest, toe = p.ground_crossings(SCENE)
        assert abs(toe[0] - SCENE.toe[0]) <= 0.4 + 0.03 * h
        behind = crest[0] - SCENE.crest[0]
        assert 0.2 * h - 0.03 * h <= behind <= 1.2 * h + 0.03 * h
        inner = p.vertices[2:-2]
        assert np.all(inner[:, 1] < SCENE.ground_y(inner[:, 0]))
        assert np.all(inner[:, 1] > SCENE.base)


def test_polyline_config_errors_name_the_key():
    from geoslope_surfaces.polyline import Polyline

    with pytest.raises(ValueError, match="crest_offset"):
        Polyline.Params(crest_offset=(1.0, 0.5))
    with pytest.raises(ValueError, match="segments"):
        Polyline.Params(segments=1)


def test_radii_of_no_known_form_get_one_clear_error():
    with pytest.raises(ValueError, match="expected a list of radii") as err:
        Circular.Params(centers={"x": [3, 5, 1], "y": [10, 11, 0.5]}, radii=5.0)
    assert err.value.error_count() == 1
    with pytest.raises(ValueError, match=r"radii\.through_toe\.extra") as err:
        Circular.Params(centers={"x": [3, 5, 1], "y": [10, 11, 0.5]},
                        radii={"through_toe": True, "extra": -1})
    assert err.value.error_count() == 1


def test_a_surface_shallower_than_the_tension_crack_is_cut_where_it_is_deepest():
    """A deeper crack never drops a surface: on one nowhere that deep the crack reaches
    its deepest point (docs/validation.md, "Plausibility")."""
    import dataclasses

    scene = geoslope.slope_scene()   # the paper's slope: toe (4, 3), 6 m high at 60°
    deep = geoslope.CircularSurface((4.0, 9.4), 6.4)
    below = scene.ground_y(deep.sample(2000)[:, 0]) - deep.sample(2000)[:, 1]
    reach = float(below[np.isfinite(below)].max())
    shallow = dataclasses.replace(scene, tension_crack_depth=0.9 * reach)
    past = dataclasses.replace(scene, tension_crack_depth=1.1 * reach)
    assert deep.cuts(scene) and deep.cuts(shallow) and deep.cuts(past)
    assert deep.crack_depth(shallow) == pytest.approx(0.9 * reach)
    assert deep.crack_depth(past) == pytest.approx(reach, rel=1e-3)
    foot = deep.crack_foot(past)
    assert scene.ground_y(foot[0]) - foot[1] == pytest.approx(reach, rel=1e-3)


def test_a_circle_leaves_a_vertical_face_where_it_meets_it():
    """Ground crossings are found on the surface, not by projecting a sample up the face
    (which put a mid-face exit at the crest corner)."""
    scene = geoslope.slope_scene(height=5.0, angle=90.0, toe=(8.0, 3.0), width=19.0)
    surface = geoslope.CircularSurface((3.8, 9.868), 6.54)
    crest_side, toe_side = surface.ground_crossings(scene)
    x_face = scene.crest[0]
    assert toe_side[0] == pytest.approx(x_face, abs=1e-3)
    y = 9.868 - np.sqrt(6.54 ** 2 - (toe_side[0] - 3.8) ** 2)
    assert toe_side[1] == pytest.approx(y, abs=1e-3) and 3.0 < toe_side[1] < 8.0
    # on flat ground the crossing is the circle's own intersection with it
    assert crest_side[1] == pytest.approx(8.0)
    assert crest_side[0] == pytest.approx(3.8 + np.sqrt(6.54 ** 2 - 1.868 ** 2), abs=1e-5)


@pytest.mark.parametrize("clearance", [0.02, 1e-4])
def test_a_circle_grazing_the_toe_slides_on_its_crest_side_run_as_the_slices_do(clearance):
    """A circle that passes just above the toe corner (`clearance` m, below the sampling
    step) and dips below the toe level in front of it: the mass is the crest-side run, the
    sliver in front of the toe is not part of it, and the ends are those of the slices."""
    from geoslope_lem.methods import slice_table

    scene = geoslope.slope_scene(height=8.0, angle=65.0, toe=(8.4, 4.0), width=23.5)
    toe = scene.toe
    r = 9.55
    # centre whose lower arc runs `clearance` above the toe corner, 1 m toe-side of it
    # at its lowest point, so that it dips below the toe level in front of the toe
    dx = 1.0
    cx = toe[0] - dx
    cy = toe[1] + clearance + np.sqrt(r * r - dx * dx)
    surface = geoslope.CircularSurface((cx, cy), r)
    assert cy - r < toe[1] - 0.02   # dips below the toe level in front of the toe
    crest_side, toe_side = surface.ground_crossings(scene)
    assert toe_side[0] >= toe[0] - 1e-9   # not the far exit in front of the toe
    assert toe_side[0] == pytest.approx(toe[0], abs=0.05)
    slices = slice_table(scene, surface)
    assert slices["x"][0] == pytest.approx(toe_side[0], abs=1e-3)
    assert slices["x"][-1] == pytest.approx(crest_side[0], abs=1e-3)
    assert surface.cuts(scene)


def test_kept_ground_crossings_follow_the_surface_and_the_ground():
    c = geoslope.CircularSurface((4.0, 10.4), 7.4)
    first = c.ground_crossings(SCENE)
    first[:] = 0.0  # the caller's copy: the kept crossings are not changed
    np.testing.assert_array_equal(c.ground_crossings(SCENE),
                                  geoslope.CircularSurface((4.0, 10.4), 7.4).ground_crossings(
                                      SCENE))
    c.radius = 6.0  # the same object, another circle
    np.testing.assert_array_equal(c.ground_crossings(SCENE),
                                  geoslope.CircularSurface((4.0, 10.4), 6.0).ground_crossings(
                                      SCENE))
    lower = geoslope.slope_scene(height=5.0)  # another ground
    np.testing.assert_array_equal(c.ground_crossings(lower),
                                  geoslope.CircularSurface((4.0, 10.4), 6.0).ground_crossings(
                                      lower))
    assert not np.array_equal(c.ground_crossings(lower), c.ground_crossings(SCENE))
