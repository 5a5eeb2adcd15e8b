"""Mohr–Coulomb weights and 'run' load passing (docs/method.md §"Mohr–Coulomb weights")."""

import numpy as np
import pytest
from geoslope_weights.mohr_coulomb import (
    MohrCoulombParams,
    MohrCoulombWeights,
    band_average,
    surface_lengths,
)

import geoslope
from geoslope.method.settings import ReductionConfig
from geoslope.method.strength_reduction import reduce_strength
from geoslope.roles.registry import get_registry

from .conftest import CIRCLES, SCENE

PROGRESSIVE = ReductionConfig(mode="progressive")

LAW = geoslope.SofteningLaw()


class Never(geoslope.FailureCriterion):
    """Leaves the decision to the engine's own rule (no intact edge left to take a load)."""

    name = "never"

    def slid(self, e1, broken, load, capacity, ptr, factor):
        return np.zeros(len(ptr) - 1, bool)


def test_surface_lengths_partition_the_span():
    pos = np.array([0.3, 0.1, 0.7, 0.4])
    ell = surface_lengths(pos, (0.0, 1.0))
    assert ell.sum() == pytest.approx(1.0)
    # cuts at 0, .2, .35, .55, 1: 0.3 -> [.2, .35], 0.1 -> [0, .2], 0.7 -> [.55, 1], 0.4 -> ...
    np.testing.assert_allclose(ell, [0.15, 0.2, 0.45, 0.2])
    np.testing.assert_allclose(surface_lengths(np.arange(5.0), None), np.ones(5))


def test_band_average_conserves_a_uniform_sum_and_smooths():
    pos = np.arange(20) * 0.1
    ell = np.full(20, 0.1)
    v = np.where(np.arange(20) % 2 == 0, 3.0, -1.0)   # alternating tension and compression
    out = band_average(pos, v, ell, width=0.35)         # k-1, k, k+1 in every interior band
    np.testing.assert_allclose(out[1:-1], [v[k - 1:k + 2].mean() for k in range(1, 19)])
    assert np.ptp(out[1:-1]) < np.ptp(v) / 2
    np.testing.assert_array_equal(band_average(pos, v, ell, 0.0), v)


@pytest.fixture(scope="module")
def weighed(traced):
    return traced


def arc_inside_ground(surface, scene, n=200_001):
    """Length (m) of the circle below the ground line, by fine sampling."""
    t = np.linspace(np.pi, 2 * np.pi, n)
    x = surface.center[0] + surface.radius * np.cos(t)
    y = surface.center[1] + surface.radius * np.sin(t)
    return np.count_nonzero(y < scene.ground_y(x)) * (t[1] - t[0]) * surface.radius


def test_cohesion_sums_to_c_times_the_surface_length(weighed):
    # perfectly brittle weights keep only friction after yield and the tension cut-off
    # keeps the friction >= 0, so E2pre - E2post is the cohesive part: c · ℓ_k · arm over
    # bonded contacts, Σ = c · L · r up to the unbonded ones
    state, surfaces, seqs = weighed
    c = SCENE.material.cohesion
    model = MohrCoulombWeights(MohrCoulombParams(residual_cohesion=0.0, tension="cutoff"))
    for surface, seq in zip(surfaces, seqs, strict=True):
        w = model.weights(state, seq, surface, SCENE)
        bonded = state.bonded[seq.contacts].mean()
        expected = c * arc_inside_ground(surface, SCENE) * surface.radius * bonded
        assert (w.e2_pre - w.e2_post).sum() == pytest.approx(expected, rel=0.05)
        np.testing.assert_array_equal(w.e3, ~state.bonded[seq.contacts])
        assert np.all(w.e2_post <= w.e2_pre) and np.all(w.e2_post >= 0)
        # on the Mohr–Coulomb envelope tension only lowers the strength, down to 0
        envelope = MohrCoulombWeights(MohrCoulombParams(residual_cohesion=0.0))
        we = envelope.weights(state, seq, surface, SCENE)
        assert np.all(we.e2_pre <= w.e2_pre + 1e-9) and np.all(we.e2_pre >= 0)
        assert np.any(we.e2_pre < w.e2_pre - 1e-6)


def test_plastic_run_passing_slides_at_the_surface_limit(weighed):
    # with E2post = E2pre a yielded run keeps its capacity: the engine's own rule slides
    # the sequence exactly when ΣE1 > ΣE2pre / F, whatever the force-chain pattern
    state, surfaces, seqs = weighed
    model = MohrCoulombWeights()
    weights = [model.weights(state, s, c, SCENE) for s, c in zip(seqs, surfaces, strict=True)]
    limit = np.array([w.e2_pre.sum() / w.e1.sum() for w in weights])
    res = reduce_strength(weights, Never(), LAW, impact_factor=1.0, passing="run")
    np.testing.assert_allclose(res.fs, limit, atol=0.0011)
    # each broken edge shedding its own overload wastes the spare capacity of the others
    edge = reduce_strength(weights, Never(), LAW, impact_factor=1.0, passing="edge")
    assert np.all(edge.fs <= limit + 0.0011)
    assert np.any(edge.fs < limit - 0.05)


