"""The roles a plugin can fill: one base class each, the one place a role is declared.

A role base class carries everything the core needs to know about the role: ``role``
(its study section and key), ``hook`` (the hookspec plugins register it with,
`geoslope.roles.hookspecs`), ``default`` (the plugin used when the section is left out),
``many`` (the section is a list) and ``writes_at`` (the field location its plugins write,
`geoslope.model.fields`). `ROLES`, the plugin manager's hooks, the study's default plugins
and the study schema are derived from them; adding a role is one class here (decorated
with `_role`) and one hookspec.

A plugin class sets ``name`` (what studies write after ``plugin:``), a one-line
``description``, a ``Params`` model (its config schema, with defaults and ranges) and,
Landlab style, the fields it ``reads`` and ``writes`` (names from `geoslope.FIELDS`).
The study runner builds it as ``Cls(params)`` with validated ``Params``. The contract
of every method is in its docstring and in docs/plugin-authoring.md.
"""

from __future__ import annotations

import math
from abc import abstractmethod
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from geoslope.model.settings import Settings
from geoslope.roles.presets import DEFAULT_METHOD, METHODS

if TYPE_CHECKING:
    from collections.abc import Callable
    from pathlib import Path

    from geoslope.model.edge_sequence import EdgeSequence, EdgeWeights
    from geoslope.model.scene import Scene
    from geoslope.model.slip_surface import SlipSurface
    from geoslope.model.state import ParticleState
    from geoslope.model.void_graph import VoidGraph

__all__ = [
    "PluginParams", "Plugin", "ParticleSource", "GraphBuilder", "SurfaceGenerator",
    "WeightModel", "SofteningModel", "SofteningLaw", "FailureCriterion", "ReferenceMethod",
    "ReferenceResult", "SearchContext", "ROLES", "read_only", "READ_ONLY_HINT",
]

READ_ONLY_HINT = ("the arrays geoslope hands a plugin are read-only (numpy flags.writeable = "
                  "False): work on a copy (np.array(x)) instead")
"""What an error adds when a plugin wrote into an array the core handed it."""


def read_only(a: np.ndarray) -> np.ndarray:
    """A view of `a` that cannot be written (no copy): what the core hands a plugin."""
    view = np.asarray(a).view()
    view.flags.writeable = False
    return view


class PluginParams(Settings):
    """Base of every plugin's config schema: unknown keys and non-finite numbers are errors."""


class Plugin:
    """Common part of all roles.

    Each role base class marks the method its plugins must write with `abc.abstractmethod`
    (checked by `geoslope.testing.check_plugin`). ``params`` is the validated ``Params``
    instance; a plugin must not modify it, nor any argument the core passes to its methods
    (states, graphs, sequences, scenes).
    """

    role: ClassVar[str] = ""
    hook: ClassVar[str] = ""
    default: ClassVar[str | None] = None
    many: ClassVar[bool] = False
    writes_at: ClassVar[str | None] = None
    name: ClassVar[str] = ""
    description: ClassVar[str] = ""
    Params: ClassVar[type[PluginParams]] = PluginParams
    reads: ClassVar[tuple[str, ...]] = ()
    writes: ClassVar[tuple[str, ...]] = ()

    def __init__(self, params: PluginParams | None = None) -> None:
        self.params = params if params is not None else self.Params()
        if not isinstance(self.params, self.Params):
            raise TypeError(f"{self.name}: params must be {self.Params.__name__}")


ROLES: dict[str, type[Plugin]] = {}
"""Study section -> role base class, in the order of the study's stages."""


def _role(cls: type[Plugin]) -> type[Plugin]:
    """Declare `cls` a role: list it in `ROLES` under its study section."""
    ROLES[cls.role] = cls
    return cls


def _preset(role: str) -> str:
    """The plugin the default graph method (`geoslope.roles.presets`) uses for `role`."""
    return METHODS[DEFAULT_METHOD][role]["plugin"]


@_role
class ParticleSource(Plugin):
    """Produces the packing: scene + config -> `ParticleState`. Section ``source``; none by
    default (without it the graph-method stages are skipped)."""

    role = "source"
    hook = "register_particle_sources"
    writes_at = "state"

    @abstractmethod
    def load(self, scene: Scene, seed: int) -> ParticleState:
        """The packing of `scene` (m, SI) for random `seed` (>= 0).

        Must return a `ParticleState` whose optional fields (`geoslope.FIELDS`) are those
        in ``writes``; a packing unfit to analyse says why in ``provenance["collapsed"]``.
        Must not modify `scene`. Raises ValueError naming the file, line or parameter
        for bad input.
        """
        raise NotImplementedError

    def figures(self, state: ParticleState, outdir: Path, dpi: int) -> list[Path]:
        """PNG figures of what the source added to `state` (e.g. its calibration, from
        ``state.extras``), written into `outdir` at `dpi` when a study's figures are on.

        Returns their paths (none by default). Must not modify `state`.
        """
        return []

    def check(self, scene: Scene) -> None:
        """Check the files the source reads, before any work.

        Called by ``geoslope validate`` and before a run; raises ValueError naming the
        file and line. The default checks nothing. Must not modify `scene`.
        """

    def radius_range(self) -> tuple[float, float] | None:
        """Smallest and largest radius (m) the source will make, if known before it runs.

        Used by the pre-run checks (particle count, slope size). Must be cheap. The
        default reads ``rmin`` and ``rmax`` from the params, if the schema has them;
        None otherwise.
        """
        lo, hi = getattr(self.params, "rmin", None), getattr(self.params, "rmax", None)
        if isinstance(lo, int | float) and isinstance(hi, int | float):
            return float(lo), float(hi)
        return None


