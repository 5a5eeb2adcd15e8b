"""A graded packing's radius field: fine particles in a fine region, coarser ones in the far
field.

`RadiusField` gives each point a size factor s(x) >= 1 (dimensionless): 1 inside the
``fine_region`` polygon (where the candidate critical surfaces run, docs/planner.md item 4),
rising smoothly (3t² − 2t³, t = distance / ``transition``) to ``coarse_factor`` at
``transition`` m outside it, so that no wall of large particles meets small ones. A source
draws a particle's radius as s(centre) × its fine radius and its centres at a density
∝ 1 / s², which keeps the porosity; `RadiusField.inverse_square_area` gives the particle
count. The planner uses it to estimate a graded packing's particles before any DEM work.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from geoslope.model.polygon import inside_polygon, polygon_area

__all__ = ["RadiusField"]

_CHUNK = 20_000  # points per distance evaluation (chunk × region edges floats in memory)


@dataclass(frozen=True)
class RadiusField:
    """Size factor s(x) of a graded packing (module docstring).

    fine_region : (P, 2) m, a closed polygon (P >= 3, either orientation): s = 1 inside.
    coarse_factor : s of the far field (>= 1). transition : m, the width of the smooth
    rise from 1 at the fine region's edge to `coarse_factor`.
    """

    fine_region: np.ndarray
    coarse_factor: float
    transition: float

    def __post_init__(self) -> None:
        region = np.asarray(self.fine_region, float)
        if region.ndim != 2 or region.shape[1] != 2 or len(region) < 3:
            raise ValueError(f"fine_region: expected a polygon of at least 3 [x, y] points, "
                             f"got shape {region.shape}")
        if not polygon_area(region) > 0:
            raise ValueError("fine_region: the polygon has no area")
        if not self.coarse_factor >= 1.0:
            raise ValueError(f"coarse_factor: expected >= 1, got {self.coarse_factor}")
        if not self.transition > 0.0:
            raise ValueError(f"transition: expected > 0 m, got {self.transition}")
        object.__setattr__(self, "fine_region", region)

    def distance(self, xy: np.ndarray) -> np.ndarray:
        """(N,) m from each point of `xy` (N, 2) to the fine region, 0 inside it."""
        xy = np.asarray(xy, float).reshape(-1, 2)
        a = self.fine_region
        ab = np.roll(a, -1, axis=0) - a
        ab2 = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
        out = np.empty(len(xy))
        for s in range(0, len(xy), _CHUNK):
            p = xy[s:s + _CHUNK]
            ap = p[:, None, :] - a[None, :, :]
            t = np.clip(np.einsum("nkj,kj->nk", ap, ab) / ab2, 0.0, 1.0)
            d = np.linalg.norm(ap - t[..., None] * ab[None], axis=2).min(axis=1)
            out[s:s + _CHUNK] = np.where(inside_polygon(p, a), 0.0, d)
        return out

    def scale(self, xy: np.ndarray) -> np.ndarray:
        """(N,) size factor s in [1, coarse_factor] at the points `xy` (N, 2) m."""
        t = np.clip(self.distance(xy) / self.transition, 0.0, 1.0)
        return 1.0 + (self.coarse_factor - 1.0) * t * t * (3.0 - 2.0 * t)

    def inverse_square_area(self, polygon: np.ndarray, spacing: float) -> float:
        """∫ s⁻² dA (m²) over the closed `polygon` (Q, 2) m, on a grid of `spacing` m:
        a uniform packing's particle count times this over the polygon's area is the
        graded one's."""
        return float(np.sum(self.scale(_grid(polygon, spacing)) ** -2.0) * spacing ** 2)

    def fine_area(self, polygon: np.ndarray, spacing: float) -> float:
        """Area (m²) of the closed `polygon` (Q, 2) m where s = 1, on a grid of `spacing` m."""
        return float(np.sum(self.distance(_grid(polygon, spacing)) == 0.0) * spacing ** 2)


def _grid(polygon: np.ndarray, spacing: float) -> np.ndarray:
    """(K, 2) the nodes of a square grid of `spacing` m inside the closed `polygon`."""
    polygon = np.asarray(polygon, float)
    lo, hi = polygon.min(axis=0), polygon.max(axis=0)
    gx = np.arange(lo[0] + 0.5 * spacing, hi[0], spacing)
    gy = np.arange(lo[1] + 0.5 * spacing, hi[1], spacing)
    pts = np.stack(np.meshgrid(gx, gy), axis=-1).reshape(-1, 2)
    return pts[inside_polygon(pts, polygon)]
