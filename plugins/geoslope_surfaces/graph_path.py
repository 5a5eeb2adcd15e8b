"""`graph-path` surface generator: critical noncircular surfaces searched on the void graph
itself (docs/method.md §3a).

Study section::

    surfaces:
      plugin: graph-path
      k: 10                 # distinct candidates returned, best search ratio first
      entry: [0.0, 1.5]     # crest-side terminals: ground this far behind the crest edge, x H
      exit: [-0.3, 0.7]     # toe-side terminals: ground this far in front of the toe, x H
      windows: [8, 6]       # the bands split in entry x exit windows, one search each
      pivots: [0.25, 1.0, 100.0]  # and per pivot height above the crest, x H
      max_turn: 20.0        # largest turn of the surface at one vertex (degrees)
      polish: 5             # best candidates refined on their own ratio

The search (a ``needs_analysis`` generator, `geoslope.SurfaceGenerator.search`) works on
the void graph and the study's weight model only:

1. Two terminals join the outside edges near the ground in the entry and exit bands.
   For a pivot above the slope, each dual edge between two cells is used in the
   direction in which the angle of the cell centroids about the pivot grows from the
   crest toward the toe, so the dual paths form a DAG (a pivot far above: x monotone;
   a low one lets a path run down a steep scarp without zigzags).
2. Each directed edge is weighed once by the weight model, on a one-contact probe: the
   sequence of its contact (mass particle on the right of the travel facing -x), on a
   straight piece of surface along the edge's own step (centroid to centroid; for a
   terminal edge from or to the cell's mirror image through the contact point; a step
   back toward the crest side mirrored, as a polyline slides toward the facing side)
   standing for that step's length. Load = E1, capacity = E2pre (E2fixed + E2post for a
   contact broken from the start).
3. The dual path minimising Σ capacity / Σ load is found by Dinkelbach's iteration
   (`geoslope_surfaces.ratio_path`), for each pair of entry and exit windows and each
   pivot (``pivots`` heights above the crest, over the exit window).
4. The path's crossed contact points become two admissible polylines, their convex
   least-squares fit and their lower convex hull (y(x) convex: the dip never grows toward
   the toe, so the mass slides without internal kinks), corners cut until no vertex
   turns by more than ``max_turn``, and a short piece above the ground at each end.

Every admissible polyline is weighed on its own edge sequence (``context.trace``, the one
the study scores it with): Σ capacity / Σ load; the ``polish`` best are refined by a
pattern search on that ratio (`polish`). Those within ``distinct`` × H (Hausdorff,
`geoslope.surface_distance`) of a better one are dropped, and the ``k`` best are returned
as `geoslope.PolylineSurface`; the study then scores them like any other surface.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
from pydantic import Field, model_validator

import geoslope

log = logging.getLogger(__name__)


class GraphPathParams(geoslope.PluginParams):
    k: int = Field(10, ge=1, le=10_000, description="distinct candidates returned")
    entry: tuple[float, float] = Field(
        (0.0, 1.5), description="crest-side terminals: ground this far behind the crest "
        "edge, [min, max] x height (negative: down the face)")
    exit: tuple[float, float] = Field(
        (-0.3, 0.7), description="toe-side terminals: ground this far in front of the toe, "
        "[min, max] x height (negative: up the face)")
    windows: tuple[int, int] = Field(
        (8, 6), description="entry and exit bands split in this many windows each, one "
        "search per pair (plus one over both whole bands)")
    pivots: tuple[float, ...] = Field(
        (0.25, 1.0, 100.0), min_length=1, description="each search runs once per pivot, "
        "the paths monotone in the angle about it: heights above the crest, x height, over "
        "the exit window (100: practically monotone in x)")
    terminal: float = Field(
        3.0, gt=0.0, description="outside contacts within this distance of the ground, "
        "in r_max, are terminals")
    tolerance: float = Field(1e-9, gt=0.0, lt=1.0, description="Dinkelbach stops when "
                             "min Σ(capacity − λ·load) >= −tolerance · Σ capacity, -")
    max_turn: float = Field(20.0, gt=0.0, le=90.0, description="largest turn of the "
                            "surface's direction at one vertex, degrees")
    polish: int = Field(5, ge=0, description="the best candidates refined by moving their "
                        "vertices up and down (r_max, halved twice) while their ratio falls")
    distinct: float = Field(0.02, ge=0.0, description="a candidate within this Hausdorff "
                            "distance of a better one, x height, is dropped")

    @model_validator(mode="after")
    def _ordered(self) -> GraphPathParams:
        for name in ("entry", "exit"):
            lo, hi = getattr(self, name)
            if not lo < hi:
                raise ValueError(f"{name}: expected min < max, got [{lo}, {hi}]")
        if min(self.pivots) <= 0:
            raise ValueError(f"pivots: expected heights > 0, got {list(self.pivots)}")
        if min(self.windows) < 1:
            raise ValueError(f"windows: expected two counts >= 1, got {list(self.windows)}")
        return self


@dataclass
class _Candidate:
    """An admissible surface and its Σ capacity / Σ load on the sequence it is scored with."""

    ratio: float
    surface: geoslope.PolylineSurface


def capacity(w: geoslope.EdgeWeights) -> np.ndarray:
    """(K,) strength of each edge before any break: E2pre, or E2fixed + E2post for an edge
    broken from the start (E3), the softening law at its peak."""
    return np.where(w.e3, w.e2_fixed + w.e2_post, w.e2_pre)


def _score(vertices: np.ndarray, scene: geoslope.Scene,
           context: geoslope.SearchContext) -> _Candidate | None:
    """The candidate of one polyline, weighed on its own edge sequence (`context.trace`)
    as the study will score it; None if it does not cut the slope, its sequence is invalid
    (no clean sliding mass) or it carries no load."""
    surface = geoslope.PolylineSurface(vertices, scene.facing)
    if not surface.cuts(scene):
        return None
    sequence = context.trace(surface)
    if not sequence.valid:
        return None
    w = context.weights.weights(context.state, sequence, surface, scene)
    load = float(w.e1.sum())
    return _Candidate(float(capacity(w).sum()) / load, surface) if load > 0 else None


def polish(candidate: _Candidate, scene: geoslope.Scene, context: geoslope.SearchContext,
           max_turn: float, step: float, rounds: int = 3) -> _Candidate:
    """`candidate` refined by a pattern search on its ratio (`_score`): each vertex below
    the ground is moved up and down by `step` (m), halved `rounds` - 1 times, while that
    lowers the ratio and the surface stays admissible (convex, turns <= `max_turn` rad).
    A vertex stays below the ground: above it, a move only stretches the piece in the air
    (on the paper case one such vertex walked 39 m up, 400 moves for a ratio 0.1 % lower)."""
    best = candidate
    for _ in range(rounds):
        improved = True
        while improved:
            improved = False
            for k in range(1, len(best.surface.vertices) - 1):
                for dy in (-step, step):
                    v = best.surface.vertices.copy()
                    v[k, 1] += dy
                    if v[k, 1] >= scene.ground_y(v[k, 0]):
                        continue
                    t = turns(v[1:-1])
                    if np.any(t < -1e-12) or np.any(t > max_turn + 1e-12):
                        continue
                    trial = _score(v, scene, context)
                    if trial is not None and trial.ratio < best.ratio:
                        best, improved = trial, True
        step /= 2
    return best


class GraphPath(geoslope.SurfaceGenerator):
    name = "graph-path"
    kinds = ("polyline",)
    description = ("Critical noncircular surfaces searched on the void graph: minimum "
                   "capacity/load dual paths (Dinkelbach) from the weight model")
    Params = GraphPathParams
    reads = ("ground", "xy", "radius", "i", "j", "point", "vertex_xy", "edge_contact",
             "edge_vertices")
    writes = ("surfaces",)
    needs_state = True
    needs_analysis = True

    def generate(self, scene: geoslope.Scene,
                 state: geoslope.ParticleState | None = None) -> list[geoslope.SlipSurface]:
        """Not available: the search needs the void graph and the weight model (`search`)."""
        raise ValueError("surfaces: graph-path searches the void graph with the study's "
                         "weight model: run it in a study (needs_analysis), or call "
                         "search(scene, context) with a geoslope.SearchContext")

    def search(self, scene: geoslope.Scene,
               context: geoslope.SearchContext) -> list[geoslope.SlipSurface]:
        p = self.params
        net = _DualNet(scene, context, p)
        polylines: list[np.ndarray] = []
        pairs = [(a, b) for a in range(p.windows[0]) for b in range(p.windows[1])]
        runs = [(a, b, h) for a, b in [(None, None), *pairs] for h in p.pivots]
        with geoslope.progress_bar(len(runs), "graph-path searches", "search") as bar:
            for a, b, h in runs:
                polylines += net.search(a, b, h)
                bar.update()
        found = sorted((c for c in (_score(v, scene, context) for v in polylines)
                        if c is not None), key=lambda c: c.ratio)
        turn, step = math.radians(p.max_turn), net.r_max
        found = sorted([*(polish(c, scene, context, turn, step) for c in found[:p.polish]),
                        *found[p.polish:]], key=lambda c: c.ratio)
        kept: list[geoslope.PolylineSurface] = []
        ratios = []
        for c in found:
            if any(geoslope.surface_distance(c.surface, o, scene, n=400,
                                             spacing=scene.height / 100).max_fraction
                   < p.distinct for o in kept):
                continue
            kept.append(c.surface)
            ratios.append(c.ratio)
            if len(kept) == p.k:
                break
        log.info("graph-path: %d polylines, %d admissible, %d distinct kept, ratios %s",
                 len(polylines), len(found), len(kept),
                 ", ".join(f"{r:.3f}" for r in ratios[:5]))
        if not kept:
            raise ValueError("surfaces: graph-path found no admissible surface between the "
                             "entry and exit bands; widen surfaces.entry or surfaces.exit")
        return kept


class _DualNet:
    """The void graph's dual edges, each in both directions, with their load and capacity
    from the weight model (module docstring, steps 1–2), probed when first used."""

    def __init__(self, scene: geoslope.Scene, context: geoslope.SearchContext,
                 params: GraphPathParams) -> None:
        state, graph, p = context.state, context.graph, params
        if len(graph.contact_edge) != state.n_contacts:
            raise ValueError("surfaces: the graph is not the packing's (contact counts "
                             "differ)")
        self.scene, self.p, self.context = scene, p, context
        f = scene.facing
        self.r_max = float(state.radius.max())
        ev, xy = graph.edge_vertices, graph.vertex_xy
        a, b = ev[:, 0], ev[:, 1]
        point = state.point[graph.edge_contact]
        self.cell_xy = xy
        self.s, self.t = graph.n_vertices, graph.n_vertices + 1

        # interior edges in both directions; outside edges near the ground: terminals
        inner = np.flatnonzero((a != geoslope.OUTSIDE) & (b != geoslope.OUTSIDE) & (a != b))
        outer = np.flatnonzero((np.minimum(a, b) == geoslope.OUTSIDE) & (a != b))
        cell = np.maximum(a, b)[outer]
        px = point[outer, 0]
        near = ((np.abs(point[outer, 1] - scene.ground_y(px)) <= p.terminal * self.r_max)
                & (px > scene.xmin + p.terminal * self.r_max)
                & (px < scene.xmax - p.terminal * self.r_max))
        h = scene.height
        behind = -f * (px - scene.crest[0]) / h  # distance behind the crest edge, x H
        ahead = f * (px - scene.toe[0]) / h      # distance in front of the toe, x H
        is_in = near & (behind >= p.entry[0]) & (behind <= p.entry[1])
        is_out = near & (ahead >= p.exit[0]) & (ahead <= p.exit[1])
        if not is_in.any() or not is_out.any():
            which = "entry" if not is_in.any() else "exit"
            raise ValueError(f"surfaces: no outside contact of the packing lies near the "
                             f"ground in the {which} band (surfaces.{which} = "
                             f"{list(getattr(p, which))} x height)")
        e_in, e_out = outer[is_in], outer[is_out]
        c_in, c_out = cell[is_in], cell[is_out]
        self.n_inner = 2 * len(inner)
        self.edge = np.r_[inner, inner, e_in, e_out]
        self.tail = np.r_[a[inner], b[inner], np.full(len(e_in), self.s), c_out]
        self.head = np.r_[b[inner], a[inner], c_in, np.full(len(e_out), self.t)]
        # the face crossed from (the outside for an entry edge), the step's end points
        self.face_from = np.r_[a[inner], b[inner], np.zeros(len(e_in), np.int64), c_out]
        mirror_in = 2.0 * point[e_in] - xy[c_in]
        mirror_out = 2.0 * point[e_out] - xy[c_out]
        self.steps = (np.r_[xy[b[inner]], xy[a[inner]], xy[c_in], mirror_out]
                      - np.r_[xy[a[inner]], xy[b[inner]], mirror_in, xy[c_out]])
        self.point = point[self.edge]
        self.terminal_pos = {"entry": (behind[is_in], self.n_inner),
                             "exit": (ahead[is_out], self.n_inner + len(e_in))}
        # mass side: crossing the segment i -> j from its left face to its right face leaves
        # i on the right of the travel; the mass lies on the right for a slope facing -x
        c = graph.edge_contact[self.edge]
        from_left = ev[self.edge, 0] == self.face_from
        right = np.where(from_left, state.i[c], state.j[c])
        left = np.where(from_left, state.j[c], state.i[c])
        self.mass = right if f == -1 else left
        self.cap = np.full(len(self.edge), np.nan)
        self.load = np.full(len(self.edge), np.nan)

    def _weights(self, sel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Capacity and load of the directed edges `sel`, probing those not yet weighed."""
        todo = sel[np.isnan(self.cap[sel])]
        if len(todo):
            self.cap[todo], self.load[todo] = _probe(
                self.context, self.scene, self.edge[todo], self.mass[todo], self.point[todo],
                self.steps[todo])
        return self.cap[sel], self.load[sel]

    def _allowed(self, entry: int | None, exit_: int | None) -> np.ndarray:
        """Edges usable by the search of one (entry, exit) window pair (None: whole band)."""
        allowed = np.zeros(len(self.edge), bool)
        allowed[:self.n_inner] = True
        for name, window, count in (("entry", entry, self.p.windows[0]),
                                    ("exit", exit_, self.p.windows[1])):
            dist, first = self.terminal_pos[name]
            lo, hi = getattr(self.p, name)
            if window is None:
                take = np.ones(len(dist), bool)
            else:
                edges = np.linspace(lo, hi, count + 1)
                take = (dist >= edges[window]) & (dist <= edges[window + 1])
            allowed[first:first + len(dist)] = take
        return allowed

    def progress(self, pivot: np.ndarray) -> np.ndarray:
        """(V+2,) rank of every cell (and of the two terminals, −inf and +inf): the angle
        (rad) about `pivot` (m, above the ground), growing from the crest toward the toe."""
        x, y = self.cell_xy[:, 0], self.cell_xy[:, 1]
        angle = np.arctan2(x - pivot[0], pivot[1] - y) * self.scene.facing
        return np.r_[np.nan_to_num(angle), -np.inf, np.inf]

    def search(self, entry: int | None, exit_: int | None, height: float) -> list[np.ndarray]:
        """The admissible polylines of the minimum-ratio path between one pair of windows
        (module docstring, steps 3–4), on the DAG of the angle about the pivot `height` × H
        above the crest, over the exit window's centre; none without terminals or a path."""
        from geoslope_surfaces.ratio_path import Dag, min_ratio_path

        allowed = self._allowed(entry, exit_)
        exits = self.point[allowed & (self.head == self.t)]
        if not len(exits) or not np.any(allowed & (self.tail == self.s)):
            return []
        pivot = np.array([exits[:, 0].mean(),
                          self.scene.crest[1] + height * self.scene.height])
        rank = self.progress(pivot)
        sel = np.flatnonzero(allowed & (rank[self.head] > rank[self.tail]))
        cap, load = self._weights(sel)
        try:
            path = min_ratio_path(Dag(self.tail[sel], self.head[sel], rank), cap, load,
                                  self.s, self.t, tolerance=self.p.tolerance)
        except ValueError:
            return []
        points, turn = self.point[sel[path.edges]], math.radians(self.p.max_turn)
        return [admissible_polyline(curve(points), self.scene, turn, self.r_max)
                for curve in (convex_fit, lower_hull)]


