"""Calibration map for the strength reduction of the macro strength (docs/calibration.md,
"Strength map"): the micro parameters S = NBS = SBS, μp (μ_r following it, `with_micro`) and
kn that give the calibration's packing c / F, atan(tan φ / F) and an unchanged E, at a
ladder of factors F_k.

Each point is a calibration (`geoslope_dem.lab.calibration.calibrate`) of the reduced
targets on the calibration's own specimen (consolidated once, with the run's starting
micro parameters, as the calibration's), its first iterate the calibration's micro
parameters with S and μp divided by F (`first_iterate`). F = 1 is the calibration
itself. Going up the ladder, the first point whose targets are not met within the
calibration's tolerance ends it: tan φ / F has fallen below what the packing's
interlocking gives at the smallest μp, or c / F below what its bonds can be made to give
with that φ (`StrengthMap.unreachable`); with at-rest specimens (`LabSettings.prepared`),
also the first whose material cannot stand at the specimens' at-rest stress ratio
(`geoslope_dem.lab.biaxial.NotAtRest`). Between points the micro parameters are
interpolated linearly in ln F on ln S, ln μp and ln kn.

The map is cached as JSON beside the calibrations (atomic write; a map shipped with the
plugin, like a shipped calibration, is read first), named by the SHA-256
of the calibration's key and the ladder; its points' calibrations are cached too (by the
calibration's run, lab, targets c / F, atan(tan φ / F), E and first iterate), so points
found apart beforehand (`map_point`) are read, not run again.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from geoslope_dem.lab.biaxial import NotAtRest
from geoslope_dem.lab.calibration import (
    Calibration,
    LabSettings,
    cache_key,
    calibrate,
    default_cache_dir,
    lab_specimens,
    shipped_dir,
    write_atomic,
)
from geoslope_dem.slope import SlopeRun

log = logging.getLogger("geoslope")

__all__ = ["MAP_VERSION", "MapPoint", "StrengthMap", "first_iterate", "map_point",
           "reduced_targets", "strength_map", "trial_material"]

MAP_VERSION = 1
"""Bump when the map's construction changes, so old cache files are not reused."""


@dataclass(frozen=True)
class MapPoint:
    """One point of the map: factor F; the micro parameters found, kn (N/m), bond
    S = NBS = SBS (N), friction μp, rolling_friction μ_r; the macro values measured with
    them, cohesion (Pa), friction_angle (deg), young (Pa); met: within the calibration's
    tolerance of c / F, atan(tan φ / F), E; iterations: biaxial runs it took."""

    factor: float
    kn: float
    bond: float
    friction: float
    rolling_friction: float
    cohesion: float
    friction_angle: float
    young: float
    met: bool
    iterations: int

    @classmethod
    def of(cls, factor: float, cal: Calibration) -> MapPoint:
        return cls(float(factor), cal.kn, cal.bond, cal.friction, cal.rolling_friction,
                   cal.cohesion, cal.friction_angle, cal.young, bool(cal.met),
                   len(cal.history))


