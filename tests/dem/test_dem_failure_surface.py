"""The failure surface read off a DEM displacement field: synthetic fields, then a real slide."""

import re
from pathlib import Path

import numpy as np
import pytest
from geoslope_dem.params import ReductionParams
from geoslope_dem.plugin import DemStrengthReduction
from geoslope_dem.reference.failure_surface import extract_failure_surface, otsu_threshold

import geoslope

DATA = Path(__file__).parents[1] / "data"
TOE = np.array([1.5, 1.0])


@pytest.fixture(scope="module")
def packing() -> tuple[geoslope.Scene, geoslope.ParticleState]:
    """tests/data/slope_small.h5 (1,063 disks, r 0.05–0.1 m) and its scene."""
    scene = geoslope.slope_scene(height=2.0, angle=60.0, toe=tuple(TOE), width=9.0, base=0.0)
    return scene, geoslope.ParticleState.load(DATA / "slope_small.h5")


def rotation(xy: np.ndarray, centre: np.ndarray, radius: float, angle: float = 0.05
             ) -> tuple[np.ndarray, np.ndarray]:
    """(N, 2) displacement of a rigid clockwise rotation of the disks inside the circle."""
    inside = np.hypot(*(xy - centre).T) < radius
    c, s = np.cos(angle), np.sin(angle)
    rel = xy[inside] - centre
    u = np.zeros_like(xy)
    u[inside] = np.stack([c * rel[:, 0] + s * rel[:, 1], -s * rel[:, 0] + c * rel[:, 1]],
                         axis=1) - rel
    return u, inside


def test_otsu_splits_two_populations():
    rng = np.random.default_rng(1)
    values = np.r_[rng.uniform(0.0, 0.01, 900), rng.uniform(0.2, 0.3, 100)]
    assert 0.01 <= otsu_threshold(values) <= 0.2


@pytest.mark.parametrize("centre", [(2.0, 3.5), (2.5, 4.0), (3.0, 5.0)])
def test_a_rigid_rotation_inside_a_toe_circle_is_recovered(packing, centre):
    scene, state = packing
    centre = np.array(centre)
    radius = float(np.hypot(*(TOE - centre)))
    u, inside = rotation(state.xy, centre, radius)
    # the bed creeps elastically, up to 5 % of the slowest mass particle
    rng = np.random.default_rng(3)
    slow = np.hypot(*u[inside].T).min()
    u[~inside] = rng.uniform(-0.035, 0.035, (int((~inside).sum()), 2)) * slow
    f = extract_failure_surface(state, u, np.zeros(state.n_contacts, bool), scene)
    rmax, rbar = state.radius.max(), state.radius.mean()
    assert np.sum(f.moved != inside) <= 2
    assert f.walls == ()
    assert np.hypot(*(np.array(f.circle.center) - centre)) < rmax
    assert f.circle.radius == pytest.approx(radius, abs=rmax)
    true = geoslope.CircularSurface(centre, radius)
    d = geoslope.surface_distance(f.polyline, true, scene)
    assert d.mean < 0.5 * rbar and d.max < 2.5 * rmax
    assert geoslope.surface_distance(f.circle, true, scene).mean < 0.25 * rbar
    # the polyline runs from ground to ground: its ends lie on the ground surface
    ends = f.polyline.vertices[[0, -1]]
    assert ends[:, 1] == pytest.approx(scene.ground_y(ends[:, 0]))


def test_broken_bonds_on_the_surface_count_as_near(packing):
    scene, state = packing
    centre = np.array([2.5, 4.0])
    radius = float(np.hypot(*(TOE - centre)))
    u, _ = rotation(state.xy, centre, radius)
    inside = np.hypot(*(state.xy - centre).T) < radius
    crossing = state.bonded & (inside[state.i] != inside[state.j])
    f = extract_failure_surface(state, u, crossing, scene)
    assert f.band_broken == 1.0 and f.broken_near == 1.0
    far = state.bonded & (state.point[:, 0] > 6.0)
    mixed = extract_failure_surface(state, u, crossing | far, scene)
    assert mixed.band_broken == 1.0
    assert mixed.broken_near == pytest.approx(crossing.sum() / (crossing | far).sum(), abs=0.02)
    half = extract_failure_surface(state, u, crossing & (state.point[:, 0] < 3.0), scene)
    assert 0.2 < half.band_broken < 0.8


def test_a_mass_sliding_on_the_base_follows_the_wall(packing):
    scene, state = packing
    block = state.xy[:, 0] < 3.0
    u = np.where(block[:, None], [-0.1, 0.0], 0.0)
    f = extract_failure_surface(state, u, np.zeros(state.n_contacts, bool), scene)
    assert "base" in f.walls
    v = f.polyline.vertices
    low = (v[:, 0] > 0.5) & (v[:, 0] < 2.5)
    assert low.any() and np.all(v[low, 1] < state.radius.max())


def test_the_dem_slide_gives_a_surface_between_mass_and_bed(small_scene, bonded):
    res = DemStrengthReduction(ReductionParams()).evaluate(small_scene, [], bonded, seed=0)
    a = res.arrays
    n, m = bonded.n_particles, bonded.n_contacts
    assert isinstance(res.critical, geoslope.PolylineSurface)
    assert a["particle_displacement"].shape == (n, 2) and a["moved"].shape == (n,)
    assert a["broken"].shape == (m,) and a["band_points"].shape[1] == 2
    assert a["circle_fit"].shape == (3,)
    assert a["surface_factor"] == a["factor"][a["slid"]].min()
    assert 0 < a["moved"].sum() < n
    side = res.critical.signed_distance(bonded.xy)
    assert np.mean(side[a["moved"]] < 0) > 0.9, "the mass lies above its surface"
    assert np.mean(side[~a["moved"]] > 0) > 0.9, "the bed lies below it"
    ran = int(re.search(r"failure surface after (\d+) steps", res.notes).group(1))
    assert ran <= int(a["trial_steps"]) + ReductionParams().surface_steps
    assert ran > a["series"][a["series_trial"] == np.argmin(np.where(a["slid"], a["factor"],
                                                                    np.inf)), 0].max()