def test_brittle_yield_lies_between_residual_and_peak(weighed):
    state, surfaces, seqs = weighed
    model = MohrCoulombWeights(MohrCoulombParams(residual_cohesion=0.5))
    weights = [model.weights(state, s, c, SCENE) for s, c in zip(seqs, surfaces, strict=True)]
    criterion = get_registry().get("criterion", "moment-balance")()
    fs = reduce_strength(weights, criterion, LAW, passing="run").fs
    peak = np.array([w.e2_pre.sum() / w.e1.sum() for w in weights])
    residual = np.array([(w.e2_post + w.e2_fixed).sum() / w.e1.sum() for w in weights])
    assert np.all(fs >= residual - 0.0011) and np.all(fs <= peak + 0.0011)


def test_softening_scales_the_friction_not_the_cohesion(weighed):
    # halving tanφ after yield (the paper's half-angle idea) leaves the cohesion: the FS
    # stays above the fully softened strength ratio Σ(E2fixed + ½ E2post) / ΣE1
    state, surfaces, seqs = weighed
    weights = [MohrCoulombWeights().weights(state, s, c, SCENE)
               for s, c in zip(seqs, surfaces, strict=True)]
    half = geoslope.SofteningLaw(peak=0.5, residual=0.5)
    fs = reduce_strength(weights, Never(), half, passing="run").fs
    peak = np.array([w.e2_pre.sum() / w.e1.sum() for w in weights])
    softened = np.array([(w.e2_fixed + 0.5 * w.e2_post).sum() / w.e1.sum() for w in weights])
    assert np.all(fs >= softened - 0.0011) and np.all(fs <= peak + 0.0011)
    assert np.all(softened > 0.6 * peak)  # cohesion carries most of this slope's strength


def test_run_passing_needs_the_fixed_point_mode(weighed):
    state, surfaces, seqs = weighed
    w = [MohrCoulombWeights().weights(state, seqs[0], surfaces[0], SCENE)]
    with pytest.raises(ValueError, match="passing 'run' needs mode 'fixed-point'"):
        reduce_strength(w, Never(), LAW, settings=PROGRESSIVE, passing="run")


def test_weights_from_the_recorded_crossings_are_identical(weighed):
    # the path search records the ground crossings on the sequence; weighing with them or
    # finding them again gives the same weights bit for bit
    from dataclasses import replace

    state, surfaces, seqs = weighed
    model = MohrCoulombWeights(MohrCoulombParams())
    for surface, seq in zip(surfaces, seqs, strict=True):
        assert np.array_equal(seq.crossings, surface.ground_crossings(SCENE))
        a = model.weights(state, seq, surface, SCENE)
        b = model.weights(state, replace(seq, crossings=None), surface, SCENE)
        for name in ("e1", "e2_pre", "e2_post", "e3", "tension"):
            assert np.array_equal(getattr(a, name), getattr(b, name)), name


def test_pore_pressure_takes_tanphi_u_l_off_the_normal_force(weighed):
    """Below a water table the friction of the packing's forces falls by tanφ · (band-averaged
    u ℓ thickness) · arm per contact (N′ = N − U, as in the slices); a table below the
    surfaces changes nothing."""
    import dataclasses

    from geoslope_weights.mohr_coulomb import surface_lengths

    state, surfaces, seqs = weighed
    model = MohrCoulombWeights(MohrCoulombParams(tension="cutoff", normal_force="packing"))
    wet = dataclasses.replace(SCENE, water_table=np.array([[0.0, 2.5], [9.0, 2.5]]))
    dry_low = dataclasses.replace(SCENE, water_table=np.array([[0.0, -1.0], [9.0, -1.0]]))
    width = model.params.normal_band * float(state.radius.mean())
    for surface, seq in zip(surfaces, seqs, strict=True):
        dry = model.weights(state, seq, surface, SCENE)
        np.testing.assert_array_equal(model.weights(state, seq, surface, dry_low).e2_pre,
                                      dry.e2_pre)
        w = model.weights(state, seq, surface, wet)
        points = state.point[seq.contacts]
        pos = surface.arc_position(points)
        ell = surface_lengths(pos, tuple(surface.arc_position(seq.crossings)))
        _, _, arm = surface.frame(points)
        u = wet.gamma_water * np.maximum(2.5 - points[:, 1], 0.0)
        drop = SCENE.material.tan_phi * band_average(pos, u * ell * state.thickness, ell,
                                                     width) * arm
        # where neither the wet nor the dry friction is cut off at 0
        free = w.e2_post > 0
        assert free.sum() > 10 and np.any(drop[free] > 0)
        np.testing.assert_allclose(dry.e2_post[free] - w.e2_post[free], drop[free],
                                   rtol=1e-9, atol=1e-9 * dry.e2_post.max())
        assert np.all(w.e2_pre <= dry.e2_pre + 1e-9)


