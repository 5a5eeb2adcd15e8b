"""The roles a plugin can fill: one base class each.

A plugin class sets ``name`` (what studies write after ``plugin:``), a one-line
``description``, a ``Params`` model (its config schema, with defaults and
ranges) and, Landlab style, the fields it ``reads`` and ``writes`` with units.
The study runner builds it as ``Cls(params)`` with validated ``Params``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, ClassVar

import numpy as np
from pydantic import BaseModel, ConfigDict

if TYPE_CHECKING:
    from pathlib import Path

    from geoslope.edge_sequence import EdgeSequence, EdgeWeights
    from geoslope.scene import Scene
    from geoslope.slip_surface import SlipSurface
    from geoslope.state import ParticleState
    from geoslope.void_graph import VoidGraph

__all__ = [
    "PluginParams", "Plugin", "ParticleSource", "GraphBuilder", "SurfaceGenerator",
    "WeightModel", "SofteningModel", "SofteningLaw", "FailureCriterion", "ReferenceMethod",
    "ReferenceResult", "ROLES",
]


class PluginParams(BaseModel):
    """Base of every plugin's config schema: unknown keys and non-finite numbers are errors."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class Plugin:
    """Common part of all roles."""

    role: ClassVar[str] = ""
    name: ClassVar[str] = ""
    description: ClassVar[str] = ""
    Params: ClassVar[type[PluginParams]] = PluginParams
    reads: ClassVar[dict[str, dict]] = {}
    writes: ClassVar[dict[str, dict]] = {}

    def __init__(self, params: PluginParams | None = None) -> None:
        self.params = params if params is not None else self.Params()
        if not isinstance(self.params, self.Params):
            raise TypeError(f"{self.name}: params must be {self.Params.__name__}")


class ParticleSource(Plugin):
    """Produces the packing: scene + config -> `ParticleState`."""

    role = "source"

    def load(self, scene: Scene, seed: int) -> ParticleState:
        raise NotImplementedError

    def figures(self, state: ParticleState, outdir: Path, dpi: int) -> list[Path]:
        """PNG figures of what the source added to `state` (e.g. its calibration, from
        ``state.extras``), written into `outdir` when a study's figures are on; returns
        their paths. None by default."""
        return []

    def check(self, scene: Scene) -> None:
        """Check the files the source reads, before any work; ValueError naming file and line.

        Called by ``geoslope validate`` and before a run. The default checks nothing.
        """

    def radius_range(self) -> tuple[float, float] | None:
        """Smallest and largest radius (m) the source will make, if known before it runs.

        Used by the pre-run checks (particle count, slope size). The default reads
        ``rmin`` and ``rmax`` from the params, if the schema has them; None otherwise.
        """
        lo, hi = getattr(self.params, "rmin", None), getattr(self.params, "rmax", None)
        if isinstance(lo, int | float) and isinstance(hi, int | float):
            return float(lo), float(hi)
        return None


class GraphBuilder(Plugin):
    """`ParticleState` -> `VoidGraph`."""

    role = "graph"

    def build(self, state: ParticleState) -> VoidGraph:
        raise NotImplementedError


class SurfaceGenerator(Plugin):
    """Scene (and packing, if any) -> trial `SlipSurface` list."""

    role = "surfaces"
    needs_state: ClassVar[bool] = False
    """True if `generate` needs the packing; otherwise it is tried before any work starts."""

    def generate(self, scene: Scene, state: ParticleState | None) -> list[SlipSurface]:
        raise NotImplementedError

    def count(self, scene: Scene) -> int | None:
        """Number of trial surfaces `generate` will try (before dropping), None if unknown.

        Must be cheap for any config (it is checked against ``limits.surfaces``
        before `generate` runs).
        """
        return None


class WeightModel(Plugin):
    """E1, E2 before and after the bond breaks, E3 for the edges of one sequence."""

    role = "weights"

    @property
    def impact_factor(self) -> float:
        """Multiplier on passed-on load for the breakage check (paper §4.2.1)."""
        return float(getattr(self.params, "impact_factor", 2.0))

    @property
    def load_passing(self) -> str:
        """How a run of broken edges sheds load: "edge" (each its own overload, the paper)
        or "run" (the run's net overload, a yielded zone); see `geoslope.reduce_strength`."""
        return str(getattr(self.params, "load_passing", "edge"))

    def weights(self, state: ParticleState, sequence: EdgeSequence, surface: SlipSurface,
                scene: Scene) -> EdgeWeights:
        raise NotImplementedError


@dataclass(frozen=True)
class SofteningLaw:
    """Friction after a bond breaks, as a ratio of the peak tanφ.

    ``ratio(D) = residual + (peak - residual) * exp(-D / decay)`` with D the damage
    of the sequence: the fraction of its edges broken so far (0..1). ``decay = inf``
    keeps the ratio at ``peak``.
    """

    peak: float = 1.0
    residual: float = 1.0
    decay: float = math.inf

    def ratio(self, damage: float | np.ndarray) -> float | np.ndarray:
        if math.isinf(self.decay):
            return self.peak + 0.0 * np.asarray(damage)
        return self.residual + (self.peak - self.residual) * np.exp(-np.asarray(damage)
                                                                    / self.decay)


class SofteningModel(Plugin):
    """How friction changes after a bond breaks."""

    role = "softening"

    def law(self, tan_phi: float) -> SofteningLaw:
        raise NotImplementedError


class FailureCriterion(Plugin):
    """Decides, at one trial factor F, which sequences have slid.

    All arrays are flat over S sequences; ``ptr`` (S+1,) gives each sequence's
    slice. ``load`` and ``capacity`` are the current plain load and capacity of
    each edge (after the cascade at this F), ``broken`` is E3.
    """

    role = "criterion"

    def slid(self, e1: np.ndarray, broken: np.ndarray, load: np.ndarray,
             capacity: np.ndarray, ptr: np.ndarray, factor: float) -> np.ndarray:
        """(S,) bool."""
        raise NotImplementedError


@dataclass
class ReferenceResult:
    """What a reference method returns.

    fs : (S,) FS per given surface, NaN where the method has no answer (see flags).
    flags : (S,) int bit mask, method-defined, documented in the plugin.
    fs_min : the method's own critical FS (may come from its own search).
    critical : its critical surface, if any.
    arrays : extra per-surface or search arrays to store under /references/<name>.
    notes : human-readable summary (criterion, counts of flagged surfaces, ...).
    """

    fs: np.ndarray
    flags: np.ndarray
    fs_min: float
    critical: SlipSurface | None = None
    arrays: dict[str, np.ndarray] = field(default_factory=dict)
    notes: str = ""


class ReferenceMethod(Plugin):
    """A method to compare against (limit equilibrium, DEM strength reduction, ...)."""

    role = "references"
    needs_state: ClassVar[bool] = False

    def evaluate(self, scene: Scene, surfaces: list[SlipSurface],
                 state: ParticleState | None, seed: int) -> ReferenceResult:
        raise NotImplementedError


ROLES: dict[str, type[Plugin]] = {
    "source": ParticleSource,
    "graph": GraphBuilder,
    "surfaces": SurfaceGenerator,
    "weights": WeightModel,
    "softening": SofteningModel,
    "criterion": FailureCriterion,
    "references": ReferenceMethod,
}
"""Study section -> role base class."""
