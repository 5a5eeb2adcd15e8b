"""A DEM reference run on a settled packing: the factor F at which it slides (`reduction`)
and the failure surface it forms at the slid trial of smallest F (`failure_surface`), as
the `geoslope.ReferenceResult` of the plugins `dem-strength-reduction` and
`dem-gravity-increase` (its fields: `geoslope_dem.plugin`)."""

from __future__ import annotations

import numpy as np

import geoslope
from geoslope_dem.lab.strength_map import StrengthMap, strength_map
from geoslope_dem.params import ReductionParams
from geoslope_dem.reference.criteria import CRITERIA, bracket
from geoslope_dem.reference.failure_surface import extract_failure_surface
from geoslope_dem.reference.reduction import Reduction, Trial, extend, reduction_factor


def run_reference(name: str, mode: str, params: ReductionParams, scene: geoslope.Scene,
                  state: geoslope.ParticleState, n_surfaces: int,
                  smap: StrengthMap | None = None) -> geoslope.ReferenceResult:
    """The reference method `name` of `mode` ("strength" or "gravity") on `state`:
    ``fs_min`` = F, NaN if it does not slide up to ``params.max_factor`` (reduce macro:
    the strength map's largest reachable F); no FS of the `n_surfaces` given surfaces
    (NaN, flag 1). `smap`: the strength map of a macro reduction of a packing whose given
    micro parameters are a calibration's (its scales multiply the packing's own), instead
    of the one `params` and the packing's provenance give."""
    p = params
    own = [k for k in ("friction", "rolling_friction") if getattr(p, k) is not None]
    if own and "particle_friction" in state.extras:
        raise ValueError(f"{name}: {', '.join(own)} given, but the packing's particles "
                         "carry their own (layers, extras['particle_friction']); leave "
                         f"{' and '.join(own)} out")
    if smap is None:
        smap = _strength_map(name, mode, p, state, scene)
    elif mode != "strength":
        raise ValueError(f"{name}: a strength map applies to dem-strength-reduction only")
    red = p.reduction(mode, state, scene, smap)
    lo, hi = (0.0, p.max_factor) if smap is None else smap.span
    fs, trials = reduction_factor(state, red, p.start, p.step, min(p.max_factor, hi),
                                  p.precision, lowest=lo)
    arrays = trial_arrays(trials) | ({} if smap is None else map_arrays(smap))
    ph = red.physics
    base = np.array([state.nbs.max(initial=0.0), ph.friction, ph.rolling_friction, ph.kn])
    arrays["micro"] = base * arrays["scales"][:, [0, 1, 1, 2]]
    arrays["trial_steps"] = np.int64(red.steps)
    notes = (f"{name}: slid by criterion {p.criterion} (mean displacement above the toe "
             f"> {p.slide_displacement} m; ratio >= {p.tolerance} after {red.steps} steps"
             + ("" if p.steps is not None else
                f", {p.transit_times:g} transit times √(H / g) / dt")
             + "; "
             "kinetic energy not decaying); "
             + ("" if mode != "strength" else _reduce_notes(smap))
             + f"{len(trials)} trials ({sum(t.steps for t in trials)} steps"
             + (", each ended once slid); " if p.stop_when_slid else "); ")
             + (f"FS = {fs:.3f}" if np.isfinite(fs) else
                f"no slide between F = {lo:g} and {min(p.max_factor, hi):g}")
             + _other_criteria(trials, p.criterion))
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


def _strength_map(name: str, mode: str, p: ReductionParams, state: geoslope.ParticleState,
                  scene: geoslope.Scene) -> StrengthMap | None:
    """The strength map of a macro reduction (None: micro, or gravity). Auto is macro on a
    packing of one calibrated material that records its calibration's inputs. Macro on an
    unbonded packing of given micro parameters: its friction map (`lab.friction_map`)."""
    prov = state.provenance
    mappable = (prov.get("bond_rule") == "calibrated" and "calibration_inputs" in prov
                and len(prov.get("calibration", {}).get("layers", [])) <= 1)
    macro = p.reduce == "macro" or (p.reduce == "auto" and mappable)
    if mode != "strength":
        if p.reduce == "macro":
            raise ValueError(f"{name}: reduce: macro applies to dem-strength-reduction "
                             "only; leave reduce out")
        return None
    if not macro:
        return None
    if prov.get("bond_rule") == "none" and not state.bonded.any():
        from geoslope_dem.lab.friction_map import friction_map, packing_run

        level = 0.5 * scene.material.unit_weight * scene.height
        return friction_map(packing_run(state, p.reduction(mode, state, scene).physics),
                            tuple(m * level for m in p.map_confinement),
                            tuple(p.friction_scales), tuple(p.map_seeds))
    if prov.get("bond_rule") != "calibrated":
        raise ValueError(f"{name}: reduce: macro needs a calibrated packing (numba-dem with "
                         "calibrate: true, its calibration's strength map) or an unbonded one "
                         "(bond_rule: none, its friction map); this one has bond_rule "
                         f"{prov.get('bond_rule')!r}; use reduce: micro")
    from geoslope_dem.calibrated_slope import recorded_calibration

    run, lab, cal, cache = recorded_calibration(state)
    return strength_map(run, lab, cal, tuple(p.map_factors), cache)


