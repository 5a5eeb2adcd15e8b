"""Virtual biaxial test: plane-strain compression of a bonded packing.

A `width` × `height` box of the run's micro parameters (`geoslope_dem.lab`) is
consolidated isotropically to the confining pressure σ3 by servo-controlled walls,
every touching pair is bonded, and the platens (base and lid) then approach at a
constant axial strain per step while the side walls hold σxx = σ3 by servo. Compression
is positive: σ1 = σyy, σ3 = σxx, deviator q = σ1 − σ3, axial strain εa = 1 − h/h0 from
the platens, lateral strain εl = 1 − w/w0 from the side walls, volumetric εv = εa + εl.

Per test: peak deviator (maximum of q), residual deviator (mean q over the last
`residual_fraction` of the strain range), and the elastic constants of the initial
loading at 50 % of the peak, from the particles' fitted strains (`lab.fitted_strain`):
secant plane-strain modulus E' = q50 / εyy and ratio ν' = −εxx / εyy, turned into
the isotropic E = E' (1 − ν²), ν = ν' / (1 + ν') of plane strain (with σ3 held
constant, εyy = (1 − ν²) Δσ1 / E and εxx = −ν (1 + ν) Δσ1 / E).
Over the tests: Mohr–Coulomb fits of the peak and residual states (`lab.fit_principal`)
and the mean E, ν.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np

from geoslope_dem.lab import (
    BOX_WALLS,
    MohrCoulomb,
    box_segments,
    box_size,
    box_stresses,
    check_converged,
    fit_principal,
    fitted_strain,
    packed_box,
    servo_speed,
)
from geoslope_dem.model import DemModel
from geoslope_dem.slope import SlopeRun


@dataclass(frozen=True)
class BiaxialTest:
    """One biaxial test at `confining` σ3 (Pa).

    strain, sigma1, sigma3, volumetric : (K,) records of εa (-), σ1 = σyy and σ3 = σxx
        (Pa, measured on the walls), εv (-); compression > 0.
    peak, residual : (σ3, σ1) (Pa) at the largest deviator and averaged over the residual
        range. young (Pa), poisson : E and ν at 50 % of the peak deviator.
    bonds : bonds installed; broken : bonds broken by the end of the test.
    """

    confining: float
    strain: np.ndarray
    sigma1: np.ndarray
    sigma3: np.ndarray
    volumetric: np.ndarray
    peak: tuple[float, float]
    residual: tuple[float, float]
    young: float
    poisson: float
    bonds: int
    broken: int

    @property
    def deviator(self) -> np.ndarray:
        """(K,) q = σ1 − σ3 (Pa)."""
        return self.sigma1 - self.sigma3


@dataclass(frozen=True)
class Biaxial:
    """Biaxial tests at several σ3 with the Mohr–Coulomb fits of their peak and residual
    states; `young` (Pa) and `poisson` are the means over the tests."""

    tests: tuple[BiaxialTest, ...]
    peak: MohrCoulomb
    residual: MohrCoulomb
    young: float
    poisson: float
    n_particles: int


def _squeeze(model: DemModel, lateral: float, axial: float) -> None:
    """Side walls approach at `lateral` (m/s) each, platens at `axial` (m/s) each."""
    model.set_wall_velocity({"right": (-lateral, 0.0), "left": (lateral, 0.0),
                             "lid": (0.0, -axial), "base": (0.0, axial)})


def _consolidate(model: DemModel, pressure: float, tol: float, max_steps: int,
                 chunk: int) -> None:
    """Servo all four walls to σxx = σyy = `pressure` (Pa) within 1 % and the ratio `tol`."""
    steps, ratio, off = 0, np.inf, np.inf
    while not (off < 0.01 and ratio < tol):
        if steps >= max_steps:
            test = f"biaxial consolidation to {pressure:g} Pa"
            check_converged("unbalanced-force ratio", ratio, tol, max_steps, test)
            check_converged("relative stress error", off, 0.01, max_steps, test)
        w, h = box_size(model)
        sxx, syy = box_stresses(model, w, h)
        off = max(abs(sxx / pressure - 1.0), abs(syy / pressure - 1.0))
        _squeeze(model, 0.5 * servo_speed(model, "right", sxx, pressure, h, chunk),
                 0.5 * servo_speed(model, "lid", syy, pressure, w, chunk))
        ratio = model.cycle(chunk)
        steps += chunk
    _squeeze(model, 0.0, 0.0)


def biaxial_test(model: DemModel, width: float, height: float, confining: float, nbs: float,
                 sbs: float, max_strain: float = 0.05, strain_rate: float = 2e-6,
                 residual_fraction: float = 0.2, tol: float = 1e-4, max_steps: int = 200_000,
                 chunk: int = 20) -> BiaxialTest:
    """Biaxial test of a copy of `model`, a `width` × `height` m box with walls ``BOX_WALLS``.

    Consolidates to `confining` (Pa) until the stresses are within 1 % and the
    unbalanced-force ratio below `tol` (at most `max_steps`), bonds touching pairs with
    `nbs`, `sbs` (N; none if both are 0), then compresses at `strain_rate` axial strain
    per step up to `max_strain`, the side walls' servo updated every `chunk` steps.
    """
    if not confining > 0.0:
        raise ValueError(f"biaxial confining pressure: expected > 0 Pa, got {confining}")
    if not 0.0 < max_strain < 0.5:
        raise ValueError(f"biaxial max_strain: expected 0 < max_strain < 0.5, got {max_strain}")
    if not 0.0 < strain_rate < 1e-3:
        raise ValueError(f"biaxial strain_rate: expected 0 < rate < 1e-3 per step, "
                         f"got {strain_rate}")
    model = copy.deepcopy(model)
    model.set_walls(box_segments(0.0, width, 0.0, height, 0.25 * min(width, height)),
                    BOX_WALLS)
    _consolidate(model, confining, tol, max_steps, chunk)
    bonds = model.bond_touching(nbs, sbs) if nbs > 0.0 or sbs > 0.0 else 0
    broken0 = model.broken
    w0, h0 = box_size(model)
    x0 = model.x.copy()
    platen = 0.5 * strain_rate * h0 / model.dt
    n = int(np.ceil(max_strain / (strain_rate * chunk)))
    rec = np.zeros((n + 1, 6))  # εa, εl, σ1, σ3, fitted εxx, fitted εyy
    rec[0, 2:4] = box_stresses(model, w0, h0)[::-1]
    for k in range(1, n + 1):
        w, h = box_size(model)
        sxx, _ = box_stresses(model, w, h)
        _squeeze(model, 0.5 * servo_speed(model, "right", sxx, confining, h, chunk), platen)
        model.cycle(chunk)
        w, h = box_size(model)
        sxx, syy = box_stresses(model, w, h)
        rec[k] = (1.0 - h / h0, 1.0 - w / w0, syy, sxx, *fitted_strain(x0, model.x))
    ea, el, s1, s3, exx, eyy = rec.T
    q = s1 - s3
    kp = int(np.argmax(q))
    k50 = int(np.argmax(q >= 0.5 * q[kp]))
    dq = q[k50] - q[0]
    nu_ps = -exx[k50] / eyy[k50]
    nu = nu_ps / (1.0 + nu_ps)
    tail = ea >= (1.0 - residual_fraction) * ea[-1]
    return BiaxialTest(confining=confining, strain=ea, sigma1=s1, sigma3=s3, volumetric=ea + el,
                       peak=(float(s3[kp]), float(s1[kp])),
                       residual=(float(s3[tail].mean()), float(s1[tail].mean())),
                       young=float(dq / eyy[k50] * (1.0 - nu * nu)), poisson=float(nu),
                       bonds=bonds, broken=model.broken - broken0)


def biaxial(run: SlopeRun, nbs: float, sbs: float, pressures: list[float], width: float,
            height: float, seed: int, inertial_number: float = 1e-4, **kw) -> Biaxial:
    """`biaxial_test` at each of `pressures` (Pa, at least 2) on one `width` × `height` m
    packing of `run` (seeded); keyword arguments go to `biaxial_test`.

    The axial strain rate ε̇ keeps the inertial number I = ε̇ d sqrt(ρ / σ3) at the lowest
    σ3 at `inertial_number` (d the mean diameter, ρ the particle density): I ≤ 1e-4 is
    quasi-static (halving it changes the fitted c, φ by less than their scatter).
    """
    if len(pressures) < 2:
        raise ValueError(f"biaxial pressures: need at least 2, got {len(pressures)}")
    if not 0.0 < inertial_number <= 1e-2:
        raise ValueError(f"biaxial inertial_number: expected 0 < I <= 1e-2, got "
                         f"{inertial_number}")
    model = packed_box(run, width, height, seed)
    diameter = 2.0 * float(model.rad.mean())
    rate = inertial_number * model.dt / (diameter * np.sqrt(run.physics.density
                                                            / min(pressures)))
    tests = tuple(biaxial_test(model, width, height, p, nbs, sbs, strain_rate=rate,
                               max_steps=run.max_steps, **kw) for p in pressures)
    peak, res = np.array([t.peak for t in tests]).T, np.array([t.residual for t in tests]).T
    return Biaxial(tests=tests, peak=fit_principal(*peak), residual=fit_principal(*res),
                   young=float(np.mean([t.young for t in tests])),
                   poisson=float(np.mean([t.poisson for t in tests])),
                   n_particles=len(model.x))
