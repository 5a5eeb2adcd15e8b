"""The planner's surface search (``resolution: auto``, docs/planner.md item 4): a coarse,
farthest-point subset of the candidate circles, the starting set of the circle search
(`geoslope.study.circle_search`), its size chosen by replaying that search on the
pre-search method's FS.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from geoslope.model.scene import Scene
from geoslope.model.slip_surface import CircularSurface, SlipSurface
from geoslope.study.circle_search import CircleSearch, SearchConfig, search_start_step

__all__ = ["SurfaceSearch"]


class SurfaceSearch:
    """A coarse starting set of n candidate circles (`surfaces`) for the circle search.

    Coarse subsets are spread by farthest-point sampling in the circles' z-scored
    (cx, cy, r); `coarse` (indices) is the chosen one, every candidate until `replay` has
    chosen.
    """

    def __init__(self, surfaces: list[CircularSurface], scene: Scene, config: SearchConfig,
                 min_step: float) -> None:
        p = np.array([s.params for s in surfaces], float)
        self.params = p
        self.n = len(p)
        sd = p.std(axis=0)
        self.z = (p - p.mean(axis=0)) / np.where(sd > 0, sd, 1.0)
        self.scene = scene
        self.config = config
        self.min_step = min_step
        self.coarse = np.arange(self.n)

    @property
    def min_coarse(self) -> int:
        """The sparsest coarse subset: one circle per compass neighbourhood (3³ circles)."""
        return max(self.config.starts, math.ceil(self.n / 27))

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

    def replay(self, fs_of: Callable[[list[CircularSurface]], np.ndarray], fs: np.ndarray,
               coarse: np.ndarray) -> tuple[float, int]:
        """The circle search from `coarse` on another method's FS: `fs_of(circles)` -> (m,)
        FS (NaN: none), `fs` (n,) its FS on the candidates. Returns (the lowest FS it knows:
        the coarse set's and every circle it scored; circles scored: the coarse set and
        the search's)."""
        search = CircleSearch(lambda c: np.asarray(fs_of(c), float)[None, :], self.scene,
                              self.config, search_start_step(self.params[coarse], self.scene),
                              self.min_step)
        search.run(self.params[coarse], fs[coarse][None, :])
        seen = [f[0] for f in search.memo.values() if f is not None]
        return float(min(seen, default=np.inf)), len(coarse) + search.evaluations

    def starting_set(self, surfaces: list[SlipSurface]) -> list[SlipSurface]:
        """The chosen coarse subset of `surfaces` (the n candidates this search was made of)."""
        return [surfaces[k] for k in self.coarse]
