"""Strength-reduction engine on small sequences whose cascades are worked out by hand."""

import math

import numpy as np
import pytest
from geoslope_criteria.plugin import BrokenFraction, BrokenFractionParams, CutThrough, MomentBalance
from hypothesis import given, settings
from hypothesis import strategies as st

import geoslope
from geoslope.method.settings import ReductionConfig
from geoslope.method.strength_reduction import reduce_strength

PROGRESSIVE = ReductionConfig(mode="progressive")
FIXED_POINT = ReductionConfig(mode="fixed-point")

TOL = 0.001
NONE = geoslope.SofteningLaw()


def w(e1, pre, post, e3=None):
    e3 = np.zeros(len(e1), bool) if e3 is None else e3
    return geoslope.EdgeWeights(e1=e1, e2_pre=pre, e2_post=post, e3=e3)


# Six edges, no friction after break (E2post = 0):
#   E1  = [1, 1, 6, 1, 1, 1], E2pre = [8, 6, 6, 6, 8, 12]
# Edge 2 breaks at F > 1 (6 > 6/F) and passes all 6: 3 to edge 1, 3 to edge 3.
# impact 2: check 1 + 2*3 = 7 > 6/F (< 6 for F > 1): edges 1, 3 break at once with
#   load 4; each passes 4 as 2 + 2 to edges 0 and 4 (their nearest intact edges);
#   check 1 + 2*4 = 9 > 8/F: break, load 5; edges 0 and 4 pass all 5 to edge 5 (the
#   only intact edge, on one side only): 1 + 2*10 > 12/F: break; no intact edge is
#   left for its load 11 -> slid.  FS = 1.0.
# impact 1: at F in (1, 1.5] edges 1, 3 hold (1 + 3 = 4 <= 6/F), break plainly at
#   F > 1.5 and pass 4 + 4 to edges 0 and 4: 1 + 4 = 5 <= 8/F holds until F = 1.6;
#   at F > 1.6 edges 0, 4 break (5 > 8/F), pass 10 to edge 5: 11 > 12/F -> slid.
#   FS = 1.6, so the impact factor lowers FS by 0.6 here.
SIX = w([1, 1, 6, 1, 1, 1], [8, 6, 6, 6, 8, 12], [0, 0, 0, 0, 0, 0])


@pytest.mark.parametrize("mode", ["progressive", "fixed-point"])
def test_impact_factor_one_vs_two_by_hand(mode):
    r2 = reduce_strength([SIX], BrokenFraction(), NONE, impact_factor=2.0,
                         settings=ReductionConfig(mode=mode))
    r1 = reduce_strength([SIX], BrokenFraction(), NONE, impact_factor=1.0,
                         settings=ReductionConfig(mode=mode))
    assert r2.fs[0] == pytest.approx(1.0, abs=TOL)
    assert r1.fs[0] == pytest.approx(1.6, abs=TOL)
    assert r1.fs[0] - r2.fs[0] == pytest.approx(0.6, abs=2 * TOL)
    assert r1.broken.all() and r2.broken.all()
    assert r1.first_break_factor[0] == pytest.approx(1.0, abs=0.011)


def test_broken_set_before_failure_by_hand():
    # impact 1 standing at F = 1.59 (see above): edges 1, 2, 3 broken, loads 5, 0, 0, 0, 5, 1
    r = reduce_strength([SIX], BrokenFraction(), NONE, impact_factor=1.0,
                        settings=ReductionConfig(stop=1.59, mode="progressive"))
    assert np.isnan(r.fs[0]) and not r.slid[0]
    np.testing.assert_array_equal(r.broken, [False, True, True, True, False, False])
    np.testing.assert_allclose(r.load, [5, 0, 0, 0, 5, 1])
    np.testing.assert_allclose(r.capacity, np.array([8, 0, 0, 0, 8, 12]) / 1.59)


# Five edges whose friction holds every load once broken (E2post/F = 5/F >= E1 = 1 for
# F <= 5), so nothing is passed on and edge k breaks alone at F > k + 1.
FIVE = w([1, 1, 1, 1, 1], [1, 2, 3, 4, 5], [5, 5, 5, 5, 5])


def test_criterion_decides_by_hand():
    # broken fraction 0.6 = 3 of 5 load-carrying edges: edges 0, 1, 2 broken at F > 3
    r = reduce_strength([FIVE], BrokenFraction(BrokenFractionParams(threshold=0.6)), NONE,
                        settings=PROGRESSIVE)
    assert r.fs[0] == pytest.approx(3.0, abs=TOL)
    np.testing.assert_array_equal(r.broken, [True, True, True, False, False])
    np.testing.assert_allclose(r.load, 1.0)


