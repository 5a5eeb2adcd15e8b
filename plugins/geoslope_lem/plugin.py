"""`lem` plugin family: limit-equilibrium reference methods (method of slices).

Registers the reference methods ``ordinary``, ``bishop``, ``janbu``, ``spencer``,
``morgenstern-price`` and ``log-spiral`` (the limit-analysis upper bound of a homogeneous
simple slope, `geoslope_lem.logspiral`; one FS, none per surface). Each slice method
evaluates the study's trial surfaces (circles or polylines) and runs its own critical-circle
search; ``janbu``, ``spencer`` and ``morgenstern-price`` can then search polylines from the
best circle (``noncircular: true``, `geoslope_lem.noncircular`), reporting the lower of the
two as ``critical``. Per-surface flags (bit mask, see `FLAGS`):

=====  ===================  =========================================================
bit    name                 meaning
=====  ===================  =========================================================
1      geometry             the surface does not cut one mass out of the ground
2      no_convergence       iteration cap reached before the tolerance
4      no_solution          no admissible root (F <= 0 or > 100, abs(λ) > lambda_max, ...)
8      m_alpha              m_α <= 0.2 on some slice at the solution
16     negative_normal      N' < 0 (base tension) on some slice at the solution
32     interslice_tension   E < 0 on some interslice boundary (Spencer, M–P)
=====  ===================  =========================================================

FS is NaN where a bit in ``reject`` is set (default: geometry, no_convergence, no_solution,
m_alpha); the other bits are warnings reported beside a number.
"""

from __future__ import annotations

from typing import ClassVar, Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

import geoslope
from geoslope_lem.flags import DEFAULT_REJECT, FLAGS, reject_mask


class LemParams(geoslope.PluginParams):
    slices: int = Field(50, ge=3, description="equal-width slices per surface (more are "
                        "added at layer, water-table and surface breaks)")
    tolerance: float = Field(1e-6, gt=0, description="relative FS tolerance of the iterations")
    max_iterations: int = Field(100, ge=1, description="iteration cap per surface")
    lambda_max: float = Field(5.0, gt=0, description="cap on abs(λ) (Spencer, M–P)")
    reject: list[str] = Field(list(DEFAULT_REJECT),
                              description=f"flags that make FS NaN; any of {sorted(FLAGS)}")
    search: bool = Field(True, description="run the critical-circle search")
    grid_nx: int = Field(15, ge=1, description="search: centres along x")
    grid_ny: int = Field(15, ge=1, description="search: centres along y")
    n_radii: int = Field(15, ge=1, description="search: radii per centre (plus the toe circle)")
    grid_x: tuple[float, float] | None = Field(None, description="search: x range of the "
                                               "centres (m); default a box over the face")
    grid_y: tuple[float, float] | None = Field(None, description="search: y range of the "
                                               "centres (m)")
    refine: bool = Field(True, description="search: refine the best grid circle locally")
    refine_tolerance: float = Field(1e-3, gt=0, description="search: final step (m)")

    @field_validator("reject")
    @classmethod
    def _known_flags(cls, v: list[str]) -> list[str]:
        reject_mask(v)
        return v


class NoncircularParams(LemParams):
    """`LemParams` plus the noncircular search, for the methods that close force equilibrium
    (on a polyline the moment point of Bishop and the ordinary method is arbitrary)."""

    noncircular: bool = Field(False, description="after the circle search, search polylines "
                              "from its best circle (geoslope_lem.noncircular); the critical "
                              "surface is the lower of the two")
    noncircular_vertices: int = Field(7, ge=3, le=30, description="noncircular: polyline "
                                      "vertices, the two ends on the ground included")
    kink_limit: float = Field(0.0, ge=0, lt=90, description="noncircular: largest fall of "
                              "the base inclination from one segment to the next, toe to "
                              "crest (degrees; 0: concave up)")
    max_inclination: float = Field(65.0, gt=0, lt=90, description="noncircular: steepest "
                                   "segment allowed (degrees from horizontal)")

    @model_validator(mode="after")
    def _needs_search(self) -> NoncircularParams:
        if self.noncircular and not self.search:
            raise ValueError("noncircular: needs search: true (it starts from the best circle)")
        return self


