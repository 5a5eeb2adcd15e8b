"""The run sequence of a slope: pack, settle, trim, bond, remove the ground walls, equilibrate.

A packing settled under gravity compacts by a few per cent of its height, so the
particles are packed in the soil polygon with its ground raised by
``overfill × (ground − base)`` and, once settled, trimmed back to the ground line
(centres above it are deleted, like an excavation) before the bonds go in.

Layers (`geoslope.Scene.layers`, docs/method.md §1): the packing is made and settled with
the run's micro parameters; once trimmed, each particle takes the layer its centre lies
in (`Scene.layer_index`) and that layer's micro parameters (`layer_micro`): its particle
and rolling friction, and the bond strength of its layer for each of its bonds. A pair
of two layers takes the weaker layer's: the smaller friction, the smaller NBS and SBS; a
pair with a layer of no bonds (c = 0) is not bonded.

Graded (`SlopeRun.grading`, a `geoslope.RadiusField`): the packing is drawn graded
(`random_disks`) and each particle keeps the size factor s of its drawn centre; a bond's
NBS and SBS are the rule's (fine) strengths × its pair's mean s, so that the bonds crossed
per metre of a surface carry c × that metre in fine and coarse parts alike (the cohesion
rule's ℓ is the fine one, `geoslope.method.bond_strength`); kn, ks, μp, μ_r are the same for all:
in 2D a disk packing's E and φ do not depend on the particle size
(docs/calibration.md, "Graded packings").
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np

import geoslope
from geoslope import inside_polygon, polygon_area
from geoslope_dem.engine.model import DemModel, Physics
from geoslope_dem.engine.packing import expand, polygon_walls, random_disks

log = logging.getLogger("geoslope")

KEPT_WALLS = ("base", "left", "right")
COLLAPSE_BROKEN_FRACTION = 0.25
"""A slope whose face relief breaks more than this fraction of its bonds has lost its
cohesion: collapsed, even if friction holds it in place. Every slope measured to collapse
broke 22–97 % and moved metres; frictional slopes of low cohesion that stand (p95 moves
of 3–12 mm) break 6–9 % (docs/validation.md, "Accuracy suite"), which is logged."""
BROKEN_WARNING_FRACTION = 0.05
"""Above this fraction of broken bonds a slope that stands is logged: its broken contacts
carry no cohesion."""
THIN_LAYER_DIAMETERS = 3.0
"""A layer thinner than this many mean diameters everywhere is warned about (`thin_layers`)."""


@dataclass(frozen=True)
class LayerMicro:
    """Micro parameters of one soil layer that differ from the run's (None: the run's).

    bond_factor : the cohesion rule's factor for this layer. bond : NBS = SBS (N) of this
    layer, given (a calibration's), instead of the bond rule. friction : particle
    friction μp. rolling_friction : rolling friction μ_r.
    """

    bond_factor: float | None = None
    bond: float | None = None
    friction: float | None = None
    rolling_friction: float | None = None


@dataclass(frozen=True)
class SlopeRun:
    """Settings of a slope run (lengths m, forces N).

    bond_rule "cohesion": NBS = SBS = bond_factor · c · thickness · ℓ
    (geoslope.method.bond_strength; bond_factor 1 is the cohesion rule of docs/method.md §1,
    other values a calibration);
    "given": `nbs`, `sbs`; "none": no bonds (a cohesionless control). Each layer of the
    scene by its own c and `layers` (`layer_micro`).
    match_unit_weight: scale the masses once settled so that the packing weighs what the
    scene's unit weight says (`match_unit_weight`).
    layers: one `LayerMicro` per layer of the scene (top to bottom), or () for none.
    grading: the size factor field of a graded packing (rmin, rmax: its fine radii), or
    None: radii uniform in [rmin, rmax] everywhere.
    """

    rmin: float = 0.05
    rmax: float = 0.1
    porosity: float = 0.18
    overfill: float = 0.1
    physics: Physics = field(default_factory=Physics)
    bond_rule: str = "cohesion"
    bond_factor: float = 1.0
    nbs: float = 0.0
    sbs: float = 0.0
    tolerance: float = 1e-4
    settle_tolerance: float = 1e-3
    max_steps: int = 200_000
    gravity: tuple[float, float] = (0.0, -9.81)
    thickness: float = 1.0
    match_unit_weight: bool = True
    layers: tuple[LayerMicro, ...] = ()
    grading: geoslope.RadiusField | None = None


def raised_polygon(scene: geoslope.Scene, overfill: float) -> np.ndarray:
    """`Scene.polygon()` with every ground point raised by ``overfill × (y − base)`` (m)."""
    poly = scene.polygon()
    poly[2:, 1] += overfill * (poly[2:, 1] - scene.base)
    return poly


def ground_shortfall(xy: np.ndarray, radius: np.ndarray, scene: geoslope.Scene,
                     width: float) -> float:
    """Largest depth (m) of the packing's top below the ground, over bins of `width` in x
    (top = highest disk edge in the bin; 0 where the packing reaches the ground)."""
    edges = np.arange(scene.xmin, scene.xmax + width, width)
    k = np.clip(np.digitize(xy[:, 0], edges) - 1, 0, len(edges) - 2)
    top = np.full(len(edges) - 1, -np.inf)
    np.maximum.at(top, k, xy[:, 1] + radius)
    mid = 0.5 * (edges[:-1] + edges[1:])
    return float(max(np.max(scene.ground_y(mid) - top), 0.0))


def wall_names(poly: np.ndarray) -> list[str]:
    """Names of the sides of `Scene.polygon()`: base, right, ground0.., left."""
    n_ground = len(poly) - 3
    return ["base", "right"] + [f"ground{k}" for k in range(n_ground)] + ["left"]


def side_walls_to_top(seg: np.ndarray, names: list[str], poly: np.ndarray) -> np.ndarray:
    """Extend the left and right walls up to the highest ground point, so that
    particles shed by the slope stay in the domain instead of falling off its edge."""
    seg = seg.copy()
    top = float(poly[:, 1].max())
    for k, nm in enumerate(names):
        if nm in ("left", "right"):
            upper = int(np.argmax(seg[k, :, 1]))
            seg[k, upper, 1] = top
    return seg


def remove_loose(model: DemModel, bondable: np.ndarray, min_bonds: int = 2) -> int:
    """Delete, repeatedly, particles of `bondable` ((N,) bool: in a layer with bonds) with
    fewer than `min_bonds` bonds; returns how many.

    Such particles (rattlers, disks hinged on one bond, which a contact bond does not
    stop from rolling) would fall off the face once the walls go, and their impacts
    break bonds far beyond what the static load does.
    """
    removed = 0
    bondable = np.asarray(bondable, bool)
    while True:
        loose = (model.bond_counts() < min_bonds) & bondable
        if not loose.any():
            return removed
        removed += int(loose.sum())
        model.remove(~loose)
        bondable = bondable[~loose]


def match_unit_weight(model: DemModel, scene: geoslope.Scene, g: float) -> float:
    """Scale the masses so the packing's bulk unit weight is the scene's γ; returns the factor.

    The bulk unit weight of the packing is g · Σm / (area of `Scene.polygon()` ·
    thickness) (N/m³); each particle's mass is then multiplied by γ of its layer over
    that bulk value, so layers of one packing density get their own γ.
    """
    bulk = g * model.mass.sum() / (polygon_area(scene.polygon()) * model.thickness)
    gamma = np.array([layer.material.unit_weight for layer in scene.layers])
    factor = gamma[scene.layer_index(model.x)] / bulk
    model.set_mass(model.mass * factor)
    return float(np.mean(factor))


def collapse_reason(scene: geoslope.Scene, installed: int, broken: int, moved: np.ndarray,
                    rmax: float, ratio: float, tol: float) -> str:
    """Why the slope did not stand once its face walls went, "" if it stood.

    Collapsed: it did not come to rest (unbalanced ratio still above `tol`), more than
    `COLLAPSE_BROKEN_FRACTION` of the `installed` bonds broke, or 5 % of its particles
    moved (`moved`, (N,) m) more than max(H / 20, 5 r_max) — far beyond the elastic
    relief of a slope that stands (docs/validation.md, "The DEM slope after its face
    walls go").
    """
    reasons = []
    if installed and BROKEN_WARNING_FRACTION * installed < broken <= (
            COLLAPSE_BROKEN_FRACTION * installed):
        log.warning("numba-dem: %d of the slope's %d bonds broke once its face walls went "
                    "(%.0f %%); it stands if it came to rest within the elastic relief, "
                    "and its broken contacts carry no cohesion", broken, installed,
                    100 * broken / installed)
    if not ratio < tol:
        reasons.append(f"it did not come to rest (unbalanced-force ratio {ratio:.3g} > {tol:g})")
    if installed and broken > COLLAPSE_BROKEN_FRACTION * installed:
        reasons.append(f"{broken} of its {installed} bonds broke "
                       f"({100 * broken / installed:.0f} % > {100 * COLLAPSE_BROKEN_FRACTION:g} %)")
    limit = max(scene.height / 20.0, 5.0 * rmax)
    p95 = float(np.percentile(moved, 95)) if len(moved) else 0.0
    if p95 > limit:
        reasons.append(f"5 % of its particles moved more than {p95:.2f} m (limit "
                       f"max(H/20, 5 r_max) = {limit:.2f} m); the largest move is "
                       f"{float(moved.max()):.2f} m")
    return "; ".join(reasons)


def _converge(model: DemModel, tol: float, max_steps: int, stage: str) -> int:
    ratio, steps = model.cycle_to_equilibrium(tol, max_steps, desc=stage)
    if not ratio < tol:
        raise ValueError(f"numba-dem: {stage} did not reach the unbalanced-force ratio "
                         f"{tol:g} within max_steps = {max_steps} (ratio {ratio:.3g}); "
                         "raise max_steps or the tolerance")
    return steps


@dataclass(frozen=True)
class LayerTable:
    """The micro parameters of each layer (L,) after the bond rule (`layer_micro`).

    nbs, sbs : bond strengths (N), 0: no bonds. friction, rolling_friction : μp, μ_r.
    info : provenance entries of the bond rule.
    """

    nbs: np.ndarray
    sbs: np.ndarray
    friction: np.ndarray
    rolling_friction: np.ndarray
    info: dict

    def pairs(self, li: np.ndarray, lj: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(NBS, SBS) (N) of pairs of particles in layers li, lj: the weaker layer's."""
        return np.minimum(self.nbs[li], self.nbs[lj]), np.minimum(self.sbs[li], self.sbs[lj])


def layer_micro(model: DemModel, scene: geoslope.Scene, run: SlopeRun,
                size: np.ndarray | None = None) -> LayerTable:
    """Each layer's NBS, SBS (N), μp and μ_r, by the run's bond rule and `run.layers`.

    "cohesion": NBS = SBS = c_layer · thickness · ℓ · bond_factor (the layer's factor if
    given; ℓ measured once on the whole packing, `geoslope.method.bond_strength`, per unit of the
    pairs' mean size factor if `size` (N,) is given); "given": the run's nbs, sbs for every
    layer; "none": 0. A layer's given `LayerMicro.bond` replaces the rule for it.
    """
    n = len(scene.layers)
    own = run.layers or (LayerMicro(),) * n
    if run.bond_rule not in ("cohesion", "given", "none"):
        raise ValueError(f"bond_rule: expected 'cohesion', 'given' or 'none', got "
                         f"{run.bond_rule!r}")
    factors = [run.bond_factor if m.bond_factor is None else m.bond_factor for m in own]
    cohesion = [layer.material.cohesion for layer in scene.layers]
    info: dict = {"bond_rule": run.bond_rule}
    nbs, sbs = np.zeros(n), np.zeros(n)
    if run.bond_rule == "cohesion" and any(m.bond is None for m in own):
        state = model.to_state({})
        weights = None if size is None else 0.5 * (size[state.i] + size[state.j])
        for k, (c, f) in enumerate(zip(cohesion, factors, strict=True)):
            strength, ell = geoslope.cohesion_bond_strength(  # ℓ: the same each
                state, c, weights=weights)
            nbs[k] = sbs[k] = strength * f
        info.update(cohesion_Pa=cohesion[0], length_per_contact_m=ell,
                    bond_factor=factors[0])
    elif run.bond_rule == "given":
        nbs[:], sbs[:] = run.nbs, run.sbs
    for k, m in enumerate(own):
        if m.bond is not None:
            nbs[k] = sbs[k] = m.bond
    p = run.physics
    friction = np.array([p.friction if m.friction is None else m.friction for m in own])
    rolling = np.array([p.rolling_friction if m.rolling_friction is None
                        else m.rolling_friction for m in own])
    return LayerTable(nbs, sbs, friction, rolling, info)


def layer_thickness(scene: geoslope.Scene, samples: int = 400) -> np.ndarray:
    """(L,) largest vertical thickness (m) of each layer's soil over the domain."""
    x = np.linspace(scene.xmin, scene.xmax, samples)
    tops = np.array([np.interp(x, lay.top[:, 0], lay.top[:, 1]) for lay in scene.layers])
    ground = scene.ground_y(x)
    out = np.zeros(len(tops))
    for k in range(len(tops)):
        floor = np.max(np.vstack([tops[k + 1:], np.full((1, len(x)), scene.base)]), axis=0)
        out[k] = float(np.max(np.minimum(tops[k], ground) - floor, initial=0.0))
    return np.maximum(out, 0.0)


def thin_layers(scene: geoslope.Scene, rmin: float, rmax: float) -> list[str]:
    """Warnings (logged, and returned) for the layers thinner than `THIN_LAYER_DIAMETERS`
    mean diameters everywhere: too few particles across to carry the layer's strength."""
    d = rmin + rmax
    out = []
    for layer, t in zip(scene.layers, layer_thickness(scene), strict=True):
        if t < THIN_LAYER_DIAMETERS * d and len(scene.layers) > 1:
            out.append(f"layer {layer.name!r} is at most {t:.3g} m thick, "
                       f"{t / d:.1f} mean particle diameters ({d:g} m); below "
                       f"{THIN_LAYER_DIAMETERS:g} diameters the packing barely resolves it "
                       "(use smaller particles)")
            log.warning("numba-dem: %s", out[-1])
    return out


def assign_layers(model: DemModel, scene: geoslope.Scene, table: LayerTable,
                  bond: bool, size: np.ndarray | None = None) -> tuple[np.ndarray, int, int]:
    """Give each particle its layer's friction and, if `bond`, bond the touching pairs with
    their layers' strengths (`LayerTable.pairs`; a pair with NBS or SBS 0 is not bonded),
    × the pair's mean size factor if `size` (N,) is given (a graded packing), and remove
    the loose particles of the layers with bonds (`remove_loose`).

    Returns each remaining particle's layer (N,), the bonds installed, the particles removed.
    """
    layer = scene.layer_index(model.x)
    model.set_particle_friction(table.friction[layer], table.rolling_friction[layer])
    if not bond:
        return layer, 0, 0
    nbs, sbs = table.pairs(layer[model.pi], layer[model.pj])
    if size is not None:
        pair_size = 0.5 * (size[model.pi] + size[model.pj])
        nbs, sbs = nbs * pair_size, sbs * pair_size
    n_bonds = model.bond_touching(nbs, sbs, where=(nbs > 0.0) & (sbs > 0.0))
    n_loose = remove_loose(model, ((table.nbs > 0.0) & (table.sbs > 0.0))[layer])
    return scene.layer_index(model.x), n_bonds, n_loose


def layers_group(scene: geoslope.Scene, layer: np.ndarray,
                 table: LayerTable) -> geoslope.ExtraGroup:
    """The ``/layers`` group of a layered packing (docs/results-format.md): each particle's
    layer and each layer's micro parameters."""
    return geoslope.ExtraGroup(
        attrs={"names": [lay.name for lay in scene.layers]},
        arrays={"index": layer.astype(np.int64), "nbs": table.nbs, "sbs": table.sbs,
                "friction": table.friction, "rolling_friction": table.rolling_friction},
        units={"nbs": "N", "sbs": "N"})


def graded_provenance(field: geoslope.RadiusField, size: np.ndarray,
                      model: DemModel) -> dict:
    """Provenance ``grading`` of a graded packing, before the bonds: the field
    (``fine_region``) and the particles of each part (fine: s = 1, coarse: s = coarse_factor,
    the rest between)."""
    fine, coarse = size <= 1.0, size >= field.coarse_factor
    return {"fine_region": field.fine_region.tolist(), "coarse_factor": field.coarse_factor,
            "transition_m": field.transition, "fine_particles": int(fine.sum()),
            "transition_particles": int((~fine & ~coarse).sum()),
            "coarse_particles": int(coarse.sum()),
            "radius_range_m": [float(model.rad.min()), float(model.rad.max())]}


def build_slope(scene: geoslope.Scene, seed: int, run: SlopeRun) -> geoslope.ParticleState:
    """Settled bonded packing of `scene` (see the module docstring for the stages).

    The returned state keeps the base, left and right walls with their reactions;
    provenance records the seed, bond rule, ℓ, step counts, dt and the largest
    displacement after the ground walls were removed (m). A scene of several layers adds
    provenance ``layers`` (each layer's micro parameters and particle count) and
    ``extras["layers"]`` (`layers_group`); layers thinner than `THIN_LAYER_DIAMETERS`
    mean diameters are warned about (provenance ``thin_layers``).
    """
    if run.layers and len(run.layers) != len(scene.layers):
        raise ValueError(f"layers: {len(run.layers)} layer micro parameter sets for the "
                         f"scene's {len(scene.layers)} layers")
    thin = thin_layers(scene, run.rmin, run.rmax)
    poly = raised_polygon(scene, run.overfill)
    rng = np.random.default_rng(seed)
    xy, radius = random_disks(poly, run.rmin, run.rmax, run.porosity, rng, run.grading)
    size = None if run.grading is None else run.grading.scale(xy)  # each particle's s
    names = wall_names(poly)
    model = DemModel(xy, radius, run.physics, polygon_walls(poly), names, run.gravity,
                     run.thickness)
    radius_scale = expand(model, radius)
    escaped = ~inside_polygon(model.x, poly)
    model.remove(~escaped)  # disks the expansion pushed through a wall, if any
    size = None if size is None else size[~escaped]
    settle_steps = _converge(model, run.settle_tolerance, run.max_steps, "settle")
    above = model.x[:, 1] > scene.ground_y(model.x[:, 0])
    model.remove(~above)
    size = None if size is None else size[~above]
    shortfall = ground_shortfall(model.x, model.rad, scene, 4.0 * run.rmax)
    mass_factor = (match_unit_weight(model, scene, float(np.hypot(*run.gravity)))
                   if run.match_unit_weight else 1.0)
    table = layer_micro(model, scene, run, size)
    graded = None if size is None else graded_provenance(run.grading, size, model)
    layer, n_bonds, n_loose = assign_layers(model, scene, table, run.bond_rule != "none", size)
    keep = [k for k, nm in enumerate(names) if nm in KEPT_WALLS]
    model.set_walls(side_walls_to_top(model.seg[keep], [names[k] for k in keep], poly),
                    [names[k] for k in keep])
    x0 = model.x.copy()
    broken_before = model.broken
    ratio, eq_steps = model.cycle_to_equilibrium(run.tolerance, run.max_steps,
                                                 desc="equilibrium")
    moved = np.linalg.norm(model.x - x0, axis=1)
    collapsed = collapse_reason(scene, n_bonds, model.broken - broken_before, moved, run.rmax,
                                ratio, run.tolerance)
    layered = len(scene.layers) > 1
    prov = {"source": "numba-dem", "seed": int(seed), "units": "SI", **table.info,
            "bonds_installed": n_bonds, "loose_particles_removed": n_loose,
            "escaped_particles_removed": int(escaped.sum()),
            "trimmed_particles": int(above.sum()), "overfill": run.overfill,
            "unit_weight_mass_factor": mass_factor,
            "ground_shortfall_m": shortfall,
            "bonds_broken": model.broken, "dt_s": model.dt,
            "settle_steps": settle_steps, "equilibrium_steps": eq_steps,
            "unbalanced_ratio": float(ratio),
            **({"collapsed": collapsed} if collapsed else {}),
            "max_displacement_after_wall_removal_m": float(moved.max()),
            "p95_displacement_after_wall_removal_m": float(np.percentile(moved, 95)),
            "porosity_target": run.porosity, "radius_scale": radius_scale,
            "rmin": run.rmin, "rmax": run.rmax,
            "kn": run.physics.kn, "ks": run.physics.ks, "friction": run.physics.friction,
            "damping": run.physics.damping, "bond_friction": run.physics.bond_friction}
    if thin:
        prov["thin_layers"] = thin
    if graded is not None:
        prov["grading"] = graded
    if layered:
        prov["layers"] = [{"name": lay.name, "nbs": float(table.nbs[k]),
                           "sbs": float(table.sbs[k]), "friction": float(table.friction[k]),
                           "rolling_friction": float(table.rolling_friction[k]),
                           "particles": int(np.sum(layer == k))}
                          for k, lay in enumerate(scene.layers)]
    state = model.to_state(prov)
    if layered:
        state.extras["layers"] = layers_group(scene, layer, table)
    return state
