"""`polyline` surface generator: random noncircular slip surfaces through the toe region.

Study section::

    surfaces:
      plugin: polyline
      count: 500              # surfaces wanted
      seed: 0
      segments: 6             # straight pieces under ground
      toe_window: 0.5         # exit x within toe.x +- this (m)
      crest_offset: [0.2, 1.2]  # entry this far behind the crest edge, x height
      bulge: [0.0, 0.4]       # sag below the exit-entry chord, x height
      roughness: 0.03         # random vertex offset (std), x height

Each surface runs from its toe-side exit to its crest-side entry point on the
ground, with `segments` pieces whose inner vertices sag below the straight
chord by ``bulge · sin(π s)`` (s from 0 at the exit to 1 at the entry) plus
Gaussian noise, kept at least 1 % of the height below the ground and above the
base; one short piece beyond each end rises above the ground. Surfaces that do
not then enter and leave the ground inside the domain are dropped (count
logged) and replaced, up to ``20 × count`` tries.
"""

from __future__ import annotations

import logging

import numpy as np
from pydantic import Field, model_validator

import geoslope

log = logging.getLogger(__name__)


class PolylineParams(geoslope.PluginParams):
    count: int = Field(200, gt=0, description="number of surfaces")
    seed: int = Field(0, ge=0, description="random seed")
    segments: int = Field(6, ge=2, le=100, description="pieces under ground")
    toe_window: float = Field(0.5, ge=0, description="exit x within toe.x +- this (m)")
    crest_offset: tuple[float, float] = Field(
        (0.2, 1.2), description="entry distance behind the crest edge, [min, max] x height")
    bulge: tuple[float, float] = Field(
        (0.0, 0.4), description="sag below the exit-entry chord, [min, max] x height")
    roughness: float = Field(0.03, ge=0, description="vertex noise std, x height")

    @model_validator(mode="after")
    def _ordered(self) -> PolylineParams:
        for name in ("crest_offset", "bulge"):
            lo, hi = getattr(self, name)
            if not 0 <= lo <= hi:
                raise ValueError(f"{name}: expected 0 <= min <= max, got [{lo}, {hi}]")
        return self


class Polyline(geoslope.SurfaceGenerator):
    name = "polyline"
    kinds = ("polyline",)
    description = "Random noncircular polylines from the toe region to behind the crest"
    Params = PolylineParams
    reads = ("ground",)
    writes = ("surfaces",)

    def one(self, scene: geoslope.Scene, rng: np.random.Generator) -> geoslope.PolylineSurface:
        """One random polyline (may still fail `SlipSurface.cuts`)."""
        p, h, f = self.params, scene.height, scene.facing
        x_toe = scene.toe[0] + rng.uniform(-p.toe_window, p.toe_window)
        x_top = scene.crest[0] - f * h * rng.uniform(*p.crest_offset)
        s = np.linspace(0.0, 1.0, p.segments + 1)
        x = x_toe + s * (x_top - x_toe)
        g = scene.ground_y(x)
        chord = g[0] + s * (g[-1] - g[0])
        y = chord - h * rng.uniform(*p.bulge) * np.sin(np.pi * s)
        y[1:-1] += rng.normal(0.0, p.roughness * h, p.segments - 1)
        y[1:-1] = np.clip(y[1:-1], scene.base + 0.01 * h, g[1:-1] - 0.01 * h)
        e = 0.02 * h * np.sign(x_top - x_toe)
        xe = np.r_[x_toe - e, x, x_top + e]
        ye = np.r_[scene.ground_y(x_toe - e) + abs(e), y, scene.ground_y(x_top + e) + abs(e)]
        order = np.argsort(xe)
        return geoslope.PolylineSurface(np.stack([xe[order], ye[order]], axis=1), f)

    def count(self, scene: geoslope.Scene) -> int:
        """The `count` asked for."""
        return self.params.count

    def generate(self, scene: geoslope.Scene,
                 state: geoslope.ParticleState | None = None) -> list[geoslope.SlipSurface]:
        rng = np.random.default_rng(self.params.seed)
        kept: list[geoslope.SlipSurface] = []
        tries = 0
        while len(kept) < self.params.count and tries < 20 * self.params.count:
            tries += 1
            surface = self.one(scene, rng)
            if surface.cuts(scene):
                kept.append(surface)
        log.info("polyline: %d surfaces kept, %d dropped", len(kept), tries - len(kept))
        if not kept:
            raise ValueError("surfaces: no polyline cuts the slope; check surfaces.toe_window "
                             "and surfaces.crest_offset against the scene")
        return kept
