"""Distance between slip surfaces on curves with known answers."""

import numpy as np
import pytest

import geoslope


@pytest.fixture(scope="module")
def flat() -> geoslope.Scene:
    """Flat ground at y = 20 over x in [0, 20]; toe and crest set for a height of 10 m."""
    ground = np.array([[0.0, 20.0], [20.0, 20.0]])
    return geoslope.Scene(ground=ground, base=0.0, layers=[geoslope.Layer(geoslope.Material(),
                                                                          ground)],
                          toe=np.array([0.0, 10.0]), crest=np.array([1.0, 20.0]))


def test_concentric_arcs_are_the_radius_difference_apart(flat):
    a = geoslope.CircularSurface((10.0, 12.0), 5.0)
    b = geoslope.CircularSurface((10.0, 12.0), 5.5)
    d = geoslope.surface_distance(a, b, flat)
    assert d.mean == pytest.approx(0.5, abs=1e-3)
    assert d.max == pytest.approx(0.5, abs=1e-3)
    assert d.mean_fraction == pytest.approx(0.05, abs=1e-4)
    assert d.max_fraction == pytest.approx(0.05, abs=1e-4)
    again = geoslope.surface_distance(b, a, flat)
    assert (again.mean, again.max) == pytest.approx((d.mean, d.max), abs=1e-9)


def test_a_bump_sets_the_maximum_not_the_mean(flat):
    line = geoslope.PolylineSurface([[0.0, 5.0], [20.0, 5.0]])
    bump = geoslope.PolylineSurface([[0.0, 5.0], [9.0, 5.0], [10.0, 7.0], [11.0, 5.0],
                                     [20.0, 5.0]])
    d = geoslope.surface_distance(line, bump, flat)
    assert d.max == pytest.approx(2.0, abs=1e-3)
    # the bump's legs (2 × √5 m) lie on average 1 m off the line: the mean is well below 1 m
    assert 0.02 < d.mean < 0.15
    assert geoslope.surface_distance(line, line, flat).max == pytest.approx(0.0, abs=1e-12)


def test_only_the_part_inside_the_slope_counts():
    scene = geoslope.slope_scene()
    a = geoslope.CircularSurface((3.66, 9.5), 7.0)
    # two polylines above the ground but for the same 0.4 m dip into the crest at x = 10
    dip = [[10.0, 8.6]]
    low = geoslope.PolylineSurface([[0.0, 12.0], [9.5, 12.0], *dip, [10.5, 12.0], [16.0, 12.0]])
    high = geoslope.PolylineSurface([[0.0, 13.7], [9.25, 13.7], *dip, [10.75, 13.7],
                                     [16.0, 13.7]])
    d_low, d_high = (geoslope.surface_distance(a, s, scene) for s in (low, high))
    assert (d_low.mean, d_low.max) == pytest.approx((d_high.mean, d_high.max), rel=1e-3)
    with pytest.raises(ValueError, match="no part inside the slope"):
        geoslope.surface_distance(a, geoslope.PolylineSurface([[0.0, 12.0], [16.0, 12.0]]),
                                  scene)
    bigger = geoslope.CircularSurface((3.66, 9.5), 7.3)
    d = geoslope.surface_distance(a, bigger, scene)
    assert d.mean == pytest.approx(0.3, rel=0.1)
    assert d.max > 0.3
    assert d.max_fraction == pytest.approx(d.max / 6.0)
