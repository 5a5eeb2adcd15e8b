"""Mohr–Coulomb weights (docs/method.md §"Mohr–Coulomb weights"): the packing's own
contact forces against the material's macro strength along the surface.

For the contact k crossed by a sequence, with Fc the force the bed exerts on the
mass (`geoslope_weights.crossed_contacts`), S′, N′ and the arm from
``surface.frame`` (arm = |p − O| for circles, 1 for polylines), c and tanφ the
macro strength of the layer at the contact point and ℓ_k the length of surface the
contact stands for:

- E1 = −(Fc · S′) · arm, as in the paper's weights (positive when it holds the mass
  back; summed over a complete cut it is the driving moment of the mass's weight);
- E2pre = max(c · ℓ_k · thickness + tanφ · Fn′, 0) · arm for a bonded contact, the
  Mohr–Coulomb strength of its share of the surface. Fn′ is the force normal to the
  surface on that share, compression positive: the signed normal forces −Fc · N′ of
  the crossings within ``normal_band`` mean radii along the surface, summed and spread
  over their surface lengths ℓ (a normal stress averaged over a few particles, so that
  a bonded contact in tension offsets its compressed neighbours). A tensile Fn′ lowers
  the strength along the envelope to 0 at its apex (``tension = "envelope"``, the
  material of limit equilibrium and limit analysis) or is cut off to 0 (``"cutoff"``);
- once yielded the strength is max(residual_cohesion · c · ℓ_k · thickness + tanφ · Fn′,
  0) · arm, split so that the softening law scales only the friction: E2post =
  max(tanφ · Fn′, 0) · arm, E2fixed = the residual cohesion a tensile Fn′ leaves; an
  unbonded contact starts yielded (E3 = 1) with no cohesion;
- pore water: below the scene's water table the normal force is effective, Fn′ =
  −Fc · N′ − u ℓ_k thickness with u = γ_w × depth below the table
  (`geoslope.Scene.pore_pressure`), as the limit-equilibrium slices take N′ = N − U;
- tension crack (``scene.tension_crack_depth`` z_c > 0): the crossings between the
  surface's crest-side end and the point nearest it that lies z_c below the ground stand
  for an open crack: no strength and no load (E1 = E2 = 0, E3 = 1), like the
  limit-equilibrium surface that ends at the crack's foot. The soil beyond the crack
  still hangs on the mass in the DEM, so its weight stays in the other crossings' E1
  (the slices drop it): a crack lowers the graph FS more (docs/validation.md);
- water in the crack (``scene.tension_crack_water``, z_w = that fraction of z_c): its
  thrust P_w = γ_w z_w² / 2 × thickness, horizontal toward the facing side, z_w / 3 above
  the crack's foot (`geoslope.SlipSurface.crack_foot`), is a driving load the dry packing
  does not carry (`crack_thrust_load`): added to the E1 of the crossing nearest the
  foot, it raises ΣE1 by the thrust's moment about the centre (circle) or its component
  along S′ (polyline), as in the slices;
- ℓ_k: the contacts' projections on the surface (``surface.arc_position``) are
  sorted, and each contact takes the stretch of surface between the midpoints to
  its neighbours; the two end contacts reach to the surface's ground crossings.
  Σ ℓ_k is then the length of the surface inside the ground.

Load passes by yielded runs (``load_passing = "run"``): a run of yielded edges
carries its summed capacity, so with ``residual_cohesion = 1`` the sequence slides
exactly when ΣE1 > ΣE2pre / F, the Mohr–Coulomb limit of the surface integrated over
the DEM's contact forces; ``residual_cohesion < 1`` makes yield brittle and lets the
yielded zone spread (progressive failure).
"""

from __future__ import annotations

from typing import Literal, NamedTuple

import numpy as np
from pydantic import Field

import geoslope
from geoslope_weights.crossed_contacts import crossed_contacts
from geoslope_weights.limit_normal import limit_normal


