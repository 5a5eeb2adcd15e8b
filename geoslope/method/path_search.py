"""Edge sequences: the dual path that stands for a trial slip surface (docs/method.md §4).

For each surface the search runs on the void graph's dual edges whose contact
point lies within ``band × r_max`` of the surface. Two virtual terminals stand
for the outside near the surface's two ground crossings: the crest terminal is
joined to every boundary cell whose outside edge (a contact between that cell
and the outside) has its contact point within ``terminal × r_max`` of the
crest-side crossing, the toe terminal likewise. The edge sequence is the
cheapest path between them (Dijkstra, Numba), the cost of a dual edge being

    cost = length × (1 + (d / r̄)²)

with ``length`` the distance between the two cell centroids (for an outside
edge: twice the distance from the cell centroid to the contact point), ``d``
the signed distance of the crossed contact point from the surface and ``r̄``
the mean particle radius.

Orientation: the path runs from the crest side to the toe side. Crossing the
segment i -> j of a contact from its left face to its right face leaves i on
the right of the direction of travel. For a slope facing -x the sliding mass
lies on the right of the path, for a slope facing +x on its left; that gives the
mass particle of each crossed contact. The sliding mass is then the flood fill
from these particles across the graph's uncrossed contacts.

A sequence is returned as `EdgeSequence.invalid` (never scored) when the
surface has no ground crossing pair, no outside edge lies near a crossing, no
path exists inside the band, the flood fill reaches a bed particle (partition
not clean), the mass holds a particle touching a wall, or a mass particle lies
farther than the band (+ r_max) outside the surface.
"""

from __future__ import annotations

import heapq
import logging
import math

import numpy as np
from numba import njit

from geoslope.method.settings import SequencesConfig
from geoslope.model.edge_sequence import EdgeSequence
from geoslope.model.scene import Scene
from geoslope.model.slip_surface import CircularSurface, SlipSurface
from geoslope.model.state import ParticleState, particles_touching_walls
from geoslope.model.void_graph import OUTSIDE, VoidGraph
from geoslope.runtime.progress import progress_bar

__all__ = ["SequenceTracer", "trace_sequences", "trace_sequence", "ground_misfit", "rattlers",
           "detached_particles"]

log = logging.getLogger(__name__)


def ground_misfit(points: np.ndarray, scene: Scene, step: float,
                  margin: float) -> tuple[float, float]:
    """How far the packing's outside lies from the scene's ground, where terminals are sought.

    Parameters
    ----------
    points : (B, 2) float
        Contact points of the graph's outside edges (m).
    scene : the slope whose ground the trial surfaces are cut against.
    step : spacing of the samples along the ground (m).
    margin : samples within this distance of the domain's sides are left out (m).

    Returns
    -------
    (gap, x) : the largest distance from a ground sample to the nearest outside
        contact point (m), and the sample's x (m); (inf, nan) without outside edges.
    """
    from scipy.spatial import cKDTree

    if len(points) == 0:
        return float("inf"), float("nan")
    g = scene.ground
    seg = np.hypot(*np.diff(g, axis=0).T)
    s = np.linspace(0.0, seg.sum(), max(2, int(seg.sum() / step) + 1))
    cum = np.r_[0.0, np.cumsum(seg)]
    samples = np.stack([np.interp(s, cum, g[:, 0]), np.interp(s, cum, g[:, 1])], axis=1)
    samples = samples[(samples[:, 0] > scene.xmin + margin)
                      & (samples[:, 0] < scene.xmax - margin)]
    if len(samples) == 0:
        return 0.0, float("nan")
    dist, _ = cKDTree(points).query(samples)
    worst = int(np.argmax(dist))
    return float(dist[worst]), float(samples[worst, 0])


