"""The slip surface a DEM packing forms: read off the displacement field of a sliding trial.

Steps (all on the positions at the start of the trial):

1. **moved mass**: particles whose displacement magnitude exceeds a threshold that
   splits the field into two classes (Otsu's between-class variance on |u|, the
   sliding mass against the bed, whatever the absolute scale), kept as the largest
   contact-connected group, its enclosed bed islands filled in;
2. **band points**: contact points of the contacts that join a moved particle to a
   bed particle, i.e. the base of the moving mass, and the points where moved
   particles touch a wall (a mass that slides along the domain's boundary);
3. **surface**: a polyline through the band (median point of each x bin, ended on
   the ground at both sides) and a least-squares circle through the band points;
4. **cross-check** with the bonds broken in the trial: the fraction of the band's
   bonded contacts that broke, and the fraction of all broken bonds that lie within
   a band half-width of the polyline.

Units: m. Shapes: N particles, M contacts, K band points.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

import geoslope

__all__ = ["FailureSurface", "otsu_threshold", "moved_mass", "band_points", "wall_points",
           "band_polyline", "fit_circle", "extract_failure_surface"]


@dataclass(frozen=True)
class FailureSurface:
    """The failure surface of one DEM trial.

    moved : (N,) bool, particles of the sliding mass. threshold : |u| splitting moved
    from bed (m). points : (K, 2) band points (m). walls : names of the walls the mass
    touches. polyline, circle : the surface. band_broken : fraction of the band's
    initially bonded contacts whose bond broke. broken_near : fraction of the trial's
    broken bonds within `half_width` (m) of the polyline. Both NaN when undefined.
    """

    moved: np.ndarray
    threshold: float
    points: np.ndarray
    walls: tuple[str, ...]
    polyline: geoslope.PolylineSurface
    circle: geoslope.CircularSurface
    band_broken: float
    broken_near: float
    half_width: float


def otsu_threshold(values: np.ndarray, bins: int = 256) -> float:
    """Value splitting `values` (K,) into two classes of maximum between-class variance.

    The histogram spans [min, 99th percentile], so a few far-flung particles do not
    coarsen it; the threshold is the upper edge of the last bin of the lower class.
    """
    top = np.percentile(values, 99)
    counts, edges = np.histogram(np.minimum(values, top), bins, range=(values.min(), top))
    mid = 0.5 * (edges[1:] + edges[:-1])
    w0 = np.cumsum(counts)[:-1]
    w1 = counts.sum() - w0
    s0 = np.cumsum(counts * mid)[:-1]
    m0 = s0 / np.maximum(w0, 1)
    m1 = (np.sum(counts * mid) - s0) / np.maximum(w1, 1)
    return float(edges[1:-1][np.argmax(w0 * w1 * (m0 - m1) ** 2)])


def _components(n: int, i: np.ndarray, j: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """(N,) label of each particle's component in the contact graph restricted to `keep`.

    Only contacts with both ends in `keep` join; particles outside `keep` get -1.
    """
    both = keep[i] & keep[j]
    graph = coo_matrix((np.ones(both.sum()), (i[both], j[both])), shape=(n, n))
    _, labels = connected_components(graph, directed=False)
    return np.where(keep, labels, -1)


def _largest(labels: np.ndarray) -> np.ndarray:
    """(N,) bool: members of the most populous label >= 0."""
    valid = labels >= 0
    if not valid.any():
        return valid
    return labels == np.bincount(labels[valid]).argmax()


def moved_mass(displacement: np.ndarray, i: np.ndarray, j: np.ndarray,
               free: np.ndarray | None = None) -> tuple[np.ndarray, float]:
    """The sliding mass: (N,) bool, and the |u| threshold (m) that defines it.

    displacement : (N, 2) m. i, j : (M,) contact particle indices. free : (N,) bool,
    the particles that may move (default all); the threshold is taken over these.
    """
    n = len(displacement)
    free = np.ones(n, bool) if free is None else np.asarray(free, bool)
    mag = np.hypot(displacement[:, 0], displacement[:, 1])
    threshold = otsu_threshold(mag[free])
    moved = _largest(_components(n, i, j, free & (mag > threshold)))
    # fill the bed islands enclosed by the mass: still groups that touch only the mass
    still = _components(n, i, j, ~moved)
    bed = _largest(still)
    edge = moved[i] != moved[j]
    touching = np.unique(still[np.where(moved[i[edge]], j[edge], i[edge])])
    islands = np.isin(still, touching) & ~bed
    return moved | islands, threshold


def band_points(point: np.ndarray, i: np.ndarray, j: np.ndarray, moved: np.ndarray
                ) -> np.ndarray:
    """(K, 2) contact points (M, 2 given) of the contacts joining the mass to the bed."""
    return point[moved[i] != moved[j]]


def wall_points(xy: np.ndarray, radius: np.ndarray, segments: np.ndarray,
                moved: np.ndarray, reach: float = 1.02) -> tuple[np.ndarray, np.ndarray]:
    """Where the mass touches the walls: (K, 2) points (m) and the (K,) wall index.

    xy (N, 2), radius (N,) m; segments (W, 2, 2) m. A moved particle touches a wall
    whose distance from its centre is at most `reach` × its radius; the point is the
    nearest one on the wall.
    """
    p = xy[moved]
    p0, e = segments[:, 0], segments[:, 1] - segments[:, 0]
    rel = p[:, None, :] - p0[None]
    t = np.clip(np.einsum("kwd,wd->kw", rel, e) / np.maximum(np.einsum("wd,wd->w", e, e),
                                                                1e-300), 0.0, 1.0)
    near = p0[None] + t[..., None] * e[None]  # (K, W, 2)
    touch = np.linalg.norm(p[:, None, :] - near, axis=2) <= reach * radius[moved][:, None]
    k, w = np.nonzero(touch)
    return near[k, w], w


def band_polyline(points: np.ndarray, scene: geoslope.Scene, bin_width: float
                  ) -> geoslope.PolylineSurface:
    """A polyline through the band points (K, 2): each x bin of `bin_width` (m) gives its
    median point; the ends are put on the ground half a bin beyond the outermost points
    (within the domain: an end at a side wall stays at its bin's median)."""
    x0, x1 = points[:, 0].min(), points[:, 0].max()
    nbin = max(int(np.ceil((x1 - x0) / bin_width)), 1)
    k = np.minimum(((points[:, 0] - x0) / bin_width).astype(np.int64), nbin - 1)
    order = np.argsort(k, kind="stable")
    ks, start = np.unique(k[order], return_index=True)
    groups = np.split(points[order], start[1:])
    mid = np.array([np.median(g, axis=0) for g in groups]).reshape(len(ks), 2)
    ends = np.clip([x0 - 0.5 * bin_width, x1 + 0.5 * bin_width], scene.xmin, scene.xmax)
    ends = np.stack([ends, scene.ground_y(ends)], axis=1)
    vertices = np.concatenate([ends[:1], mid, ends[1:]])  # bin medians increase with the bin
    keep = np.r_[ends[0, 0] < mid[0, 0], np.ones(len(mid), bool), ends[1, 0] > mid[-1, 0]]
    return geoslope.PolylineSurface(vertices[keep], scene.facing)


def fit_circle(points: np.ndarray, facing: int = -1) -> geoslope.CircularSurface:
    """Least-squares circle through points (K, 2), K >= 3: algebraic fit, then geometric."""
    x, y = points[:, 0], points[:, 1]
    a = np.stack([x, y, np.ones_like(x)], axis=1)
    b, c, d = np.linalg.lstsq(a, x**2 + y**2, rcond=None)[0]
    guess = np.array([0.5 * b, 0.5 * c, np.sqrt(d + 0.25 * (b * b + c * c))])

    def residual(p: np.ndarray) -> np.ndarray:
        return np.hypot(x - p[0], y - p[1]) - p[2]

    cx, cy, r = least_squares(residual, guess).x
    return geoslope.CircularSurface((cx, cy), abs(r), facing)


def extract_failure_surface(state: geoslope.ParticleState, displacement: np.ndarray,
                            broken: np.ndarray, scene: geoslope.Scene,
                            bin_width: float | None = None) -> FailureSurface:
    """The failure surface of a trial that started from `state`.

    displacement : (N, 2) m over the trial. broken : (M,) bool over the state's
    contacts, bonds broken in the trial. bin_width : x bin of the polyline (m),
    default 4 mean radii; the broken-bond cross-check uses half of it.
    Raises ValueError when fewer than 3 contacts join the mass to the bed.
    """
    rbar = float(state.radius.mean())
    width = 4.0 * rbar if bin_width is None else float(bin_width)
    moved, threshold = moved_mass(displacement, state.i, state.j, ~state.fixed)
    on_wall, wall = wall_points(state.xy, state.radius, state.walls.segments, moved)
    points = np.concatenate([band_points(state.point, state.i, state.j, moved), on_wall])
    walls = tuple(state.walls.names[w] for w in np.unique(wall))
    if len(points) < 3:
        raise ValueError(f"no failure surface: {len(points)} contacts join the moved mass "
                         f"({moved.sum()} particles, |u| > {threshold:.3g} m) to the bed")
    polyline = band_polyline(points, scene, width)
    half = 0.5 * width
    band = state.bonded & (moved[state.i] != moved[state.j])
    band_broken = float(broken[band].mean()) if band.any() else float("nan")
    if broken.any():
        near = np.abs(polyline.signed_distance(state.point[broken])) <= half
        broken_near = float(near.mean())
    else:
        broken_near = float("nan")
    return FailureSurface(moved, threshold, points, walls, polyline,
                          fit_circle(points, scene.facing), band_broken, broken_near, half)
