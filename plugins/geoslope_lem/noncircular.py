"""Critical noncircular surface of one slice method: a polyline search seeded from a circle.

The surface is a polyline of ``vertices`` points in the canonical frame of `geometry` (the
mass slides toward -x; toe at small x, crest at large x), x strictly increasing, both ends on
the ground (with a tension crack, the crest end the crack's depth below it, where the
kernels end the mass). It is *admissible* when

- every interior vertex lies below the ground and above the base, and no segment rises
  above the ground between them (checked at every ground vertex it spans: one sliding mass);
- the base inclination α = atan(dy/dx) falls by at most ``kink_limit`` degrees from one
  segment to the next, read from the toe to the crest (0: concave up; a fall is ground
  jutting up into the mass, where a free search finds false minima, xslope's
  ``MAX_KINK_BACK`` argument);
- no segment is steeper than ``max_inclination`` degrees (abs(α)).

Inadmissible polylines, and those the method flags with a bit of ``reject``, score +inf.

The optimiser is a pattern search on the vertices (docs/lem-verification.md, "Noncircular
search", for why not differential evolution): each round moves every vertex by ± ``step``
— an end along the ground (arc length), an interior vertex along the path's normal and along
its tangent, a segment between interior vertices along its normal — solves all the moves in
one bulk call (`methods.Solver.run`), keeps the best one if it lowers the FS, else halves the
step; below ``tolerance`` m it restarts from the first step, until a restart gains less than
1e-4 of the FS (or ``max_rounds``). The start is the seed circle sampled at equal angles
between its ground crossings (`seed_polyline`); the first step is 0.1 H.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import geoslope
from geoslope_lem.flags import DEFAULT_REJECT, reject_mask
from geoslope_lem.geometry import PackedScene, pack_scene
from geoslope_lem.kernels import crack_depth_at, surface_ends


@dataclass(frozen=True)
class NoncircularSearch:
    """Options of `noncircular_search` (lengths in m, angles in degrees; ``step`` None: 0.1 H)."""

    vertices: int = 7
    kink_limit: float = 0.0
    max_inclination: float = 65.0
    step: float | None = None
    tolerance: float = 1e-3
    max_rounds: int = 2000

    def __post_init__(self) -> None:
        if self.vertices < 3:
            raise ValueError(f"noncircular_vertices: expected >= 3, got {self.vertices}")
        if not 0 <= self.kink_limit < 90:
            raise ValueError(f"kink_limit: expected 0 <= degrees < 90, got {self.kink_limit}")
        if not 0 < self.max_inclination < 90:
            raise ValueError("max_inclination: expected 0 < degrees < 90, got "
                             f"{self.max_inclination}")


@dataclass
class NoncircularResult:
    """fs: the critical FS (NaN if no admissible polyline); critical: its polyline (scene
    frame); seed_fs: FS of the start (the circle as a polyline); n_evaluated: polylines
    solved; rounds: pattern-search rounds; history (k, 2): polylines solved and FS after each
    round that lowered the FS."""

    fs: float
    critical: geoslope.PolylineSurface | None
    seed_fs: float
    n_evaluated: int
    rounds: int
    history: np.ndarray


def _ground_arc(packed: PackedScene) -> np.ndarray:
    """(P,) arc length along the ground at its vertices (canonical frame)."""
    return np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(packed.gx), np.diff(packed.gy)))])


def admissible(v: np.ndarray, packed: PackedScene, options: NoncircularSearch) -> np.ndarray:
    """(S,) bool for canonical polylines ``v`` (S, n, 2): the rules of the module docstring."""
    x, y = v[..., 0], v[..., 1]
    span = x[:, -1] - x[:, 0]
    dx, dy = np.diff(x, axis=1), np.diff(y, axis=1)
    ok = np.all(dx > 1e-4 * span[:, None], axis=1) & (span > 0)
    gi = np.interp(x[:, 1:-1], packed.gx, packed.gy)
    ok &= np.all((y[:, 1:-1] < gi - 1e-6) & (y[:, 1:-1] > packed.base), axis=1)
    # the surface at every ground vertex it spans lies below the ground: with the interior
    # vertices below it, the whole polyline is (both are piecewise linear)
    ys = np.array([np.interp(packed.gx, xr, yr) for xr, yr in zip(x, y, strict=True)])
    inside = (x[:, :1] < packed.gx[None, :]) & (packed.gx[None, :] < x[:, -1:])
    ok &= np.all(~inside | (ys < packed.gy[None, :] - 1e-6), axis=1)
    alpha = np.degrees(np.arctan2(dy, dx))
    ok &= np.all(np.abs(alpha) <= options.max_inclination, axis=1)
    ok &= np.all(alpha[:, :-1] - alpha[:, 1:] <= options.kink_limit + 1e-9, axis=1)
    return ok


def seed_polyline(circle: geoslope.CircularSurface, packed: PackedScene, n: int
                  ) -> np.ndarray | None:
    """(n, 2) canonical polyline through a circle's ends at equal angles: its toe-side
    ground crossing and its crest-side crossing of the ground, or, with a tension crack, of
    the line the crack's depth below it (where the kernels end the mass)."""
    cx = -circle.center[0] if packed.mirror else circle.center[0]
    par = np.array([cx, circle.center[1], circle.radius])
    xa, xb = surface_ends(0, par, 3, packed.gx, packed.gy, packed.gx.size, packed.base,
                          packed.crack)
    if not np.isfinite(xa):
        return None
    r = circle.radius
    ta, tb = (np.arcsin(np.clip((x - cx) / r, -1, 1)) for x in (xa, xb))
    t = np.linspace(ta, tb, n)
    v = np.column_stack([cx + r * np.sin(t), circle.center[1] - r * np.cos(t)])
    v[[0, -1], 0] = xa, xb
    crack = (crack_depth_at(0, par, 3, packed.gx, packed.gy, packed.gx.size, packed.crack, xb)
             if packed.crack > 0 else 0.0)
    v[[0, -1], 1] = np.interp([xa, xb], packed.gx, packed.gy) - np.array([0.0, crack])
    return v


