"""The DEM limit state: the settled packing relaxed at reduced strength (docs/method.md §1,
"Stress state")."""

import numpy as np
import pytest
from geoslope_dem.params import DemParams, ReductionParams
from geoslope_dem.plugin import NumbaDem
from geoslope_dem.reference.limit_state import limit_state, pair_index, relaxed_state
from geoslope_graph.plugin import VoidCells

import geoslope
from geoslope.method.path_search import trace_sequences


@pytest.fixture(scope="module")
def limit(small_scene, bonded):
    params = ReductionParams()
    red = params.reduction("strength", bonded, small_scene)
    return red, limit_state(bonded, red, params)


def test_the_limit_state_stands_at_the_last_stable_factor_with_full_strength(bonded, limit):
    red, state = limit
    p = state.provenance
    assert p["stress_state"] == "limit" and 1.0 <= p["limit_factor"] < 4.0
    assert p["limit_ratio"] < red.tolerance            # in equilibrium at strength / F
    # the bonds and strengths handed on are the settled ones, not the reduced ones
    k = pair_index(bonded, state.i, state.j)
    known = k >= 0
    np.testing.assert_array_equal(state.bonded, known & bonded.bonded[np.maximum(k, 0)])
    np.testing.assert_allclose(state.nbs[known], bonded.nbs[k[known]])
    # and the forces are not the settled ones: relaxing at F moved load
    assert not np.allclose(state.fn[known], bonded.fn[k[known]], rtol=0.01)


def test_the_driving_moment_is_the_limit_states_sum_of_e1(small_scene, limit):
    _, state = limit
    graph = VoidCells().build(state)
    surfaces = [geoslope.CircularSurface(c, r, small_scene.facing)
                for c, r in (((1.2, 2.6), 1.9), ((1.0, 2.7), 1.95), ((0.8, 2.5), 1.75))]
    for surface, seq in zip(surfaces, trace_sequences(graph, state, small_scene, surfaces),
                            strict=True):
        assert seq.valid, seq.reason
        s, _, arm = surface.frame(state.point[seq.contacts])
        f = geoslope.contact_force_vectors(state)[seq.contacts]
        f = f * np.where(state.j[seq.contacts] == seq.mass_particle, 1.0, -1.0)[:, None]
        e1 = -(f * s).sum(axis=1) * arm
        m = seq.in_mass
        sw, _, aw = surface.frame(state.xy[m])
        driving = ((state.weight[m] * sw).sum(axis=1) * aw).sum()
        assert e1.sum() == pytest.approx(driving, rel=0.02)


def test_bad_limit_settings_are_refused(small_scene, bonded):
    red = ReductionParams().reduction("gravity", bonded, small_scene)
    with pytest.raises(ValueError, match="mode"):
        relaxed_state(bonded, red, 1.2)
    with pytest.raises(ValueError, match="limit_factor"):
        relaxed_state(bonded, ReductionParams().reduction("strength", bonded, small_scene), 0.0)
    with pytest.raises(ValueError, match="limit_factor"):
        DemParams(limit_factor=1.2)


def test_the_source_hands_on_the_state_relaxed_at_its_limit_factor(small_scene, bonded):
    source = NumbaDem(DemParams(stress_state="limit", limit_factor=1.2))
    state = source._limit(bonded, small_scene)
    assert state.provenance["stress_state"] == "limit"
    assert state.provenance["limit_factor"] == 1.2
    assert state.n_particles == bonded.n_particles
