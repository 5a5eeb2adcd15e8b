"""Direct tension test: a bonded specimen pulled apart by its end rows.

A specimen consolidated by `lab.biaxial.specimens` is bonded (every touching pair), given
its shearing micro parameters, and the particles within `grip` of its top and bottom are
fixed (the grips). With the walls moved clear, it relaxes to equilibrium with the grips
held (its confinement released); then the top grip is moved up by a constant axial strain
rate (the inertial number I = ε̇ d sqrt(ρ / σ_ref), σ_ref = NBS / (d · thickness), the
bond's own stress scale) while the bottom one is held. The axial stress is the force the
specimen pulls the top grip with over its width × thickness, **tension positive** here;
the tensile strength σt is its peak, averaged over `smoothing` axial strain as the
biaxial test's peak is.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np

from geoslope_dem.engine.model import DemModel, Physics
from geoslope_dem.lab.box import box_segments, lab_physics


@dataclass(frozen=True)
class TensionTest:
    """strain (K,) axial extension (-), stress (K,) axial tension (Pa); strength: peak
    tension σt (Pa); bonds installed, broken by the end; residual: the axial stress after
    the confinement was released, before pulling (Pa, tension positive)."""

    strain: np.ndarray
    stress: np.ndarray
    strength: float
    residual: float
    bonds: int
    broken: int


def tension_test(specimen: DemModel, physics: Physics, nbs: float, sbs: float,
                 grip: float | None = None, max_strain: float = 0.01,
                 inertial_number: float = 1e-4, smoothing: float = 2.5e-4,
                 tol: float = 1e-4, max_steps: int = 200_000, chunk: int = 1) -> TensionTest:
    """Direct tension test of a copy of `specimen` (a consolidated box): bonds NBS `nbs`,
    SBS `sbs` (N), then `physics` (`lab.lab_physics` applied); grips the particles within
    `grip` (m; default 2 r_max) of the top and bottom; pulled up to `max_strain`, the grip
    moved every `chunk` steps (a fixed particle is moved, not accelerated: each move is a
    jump of ε̇ × chunk × the specimen's length)."""
    if not nbs > 0.0:
        raise ValueError(f"tension test nbs: expected > 0 N (a bonded specimen), got {nbs}")
    model = copy.deepcopy(specimen)
    bonds = model.bond_touching(nbs, sbs)
    model.set_physics(lab_physics(physics))
    y = model.x[:, 1]
    low, high = float((y - model.rad).min()), float((y + model.rad).max())
    grip = 2.0 * float(model.rad.max()) if grip is None else grip
    top, bottom = y > high - grip, y < low + grip
    model.free = ~(top | bottom)
    x0, x1 = float((model.x[:, 0] - model.rad).min()), float((model.x[:, 0] + model.rad).max())
    far = high - low
    model.set_walls(box_segments(x0 - far, x1 + far, low - far, high + far, 0.0),
                    list(model.wall_names))
    model.cycle_to_equilibrium(tol, max_steps, desc="tension test: confinement released")
    width, length = x1 - x0, high - low
    d = 2.0 * float(model.rad.mean())
    rate = inertial_number * model.dt / (d * np.sqrt(physics.density * d * model.thickness
                                                     / nbs))  # ε per step
    broken0 = model.broken

    def pull() -> float:
        return -float(model.f[top, 1].sum()) / (width * model.thickness)

    rec = [(0.0, pull())]
    n = int(np.ceil(max_strain / (rate * chunk)))
    for k in range(1, n + 1):
        model.x[top, 1] += rate * chunk * length
        model.cycle(chunk)
        rec.append((k * rate * chunk, pull()))
    strain, stress = np.array(rec).T
    window = np.ones(max(1, round(smoothing / (rate * chunk))))
    window /= window.size
    return TensionTest(strain=strain, stress=stress,
                       strength=float(np.convolve(stress, window, mode="same").max()),
                       residual=float(stress[0]), bonds=bonds, broken=model.broken - broken0)
