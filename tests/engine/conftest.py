"""The committed small slope (tests/data/slope_small.h5) traced along four circles."""

from pathlib import Path

import pytest

import geoslope
from geoslope.method.path_search import trace_sequences
from geoslope.roles.registry import get_registry

DATA = Path(__file__).parents[1] / "data" / "slope_small.h5"
SCENE = geoslope.slope_scene(height=2.0, angle=60.0, toe=(1.5, 1.0), width=9.0, base=0.0)
CIRCLES = [((1.25, 3.5), 2.76), ((1.5, 3.75), 3.0), ((1.25, 3.75), 3.01), ((2.0, 3.25), 2.5)]


@pytest.fixture(scope="session")
def traced():
    """(state, surfaces, sequences) of the small slope: four toe-region circles, all valid."""
    state = geoslope.ParticleState.load(DATA)
    builder = get_registry().get("graph", "void-cells")
    graph = builder(builder.Params()).build(state)
    surfaces = [geoslope.CircularSurface(c, r) for c, r in CIRCLES]
    seqs = trace_sequences(graph, state, SCENE, surfaces)
    assert all(s.valid for s in seqs)
    return state, surfaces, seqs
