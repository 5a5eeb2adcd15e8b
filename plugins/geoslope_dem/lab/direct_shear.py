"""Virtual direct-shear test of a bonded packing.

A `length` × `height` box of the run's micro parameters (`geoslope_dem.lab.box`) is split
at mid-height into a lower and an upper half box. The lid is servo-controlled to the
normal stress σn, every touching pair is bonded, and the lower box (base, its two side
walls and the rim on top of its left wall) then moves in +x at a constant speed while
the upper box (its side walls and the rim under its right wall, which close the gaps
the shift opens) stays and the lid keeps σn. Stresses are over the nominal area
`length` × thickness, compression positive: σ = lid reaction, τ = the net x-force of
the particles on the upper box. Per test: the peak (σ, τ) at the largest τ and the
residual (σ, τ) averaged over the last `residual_fraction` of the shift; over the tests,
Mohr–Coulomb fits τ = c + σ tan φ (`lab.fit_shear`).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np

from geoslope_dem.engine.model import DemModel
from geoslope_dem.lab.box import check_converged, packed_box, servo_speed
from geoslope_dem.lab.envelope import MohrCoulomb, fit_shear
from geoslope_dem.slope import SlopeRun

LOWER = ("base", "lower_left", "lower_right", "lower_rim")
UPPER = ("upper_left", "upper_right", "upper_rim")


@dataclass(frozen=True)
class DirectShearTest:
    """One test at `normal` σn (Pa): records of the lower box's `shift` (m), `sigma` and `tau`
    (Pa) and the lid's `rise` (m, dilation > 0); `peak` and `residual` (σ, τ) (Pa)."""

    normal: float
    shift: np.ndarray
    sigma: np.ndarray
    tau: np.ndarray
    rise: np.ndarray
    peak: tuple[float, float]
    residual: tuple[float, float]
    bonds: int
    broken: int


@dataclass(frozen=True)
class DirectShear:
    """Direct-shear tests at several σn and the Mohr–Coulomb fits of their peak and
    residual states."""

    tests: tuple[DirectShearTest, ...]
    peak: MohrCoulomb
    residual: MohrCoulomb
    n_particles: int


def shear_box(length: float, height: float) -> tuple[np.ndarray, list[str]]:
    """Walls (W, 2, 2) (m) and names of the split box [0, length] × [0, height]."""
    o, ys = 0.25 * length, 0.5 * height
    walls = {"base": [[-o, 0.0], [length + o, 0.0]],
             "lower_left": [[0.0, -o], [0.0, ys]], "lower_right": [[length, -o], [length, ys]],
             "lower_rim": [[-0.5 * length, ys], [0.0, ys]],
             "upper_left": [[0.0, ys], [0.0, height + o]],
             "upper_right": [[length, ys], [length, height + o]],
             "upper_rim": [[length, ys], [1.5 * length, ys]],
             "lid": [[length + o, height], [-o, height]]}
    return np.array(list(walls.values())), list(walls)


def _stresses(model: DemModel, length: float) -> tuple[float, float]:
    """(σ, τ) (Pa) on the nominal shear plane."""
    react = model.wall_reactions()
    area = length * model.thickness
    fx = sum(float(react[model.wall_names.index(nm), 0]) for nm in UPPER)
    return float(react[model.wall_names.index("lid"), 1]) / area, fx / area


