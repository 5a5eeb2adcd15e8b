"""geoslope: stability of cohesive granular slopes from the particle scale up.

Public API for users and plugin authors: the names in ``__all__`` and the module
`geoslope.testing` (contract checks for plugin authors); plugins use nothing else
(docs/plugin-authoring.md). Importing this package compiles no Numba kernel and
imports no plotting library.
"""

from geoslope.agreement import Agreement, agreement
from geoslope.bond_strength import cohesion_bond_strength
from geoslope.edge_sequence import EdgeSequence, EdgeWeights
from geoslope.fields import FIELDS, FieldInfo
from geoslope.grading import RadiusField
from geoslope.hookspecs import hookimpl
from geoslope.paths import InputFile, StudyPath
from geoslope.polygon import inside_polygon, polygon_area
from geoslope.progress import progress_bar
from geoslope.roles import (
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
from geoslope.scene import Layer, Material, Scene, slope_scene
from geoslope.slip_surface import (
    CircularSurface,
    PolylineSurface,
    SlipSurface,
    surface_from_params,
    surface_kinds,
)
from geoslope.state import (
    ExtraGroup,
    ParticleState,
    Walls,
    contact_force_vectors,
    particles_touching_walls,
)
from geoslope.status import Status
from geoslope.surface_distance import SurfaceDistance, surface_distance
from geoslope.threads import thread_budget
from geoslope.void_graph import OUTSIDE, VoidGraph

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
    "particles_touching_walls", "polygon_area",
    "progress_bar", "slope_scene", "surface_distance", "thread_budget", "__version__",
]


def load_results(path):
    """Read a results file written by ``geoslope run`` (see docs/results-format.md)."""
    from geoslope.results import load_results as _load

    return _load(path)