def _csr(n: int, a: np.ndarray, b: np.ndarray, label: np.ndarray):
    """Symmetric CSR adjacency of n nodes from undirected links a-b carrying `label`."""
    src = np.r_[a, b]
    dst = np.r_[b, a]
    lab = np.r_[label, label]
    order = np.argsort(src, kind="stable")
    ptr = np.zeros(n + 1, np.int64)
    np.add.at(ptr, src + 1, 1)
    return np.cumsum(ptr), dst[order].astype(np.int64), lab[order].astype(np.int64)


@njit(cache=True)
def _dijkstra(vptr, vnbr, vedge, cost, inband, src_v, src_e, src_c, dst_v, dst_e, dst_c, n_v):
    """Cheapest path from the crest terminal to the toe terminal.

    Parameters
    ----------
    vptr, vnbr, vedge : CSR of the bounded cells' adjacency (neighbour, dual edge).
    cost : (E,) float, cost of each dual edge for this surface.
    inband : (E,) bool, the edge may be used.
    src_v, src_e, src_c : cells joined to the crest terminal, by which outside edge, at what cost.
    dst_v, dst_e, dst_c : the same for the toe terminal.
    n_v : number of vertices of the void graph.

    Returns
    -------
    edges : (K,) int64
        Dual edges of the path in order from the crest side; empty if none.
    vertices : (K+1,) int64
        Cells along the path, the outside (0) first and last.
    """
    inf = np.inf
    dist = np.full(n_v, inf)
    prev_e = np.full(n_v, -1, np.int64)
    prev_v = np.full(n_v, -1, np.int64)
    root = np.full(n_v, -1, np.int64)
    t_cost = np.full(n_v, inf)
    t_edge = np.full(n_v, -1, np.int64)
    for k in range(len(dst_v)):
        if dst_c[k] < t_cost[dst_v[k]]:
            t_cost[dst_v[k]] = dst_c[k]
            t_edge[dst_v[k]] = dst_e[k]
    heap = [(inf, np.int64(0))]
    heap.pop()
    for k in range(len(src_v)):
        v = src_v[k]
        if src_c[k] < dist[v]:
            dist[v] = src_c[k]
            root[v] = src_e[k]
            heapq.heappush(heap, (src_c[k], v))
    best = inf
    best_v = -1
    while heap:
        d, u = heapq.heappop(heap)
        if d > dist[u]:
            continue
        if d >= best:
            break
        if t_edge[u] >= 0 and t_edge[u] != root[u] and d + t_cost[u] < best:
            best = d + t_cost[u]
            best_v = u
        for q in range(vptr[u], vptr[u + 1]):
            e = vedge[q]
            if not inband[e]:
                continue
            w = vnbr[q]
            nd = d + cost[e]
            if nd < dist[w]:
                dist[w] = nd
                prev_e[w] = e
                prev_v[w] = u
                root[w] = root[u]
                heapq.heappush(heap, (nd, w))
    if best_v < 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    n_cells = 1
    u = best_v
    while prev_v[u] >= 0:
        n_cells += 1
        u = prev_v[u]
    edges = np.empty(n_cells + 1, np.int64)
    vertices = np.zeros(n_cells + 2, np.int64)
    edges[n_cells] = t_edge[best_v]
    u = best_v
    for k in range(n_cells, 0, -1):
        vertices[k] = u
        edges[k - 1] = prev_e[u] if k > 1 else root[best_v]
        u = prev_v[u]
    return edges, vertices


@njit(cache=True)
def _flood(pptr, pnbr, pedge, crossed, seeds, bed, n):
    """Sliding mass: flood fill from `seeds` across graph contacts not `crossed`.

    Parameters
    ----------
    pptr, pnbr, pedge : CSR of the particles' contact adjacency (neighbour, dual edge).
    crossed : (E,) bool, dual edges of the sequence (not to be crossed).
    seeds, bed : mass and bed particle of each crossed contact.
    n : number of particles.

    Returns
    -------
    in_mass : (N,) bool
    clean : bool, no bed particle was reached.
    """
    in_mass = np.zeros(n, np.bool_)
    stack = np.empty(n, np.int64)
    top = 0
    for s in seeds:
        if not in_mass[s]:
            in_mass[s] = True
            stack[top] = s
            top += 1
    while top > 0:
        top -= 1
        u = stack[top]
        for q in range(pptr[u], pptr[u + 1]):
            if crossed[pedge[q]]:
                continue
            w = pnbr[q]
            if not in_mass[w]:
                in_mass[w] = True
                stack[top] = w
                top += 1
    clean = True
    for b in bed:
        if in_mass[b]:
            clean = False
    return in_mass, clean


