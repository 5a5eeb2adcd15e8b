"""Shared small bonded slope for the numba-dem tests (about 400 disks, a few seconds)."""

import pytest
from geoslope_dem.lab import calibration as cal
from geoslope_dem.lab.biaxial import biaxial, specimens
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


@pytest.fixture(scope="module")
def reachable_calibration(request, tmp_path_factory):
    """(start run, specimens, targets, cache folder, calibration) for the test module's `LAB`
    and `TRUTH`: targets measured on the calibration's own specimen (consolidated with its
    starting micro parameters) at the micro parameters `TRUTH`, so they are reachable; the
    calibration starts 8 % away in kn and μp and 20 % away in the bond strength (the start
    on the calibration's grid, so that it consolidates this very specimen)."""
    lab, truth = request.module.LAB, request.module.TRUTH
    run = DemParams().run()
    start = cal.with_micro(run, cal.on_grid(truth["kn"] / 1.08),
                           cal.on_grid(truth["friction"] / 1.08), 0.0)
    spec = specimens(start, list(lab.pressures), lab.width, lab.height, lab.seed)
    measured = biaxial(cal.with_micro(run, truth["kn"], truth["friction"], truth["bond"]),
                       truth["bond"], truth["bond"], list(lab.pressures), lab.width,
                       lab.height, lab.seed, consolidated=spec,
                       inertial_number=lab.inertial_number, max_strain=lab.max_strain)
    targets = {"cohesion": measured.peak.cohesion,
               "friction_angle": measured.peak.friction_angle, "young": measured.young}
    cache = tmp_path_factory.mktemp("calibration")
    found = cal.calibrate(start, targets, lab, cache, start_bond=1.2 * truth["bond"])
    return start, spec, targets, cache, found
