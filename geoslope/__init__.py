"""geoslope: stability of cohesive granular slopes from the particle scale up.

Public API for users and plugin authors: the names in ``__all__`` and the module
`geoslope.testing` (contract checks for plugin authors); plugins use nothing else
(docs/plugin-authoring.md). Importing this package compiles no Numba kernel and
imports no plotting library.
"""

from geoslope.analysis.agreement import Agreement, agreement
from geoslope.analysis.surface_distance import SurfaceDistance, surface_distance
from geoslope.method.bond_strength import cohesion_bond_strength
from geoslope.model.edge_sequence import EdgeSequence, EdgeWeights
from geoslope.model.fields import FIELDS, FieldInfo
from geoslope.model.grading import RadiusField
from geoslope.model.paths import InputFile, StudyPath
from geoslope.model.polygon import inside_polygon, polygon_area
from geoslope.model.scene import Layer, Material, Scene, slope_scene
from geoslope.model.slip_surface import (
    CircularSurface,
    PolylineSurface,
    SlipSurface,
    surface_kinds,
)
from geoslope.model.state import (
    ExtraGroup,
    ParticleState,
    Walls,
    contact_force_vectors,
    particles_touching_walls,
)
from geoslope.model.status import Status
from geoslope.model.void_graph import OUTSIDE, VoidGraph
from geoslope.roles.base import (
    FailureCriterion,
    GraphBuilder,
    ParticleSource,
    Plugin,
    PluginParams,
    ReferenceMethod,
    ReferenceResult,
    SearchContext,
    SofteningLaw,
    SofteningModel,
    SurfaceGenerator,
    WeightModel,
)
from geoslope.roles.hookspecs import hookimpl
from geoslope.roles.registry import plugin_class, surface_from_params
from geoslope.runtime.progress import progress_bar
from geoslope.runtime.threads import thread_budget

__version__ = "0.1.0"

__all__ = [
    "Agreement", "CircularSurface",
    "EdgeSequence", "EdgeWeights", "ExtraGroup", "FIELDS", "FailureCriterion", "FieldInfo",
    "GraphBuilder",
    "InputFile", "StudyPath",
    "Layer", "Material", "OUTSIDE", "ParticleSource", "ParticleState", "Plugin",
    "PluginParams", "PolylineSurface", "RadiusField", "ReferenceMethod", "ReferenceResult",
    "Scene",
    "SearchContext",
    "SlipSurface", "SofteningLaw", "SofteningModel", "Status", "SurfaceDistance",
    "SurfaceGenerator", "surface_from_params", "surface_kinds",
    "VoidGraph", "Walls", "WeightModel", "agreement", "cohesion_bond_strength",
    "contact_force_vectors", "hookimpl", "inside_polygon", "load_results",
    "particles_touching_walls", "plugin_class", "polygon_area",
    "progress_bar", "slope_scene", "surface_distance", "thread_budget", "__version__",
]


def load_results(path):
    """Read a results file written by ``geoslope run`` (see docs/results-format.md)."""
    from geoslope.io.results import load_results as _load

    return _load(path)