def _probe(context: geoslope.SearchContext, scene: geoslope.Scene, edges: np.ndarray,
           mass: np.ndarray, points: np.ndarray,
           steps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(M,) capacity and load of the M edges from the weight model on one-contact probes
    (module docstring, step 2): edge m's contact alone, with mass particle `mass[m]`, on a
    straight surface through `points[m]` (m) along its step `steps[m]` (m), whose
    crossings bound that step's length."""
    state, model = context.state, context.weights
    contacts = context.graph.edge_contact[edges]
    no_mass = np.zeros(state.n_particles, bool)
    cap, load = np.empty(len(edges)), np.empty(len(edges))
    f = scene.facing
    with geoslope.progress_bar(len(edges), "graph-path weights", "edge") as bar:
        for m in range(len(edges)):
            # a step back toward the crest side is weighed as its mirror image: a polyline
            # slides toward the facing side
            p, half = points[m], 0.5 * np.array([f * abs(steps[m, 0]), steps[m, 1]])
            piece = np.array([p - half, p + half])  # crest side first: the travel's order
            surface = geoslope.PolylineSurface(piece[np.argsort(piece[:, 0])], scene.facing)
            sequence = geoslope.EdgeSequence(
                vertices=[0, 0], edges=[edges[m]], contacts=[contacts[m]],
                mass_particle=[mass[m]], in_mass=no_mass, crossings=piece)
            try:
                w = model.weights(state, sequence, surface, scene)
                cap[m], load[m] = capacity(w)[0], w.e1[0]
            except Exception as exc:
                raise ValueError(f"surfaces: graph-path: weight model {model.name!r} failed "
                                 f"on the probe of contact {contacts[m]}: "
                                 f"{type(exc).__name__}: {exc}") from exc
            bar.update()
    bad = ~(np.isfinite(cap) & np.isfinite(load))
    if bad.any():
        raise ValueError(f"surfaces: graph-path: weight model {model.name!r} gave non-finite "
                         f"weights on the probe of contact {contacts[np.argmax(bad)]}")
    return np.maximum(cap, 0.0), load


def lower_hull(points: np.ndarray) -> np.ndarray:
    """(H, 2) vertices of the lower convex hull of points (K, 2), x strictly increasing."""
    order = np.lexsort((points[:, 1], points[:, 0]))
    hull: list[np.ndarray] = []
    for q in points[order]:
        if hull and q[0] == hull[-1][0]:
            continue  # same x, higher y
        while len(hull) >= 2:
            (x1, y1), (x2, y2) = hull[-2], hull[-1]
            if (x2 - x1) * (q[1] - y1) - (y2 - y1) * (q[0] - x1) <= 0.0:
                hull.pop()
            else:
                break
        hull.append(q)
    return np.array(hull)


def turns(vertices: np.ndarray) -> np.ndarray:
    """(H-2,) change of direction (rad) at each inner vertex of a polyline (H, 2)."""
    seg = np.diff(vertices, axis=0)
    return np.diff(np.arctan2(seg[:, 1], seg[:, 0]))


def cut_corners(vertices: np.ndarray, max_turn: float, rounds: int = 60) -> np.ndarray:
    """The polyline (H, 2) with every inner vertex turning by more than `max_turn` (rad)
    replaced by the two points a quarter of the way to its neighbours (Chaikin), until
    none does; convexity and x order are kept."""
    v = np.asarray(vertices, float)
    for _ in range(rounds):
        bad = np.flatnonzero(np.abs(turns(v)) > max_turn) + 1
        if not len(bad):
            break
        pieces = []
        last = 0
        for k in bad:
            pieces += [v[last:k], [v[k] + 0.25 * (v[k - 1] - v[k]),
                                   v[k] + 0.25 * (v[k + 1] - v[k])]]
            last = k + 1
        v = np.vstack([*pieces, v[last:]])
    return v


def convex_fit(points: np.ndarray, knots: int = 48) -> np.ndarray:
    """(H, 2) vertices, x strictly increasing, of the convex piecewise-linear y(x) closest
    to the points (K, 2) in least squares, with up to `knots` inner knots evenly spaced
    in x (collinear vertices dropped)."""
    from scipy.optimize import lsq_linear

    x, y = points[:, 0], points[:, 1]
    lo, hi = float(x.min()), float(x.max())
    if len(np.unique(x)) < 3 or hi <= lo:
        return lower_hull(points)
    inner = np.linspace(lo, hi, min(knots, len(x) - 2) + 2)[1:-1]

    def basis(at: np.ndarray) -> np.ndarray:
        # y = a + b (x - lo) + sum_m d_m max(x - t_m, 0), d_m >= 0: convex
        return np.column_stack([np.ones_like(at), at - lo,
                                np.maximum(at[:, None] - inner[None, :], 0.0)])

    bounds = (np.r_[-np.inf, -np.inf, np.zeros(len(inner))], np.inf)
    coef = lsq_linear(basis(x), y, bounds=bounds).x
    vx = np.r_[lo, inner, hi]
    v = np.stack([vx, basis(vx) @ coef], axis=1)
    keep = np.r_[True, np.abs(turns(v)) > 1e-4, True]
    return v[keep]


def admissible_polyline(vertices: np.ndarray, scene: geoslope.Scene, max_turn: float,
                        rise: float) -> np.ndarray:
    """(H, 2) vertices, x increasing, of the admissible surface from a convex polyline
    (`lower_hull` or `convex_fit` of a dual path's crossed contact points): corners cut to
    `max_turn` (rad), and one piece beyond each end rising `rise` (m) above the ground."""
    v = cut_corners(vertices, max_turn)
    x0 = max(v[0, 0] - rise, scene.xmin)
    x1 = min(v[-1, 0] + rise, scene.xmax)
    ends = [[[x0, float(scene.ground_y(x0)) + rise]], v, [[x1, float(scene.ground_y(x1)) + rise]]]
    v = np.vstack(ends)
    return v[np.r_[True, np.diff(v[:, 0]) > 0]]
