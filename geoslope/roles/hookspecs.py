"""Hook specifications: how a plugin package tells geoslope what it provides.

A plugin module implements one ``register_*`` hook per role it fills (the role's
``hook``, `geoslope.roles.base`) and names itself in its distribution's ``geoslope``
entry-point group. Each hook takes no argument and returns a list of classes derived
from the role's base class. geoslope calls every hook once per process, through pluggy
(``GEOSLOPE_TRACE_HOOKS=1`` prints the calls), and checks each class it gets: a class of
the wrong role, or whose ``reads`` / ``writes`` name fields not in `geoslope.FIELDS`, is
skipped and reported by ``geoslope plugins``; a hook that raises is reported the same
way and the other plugins keep working. A hook must not import heavy modules or compile
anything: keep that for the plugin's methods.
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
    """The `ParticleSource` subclasses the module provides (study section ``source``)."""


@hookspec
def register_graph_builders() -> list[type[GraphBuilder]]:
    """The `GraphBuilder` subclasses the module provides (study section ``graph``)."""


@hookspec
def register_surface_generators() -> list[type[SurfaceGenerator]]:
    """The `SurfaceGenerator` subclasses the module provides (study section ``surfaces``)."""


@hookspec
def register_weight_models() -> list[type[WeightModel]]:
    """The `WeightModel` subclasses the module provides (study section ``weights``)."""


@hookspec
def register_softening_models() -> list[type[SofteningModel]]:
    """The `SofteningModel` subclasses the module provides (study section ``softening``)."""


@hookspec
def register_failure_criteria() -> list[type[FailureCriterion]]:
    """The `FailureCriterion` subclasses the module provides (study section ``criterion``)."""


@hookspec
def register_reference_methods() -> list[type[ReferenceMethod]]:
    """The `ReferenceMethod` subclasses the module provides (study section ``references``)."""
