"""Surface-by-surface agreement of two FS arrays over the same trial surfaces.

The arrays are per-surface factors of safety (dimensionless), one entry per trial
surface, in the same order: e.g. a graph-method variant's ``fs`` against a
reference's ``fs`` (`ReferenceResult.fs`). Conventions:

- NaN: the surface has no FS from that method (invalid, not scored, or > F_max);
- +inf (only where stated): the surface was scored and did not fail (> F_max).

Correlations and ratios use the surfaces where both arrays are finite; the
subsample drift uses every scored surface of one array. Used by
``benchmarks/accuracy_suite.py`` (docs/validation.md, "Accuracy suite").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Agreement", "agreement", "common_finite", "pearson", "ratio_percentiles",
           "spearman", "subsample_min_drift"]


def common_finite(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(S,) bool: surfaces where both `a` and `b` (same shape (S,)) are finite."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.shape != b.shape:
        raise ValueError(f"expected two FS arrays of the same shape, got {a.shape} and {b.shape}")
    return np.isfinite(a) & np.isfinite(b)


def pearson(a: np.ndarray, b: np.ndarray) -> float:
    """Pearson r of `a` and `b` over their common finite surfaces.

    NaN if fewer than 3 surfaces are common or either is constant there.
    """
    m = common_finite(a, b)
    x, y = np.asarray(a, float)[m], np.asarray(b, float)[m]
    if len(x) < 3:
        return float("nan")
    x, y = x - x.mean(), y - y.mean()
    den = float(np.sqrt(np.dot(x, x) * np.dot(y, y)))
    return float(np.dot(x, y) / den) if den > 0 else float("nan")


def spearman(a: np.ndarray, b: np.ndarray) -> float:
    """Spearman ρ of `a` and `b` over their common finite surfaces (ties: average ranks).

    The Pearson r of the ranks; NaN if fewer than 3 surfaces are common or either is
    constant there. Invariant under any strictly increasing transform of either array.
    """
    from scipy.stats import rankdata

    m = common_finite(a, b)
    if m.sum() < 3:
        return float("nan")
    return pearson(rankdata(np.asarray(a, float)[m]), rankdata(np.asarray(b, float)[m]))


def ratio_percentiles(a: np.ndarray, b: np.ndarray,
                      q: tuple[float, ...] = (5.0, 50.0, 95.0)) -> np.ndarray:
    """Percentiles `q` (in %) of a / b over the common finite surfaces with b > 0.

    Returns (len(q),) ratios; NaN where no surface qualifies.
    """
    m = common_finite(a, b)
    b_ = np.asarray(b, float)
    m &= np.where(m, b_, 0.0) > 0
    if not m.any():
        return np.full(len(q), np.nan)
    return np.percentile(np.asarray(a, float)[m] / b_[m], q)


def subsample_min_drift(fs: np.ndarray, fraction: float = 0.3, draws: int = 200,
                        seed: int = 0) -> float:
    """Mean minimum over random subsets of the scored surfaces, relative to the full minimum.

    `fs` (S,): NaN = not scored (left out), +inf = scored and did not fail, else the FS.
    Each of `draws` subsets takes round(fraction · n) of the n scored surfaces (at least
    one) without replacement, from ``numpy.random.default_rng(seed)``. Returns
    ``mean(min over subset) / min(all) - 1`` (a fraction; ≥ 0 by construction, 0 for a
    constant array). NaN if no surface is scored or the full minimum is not finite
    and positive; +inf if some subset holds no failed surface.
    """
    if not 0 < fraction <= 1:
        raise ValueError(f"fraction: expected in (0, 1], got {fraction}")
    if draws < 1:
        raise ValueError(f"draws: expected >= 1, got {draws}")
    x = np.asarray(fs, float)
    x = x[~np.isnan(x)]
    full = float(x.min()) if len(x) else float("nan")
    if not (np.isfinite(full) and full > 0):
        return float("nan")
    k = max(1, int(round(fraction * len(x))))
    rng = np.random.default_rng(seed)
    mins = np.array([x[rng.choice(len(x), k, replace=False)].min() for _ in range(draws)])
    return float(mins.mean() / full - 1.0)


@dataclass(frozen=True)
class Agreement:
    """Agreement of a method's per-surface FS with a reference's (`agreement`).

    n_common: surfaces where both are finite; spearman, pearson: over those;
    ratio_p5, ratio_p50, ratio_p95: percentiles of method / reference over those.
    """

    n_common: int
    spearman: float
    pearson: float
    ratio_p5: float
    ratio_p50: float
    ratio_p95: float


def agreement(fs: np.ndarray, reference: np.ndarray) -> Agreement:
    """`Agreement` of the per-surface FS `fs` (S,) with `reference` (S,)."""
    p5, p50, p95 = ratio_percentiles(fs, reference)
    return Agreement(int(common_finite(fs, reference).sum()), spearman(fs, reference),
                     pearson(fs, reference), float(p5), float(p50), float(p95))