def test_tension_crack_takes_the_strength_of_its_crest_side_crossings(weighed):
    import dataclasses

    state, surfaces, seqs = weighed
    model = MohrCoulombWeights(MohrCoulombParams(normal_force="packing"))
    depth = 0.4
    cracked = dataclasses.replace(SCENE, tension_crack_depth=depth)
    for surface, seq in zip(surfaces, seqs, strict=True):
        dry = model.weights(state, seq, surface, SCENE)
        w = model.weights(state, seq, surface, cracked)
        points = state.point[seq.contacts]
        below = SCENE.ground_y(points[:, 0]) - points[:, 1]
        # the slope faces -x: along the circle the crest-side end has the largest arc
        # position; the crack runs from it down to the last crossing that lies `depth`
        # below the ground
        along = surface.arc_position(points)
        foot = along[below >= depth].max()
        crack = along > foot
        assert crack.any() and np.all(below[crack] < depth)
        assert ((along < foot) & (below < depth)).any()  # shallow, not the crack
        assert np.all(w.e2_pre[crack] == 0) and np.all(w.e3[crack])
        np.testing.assert_array_equal(w.e2_pre[~crack], dry.e2_pre[~crack])
        np.testing.assert_array_equal(w.e1[~crack], dry.e1[~crack])
        assert np.all(w.e1[crack] == 0)   # an open crack carries no force


def test_crack_water_thrust_is_its_moment_about_the_centre_or_its_push_along_the_plane():
    """P_w = γ_w z_w² / 2 at z_w / 3 above the crack's foot: about a circle's centre its arm
    is y_O − y_q whichever way the slope faces; on a plane (ψ) it pushes P_w cos ψ along S′."""
    import dataclasses

    from geoslope_weights.mohr_coulomb import crack_thrust_load

    z, water = 0.4, 0.75
    zw, pw = water * z, 0.5 * 9.81e3 * (water * z) ** 2
    wet = dataclasses.replace(SCENE, tension_crack_depth=z, tension_crack_water=water)
    mirrored = geoslope.slope_scene(height=2.0, angle=60.0, toe=(7.5, 1.0), width=9.0,
                                    facing=1, tension_crack_depth=z, tension_crack_water=water)
    for (cx, cy), r in CIRCLES:
        moment = pw * (cy - (3.0 - z + zw / 3))       # the crest is flat at y = 3
        load, foot = crack_thrust_load(geoslope.CircularSurface((cx, cy), r), wet, 1.0)
        assert foot[1] == pytest.approx(3.0 - z) and load == pytest.approx(moment, rel=1e-12)
        back, _ = crack_thrust_load(geoslope.CircularSurface((9.0 - cx, cy), r, 1), mirrored, 1.0)
        assert back == pytest.approx(moment, rel=1e-12)
    psi = np.radians(25.0)
    plane = geoslope.PolylineSurface([(1.5, 1.0), (1.5 + 3 / np.tan(psi), 4.0)])
    load, _ = crack_thrust_load(plane, wet, 1.0)
    assert load == pytest.approx(pw * np.cos(psi), rel=1e-12)


def test_crack_water_lowers_the_graph_fs_by_the_moment_ratio(weighed):
    """The thrust's moment M_w joins ΣE1 at the crossing nearest the crack's foot, so the
    surface limit falls from ΣE2pre / ΣE1 to ΣE2pre / (ΣE1 + M_w): by hand on the packing."""
    import dataclasses

    state, surfaces, seqs = weighed
    model = MohrCoulombWeights(MohrCoulombParams(normal_force="packing"))
    z = 0.8
    dry = dataclasses.replace(SCENE, tension_crack_depth=z)
    wet = dataclasses.replace(dry, tension_crack_water=1.0)
    moment = np.array([0.5 * 9.81e3 * z ** 2 * (s.center[1] - (3.0 - z + z / 3))
                       for s in surfaces]) * state.thickness
    fs = {}
    for name, scene in (("dry", dry), ("wet", wet)):
        w = [model.weights(state, q, s, scene) for q, s in zip(seqs, surfaces, strict=True)]
        fs[name] = reduce_strength(w, Never(), LAW, impact_factor=1.0, passing="run").fs
        fs[name + " e1"] = np.array([x.e1.sum() for x in w])
        fs[name + " e2"] = np.array([x.e2_pre.sum() for x in w])
    np.testing.assert_allclose(fs["wet e1"] - fs["dry e1"], moment, rtol=1e-9)
    np.testing.assert_array_equal(fs["wet e2"], fs["dry e2"])
    ratio = fs["dry e1"] / (fs["dry e1"] + moment)
    assert np.all(ratio < 0.97)   # the water matters here
    np.testing.assert_allclose(fs["wet"], fs["dry"] * ratio, atol=0.0025)