def direct_shear_test(model: DemModel, length: float, height: float, normal: float, nbs: float,
                      sbs: float, speed: float, max_shift: float = 0.1,
                      residual_fraction: float = 0.2, tol: float = 1e-4,
                      max_steps: int = 200_000, chunk: int = 20) -> DirectShearTest:
    """Direct-shear test of a copy of `model` (a packed `length` × `height` m box).

    The lid consolidates to `normal` (Pa) within 1 % and the unbalanced-force ratio `tol`
    (at most `max_steps`); touching pairs are bonded with `nbs`, `sbs` (N; none if both
    are 0); the lower box then moves at `speed` (m/s) up to `max_shift` × `length`.
    """
    if not normal > 0.0:
        raise ValueError(f"direct shear normal stress: expected > 0 Pa, got {normal}")
    if not 0.0 < max_shift < 0.5:
        raise ValueError(f"direct shear max_shift: expected 0 < max_shift < 0.5, got "
                         f"{max_shift}")
    model = copy.deepcopy(model)
    seg, names = shear_box(length, height)
    model.set_walls(seg, names)
    lid = names.index("lid")
    steps, ratio, off = 0, np.inf, np.inf
    while not (off < 0.01 and ratio < tol):
        if steps >= max_steps:
            test = f"direct shear consolidation to {normal:g} Pa"
            check_converged("unbalanced-force ratio", ratio, tol, max_steps, test)
            check_converged("relative stress error", off, 0.01, max_steps, test)
        sigma = _stresses(model, length)[0]
        off = abs(sigma / normal - 1.0)
        model.set_wall_velocity({"lid": (0.0, -servo_speed(model, "lid", sigma, normal,
                                                          length, chunk))})
        ratio = model.cycle(chunk)
        steps += chunk
    bonds = model.bond_touching(nbs, sbs) if nbs > 0.0 or sbs > 0.0 else 0
    broken0 = model.broken
    model.set_wall_velocity({nm: (speed, 0.0) for nm in LOWER})
    x_base, y_lid = model.seg[0, 0, 0], model.seg[lid, 0, 1]
    n = int(np.ceil(max_shift * length / (speed * model.dt * chunk)))
    rec = np.zeros((n + 1, 4))  # shift, σ, τ, rise
    rec[0, 1:3] = _stresses(model, length)
    for k in range(1, n + 1):
        sigma = _stresses(model, length)[0]
        model.set_wall_velocity({"lid": (0.0, -servo_speed(model, "lid", sigma, normal,
                                                          length, chunk))})
        model.cycle(chunk)
        rec[k] = (model.seg[0, 0, 0] - x_base, *_stresses(model, length),
                  model.seg[lid, 0, 1] - y_lid)
    shift, sig, tau, rise = rec.T
    kp = int(np.argmax(tau))
    tail = shift >= (1.0 - residual_fraction) * shift[-1]
    return DirectShearTest(normal=normal, shift=shift, sigma=sig, tau=tau, rise=rise,
                           peak=(float(sig[kp]), float(tau[kp])),
                           residual=(float(sig[tail].mean()), float(tau[tail].mean())),
                           bonds=bonds, broken=model.broken - broken0)


def direct_shear(run: SlopeRun, nbs: float, sbs: float, normals: list[float], length: float,
                 height: float, seed: int, inertial_number: float = 5e-4,
                 **kw) -> DirectShear:
    """`direct_shear_test` at each of `normals` (Pa, at least 2) on one packing of `run`.

    The shift speed v keeps the inertial number I = (v / height) d sqrt(ρ / σn) at the
    lowest σn at `inertial_number`; keyword arguments go to `direct_shear_test`.
    """
    if len(normals) < 2:
        raise ValueError(f"direct shear normals: need at least 2, got {len(normals)}")
    if not 0.0 < inertial_number <= 1e-2:
        raise ValueError(f"direct shear inertial_number: expected 0 < I <= 1e-2, got "
                         f"{inertial_number}")
    model = packed_box(run, length, height, seed)
    diameter = 2.0 * float(model.rad.mean())
    speed = inertial_number * height / (diameter * np.sqrt(run.physics.density / min(normals)))
    tests = tuple(direct_shear_test(model, length, height, p, nbs, sbs, speed,
                                    max_steps=run.max_steps, **kw) for p in normals)
    peak, res = np.array([t.peak for t in tests]).T, np.array([t.residual for t in tests]).T
    return DirectShear(tests=tests, peak=fit_shear(*peak), residual=fit_shear(*res),
                       n_particles=len(model.x))
