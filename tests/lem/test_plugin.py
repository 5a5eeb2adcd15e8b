"""The `lem` plugins: registered, configurable, and honest in what they return."""

import numpy as np
import pytest
from geoslope_lem.plugin import Bishop, LemParams, MorgensternPrice, Spencer
from pydantic import ValidationError

import geoslope
from geoslope.roles.registry import get_registry

NAMES = ["ordinary", "bishop", "janbu", "spencer", "morgenstern-price"]
C = geoslope.CircularSurface


def test_all_methods_are_registered():
    reg = get_registry(reload=True)
    for name in NAMES:
        cls = reg.get("references", name)
        assert issubclass(cls, geoslope.ReferenceMethod) and not cls.needs_state


def test_params_reject_bad_input_by_name():
    with pytest.raises(ValidationError, match="reject"):
        LemParams(reject=["geometry", "nonsense"])
    with pytest.raises(ValidationError, match="slices"):
        LemParams(slices=1)
    with pytest.raises(ValidationError, match="extra"):
        LemParams(slice=50)
    assert MorgensternPrice.Params(f_function="constant").f_function == "constant"
    with pytest.raises(ValidationError, match="f_function"):
        MorgensternPrice.Params(f_function="trapezoid")


def test_evaluate_flags_nan_and_search_arrays():
    scene = geoslope.slope_scene()
    surfaces = [C((4.0, 9.4), 6.4), C((5.0, 11.0), 8.0), C((40.0, 40.0), 1.0)]
    res = Spencer(Spencer.Params(grid_nx=6, grid_ny=5, n_radii=4)).evaluate(
        scene, surfaces, None, 0)
    assert res.fs.shape == res.flags.shape == (3,)
    assert res.flags[2] & 1 and np.isnan(res.fs[2])  # geometry: the circle misses the slope
    assert np.isnan(res.fs[0]) and res.flags[0] & (2 | 4)  # the paper's circle: no Spencer
    assert res.arrays["grid_fs"].shape == (5, 6)
    assert res.arrays["grid_x"].shape == (6,) and res.arrays["grid_y"].shape == (5,)
    assert isinstance(res.critical, C) and np.isfinite(res.fs_min)
    assert np.nanmin(res.arrays["grid_fs"]) >= res.fs_min - 1e-12
    assert "without an admissible FS" in res.notes


def test_search_disabled_gives_min_over_given_surfaces():
    scene = geoslope.slope_scene()
    surfaces = [C((4.0, 9.4), 6.4), C((5.0, 11.0), 8.0)]
    res = Bishop(Bishop.Params(search=False)).evaluate(scene, surfaces, None, 0)
    assert res.fs_min == pytest.approx(np.nanmin(res.fs))
    assert res.critical is surfaces[int(np.nanargmin(res.fs))]
    assert "grid_fs" not in res.arrays


def test_facing_plus_x_search_reports_the_scene_frame():
    mat = geoslope.Material()
    left = geoslope.slope_scene(material=mat)
    right = geoslope.slope_scene(material=mat, facing=1, toe=(12.0, 3.0))
    p = Bishop.Params(grid_nx=8, grid_ny=8, n_radii=8)
    a = Bishop(p).evaluate(left, [], None, 0)
    b = Bishop(p).evaluate(right, [], None, 0)
    assert a.fs_min == pytest.approx(b.fs_min, rel=1e-6)
    # mirror of x about the midpoint of the two toes' distance: 4 + 12 = 16
    assert b.critical.center[0] == pytest.approx(16.0 - a.critical.center[0], abs=1e-6)
    assert np.all(np.diff(b.arrays["grid_x"]) > 0)
    np.testing.assert_allclose(b.arrays["grid_fs"], a.arrays["grid_fs"][:, ::-1], rtol=1e-9)


def test_bad_scene_and_surface_input_name_the_field():
    from geoslope_lem.methods import Solver, evaluate_surfaces

    scene = geoslope.slope_scene(water_table=np.array([(5.0, 4.0), (2.0, 4.0)]))
    with pytest.raises(ValueError, match="scene.water_table"):
        evaluate_surfaces(scene, [C((4.0, 9.4), 6.4)])
    with pytest.raises(ValueError, match="surfaces\\[0\\]"):
        evaluate_surfaces(geoslope.slope_scene(), ["not a surface"])
    with pytest.raises(ValueError, match="method"):
        Solver("fellenius")


def test_log_spiral_reference_is_the_bound_and_says_where_it_does_not_apply():
    from geoslope_lem.logspiral import log_spiral_fs

    from geoslope.model.scene import Material

    ref = get_registry(reload=True).get("references", "log-spiral")
    assert not ref.needs_state
    scene = geoslope.slope_scene()
    res = ref(ref.Params()).evaluate(scene, [C((4.0, 9.4), 6.4)], None, 0)
    m = scene.layers[0].material
    assert res.fs_min == pytest.approx(log_spiral_fs(6.0, 60.0, m.cohesion, m.friction_angle,
                                                     m.unit_weight), rel=1e-9)
    assert res.fs.shape == (1,) and np.isnan(res.fs[0]) and res.flags[0] == 1
    # φ = 0 is Chen's circle, c = 0 the infinite slope; no strength at all has no bound
    frictionless = geoslope.slope_scene(material=Material(friction_angle=0.0))
    res = ref(ref.Params()).evaluate(frictionless, [], None, 0)
    assert res.fs_min == pytest.approx(log_spiral_fs(6.0, 60.0, m.cohesion, 0.0,
                                                     m.unit_weight), rel=1e-9)
    strengthless = geoslope.slope_scene(material=Material(cohesion=0.0, friction_angle=0.0))
    res = ref(ref.Params()).evaluate(strengthless, [], None, 0)
    assert np.isnan(res.fs_min) and "c > 0 or φ > 0" in res.notes
    wet = geoslope.slope_scene(water_table=np.array([[0.0, 5.0], [16.0, 8.0]]))
    res = ref(ref.Params()).evaluate(wet, [], None, 0)
    assert np.isnan(res.fs_min) and "water table" in res.notes


@pytest.mark.parametrize("method", ["bishop", "spencer", "janbu"])
def test_one_thread_and_two_give_the_same_bits(method):
    """On one Numba thread (a side-by-side study's own process) `solve_many` runs the serial
    kernel, on two the parallel one: the same FS, flags and λ to the bit."""
    import numba
    from geoslope_lem.methods import Solver, evaluate_surfaces

    scene = geoslope.slope_scene()
    rng = np.random.default_rng(5)
    circles = [geoslope.CircularSurface((x, y), r) for x, y, r in zip(
        rng.uniform(2.0, 8.0, 60), rng.uniform(9.0, 13.0, 60), rng.uniform(6.0, 12.0, 60),
        strict=True)]
    threads = numba.get_num_threads()
    runs = []
    try:
        for n in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
            numba.set_num_threads(n)
            runs.append(evaluate_surfaces(scene, circles, Solver(method=method)))
    finally:
        numba.set_num_threads(threads)
    for a, b in zip(*runs, strict=True):
        np.testing.assert_array_equal(a, b)
    assert np.isfinite(runs[0][0]).sum() > 20