class MorgensternPriceParams(NoncircularParams):
    f_function: Literal["constant", "half-sine"] = Field(
        "half-sine", description="interslice function f(x): constant (= Spencer) or half-sine")


class _SliceMethod(geoslope.ReferenceMethod):
    """Common evaluate(): trial surfaces in bulk, then the method's own circle search."""

    Params = LemParams
    method: ClassVar[str] = ""
    kinds = ("circle", "polyline")
    reads = ("ground", "layers", "water_table", "tension_crack_depth", "tension_crack_water",
             "surfaces")

    def solver(self):
        """The `methods.Solver` for these params (imports the Numba kernels)."""
        from geoslope_lem.methods import Solver

        p = self.params
        return Solver(method=self.method, slices=p.slices, tolerance=p.tolerance,
                      max_iterations=p.max_iterations, lambda_max=p.lambda_max,
                      f_function=getattr(p, "f_function", "half-sine"))

    def evaluate(self, scene: geoslope.Scene, surfaces: list[geoslope.SlipSurface],
                 state: geoslope.ParticleState | None, seed: int) -> geoslope.ReferenceResult:
        from geoslope_lem.geometry import pack_scene, pack_surfaces
        from geoslope_lem.methods import SearchGrid, circle_search

        p = self.params
        solver = self.solver()
        packed, mask = pack_scene(scene), reject_mask(p.reject)
        fs, flags, lam, depth = solver.scored(
            packed, *pack_surfaces(list(surfaces), packed.mirror), mask)
        fs = np.where(flags & mask, np.nan, fs)
        counts = {name: int(np.count_nonzero(flags & bit)) for name, bit in FLAGS.items()}
        notes = [f"{self.name}: {len(fs)} surfaces, {int(np.isnan(fs).sum())} without an "
                 "admissible FS; flags "
                 + (", ".join(f"{k}={v}" for k, v in counts.items() if v) or "none")]
        arrays = {"lambda": lam} | ({"crack_depth": depth} if len(packed.depths) > 1 else {})
        critical = None
        if p.search:
            res = circle_search(scene, solver, SearchGrid(
                nx=p.grid_nx, ny=p.grid_ny, n_radii=p.n_radii, x_range=p.grid_x,
                y_range=p.grid_y, refine=p.refine, refine_tol=p.refine_tolerance), p.reject)
            fs_min, critical = res.fs, res.critical
            arrays |= {"grid_x": res.grid_x, "grid_y": res.grid_y, "grid_fs": res.grid_fs}
            flagged = ", ".join(f"{k}={v}" for k, v in res.grid_flags.items() if v)
            notes.append(f"search: {res.n_evaluated} circles ({res.n_grid} on the grid; grid "
                         f"flags {flagged or 'none'}), critical FS {fs_min:.4f}")
            if getattr(p, "noncircular", False) and critical is not None:
                fs_min, critical = self._noncircular(scene, solver, fs_min, critical, notes)
        elif np.isfinite(fs).any():
            k = int(np.nanargmin(fs))
            fs_min, critical = float(fs[k]), surfaces[k]
        else:
            fs_min = float("nan")
        return geoslope.ReferenceResult(fs=fs, flags=flags, fs_min=float(fs_min),
                                        critical=critical, arrays=arrays, notes="; ".join(notes))

    def _noncircular(self, scene, solver, fs_circle, circle, notes):
        """(fs, surface): the lower of the best circle and the polyline searched from it."""
        from geoslope_lem.noncircular import NoncircularSearch, noncircular_search

        p = self.params
        res = noncircular_search(scene, solver, circle, NoncircularSearch(
            vertices=p.noncircular_vertices, kink_limit=p.kink_limit,
            max_inclination=p.max_inclination, tolerance=p.refine_tolerance), p.reject)
        notes.append(f"noncircular: {res.n_evaluated} polylines of {p.noncircular_vertices} "
                     f"vertices in {res.rounds} rounds from the best circle, critical FS "
                     f"{res.fs:.4f}" + ("" if res.fs < fs_circle else " (not below the circle's; "
                                        "the circle stays critical)"))
        return (res.fs, res.critical) if res.fs < fs_circle else (fs_circle, circle)


