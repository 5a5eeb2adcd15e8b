"""In-situ specimens: blocks cut out of a settled slope packing and sheared in the biaxial
test (docs/validation.md, "The slope's own material: in-situ specimens").

A calibration measures c, φ, E on lab specimens, each consolidated isotropically and bonded
at its σ3 (`geoslope_dem.lab.biaxial`); the slope's packing is settled under gravity and
bonded at rest, with another fabric and density. An in-situ block keeps what the slope
has: the particles whose centres lie in a rectangle `Cut` (m) of the state, with their
masses, every pair's shear force, rolling moment and bond (NBS, SBS) as the state has them
and no bond added. The lab's servo walls (`lab.box`, frictionless, as stiff as the
particles) are put on it touching its outermost particles, gravity is off, and each copy is
consolidated to σ3 and sheared as the calibration's biaxial test does (`biaxial_test` with
no new bonds), or sheared from the stress it carried (at rest). Compression positive,
stresses Pa. The cut costs strength of its own — the rim lost its bonds to the outside
and is rough against a flat wall (on the paper case about half the peak deviator at ≈ 185
disks) —, so an in-situ block is compared with a block cut the same way from a lab
specimen.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import geoslope
from geoslope_dem.engine.model import DemModel, Physics, rolling_moments
from geoslope_dem.lab.biaxial import Biaxial, biaxial
from geoslope_dem.lab.box import BOX_WALLS, box_segments, lab_physics
from geoslope_dem.slope import SlopeRun

__all__ = ["Cut", "InSitu", "crest_cuts", "depth_cuts", "stress_matched_cuts",
           "cut_block", "block_stress",
           "in_situ_biaxial"]

MIN_PARTICLES = 30
"""Fewer particles in a cut than this is no specimen (a biaxial test needs a packing)."""


@dataclass(frozen=True)
class Cut:
    """The rectangle [x0, x1] × [y0, y1] (m) of a packing that a block is cut along."""

    x0: float
    x1: float
    y0: float
    y1: float

    def __post_init__(self) -> None:
        if not (self.x1 > self.x0 and self.y1 > self.y0):
            raise ValueError(f"in-situ cut: expected x0 < x1 and y0 < y1 (m), got "
                             f"[{self.x0}, {self.x1}] × [{self.y0}, {self.y1}]")

    @property
    def area(self) -> float:
        """(m²)."""
        return (self.x1 - self.x0) * (self.y1 - self.y0)

    def inside(self, xy: np.ndarray) -> np.ndarray:
        """(N,) bool: the points `xy` ((N, 2) m) inside the rectangle (edges included)."""
        x, y = np.asarray(xy, float).T
        return (x >= self.x0) & (x <= self.x1) & (y >= self.y0) & (y <= self.y1)


@dataclass(frozen=True)
class InSitu:
    """The biaxial tests of in-situ blocks.

    cuts : where each test's block was cut (one per test, or one for all). stress : per
    cut, (σxx, σyy) (Pa) it carried in the slope (`block_stress`). particles, bonds : per
    cut, disks and intact bonds in its block. biaxial : the tests at each σ3 and their
    Mohr–Coulomb fit (peak c Pa, φ deg; E Pa).
    """

    cuts: tuple[Cut, ...]
    stress: tuple[tuple[float, float], ...]
    particles: tuple[int, ...]
    bonds: tuple[int, ...]
    biaxial: Biaxial


def crest_cuts(scene: geoslope.Scene, width: float, height: float, count: int,
               depth: float, margin: float) -> list[Cut]:
    """`count` cuts of `width` × `height` m side by side in the body behind the crest, their
    tops `depth` m below the crest level, the first `margin` m behind the crest and the last
    at least `margin` m from the domain's far side (ValueError if they do not fit)."""
    top = float(scene.crest[1]) - depth
    away = 1.0 if scene.crest[0] > scene.toe[0] else -1.0  # from the crest into the body
    far = (scene.xmax if away > 0 else scene.xmin) - away * margin
    room = away * (far - float(scene.crest[0])) - margin
    if count < 1 or count * width > room or top - height < scene.base:
        raise ValueError(f"in-situ cuts: {count} of {width} × {height} m, {depth} m deep, "
                         f"do not fit behind the crest ({room:.2f} m of room, base "
                         f"{scene.base} m)")
    gap = (room - count * width) / max(count - 1, 1)
    starts = [float(scene.crest[0]) + away * (margin + k * (width + gap)) for k in range(count)]
    return [Cut(min(s, s + away * width), max(s, s + away * width), top - height, top)
            for s in starts]


def depth_cuts(scene: geoslope.Scene, x0: float, width: float, height: float,
               depths: list[float]) -> list[Cut]:
    """Cuts of `width` × `height` m starting at x = `x0`, centred at `depths` (m) below the
    ground at their middle (`Scene.ground_y`); ValueError if one leaves the ground or
    reaches below the base."""
    ground = float(scene.ground_y(x0 + 0.5 * width))
    cuts = [Cut(x0, x0 + width, ground - d - 0.5 * height, ground - d + 0.5 * height)
            for d in depths]
    for c in cuts:
        top = float(np.min(scene.ground_y(np.array([c.x0, c.x1]))))
        if c.y1 > top or c.y0 < scene.base:
            raise ValueError(f"in-situ cut {c}: leaves the ground (top {top:.2f} m) or "
                             f"reaches below the base {scene.base} m")
    return cuts