class MohrCoulombParams(geoslope.PluginParams):
    residual_cohesion: float = Field(
        1.0, ge=0.0, le=1.0, description="cohesion kept once a contact has yielded, as a "
        "fraction of c (1 = perfectly plastic, 0 = brittle), -")
    impact_factor: float = Field(
        1.0, gt=0.0, description="multiplier on passed-on load for the breakage check "
        "(paper §4.2.1; 1 = quasi-static transfer), -")
    normal_band: float = Field(
        4.0, ge=0.0, description="width of the band along the surface over which the "
        "signed normal force is averaged, in mean particle radii (0 = per contact)")
    tension: Literal["envelope", "cutoff"] = Field(
        "envelope", description="a tensile normal force: 'envelope' lowers the strength along "
        "the Mohr–Coulomb line c + σ·tanφ (to 0 at its apex), as limit equilibrium and limit "
        "analysis do; 'cutoff' keeps the cohesion and takes no friction")
    normal_force: Literal["packing", "limit-equilibrium", "limit-columns"] = Field(
        "limit-columns", description="the normal force Fn′ on the surface: 'packing', the "
        "band-averaged contact forces as the DEM left them; 'limit-equilibrium', those "
        "changed as little as the sliding mass's force equilibrium at failure (shear = "
        "strength / F on every crossing) requires (geoslope_weights.limit_normal); "
        "'limit-columns', the same least change started from each column's vertical "
        "equilibrium at failure with the packing's vertical forces (its interslice shear "
        "kept, its horizontal squeeze dropped); a sequence that bounds no mass (graph-path's "
        "probes) keeps the packing's")
    column_m_alpha: float = Field(
        0.2, gt=0.0, description="'limit-columns': where Bishop's m_α = −(N′_y + tanφ/F S′_y) "
        "is below this the column's vertical equation hardly fixes N and the crossing starts "
        "from the packing's normal force, -")
    load_passing: Literal["run", "edge"] = Field(
        "run", description="'run': a run of yielded edges passes its net overload; "
        "'edge': each yielded edge passes its own (the paper's rule)")


def surface_lengths(positions: np.ndarray, ends: tuple[float, float] | None) -> np.ndarray:
    """(K,) length of surface (m) each crossing stands for, from arc positions (K,) in m.

    Each position takes the stretch between the midpoints to its neighbours along the
    surface; the first and last reach to ``ends`` (the arc positions of the surface's
    two ground crossings, any order) or, without them, half a gap beyond.
    The lengths sum to the span from the lower to the upper end.
    """
    k = len(positions)
    if k == 0:
        return np.zeros(0)
    order = np.argsort(positions, kind="stable")
    s = positions[order]
    if ends is None:
        gap0 = s[1] - s[0] if k > 1 else 0.0
        gap1 = s[-1] - s[-2] if k > 1 else 0.0
        lo, hi = s[0] - 0.5 * gap0, s[-1] + 0.5 * gap1
    else:
        lo, hi = min(min(ends), s[0]), max(max(ends), s[-1])
    cuts = np.r_[lo, 0.5 * (s[1:] + s[:-1]), hi]
    out = np.empty(k)
    out[order] = np.diff(cuts)
    return out


def band_average(positions: np.ndarray, values: np.ndarray, lengths: np.ndarray,
                 width: float) -> np.ndarray:
    """(K,) ``values`` (K,) averaged over a band of ``width`` (m) along the surface.

    Each entry becomes ℓ_k × Σ values / Σ ℓ over the entries whose arc position
    (K,) lies within width/2 of its own: a per-length average, so the band sums
    are conserved on a uniform spacing. ``width = 0`` returns ``values``.
    """
    if width <= 0.0 or len(positions) < 2:
        return np.asarray(values, np.float64).copy()
    order = np.argsort(positions, kind="stable")
    s = positions[order]
    cum_v = np.r_[0.0, np.cumsum(values[order])]
    cum_l = np.r_[0.0, np.cumsum(lengths[order])]
    lo = np.searchsorted(s, s - 0.5 * width, "left")
    hi = np.searchsorted(s, s + 0.5 * width, "right")
    out = np.empty(len(s))
    out[order] = (cum_v[hi] - cum_v[lo]) / np.maximum(cum_l[hi] - cum_l[lo], 1e-300) \
        * lengths[order]
    return out


