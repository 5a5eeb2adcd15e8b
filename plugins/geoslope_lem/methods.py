"""Python entry points: evaluate surfaces in bulk, slice tables, critical-circle search."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import geoslope
from geoslope_lem import kernels as K
from geoslope_lem.flags import DEFAULT_REJECT, F_FUNCTIONS, FLAGS, METHODS, reject_mask
from geoslope_lem.geometry import (
    PackedScene,
    circles_array,
    pack_scene,
    pack_surfaces,
    unmirror_circle,
)


@dataclass(frozen=True)
class Solver:
    """How to solve: method name, slices, tolerance, iteration cap, |λ| cap, f(x)."""

    method: str = "bishop"
    slices: int = 50
    tolerance: float = 1e-6
    max_iterations: int = 100
    lambda_max: float = 5.0
    f_function: str = "half-sine"

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ValueError(f"method: expected one of {sorted(METHODS)}, got {self.method!r}")
        if self.f_function not in F_FUNCTIONS:
            raise ValueError(f"f_function: expected one of {sorted(F_FUNCTIONS)}, "
                             f"got {self.f_function!r}")
        if self.slices < 3:
            raise ValueError(f"slices: expected >= 3, got {self.slices}")

    def run(self, packed: PackedScene, kind: np.ndarray, par: np.ndarray, npar: np.ndarray,
            mask: int = 0):
        """(fs, flags, lam) (S,) raw kernel output for packed surfaces (`scored`)."""
        return self.scored(packed, kind, par, npar, mask)[:3]

    def scored(self, packed: PackedScene, kind: np.ndarray, par: np.ndarray,
               npar: np.ndarray, mask: int = 0
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(fs, flags, lam, depth) (S,): each surface's least FS over the scene's crack
        depths (``packed.depths``; Baker 1981, docs/validation.md "Plausibility") among
        those without a flag bit of `mask` (the caller's rejected flags; all of them where
        every depth has one), with the flags and λ of that depth and the depth itself (m)."""
        if len(kind) == 0:
            return np.zeros(0), np.zeros(0, np.int64), np.zeros(0), np.zeros(0)
        runs = [K.solve_many(kind, par, npar, *packed.at_depth(z).args(), self.slices,
                             METHODS[self.method], F_FUNCTIONS[self.f_function],
                             self.tolerance, self.max_iterations, self.lambda_max)
                for z in packed.depths]
        fs, flags, lam = (np.array(a) for a in zip(*runs, strict=True))
        kept = np.where(flags & mask, np.nan, fs)
        k = np.where(np.isfinite(kept).any(axis=0), geoslope.Scene.least_depth(kept),
                     geoslope.Scene.least_depth(fs))
        pick = (k, np.arange(len(kind)))
        return fs[pick], flags[pick], lam[pick], packed.depths[k]