def _edge_grid(point: np.ndarray, cell: float):
    """Dual edges bucketed by the square cell (side `cell`, m) holding their contact point.

    Returns (x0, y0, cell, nx, ny, ptr, items): the grid's lower-left corner (m), cell side,
    counts along x and y, and the CSR (ptr (nx·ny+1,), items (E,)) of edges per cell
    (cell index ix · ny + iy).
    """
    lo = point.min(axis=0) if len(point) else np.zeros(2)
    ij = np.floor((point - lo) / cell).astype(np.int64)
    nx, ny = (int(ij[:, 0].max()) + 1, int(ij[:, 1].max()) + 1) if len(point) else (1, 1)
    key = ij[:, 0] * ny + ij[:, 1]
    items = np.argsort(key, kind="stable").astype(np.int64)
    ptr = np.zeros(nx * ny + 1, np.int64)
    np.add.at(ptr, key + 1, 1)
    return float(lo[0]), float(lo[1]), float(cell), nx, ny, np.cumsum(ptr), items


@njit(cache=True)
def _circle_cost(point, length, cx, cy, radius, r_mean, half_width, x0, y0, cell, nx, ny,
                 ptr, items):
    """(E,) cost and in-band flag of every dual edge for the circle (cx, cy, radius).

    Only the edges of grid cells (`_edge_grid`) that can hold a point within `half_width`
    of the circle are measured, d = |p − c| − radius (what `CircularSurface.
    signed_distance` gives, bit for bit); the others are out of band (cost +inf, unused).
    """
    cost = np.full(len(length), np.inf)
    inband = np.zeros(len(length), np.bool_)
    slack = 1e-9 * (radius + half_width + cell)
    for ix in range(nx):
        bx0 = x0 + ix * cell
        bx1 = bx0 + cell
        gx = max(bx0 - cx, 0.0, cx - bx1)
        fx = max(abs(cx - bx0), abs(cx - bx1))
        for iy in range(ny):
            by0 = y0 + iy * cell
            by1 = by0 + cell
            near = math.hypot(gx, max(by0 - cy, 0.0, cy - by1))
            far = math.hypot(fx, max(abs(cy - by0), abs(cy - by1)))
            if near > radius + half_width + slack or far < radius - half_width - slack:
                continue
            c = ix * ny + iy
            for q in range(ptr[c], ptr[c + 1]):
                e = items[q]
                d = math.hypot(point[e, 0] - cx, point[e, 1] - cy) - radius
                inband[e] = abs(d) <= half_width
                cost[e] = length[e] * (1.0 + (d / r_mean) ** 2)
    return cost, inband


@njit(cache=True)
def _beyond_circle(xy, in_mass, cx, cy, radius, limit):
    """A particle of the mass lies farther than `limit` (m) outside the circle."""
    for p in range(len(in_mass)):
        if in_mass[p] and math.hypot(xy[p, 0] - cx, xy[p, 1] - cy) - radius > limit:
            return True
    return False


@njit(cache=True)
def _terminal(at, point, outer_edges, outer_cell, radius, cost, inband):
    """Cells joined to a terminal at `at`: outside edges in band within `radius` (m) of it;
    (cells, edges, costs) in the order of `outer_edges`."""
    keep = np.zeros(len(outer_edges), np.bool_)
    for q in range(len(outer_edges)):
        e = outer_edges[q]
        keep[q] = inband[e] and math.hypot(point[e, 0] - at[0], point[e, 1] - at[1]) <= radius
    e = outer_edges[keep]
    return outer_cell[e], e, cost[e]


