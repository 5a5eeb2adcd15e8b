"""Strength map of an unbonded packing of given micro parameters (docs/calibration.md,
"Friction map"): the one macro strength of a c = 0 material, its friction angle φ, as a
function of the scale s of its friction coefficients μp and μ_r.

Biaxial tests (`geoslope_dem.lab.biaxial`) of specimens of the packing's radii and micro
parameters, one per specimen seed, each consolidated once with them (as the slope's
packing settled), are sheared with μp and μ_r times s at each s of a ladder (1 included)
and at confining pressures σ3 spanning the slope's stresses. A specimen's φ(s) is its
secant peak friction angle asin((σ1 − σ3) / (σ1 + σ3)) averaged over the pressures (c = 0:
no cohesion is fitted, as the known FS of a cohesionless slope uses); the map's φ̄(s) is
their mean over the specimen seeds, the material's rather than one specimen's (one
360-disk specimen scatters by ±2°, docs/calibration.md "Friction map"). The map point of s
reduces the macro strength by F(s) = tan φ̄(1) / tan φ̄(s); the F = 1 point is the given
parameters, measured. Going down the ladder, the first s whose φ̄ is not below the
previous point's ends the map: below it friction no longer weakens what the interlocking
gives (`StrengthMap.unreachable`: no larger F is reachable).

The map is a `StrengthMap` (bond 0, the friction and stiffness scales interpolated in ln F),
so a macro strength reduction runs it as it runs a calibrated one; it is cached as one
JSON file beside the calibrations (the map and every specimen's φ(s),
`specimen_angles`), named by the SHA-256 of everything it depends on.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import time
from pathlib import Path

import numpy as np

import geoslope
from geoslope_dem.engine.model import Physics
from geoslope_dem.lab.biaxial import biaxial, specimens
from geoslope_dem.lab.calibration import default_cache_dir, write_atomic
from geoslope_dem.lab.strength_map import MapPoint, StrengthMap
from geoslope_dem.slope import SlopeRun

__all__ = ["FRICTION_MAP_VERSION", "INERTIAL_NUMBER", "SPECIMEN_WIDTH", "friction_map",
           "packing_run", "secant_phi", "specimen_angles"]

FRICTION_MAP_VERSION = 2
"""Bump when the map's construction changes, so old cache files are not reused."""
INERTIAL_NUMBER = 5e-4
"""Inertial number of the map's compressions: quasi-static (< 1e-3), 5 × faster than the
lab's 1e-4 (docs/calibration.md, "Friction map", measures what it changes)."""
SPECIMEN_WIDTH = 20.0
"""Specimen width in largest radii (its height twice that): ~360 disks, one specimen for
every s of a specimen seed, so that its φ(s) / φ(1) carries its scatter once, not at each
point."""


def packing_run(state: geoslope.ParticleState, physics: Physics) -> SlopeRun:
    """The `SlopeRun` of an unbonded numba-dem packing `state` with the restart's
    `physics`: its recorded radii and porosity, and the density it was built with (kg/m³:
    its masses' over the recorded unit-weight mass factor, which differs from seed to seed,
    so that the packings of one study share a map). ValueError if the provenance lacks the
    radii."""
    prov = state.provenance
    missing = [k for k in ("rmin", "rmax") if k not in prov]
    if missing:
        raise ValueError(f"reduce: macro of an unbonded packing: its provenance lacks "
                         f"{', '.join(missing)} (a numba-dem packing records them)")
    density = float(state.mass.sum() / (np.pi * (state.radius ** 2).sum() * state.thickness)
                    / prov.get("unit_weight_mass_factor", 1.0))
    density = float(f"{density:.6g}")  # the configured value, not its rounding errors
    return SlopeRun(rmin=float(prov["rmin"]), rmax=float(prov["rmax"]),
                    porosity=float(prov.get("porosity_target", SlopeRun.porosity)),
                    physics=dataclasses.replace(physics, density=density), bond_rule="none",
                    thickness=float(state.thickness))


def secant_phi(peaks: np.ndarray) -> float:
    """Mean secant friction angle (deg) of (K, 2) peak states (σ3, σ1) (Pa), c = 0."""
    s3, s1 = np.asarray(peaks, float).T
    return float(np.degrees(np.arcsin((s1 - s3) / (s1 + s3))).mean())


