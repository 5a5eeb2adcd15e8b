"""A DEM reference run on a settled packing: the factor F at which it slides (`reduction`)
and the failure surface it forms at the slid trial of smallest F (`failure_surface`), as
the `geoslope.ReferenceResult` of the plugins `dem-strength-reduction` and
`dem-gravity-increase` (its fields: `geoslope_dem.plugin`)."""

from __future__ import annotations

import numpy as np

import geoslope
from geoslope_dem.params import ReductionParams
from geoslope_dem.reference.failure_surface import extract_failure_surface
from geoslope_dem.reference.reduction import Reduction, Trial, extend, reduction_factor


def run_reference(name: str, mode: str, params: ReductionParams, scene: geoslope.Scene,
                  state: geoslope.ParticleState, n_surfaces: int) -> geoslope.ReferenceResult:
    """The reference method `name` of `mode` ("strength" or "gravity") on `state`:
    ``fs_min`` = F, NaN if it does not slide up to ``params.max_factor``; no FS of the
    `n_surfaces` given surfaces (NaN, flag 1)."""
    p = params
    own = [k for k in ("friction", "rolling_friction") if getattr(p, k) is not None]
    if own and "particle_friction" in state.extras:
        raise ValueError(f"{name}: {', '.join(own)} given, but the packing's particles "
                         "carry their own (layers, extras['particle_friction']); leave "
                         f"{' and '.join(own)} out")
    red = p.reduction(mode, state, scene)
    fs, trials = reduction_factor(state, red, p.start, p.step, p.max_factor, p.precision)
    arrays = {"factor": np.array([t.factor for t in trials]),
              "slid": np.array([t.slid for t in trials]),
              "displacement": np.array([t.mean_displacement for t in trials])}
    notes = (f"{name}: slid = mean displacement of the particles above the toe "
             f"exceeds {p.slide_displacement} m, or the ratio stays above "
             f"{p.tolerance} after {p.steps} steps; {len(trials)} trials "
             f"({sum(t.steps for t in trials)} steps"
             + (", each ended once slid); " if p.stop_when_slid else "); ")
             + (f"FS = {fs:.3f}" if np.isfinite(fs) else f"no slide up to F = {p.max_factor}"))
    critical = None
    slid = [t for t in trials if t.slid]
    if slid:
        first = min(slid, key=lambda t: t.factor)
        critical, surface_arrays, surface_notes = _failure_surface(
            state, scene, red, first, p.surface_steps)
        arrays.update(surface_arrays)
        notes += surface_notes
    return geoslope.ReferenceResult(fs=np.full(n_surfaces, np.nan),
                                    flags=np.ones(n_surfaces, np.int64), fs_min=fs,
                                    critical=critical, arrays=arrays, notes=notes)


def _failure_surface(state: geoslope.ParticleState, scene: geoslope.Scene, red: Reduction,
                     first: Trial, surface_steps: int
                     ) -> tuple[geoslope.PolylineSurface | None, dict, str]:
    """(critical surface or None, its arrays, its notes) of the slid trial `first`, run on
    to ``red.steps + surface_steps`` steps."""
    if surface_steps or first.steps < red.steps:
        first = extend(state, red, first, red.steps + surface_steps)
    try:
        surf = extract_failure_surface(state, first.displacement, first.broken, scene)
    except ValueError as err:
        return None, {}, f"; failure surface at F = {first.factor:.3f}: {err}"
    arrays = {"surface_factor": np.float64(first.factor),
              "particle_displacement": first.displacement, "moved": surf.moved,
              "broken": first.broken, "band_points": surf.points,
              "circle_fit": surf.circle.params}
    notes = (f"; failure surface after {red.steps + surface_steps} steps at "
             f"F = {first.factor:.3f}: "
             f"{surf.moved.sum()} particles moved more than "
             f"{surf.threshold * 1e3:.1f} mm, {len(surf.points)} band contacts"
             + (f" (on the walls {', '.join(surf.walls)})" if surf.walls else "")
             + f", {surf.band_broken:.0%} of the band's bonds broken, "
             f"{surf.broken_near:.0%} of all {first.broken.sum()} broken bonds "
             f"within {surf.half_width:.2f} m of the surface")
    return surf.polyline, arrays, notes
