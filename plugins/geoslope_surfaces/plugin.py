"""`circular` surface generator: a grid of circle centres times a set of radii.

Study section::

    surfaces:
      plugin: circular
      centers: {x: [2.0, 8.0, 0.25], y: [9.5, 14.0, 0.25]}   # [min, max, step] in m
      radii: [6.0, 7.0, 8.0]                                 # a list of radii (m), or
      # radii: {range: [4.0, 12.0, 0.5]}                     # [min, max, step] (m), or
      # radii: {through_toe: true, extra: 10, step: 0.3}     # the circle through the toe
      #                                                      # plus `extra` larger ones

Without ``centers`` the centres are a grid over the box the limit-equilibrium searches use:
x from 0.5 H before the nearer of toe and crest to 0.5 H past the farther, y from 0.5 H
above the lower of them to 2 H above the higher (H the slope height), every
``default_centre_step`` H (both ends kept). Without ``radii`` each centre takes the circle
through the toe and ``default_deeper`` larger ones every ``default_radius_step`` H.
The graph method searches on from the best of them (docs/method.md §3b).

Ranges include both ends (max is kept when (max - min) is a multiple of step).
Circles that do not enter and leave the ground inside the domain, that dip
below the base, or whose centre lies below the ground are dropped; the count
is logged.
"""

from __future__ import annotations

import logging
from typing import Annotated, Literal

import numpy as np
from pydantic import Discriminator, Field, Tag, field_validator

import geoslope

log = logging.getLogger(__name__)

Range = tuple[float, float, float]


def _check_range(value: Range, positive: bool = False) -> Range:
    lo, hi, step = value
    if not step > 0:
        raise ValueError(f"step must be > 0, got {step}")
    if hi < lo:
        raise ValueError(f"max ({hi}) must be >= min ({lo})")
    if positive and lo <= 0:
        raise ValueError(f"min must be > 0, got {lo}")
    return value


def _span_count(value: Range) -> int:
    """Number of values in `_span(value)`, without making them (capped at 1e15)."""
    lo, hi, step = value
    return int(np.floor(min((hi - lo) / step, 1e15) + 1e-9)) + 1


def _span(value: Range) -> np.ndarray:
    """Values min, min + step, ... up to max inclusive (tolerance 1e-9 step)."""
    return value[0] + value[2] * np.arange(_span_count(value))


class Centers(geoslope.PluginParams):
    x: Range = Field(description="circle-centre x as [min, max, step] (m)")
    y: Range = Field(description="circle-centre y as [min, max, step] (m)")

    @field_validator("x", "y")
    @classmethod
    def _valid(cls, v: Range) -> Range:
        return _check_range(v)


class RadiusRange(geoslope.PluginParams):
    range: Range = Field(description="radii as [min, max, step] (m)")

    @field_validator("range")
    @classmethod
    def _valid(cls, v: Range) -> Range:
        return _check_range(v, positive=True)


class ThroughToe(geoslope.PluginParams):
    through_toe: Literal[True] = Field(description="start from the circle through the toe")
    extra: int = Field(10, ge=0, description="number of larger radii after the toe circle")
    step: float = Field(0.25, gt=0, description="radius increment (m)")


def _radii_kind(value) -> str | None:
    """Which radius form a config value is: 'list', 'range' or 'through_toe'."""
    if isinstance(value, dict):
        return "through_toe" if "through_toe" in value else "range"
    if isinstance(value, RadiusRange | ThroughToe):
        return "range" if isinstance(value, RadiusRange) else "through_toe"
    return "list" if isinstance(value, list | tuple) else None


Radii = Annotated[
    Annotated[list[float], Tag("list")] | Annotated[RadiusRange, Tag("range")]
    | Annotated[ThroughToe, Tag("through_toe")],
    Discriminator(_radii_kind, custom_error_type="radii_form",
                  custom_error_message="expected a list of radii, {range: [min, max, step]} "
                  "or {through_toe: true, extra: N, step: dr}"),
]


