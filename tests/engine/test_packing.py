"""The paper weights on the settled DEM packing of tests/data (1022 disks)."""


import numpy as np
import pytest
from geoslope_criteria.plugin import BrokenFraction
from geoslope_weights.paper import PaperWeights

import geoslope
from geoslope.method.settings import ReductionConfig
from geoslope.method.strength_reduction import reduce_strength

from .conftest import SCENE


@pytest.fixture(scope="module")
def weighed(traced):
    state, surfaces, seqs = traced
    return state, surfaces, seqs, [PaperWeights().weights(state, s, c, SCENE)
                                   for s, c in zip(seqs, surfaces, strict=True)]


def test_sum_e1_is_the_weight_moment_of_the_mass(weighed):
    # equilibrium of the mass: the contact forces across the cut balance its weight, so
    # their resisting moment sum(E1) equals the weight's driving moment about the centre
    state, surfaces, seqs, weights = weighed
    for surface, seq, w in zip(surfaces, seqs, weights, strict=True):
        r = state.xy[seq.in_mass] - np.asarray(surface.center)
        g = state.weight[seq.in_mass]
        drive = -np.sum(r[:, 0] * g[:, 1] - r[:, 1] * g[:, 0])  # clockwise: toward -x
        assert drive > 0
        assert w.e1.sum() == pytest.approx(drive, rel=0.01)


def test_weights_are_physical(weighed):
    state, _, seqs, weights = weighed
    for seq, w in zip(seqs, weights, strict=True):
        assert np.all(w.e2_pre >= 0) and np.all(w.e2_post >= 0)
        np.testing.assert_array_equal(w.e3, ~state.bonded[seq.contacts])
        np.testing.assert_array_equal(w.tension, state.fn[seq.contacts] < 0)
        assert np.all(w.e2_post[w.tension] == 0)


def test_reduction_on_the_packing(weighed):
    # a cohesive slope stands under its own weight (FS > 1) and the impact factor can
    # only make the first breaks spread sooner on these sequences
    weights = weighed[3]
    law = geoslope.SofteningLaw()
    for mode in ("progressive", "fixed-point"):
        fs2 = reduce_strength(weights, BrokenFraction(), law,
                              settings=ReductionConfig(mode=mode)).fs
        fs1 = reduce_strength(weights, BrokenFraction(), law, impact_factor=1.0,
                              settings=ReductionConfig(mode=mode)).fs
        assert np.nanmin(fs2) > 1.0
        assert np.nanmin(fs2) <= np.nanmin(fs1) + 0.002
