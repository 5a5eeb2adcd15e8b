"""Failure criteria on flat arrays of two or three sequences."""

import numpy as np
import pytest
from geoslope_criteria.plugin import (
    BrokenFraction,
    BrokenFractionParams,
    CutThrough,
    MomentBalance,
)
from pydantic import ValidationError

PTR = np.array([0, 4, 7, 9])
E1 = np.array([1.0, 1.0, -1.0, 1.0, 2.0, 2.0, 2.0, -1.0, 0.0])
BROKEN = np.array([1, 1, 1, 0, 1, 1, 1, 1, 1], bool)


def test_broken_fraction_counts_load_carrying_edges():
    # seq 0: 2 of 3 carrying broken (0.67); seq 1: 3 of 3; seq 2: no carrying edge
    slid = BrokenFraction().slid(E1, BROKEN, E1, E1, PTR, 1.0)
    np.testing.assert_array_equal(slid, [False, True, False])
    low = BrokenFraction(BrokenFractionParams(threshold=0.6)).slid(E1, BROKEN, E1, E1, PTR, 1.0)
    np.testing.assert_array_equal(low, [True, True, False])
    with pytest.raises(ValidationError):
        BrokenFractionParams(threshold=1.2)


def test_cut_through_needs_every_edge():
    np.testing.assert_array_equal(CutThrough().slid(E1, BROKEN, E1, E1, PTR, 1.0),
                                  [False, True, True])


def test_moment_balance():
    cap = np.array([1.0, 1.0, 0.0, 0.5, 2.0, 2.0, 2.1, 0.0, 0.0])
    # sums: e1 2 vs cap 2.5; e1 6 vs cap 6.1; e1 -1 vs 0
    np.testing.assert_array_equal(MomentBalance().slid(E1, BROKEN, E1, cap, PTR, 1.0),
                                  [False, False, False])
    cap[6] = 1.9
    np.testing.assert_array_equal(MomentBalance().slid(E1, BROKEN, E1, cap, PTR, 1.0),
                                  [False, True, False])


def test_segment_sum_is_bincount_bit_for_bit_with_empty_sequences():
    from geoslope_criteria.segments import segment_sum

    rng = np.random.default_rng(3)
    ptr = np.r_[0, np.cumsum(rng.integers(0, 40, 500))]
    values = rng.normal(size=ptr[-1]) * 1e3
    ids = np.repeat(np.arange(len(ptr) - 1), np.diff(ptr))
    expected = np.bincount(ids, weights=values, minlength=len(ptr) - 1)
    assert (np.diff(ptr) == 0).any()
    np.testing.assert_array_equal(segment_sum(values, ptr), expected)
    np.testing.assert_array_equal(segment_sum(values > 0, ptr),
                                  np.bincount(ids, weights=values > 0, minlength=len(ptr) - 1))
