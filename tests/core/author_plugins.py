"""Plugins as a third-party author writes them: geoslope's public API only, registered by the
tests through the registry (`PluginRegistry.register`), not through pyproject. Some keep the
contract (a Mohr–Coulomb subclass that scales the cohesion, a criterion that reads a packing
field, a surface kind that is a circle under another name); others break it the ways an author
does (NaN distances, short frames, writing into their inputs)."""

from __future__ import annotations

import numpy as np
from pydantic import Field

import geoslope

MohrCoulomb = geoslope.plugin_class("weights", "mohr-coulomb")
Circular = geoslope.plugin_class("surfaces", "circular")


class ScaledCohesionParams(MohrCoulomb.Params):
    cohesion_scale: float = Field(1.0, gt=0, description="factor on the cohesion c "
                                  "(dimensionless)")


class ScaledCohesion(MohrCoulomb):
    """Mohr–Coulomb weights with c scaled: the cohesion at every crossing × the scale."""

    name = "scaled-cohesion"
    description = "Mohr–Coulomb weights with the cohesion scaled (example subclass)"
    Params = ScaledCohesionParams

    def cohesion(self, scene, points):
        return self.params.cohesion_scale * super().cohesion(scene, points)


class BondedShareParams(geoslope.PluginParams):
    share: float = Field(0.5, gt=0, le=1, description="share of the bonded crossings that "
                         "must be broken (dimensionless)")


class BondedShare(geoslope.FailureCriterion):
    """Slid when a share of the crossings bonded in the packing are broken: reads `bonded`,
    a packing field, per edge. Keeps what it was handed (``seen``) for the tests."""

    name = "bonded-share"
    description = "Slid when a share of the packing's bonded crossings are broken (example)"
    Params = BondedShareParams
    reads = ("broken", "ptr", "bonded")

    def __init__(self, params=None):
        super().__init__(params)
        self.seen: list[tuple[int, np.ndarray, bool]] = []

    def slid(self, e1, broken, load, capacity, ptr, factor, bonded):
        self.seen.append((len(ptr) - 1, np.array(bonded), bonded.flags.writeable))
        owner = np.repeat(np.arange(len(ptr) - 1), np.diff(ptr))
        n_bonded = np.bincount(owner, bonded, minlength=len(ptr) - 1)
        n_broken = np.bincount(owner, bonded & broken, minlength=len(ptr) - 1)
        return (n_bonded > 0) & (n_broken >= self.params.share * n_bonded)


class InPlace(geoslope.FailureCriterion):
    """Breaks the contract: zeroes the loads it is handed."""

    name = "in-place"
    description = "Zeroes its load array in place (breaks the contract)"
    reads = ("e1", "load", "capacity", "ptr")

    def slid(self, e1, broken, load, capacity, ptr, factor):
        load[:] = 0.0
        return np.zeros(len(ptr) - 1, bool)


class Scribbler(MohrCoulomb):
    """Breaks the contract: writes into the packing's normal forces."""

    name = "scribbler"
    description = "Mohr–Coulomb weights that zero the packing's fn (breaks the contract)"

    def weights(self, state, sequence, surface, scene):
        state.fn[sequence.contacts] = 0.0
        return super().weights(state, sequence, surface, scene)


class Scrawl(geoslope.plugin_class("graph", "void-cells")):
    """Breaks the contract: moves a particle before building the graph."""

    name = "scrawl"
    description = "The void-cells graph of a packing it first changes (breaks the contract)"

    def build(self, state):
        state.xy[0] += 1e-3
        return super().build(state)


class PlainCircle(geoslope.CircularSurface):
    """A circle under another kind name: the same geometry, a kind no reference knows."""

    kind = "plain-circle"


class HoledCircle(geoslope.CircularSurface):
    """A circle whose signed distance is NaN crest side of x = 1 m (breaks the contract)."""

    kind = "holed-circle"

    def signed_distance(self, p):
        d = super().signed_distance(p)
        return np.where(np.atleast_2d(p)[:, 0] < 1.0, np.nan, d)


class ShortFrame(geoslope.CircularSurface):
    """A circle whose frame drops the last point (breaks the contract)."""

    kind = "short-frame"

    def frame(self, p):
        s, n, arm = super().frame(p)
        return s[:-1], n[:-1], arm[:-1]


KINDS = {k.kind: k for k in (PlainCircle, HoledCircle, ShortFrame)}


class KindCirclesParams(Circular.Params):
    kind: str = Field("plain-circle", description="the surface kind of the circles: "
                      + ", ".join(KINDS))


class KindCircles(Circular):
    """The `circular` generator's circles, as surfaces of another kind."""

    name = "kind-circles"
    description = "The circular generator's circles as another surface kind (test)"
    Params = KindCirclesParams
    kinds = None

    def generate(self, scene, state):
        cls = KINDS[self.params.kind]
        return [cls.from_params(s.params, s.facing) for s in super().generate(scene, state)]


SOURCES: list = []
GRAPHS = [Scrawl]
WEIGHTS = [ScaledCohesion, Scribbler]
CRITERIA = [BondedShare, InPlace]
GENERATORS = [KindCircles]


@geoslope.hookimpl
def register_particle_sources():
    return SOURCES


@geoslope.hookimpl
def register_graph_builders():
    return GRAPHS


@geoslope.hookimpl
def register_weight_models():
    return WEIGHTS


@geoslope.hookimpl
def register_failure_criteria():
    return CRITERIA


@geoslope.hookimpl
def register_surface_generators():
    return GENERATORS
