"""The specimen box of the virtual laboratory (oedometer, biaxial and direct-shear tests).

A specimen is a box of the run's micro parameters packed by radius expansion, no
gravity, walls frictionless and as stiff as the particles. Stresses are wall
reactions over the wall lengths per metre of thickness, **compression positive**;
strains are changes of the box dimensions over the dimensions at the start of the
stage, compression positive. Walls move between chunks of DEM steps (the kernels
run the steps); a servo moves a wall by ``gain × (σ − σ_target) × L / (n k)`` per
chunk, n the number of particles touching it and k their contact stiffness.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from geoslope_dem.engine.model import DemModel, Physics
from geoslope_dem.engine.packing import expand, polygon_walls, random_disks
from geoslope_dem.slope import SlopeRun

BOX_WALLS = ["base", "right", "lid", "left"]


def lab_physics(physics: Physics) -> Physics:
    """`physics` with frictionless walls as stiff as the particles."""
    return dataclasses.replace(physics, wall_kn=physics.kn, wall_ks=physics.ks,
                               wall_friction=0.0)


def packed_box(run: SlopeRun, width: float, height: float, seed: int) -> DemModel:
    """A `width` × `height` m box (walls ``BOX_WALLS``) packed like `run`, no gravity.

    Walls are frictionless and as stiff as the particles (`lab_physics`).
    """
    poly = np.array([[0.0, 0.0], [width, 0.0], [width, height], [0.0, height]])
    xy, radius = random_disks(poly, run.rmin, run.rmax, run.porosity,
                              np.random.default_rng(seed))
    model = DemModel(xy, radius, lab_physics(run.physics), polygon_walls(poly), BOX_WALLS,
                     (0.0, 0.0), run.thickness)
    expand(model, radius)
    return model


def wall_stress(model: DemModel, names: list[str], axis: int, length: float) -> float:
    """Mean compressive stress (Pa) on the walls `names` along `axis` (0: x, 1: y).

    Half the sum of |reaction component| over the walls (walls only push), over
    `length` × thickness: for two opposite walls of a box, the stress between them.
    """
    react = model.wall_reactions()
    total = sum(abs(float(react[model.wall_names.index(nm), axis])) for nm in names)
    return 0.5 * total / (length * model.thickness)


def box_stresses(model: DemModel, width: float, height: float) -> tuple[float, float]:
    """(σxx, σyy) on the ``BOX_WALLS`` of a `width` × `height` m box (Pa), compression > 0."""
    return (wall_stress(model, ["right", "left"], 0, height),
            wall_stress(model, ["lid", "base"], 1, width))


def box_segments(x0: float, x1: float, y0: float, y1: float, overhang: float) -> np.ndarray:
    """(4, 2, 2) walls ``BOX_WALLS`` of the box [x0, x1] × [y0, y1] (m), each side longer by
    `overhang` at both ends so that the box stays closed while its sides move."""
    o = overhang
    return np.array([[[x0 - o, y0], [x1 + o, y0]], [[x1, y0 - o], [x1, y1 + o]],
                     [[x1 + o, y1], [x0 - o, y1]], [[x0, y1 + o], [x0, y0 - o]]])


def box_size(model: DemModel) -> tuple[float, float]:
    """(width, height) (m) between the ``BOX_WALLS`` of `model` (from their positions)."""
    seg = model.seg
    return float(seg[1, 0, 0] - seg[3, 0, 0]), float(seg[2, 0, 1] - seg[0, 0, 1])


def servo_speed(model: DemModel, wall: str, stress: float, target: float, length: float,
                steps: int, gain: float = 0.5) -> float:
    """Speed (m/s) of `wall` towards the specimen over the next `steps` steps, positive when
    `stress` (Pa) is below `target`: it covers ``gain × (target − stress) × length × thickness
    / (n k)``, n the particles touching the wall and k their contact stiffness, at most 5 %
    of the smallest radius."""
    q = model.wall_names.index(wall)
    touching = np.count_nonzero(model.fwall[:, q, 0] != 0.0) or \
        np.count_nonzero(model.fwall[:, q, 1] != 0.0)
    k = model.physics.kn * model.physics.wall_kn / (model.physics.kn + model.physics.wall_kn)
    du = gain * (target - stress) * length * model.thickness / (max(touching, 1) * k)
    cap = 0.05 * float(model.rad.min())
    return float(np.clip(du, -cap, cap)) / (steps * model.dt)


def check_converged(what: str, value: float, tol: float, max_steps: int, test: str) -> None:
    """Raise ValueError naming the test, the quantity, `tol` and `max_steps` if not value < tol."""
    if not value < tol:
        raise ValueError(f"{test}: {what} {value:.3g} not below tol = {tol:g} within "
                         f"max_steps = {max_steps}; raise max_steps or tol")


def fitted_strain(x0: np.ndarray, x: np.ndarray) -> tuple[float, float]:
    """(εxx, εyy) of the particles' displacement from `x0` to `x` ((N, 2) m), least squares
    of each displacement component against its coordinate; compression positive. Leaves out
    the compliance of the wall contacts."""
    c = x0 - x0.mean(axis=0)
    slope = np.einsum("nd,nd->d", c, x - x0) / np.einsum("nd,nd->d", c, c)
    return -float(slope[0]), -float(slope[1])