def _moves(v: np.ndarray, step: float, packed: PackedScene, arc: np.ndarray) -> np.ndarray:
    """(M, n, 2) moves of polyline v (n, 2) by ± step: each end along the ground (the crest
    end along the line a tension crack's depth below it), each interior vertex along the
    normal and the tangent of the path there, each segment between interior vertices along
    its normal."""
    out = []
    for k, depth in ((0, 0.0), (len(v) - 1, packed.crack)):
        s = np.interp(v[k, 0], packed.gx, arc)
        for d in (-step, step):
            w = v.copy()
            w[k] = np.interp(s + d, arc, packed.gx), np.interp(s + d, arc, packed.gy) - depth
            out.append(w)
    for k in range(1, len(v) - 1):
        t = v[k + 1] - v[k - 1]
        t /= np.hypot(*t)
        for e in (np.array([-t[1], t[0]]), t):
            for d in (-step, step):
                w = v.copy()
                w[k] += d * e
                out.append(w)
    for k in range(1, len(v) - 2):  # a segment between interior vertices, along its normal
        t = v[k + 1] - v[k]
        e = np.array([-t[1], t[0]]) / np.hypot(*t)
        for d in (-step, step):
            w = v.copy()
            w[k:k + 2] += d * e
            out.append(w)
    return np.array(out)


def noncircular_search(scene: geoslope.Scene, solver, seed: geoslope.CircularSurface,
                       options: NoncircularSearch | None = None,
                       reject=DEFAULT_REJECT) -> NoncircularResult:
    """Critical polyline of ``solver``'s method (a `methods.Solver`), from the circle ``seed``.

    FS of admissible polylines without a rejected flag is minimised by the pattern search of
    the module docstring; the polyline returned is in the scene's frame (``scene.facing``).
    """
    options = options or NoncircularSearch()
    mask = reject_mask(reject)
    packed = pack_scene(scene)
    arc = _ground_arc(packed)
    n_eval = 0

    def run(v: np.ndarray) -> np.ndarray:
        nonlocal n_eval
        fs = np.full(len(v), np.inf)
        ok = admissible(v, packed, options)
        if ok.any():
            s = int(ok.sum())
            fk, flags, _ = solver.run(packed, np.ones(s, np.int64),
                                      np.ascontiguousarray(v[ok].reshape(s, -1)),
                                      np.full(s, 2 * v.shape[1], np.int64), mask)
            fs[ok] = np.where((flags & mask) | ~np.isfinite(fk), np.inf, fk)
            n_eval += s
        return fs

    v = seed_polyline(seed, packed, options.vertices)
    if v is None:
        return NoncircularResult(np.nan, None, np.nan, 0, 0, np.zeros((0, 2)))
    f = float(run(v[None])[0])
    seed_fs = f
    step = options.step or 0.1 * max(scene.height, 1e-3)
    rounds = 0
    history = []
    step0 = step
    f_restart = np.inf
    while rounds < options.max_rounds:
        if step <= options.tolerance:
            if not f < f_restart - 1e-4 * f:  # a restart that gains nothing: done
                break
            f_restart, step = f, step0
        rounds += 1
        trials = _moves(v, step, packed, arc)
        ft = run(trials)
        k = int(np.argmin(ft))
        if ft[k] < f:
            v, f = trials[k], float(ft[k])
            history.append((n_eval, f))
        else:
            step *= 0.5
    history = np.array(history, float).reshape(-1, 2)
    if not np.isfinite(f):
        return NoncircularResult(np.nan, None, np.nan, n_eval, rounds, history)
    if packed.mirror:
        v = v[::-1] * np.array([-1.0, 1.0])
    return NoncircularResult(f, geoslope.PolylineSurface(v, scene.facing),
                             seed_fs if np.isfinite(seed_fs) else np.nan, n_eval, rounds,
                             history)