class Ordinary(_SliceMethod):
    name = "ordinary"
    description = "Ordinary method of slices (Fellenius): N' = W cos α - U, moments"
    method = "ordinary"


class Bishop(_SliceMethod):
    name = "bishop"
    description = "Bishop simplified: vertical slice equilibrium, moment equilibrium"
    method = "bishop"


class Janbu(_SliceMethod):
    name = "janbu"
    description = "Janbu simplified: vertical slice and horizontal force equilibrium, × f0"
    method = "janbu"
    Params = NoncircularParams


class Spencer(_SliceMethod):
    name = "spencer"
    description = "Spencer: force and moment equilibrium, parallel interslice forces"
    method = "spencer"
    Params = NoncircularParams


class MorgensternPrice(_SliceMethod):
    name = "morgenstern-price"
    description = "Morgenstern–Price: force and moment equilibrium, X = λ f(x) E"
    method = "morgenstern-price"
    Params = MorgensternPriceParams


class LogSpiral(geoslope.ReferenceMethod):
    """The log-spiral upper bound (Chen 1975, Michalowski 2002) on the scene's FS.

    Defined for a homogeneous dry simple slope (one layer, no water table or tension crack,
    horizontal ground at the toe and the crest, c > 0 or φ > 0); elsewhere ``fs_min`` is NaN
    and the notes say why. ``flags`` is 1 for every given surface (not evaluated per surface).
    """

    name = "log-spiral"
    description = "Log-spiral upper bound (limit analysis) of a homogeneous simple slope"
    reads = ("ground", "layers", "water_table", "tension_crack_depth", "tension_crack_water")

    def evaluate(self, scene: geoslope.Scene, surfaces: list[geoslope.SlipSurface],
                 state: geoslope.ParticleState | None, seed: int) -> geoslope.ReferenceResult:
        from geoslope_lem.logspiral import log_spiral_fs

        n = len(surfaces)
        why = _not_simple(scene)
        fs = float("nan")
        if why is None:
            m = scene.layers[0].material
            dx, dy = np.abs(np.asarray(scene.crest) - np.asarray(scene.toe))
            try:
                fs = log_spiral_fs(float(dy), float(np.degrees(np.arctan2(dy, dx))),
                                   m.cohesion, m.friction_angle, m.unit_weight)
            except ValueError as exc:
                why = str(exc)
        notes = f"{self.name}: " + (f"FS {fs:.4f} (upper bound)" if why is None else
                                    f"not evaluated: {why}")
        return geoslope.ReferenceResult(fs=np.full(n, np.nan), flags=np.ones(n, np.int64),
                                        fs_min=fs, notes=notes)


def _not_simple(scene: geoslope.Scene) -> str | None:
    """Why the log-spiral bound does not apply to `scene` (None: it does)."""
    if len(scene.layers) != 1 or scene.water_table is not None or scene.tension_crack_depth:
        return "the scene has layers, a water table or a tension crack (dry or water-filled)"
    m = scene.layers[0].material
    if not (m.cohesion > 0 or m.friction_angle > 0):
        return "needs c > 0 or φ > 0"
    y = scene.ground[:, 1]
    if len(y) != 4 or not np.all(np.isin(y, [scene.toe[1], scene.crest[1]])):
        return "the ground is not a simple slope (flat, one face, flat)"
    return None


@geoslope.hookimpl
def register_reference_methods():
    return [Ordinary, Bishop, Janbu, Spencer, MorgensternPrice, LogSpiral]
