"""Re-test of calibrated micro parameters on fresh specimens (docs/calibration.md, "How far
the calibration can be trusted").

The calibration (`geoslope_dem.lab.calibration`) meets its targets on one specimen,
consolidated with the *starting* micro parameters. A slope's packing is packed and
consolidated with the *calibrated* ones and bonded afterwards; so each re-test specimen is
packed afresh (its own seed) with the calibrated kn, μp (and μ_r), consolidated to each σ3,
bonded with the calibrated NBS = SBS and sheared (`geoslope_dem.lab.biaxial.biaxial`). Per
seed: the peak c, φ and E, ν; over the seeds: mean and sample standard deviation, and a
verdict. A quantity misses when its mean is off the target by more than the calibration's
tolerance (c, E: relative; φ: max(tolerance × φ, phi_tolerance) degrees) or when its
scatter (standard deviation over the seeds) exceeds that same tolerance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from geoslope_dem.lab.biaxial import biaxial
from geoslope_dem.lab.calibration import with_micro
from geoslope_dem.slope import SlopeRun

__all__ = ["RetestSettings", "SeedResult", "Retest", "retest"]

QUANTITIES = ("cohesion", "friction_angle", "young")
"""The re-tested macro values (Pa, deg, Pa), the calibration's targets' names."""


@dataclass(frozen=True)
class RetestSettings:
    """Specimens and tests of a re-test.

    pressures : σ3 as multiples of the slope's γH/2: from near zero (crest and face) to
        1.5 γH/2 (towards γH at the toe); the calibration tests only 0.25–1.5.
    seeds : specimen packings (at least 3). width, height : specimen (m).
    inertial_number, max_strain : biaxial loading. tolerance, phi_tolerance : the
    calibration's (`LabSettings`).
    """

    width: float
    height: float
    pressures: tuple[float, ...] = (0.1, 0.25, 0.5, 1.0, 1.5)
    seeds: tuple[int, ...] = (1, 2, 3)
    inertial_number: float = 1e-4
    max_strain: float = 0.05
    tolerance: float = 0.05
    phi_tolerance: float = 0.5

    def __post_init__(self) -> None:
        if len(set(self.seeds)) < 3:
            raise ValueError(f"retest seeds: expected at least 3 distinct seeds, got "
                             f"{list(self.seeds)}")
        if len(self.pressures) < 2 or not all(p > 0 for p in self.pressures):
            raise ValueError(f"retest pressures: expected at least 2 multiples of γH/2, all "
                             f"> 0, got {list(self.pressures)}")


@dataclass(frozen=True)
class SeedResult:
    """One specimen's peak envelope and elastic constants: c (Pa), φ (deg), E (Pa), ν;
    `confining`: the measured σ3 at each peak (Pa)."""

    seed: int
    cohesion: float
    friction_angle: float
    young: float
    poisson: float
    n_particles: int
    confining: tuple[float, ...]


@dataclass(frozen=True)
class Retest:
    """The re-test: per-seed results, the targets (c Pa, φ deg, E Pa) and the settings."""

    seeds: tuple[SeedResult, ...]
    targets: dict
    settings: RetestSettings
    level: float

    def values(self, name: str) -> np.ndarray:
        """(S,) `name` (one of `QUANTITIES`, or "poisson") per seed."""
        return np.array([getattr(s, name) for s in self.seeds])

    def mean(self, name: str) -> float:
        return float(self.values(name).mean())

    def sd(self, name: str) -> float:
        """Sample standard deviation over the seeds."""
        return float(self.values(name).std(ddof=1))

    def allowed(self, name: str) -> float:
        """The calibration's tolerance on `name` in its units (Pa or deg)."""
        t, s = self.targets[name], self.settings
        if name == "friction_angle":
            return max(s.tolerance * t, s.phi_tolerance)
        return s.tolerance * t

    def misses(self) -> list[str]:
        """What misses, one phrase per quantity (empty: the calibration holds)."""
        out = []
        for name in QUANTITIES:
            off, spread, tol = self.mean(name) - self.targets[name], self.sd(name), \
                self.allowed(name)
            if abs(off) > tol:
                out.append(f"{name} mean off by {off:+.4g} (tolerance {tol:.4g})")
            if spread > tol:
                out.append(f"{name} scatter sd {spread:.4g} > tolerance {tol:.4g}")
        return out

    @property
    def holds(self) -> bool:
        return not self.misses()


def retest(run: SlopeRun, kn: float, friction: float, bond: float, targets: dict,
           settings: RetestSettings, level: float) -> Retest:
    """Re-test the micro parameters kn (N/m), μp `friction` and NBS = SBS = `bond` (N) of
    `run` (its ks / kn and μ_r / μp kept, `with_micro`) on one fresh specimen per seed,
    consolidated with them, at σ3 = ``settings.pressures`` × `level` (Pa, the slope's
    γH/2). ``targets = {"cohesion": Pa, "friction_angle": deg, "young": Pa}``."""
    missing = [k for k in QUANTITIES if not targets.get(k, 0.0) > 0.0]
    if missing:
        raise ValueError(f"retest targets: expected {missing[0]} > 0, got "
                         f"{targets.get(missing[0])}")
    if not level > 0.0:
        raise ValueError(f"retest level (γH/2): expected > 0 Pa, got {level}")
    micro = with_micro(run, kn, friction, bond)
    pressures = [m * level for m in settings.pressures]
    rows = []
    for seed in settings.seeds:
        res = biaxial(micro, bond, bond, pressures, settings.width, settings.height, seed,
                      inertial_number=settings.inertial_number,
                      max_strain=settings.max_strain)
        rows.append(SeedResult(seed=seed, cohesion=float(res.peak.cohesion),
                               friction_angle=float(res.peak.friction_angle),
                               young=res.young, poisson=res.poisson,
                               n_particles=res.n_particles,
                               confining=tuple(float(t.peak[0]) for t in res.tests)))
    return Retest(seeds=tuple(rows), targets=dict(targets), settings=settings, level=level)