SEARCH_FAILED = {1: "no outside contact near the crest-side crossing",
                 2: "no outside contact near the toe-side crossing",
                 3: "no dual path inside the band",
                 4: "partition not clean: the mass reaches a bed particle",
                 5: "sliding mass touches a wall"}
"""`_search` status -> why the sequence is invalid (0: it is valid)."""


@njit(cache=True)
def _search(cost, inband, ends, point, outer_edges, outer_cell, terminal_radius, vptr, vnbr,
            vedge, n_v, edge_vertices, ci, cj, mass_on_right, pptr, pnbr, pedge, touch_wall):
    """Terminals, cheapest path, sides of the crossed contacts and flood fill of one surface.

    Returns (status, edges, vertices, mass, in_mass): status 0 for a valid sequence, else a
    key of `SEARCH_FAILED`; mass (K,) the mass particle of each crossed contact.
    """
    n = len(touch_wall)
    none = np.zeros(0, np.int64)
    sv, se, sc = _terminal(ends[0], point, outer_edges, outer_cell, terminal_radius, cost,
                           inband)
    dv, de, dc = _terminal(ends[1], point, outer_edges, outer_cell, terminal_radius, cost,
                           inband)
    if len(sv) == 0 or len(dv) == 0:
        return 1 if len(sv) == 0 else 2, none, none, none, np.zeros(n, np.bool_)
    edges, vertices = _dijkstra(vptr, vnbr, vedge, cost, inband, sv, se, sc, dv, de, dc, n_v)
    if len(edges) == 0:
        return 3, none, none, none, np.zeros(n, np.bool_)
    k = len(edges)
    mass = np.empty(k, np.int64)
    bed = np.empty(k, np.int64)
    crossed = np.zeros(len(edge_vertices), np.bool_)
    for q in range(k):
        e = edges[q]
        crossed[e] = True
        right, left = (ci[e], cj[e]) if edge_vertices[e, 0] == vertices[q] else (cj[e], ci[e])
        mass[q], bed[q] = (right, left) if mass_on_right else (left, right)
    in_mass, clean = _flood(pptr, pnbr, pedge, crossed, mass, bed, n)
    if not clean:
        return 4, edges, vertices, mass, in_mass
    for p in range(n):
        if touch_wall[p] and in_mass[p]:
            return 5, edges, vertices, mass, in_mass
    return 0, edges, vertices, mass, in_mass