def test_initially_unbonded_edges_count_as_broken():
    # edge 4 starts broken (E3 = 1): 3 of 5 broken needs only edges 0, 1 -> F > 2
    seq = w([1, 1, 1, 1, 1], [1, 2, 3, 4, 99], [5, 5, 5, 5, 5], [0, 0, 0, 0, 1])
    r = reduce_strength([seq], BrokenFraction(BrokenFractionParams(threshold=0.6)), NONE,
                        settings=PROGRESSIVE)
    assert r.fs[0] == pytest.approx(2.0, abs=TOL)


@pytest.mark.parametrize("criterion", [BrokenFraction(), CutThrough(), MomentBalance()])
def test_no_slide_up_to_f_max_is_nan(criterion):
    # 0.9 of 5 edges (or all of them) need F > 5 = stop; the friction never gives way
    r = reduce_strength([FIVE, SIX], criterion, NONE, settings=PROGRESSIVE)
    assert np.isnan(r.fs[0]) and not r.slid[0] and not r.below_start[0]
    assert r.broken[r.edges(0)].sum() == 4  # edges 0..3 broken at F = 5
    assert r.fs[1] == pytest.approx(1.0, abs=TOL)  # the other sequence is unaffected


def test_slides_at_start_is_flagged():
    seq = w([1, 1], [0.1, 0.1], [0, 0])
    r = reduce_strength([seq], BrokenFraction(), NONE, settings=PROGRESSIVE)
    assert r.slid[0] and r.below_start[0] and r.fs[0] == 0.5


# Five edges, friction on the middle one only:
#   E1 = [1, 1, 4, 1, 1], E2pre = [8, 8, 4, 8, 8], E2post = [0, 0, 3.2, 0, 0]
# Edge 2 breaks at F > 1; from then on it keeps 3.2*rho/F (rho the softening ratio)
# and has passed 4 - 3.2*rho/F, half to edge 1 and half to edge 3, whose load is
# 1 + (4 - 3.2*rho/F)/2 = 3 - 1.6*rho/F. They break when that exceeds 8/F:
#   F* = (8 + 1.6*rho)/3  (3.2 for rho = 1, 2.9333 for rho = 0.5),
# and pass about 2.5 each to edges 0 and 4, which break (impact 1 + 2*2.5 > 8/F*) and
# leave no intact edge -> slid at F*. The impact factor multiplies only the small
# increments of the gradual transfer here (~1e-3 shift).
MID = w([1, 1, 4, 1, 1], [8, 8, 4, 8, 8], [0, 0, 3.2, 0, 0])


@pytest.mark.parametrize("rho", [1.0, 0.5])
def test_progressive_transfer_with_friction_by_hand(rho):
    r = reduce_strength([MID], BrokenFraction(), geoslope.SofteningLaw(rho, rho),
                        settings=PROGRESSIVE)
    assert r.fs[0] == pytest.approx((8 + 1.6 * rho) / 3, abs=3 * TOL)


def test_exponential_softening_uses_broken_fraction_by_hand():
    # with only edge 2 broken the damage is D = 1/5: rho = 0.5 + 0.5 exp(-0.2/0.2)
    law = geoslope.SofteningLaw(peak=1.0, residual=0.5, decay=0.2)
    rho = 0.5 + 0.5 * math.exp(-1.0)
    r = reduce_strength([MID], BrokenFraction(), law, settings=PROGRESSIVE)
    assert r.fs[0] == pytest.approx((8 + 1.6 * rho) / 3, abs=3 * TOL)


def test_fixed_point_mode_by_hand():
    # fixed-point: edges 1, 3 receive (4 - 3.2 rho/F)/2 each and the impact check uses
    # all of it: 1 + 2 (2 - 1.6 rho/F) > 8/F  ->  F* = (8 + 3.2 rho)/5 = 2.24 for rho = 1
    r = reduce_strength([MID], BrokenFraction(), NONE, settings=FIXED_POINT)
    assert r.fs[0] == pytest.approx(2.24, abs=TOL)


# Three edges B, A, C with E1 = [0, 10, 0], no friction after break, B and C bonded
# with 10. A with bond 5 breaks at F > 0.5 and passes 5 + 5: impact 2*5 = 10 <=
# 10/F holds (F < 1), B and C break plainly when 5 > 10/F -> FS = 2. Raising A's
# bond to 15 delays its break to F > 1.5, where the impact 10 > 10/1.5 breaks B
# and C at once -> FS = 1.5: in the progressive mode a stronger bond can lower FS.
# (Criterion: cut-through, since only A carries load, E1 > 0.)
# In the fixed-point mode the impact acts on all received load: B, C break when
# 2*5 > 10/F (F > 1) with the weak bond, and at F = 1.5 with the strong one.
def three(a):
    return w([0, 10, 0], [10, a, 10], [0, 0, 0])


def test_progressive_mode_is_not_monotone_in_bond_strength():
    r = reduce_strength([three(5.0), three(15.0)], CutThrough(), NONE, settings=PROGRESSIVE)
    np.testing.assert_allclose(r.fs, [2.0, 1.5], atol=TOL)


