"""The packing's stress field at reduced strength: the contact forces of the limit state
(docs/method.md §1, "Stress state").

A settled packing carries at-rest contact forces: their lateral stress ratio is the one its
settling left (0.4–0.95 behind the crest of the paper case, 2.7 under its toe), not the one of
a slope at the point of failure. `relaxed_state` restarts the DEM from the settled state with
its strengths divided by F (`geoslope_dem.reference.reduction.Reduction`, mode "strength")
and cycles it to equilibrium: where the reduced strength is exceeded, contacts slide and bonds
break and the load moves to where strength is left, as the stresses of a strength-reduced
finite-element analysis do. The returned state carries those forces with the *full* micro
strengths and the settled state's bonds (a pair bonded at rest stays bonded), so that a
weight model reading the scene's c, φ scores the material's strength against the limit
state's load. `limit_state` picks F: the DEM strength reduction's last stable trial.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

import geoslope
from geoslope_dem.engine.model import DemModel
from geoslope_dem.params import ReductionParams
from geoslope_dem.reference.reduction import Reduction, reduction_factor


def pair_index(state: geoslope.ParticleState, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """(K,) index of each pair (i, j) (K,) among `state`'s contacts, -1 where it is none."""
    n = state.n_particles
    rest = state.i.astype(np.int64) * n + state.j
    key = np.asarray(i, np.int64) * n + np.asarray(j, np.int64)
    if not len(rest):
        return np.full(len(key), -1)
    order = np.argsort(rest)
    pos = order[np.minimum(np.searchsorted(rest, key, sorter=order), len(rest) - 1)]
    return np.where(rest[pos] == key, pos, -1)


def relaxed_state(state: geoslope.ParticleState, red: Reduction, factor: float
                  ) -> geoslope.ParticleState:
    """`state` cycled to equilibrium (``red.tolerance``, at most ``red.steps``) with its
    strengths divided by `factor` (> 0), reported at full strength.

    Provenance records ``stress_state`` "limit", ``limit_factor`` F, ``limit_ratio`` (the
    unbalanced-force ratio reached), ``limit_steps`` and ``limit_bonds_broken`` (bonds the
    reduced strength broke, restored in the returned state). ValueError if `factor` <= 0 or
    the mode is not "strength".
    """
    if not factor > 0.0:
        raise ValueError(f"limit_factor: expected F > 0, got {factor}")
    if red.mode != "strength":
        raise ValueError(f"stress_state limit: the reduction's mode must be 'strength', "
                         f"got {red.mode!r}")
    model = DemModel.from_state(state, red.physics)
    model.reduce_strength(factor)
    ratio, steps = model.cycle_to_equilibrium(red.tolerance, red.steps,
                                              desc=f"DEM limit state F={factor:.3f}")
    out = model.to_state({})
    at_rest = pair_index(state, out.i, out.j)
    known = at_rest >= 0
    k = np.maximum(at_rest, 0)
    bonded = known & state.bonded[k] if state.n_contacts else known
    # strengths at full: the settled state's where the pair was a contact, else × F back
    nbs = np.where(known, state.nbs[k], out.nbs * factor) if state.n_contacts else out.nbs
    sbs = np.where(known, state.sbs[k], out.sbs * factor) if state.n_contacts else out.sbs
    extras = dict(state.extras)
    if "rolling" in out.extras:
        extras["rolling"] = out.extras["rolling"]
    provenance = dict(state.provenance) | {
        "stress_state": "limit", "limit_factor": float(factor), "limit_ratio": float(ratio),
        "limit_steps": int(steps), "limit_bonds_broken": int((bonded & ~out.bonded).sum())}
    return replace(out, bonded=bonded, nbs=nbs, sbs=sbs, extras=extras, provenance=provenance)


def limit_state(state: geoslope.ParticleState, red: Reduction, params: ReductionParams
                ) -> geoslope.ParticleState:
    """`relaxed_state` at the last stable trial of the DEM strength reduction of `state`
    (`reduction_factor` with the bracket and precision of `params`): the largest F tried
    that did not slide. ValueError if the slope slides at every F tried."""
    _, trials = reduction_factor(state, red, params.start, params.step, params.max_factor,
                                 params.precision)
    stable = [t.factor for t in trials if not t.slid]
    if not stable:
        raise ValueError(f"stress_state limit: the packing slides at every F tried "
                         f"({min(t.factor for t in trials):.3f} and above); no stable "
                         "reduced state")
    return relaxed_state(state, red, max(stable))
