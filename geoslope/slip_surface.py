"""Trial slip surfaces: circles and polylines, with the sliding frame at any point.

Frame at a point p (docs/method.md §3):

- S′, unit tangent pointing in the sliding direction (toward the slope's facing side);
- N′, unit normal pointing out of the sliding mass (into the bed);
- arm, the lever arm DIS = |p − O| for a circle (moments about the centre O),
  1 for a polyline (forces instead of moments).

For a circle the frame is taken at p itself (radial direction of p), so that
``-sum((Fc · S′) * arm)`` is exactly the moment of the contact forces Fc about O.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from geoslope.state import distance_to_segments

__all__ = ["SlipSurface", "CircularSurface", "PolylineSurface", "surface_from_params"]


def _rot_out(s: np.ndarray, facing: int) -> np.ndarray:
    """N′ from S′: turned +90° for a slope facing -x, -90° for +x."""
    if facing == -1:
        return np.stack([-s[:, 1], s[:, 0]], axis=1)
    return np.stack([s[:, 1], -s[:, 0]], axis=1)


class SlipSurface:
    """A trial slip surface. Subclasses define the geometry."""

    kind: str = ""
    facing: int = -1

    @property
    def params(self) -> np.ndarray:
        """Flat parameters as stored in results (circle: cx, cy, r; polyline: x0, y0, x1, ...)."""
        raise NotImplementedError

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

        None when the surface does not enter and leave the ground inside the domain
        or dips below the base.
        """
        pts = self.sample(2000)
        inside = (pts[:, 0] >= scene.xmin) & (pts[:, 0] <= scene.xmax)
        below = inside & (pts[:, 1] < scene.ground_y(pts[:, 0]))
        if not below.any():
            return None
        idx = np.flatnonzero(below)
        if np.any(np.diff(idx) > 1):
            return None  # leaves and re-enters the ground: not one mass
        a, b = idx[0], idx[-1]
        if a == 0 or b == len(pts) - 1 or not (inside[a - 1] and inside[b + 1]):
            return None  # reaches the domain edge under ground
        if np.min(pts[a:b + 1, 1]) < scene.base:
            return None
        ends = np.array([pts[a], pts[b]])
        ends[:, 1] = scene.ground_y(ends[:, 0])
        # crest side first: the crest lies opposite to the facing direction
        order = np.argsort(ends[:, 0] * scene.facing)
        return ends[order]


@dataclass
class CircularSurface(SlipSurface):
    """A circular arc; the sliding mass is inside the circle and below the ground."""

    center: tuple[float, float]
    radius: float
    facing: int = -1
    kind = "circle"

    def __post_init__(self) -> None:
        self.center = (float(self.center[0]), float(self.center[1]))
        self.radius = float(self.radius)
        if self.radius <= 0:
            raise ValueError(f"circle radius must be > 0, got {self.radius}")

    @property
    def params(self) -> np.ndarray:
        return np.array([self.center[0], self.center[1], self.radius])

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
        if len(self.vertices) < 2 or np.any(np.diff(self.vertices[:, 0]) <= 0):
            raise ValueError("polyline vertices: expected >= 2 points with x strictly increasing")

    @property
    def params(self) -> np.ndarray:
        return self.vertices.ravel().copy()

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


def surface_from_params(kind: str, params: np.ndarray, facing: int = -1) -> SlipSurface:
    """Rebuild a surface from the (kind, params) stored in a results file."""
    params = np.asarray(params, float)
    if kind == "circle":
        return CircularSurface((params[0], params[1]), params[2], facing)
    if kind == "polyline":
        return PolylineSurface(params.reshape(-1, 2), facing)
    raise ValueError(f"unknown surface kind {kind!r}; expected 'circle' or 'polyline'")