class SequenceTracer:
    """Path search over one packing and its void graph, for many surfaces.

    The adjacency (CSR of cells and of particles), edge lengths and contact
    points are computed once here; `trace` then costs the surface's ground
    crossings, one distance evaluation (one Numba pass for a circle) and one
    Numba call per surface (terminals, Dijkstra inside the band, flood fill).

    Parameters
    ----------
    graph : the void graph of `state`.
    state : the packing (contacts, radii, walls).
    scene : the slope (ground crossings, facing).
    settings : `SequencesConfig`: the search band's half-width ``band`` (units of r_max)
        and the largest share of a sliding mass's weight that rattlers (`rattlers`) may
        carry, ``rattler_weight``: no force holds their weight, so ΣE1 misses it; a
        surface whose rattlers carry more is invalid.
    terminal : radius around each ground crossing within which outside edges
        join the terminal, in units of r_max (default: ``settings.band``).
    wall_gap : a particle within this distance (m) of a wall touches it
        (default 1e-3 × the mean radius).
    """

    def __init__(self, graph: VoidGraph, state: ParticleState, scene: Scene,
                 settings: SequencesConfig = SequencesConfig(), terminal: float | None = None,
                 wall_gap: float | None = None) -> None:
        band = settings.band
        terminal = band if terminal is None else terminal
        if not terminal > 0:
            raise ValueError(f"terminal: expected a positive multiple of r_max, got {terminal}")
        if len(graph.contact_edge) != state.n_contacts:
            raise ValueError(f"graph.contact_edge has {len(graph.contact_edge)} entries but the "
                             f"state has {state.n_contacts} contacts: not this state's graph")
        self.graph, self.state, self.scene = graph, state, scene
        r_max = self.r_max = float(state.radius.max())
        self.r_mean = float(state.radius.mean())
        self.half_width = band * r_max
        self.terminal_radius = terminal * r_max
        wall_gap = 1e-3 * self.r_mean if wall_gap is None else wall_gap
        self.touch_wall = particles_touching_walls(state, wall_gap)
        self.detached = detached_particles(state, self.touch_wall)
        self.detached_index = np.flatnonzero(self.detached)
        self.rattler_weight = settings.rattler_weight
        self.rattler = np.flatnonzero(rattlers(state, wall_gap))
        ev = graph.edge_vertices
        c = graph.edge_contact
        self.ci, self.cj = state.i[c], state.j[c]
        self.point = state.point[c]
        a, b = ev[:, 0], ev[:, 1]
        self.outer = (np.minimum(a, b) == OUTSIDE) & (a != b)
        self.outer_cell = np.maximum(a, b)
        length = np.where(self.outer,
                          2.0 * np.hypot(*(graph.vertex_xy[self.outer_cell] - self.point).T),
                          np.hypot(*(graph.vertex_xy[a] - graph.vertex_xy[b]).T))
        self.length = np.nan_to_num(length)
        inner = np.flatnonzero((a != OUTSIDE) & (b != OUTSIDE) & (a != b))
        self.vptr, self.vnbr, self.vedge = _csr(graph.n_vertices, a[inner], b[inner], inner)
        all_e = np.arange(graph.n_edges)
        self.pptr, self.pnbr, self.pedge = _csr(state.n_particles, self.ci, self.cj, all_e)
        self.outer_edges = np.flatnonzero(self.outer)
        self.grid = _edge_grid(self.point, 2.0 * self.half_width)
        gap, x = ground_misfit(self.point[self.outer_edges], scene, r_max,
                               self.terminal_radius)
        if gap > self.terminal_radius:
            log.warning("path search: the packing's top lies %.3g m from the scene's ground "
                        "near x = %.3g m (terminal radius %.3g m); surfaces crossing the "
                        "ground there will be invalid", gap, x, self.terminal_radius)

    def _inside(self, surface: SlipSurface, ends: np.ndarray, index: np.ndarray
                ) -> np.ndarray:
        """The particles of `index` whose centres lie on the sliding-mass side of `surface`
        and between its ground crossings `ends` (2, 2) in x."""
        xy = self.state.xy[index]
        lo, hi = np.sort(ends[:, 0])
        return index[(surface.signed_distance(xy) < 0) & (xy[:, 0] > lo) & (xy[:, 0] < hi)]

    def trace(self, surface: SlipSurface) -> EdgeSequence:
        """The edge sequence of one surface (or an invalid one saying why)."""
        n = self.state.n_particles
        ends = surface.ground_crossings(self.scene)
        if ends is None:
            return EdgeSequence.invalid("surface does not enter and leave the ground", n)
        circle = isinstance(surface, CircularSurface)
        if circle:
            cost, inband = _circle_cost(self.point, self.length, *surface.center,
                                        surface.radius, self.r_mean, self.half_width,
                                        *self.grid)
        else:
            d = surface.signed_distance(self.point)
            inband = np.abs(d) <= self.half_width
            cost = self.length * (1.0 + (d / self.r_mean) ** 2)
        g = self.graph
        status, edges, vertices, mass, in_mass = _search(
            cost, inband, np.ascontiguousarray(ends, np.float64), self.point, self.outer_edges,
            self.outer_cell, self.terminal_radius, self.vptr, self.vnbr, self.vedge,
            g.n_vertices, g.edge_vertices, self.ci, self.cj, self.scene.facing == -1,
            self.pptr, self.pnbr, self.pedge, self.touch_wall)
        if status:
            return EdgeSequence.invalid(SEARCH_FAILED[status], n)
        # no contact joins a floating cluster or a rattler to the mass, so the flood fill
        # never reaches them: they lie in it if inside the surface, between its crossings
        if (np.any(in_mass & self.detached)
                or len(self._inside(surface, ends, self.detached_index))):
            return EdgeSequence.invalid("sliding mass holds particles detached from the bed "
                                        "(a cluster no contact path joins to a wall)", n)
        if len(self.rattler):
            loose = self._inside(surface, ends, self.rattler)
            held = self.state.mass[in_mass].sum()
            share = self.state.mass[loose].sum() / (held + self.state.mass[loose].sum())
            if share > self.rattler_weight:
                return EdgeSequence.invalid(
                    "rattlers (touching no particle or wall) carry more than "
                    f"sequences.rattler_weight = {self.rattler_weight:g} of the sliding mass's "
                    "weight, which no contact force holds", n)
        limit = self.half_width + self.r_max
        if (_beyond_circle(self.state.xy, in_mass, *surface.center, surface.radius, limit)
                if circle else np.any(surface.signed_distance(self.state.xy[in_mass]) > limit)):
            return EdgeSequence.invalid("sliding mass reaches beyond the band outside the "
                                        "surface", n)
        return EdgeSequence(vertices=vertices, edges=edges, contacts=g.edge_contact[edges],
                            mass_particle=mass, in_mass=in_mass, crossings=ends)