def friction_map(run: SlopeRun, pressures: tuple[float, ...], scales: tuple[float, ...],
                 seeds: tuple[int, ...] = (1, 2, 3), cache_dir: Path | None = None
                 ) -> StrengthMap:
    """The friction map of `run` (unbonded) at friction scales `scales` (> 0, including 1)
    and confining pressures `pressures` (Pa, at least 2), averaged over `SPECIMEN_WIDTH`
    specimens of `seeds` (at least one, distinct); cached (see the module docstring)."""
    path = _cache_path(run, pressures, scales, seeds, cache_dir)
    if path.is_file():
        return StrengthMap.from_json(json.loads(path.read_text())["map"])
    ladder, seeds = _ladder(scales), tuple(int(k) for k in seeds)
    t0 = time.perf_counter()
    width = SPECIMEN_WIDTH * run.rmax
    spec = {k: specimens(run, list(pressures), width, 2.0 * width, k) for k in seeds}
    measured = {1.0: _measure(run, pressures, spec, 1.0)}
    one = _point(run, 1.0, measured[1.0], None, len(pressures))
    points, unreachable = [one], float("nan")
    for side in ([s for s in reversed(ladder) if s > 1.0], [s for s in ladder if s < 1.0]):
        prev = one
        for s in side:
            measured[s] = _measure(run, pressures, spec, s)
            q = _point(run, s, measured[s], one, len(pressures))
            # weaker friction must give a smaller φ̄, stronger a larger one
            met = (q.friction_angle < prev.friction_angle) == (s < 1.0)
            points.append(dataclasses.replace(q, met=met))
            if not met:
                unreachable = prev.factor if s < 1.0 else unreachable
                break
            prev = q
    ordered = sorted((q for q in points if q.met), key=lambda q: q.factor)
    out = StrengthMap(tuple(ordered + [q for q in points if not q.met]), unreachable,
                      path.stem.removeprefix("fmap-"), time.perf_counter() - t0)
    write_atomic(path, {"map": out.to_json(), "seeds": list(seeds),
                        "angles": {f"{s:g}": m[:, 0].tolist() for s, m in measured.items()}})
    return out


def specimen_angles(run: SlopeRun, pressures: tuple[float, ...], scales: tuple[float, ...],
                    seeds: tuple[int, ...] = (1, 2, 3), cache_dir: Path | None = None
                    ) -> dict[float, list[float]]:
    """{s: [φ(s) of each specimen seed, deg]} of the friction map of these arguments (built
    if not cached): the specimens' own values, whose mean is the map's φ̄(s)."""
    friction_map(run, pressures, scales, seeds, cache_dir)
    saved = json.loads(_cache_path(run, pressures, scales, seeds, cache_dir).read_text())
    return {float(s): a for s, a in saved["angles"].items()}


def _ladder(scales: tuple[float, ...]) -> list[float]:
    """`scales` sorted downward, distinct; ValueError unless > 0 and including 1."""
    ladder = sorted({float(s) for s in scales}, reverse=True)
    if 1.0 not in ladder or ladder[-1] <= 0.0:
        raise ValueError(f"friction_scales: expected scales > 0 including 1, got {list(scales)}")
    return ladder


def _cache_path(run: SlopeRun, pressures: tuple[float, ...], scales: tuple[float, ...],
                seeds: tuple[int, ...], cache_dir: Path | None) -> Path:
    """The map's cache file, after checking the arguments (ValueError naming the key)."""
    ladder = _ladder(scales)
    if len(pressures) < 2 or min(pressures) <= 0.0:
        raise ValueError(f"map_confinement: expected at least 2 pressures > 0, got "
                         f"{list(pressures)}")
    if not seeds or len(set(seeds)) != len(seeds):
        raise ValueError(f"map_seeds: expected at least one specimen seed, all distinct, got "
                         f"{list(seeds)}")
    blob = json.dumps({"version": FRICTION_MAP_VERSION, "run": dataclasses.asdict(run),
                       "pressures": [float(p) for p in pressures], "scales": ladder,
                       "seeds": sorted(int(k) for k in seeds),
                       "width": SPECIMEN_WIDTH * run.rmax, "inertial_number": INERTIAL_NUMBER},
                      default=str)
    key = hashlib.sha256(blob.encode()).hexdigest()
    return (default_cache_dir() if cache_dir is None else Path(cache_dir)) / f"fmap-{key}.json"


def _measure(run: SlopeRun, pressures: tuple[float, ...], spec: dict[int, list], s: float
             ) -> np.ndarray:
    """(seeds, 2) φ(s) (deg) and E (Pa) of each consolidated specimen set of `spec`
    ({seed: specimens}) sheared with μp, μ_r × `s`."""
    p = run.physics
    scaled = dataclasses.replace(run, physics=dataclasses.replace(
        p, friction=p.friction * s, rolling_friction=p.rolling_friction * s))
    width = SPECIMEN_WIDTH * run.rmax
    out = []
    for k, c in spec.items():
        res = biaxial(scaled, 0.0, 0.0, list(pressures), width, 2.0 * width, k,
                      consolidated=c, inertial_number=INERTIAL_NUMBER)
        out.append((secant_phi(np.array([t.peak for t in res.tests])), res.young))
    return np.array(out)


def _point(run: SlopeRun, s: float, measured: np.ndarray, one: MapPoint | None,
           n_pressures: int) -> MapPoint:
    """The map point of friction scale `s` from its specimens' (seeds, 2) φ(s) (deg) and E
    (Pa), `measured`; `one`: the s = 1 point (None: this is it, F = 1)."""
    p = run.physics
    phi, young = measured.mean(axis=0)
    factor = 1.0 if one is None else float(np.tan(np.radians(one.friction_angle))
                                            / np.tan(np.radians(phi)))
    return MapPoint(factor, p.kn, 0.0, p.friction * s, p.rolling_friction * s, 0.0,
                    float(phi), float(young), True, n_pressures * len(measured))
