"""The graph method's own critical-circle search (docs/method.md §3b): from the
best starting circles, a compass search on the FS itself in (cx, cy, bottom = cy − r),
halving its step down to about one mean particle radius (the graph FS is piecewise
constant at the particle scale: a finer step only re-scores the same edge sequence) and
restarted at its first step while that helps, then one in the through-toe family (cx, cy;
r = |centre − toe|).

Each evaluation is one new circle scored as the runner scores the grid (its edge sequence,
weights and strength reduction), in batches of a compass stencil; a circle is scored once.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from pydantic import Field, model_validator

from geoslope.model.scene import Scene
from geoslope.model.settings import Settings
from geoslope.model.slip_surface import CircularSurface, SlipSurface

__all__ = ["SearchConfig", "CircleSearch", "FREE", "THROUGH_TOE", "search_start_step",
           "all_circles"]


class SearchConfig(Settings):
    """The graph method's circle search (the study's ``search`` section; ``search: false``
    turns it off)."""

    enabled: bool = Field(True, description="search circles on the graph FS from the best "
                          "trial circles (a study whose surfaces are all circles)")
    starts: int = Field(3, ge=1, description="the best starting circles (of each variant), "
                        "no two neighbours, the free search starts from; the through-toe "
                        "search starts from the best circle the free ones found")
    first_step: float | None = Field(None, gt=0, description="first compass step (m); "
                                     "default the starting set's spacing")
    min_step: float | None = Field(None, gt=0, description="smallest compass step (m); "
                                   "default the packing's mean particle radius")
    max_evaluations: int = Field(600, ge=1, description="largest number of circles the "
                                 "search scores")

    @model_validator(mode="before")
    @classmethod
    def _switch(cls, data: Any) -> Any:
        """``search: false`` / ``true`` as ``{enabled: ...}``."""
        return {"enabled": data} if isinstance(data, bool) else data


def _stencil(d: int) -> np.ndarray:
    """The 3^d − 1 compass moves in d dimensions, (3^d − 1, d)."""
    g = np.array(np.meshgrid(*[[-1.0, 0.0, 1.0]] * d, indexing="ij")).reshape(d, -1).T
    return g[np.any(g != 0, axis=1)]


FREE = _stencil(3)
"""The free family's moves in (cx, cy, bottom): the radius follows cy − bottom."""
THROUGH_TOE = _stencil(2)
"""The through-toe family's moves in (cx, cy): the radius is the distance to the toe."""


def search_start_step(params: np.ndarray, scene: Scene) -> float:
    """The starting set's spacing (m): the median distance from each circle (cx, cy, r) to
    its nearest other one; 0.1 slope heights for a single circle."""
    from scipy.spatial import cKDTree

    p = np.unique(np.asarray(params, float).reshape(-1, 3), axis=0)
    if len(p) < 2:
        return 0.1 * scene.height
    return float(np.median(cKDTree(p).query(p, 2)[0][:, 1]))


