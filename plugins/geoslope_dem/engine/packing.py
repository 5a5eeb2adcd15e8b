"""Radius-expansion packing (PFC style) inside a polygon bounded by walls.

Random centres fill the polygon; radii are drawn uniform in [rmin, rmax] and
their number follows from the target porosity, ``N = A (1 - n) / (π E[r²])``. A graded
packing (`geoslope.RadiusField`, size factor s(x)) draws its centres at a density ∝ 1 / s²
and its radii as s × uniform in [rmin, rmax], ``N = ∫ s⁻² dA (1 - n) / (π E[r²])``.
The disks start shrunk to `start_scale` of their radii and grow in steps to full
size while the DEM relaxes the overlaps without friction or gravity; velocities
are zeroed after every growth step so the growth cannot pump energy in.
"""

from __future__ import annotations

import numpy as np

import geoslope
from geoslope import inside_polygon, polygon_area
from geoslope_dem.engine.model import DemModel


def polygon_walls(poly: np.ndarray) -> np.ndarray:
    """(P, 2, 2) segments along the closed polygon's sides."""
    return np.stack([poly, np.roll(poly, -1, axis=0)], axis=1)


def random_disks(poly: np.ndarray, rmin: float, rmax: float, porosity: float,
                 rng: np.random.Generator, field: geoslope.RadiusField | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Centres uniform in the polygon and radii uniform in [rmin, rmax] for `porosity`;
    with `field`, graded (module docstring; rmin, rmax are the fine radii).

    Returns
    -------
    xy : (N, 2) m. radius : (N,) m.
    """
    mean_r2 = (rmin * rmin + rmin * rmax + rmax * rmax) / 3.0
    area = polygon_area(poly) if field is None else field.inverse_square_area(poly, rmin)
    n = int(round(area * (1.0 - porosity) / (np.pi * mean_r2)))
    if n < 2:
        raise ValueError(f"porosity/radii give only {n} particles in the polygon; "
                         "expected a polygon much larger than rmax")
    lo, hi = poly.min(axis=0), poly.max(axis=0)
    pts = np.zeros((0, 2))
    while len(pts) < n:
        cand = lo + rng.random((2 * n, 2)) * (hi - lo)
        cand = cand[inside_polygon(cand, poly)]
        if field is not None:  # thinned to the density 1 / s²
            cand = cand[rng.random(len(cand)) * field.scale(cand) ** 2 < 1.0]
        pts = np.vstack([pts, cand])
    pts = pts[:n]
    radius = rng.uniform(rmin, rmax, n)
    return pts, radius if field is None else radius * field.scale(pts)


def expand(model: DemModel, radius: np.ndarray, start_scale: float = 0.3,
           stages: int = 60, steps_per_stage: int = 100, relax_stages: int = 20) -> float:
    """Grow the model's radii from `start_scale` × `radius` to `radius`, relax, `unload`.

    Friction and gravity are off during the growth and restored afterwards; masses
    and the time step follow the final radii. Returns the `unload` factor (<= 1).
    """
    friction, gravity = model.mu.copy(), model.gravity.copy()
    model.set_friction(0.0)
    model.set_gravity((0.0, 0.0))
    scales = np.r_[np.linspace(start_scale, 1.0, stages), np.ones(relax_stages)]
    with geoslope.progress_bar(total=len(scales) * steps_per_stage, desc="radius expansion",
                               unit="step") as bar:  # minutes of silence at 200k disks
        for scale in scales:
            model.rad[:] = scale * radius
            model.rebuild()
            model.v[:] = 0.0
            model.w[:] = 0.0
            model.cycle(steps_per_stage, strict=False)
            bar.update(steps_per_stage)
    scale = unload(model, steps_per_stage)
    model.set_mass(model.physics.density * np.pi * model.rad**2 * model.thickness)
    model.v[:] = 0.0
    model.w[:] = 0.0
    model.set_friction(friction)
    model.set_gravity(gravity)
    return scale


def unload(model: DemModel, steps: int, rounds: int = 4) -> float:
    """Shrink all radii by a common factor until the frictionless packing carries no
    locked-in pressure (mean relative overlap below 1e-4); returns the total factor.

    A packing expanded past its jamming density would otherwise hold an elastic
    pressure against the walls that springs back when the ground walls go.
    """
    total = 1.0
    for _ in range(rounds):
        ov = model.overlaps()
        rsum = model.rad[model.pi] + model.rad[model.pj]
        touching = ov > 0.0
        if not touching.any():
            break
        rel = float(np.mean(ov[touching] / rsum[touching]))
        if rel < 1e-4:
            break
        factor = 1.0 - 2.0 * rel
        model.rad *= factor
        total *= factor
        for _ in range(5):
            model.v[:] = 0.0
            model.w[:] = 0.0
            model.cycle(steps, strict=False)
    return total
