"""Hook specifications: how a plugin package tells geoslope what it provides.

A plugin module implements one ``register_*`` hook per role it fills (the role's
``hook``, `geoslope.roles.base`) and names itself in its distribution's ``geoslope``
entry-point group. Every hook has the same contract:

- it takes no argument and returns a list of classes derived from the role's base class
  (an empty list, or None, for none); geoslope collects the lists of all modules;
- it is called once per process, when the plugin registry first indexes the plugins (the
  first study parsed, ``geoslope plugins``), through pluggy (``GEOSLOPE_TRACE_HOOKS=1``
  prints the calls), each module's implementation on its own; a registry built by hand
  (``PluginRegistry()``) calls them again;
- each class it returns is checked: one of the wrong role, or whose ``reads`` / ``writes``
  name fields not in `geoslope.FIELDS` or not at the role's location, is skipped and
  reported by ``geoslope plugins`` (the latter also to a study that names it); a hook that
  raises is reported the same way, and the other plugins keep working; a second class with
  a role's ``name`` replaces the first, with a warning;
- a study section names a class by its ``name`` (``plugin: NAME``), and geoslope builds it
  as ``Cls(params)`` while parsing the study, once per section that names it (a variant's
  own sections included).

A hook must not import heavy modules or compile anything: keep that for the plugin's
methods.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import pluggy

if TYPE_CHECKING:
    from geoslope.roles.base import (
        FailureCriterion,
        GraphBuilder,
        ParticleSource,
        ReferenceMethod,
        SofteningModel,
        SurfaceGenerator,
        WeightModel,
    )

hookspec = pluggy.HookspecMarker("geoslope")
hookimpl = pluggy.HookimplMarker("geoslope")


@hookspec
def register_particle_sources() -> list[type[ParticleSource]]:
    """The `ParticleSource` subclasses the module provides (study section ``source``).

    No default: without a ``source`` the graph-method stages are skipped. ``check(scene)``
    runs before any work (``geoslope validate`` and every run); the run then makes its
    packing with ``load(scene, seed)``.
    """


@hookspec
def register_graph_builders() -> list[type[GraphBuilder]]:
    """The `GraphBuilder` subclasses the module provides (study section ``graph``).

    Default ``void-cells``. The run builds the void graph of its packing with
    ``build(state)``.
    """


@hookspec
def register_surface_generators() -> list[type[SurfaceGenerator]]:
    """The `SurfaceGenerator` subclasses the module provides (study section ``surfaces``).

    Default ``circular``. ``count(scene)`` runs before any work; the trial surfaces come
    from ``generate(scene, state)``, or from ``search(scene, context)`` for a class with
    ``needs_analysis``.
    """


@hookspec
def register_weight_models() -> list[type[WeightModel]]:
    """The `WeightModel` subclasses the module provides (study section ``weights``).

    A variant may name its own; the default is the ``method`` preset's. The run weighs
    each valid edge sequence of each variant with ``weights(state, sequence, surface, scene)``.
    """


@hookspec
def register_softening_models() -> list[type[SofteningModel]]:
    """The `SofteningModel` subclasses the module provides (study section ``softening``).

    A variant may name its own; the default is the ``method`` preset's. Each variant's
    strength reduction uses the law that ``law(tan_phi)`` returns, tabulated.
    """


@hookspec
def register_failure_criteria() -> list[type[FailureCriterion]]:
    """The `FailureCriterion` subclasses the module provides (study section ``criterion``).

    A variant may name its own; the default is the ``method`` preset's. The strength
    reduction asks ``slid(...)`` at each trial factor it tries, for all the sequences still
    standing at once.
    """


@hookspec
def register_reference_methods() -> list[type[ReferenceMethod]]:
    """The `ReferenceMethod` subclasses the module provides (study section ``references``).

    The section is a list, empty by default; each entry builds its own instance, and
    the run asks each for ``evaluate(scene, surfaces, state, seed)`` on the study's trial
    surfaces.
    """