def test_fixed_point_mode_is_monotone_on_the_same_example():
    r = reduce_strength([three(5.0), three(15.0)], CutThrough(), NONE, settings=FIXED_POINT)
    np.testing.assert_allclose(r.fs, [1.0, 1.5], atol=TOL)


edges = st.integers(3, 8)


@st.composite
def sequences(draw):
    k = draw(edges)
    floats = st.floats(0.0, 3.0, allow_nan=False, allow_subnormal=False)
    e1 = np.array(draw(st.lists(st.floats(-0.5, 2.0, allow_subnormal=False), min_size=k,
                                 max_size=k)))
    pre = np.array(draw(st.lists(floats, min_size=k, max_size=k)))
    post = np.array(draw(st.lists(st.floats(0.0, 1.5, allow_subnormal=False), min_size=k,
                                   max_size=k)))
    e3 = np.array(draw(st.lists(st.booleans(), min_size=k, max_size=k)))
    return e1, pre, post, e3


def _fs(res):
    return np.where(np.isnan(res.fs), np.inf, res.fs)


@settings(max_examples=40, deadline=None)
@given(seq=sequences(), raise_by=st.lists(st.floats(1.0, 3.0), min_size=8, max_size=8),
       impact=st.sampled_from([1.0, 2.0]),
       criterion=st.sampled_from([BrokenFraction(), CutThrough(), MomentBalance()]))
def test_fs_never_falls_when_bonds_are_raised(seq, raise_by, impact, criterion):
    # fixed-point mode: the broken set is a least fixed point, monotone in every capacity
    e1, pre, post, e3 = seq
    stronger = pre * np.array(raise_by[:len(e1)])
    r = reduce_strength([w(e1, pre, post, e3), w(e1, stronger, post, e3)], criterion, NONE,
                        impact_factor=impact, settings=FIXED_POINT)
    weak, strong = _fs(r)
    assert strong >= weak - 2 * TOL


@settings(max_examples=30, deadline=None)
@given(seq=sequences(), scale=st.sampled_from([0.25, 0.5, 2.0, 8.0]),
       mode=st.sampled_from(["progressive", "fixed-point"]))
def test_fs_invariant_when_all_weights_scale_together(seq, scale, mode):
    # E1, E2pre, E2post in other units (powers of 2: exact in floating point)
    e1, pre, post, e3 = seq
    r = reduce_strength([w(e1, pre, post, e3), w(e1 * scale, pre * scale, post * scale, e3)],
                        BrokenFraction(), NONE, settings=ReductionConfig(mode=mode))
    np.testing.assert_array_equal(r.fs[0], r.fs[1])
    np.testing.assert_array_equal(r.broken[r.edges(0)], r.broken[r.edges(1)])


def test_many_sequences_match_one_at_a_time():
    rng = np.random.default_rng(3)
    seqs = [w(rng.uniform(0, 2, k), rng.uniform(0, 4, k), rng.uniform(0, 1, k))
            for k in rng.integers(3, 9, 20)]
    together = reduce_strength(seqs, BrokenFraction(), NONE, settings=PROGRESSIVE)
    alone = [reduce_strength([s], BrokenFraction(), NONE, settings=PROGRESSIVE).fs[0] for s in seqs]
    np.testing.assert_array_equal(together.fs, alone)


@pytest.mark.parametrize("kw, name", [({"impact_factor": 0}, "impact_factor"),
                                      ({"step": -0.1}, "step"), ({"stop": 0.1}, "stop"),
                                      ({"tolerance": 0}, "tolerance"),
                                      ({"mode": "fast"}, "mode")])
def test_bad_settings_name_the_parameter(kw, name):
    with pytest.raises(ValueError, match=name):
        if name == "impact_factor":
            reduce_strength([SIX], BrokenFraction(), NONE, **kw)
        else:
            reduce_strength([SIX], BrokenFraction(), NONE, settings=ReductionConfig(**kw))


def test_bad_inputs_are_clear_errors():
    with pytest.raises(ValueError, match=r"weights\[1\]: empty"):
        reduce_strength([SIX, w([], [], [])], BrokenFraction(), NONE, settings=PROGRESSIVE)
    with pytest.raises(ValueError, match="laws"):
        reduce_strength([SIX], BrokenFraction(), [NONE, NONE], settings=PROGRESSIVE)
    with pytest.raises(ValueError, match="e2_pre"):
        reduce_strength([w([1.0], [-1.0], [0.0])], BrokenFraction(), NONE, settings=PROGRESSIVE)

    class Wrong(geoslope.FailureCriterion):
        name = "wrong"

        def slid(self, e1, broken, load, capacity, ptr, factor):
            return np.zeros(len(ptr), bool)

    with pytest.raises(ValueError, match="shape"):
        reduce_strength([SIX], Wrong(), NONE, settings=PROGRESSIVE)
