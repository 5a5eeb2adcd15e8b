"""The planner's surface search (``resolution: auto``, docs/planner.md item 4): a coarse,
farthest-point subset of a fixed set of candidate surfaces, then pattern refinement around
the best, scored on the study's own FS.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from geoslope.model.outcome import VariantResult

__all__ = ["SurfaceSearch"]


class SurfaceSearch:
    """Coarse subset, then pattern refinement over a fixed set of n candidate surfaces.

    params: (n, d) the surfaces' parameters (one kind, one length); neighbours are the
    3^d − 1 nearest in z-scored parameters (a compass stencil's count). `walk` scores the
    coarse subset, then the unscored neighbours of the ``starts`` best until none is left.
    """

    def __init__(self, params: np.ndarray, starts: int) -> None:
        from scipy.spatial import cKDTree

        p = np.asarray(params, float)
        self.n, d = p.shape
        sd = p.std(axis=0)
        z = (p - p.mean(axis=0)) / np.where(sd > 0, sd, 1.0)
        self.z = z
        self.k = min(3 ** d - 1, self.n - 1)
        self.neighbours = (cKDTree(z).query(z, self.k + 1)[1][:, 1:] if self.k > 0 else
                           np.zeros((self.n, 0), int))
        self.starts = starts
        self.coarse = np.arange(self.n)
        self.rounds = 0

    @property
    def min_coarse(self) -> int:
        """The sparsest coarse subset: one surface per neighbourhood."""
        return max(self.starts, math.ceil(self.n / (self.k + 1)))

    def farthest(self, m: int, first: int) -> np.ndarray:
        """m candidate indices spread by farthest-point sampling from `first`."""
        m = min(max(m, 1), self.n)
        chosen = [first]
        dist = np.linalg.norm(self.z - self.z[first], axis=1)
        for _ in range(m - 1):
            k = int(np.argmax(dist))
            chosen.append(k)
            dist = np.minimum(dist, np.linalg.norm(self.z - self.z[k], axis=1))
        return np.array(sorted(set(chosen)))

    def walk(self, evaluate: Callable[[np.ndarray], np.ndarray],
             coarse: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Score `coarse` (default ``self.coarse``), then refine; returns the indices in
        the order scored and the (n,) values (NaN where unscored; NaN scored = no FS)."""
        values = np.full(self.n, np.nan)
        scored = np.zeros(self.n, bool)
        order: list[int] = []
        batch = np.asarray(self.coarse if coarse is None else coarse)
        self.rounds = 0
        while batch.size:
            values[batch] = evaluate(batch)
            scored[batch] = True
            order.extend(batch.tolist())
            self.rounds += 1
            f = np.where(scored & np.isfinite(values), values, np.inf)
            best = np.argsort(f)[:self.starts]
            best = best[np.isfinite(f[best])]
            nxt = np.unique(self.neighbours[best].ravel()) if best.size else np.array([], int)
            batch = nxt[~scored[nxt]]
        return np.array(order, int), values

    def replay(self, fs: np.ndarray, coarse: np.ndarray) -> tuple[float, int]:
        """The walk on known values `fs` (n,): (relative error of its minimum against
        ``nanmin(fs)``, surfaces scored)."""
        order, values = self.walk(lambda idx: fs[idx], coarse)
        found = np.nanmin(values) if np.isfinite(values).any() else np.inf
        return float(found / np.nanmin(fs) - 1.0), len(order)

    def run(self, score) -> tuple[np.ndarray, list, list]:
        """The walk on the study's own FS. `score(indices)` -> (sequences, variant results)
        of those surfaces; returns the indices scored and the merged sequences and variants
        (`geoslope.model.outcome.VariantResult`, in that order)."""
        parts = []

        def evaluate(idx: np.ndarray) -> np.ndarray:
            seqs, variants = score(idx)
            parts.append((seqs, variants))
            fs = np.vstack([v.fs for v in variants])
            return np.where(np.isfinite(fs).any(axis=0),
                            np.nanmin(np.where(np.isfinite(fs), fs, np.inf), axis=0), np.nan)

        order, _ = self.walk(evaluate)
        sequences = [q for seqs, _ in parts for q in seqs]
        variants = [_merge([vs[k] for _, vs in parts]) for k in range(len(parts[0][1]))]
        return order, sequences, variants


def _merge(parts: list):
    """One `VariantResult` of one variant's results on consecutive surface subsets."""
    return VariantResult(parts[0].name, np.concatenate([p.fs for p in parts]),
                         np.concatenate([p.status for p in parts]),
                         np.fmin.reduce([p.vertex_fs for p in parts]),
                         np.concatenate([p.broken_fraction for p in parts]), parts[0].settings)