class CircularParams(geoslope.PluginParams):
    centers: Centers | None = Field(None, description="grid of circle centres; default a "
                                    "grid over the slope (module docstring)")
    radii: Radii | None = Field(
        None, description="a list of radii (m), {range: [min, max, step]}, or "
        "{through_toe: true, extra: N, step: dr}; default through the toe and deeper")
    default_centre_step: float = Field(0.2, gt=0, description="default centre grid: its "
                                       "spacing in slope heights")
    default_radius_step: float = Field(0.1, gt=0, description="default radii: their step "
                                       "in slope heights")
    default_deeper: int = Field(5, ge=0, description="default radii: larger circles after "
                                "the toe circle")

    @field_validator("radii")
    @classmethod
    def _positive(cls, v):
        if isinstance(v, list):
            if not v:
                raise ValueError("expected at least one radius")
            if min(v) <= 0:
                raise ValueError(f"every radius must be > 0, got {min(v)}")
        return v


class Circular(geoslope.SurfaceGenerator):
    name = "circular"
    kinds = ("circle",)
    description = "Circles on a grid of centres times a set of radii (list, range, through toe)"
    Params = CircularParams
    reads = ("ground",)
    writes = ("surfaces",)

    def centres(self, scene: geoslope.Scene) -> Centers:
        """The centre grid: the study's, or the default over the slope (module docstring)."""
        if self.params.centers is not None:
            return self.params.centers
        h, step = scene.height, self.params.default_centre_step * scene.height
        (tx, ty), (cx, cy) = scene.toe, scene.crest
        return Centers(x=(min(tx, cx) - 0.5 * h, max(tx, cx) + 0.5 * h, step),
                       y=(min(ty, cy) + 0.5 * h, max(ty, cy) + 2.0 * h, step))

    def radii(self, scene: geoslope.Scene) -> list[float] | RadiusRange | ThroughToe:
        """The radius form: the study's, or through the toe and deeper (module docstring)."""
        if self.params.radii is not None:
            return self.params.radii
        return ThroughToe(through_toe=True, extra=self.params.default_deeper,
                          step=self.params.default_radius_step * scene.height)

    def radii_for(self, center: np.ndarray, scene: geoslope.Scene) -> np.ndarray:
        """Radii (m) tried about one centre (m)."""
        r = self.radii(scene)
        if isinstance(r, list):
            return np.asarray(r, float)
        if isinstance(r, RadiusRange):
            return _span(r.range)
        r0 = float(np.hypot(*(center - scene.toe)))
        return r0 + r.step * np.arange(r.extra + 1)

    def count(self, scene: geoslope.Scene) -> int:
        """Centres times radii per centre."""
        r, c = self.radii(scene), self.centres(scene)
        per_centre = (len(r) if isinstance(r, list) else _span_count(r.range)
                      if isinstance(r, RadiusRange) else r.extra + 1)
        return _span_count(c.x) * _span_count(c.y) * per_centre

    def generate(self, scene: geoslope.Scene,
                 state: geoslope.ParticleState | None = None) -> list[geoslope.SlipSurface]:
        cx = _span(self.centres(scene).x)
        cy = _span(self.centres(scene).y)
        kept: list[geoslope.SlipSurface] = []
        dropped = buried = 0
        for x in cx:
            for y in cy:
                center = np.array([x, y])
                radii = self.radii_for(center, scene)
                if y <= scene.ground_y(x):
                    dropped += len(radii)
                    buried += 1
                    continue
                for r in radii:
                    c = geoslope.CircularSurface((x, y), float(r), scene.facing)
                    if c.cuts(scene):
                        kept.append(c)
                    else:
                        dropped += 1
        log.info("circular: %d circles kept, %d dropped (no entry and exit on the ground "
                 "inside the domain, below the base, or centre below ground)",
                 len(kept), dropped)
        if not kept:
            n = len(cx) * len(cy)
            why = (f"all {n} centres lie below the ground" if buried == n else
                   f"{buried} of {n} centres lie below the ground, and no circle about the "
                   f"others enters and leaves the ground inside the domain x = "
                   f"[{scene.xmin:g}, {scene.xmax:g}] above the base y = {scene.base:g}")
            raise ValueError(f"surfaces: no circle of the grid cuts the slope ({why}); check "
                             "surfaces.centers and surfaces.radii against the scene")
        return kept


@geoslope.hookimpl
def register_surface_generators():
    from geoslope_surfaces.graph_path import GraphPath
    from geoslope_surfaces.polyline import Polyline

    return [Circular, Polyline, GraphPath]
