"""Trial slip surfaces: an open set of kinds (circles, polylines, any a plugin defines),
with the sliding frame at any point.

A subclass of `SlipSurface` that sets ``kind`` registers itself under that name
(`surface_kinds`); results files store a surface as ``(kind, params)`` and
`geoslope.roles.registry.surface_from_params` rebuilds it through the class's
`SlipSurface.from_params`
(docs/plugin-authoring.md, "Surface kinds").

Frame at a point p (docs/method.md §3):

- S′, unit tangent pointing in the sliding direction (toward the slope's facing side);
- N′, unit normal pointing out of the sliding mass (into the bed);
- arm, the lever arm DIS = |p − O| for a circle (moments about the centre O),
  1 for a polyline (forces instead of moments).

For a circle the frame is taken at p itself (radial direction of p), so that
``-sum((Fc · S′) * arm)`` is exactly the moment of the contact forces Fc about O.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from importlib.metadata import packages_distributions
from typing import ClassVar

import numpy as np

from geoslope.model.state import distance_to_segments

__all__ = ["SlipSurface", "CircularSurface", "PolylineSurface", "SurfaceKindError",
           "surface_kinds", "kind_label", "package_of"]

_KINDS: dict[str, type[SlipSurface]] = {}


def _rot_out(s: np.ndarray, facing: int) -> np.ndarray:
    """N′ from S′: turned +90° for a slope facing -x, -90° for +x."""
    if facing == -1:
        return np.stack([-s[:, 1], s[:, 0]], axis=1)
    return np.stack([s[:, 1], -s[:, 0]], axis=1)


class SurfaceKindError(ValueError):
    """A surface kind's `SlipSurface.signed_distance` or `SlipSurface.frame` returned what
    the core cannot use; the message names the kind, its class, module and package."""


@functools.cache
def package_of(module: str) -> str:
    """The installed distribution(s) providing top-level module of `module` (else its name)."""
    top = module.split(".")[0]
    return ", ".join(packages_distributions().get(top, [top]))


def kind_label(cls: type) -> str:
    """How errors name the plugin code behind a surface kind: kind, class, module, package."""
    return (f"surface kind {cls.kind!r} (class {cls.__qualname__}, module {cls.__module__}, "
            f"package {package_of(cls.__module__)})")


def _finite_rows(p: np.ndarray) -> np.ndarray:
    return np.isfinite(p).all(axis=1)


def _check_array(cls: type, call: str, what: str, value, shape: tuple, p: np.ndarray) -> None:
    """Refuse `value` (one output of `call`) unless it has `shape` and is finite at every
    finite point of `p` (K, 2): a NaN point (the graph's outside vertex) may give NaN."""
    value = np.asarray(value)
    if value.shape != shape:
        raise SurfaceKindError(f"{kind_label(cls)}: {call} returned {what} of shape "
                               f"{value.shape} for {len(p)} points, expected {shape}")
    if not len(p):
        return
    bad = ~np.isfinite(value.reshape(len(p), -1)).all(axis=1) & _finite_rows(p)
    if bad.any():
        k = int(np.argmax(bad))
        raise SurfaceKindError(f"{kind_label(cls)}: {call} returned {int(bad.sum())} "
                               f"non-finite {what} value(s) at finite points (first at "
                               f"({p[k, 0]:.6g}, {p[k, 1]:.6g}) m)")


def _checked_distance(method):
    """`signed_distance` refusing a result that is not (K,) or not finite (`_check_array`)."""
    @functools.wraps(method)
    def signed_distance(self, p):
        out = method(self, p)
        q = np.atleast_2d(np.asarray(p, float))
        _check_array(type(self), "signed_distance()", "distance", out, (len(q),), q)
        return out

    return signed_distance


def _checked_frame(method):
    """`frame` refusing S′, N′ not (K, 2) or arm not (K,), or non-finite (`_check_array`)."""
    @functools.wraps(method)
    def frame(self, p):
        out = method(self, p)
        q = np.atleast_2d(np.asarray(p, float))
        if not (isinstance(out, tuple | list) and len(out) == 3):
            raise SurfaceKindError(f"{kind_label(type(self))}: frame() returned "
                                   f"{type(out).__name__}, expected (S′, N′, arm)")
        for what, value, shape in zip(("S′", "N′", "arm"), out,
                                      ((len(q), 2), (len(q), 2), (len(q),)), strict=True):
            _check_array(type(self), "frame()", what, value, shape, q)
        return out

    return frame


class SlipSurface:
    """A trial slip surface. Subclasses define the geometry.

    A subclass that sets ``kind`` (a name not yet taken) is registered under it, and
    must define `from_params`, `params`, `signed_distance`, `frame`, `sample` and
    `arc_position`; `pivot`, `param_names` and `describe` are optional. What the
    `signed_distance` and `frame` of a subclass defined outside this module return is
    checked on every call (shapes, finite values at finite points): a `SurfaceKindError`
    names the kind's class and package.
    """

    kind: ClassVar[str] = ""
    facing: int = -1
    param_names: ClassVar[tuple[str, ...] | None] = None
    """Names of the `params`, when there is a fixed number of them (table columns)."""

    def __init_subclass__(cls, **kwargs) -> None:
        super().__init_subclass__(**kwargs)
        for name, checked in (("signed_distance", _checked_distance),
                              ("frame", _checked_frame)):
            method = cls.__dict__.get(name)
            # the kinds of this module are trusted (tests/core): no per-call cost for them
            if callable(method) and cls.__module__ != __name__:
                setattr(cls, name, checked(method))
        kind = cls.__dict__.get("kind")
        if not kind:
            return  # an abstract intermediate class, or a subclass of a registered kind
        if not isinstance(kind, str):
            raise TypeError(f"{cls.__qualname__}.kind: expected a str, got {kind!r}")
        if cls.from_params.__func__ is SlipSurface.from_params.__func__:
            raise TypeError(f"surface kind {kind!r} ({cls.__qualname__}) does not define "
                            "from_params(params, facing)")
        old = _KINDS.get(kind)
        if old is not None and (old.__module__, old.__qualname__) != (cls.__module__,
                                                                      cls.__qualname__):
            raise TypeError(f"surface kind {kind!r} of {cls.__module__}.{cls.__qualname__} "
                            f"is already registered by {old.__module__}.{old.__qualname__}")
        _KINDS[kind] = cls

    @classmethod
    def from_params(cls, params: np.ndarray, facing: int = -1) -> SlipSurface:
        """The surface of these flat `params` (as `params` returns them) facing ±x."""
        raise NotImplementedError

    @property
    def params(self) -> np.ndarray:
        """Flat parameters as stored in results (circle: cx, cy, r; polyline: x0, y0, x1, ...)."""
        raise NotImplementedError

    @property
    def pivot(self) -> tuple[float, float] | None:
        """The point the sliding mass rotates about (m), None if it does not (polylines)."""
        return None

    def describe(self) -> str:
        """One short line for summaries: the kind and its parameters (m)."""
        return f"{self.kind} {np.round(self.params, 3)}"

    def signed_distance(self, p: np.ndarray) -> np.ndarray:
        """(K,) distance of points (K, 2) from the surface (m); < 0 on the sliding-mass side."""
        raise NotImplementedError

    def frame(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """S′ (K, 2), N′ (K, 2) and arm (K,) at points p (K, 2)."""
        raise NotImplementedError

    def sample(self, n: int = 200) -> np.ndarray:
        """(n, 2) points along the surface, for plots and ground intersection."""
        raise NotImplementedError

    def arc_position(self, p: np.ndarray) -> np.ndarray:
        """(K,) arc-length coordinate (m) of the points' projections (K, 2) on the surface.

        Increases along the surface from the -x end to the +x end; only differences
        are meaningful (the origin is the subclass's choice).
        """
        raise NotImplementedError

    def ground_crossings(self, scene) -> np.ndarray | None:
        """Entry and exit points on the ground surface, (2, 2) [crest side, toe side], or None.

        The sliding mass is the crest-side run of the surface below the ground: where the
        surface leaves the ground and re-enters it toe-side (a circle grazing the toe), the
        sliver beyond is not part of it, as in limit equilibrium. The ground's vertices are
        tested exactly, so a gap narrower than the sampling (at the toe corner) still
        counts. None when that run reaches the domain's edge or dips below the base.
        Kept with the surface for the same `params` and ground (the generators' `cuts`
        check finds them first; the sequences and weights ask again).
        """
        try:
            key = (self.params.tobytes(), self.facing, scene.ground.tobytes(), scene.base,
                   scene.facing)
        except NotImplementedError:  # an unregistered kind without params: not kept
            return self._ground_crossings(scene)
        kept = self.__dict__.get("_kept_crossings")
        if kept is None or kept[0] != key:
            kept = self.__dict__["_kept_crossings"] = (key, self._ground_crossings(scene))
        return None if kept[1] is None else kept[1].copy()

    def _ground_crossings(self, scene) -> np.ndarray | None:
        pts, under = _with_ground_vertices(self, self.sample(2000), scene)
        inside = (pts[:, 0] >= scene.xmin) & (pts[:, 0] <= scene.xmax)
        below = inside & under
        if not below.any():
            return None
        idx = np.flatnonzero(below)
        runs = np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1)
        # crest side: the crest lies opposite to the facing direction
        run = max(runs, key=lambda r: -scene.facing * pts[r[0], 0])
        a, b = run[0], run[-1]
        if a == 0 or b == len(pts) - 1 or not (inside[a - 1] and inside[b + 1]):
            return None  # reaches the domain edge under ground
        if np.min(pts[a:b + 1, 1]) < scene.base:
            return None
        # where the surface meets the ground between the last sample outside and the first
        # inside: a vertical projection of the inside sample would jump up a steep face
        ends = np.array([_meet_ground(pts[a - 1], pts[a], scene),
                         _meet_ground(pts[b + 1], pts[b], scene)])
        order = np.argsort(ends[:, 0] * scene.facing)
        return ends[order]

    def layer_lengths(self, scene, n: int = 2000) -> np.ndarray:
        """(L,) length (m) of the surface below the ground that runs in each of the scene's
        L layers (top to bottom), from `n` samples along it: each piece between two samples
        below the ground counts for the layer of its midpoint (`Scene.layer_index`)."""
        p = self.sample(n)
        under = scene.below_ground(p)
        use = under[1:] & under[:-1]
        piece = np.linalg.norm(np.diff(p, axis=0), axis=1)[use]
        layer = scene.layer_index(0.5 * (p[1:] + p[:-1])[use])
        return np.bincount(layer, weights=piece, minlength=len(scene.layers))

    def cuts(self, scene) -> bool:
        """The surface enters and leaves the ground strictly inside the domain, above the
        base. A surface shallower than the scene's tension crack is kept: the crack cuts it
        where it is deepest (`crack_depth`), so a deeper crack never drops a surface.

        `ground_crossings` also returns a "crossing" where the surface is still under
        ground at the domain's side edge; such an end lies within one sampling step
        (of the 2000 samples it uses) of the edge and is refused.
        """
        ends = self.ground_crossings(scene)
        if ends is None:
            return False
        pts = self.sample(2000)
        tol = float(np.max(np.abs(np.diff(pts[:, 0])))) + 1e-9
        return bool(np.all((ends[:, 0] > scene.xmin + tol) & (ends[:, 0] < scene.xmax - tol)))

    def _under(self, scene) -> tuple[np.ndarray, np.ndarray] | None:
        """Samples (n, 2) of the surface between its ground crossings, crest side first, the
        crest-side crossing leading, and their depth below the ground (n,) m; None if it
        does not cut the ground."""
        ends = self.ground_crossings(scene)
        if ends is None:
            return None
        pts = self.sample(2000)
        lo, hi = np.sort(ends[:, 0])
        pts = pts[(pts[:, 0] > lo) & (pts[:, 0] < hi)]
        pts = pts[np.argsort(scene.facing * pts[:, 0], kind="stable")]  # crest side first
        pts = np.vstack([ends[:1], pts])
        return pts, scene.ground_y(pts[:, 0]) - pts[:, 1]

    def crack_depth(self, scene) -> float:
        """The depth (m) of the scene's tension crack on this surface: its
        ``tension_crack_depth``, or the surface's greatest depth below the ground where the
        surface is nowhere that deep (the crack then cuts it where it is deepest: the mass
        ends there, as in the slice methods; docs/validation.md, "Plausibility"). 0 without
        a crack or where the surface does not cut the ground."""
        under = None if scene.tension_crack_depth <= 0 else self._under(scene)
        if under is None or len(under[1]) < 2:
            return 0.0
        return float(min(scene.tension_crack_depth, under[1].max()))

    def crack_foot(self, scene) -> np.ndarray | None:
        """(2,) the foot of the scene's tension crack on this surface (m): going down the
        sliding mass from its crest-side ground crossing, the first point that lies
        `crack_depth` below the ground, where the limit-equilibrium mass ends (between two
        of 2000 samples, linearly). None without a crack, or where the surface does not cut
        the slope."""
        depth = self.crack_depth(scene)
        if depth <= 0:
            return None
        pts, below = self._under(scene)
        below = below - depth
        k = int(np.flatnonzero(below >= 0)[0])   # >= 1: the crossing itself lies on the ground
        t = below[k - 1] / (below[k - 1] - below[k])
        return pts[k - 1] + t * (pts[k] - pts[k - 1])


def _with_ground_vertices(surface: SlipSurface, pts: np.ndarray, scene
                          ) -> tuple[np.ndarray, np.ndarray]:
    """Samples (n, 2) of `surface`, x increasing, with a point inserted where a gap to the
    ground hides between two samples, and (m,) bool: the point is under the ground.

    A gap between surface and ground narrower than the sampling opens only at a ground
    vertex (between vertices the height of a circle or a polyline over the ground is
    convex or linear); at a vertex it is decided exactly, by the surface's signed
    distance: the surface passes over the vertex by more than 1e-9 m, as the slices do.
    Points are inserted only at such gaps, on the chord between samples or on the vertex
    where the chord lies below it. Samples whose x does not increase are returned as they
    are."""
    x, y = pts[:, 0], pts[:, 1]
    under = y < scene.ground_y(x)
    g = scene.ground[(scene.ground[:, 0] > x[0]) & (scene.ground[:, 0] < x[-1])]
    if not len(g) or np.any(np.diff(x) <= 0):
        return pts, under
    g = g[surface.signed_distance(g) > 1e-9]   # the vertex lies off the mass side
    at = np.searchsorted(x, g[:, 0])
    hidden = under[at - 1] & under[at]   # a gap the samples on both sides miss
    if not hidden.any():
        return pts, under
    g, at = g[hidden], at[hidden]
    point = np.column_stack([g[:, 0], np.maximum(np.interp(g[:, 0], x, y), g[:, 1])])
    return np.insert(pts, at, point, axis=0), np.insert(under, at, False)


def _meet_ground(outside: np.ndarray, inside: np.ndarray, scene) -> np.ndarray:
    """(2,) point (m) where the segment from `outside` (above the ground) to `inside`
    (below it) meets the ground polyline. Height above the ground is linear along the
    segment between the ground's vertices, so the root is exact on its interval."""
    step = inside - outside
    gx = scene.ground[:, 0]
    lo, hi = sorted((outside[0], inside[0]))
    between = gx[(gx > lo) & (gx < hi)]  # almost always none: then one linear root
    t = np.array([0.0, 1.0]) if not len(between) else np.unique(
        np.r_[0.0, (between - outside[0]) / step[0], 1.0])
    q = outside + t[:, None] * step
    above = q[:, 1] - scene.ground_y(q[:, 0])
    k = max(int(np.argmax(above < 0)), 1)
    root = t[k - 1] + (t[k] - t[k - 1]) * above[k - 1] / (above[k - 1] - above[k])
    x = outside[0] + root * step[0]
    return np.array([x, float(scene.ground_y(x))])


@dataclass
class CircularSurface(SlipSurface):
    """A circular arc; the sliding mass is inside the circle and below the ground."""

    center: tuple[float, float]
    radius: float
    facing: int = -1
    kind = "circle"
    param_names = ("center_x", "center_y", "radius")

    def __post_init__(self) -> None:
        self.center = (float(self.center[0]), float(self.center[1]))
        self.radius = float(self.radius)
        if not (self.radius > 0 and np.isfinite([*self.center, self.radius]).all()):
            raise ValueError(f"circle: expected a finite centre and a finite radius > 0, got "
                             f"centre {self.center}, radius {self.radius}")

    @classmethod
    def from_params(cls, params: np.ndarray, facing: int = -1) -> CircularSurface:
        params = np.asarray(params, float)
        if params.shape != (3,):
            raise ValueError(f"circle params: expected (cx, cy, r), got {params.shape[0]} "
                             "numbers")
        return cls((params[0], params[1]), params[2], facing)

    @property
    def params(self) -> np.ndarray:
        return np.array([self.center[0], self.center[1], self.radius])

    @property
    def pivot(self) -> tuple[float, float]:
        return self.center

    def signed_distance(self, p: np.ndarray) -> np.ndarray:
        p = np.atleast_2d(p)
        return np.hypot(p[:, 0] - self.center[0], p[:, 1] - self.center[1]) - self.radius

    def frame(self, p: np.ndarray):
        p = np.atleast_2d(p)
        d = p - np.asarray(self.center)
        arm = np.hypot(d[:, 0], d[:, 1])
        n_out = d / arm[:, None]
        # S′ is N′ turned back by the facing rotation: facing -x -> clockwise motion
        if self.facing == -1:
            s = np.stack([n_out[:, 1], -n_out[:, 0]], axis=1)
        else:
            s = np.stack([-n_out[:, 1], n_out[:, 0]], axis=1)
        return s, n_out, arm

    def arc_position(self, p: np.ndarray) -> np.ndarray:
        # angle from the lowest point of the circle: continuous everywhere a slip arc goes
        d = np.atleast_2d(p) - np.asarray(self.center)
        return self.radius * np.arctan2(d[:, 0], -d[:, 1])

    def sample(self, n: int = 200) -> np.ndarray:
        # lower half-circle sweep from -x to +x (angles pi..2pi), where slopes are cut
        t = np.linspace(np.pi, 2 * np.pi, n)
        return np.stack([self.center[0] + self.radius * np.cos(t),
                         self.center[1] + self.radius * np.sin(t)], axis=1)


@dataclass
class PolylineSurface(SlipSurface):
    """A polyline with x strictly increasing; the sliding mass is above it and below the ground."""

    vertices: np.ndarray
    facing: int = -1
    kind = "polyline"

    def __post_init__(self) -> None:
        self.vertices = np.asarray(self.vertices, np.float64).reshape(-1, 2)
        if (len(self.vertices) < 2 or not np.isfinite(self.vertices).all()
                or np.any(np.diff(self.vertices[:, 0]) <= 0)):
            raise ValueError("polyline vertices: expected >= 2 finite points with x strictly "
                             "increasing")

    @classmethod
    def from_params(cls, params: np.ndarray, facing: int = -1) -> PolylineSurface:
        params = np.asarray(params, float)
        if params.size % 2:
            raise ValueError(f"polyline params: expected x0, y0, x1, y1, ..., got an odd "
                             f"count {params.size}")
        return cls(params.reshape(-1, 2), facing)

    @property
    def params(self) -> np.ndarray:
        return self.vertices.ravel().copy()

    def describe(self) -> str:
        p = self.vertices
        return (f"{self.kind}, {len(p)} vertices, ({p[0, 0]:.2f}, {p[0, 1]:.2f}) to "
                f"({p[-1, 0]:.2f}, {p[-1, 1]:.2f})")

    def _nearest_segment(self, p: np.ndarray):
        segments = np.stack([self.vertices[:-1], self.vertices[1:]], axis=1)
        dist = distance_to_segments(p, segments)
        k = np.argmin(dist, axis=1)
        return k, dist[np.arange(len(p)), k]

    def signed_distance(self, p: np.ndarray) -> np.ndarray:
        p = np.atleast_2d(p)
        _, dist = self._nearest_segment(p)
        y_s = np.interp(p[:, 0], self.vertices[:, 0], self.vertices[:, 1])
        return np.where(p[:, 1] >= y_s, -dist, dist)

    def frame(self, p: np.ndarray):
        p = np.atleast_2d(p)
        k, _ = self._nearest_segment(p)
        seg = self.vertices[k + 1] - self.vertices[k]
        s = seg / np.hypot(seg[:, 0], seg[:, 1])[:, None]
        s = s * (1.0 if self.facing == 1 else -1.0)
        return s, _rot_out(s, self.facing), np.ones(len(p))

    def arc_position(self, p: np.ndarray) -> np.ndarray:
        p = np.atleast_2d(p)
        k, _ = self._nearest_segment(p)
        seg = np.diff(self.vertices, axis=0)
        length = np.hypot(seg[:, 0], seg[:, 1])
        t = np.einsum("ij,ij->i", p - self.vertices[k], seg[k]) / length[k] ** 2
        return np.r_[0.0, np.cumsum(length)][k] + np.clip(t, 0.0, 1.0) * length[k]

    def sample(self, n: int = 200) -> np.ndarray:
        x = np.linspace(self.vertices[0, 0], self.vertices[-1, 0], n)
        x = np.unique(np.r_[x, self.vertices[:, 0]])
        return np.stack([x, np.interp(x, self.vertices[:, 0], self.vertices[:, 1])], axis=1)


def surface_kinds() -> dict[str, type[SlipSurface]]:
    """The registered surface kinds: kind name -> `SlipSurface` subclass."""
    return dict(_KINDS)