def stress_matched_cuts(state: geoslope.ParticleState, scene: geoslope.Scene, x0: float,
                        width: float, height: float, pressures: list[float],
                        step: float = 0.1) -> list[Cut]:
    """One `depth_cuts` cut per pressure (Pa): the one whose in-situ mean stress
    (σxx + σyy) / 2 (`block_stress`) is nearest to it, over centre depths from half the
    height down in `step`s (m)."""
    ground = float(scene.ground_y(x0 + 0.5 * width))
    depths = np.arange(0.5 * height, ground - scene.base - 0.5 * height - 1e-9, step)
    if not len(depths):
        raise ValueError(f"in-situ cuts: {height} m does not fit between ground and base")
    cuts = depth_cuts(scene, x0, width, height, list(depths))
    mean = np.array([0.5 * sum(block_stress(state, c)) for c in cuts])
    return [cuts[int(np.argmin(np.abs(mean - p)))] for p in pressures]


def cut_block(state: geoslope.ParticleState, physics: Physics, cut: Cut) -> DemModel:
    """The particles of `state` whose centres lie in `cut`, as a lab specimen: masses,
    shear forces, rolling moments (``extras["rolling"]``), bonds and their NBS, SBS as in
    the state, no bond added; velocities zero, no gravity; the walls ``BOX_WALLS`` touching
    the outermost particles, `physics` with the lab's walls (`lab.lab_physics`).
    ValueError for a packing whose particles carry their own friction (layers), a fixed
    particle in the cut, or fewer than `MIN_PARTICLES` in it."""
    if "particle_friction" in state.extras:
        raise ValueError("in-situ block: the packing's particles carry their own friction "
                         "(extras['particle_friction'], layers); a block of one material "
                         "is needed")
    keep = cut.inside(state.xy)
    if keep.sum() < MIN_PARTICLES:
        raise ValueError(f"in-situ cut {cut}: {int(keep.sum())} particles, expected at "
                         f"least {MIN_PARTICLES}")
    if np.any(state.fixed[keep]):
        raise ValueError(f"in-situ cut {cut}: holds fixed particles; cut elsewhere")
    xy, r = state.xy[keep], state.radius[keep]
    lo, hi = (xy - r[:, None]).min(axis=0), (xy + r[:, None]).max(axis=0)
    walls = box_segments(lo[0], hi[0], lo[1], hi[1], 0.25 * float(np.min(hi - lo)))
    model = DemModel(xy, r, lab_physics(physics), walls, BOX_WALLS, (0.0, 0.0),
                     state.thickness)
    model.set_mass(state.mass[keep])
    index = np.cumsum(keep) - 1
    both = keep[state.i] & keep[state.j]
    moment = rolling_moments(state)
    model.set_pairs(index[state.i[both]], index[state.j[both]], state.fs[both],
                    moment[both], state.bonded[both], state.nbs[both], state.sbs[both])
    return model


def block_stress(state: geoslope.ParticleState, cut: Cut) -> tuple[float, float]:
    """(σxx, σyy) (Pa, compression > 0) the packing carries in `cut`: the Love–Weber mean
    Σ f ⊗ l / (area × thickness) over the contacts whose points lie in it, f the contact
    force on j, l = x_j − x_i."""
    c = cut.inside(state.point)
    n = state.normal[c]
    t = np.column_stack([-n[:, 1], n[:, 0]])
    f = state.fn[c][:, None] * n + state.fs[c][:, None] * t
    arm = state.xy[state.j[c]] - state.xy[state.i[c]]
    sigma = np.einsum("ka,kb->ab", f, arm) / (cut.area * state.thickness)
    return float(sigma[0, 0]), float(sigma[1, 1])


def in_situ_biaxial(state: geoslope.ParticleState, physics: Physics, cuts: list[Cut],
                    pressures: list[float] | None, max_steps: int = 200_000,
                    **kw) -> InSitu:
    """Biaxial tests of blocks `cut_block` cuts out of `state` at each σ3 of `pressures`
    (Pa, at least 2): one cut's block at every σ3, or (as many cuts as pressures) each
    cut's block at its own σ3 — blocks from the depths whose stress is that σ3, as a lab
    specimen is bonded at its σ3 —, each consolidated isotropically to σ3. `pressures`
    None (at rest, at least 2 cuts): each block re-consolidated to the (σxx, σyy) it
    carried in the slope (`block_stress`) and sheared at σ3 = that σxx, so that no stress
    path but the test's own goes through its bonds. Only the block's own bonds; sheared
    as `lab.biaxial.biaxial_test` does with `physics` (the micro parameters the slope has,
    e.g. those the DEM references restart it with), at most `max_steps` to consolidate;
    keyword arguments go to it."""
    stress = [block_stress(state, c) for c in cuts]
    if pressures is None:
        if len(cuts) < 2 or min(min(s) for s in stress) <= 0.0:
            raise ValueError(f"in-situ at rest: expected at least 2 cuts in compression, "
                             f"got (σxx, σyy) {stress} Pa")
        pressures, axial = [s[0] for s in stress], [s[1] for s in stress]
    else:
        axial = None
    if len(cuts) not in (1, len(pressures)):
        raise ValueError(f"in-situ cuts: expected 1 or one per pressure ({len(pressures)}), "
                         f"got {len(cuts)}")
    blocks = [cut_block(state, physics, c) for c in cuts]
    blocks = blocks * len(pressures) if len(blocks) == 1 else blocks
    tests = biaxial(SlopeRun(physics=physics, max_steps=max_steps), 0.0, 0.0,
                    list(pressures), 0.0, 0.0, 0, consolidated=blocks, axial=axial, **kw)
    return InSitu(cuts=tuple(cuts), stress=tuple(stress),
                  particles=tuple(len(b.x) for b in blocks[:len(cuts)]),
                  bonds=tuple(int(b.bonded.sum()) for b in blocks[:len(cuts)]),
                  biaxial=tests)