def rattlers(state: ParticleState, wall_gap: float | None = None) -> np.ndarray:
    """(N,) bool: particles with no contact and no wall within `wall_gap` (m; default
    1e-3 × the mean radius): no force carries their weight."""
    gap = 1e-3 * float(state.radius.mean()) if wall_gap is None else wall_gap
    alone = np.bincount(np.r_[state.i, state.j], minlength=state.n_particles) == 0
    return alone & ~particles_touching_walls(state, gap)


def detached_particles(state: ParticleState, anchored: np.ndarray) -> np.ndarray:
    """(N,) bool: particles in contact with others but in a cluster that no chain of
    contacts joins to an `anchored` (N,) particle (one touching a wall): a region the
    packing's forces cannot hold. Rattlers (no contact) are not counted."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    n = state.n_particles
    adj = coo_matrix((np.ones(state.n_contacts), (state.i, state.j)), shape=(n, n))
    _, label = connected_components(adj, directed=False)
    held = np.zeros(label.max() + 1, bool)
    held[label[anchored]] = True
    degree = np.bincount(np.r_[state.i, state.j], minlength=n)
    return ~held[label] & (degree > 0)


def trace_sequences(graph: VoidGraph, state: ParticleState, scene: Scene,
                    surfaces: list[SlipSurface],
                    settings: SequencesConfig = SequencesConfig()) -> list[EdgeSequence]:
    """Edge sequences of many trial surfaces on one packing (see the module docstring).

    Parameters
    ----------
    graph : void graph of `state` (vertex 0 the outside).
    state : the packing.
    scene : the slope (ground, facing).
    surfaces : trial surfaces.
    settings : the study's ``sequences`` section (`SequencesConfig`, `SequenceTracer`).

    Returns
    -------
    list of EdgeSequence
        One per surface, in order; invalid ones carry the reason.
    """
    tracer = SequenceTracer(graph, state, scene, settings)
    out = []
    with progress_bar(len(surfaces), desc="edge sequences", unit="surface") as bar:
        for surface in surfaces:
            out.append(tracer.trace(surface))
            bar.update()
    return out


def trace_sequence(graph: VoidGraph, state: ParticleState, scene: Scene, surface: SlipSurface,
                   settings: SequencesConfig = SequencesConfig()) -> EdgeSequence:
    """The edge sequence of one trial surface (see `trace_sequences`)."""
    return trace_sequences(graph, state, scene, [surface], settings)[0]
