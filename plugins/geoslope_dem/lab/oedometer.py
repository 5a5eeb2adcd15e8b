"""Virtual oedometer: the elastic moduli of a bonded packing, measured on unloading.

A square box of the run's micro parameters is packed by radius expansion, pressed
by its lid to a vertical stress `pressure` between rigid, frictionless sides (no
gravity), bonded, then unloaded by a small vertical strain. The changes of the lid
and side-wall stresses over the measured strain give, in plane strain,

    M = Δσyy / Δεyy             constrained modulus (Pa)
    λ = Δσxx / Δσyy = ν/(1 − ν)  lateral stress ratio
    E = M (1 + ν)(1 − 2ν)/(1 − ν)

Unloading is the path the soil behind a slope face takes when its walls go, so
these are the moduli that set the face's elastic relief. The strain is the slope
of the particles' vertical displacement against height (least squares), which
leaves out the compliance of the wall contacts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import geoslope
from geoslope_dem.engine.model import DemModel
from geoslope_dem.engine.packing import polygon_walls
from geoslope_dem.lab.box import BOX_WALLS, box_stresses, check_converged, fitted_strain, packed_box
from geoslope_dem.slope import SlopeRun

__all__ = ["BOX_WALLS", "Moduli", "box_moduli", "oedometer_moduli", "relief_scale"]


@dataclass(frozen=True)
class Moduli:
    """Elastic moduli of a packing, per metre of thickness: `young` E, `constrained` M and
    `pressure` (σyy when the bonds went in) in Pa; `poisson` ν and `lateral_ratio` λ."""

    young: float
    poisson: float
    constrained: float
    lateral_ratio: float
    pressure: float
    n_particles: int


def _set_lid(model: DemModel, width: float, height: float) -> None:
    poly = np.array([[0.0, 0.0], [width, 0.0], [width, height], [0.0, height]])
    model.set_walls(polygon_walls(poly), BOX_WALLS)


def box_moduli(model: DemModel, width: float, height: float, pressure: float, nbs: float,
               sbs: float, strain: float = 2e-4, load_step: float = 1e-3, tol: float = 1e-5,
               max_steps: int = 200_000) -> Moduli:
    """Oedometer test of `model`, whose walls are ``BOX_WALLS`` of a `width` × `height` m box.

    The lid is lowered in steps of `load_step` × height until σyy ≥ `pressure` (Pa), every
    touching pair is bonded with `nbs`, `sbs` (N), and the lid is raised by `strain` × the
    height; each stage cycles to the unbalanced-force ratio `tol`. Walls are frictionless.
    """
    if not 0.0 < strain < 0.01:
        raise ValueError(f"oedometer strain: expected 0 < strain < 0.01, got {strain}")
    if not pressure > 0.0:
        raise ValueError(f"oedometer pressure: expected > 0 Pa, got {pressure}")
    model.set_friction(None, wall_friction=0.0)
    model.set_gravity((0.0, 0.0))
    h = height
    while box_stresses(model, width, h)[1] < pressure:
        if h < 0.8 * height:
            raise ValueError(f"oedometer: {pressure:g} Pa not reached at 20 % strain")
        h -= load_step * height
        _set_lid(model, width, h)
        # until the lid first touches there are no forces, and the ratio is undefined
        model.cycle_to_equilibrium(tol, max_steps, desc="oedometer load")
    ratio, _ = model.cycle_to_equilibrium(tol, max_steps, desc="oedometer load")
    check_converged("unbalanced-force ratio", ratio, tol, max_steps, "oedometer load")
    model.bond_touching(nbs, sbs)
    sxx0, syy0 = box_stresses(model, width, h)
    x0 = model.x.copy()
    _set_lid(model, width, h * (1.0 + strain))
    ratio, _ = model.cycle_to_equilibrium(tol, max_steps, desc="oedometer unload")
    check_converged("unbalanced-force ratio", ratio, tol, max_steps, "oedometer unload")
    sxx1, syy1 = box_stresses(model, width, h * (1.0 + strain))
    eyy = -fitted_strain(x0, model.x)[1]
    m = (syy0 - syy1) / eyy
    lam = (sxx0 - sxx1) / (syy0 - syy1)
    nu = lam / (1.0 + lam)
    return Moduli(young=m * (1 + nu) * (1 - 2 * nu) / (1 - nu), poisson=nu, constrained=m,
                  lateral_ratio=lam, pressure=syy0, n_particles=len(model.x))


def oedometer_moduli(run: SlopeRun, seed: int, nbs: float, sbs: float, size: float = 4.0,
                     pressure: float = 50e3, strain: float = 2e-4, tol: float = 1e-5) -> Moduli:
    """`box_moduli` of a `size` × `size` m box packed like `run` (`lab.packed_box`, seeded)."""
    model = packed_box(run, size, size, seed)
    return box_moduli(model, size, size, pressure, nbs, sbs, strain, tol=tol,
                      max_steps=run.max_steps)


def relief_scale(state: geoslope.ParticleState, scene: geoslope.Scene, moduli: Moduli) -> float:
    """Elastic scale of a slope face's relief when its walls go, γ H² (1 − ν²) / E (m).

    γ is the packing's weight over the soil polygon's area (N/m³), H the slope height;
    the lateral stress ratio is taken as 1, so it bounds K0 γ H² (1 − ν²) / E from above.
    """
    gamma = float(np.linalg.norm(state.weight.sum(axis=0))) / (
        geoslope.polygon_area(scene.polygon()) * state.thickness)
    return gamma * scene.height**2 * (1.0 - moduli.poisson**2) / moduli.young
