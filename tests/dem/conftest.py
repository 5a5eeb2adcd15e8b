"""Shared small bonded slope for the numba-dem tests (about 400 disks, a few seconds)."""

import pytest
from geoslope_dem.params import DemParams
from geoslope_dem.plugin import NumbaDem

import geoslope

SMALL = {"height": 1.5, "angle": 60.0, "toe": (1.0, 0.8), "width": 5.0, "base": 0.0}


@pytest.fixture(scope="session")
def small_scene() -> geoslope.Scene:
    return geoslope.slope_scene(**SMALL)


@pytest.fixture(scope="session")
def bonded(small_scene) -> geoslope.ParticleState:
    return NumbaDem(DemParams()).load(small_scene, seed=10007)
