"""Distance between two slip surfaces over the part of each that lies inside the slope.

Each surface is cut to its part below the ground (`Scene.below_ground`) and
resampled at equal arc-length steps. With d_ab(p) the distance from a point p of
surface a to the cut curve of b:

- ``mean`` = ½ (mean of d_ab over a + mean of d_ba over b), arc-length weighted;
- ``max`` = max(max d_ab, max d_ba), the Hausdorff distance of the two cut curves.

Both in m, and as fractions of the slope height ``Scene.height``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from geoslope.model.scene import Scene
from geoslope.model.slip_surface import SlipSurface
from geoslope.model.state import distance_to_segments

__all__ = ["SurfaceDistance", "surface_distance"]


@dataclass(frozen=True)
class SurfaceDistance:
    """Mean and maximum (Hausdorff) distance between two surfaces (m), slope height (m)."""

    mean: float
    max: float
    height: float

    @property
    def mean_fraction(self) -> float:
        """`mean` / slope height."""
        return self.mean / self.height

    @property
    def max_fraction(self) -> float:
        """`max` / slope height."""
        return self.max / self.height


def _inside(surface: SlipSurface, scene: Scene, n: int, spacing: float) -> list[np.ndarray]:
    """Runs of the surface below the ground, each (K, 2) resampled every `spacing` m."""
    p = surface.sample(n)
    keep = scene.below_ground(p)
    edges = np.flatnonzero(np.diff(np.r_[0, keep.astype(np.int8), 0]))
    runs = []
    for a, b in zip(edges[::2], edges[1::2], strict=True):
        run = p[a:b]
        s = np.r_[0.0, np.cumsum(np.hypot(*np.diff(run, axis=0).T))]
        if len(run) < 2 or s[-1] <= 0:
            continue
        t = np.linspace(0.0, s[-1], max(int(np.ceil(s[-1] / spacing)) + 1, 2))
        runs.append(np.stack([np.interp(t, s, run[:, 0]), np.interp(t, s, run[:, 1])], axis=1))
    if not runs:
        raise ValueError(f"surface {surface.kind} {np.round(surface.params, 3)} has no part "
                         "inside the slope (below the ground)")
    return runs


def _directed(points: list[np.ndarray], other: list[np.ndarray]) -> tuple[float, float]:
    """Arc-length weighted mean and max distance (m) from the runs `points` to `other`."""
    segments = np.concatenate([np.stack([r[:-1], r[1:]], axis=1) for r in other])
    total = weight = 0.0
    top = 0.0
    for run in points:
        d = distance_to_segments(run, segments).min(axis=1)
        ds = np.hypot(*np.diff(run, axis=0).T)
        total += float(np.sum(0.5 * (d[:-1] + d[1:]) * ds))
        weight += float(ds.sum())
        top = max(top, float(d.max()))
    return total / weight, top


def surface_distance(a: SlipSurface, b: SlipSurface, scene: Scene, n: int = 2000,
                     spacing: float | None = None) -> SurfaceDistance:
    """Mean and Hausdorff distance between `a` and `b` inside the slope of `scene`.

    n : points of each surface's ``sample`` before cutting at the ground.
    spacing : resampling step along the cut curves (m); default height / 500.
    Raises ValueError if a surface has no part below the ground.
    """
    step = scene.height / 500 if spacing is None else float(spacing)
    ra, rb = _inside(a, scene, n, step), _inside(b, scene, n, step)
    mean_ab, max_ab = _directed(ra, rb)
    mean_ba, max_ba = _directed(rb, ra)
    return SurfaceDistance(0.5 * (mean_ab + mean_ba), max(max_ab, max_ba), scene.height)
