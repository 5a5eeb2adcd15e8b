"""`scene.weak_layer`: a thin seam given by thickness, depth or elevation, dip and material
makes the two layer tops (docs/method.md §1, "Layers")."""

import numpy as np
import pytest

from geoslope.study.config import SceneConfig, StudyError, parse_study

SURFACES = "surfaces: {plugin: circular, centers: {x: [0, 5, 1], y: [10, 12, 1]}, " \
           "radii: {range: [5, 8, 1]}}\n"


def seam(facing=-1, **kw):
    toe = (4.0, 3.0) if facing == -1 else (12.0, 3.0)
    base = {"thickness": 0.5, "material": {"cohesion": 0.0, "friction_angle": 10.0}}
    return SceneConfig(height=6.0, angle=45.0, toe=toe, facing=facing,
                       weak_layer={**base, **kw}).build()


@pytest.mark.parametrize("facing", [-1, 1])
@pytest.mark.parametrize("dip", [0.0, 10.0, -7.0])
def test_the_seam_lies_where_its_depth_dip_and_thickness_put_it(facing, dip):
    scene = seam(facing, depth=4.0, dip=dip)
    soil, weak, below = scene.layers
    assert [lay.name for lay in scene.layers] == ["soil", "seam", "below"]
    assert weak.material.cohesion == 0.0 and below.material == soil.material
    top = lambda x: np.interp(x, *weak.top.T)  # noqa: E731
    bottom = lambda x: np.interp(x, *below.top.T)  # noqa: E731
    cx, cy = scene.crest
    assert top(cx) == pytest.approx(cy - 4.0)
    # dip > 0 descends toward the face, i.e. along -facing in x
    toward_face = cx + facing * 1.0  # the face lies on the side the slope faces
    assert top(toward_face) - top(cx) == pytest.approx(-np.tan(np.radians(dip)), abs=1e-12)
    # thickness normal to the seam
    normal = (top(cx) - bottom(cx)) * np.cos(np.radians(dip))
    assert normal == pytest.approx(0.5)
    np.testing.assert_array_equal(weak.top[:, 0], [scene.xmin, scene.xmax])
    # points above, inside and below the seam belong to the soil, the seam, the soil below
    xy = np.array([[cx, top(cx) + 0.1], [cx, top(cx) - 0.2], [cx, bottom(cx) - 0.1]])
    np.testing.assert_array_equal(scene.layer_index(xy), [0, 1, 2])


def test_elevation_at_the_toe_and_an_own_soil_below():
    scene = seam(elevation=2.0, dip=5.0, below={"cohesion": 40e3})
    _, weak, below = scene.layers
    assert np.interp(scene.toe[0], *weak.top.T) == pytest.approx(2.0)
    assert below.material.cohesion == 40e3


def test_bad_seams_are_refused_naming_the_key():
    def errors(text):
        with pytest.raises(StudyError) as info:
            parse_study(text + SURFACES)
        return str(info.value)

    msg = errors("scene:\n  weak_layer: {thickness: -1, depth: 2, material: {}}\n")
    assert "scene.weak_layer.thickness" in msg and "greater than 0" in msg
    msg = errors("scene:\n  weak_layer: {thickness: 0.5, depth: 8.9, material: {}}\n")
    assert "scene.weak_layer.depth" in msg and "not above the base" in msg
    msg = errors("scene:\n  weak_layer: {thickness: 0.5, elevation: 12, material: {}}\n")
    assert "scene.weak_layer.elevation" in msg and "above the ground everywhere" in msg
    msg = errors("scene:\n  weak_layer: {thickness: 0.5, material: {}}\n")
    assert "exactly one of depth" in msg
    msg = errors("scene:\n  weak_layer: {thickness: 0.5, depth: 2}\n")
    assert "scene.weak_layer.material" in msg
    msg = errors("scene:\n  weak_layer: {thickness: 0.5, depth: 2, material: {}}\n"
                 "  layers: [{top: [[0, 1], [16, 1]]}]\n")
    assert "both given" in msg


def test_the_limit_equilibrium_methods_see_the_seam():
    # a circle through a frictionless, cohesionless seam: Bishop's FS drops
    from geoslope_lem.plugin import Bishop

    import geoslope

    text = ("scene:\n  height: 6\n  angle: 45\n  weak_layer: {thickness: 0.6, depth: 5.0, "
            "material: {cohesion: 1.0, friction_angle: 1.0}}\n")
    layered = parse_study(text + SURFACES).scene
    plain = parse_study("scene: {height: 6, angle: 45}\n" + SURFACES).scene
    circle = [geoslope.CircularSurface((5.0, 14.0), 10.4, -1)]  # lowest point in the seam
    fs = [Bishop(Bishop.Params()).evaluate(s, circle, None, 0).fs[0] for s in (layered, plain)]
    assert np.isfinite(fs).all() and fs[0] < 0.9 * fs[1]


@pytest.mark.parametrize("dip", [0.0, 10.0])
def test_the_figures_draw_the_seams_top_and_bottom_below_the_ground(dip):
    import matplotlib.pyplot as plt

    from geoslope.io.figures import LAYER_GID, plot_layers

    scene = seam(depth=4.0, dip=dip)
    fig, ax = plt.subplots()
    try:
        lines = plot_layers(ax, scene)
        assert [ln.get_gid() for ln in ax.lines] == [LAYER_GID] * 2
        assert [ln.get_label() for ln in lines] == ["soil / seam", "seam / below"]
        for line, layer in zip(lines, scene.layers[1:], strict=True):
            xy = line.get_xydata()
            drawn = np.isfinite(xy[:, 1])
            assert drawn.sum() > 100
            np.testing.assert_allclose(xy[drawn, 1], np.interp(xy[drawn, 0], *layer.top.T))
            # not drawn above the ground (a dipping seam rises out of the face)
            assert np.all(xy[drawn, 1] < scene.ground_y(xy[drawn, 0]))
            hidden = ~drawn
            assert np.all(np.interp(xy[hidden, 0], *layer.top.T)
                          >= scene.ground_y(xy[hidden, 0]))
    finally:
        plt.close(fig)
    fig, ax = plt.subplots()
    try:
        plain = SceneConfig(height=6.0, angle=45.0).build()
        assert plot_layers(ax, plain) == [] and not ax.lines
    finally:
        plt.close(fig)


def test_a_surface_measures_its_length_in_each_layer():
    import geoslope

    scene = seam(depth=4.0)  # flat seam, top at y 5 m, bottom 4.5 m; crest (10, 9)
    v = np.array([[10.5, 9.5], [10.75, 4.75], [14.75, 4.75], [15.25, 9.5]])
    surface = geoslope.PolylineSurface(v, -1)
    lengths = surface.layer_lengths(scene, n=20_000)
    assert lengths.shape == (3,) and lengths[2] == 0.0
    # the two steep pieces cross the soil from the ground (y 9) to the seam's top (y 5),
    # and the seam's upper half; the flat piece lies in the seam
    steep = [np.hypot(0.25, 4.75), np.hypot(0.5, 4.75)]
    in_seam = 4.0 + sum(s * 0.25 / 4.75 for s in steep)
    assert lengths[1] == pytest.approx(in_seam, rel=2e-3)
    assert lengths[0] == pytest.approx(sum(steep) * 4.0 / 4.75, rel=2e-3)