def in_crack(points: np.ndarray, positions: np.ndarray, crest_end: float | None,
             scene: geoslope.Scene) -> np.ndarray:
    """(K,) bool: the crossings (K, 2) that stand in the scene's tension crack.

    Along the surface (arc positions (K,), m) the crack runs from its crest-side end down
    to where the surface first lies ``scene.tension_crack_depth`` (m) below the ground, as
    the limit-equilibrium surface ends at the crack's foot: the crossings between that
    point and `crest_end` (arc position of the crest-side ground crossing, m; None: the
    higher of the two extreme crossings). All False without a crack; where no crossing
    lies that deep, the crack reaches the deepest crossing (as
    `geoslope.SlipSurface.crack_depth`: the crack cuts the surface where it is deepest).
    """
    if scene.tension_crack_depth <= 0.0 or len(points) == 0:
        return np.zeros(len(points), bool)
    depth = scene.ground_y(points[:, 0]) - points[:, 1]
    if crest_end is None:
        lo, hi = np.argmin(positions), np.argmax(positions)
        crest_end = positions[hi] if points[hi, 1] >= points[lo, 1] else positions[lo]
    toward_crest = np.sign(crest_end - positions[np.argmax(depth)])
    along = positions * toward_crest  # grows toward the crest-side end
    deep = depth >= min(scene.tension_crack_depth, depth.max())
    return along > along[deep].max()


def crack_thrust_load(surface: geoslope.SlipSurface, scene: geoslope.Scene,
                      thickness: float) -> tuple[float, np.ndarray | None]:
    """The driving term of the water in the scene's tension crack, and where it acts.

    The thrust P_w = γ_w z_w² / 2 × thickness (N), z_w the filled fraction of the crack's
    depth on this surface (`geoslope.SlipSurface.crack_depth`), pushes horizontally toward
    the facing side at q, z_w / 3 above the crack's foot (`geoslope.SlipSurface.crack_foot`).
    Returns its E1-equivalent — (P_w h · S′) · arm, h = (facing, 0) — with the frame taken
    at q for a surface that rotates (a pivot: P_w × its arm about the centre, N·m) and at
    the foot for one that translates (a polyline: its component along S′ there, N), and the
    foot (2,) m. (0, None) without water or where the surface does not cut the ground.
    """
    foot = surface.crack_foot(scene) if scene.crack_water_depth > 0 else None
    if foot is None:
        return 0.0, None
    z_w = scene.tension_crack_water * surface.crack_depth(scene)
    q = foot + np.array([0.0, z_w / 3.0])
    s, _, arm = surface.frame((q if surface.pivot is not None else foot)[None, :])
    thrust = 0.5 * scene.gamma_water * z_w ** 2
    return float(thrust * thickness * scene.facing * s[0, 0] * arm[0]), foot


class Terms(NamedTuple):
    """Per crossing (K,) of a sequence: cohesive and friction moments c·ℓ·thickness·arm and
    tanφ·Fn′·arm (N m; N for a polyline; 0 in a crack), the sliding moment e1, and the
    masks crack, bonded, tension (the contact's own normal force is tensile)."""

    cohesive: np.ndarray
    friction: np.ndarray
    e1: np.ndarray
    crack: np.ndarray
    bonded: np.ndarray
    tension: np.ndarray