@dataclass(frozen=True)
class StrengthMap:
    """Map points in increasing F (the met ones, then at most one that missed);
    unreachable: the smallest ladder factor whose targets were missed (NaN: none);
    key: cache key; seconds: wall time of its DEM work."""

    points: tuple[MapPoint, ...]
    unreachable: float
    key: str
    seconds: float

    @property
    def met(self) -> tuple[MapPoint, ...]:
        return tuple(p for p in self.points if p.met)

    @property
    def span(self) -> tuple[float, float]:
        """Smallest and largest F of the met points."""
        return self.met[0].factor, self.met[-1].factor

    def scales(self, factor: float) -> tuple[float, float, float]:
        """(bond, friction, stiffness) multipliers of the F = 1 micro parameters at
        `factor`, interpolated in ln F between the met points; ValueError outside them."""
        lo, hi = self.span
        if not lo - 1e-12 <= factor <= hi + 1e-12:
            raise ValueError(f"reduce macro: F = {factor:.4g} is outside the strength map "
                             f"[{lo:g}, {hi:g}]" + (
                                 f" (targets unreachable from F = {self.unreachable:g})"
                                 if np.isfinite(self.unreachable) else ""))
        pts = self.met
        lnf = np.log([p.factor for p in pts])
        one = next(p for p in pts if p.factor == 1.0)
        out = [np.exp(np.interp(np.log(factor), lnf, np.log([getattr(p, k) for p in pts])))
               / getattr(one, k) if getattr(one, k) > 0.0 else 1.0
               for k in ("bond", "friction", "kn")]  # no bonds (a friction map): bond 1
        return out[0], out[1], out[2]

    def to_json(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_json(cls, d: dict) -> StrengthMap:
        return cls(tuple(MapPoint(**p) for p in d["points"]), float(d["unreachable"]),
                   d["key"], float(d["seconds"]))


def reduced_targets(targets: dict, factor: float) -> dict:
    """Calibration targets of strength reduction F: c / F, atan(tan φ / F), the same E."""
    phi = np.degrees(np.arctan(np.tan(np.radians(targets["friction_angle"])) / factor))
    return {"cohesion": targets["cohesion"] / factor, "friction_angle": float(phi),
            "young": targets["young"]}


def strength_map(run: SlopeRun, lab: LabSettings, cal: Calibration,
                 factors: tuple[float, ...], cache_dir: Path | None = None) -> StrengthMap:
    """The strength map of calibration `cal` (found by ``calibrate(run, cal.targets, lab)``)
    at `factors` (> 0, including 1); cached (see the module docstring)."""
    ladder = sorted({float(f) for f in factors})
    if 1.0 not in ladder or ladder[0] <= 0.0:
        raise ValueError(f"map factors: expected factors > 0 including 1, got {list(factors)}")
    folder = default_cache_dir() if cache_dir is None else Path(cache_dir)
    blob = json.dumps({"version": MAP_VERSION, "calibration": cal.key, "factors": ladder})
    key = hashlib.sha256(blob.encode()).hexdigest()
    path = folder / f"map-{key}.json"
    for found in (shipped_dir() / path.name, path):
        if found.is_file():
            return StrengthMap.from_json(json.loads(found.read_text()))
    t0 = time.perf_counter()
    spec = None  # consolidated once, when a point is not cached
    points, unreachable = [MapPoint.of(1.0, cal)], float("nan")
    for side in ([f for f in ladder if f > 1.0], [f for f in reversed(ladder) if f < 1.0]):
        for f in side:
            start = first_iterate(cal, f)
            name = f"{cache_key(run, lab, reduced_targets(cal.targets, f), start=start)}.json"
            if spec is None and not any((d / name).is_file() for d in (shipped_dir(), folder)):
                spec = lab_specimens(run, lab, lab.seed)
            try:
                found = map_point(run, lab, cal, f, folder, spec)
            except NotAtRest as err:  # "at-rest": weaker than the stress path it is tested on
                log.warning("strength map: F = %g unreachable: %s", f, err)
                unreachable = f if f > 1.0 else unreachable
                break
            points.append(MapPoint.of(f, found))
            if not found.met:
                unreachable = f if f > 1.0 else unreachable
                break
    points.sort(key=lambda p: p.factor)
    out = StrengthMap(tuple(points), unreachable, key, time.perf_counter() - t0)
    write_atomic(path, out.to_json())
    return out


def map_point(run: SlopeRun, lab: LabSettings, cal: Calibration, factor: float,
              cache_dir: Path | None = None, consolidated: list | None = None) -> Calibration:
    """The calibration of the map point `factor` (cached; ``met`` False: missed)."""
    return calibrate(run, reduced_targets(cal.targets, factor),
                     dataclasses.replace(lab, on_miss="closest"), cache_dir,
                     start=first_iterate(cal, factor), consolidated=consolidated)


def trial_material(cal: Calibration, smap: StrengthMap, factor: float) -> Calibration:
    """The material trial `factor` of the macro strength reduction runs, as a calibration:
    `cal`'s micro parameters scaled by ``smap.scales(factor)`` (kn and ks, NBS = SBS, μp and
    μ_r, as `DemModel.scale_strength` scales them), its targets c / F, atan(tan φ / F), E
    (`reduced_targets`); its macro values are `cal`'s, not measured. For
    `geoslope_dem.lab.retest.retest(..., reduced=...)`."""
    bond, friction, stiffness = smap.scales(factor)
    return dataclasses.replace(cal, kn=cal.kn * stiffness, ks=cal.ks * stiffness,
                               bond=cal.bond * bond, friction=cal.friction * friction,
                               rolling_friction=cal.rolling_friction * friction,
                               targets=reduced_targets(cal.targets, factor))


def first_iterate(cal: Calibration, factor: float) -> tuple[float, float, float]:
    """(kn, S, μp) the point `factor` starts from: the calibration's kn, and its S and μp
    divided by F (the micro reduction). It depends on nothing but `cal` and F, so the
    points can be found apart (and in parallel) and are cached by those alone."""
    return cal.kn, cal.bond / factor, cal.friction / factor
