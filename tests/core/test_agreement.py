"""Per-surface agreement statistics (geoslope.agreement) on synthetic FS arrays."""

from math import comb

import numpy as np
import pytest

from geoslope.analysis.agreement import (
    agreement,
    common_finite,
    pearson,
    ratio_percentiles,
    spearman,
    subsample_min_drift,
)


@pytest.fixture
def fs():
    return np.random.default_rng(3).uniform(1.0, 3.0, 500)


def test_monotone_transform_has_spearman_one_but_not_pearson_one(fs):
    assert spearman(np.exp(3 * fs), fs) == pytest.approx(1.0)
    assert spearman(-fs, fs) == pytest.approx(-1.0)
    assert pearson(np.exp(3 * fs), fs) < 0.95
    assert pearson(2 * fs + 1, fs) == pytest.approx(1.0)


def test_independent_noise_has_small_correlation(fs):
    noise = np.random.default_rng(4).uniform(1.0, 3.0, len(fs))
    assert abs(spearman(noise, fs)) < 0.15  # ~ 3 / sqrt(500)
    assert abs(pearson(noise, fs)) < 0.15


def test_only_common_finite_surfaces_count(fs):
    other = fs.copy()
    other[:100] = np.nan  # not scored by the reference
    mine = fs.copy()
    mine[50:100] = -7.0   # garbage where the reference has nothing
    mine[100:150] = np.inf  # this method did not fail
    assert common_finite(mine, other).sum() == 350
    assert spearman(mine, other) == pytest.approx(spearman(fs[150:], fs[150:]))
    a = agreement(mine, other)
    assert a.n_common == 350 and a.spearman == pytest.approx(1.0)
    assert np.isnan(spearman(fs[:2], fs[:2]))  # fewer than 3 in common
    with pytest.raises(ValueError, match="same shape"):
        common_finite(fs, fs[:-1])


def test_ratio_percentiles_of_a_scaled_array_are_the_scale(fs):
    np.testing.assert_allclose(ratio_percentiles(2.0 * fs, fs), [2.0, 2.0, 2.0])
    assert np.isnan(ratio_percentiles(fs, np.zeros_like(fs))).all()


def test_subsample_drift_of_a_constant_array_is_zero():
    assert subsample_min_drift(np.full(100, 1.4)) == 0.0


def test_subsample_drift_is_seeded_and_grows_as_the_subset_shrinks(fs):
    d30 = subsample_min_drift(fs, 0.3, seed=1)
    assert d30 == subsample_min_drift(fs, 0.3, seed=1)
    assert 0 < d30 < subsample_min_drift(fs, 0.1, seed=1)
    assert subsample_min_drift(fs, 1.0) == 0.0
    # exact: the i-th smallest of n is a k-subset's minimum with prob. C(n-i, k-1) / C(n, k)
    x, n, k = np.sort(fs), len(fs), 150
    p = np.array([comb(n - i, k - 1) for i in range(1, n + 1)], float) / comb(n, k)
    expected = float(np.dot(p, x)) / x[0] - 1
    assert subsample_min_drift(fs, 0.3, draws=4000, seed=2) == pytest.approx(expected, rel=0.1)


def test_subsample_drift_skips_unscored_and_counts_unfailed_surfaces():
    x = np.array([np.nan] * 10 + [1.0] + [np.inf] * 9)
    assert subsample_min_drift(x, 1.0) == 0.0
    assert subsample_min_drift(x, 0.3) == np.inf  # some subsets hold no failed surface
    assert np.isnan(subsample_min_drift(np.full(5, np.nan)))
    with pytest.raises(ValueError, match="fraction"):
        subsample_min_drift(x, 0.0)