@_role
class GraphBuilder(Plugin):
    """`ParticleState` -> `VoidGraph`. Section ``graph``, ``void-cells`` by default."""

    role = "graph"
    hook = "register_graph_builders"
    default = "void-cells"
    writes_at = "graph"

    @abstractmethod
    def build(self, state: ParticleState) -> VoidGraph:
        """The void graph of `state`'s packing (N particles, M contacts).

        Must return a `VoidGraph` (V vertices, vertex 0 the outside; E edges, each a
        contact of `state`). Must not modify `state`. Raises ValueError if the packing
        has no graph.
        """
        raise NotImplementedError


@_role
class SurfaceGenerator(Plugin):
    """Scene (and packing, if any) -> trial `SlipSurface` list. Section ``surfaces``,
    ``circular`` by default."""

    role = "surfaces"
    hook = "register_surface_generators"
    default = "circular"
    writes_at = "surfaces"
    needs_state: ClassVar[bool] = False
    """True if `generate` needs the packing; otherwise it is tried before any work starts
    (and a study without a particle source that sets it is refused)."""
    needs_analysis: ClassVar[bool] = False
    """True if the generator searches the packing's void graph with the study's weight
    model: the runner builds the graph first and calls `search` instead of `generate`
    (set ``needs_state`` too; a study without a particle source is refused)."""
    kinds: ClassVar[tuple[str, ...] | None] = None
    """The surface kinds (`SlipSurface.kind`) it returns, None if not known before it runs:
    ``geoslope validate`` checks them against the references' `ReferenceMethod.kinds`
    when the generator needs the packing (otherwise it sees the surfaces themselves)."""

    @abstractmethod
    def generate(self, scene: Scene, state: ParticleState | None) -> list[SlipSurface]:
        """The trial surfaces (m) that cut the slope of `scene`.

        `state` is the packing when ``needs_state`` is True, else None. Must return a list
        of `SlipSurface`, dropping those that do not cut the ground. Must not modify
        `scene` or `state`. Raises ValueError (prefixed ``surfaces:``) when none is left.
        """
        raise NotImplementedError

    def search(self, scene: Scene, context: SearchContext) -> list[SlipSurface]:
        """The trial surfaces (m) found on the void graph of `context` with its weight
        model, for a generator with ``needs_analysis``; the same contract as `generate`.

        Must not modify `scene` or anything in `context`. The default raises
        NotImplementedError.
        """
        raise NotImplementedError

    def count(self, scene: Scene) -> int | None:
        """Number of trial surfaces `generate` will try (before dropping), None if unknown.

        Must be cheap for any config (it is checked against ``limits.surfaces``
        before `generate` runs).
        """
        return None


@dataclass(frozen=True)
class SearchContext:
    """What a surface generator with ``needs_analysis`` searches (`SurfaceGenerator.search`).

    state : the packing. graph : its void graph. weights : the study's weight model (of
    its first variant), whose `WeightModel.weights` gives the edges' load and strength.
    trace : the edge sequence the study will score a surface with (the core's path search,
    docs/method.md §4, with the study's ``sequences`` settings).
    """

    state: ParticleState
    graph: VoidGraph
    weights: WeightModel
    trace: Callable[[SlipSurface], EdgeSequence]


@_role
class WeightModel(Plugin):
    """E1, E2 before and after the bond breaks, E3 for the edges of one sequence. Section
    ``weights``; by default the default method's (`geoslope.roles.presets`)."""

    role = "weights"
    hook = "register_weight_models"
    default = _preset("weights")
    writes_at = "weights"

    @property
    def impact_factor(self) -> float:
        """Multiplier on passed-on load for the breakage check (dimensionless, >= 1; paper
        §4.2.1). The default reads ``impact_factor`` from the params, else 2."""
        return float(getattr(self.params, "impact_factor", 2.0))

    @property
    def load_passing(self) -> str:
        """How a run of broken edges sheds load: "edge" (each its own overload, the paper)
        or "run" (the run's net overload, a yielded zone); see
        `geoslope.method.strength_reduction.reduce_strength`."""
        return str(getattr(self.params, "load_passing", "edge"))

    @abstractmethod
    def weights(self, state: ParticleState, sequence: EdgeSequence, surface: SlipSurface,
                scene: Scene) -> EdgeWeights:
        """The weights of the K edges of `sequence`, the dual path of `surface` in `state`.

        Must return an `EdgeWeights` of K entries in the sequence's order (N·m per
        thickness for a circle, N for a polyline), E1, E2 finite, carrying only the
        optional fields in ``writes``. Must not modify its arguments. An exception is
        reported as a ValueError naming the plugin and the surface.
        """
        raise NotImplementedError