class MohrCoulombWeights(geoslope.WeightModel):
    """Contact forces against the macro Mohr–Coulomb strength (module docstring)."""

    name = "mohr-coulomb"
    description = ("Mohr–Coulomb weights: DEM contact forces against c·ℓ + tanφ·Fn′ of the "
                   "surface's share per contact; yielded runs carry their capacity")
    Params = MohrCoulombParams
    reads = ("i", "j", "fn", "fs", "bonded", "point", "normal", "contacts", "mass_particle",
             "crossings", "layers", "water_table", "tension_crack_depth", "tension_crack_water")
    writes = ("e1", "e2_pre", "e2_post", "e2_fixed", "e3", "tension")
    """E2pre the Mohr–Coulomb strength while intact, E2post the friction once yielded
    (softened), e2_fixed the residual cohesion once yielded, E3 yielded from the start."""

    def cohesion(self, scene: geoslope.Scene, points: np.ndarray) -> np.ndarray:
        """(K,) cohesion c (Pa) at the crossings (K, 2, m): their layer's. A subclass that
        changes c overrides this (docs/plugin-authoring.md, "Extending a built-in plugin");
        every term that uses c, the limit-equilibrium normal force too, then takes it."""
        return np.array([lay.material.cohesion for lay in scene.layers])[
            scene.layer_index(points)]

    def terms(self, state: geoslope.ParticleState, sequence: geoslope.EdgeSequence,
              surface: geoslope.SlipSurface, scene: geoslope.Scene) -> Terms:
        """The `Terms` of each crossing of `sequence` (module docstring)."""
        c, fc, points, s_dir, n_out, arm, e1 = crossed_contacts(state, sequence, surface)
        crossings = (surface.ground_crossings(scene) if sequence.crossings is None
                     else sequence.crossings)  # the path search's, when it recorded them
        ends = None if crossings is None else tuple(surface.arc_position(crossings))
        position = surface.arc_position(points)
        ell = surface_lengths(position, ends)
        layer = scene.layer_index(points)
        cohesion = self.cohesion(scene, points)
        tan_phi = np.array([lay.material.tan_phi for lay in scene.layers])[layer]
        bonded = state.bonded[c]
        cohesive_force = np.where(bonded, cohesion * ell * state.thickness, 0.0)
        width = self.params.normal_band * float(state.radius.mean())
        water = scene.pore_pressure(points) * ell * state.thickness
        normal = band_average(position, -np.einsum("ij,ij->i", fc, n_out) - water, ell, width)
        crack = in_crack(points, position, None if ends is None else ends[0], scene)
        e1 = np.where(crack, 0.0, e1)
        thrust, foot = crack_thrust_load(surface, scene, state.thickness)
        if foot is not None and not crack.all():
            rest = np.flatnonzero(~crack)
            e1[rest[np.argmin(np.hypot(*(points[rest] - foot).T))]] += thrust
        if self.params.normal_force != "packing" and sequence.in_mass.any():
            # balances the mass the sequence bounds; a probe bounding none (graph-path's
            # one-contact probes) keeps the packing's forces
            push = scene.crack_thrust * state.thickness if foot is not None else 0.0
            column = None
            if self.params.normal_force == "limit-columns":
                column = (band_average(position, fc[:, 1] + water * n_out[:, 1], ell, width),
                          self.params.column_m_alpha)
            normal = limit_normal(normal, cohesive_force, tan_phi, fc, s_dir, n_out, arm, ell,
                                  e1, water, np.array([scene.facing * push, 0.0]), ~crack,
                                  column)[0]
        if self.params.tension == "cutoff":
            normal = np.maximum(normal, 0.0)
        cohesive = cohesive_force * arm
        friction = tan_phi * normal * arm
        cohesive[crack], friction[crack] = 0.0, 0.0
        return Terms(cohesive, friction, e1, crack, bonded, state.fn[c] < 0)

    def weights(self, state: geoslope.ParticleState, sequence: geoslope.EdgeSequence,
                surface: geoslope.SlipSurface, scene: geoslope.Scene) -> geoslope.EdgeWeights:
        cohesive, friction, e1, crack, bonded, tension = self.terms(state, sequence, surface,
                                                                    scene)
        residual = self.params.residual_cohesion * cohesive
        # after yield the softening law scales the friction, not the residual cohesion:
        # their sum max(residual + friction, 0) split into a compressive friction part
        # and the cohesion a tensile normal force leaves
        return geoslope.EdgeWeights(
            e1=e1, e2_pre=np.maximum(cohesive + friction, 0.0),
            e2_post=np.maximum(friction, 0.0),
            e2_fixed=np.maximum(residual + np.minimum(friction, 0.0), 0.0),
            e3=~bonded | crack, tension=tension)


@geoslope.hookimpl
def register_weight_models():
    return [MohrCoulombWeights]
