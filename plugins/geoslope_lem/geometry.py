"""Scenes and surfaces packed into flat arrays for the kernels, in the canonical frame.

The kernels assume the mass slides toward -x. A scene facing +x is mirrored (x -> -x, point
order reversed); surfaces are mirrored with it, so results need no mapping back except the
critical circle's centre (`unmirror_circle`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

import geoslope


@dataclass(frozen=True)
class PackedScene:
    """Kernel arguments describing the scene (canonical frame, SI units).

    gx, gy (P,) ground; tx, ty (K, Q) layer tops padded to Q points, tn (K,) their counts;
    gamma, coh, tphi (K,) unit weight N/m³, cohesion Pa, tan φ; wx, wy (R,) water table
    (R = 1 dummy point and wn = 0 if none); gw γ_w N/m³; base m; crack depth m; crack_water
    the depth z_w of the water in the crack, m; mirror flag; depths (D,) m the crack depths
    every surface is scored at (`geoslope.Scene.crack_depths`), `crack` the deepest.
    """

    gx: np.ndarray
    gy: np.ndarray
    tx: np.ndarray
    ty: np.ndarray
    tn: np.ndarray
    gamma: np.ndarray
    coh: np.ndarray
    tphi: np.ndarray
    wx: np.ndarray
    wy: np.ndarray
    wn: int
    gw: float
    base: float
    crack: float
    crack_water: float
    mirror: bool
    depths: np.ndarray

    def at_depth(self, depth: float) -> PackedScene:
        """This scene with its crack `depth` (m) deep, its water at the same fraction."""
        water = self.crack_water * depth / self.crack if self.crack > 0 else 0.0
        return replace(self, crack=float(depth), crack_water=water, depths=np.array([depth]))

    def args(self) -> tuple:
        """Positional scene arguments of `kernels.solve_surface` (after the surface)."""
        return (self.gx, self.gy, self.gx.size, self.tx, self.ty, self.tn, self.tn.size,
                self.gamma, self.coh, self.tphi, self.wx, self.wy, self.wn, self.gw,
                self.base, self.crack, self.crack_water)


def _canonical(xy: np.ndarray, mirror: bool) -> np.ndarray:
    xy = np.asarray(xy, np.float64).reshape(-1, 2)
    if mirror:
        xy = xy[::-1] * np.array([-1.0, 1.0])
    return np.ascontiguousarray(xy)


def pack_scene(scene: geoslope.Scene, scale_strength: float = 1.0) -> PackedScene:
    """Pack a `geoslope.Scene`; strengths (c and tan φ) divided by ``scale_strength``."""
    if scene.tension_crack_depth < 0:
        raise ValueError("scene.tension_crack_depth: expected >= 0 m, "
                         f"got {scene.tension_crack_depth}")
    mirror = scene.facing == 1
    g = _canonical(scene.ground, mirror)
    tops = [_canonical(layer.top, mirror) for layer in scene.layers]
    for k, top in enumerate(tops):
        if len(top) < 2 or np.any(np.diff(top[:, 0]) <= 0):
            raise ValueError(f"scene.layers[{k}].top: expected >= 2 points with x strictly "
                             "increasing")
    q = max(len(g), *(len(t) for t in tops))
    tx = np.zeros((len(tops), q))
    ty = np.zeros((len(tops), q))
    for k, top in enumerate(tops):
        tx[k, :len(top)], ty[k, :len(top)] = top[:, 0], top[:, 1]
        tx[k, len(top):], ty[k, len(top):] = top[-1, 0], top[-1, 1]
    tx[0, :len(g)], ty[0, :len(g)] = g[:, 0], g[:, 1]  # the top layer's top is the ground
    tn = np.array([len(g)] + [len(t) for t in tops[1:]], np.int64)
    mats = [layer.material for layer in scene.layers]
    if scene.water_table is not None:
        w = _canonical(scene.water_table, mirror)
        if len(w) < 2 or np.any(np.diff(w[:, 0]) <= 0):
            raise ValueError("scene.water_table: expected >= 2 points with x strictly increasing")
        wx, wy, wn = w[:, 0].copy(), w[:, 1].copy(), len(w)
    else:
        wx, wy, wn = np.zeros(1), np.zeros(1), 0
    return PackedScene(
        gx=g[:, 0].copy(), gy=g[:, 1].copy(), tx=tx, ty=ty, tn=tn,
        gamma=np.array([m.unit_weight for m in mats], float),
        coh=np.array([m.cohesion for m in mats], float) / scale_strength,
        tphi=np.array([m.tan_phi for m in mats], float) / scale_strength,
        wx=wx, wy=wy, wn=wn, gw=float(scene.gamma_water), base=float(scene.base),
        crack=float(scene.tension_crack_depth), crack_water=scene.crack_water_depth,
        mirror=mirror, depths=scene.crack_depths())


def pack_surfaces(surfaces: list[geoslope.SlipSurface], mirror: bool
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """kind (S,) int (0 circle, 1 polyline), par (S, P) padded parameters, npar (S,) counts."""
    rows, kinds = [], []
    for i, s in enumerate(surfaces):
        if isinstance(s, geoslope.CircularSurface):
            cx, cy = s.center
            rows.append(np.array([-cx if mirror else cx, cy, s.radius]))
            kinds.append(0)
        elif isinstance(s, geoslope.PolylineSurface):
            rows.append(_canonical(s.vertices, mirror).ravel())
            kinds.append(1)
        else:
            raise ValueError(f"surfaces[{i}]: expected a CircularSurface or PolylineSurface, "
                             f"got {type(s).__name__}")
    p = max((len(r) for r in rows), default=3)
    par = np.zeros((len(rows), p))
    for i, r in enumerate(rows):
        par[i, :len(r)] = r
    return (np.array(kinds, np.int64), par, np.array([len(r) for r in rows], np.int64))


def circles_array(centres: np.ndarray, radii: np.ndarray) -> tuple:
    """Kernel surface arrays for canonical-frame circles: centres (S, 2), radii (S,)."""
    par = np.column_stack([centres, radii]).astype(np.float64)
    s = len(par)
    return np.zeros(s, np.int64), np.ascontiguousarray(par), np.full(s, 3, np.int64)


def unmirror_circle(cx: float, cy: float, r: float, scene: geoslope.Scene
                    ) -> geoslope.CircularSurface:
    """A canonical-frame circle as a `CircularSurface` in the scene's own frame."""
    return geoslope.CircularSurface((-cx if scene.facing == 1 else cx, cy), r, scene.facing)
