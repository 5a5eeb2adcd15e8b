"""geoslope: stability of cohesive granular slopes from the particle scale up.

Public API for users and plugin authors. Importing this package compiles no
Numba kernel and imports no plotting library.
"""

from geoslope.agreement import Agreement, agreement
from geoslope.edge_sequence import EdgeSequence, EdgeWeights
from geoslope.hookspecs import hookimpl
from geoslope.paths import InputFile, StudyPath
from geoslope.progress import progress_bar
from geoslope.roles import (
    FailureCriterion,
    GraphBuilder,
    ParticleSource,
    Plugin,
    PluginParams,
    ReferenceMethod,
    ReferenceResult,
    SofteningLaw,
    SofteningModel,
    SurfaceGenerator,
    WeightModel,
)
from geoslope.scene import Layer, Material, Scene, slope_scene
from geoslope.slip_surface import CircularSurface, PolylineSurface, SlipSurface
from geoslope.state import ExtraGroup, ParticleState, Walls, contact_force_vectors
from geoslope.surface_distance import SurfaceDistance, surface_distance
from geoslope.void_graph import OUTSIDE, VoidGraph

__version__ = "0.1.0"

__all__ = [
    "Agreement", "CircularSurface",
    "EdgeSequence", "EdgeWeights", "ExtraGroup", "FailureCriterion", "GraphBuilder",
    "InputFile", "StudyPath",
    "Layer", "Material", "OUTSIDE", "ParticleSource", "ParticleState", "Plugin",
    "PluginParams", "PolylineSurface", "ReferenceMethod", "ReferenceResult", "Scene",
    "SlipSurface", "SofteningLaw", "SofteningModel", "SurfaceDistance", "SurfaceGenerator",
    "VoidGraph", "Walls", "WeightModel", "agreement", "contact_force_vectors", "hookimpl",
    "load_results",
    "progress_bar", "slope_scene", "surface_distance", "__version__",
]


def load_results(path):
    """Read a results file written by ``geoslope run`` (see docs/results-format.md)."""
    from geoslope.results import load_results as _load

    return _load(path)
