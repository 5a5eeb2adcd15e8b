"""The graph method's circle search (`geoslope.study.circle_search`): on an FS whose minimiser
is known it lands within a particle radius of it; on the committed packing it starts from
the grid, never ends above it, and its circles are in the map and the results file."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from geoslope.io.output import write_results
from geoslope.method.fs_map import vertex_fs
from geoslope.model.scene import slope_scene
from geoslope.model.slip_surface import CircularSurface
from geoslope.study.circle_search import CircleSearch, SearchConfig
from geoslope.study.config import StudyError, parse_study
from geoslope.study.run import run_study

from ..small_study import SMALL, small_study

SCENE = slope_scene(height=2.0, angle=60.0, toe=(1.5, 1.0), width=9.0)
R_MEAN = 0.07  # m, the particle scale of the objective below
GRID = np.array([(x, y, r) for x in np.arange(0.5, 3.01, 0.5) for y in np.arange(3.0, 5.51, 0.5)
                 for r in np.arange(2.0, 4.51, 0.5)])


def _piecewise_bowl(truth: np.ndarray):
    """A graph-like FS of circles: a bowl about `truth` (cx, cy, r), constant on cells of
    the particle scale (the edge sequence changes only when the circle moves a particle)."""
    def fs(circles: list[CircularSurface]) -> np.ndarray:
        p = np.array([c.params for c in circles])
        cell = np.round((p - truth) / R_MEAN)  # the cell of the minimiser is 0
        return (1.2 + 0.02 * np.sum(cell ** 2, axis=1))[None, :]
    return fs


def _grid_fs(fs_of, grid: np.ndarray) -> np.ndarray:
    ok = [CircularSurface(p[:2], p[2]).cuts(SCENE) for p in grid]
    f = np.full(len(grid), np.nan)
    f[ok] = fs_of([CircularSurface(p[:2], p[2]) for p in grid[ok]])[0]
    return f[None, :]


@pytest.mark.parametrize("truth", [(1.63, 4.21, 3.37),  # between the grid's points
                                   (1.37, 3.88, float(np.hypot(1.37 - 1.5, 3.88 - 1.0)))])
def test_search_lands_within_a_particle_radius_of_a_known_minimiser(truth):
    """Free circles and the through-toe family (the second minimiser passes the toe)."""
    truth = np.array(truth)
    fs_of = _piecewise_bowl(truth)
    f0 = _grid_fs(fs_of, GRID)
    search = CircleSearch(fs_of, SCENE, SearchConfig(), step=0.5, min_step=R_MEAN)
    best = search.run(GRID, f0)[0]
    found = float(fs_of([CircularSurface(best[:2], best[2])])[0, 0])
    assert found < np.nanmin(f0)
    assert np.all(np.abs(best - truth) <= 1.5 * R_MEAN), (best, truth)
    assert found == pytest.approx(1.2, abs=0.02 * 3 + 1e-12)  # the minimiser's cell or next
    assert search.evaluations <= SearchConfig().max_evaluations


def test_search_respects_its_budget_and_never_scores_a_circle_twice():
    seen = []

    def fs_of(circles):
        seen.extend(tuple(np.round(c.params, 9)) for c in circles)
        return _piecewise_bowl(np.array([1.63, 4.21, 3.37]))(circles)

    search = CircleSearch(fs_of, SCENE, SearchConfig(max_evaluations=40), 0.5, R_MEAN)
    search.run(GRID, _grid_fs(_piecewise_bowl(np.array([1.63, 4.21, 3.37])), GRID))
    assert len(seen) == len(set(seen)) == search.evaluations <= 40


@pytest.fixture(scope="module")
def searched():
    return run_study(parse_study(small_study("references: [{plugin: bishop}]\n")))


def test_searched_minimum_is_at_most_the_grid_minimum_and_in_the_map(searched, tmp_path):
    res = searched
    v = res.variants[0]
    flag = res.searched
    assert flag is not None and flag.sum() == res.counts["searched"] > 0
    assert not flag[:np.argmax(flag)].any() and flag[np.argmax(flag):].all()  # appended
    grid_min = np.nanmin(np.where(~flag & v.slid, v.fs, np.nan))
    assert v.fs_min <= grid_min
    # the map is the minimum over every surface scored, the searched ones included
    whole = vertex_fs(len(v.vertex_fs), res.sequences, np.where(v.slid, v.fs, np.inf))
    np.testing.assert_array_equal(v.vertex_fs, whole)
    if v.fs_min < grid_min:  # the critical circle is a searched one; its vertices show it
        assert flag[v.critical]
        on_it = res.sequences[v.critical].vertices
        assert np.all(v.vertex_fs[on_it[on_it > 0]] == v.fs_min)
    assert len(res.references["bishop"].fs) == len(res.surfaces)
    path = write_results(res, tmp_path / "results.h5")
    with h5py.File(path) as h5:
        np.testing.assert_array_equal(h5["surfaces/searched"][()], flag)


def test_searched_circle_is_a_local_minimum_at_the_particle_scale(searched):
    """No circle of the compass stencil one mean particle radius about the searched
    critical circle (free family) has a lower graph FS: the search stopped at a minimum."""
    from geoslope.study.circle_search import FREE
    from geoslope.study.run import _scorer

    res = searched
    assert res.counts["searched"] < SearchConfig().max_evaluations  # not cut by the budget
    x, f = res.surfaces[res.variants[0].critical].params, res.variants[0].fs_min
    step = float(res.state.radius.mean())
    d = FREE * step
    trial = x + np.column_stack([d[:, 0], d[:, 1], d[:, 1] - d[:, 2]])
    circles = [c for c in (CircularSurface(p[:2], p[2]) for p in trial) if c.cuts(SCENE)]
    _, variants = _scorer(res.study, res.graph, res.state, {})(circles)
    assert np.all(~variants[0].slid | (variants[0].fs >= f))


def test_search_false_scores_the_grid_only():
    res = run_study(parse_study(small_study("search: false\n")))
    assert res.searched is None and "search" not in res.timings
    assert len(res.surfaces) == res.counts["surfaces"] == 51


def test_a_study_without_a_grid_runs_from_the_default_one():
    study = parse_study(f"""
scene: {{height: 2.0, angle: 60.0, toe: [1.5, 1.0], width: 9.0}}
source: {{plugin: state-file, path: {SMALL}}}
search: {{max_evaluations: 30}}
""")
    res = run_study(study)
    grid = res.surfaces[:len(res.surfaces) - int(res.searched.sum())]
    assert len(grid) > 50
    centres = np.array([s.center for s in grid])
    h, toe, crest = 2.0, SCENE.toe, SCENE.crest  # the box of the circular plugin's docstring
    assert centres[:, 0].min() >= toe[0] - 0.5 * h - 1e-9
    assert centres[:, 0].max() <= crest[0] + 0.5 * h + 1e-9
    assert centres[:, 1].min() >= toe[1] + 0.5 * h - 1e-9
    assert np.isfinite(res.variants[0].fs_min)


@pytest.mark.parametrize("section, key", [("search: {starts: 0}", "search.starts"),
                                          ("search: {min_step: -1}", "search.min_step"),
                                          ("search: maybe", "search")])
def test_bad_search_settings_name_the_key(section, key):
    with pytest.raises(StudyError, match=key.replace(".", r"\.")):
        parse_study(small_study(section + "\n"))