class CircleSearch:
    """The compass searches of one run and every circle they scored.

    `evaluate(circles)` -> (V, m) FS of each of V objectives (the study's variants) on the
    m circles, NaN where a circle has none (no valid sequence, not slid). Circles that do
    not cut the scene, or whose centre is not above the ground, are not scored (FS +inf).
    """

    def __init__(self, evaluate: Callable[[list[CircularSurface]], np.ndarray], scene: Scene,
                 config: SearchConfig, step: float, min_step: float) -> None:
        self.evaluate = evaluate
        self.scene = scene
        self.config = config
        self.min_step = float(min_step)
        self.step = max(float(step), self.min_step)
        self.memo: dict[tuple, np.ndarray | None] = {}
        self.circles: list[CircularSurface] = []

    @property
    def evaluations(self) -> int:
        """Circles scored so far."""
        return len(self.circles)

    @property
    def exhausted(self) -> bool:
        return self.evaluations >= self.config.max_evaluations

    def _admissible(self, p: np.ndarray) -> CircularSurface | None:
        if not p[2] > 0 or p[1] <= float(self.scene.ground_y(p[0])):
            return None
        c = CircularSurface((p[0], p[1]), p[2], self.scene.facing)
        return c if c.cuts(self.scene) else None

    def values(self, params: np.ndarray, v: int) -> np.ndarray:
        """(m,) FS of objective `v` on circles `params` (m, 3), +inf where none; scores the
        new admissible ones in one batch (within the evaluation budget)."""
        keys = [tuple(np.round(p, 9)) for p in params]
        new: dict[tuple, CircularSurface] = {}
        for key, p in zip(keys, params, strict=True):
            if key not in self.memo and key not in new:
                c = self._admissible(p)
                if c is None:
                    self.memo[key] = None
                else:
                    new[key] = c
        room = self.config.max_evaluations - self.evaluations
        batch = list(new.items())[:max(room, 0)]
        if batch:
            fs = np.asarray(self.evaluate([c for _, c in batch]), float).reshape(-1, len(batch))
            for j, (key, c) in enumerate(batch):
                self.memo[key] = np.where(np.isfinite(fs[:, j]), fs[:, j], np.inf)
                self.circles.append(c)
        return np.array([np.inf if self.memo.get(k) is None else self.memo[k][v] for k in keys])

    def compass(self, x: np.ndarray, f: float, v: int, moves: np.ndarray
                ) -> tuple[np.ndarray, float]:
        """Compass search of objective `v` from circle `x` (cx, cy, r) of FS `f`: move to the
        best of the stencil's circles while one is lower, else halve the step, while the
        step is at least ``min_step`` and the budget lasts. `moves` is `FREE` or
        `THROUGH_TOE`; returns the best circle and its FS."""
        step = self.step
        toe = np.asarray(self.scene.toe, float)
        while step >= self.min_step * (1 - 1e-9) and not self.exhausted:
            d = moves * step
            if moves.shape[1] == 3:
                trial = x + np.column_stack([d[:, 0], d[:, 1], d[:, 1] - d[:, 2]])
            else:
                centre = x[:2] + d
                trial = np.column_stack([centre, np.hypot(*(centre - toe).T)])
            ft = self.values(trial, v)
            k = int(np.argmin(ft))
            if ft[k] < f:
                x, f = trial[k], float(ft[k])
            else:
                step *= 0.5
        return x, f

    def _restarted(self, x: np.ndarray, f: float, v: int) -> tuple[np.ndarray, float]:
        """`compass` (free family) from `x`, restarted at the first step from where it
        ended while that lowers the FS."""
        while True:
            x_new, f_new = self.compass(x, f, v, FREE)
            if not f_new < f or self.exhausted:
                return x_new, f_new
            x, f = x_new, f_new

    def _spread(self, starts: np.ndarray, f: np.ndarray) -> list[int]:
        """The ``starts`` lowest of `f` (n,) among `starts` (n, 3) that are no grid
        neighbours: each more than twice the first step from those taken (best first), so
        that the searches start in different valleys."""
        taken: list[int] = []
        for k in np.argsort(f, kind="stable"):
            if len(taken) == self.config.starts or not np.isfinite(f[k]):
                break
            if all(np.linalg.norm(starts[k] - starts[j]) > 2 * self.step for j in taken):
                taken.append(int(k))
        return taken

    def run(self, starts: np.ndarray, fs: np.ndarray) -> np.ndarray:
        """Search each objective from its ``starts`` best starting circles `starts` (n, 3) of
        FS `fs` (V, n) (NaN: none) that are not neighbours (`_spread`), then through the toe
        from the best found; returns the
        (V, 3) best circle of each objective (NaN where no start has an FS)."""
        best = np.full((len(fs), 3), np.nan)
        toe = np.asarray(self.scene.toe, float)
        fs = np.where(np.isfinite(fs), fs, np.inf)
        for k, p in enumerate(starts):  # scored already: not again
            self.memo.setdefault(tuple(np.round(p, 9)), fs[:, k])
        for v, f_v in enumerate(fs):
            order = self._spread(starts, f_v)
            if not order:
                continue
            found = [self._restarted(starts[k].copy(), float(f_v[k]), v) for k in order]
            x, f = min(found, key=lambda t: t[1])
            on_toe = np.r_[x[:2], np.hypot(*(x[:2] - toe))]
            f_toe = float(self.values(on_toe[None, :], v)[0])
            x_toe, f_toe = self.compass(on_toe, f_toe, v, THROUGH_TOE)
            best[v] = x_toe if f_toe < f else x
        return best


def all_circles(surfaces: list[SlipSurface]) -> bool:
    """Whether the search applies: every surface is a circle."""
    return bool(surfaces) and all(isinstance(s, CircularSurface) for s in surfaces)