@dataclass(frozen=True)
class SofteningLaw:
    """Friction after a bond breaks, as a ratio of the peak tanφ, a function of the damage D.

    D is the damage of the sequence: the fraction of its edges broken so far (0..1).
    This class is the exponential law ``ratio(D) = residual + (peak - residual) *
    exp(-D / decay)`` (``decay = inf`` keeps the ratio at ``peak``); a subclass may
    override `ratio` with any law. The engine tabulates ``ratio`` at every D a sequence
    can reach (k / n for its n edges) and reads the table in Numba, so the law is
    evaluated exactly (`geoslope.method.strength_reduction.ratio_table`); it must take a NumPy
    array of damages and return one finite ratio >= 0 each (docs/plugin-authoring.md).
    """

    peak: float = 1.0
    residual: float = 1.0
    decay: float = math.inf

    def ratio(self, damage: float | np.ndarray) -> float | np.ndarray:
        """Ratio (dimensionless) at damage D, a float or an array (n,) -> (n,)."""
        if math.isinf(self.decay):
            return self.peak + 0.0 * np.asarray(damage)
        return self.residual + (self.peak - self.residual) * np.exp(-np.asarray(damage)
                                                                    / self.decay)


@_role
class SofteningModel(Plugin):
    """How friction changes after a bond breaks. Section ``softening``; by default the
    default method's (`geoslope.roles.presets`)."""

    role = "softening"
    hook = "register_softening_models"
    default = _preset("softening")

    @abstractmethod
    def law(self, tan_phi: float) -> SofteningLaw:
        """The softening law for a peak friction coefficient `tan_phi` (dimensionless, >= 0).

        Must return a `SofteningLaw` whose ``ratio`` is finite and >= 0 on damage in
        [0, 1]. An exception is reported as a ValueError naming the plugin.
        """
        raise NotImplementedError


@_role
class FailureCriterion(Plugin):
    """Decides, at one trial factor F, which sequences have slid. Section ``criterion``;
    by default the default method's (`geoslope.roles.presets`).

    All arrays are flat over S sequences; ``ptr`` (S+1,) gives each sequence's
    slice. ``load`` and ``capacity`` are the current plain load and capacity of
    each edge (after the cascade at this F), ``broken`` is E3.
    """

    role = "criterion"
    hook = "register_failure_criteria"
    default = _preset("criterion")

    @abstractmethod
    def slid(self, e1: np.ndarray, broken: np.ndarray, load: np.ndarray,
             capacity: np.ndarray, ptr: np.ndarray, factor: float) -> np.ndarray:
        """Which of the S sequences have slid at trial factor `factor` (> 0).

        `e1`, `load`, `capacity` (E,) float in the weights' units, `broken` (E,) bool,
        `ptr` (S+1,) int64. A criterion that reads packing fields (``reads``, a field per
        contact or per particle) gets each as a keyword argument of its name after
        `factor`, one value per edge like the others: a contact field at the edge's
        contact, a particle field at its sliding-mass particle. Must return an (S,) bool
        array; every array is read-only (the engine reuses them). An exception is
        reported as a ValueError naming the plugin.
        """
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


@_role
class ReferenceMethod(Plugin):
    """A method to compare against (limit equilibrium, DEM strength reduction, ...).
    Section ``references``, a list; none by default."""

    role = "references"
    hook = "register_reference_methods"
    many = True
    needs_state: ClassVar[bool] = False
    """True if `evaluate` needs the packing (a study without a particle source that
    names the method is refused)."""
    kinds: ClassVar[tuple[str, ...] | None] = None
    """The surface kinds (`SlipSurface.kind`) `evaluate` takes, None for any. A study
    whose surfaces include another kind is warned by ``geoslope validate``; the run hands
    the method only the surfaces of its kinds and marks the others not evaluated (NaN)."""

    @abstractmethod
    def evaluate(self, scene: Scene, surfaces: list[SlipSurface],
                 state: ParticleState | None, seed: int) -> ReferenceResult:
        """The method's FS for each of the S `surfaces` of `scene`, and its own critical FS.

        `state` is the packing, if the study has one (always when ``needs_state``);
        `seed` (>= 0) for random methods. Must return a `ReferenceResult` with (S,)
        ``fs`` and ``flags``. Must not modify its arguments. Raises ValueError when
        the scene is outside what the method handles.
        """
        raise NotImplementedError