def _reduce_notes(smap: StrengthMap | None) -> str:
    if smap is None:
        return "reduce micro: NBS, SBS and the material's friction coefficients divided by F; "
    lo, hi = smap.span
    text = (f"reduce macro: micro parameters of a strength map (c / F, atan(tan φ / F), E "
            f"kept) at F = {', '.join(f'{q.factor:.4g}' for q in smap.met)}")
    if np.isfinite(smap.unreachable):
        miss = smap.points[-1]
        text += f"; targets unreachable from F = {smap.unreachable:g} " + (
            "(its specimens did not come to rest at their at-rest stress ratio)" if miss.met
            else f"(closest: c {miss.cohesion / 1e3:.3g} kPa, φ {miss.friction_angle:.3g}°, "
                 f"E {miss.young / 1e6:.3g} MPa at μp {miss.friction:.3g})")
    return text + f"; trials between F = {lo:g} and {hi:g}; "


def _other_criteria(trials: list[Trial], used: str) -> str:
    """'; F by the other criteria on the same trials: ...' (stood, slid brackets)."""
    f = [t.factor for t in trials]
    parts = [f"{name} [{lo:.3f}, {hi:.3f}]" for name in CRITERIA if name != used
             for lo, hi in [bracket(f, [t.verdict[name] for t in trials])]]
    return "; the same trials judged by the other criteria, (stood, slid) brackets: " + \
        ", ".join(parts)


def trial_arrays(trials: list[Trial]) -> dict[str, np.ndarray]:
    """Per trial: ``factor``, ``slid``, ``displacement`` (m), ``slid_<criterion>`` (bool),
    ``scales`` (T, 3) bond, friction and stiffness multipliers it ran; their series,
    concatenated: ``series`` (S, 4) step, mean displacement m, ratio, kinetic energy J, and
    ``series_trial`` (S,) the trial's index."""
    out = {"factor": np.array([t.factor for t in trials]),
           "slid": np.array([t.slid for t in trials]),
           "displacement": np.array([t.mean_displacement for t in trials]),
           "scales": np.array([t.scales for t in trials]).reshape(-1, 3),
           "series": np.concatenate([t.series for t in trials]).reshape(-1, 4),
           "series_trial": np.concatenate([np.full(len(t.series), k)
                                           for k, t in enumerate(trials)]).astype(np.int64)}
    for name in CRITERIA:
        out[f"slid_{name.replace('-', '_')}"] = np.array([t.verdict[name] for t in trials])
    return out


def map_arrays(smap: StrengthMap) -> dict[str, np.ndarray]:
    """The strength map's points: ``map_<field>`` for every `MapPoint` field."""
    return {f"map_{k}": np.array([getattr(q, k) for q in smap.points])
            for k in ("factor", "kn", "bond", "friction", "rolling_friction", "cohesion",
                      "friction_angle", "young", "met")}


def _failure_surface(state: geoslope.ParticleState, scene: geoslope.Scene, red: Reduction,
                     first: Trial, surface_steps: int
                     ) -> tuple[geoslope.PolylineSurface | None, dict, str]:
    """(critical surface or None, its arrays, its notes) of the slid trial `first`, run on
    to ``red.steps + surface_steps`` steps (or to rest: a slide that arrests)."""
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
    notes = (f"; failure surface after {first.steps} steps at "
             f"F = {first.factor:.3f}: "
             f"{surf.moved.sum()} particles moved more than "
             f"{surf.threshold * 1e3:.1f} mm, {len(surf.points)} band contacts"
             + (f" (on the walls {', '.join(surf.walls)})" if surf.walls else "")
             + f", {surf.band_broken:.0%} of the band's bonds broken, "
             f"{surf.broken_near:.0%} of all {first.broken.sum()} broken bonds "
             f"within {surf.half_width:.2f} m of the surface")
    return surf.polyline, arrays, notes
