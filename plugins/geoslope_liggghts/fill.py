"""The deck's dense fill: disks placed near their final density and written as a LIGGGHTS
data file (``read_data``), instead of a falling lattice (docs/liggghts.md, "What the deck
does").

Random centres in the box, radii uniform in [rmin, rmax], as many as fill the box to the
packing fraction `fraction` (Σπr² / box area); their overlaps are removed geometrically
(each disk of an overlapping pair moved away from the other along their line of centres,
over-relaxed, the disks kept inside the box; the force-biased scheme of Mościński &
Bargieł 1989), sweep after sweep until no overlap exceeds 1 % of rmin: so no
dynamics, no gravity: O(N log N) a sweep, independent of the box's height. The fill then
settles under gravity in LIGGGHTS from a small fall instead of one of half its height.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

__all__ = ["FILL_DATA", "dense_fill", "data_file"]

_RELAX = 0.9
"""How far each disk of an overlapping pair moves a sweep, × the overlap (0.5 would separate
a lone pair exactly; 0.9 converged 4× faster at fraction 0.8 on the paper case's box)."""
FILL_DATA = "fill.data"
"""The data file's name in the working folder."""


def dense_fill(lo: tuple[float, float], hi: tuple[float, float], rmin: float, rmax: float,
               fraction: float, rng: np.random.Generator, tolerance: float = 1e-2,
               max_sweeps: int = 2000) -> tuple[np.ndarray, np.ndarray]:
    """Disks filling the box `lo`–`hi` (m) at packing fraction `fraction` (their Σπr² to
    within one disk), overlap-free.

    Stops when the largest overlap is below `tolerance` × rmin. Returns xy (N, 2) m and
    radius (N,) m. Raises ValueError if `max_sweeps` do not get there (a fraction too
    close to jamming, ≈ 0.84 for these disks).
    """
    lo_, hi_ = np.asarray(lo, float), np.asarray(hi, float)
    mean_r2 = (rmin * rmin + rmin * rmax + rmax * rmax) / 3.0
    target = float(np.prod(hi_ - lo_)) * fraction
    radius = rng.uniform(rmin, rmax, int(1.2 * target / (math.pi * mean_r2)) + 10)
    radius = radius[np.cumsum(math.pi * radius ** 2) <= target]  # Σπr² at the fraction
    n = len(radius)
    xy = lo_ + radius[:, None] + rng.random((n, 2)) * (hi_ - lo_ - 2.0 * radius[:, None])
    skin = 0.5 * rmin
    ref = pairs = None
    for _ in range(max_sweeps):
        if ref is None or np.abs(xy - ref).max() > 0.5 * skin:
            ref = xy.copy()  # a Verlet list: rebuilt when a disk moved half the skin
            pairs = cKDTree(xy).query_pairs(2.0 * rmax + skin, output_type="ndarray")
        i, j = pairs[:, 0], pairs[:, 1]
        d = xy[j] - xy[i]
        dist = np.hypot(d[:, 0], d[:, 1])
        overlap = radius[i] + radius[j] - dist
        hit = overlap > 0.0
        if not hit.any() or overlap[hit].max() < tolerance * rmin:
            return xy, radius
        i, j, d, dist, overlap = i[hit], j[hit], d[hit], dist[hit], overlap[hit]
        push = (_RELAX * overlap / np.maximum(dist, 1e-12 * rmin))[:, None] * d
        move = np.zeros_like(xy)
        np.add.at(move, j, push)
        np.add.at(move, i, -push)
        xy = np.clip(xy + move, lo_ + radius[:, None], hi_ - radius[:, None])
    raise ValueError(f"source.fill_fraction: {fraction} could not be reached without overlaps "
                     f"in {max_sweeps} sweeps; use a lower fraction (below ≈ 0.84)")


def data_file(xy: np.ndarray, radius: np.ndarray, density: float,
              lo: tuple[float, float], hi: tuple[float, float]) -> str:
    """A LIGGGHTS ``read_data`` file (atom_style granular: id type diameter density x y z)
    of the disks, in the box `lo`–`hi` (z from −0.5 to 0.5 m, the deck's unit thickness)."""
    rows = "\n".join(f"{k + 1} 1 {2.0 * r:.10g} {density:.10g} {x:.10g} {y:.10g} 0"
                     for k, ((x, y), r) in enumerate(zip(xy, radius, strict=True)))
    return (f"LIGGGHTS data file written by geoslope ({len(radius)} disks)\n\n"
            f"{len(radius)} atoms\n1 atom types\n\n"
            f"{lo[0]:.10g} {hi[0]:.10g} xlo xhi\n{lo[1]:.10g} {hi[1]:.10g} ylo yhi\n"
            "-0.5 0.5 zlo zhi\n\nAtoms\n\n" + rows + "\n")
