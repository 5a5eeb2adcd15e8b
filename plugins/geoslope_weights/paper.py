"""The paper's weight model (docs/method.md §5a, paper Eq. 9–18): E1, E2pre, E2post, E3.

For the contact k crossed by a sequence, Fc is the force the bed particle exerts
on the mass particle. The state's force on j from i is
`geoslope.contact_force_vectors` (``fn·n + fs·t``, t = (-n_y, n_x), compression
pushing j away from i); Fc is that force when the mass particle is j and its
opposite when it is i. With S′, N′ and the arm from
``surface.frame(contact point)`` (S′ in the sliding direction, N′ out of the
mass into the bed, arm = |p − O| for circles, 1 for polylines):

- E1 = −(Fc · S′) · arm, positive when the contact holds the mass back;
- E2pre = |E1| · Qs in compression (fn ≥ 0), |E1| · min(Qs, Qn) in tension
  (fn < 0), with Qs = SBS/|fs| and Qn = NBS/|fn|, the factors by which the
  contact's load can grow before the bond fails in shear or in tension;
- E2post = tanφ · Fn′ · arm with Fn′ = max(−Fc · N′, 0): a bed that pushes on the
  mass pushes along −N′, so the compressive normal force on the surface is −Fc·N′
  (the paper writes Fn′ = Fc·N′ with the opposite sign of N′); E2post = 0 in tension
  (fn < 0) and when Fc pulls the mass toward the bed;
- E3 = 1 (broken from the start) for unbonded contacts.

Zero-force guard: Qs and Qn are capped at ``max_strength_ratio`` (a force of
exactly 0 would make them infinite). A contact whose force is below
strength/max_strength_ratio is thus an edge that needs its load multiplied by
``max_strength_ratio`` to break, not an unbreakable one; an edge with E1 = 0 gets
E2pre = 0 and breaks as soon as load is passed to it.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

import geoslope
from geoslope_weights.crossed_contacts import crossed_contacts


class PaperWeightsParams(geoslope.PluginParams):
    impact_factor: float = Field(2.0, gt=0.0,
                                 description="multiplier on passed-on load for the breakage "
                                             "check (paper §4.2.1), -")
    friction: Literal["macro", "particle"] = Field(
        "macro", description="tanφ after break: 'macro' = the layer's calibrated tanφ "
                             "(paper Eq. 18), 'particle' = particle_friction μp")
    particle_friction: float = Field(0.1, ge=0.0,
                                     description="particle friction coefficient μp (-), "
                                                 "used when friction = 'particle'")
    max_strength_ratio: float = Field(1e3, gt=0.0,
                                      description="cap on Qs = SBS/|fs| and Qn = NBS/|fn| "
                                                  "(guards zero forces), -")


def strength_ratio(strength: np.ndarray, force: np.ndarray, cap: float) -> np.ndarray:
    """min(strength / |force|, cap), elementwise (cap where the force is 0)."""
    f = np.abs(force)
    q = np.full(f.shape, float(cap))
    nz = f > 0
    q[nz] = np.minimum(strength[nz] / f[nz], cap)
    return q


class PaperWeights(geoslope.WeightModel):
    """E1, E2 before/after the bond breaks and E3 as in the paper (module docstring)."""

    name = "paper"
    description = "The paper's weights: E1 sliding moment, E2 anti-sliding before/after break, E3"
    Params = PaperWeightsParams
    reads = ("i", "j", "fn", "fs", "nbs", "sbs", "bonded", "point", "normal", "contacts",
             "mass_particle", "layers")
    writes = ("e1", "e2_pre", "e2_post", "e3", "tension")

    def tan_phi(self, scene: geoslope.Scene, points: np.ndarray) -> np.ndarray:
        """(K,) friction coefficient after break at the points: layer macro tanφ, or μp."""
        if self.params.friction == "particle":
            return np.full(len(points), self.params.particle_friction)
        per_layer = np.array([layer.material.tan_phi for layer in scene.layers])
        return per_layer[scene.layer_index(points)]

    def weights(self, state: geoslope.ParticleState, sequence: geoslope.EdgeSequence,
                surface: geoslope.SlipSurface, scene: geoslope.Scene) -> geoslope.EdgeWeights:
        c, fc, points, _, n_out, arm, e1 = crossed_contacts(state, sequence, surface)
        fn = state.fn[c]
        tension = fn < 0
        cap = self.params.max_strength_ratio
        q = strength_ratio(state.sbs[c], state.fs[c], cap)
        q = np.where(tension, np.minimum(q, strength_ratio(state.nbs[c], fn, cap)), q)
        fn_surface = np.maximum(-np.einsum("ij,ij->i", fc, n_out), 0.0)
        e2_post = np.where(tension, 0.0, self.tan_phi(scene, points) * fn_surface * arm)
        return geoslope.EdgeWeights(e1=e1, e2_pre=np.abs(e1) * q, e2_post=e2_post,
                                    e3=~state.bonded[c], tension=tension)


@geoslope.hookimpl
def register_weight_models():
    return [PaperWeights]
