"""Softening plugins: their laws and their effect through the reduction engine."""

import math

import numpy as np
import pytest
from geoslope_criteria.plugin import BrokenFraction
from geoslope_softening.plugin import (
    Exponential,
    ExponentialParams,
    HalfAngle,
    NoSoftening,
    ResidualRatio,
    ResidualRatioParams,
)
from hypothesis import given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

import geoslope
from geoslope.method.settings import ReductionConfig
from geoslope.method.strength_reduction import reduce_strength

PROGRESSIVE = ReductionConfig(mode="progressive")
FIXED_POINT = ReductionConfig(mode="fixed-point")

TAN_PHI = math.tan(math.radians(15.0))


def random_sequences(seed, n=60):
    rng = np.random.default_rng(seed)
    out = []
    for k in rng.integers(3, 12, n):
        e1 = rng.uniform(-0.3, 2.0, k)
        out.append(geoslope.EdgeWeights(e1=e1, e2_pre=np.abs(e1) * rng.uniform(0.5, 4, k),
                                        e2_post=np.abs(e1) * rng.uniform(0, 2, k),
                                        e3=rng.random(k) < 0.1))
    return out


def same(a, b):
    np.testing.assert_array_equal(a.fs, b.fs)
    np.testing.assert_array_equal(a.broken, b.broken)
    np.testing.assert_array_equal(a.load, b.load)


@pytest.mark.parametrize("mode", ["progressive", "fixed-point"])
def test_residual_ratio_one_is_none(mode):
    seqs = random_sequences(0)
    r_none = reduce_strength(seqs, BrokenFraction(), NoSoftening().law(TAN_PHI),
                             settings=ReductionConfig(mode=mode))
    one = ResidualRatio(ResidualRatioParams(ratio=1.0)).law(TAN_PHI)
    same(r_none, reduce_strength(seqs, BrokenFraction(), one, settings=ReductionConfig(mode=mode)))


@pytest.mark.parametrize("phi", [5.0, 15.0, 35.0])
def test_half_angle_is_residual_ratio_of_tan_half_phi(phi):
    tan_phi = math.tan(math.radians(phi))
    r = math.tan(math.radians(phi / 2)) / tan_phi
    half = HalfAngle().law(tan_phi)
    assert half.ratio(0.3) == pytest.approx(r, rel=1e-12)
    assert tan_phi * half.ratio(1.0) == pytest.approx(math.tan(math.radians(phi / 2)))
    seqs = random_sequences(1)
    same(reduce_strength(seqs, BrokenFraction(), half, settings=PROGRESSIVE),
         reduce_strength(seqs, BrokenFraction(), ResidualRatio(ResidualRatioParams(ratio=r))
                         .law(tan_phi), settings=PROGRESSIVE))


def test_half_angle_rejects_negative_friction():
    with pytest.raises(ValueError, match="tan_phi"):
        HalfAngle().law(-0.1)


def test_exponential_law_goes_from_peak_to_residual():
    law = Exponential(ExponentialParams(residual=0.4, decay=0.25)).law(TAN_PHI)
    assert law.ratio(0.0) == pytest.approx(1.0)
    assert law.ratio(0.25) == pytest.approx(0.4 + 0.6 / math.e)
    d = np.linspace(0, 1, 11)
    assert np.all(np.diff(law.ratio(d)) < 0) and np.all(law.ratio(d) > 0.4)


@pytest.mark.parametrize("cls, bad", [(ResidualRatio, {"ratio": 0.0}),
                                      (ResidualRatio, {"ratio": 1.5}),
                                      (Exponential, {"decay": 0.0}), (Exponential, {"rate": 1})])
def test_params_ranges(cls, bad):
    with pytest.raises(ValidationError):
        cls.Params(**bad)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), r_hi=st.floats(0.05, 1.0), cut=st.floats(0.0, 1.0),
       impact=st.sampled_from([1.0, 2.0]))
def test_lowering_r_never_raises_fs(seed, r_hi, cut, impact):
    # fixed-point mode (order independent): lower residual friction, lower capacities
    seqs = random_sequences(seed, n=15)
    r_lo = max(r_hi * cut, 1e-3)
    res = [reduce_strength(seqs, BrokenFraction(), ResidualRatio(ResidualRatioParams(ratio=r))
                           .law(TAN_PHI), impact_factor=impact, settings=FIXED_POINT)
           for r in (r_hi, r_lo)]
    fs_hi, fs_lo = (np.where(np.isnan(x.fs), np.inf, x.fs) for x in res)
    assert np.all(fs_lo <= fs_hi + 0.002)


def test_lowering_r_lowers_the_typical_fs_in_progressive_mode():
    # the progressive mode is path dependent (see geoslope.method.strength_reduction), so the
    # property holds for the bulk of sequences, not for every one
    seqs = random_sequences(7, n=200)
    fs = [reduce_strength(seqs, BrokenFraction(), geoslope.SofteningLaw(r, r),
                          settings=PROGRESSIVE).fs
          for r in (1.0, 0.5)]
    fs_hi, fs_lo = (np.where(np.isnan(x), np.inf, x) for x in fs)
    assert np.mean(fs_lo <= fs_hi + 0.002) > 0.95
    assert np.nanmedian(fs[1]) < np.nanmedian(fs[0])