def evaluate_surfaces(scene: geoslope.Scene, surfaces: list[geoslope.SlipSurface],
                      solver: Solver | None = None, scale_strength: float = 1.0
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """FS of each surface by one method, in bulk (Numba, parallel over surfaces).

    Parameters
    ----------
    scene : the slope (layers, water table, tension crack).
    surfaces : S circles and/or polylines.
    solver : method and numerical options (default Bishop, 50 slices).
    scale_strength : divide every c and tan φ by this factor first.

    Returns
    -------
    fs (S,) raw FS (check flags: a value is given even where a warning bit is set, NaN where
    there is none), flags (S,) int bit masks (`FLAGS`), lam (S,) the interslice λ (0 for the
    methods that assume none).
    """
    solver = solver or Solver()
    packed = pack_scene(scene, scale_strength)
    return solver.run(packed, *pack_surfaces(surfaces, packed.mirror))


def slice_table(scene: geoslope.Scene, surface: geoslope.SlipSurface, slices: int = 50
                ) -> dict[str, np.ndarray]:
    """The slices of one surface, in the canonical frame (mass sliding toward -x).

    Keys: x (n+1,) boundaries; weight, alpha (rad), length (m), cohesion (Pa), tan_phi,
    pore_force (N/m), x_mid, y_base (n,); crack_thrust (N/m) and crack_thrust_y (m), the
    tension crack's water thrust on the crest-most slice and its height (floats). Empty
    arrays if the surface cuts no valid mass.
    """
    packed = pack_scene(scene)
    kind, par, npar = pack_surfaces([surface], packed.mirror)
    nb, xs, w, alpha, length, c, tp, u, xm, ym, pw, yq = K.build_slices(
        kind[0], par[0], npar[0], *packed.args(), slices)
    n = max(nb - 1, 0)
    return {"x": xs[:nb].copy(), "weight": w[:n].copy(), "alpha": alpha[:n].copy(),
            "length": length[:n].copy(), "cohesion": c[:n].copy(), "tan_phi": tp[:n].copy(),
            "pore_force": u[:n].copy(), "x_mid": xm[:n].copy(), "y_base": ym[:n].copy(),
            "crack_thrust": float(pw), "crack_thrust_y": float(yq)}


@dataclass(frozen=True)
class SearchGrid:
    """Critical-circle search: a grid of centres (nx × ny, each with n_radii radii plus the
    circle through the toe), then a pattern search in (cx, cy, bottom) from the ``n_starts`` best
    grid circles down to ``refine_tol`` m.
    ``x_range``/``y_range`` (m, scene frame) default to a box over the slope face."""

    nx: int = 15
    ny: int = 15
    n_radii: int = 15
    x_range: tuple[float, float] | None = None
    y_range: tuple[float, float] | None = None
    refine: bool = True
    refine_tol: float = 1e-3
    n_starts: int = 8


@dataclass
class SearchResult:
    """fs: critical FS (NaN if no admissible circle); critical: its circle (scene frame);
    grid_x (nx,), grid_y (ny,) centre coordinates (scene frame, ascending), grid_fs (ny, nx)
    the minimum admissible FS over the radii at each centre; n_evaluated circles in all;
    grid_flags: how many grid circles carry each flag (`FLAGS` names), n_grid of them."""

    fs: float
    critical: geoslope.CircularSurface | None
    grid_x: np.ndarray
    grid_y: np.ndarray
    grid_fs: np.ndarray
    n_evaluated: int
    grid_flags: dict[str, int]
    n_grid: int


def _compass(run, x, f, step, tol):
    """Pattern search from circle x = (cx, cy, r) with FS f over the 26 neighbours in
    (cx, cy, bottom = cy - r): move to the best while it improves, else halve the steps,
    until they are below tol. Returns (f, x, evaluations)."""
    grid = np.array(np.meshgrid([-1, 0, 1], [-1, 0, 1], [-1, 0, 1])).reshape(3, -1).T
    moves = grid[np.any(grid != 0, axis=1)].astype(float)
    n = 0
    while step.max() > tol:
        d = moves * step[None, :]
        trial = x[None, :] + np.column_stack([d[:, 0], d[:, 1], d[:, 1] - d[:, 2]])
        ft = run(trial[:, :2], trial[:, 2])
        n += len(trial)
        if np.isfinite(ft).any() and np.nanmin(ft) < f:
            k = int(np.nanargmin(ft))
            x, f = trial[k], ft[k]
        else:
            step *= 0.5
    return f, x, n


def _default_box(scene: geoslope.Scene, mirror: bool):
    sign = -1.0 if mirror else 1.0
    toe_x, crest_x = sign * scene.toe[0], sign * scene.crest[0]
    h = max(scene.height, 1e-3)
    top = max(scene.toe[1], scene.crest[1])
    return ((min(toe_x, crest_x) - 0.5 * h, max(toe_x, crest_x) + 0.5 * h),
            (min(scene.toe[1], scene.crest[1]) + 0.5 * h, top + 2.0 * h))


def circle_search(scene: geoslope.Scene, solver: Solver | None = None,
                  grid: SearchGrid | None = None, reject=DEFAULT_REJECT) -> SearchResult:
    """Critical circle of one method: grid of centres × radii in bulk, then local refinement."""
    solver = solver or Solver()
    grid = grid or SearchGrid()
    mask = reject_mask(reject)
    packed = pack_scene(scene)
    sign = -1.0 if packed.mirror else 1.0
    bx, by = _default_box(scene, packed.mirror)
    if grid.x_range is not None:
        bx = tuple(sorted(sign * np.asarray(grid.x_range, float)))
    if grid.y_range is not None:
        by = tuple(sorted(grid.y_range))
    gxs = np.linspace(bx[0], bx[1], grid.nx)
    gys = np.linspace(by[0], by[1], grid.ny)
    cx, cy = np.meshgrid(gxs, gys)
    cx, cy = cx.ravel(), cy.ravel()
    top = max(scene.toe[1], scene.crest[1])
    bottoms = np.linspace(scene.base + 1e-6, top - 0.05 * scene.height, grid.n_radii)
    toe = np.array([sign * scene.toe[0], scene.toe[1]])
    r_toe = np.hypot(cx - toe[0], cy - toe[1])
    radii = np.column_stack([cy[:, None] - bottoms[None, :], r_toe[:, None]])
    ok = radii > 1e-6
    centres = np.repeat(np.column_stack([cx, cy]), radii.shape[1], axis=0)
    valid = ok.ravel()

    def run(cen, rad, out_flags=None):
        fs, flags, _ = solver.run(packed, *circles_array(cen, rad), mask)
        if out_flags is not None:
            out_flags[:] = flags
        return np.where(flags & mask, np.nan, fs)

    fs = np.full(valid.size, np.nan)
    grid_flags = np.zeros(valid.size, np.int64)
    todo = np.flatnonzero(valid)
    with geoslope.progress_bar(total=todo.size, desc=f"{solver.method} grid",
                               unit="circle") as bar:
        for chunk in np.array_split(todo, max(1, todo.size // 4096)):
            flags = np.zeros(chunk.size, np.int64)
            fs[chunk] = run(centres[chunk], radii.ravel()[chunk], flags)
            grid_flags[chunk] = flags
            bar.update(chunk.size)
    n_eval = int(valid.sum())
    counts = {name: int(np.count_nonzero(grid_flags[valid] & bit)) for name, bit in FLAGS.items()}
    per_centre = fs.reshape(len(cx), -1)
    with np.errstate(all="ignore"):
        grid_fs = np.where(np.isnan(per_centre).all(axis=1), np.nan,
                           np.nanmin(np.where(np.isnan(per_centre), np.inf, per_centre), axis=1))
    grid_fs = grid_fs.reshape(grid.ny, grid.nx)
    gx_out, grid_fs_out = sign * gxs, grid_fs
    if packed.mirror:
        gx_out, grid_fs_out = gx_out[::-1], grid_fs[:, ::-1]
    if np.isnan(fs).all():
        return SearchResult(np.nan, None, gx_out, gys, grid_fs_out, n_eval, counts, n_eval)
    order = np.argsort(np.where(np.isnan(fs), np.inf, fs))[:grid.n_starts]
    step0 = np.array([gxs[1] - gxs[0] if grid.nx > 1 else 0.1 * scene.height,
                      gys[1] - gys[0] if grid.ny > 1 else 0.1 * scene.height,
                      max(abs(bottoms[1] - bottoms[0]) if grid.n_radii > 1 else 0.0,
                          0.05 * scene.height)])
    f_best, x = np.inf, None
    for k in order:
        if not np.isfinite(fs[k]):
            continue
        x0 = np.array([centres[k, 0], centres[k, 1], radii.ravel()[k]])
        if grid.refine:
            fk, xk, n = _compass(run, x0, fs[k], step0.copy(), grid.refine_tol)
            n_eval += n
        else:
            fk, xk = fs[k], x0
        if fk < f_best:
            f_best, x = fk, xk
    return SearchResult(float(f_best), unmirror_circle(x[0], x[1], x[2], scene), gx_out, gys,
                        grid_fs_out, n_eval, counts, int(valid.sum()))
