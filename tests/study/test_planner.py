"""The planner (`resolution: auto`, `geoslope plan`): the planned run against the full one."""

from __future__ import annotations

import json

import h5py
import numpy as np
import pytest

from geoslope import load_results
from geoslope.cli import main
from geoslope.model.scene import slope_scene
from geoslope.model.slip_surface import CircularSurface
from geoslope.study.circle_search import SearchConfig
from geoslope.study.planner import format_plan
from geoslope.study.surface_search import SurfaceSearch

SMALL = """
title: small planner scene
seed: 1
scene: {height: 2.0, angle: 60.0, toe: [1.5, 1.0], width: 9.0, base: 0.0}
source: {plugin: numba-dem, rmin: 0.05, rmax: 0.1, bond_factor: 3.0, tolerance: 1.0e-3}
surfaces:
  plugin: circular
  centers: {x: [0.5, 3.0, 0.25], y: [3.0, 5.0, 0.25]}
  radii: {through_toe: true, extra: 6, step: 0.15}
references:
  - {plugin: bishop}
outputs: {dir: out, figures: false}
"""


@pytest.fixture
def small(tmp_path):
    path = tmp_path / "small.yaml"
    path.write_text(SMALL)
    return path


def test_replayed_search_finds_the_minimum_of_a_bowl_from_a_coarse_set():
    """The starting set's replay: the circle search from a coarse subset of the candidates
    reaches the bowl's minimum between them (below every candidate), scoring fewer."""
    scene = slope_scene(height=2.0, angle=60.0, toe=(1.5, 1.0), width=9.0)
    grid = [CircularSurface((x, y), r) for x in np.arange(0.5, 3.01, 0.25)
            for y in np.arange(3.0, 5.01, 0.25) for r in np.arange(2.0, 4.01, 0.25)]
    grid = [c for c in grid if c.cuts(scene)]
    truth = np.array([1.63, 4.21, 3.37])

    seen = []

    def fs_of(circles):
        p = np.array([c.params for c in circles])
        f = 1.0 + np.sum(((p - truth) / 0.5) ** 2, axis=1)
        seen.extend(f)
        return f

    fs = fs_of(grid)
    seen.clear()
    search = SurfaceSearch(grid, scene, SearchConfig(), min_step=0.05)
    coarse = search.farthest(search.min_coarse, int(np.argmax(fs)))  # from the worst
    assert len(coarse) < len(grid) / 10
    found, scored = search.replay(fs_of, fs, coarse)
    assert found == min(seen) < fs.min()  # between the candidates
    assert scored == len(coarse) + len(seen) < len(grid)
    assert found - 1.0 <= 3 * (0.05 / 0.5) ** 2  # within the last step of the minimiser


def test_planned_run_meets_its_target_against_the_full_run(small, tmp_path, capsys):
    full, planned = tmp_path / "full", tmp_path / "planned"
    assert main(["-q", "run", str(small), "-o", str(full)]) == 0
    capsys.readouterr()
    assert main(["-q", "run", str(small), "--set", "resolution=auto", "-o", str(planned)]) == 0
    out = capsys.readouterr().out
    assert out.index("plan for") < out.index("analysis")  # shown before the run's summary
    a, b = load_results(full / "results.h5"), load_results(planned / "results.h5")
    target = 0.05
    assert abs(b.fs_min / a.fs_min - 1) <= target, (a.fs_min, b.fs_min)
    fa, fb = (float(r.references["bishop"]["fs_min"]) for r in (a, b))
    assert abs(fb / fa - 1) <= target, (fa, fb)
    ca, cb = (json.loads(r.attrs["counts"]) for r in (a, b))
    assert cb["particles"] < 0.8 * ca["particles"]  # the far field is gone
    # the search starts from few of the grid's circles, and scores fewer in all
    assert cb["surfaces"] - cb["searched"] < 0.3 * (ca["surfaces"] - ca["searched"])
    assert cb["surfaces"] < ca["surfaces"]
    assert cb["searched"] > 0  # the planned run searched on from its starting set
    with h5py.File(planned / "results.h5") as h5:
        plan = h5["plan"].attrs
        assert plan["target_error"] == target
        assert plan["text"].startswith("plan for") and plan["text"] in out
        errors = json.loads(plan["expected_error"])
        assert max(errors.values()) <= target
        assert json.loads(plan["domain"])[1] < 9.0  # the far field is cut
        assert plan["fs_window"] == 0.1
    old = tmp_path / "old.h5"  # as written before the FS window had its name
    old.write_bytes((planned / "results.h5").read_bytes())
    with h5py.File(old, "r+") as h5:
        h5["plan"].attrs["band"] = h5["plan"].attrs["fs_window"]
        del h5["plan"].attrs["fs_window"]
    capsys.readouterr()
    assert main(["show", str(old)]) == 0
    assert f"{old}: small planner scene" in capsys.readouterr().out


def test_plan_prints_its_parts_and_runs_no_dem(small, capsys, monkeypatch):
    from geoslope.roles.registry import get_registry

    cls = get_registry().get("source", "numba-dem")

    def no_dem(*_):
        raise AssertionError("the plan ran the DEM")

    monkeypatch.setattr(cls, "load", no_dem)
    assert main(["-q", "plan", str(small)]) == 0
    out = capsys.readouterr().out
    for part in ("domain: x", "particle size:", "expected particles:", "surface search:",
                 "expected time:", "expected error, bishop",
                 "not planned without a measured graded run", "measure it: --set"):
        assert part in out, part


def _runs(band, graph_fs, seconds, key="fine_region"):
    """A full and a graded run's summaries as `planner._measurements` reads them (`key`: the
    graded run's name of its fine region; packings graded before fine_region wrote band)."""
    def run(fs, t, grading):
        return {"path": "r.h5", "fs": fs, "seed": 1, "grading": grading,
                "timings": {"source": t}, "counts": {"particles": 100},
                "references": {"bishop": {"fs": 1.3, "trials": 0}}}
    return (run(1.50, 10.0, None),
            run(graph_fs, seconds, {key: band, "coarse_factor": 2.0}))


@pytest.mark.parametrize("graph_fs, seconds, chosen, why", [
    (1.505, 6.0, True, "planned (measured"),
    (1.56, 6.0, False, "off by more than the share"),
    (1.505, 12.0, False, "it took no less time"),
])
def test_graded_packing_is_planned_when_measured_within_the_share_and_cheaper(
        small, graph_fs, seconds, chosen, why):
    """The band follows the candidates; the measured graded run decides, by its FS against
    the full run's (target 0.05: 1.67 % a part) and its time."""
    from geoslope.model.grading import RadiusField
    from geoslope.study.config import load_study
    from geoslope.study.planner import _grading, make_plan

    study = load_study(small)
    plan = make_plan(study)
    assert plan.grading is not None and not plan.graded
    band = np.array(plan.grading["fine_region"])
    field = RadiusField(band, 2.0, 1e-6)
    for s in plan.surfaces:  # every candidate runs inside the fine region
        p = s.sample(100)
        assert np.all(field.distance(p[study.scene.below_ground(p)]) == 0.0)
    assert 0.2 < plan.graded_ratio < 1.0
    margin = 0.1 * 2.0 + 3.0 * 0.1
    full, graded = _runs(band.tolist(), graph_fs, seconds)
    spec, ok, _, note, errs = _grading(study, plan.surfaces, margin, plan.domain, "graph",
                                       None, full, graded, 0.05 / 3)
    assert ok is chosen and why in note, note
    assert errs["graph"] == pytest.approx(abs(graph_fs / 1.5 - 1))
    assert "bishop" not in errs  # a scene-only method does not depend on the packing
    with_dem = load_study(small, ["references=[{plugin: bishop}, "
                                  "{plugin: dem-strength-reduction}]"])
    note = _grading(with_dem, plan.surfaces, margin, plan.domain, "graph", None, full, graded,
                    0.05 / 3)[3]
    assert "no FS of dem-strength-reduction in both runs" in note  # every packing method
    other = _runs((band + 0.5).tolist(), graph_fs, seconds)
    assert not _grading(study, plan.surfaces, margin, plan.domain, "graph", None, *other,
                        0.05 / 3)[1]
    older = _runs(band.tolist(), graph_fs, seconds, key="band")  # graded before the rename
    assert _grading(study, plan.surfaces, margin, plan.domain, "graph", None, *older,
                    0.05 / 3)[1] is chosen


@pytest.mark.parametrize("value", ["0", "1", "-0.1", "1.5"])
def test_bad_target_error_names_the_key(small, value, capsys):
    assert main(["-q", "plan", str(small), "--set", f"target_error={value}"]) == 2
    err = capsys.readouterr().err
    assert "target_error" in err and "(0, 1)" in err


def test_scene_too_small_for_any_plan_names_the_key(small, capsys):
    assert main(["-q", "plan", str(small), "--set", "scene.height=0.5",
                 "--set", "scene.toe=[1.5, 0.2]"]) == 2
    err = capsys.readouterr().err
    assert "scene.height" in err or "scene.toe" in err


CHART = """method,family,resolution,seeds,fs,fs_sd
graph method (mohr-coulomb),graph,H/r̄ = 10,3,1.60,0.01
graph method (mohr-coulomb),graph,H/r̄ = 15,3,1.52,0.01
graph method (mohr-coulomb),graph,H/r̄ = 20,3,1.51,0.01
graph method (mohr-coulomb),graph,"H/r̄ = 20, 30 % of the surfaces",3,1.40,0.01
graph method (mohr-coulomb),graph,H/r̄ = 27 (study),3,1.50,0.01
bishop,lem,search 3×3 centres × 3 radii,1,1.33,
bishop,lem,search 5×5 centres × 5 radii,1,1.30,
bishop,lem,search 15×15 centres × 15 radii,1,1.299,
"""


@pytest.mark.parametrize("target, size", [(0.05, 20), (0.1, 15), (0.01, None)])
def test_particle_size_is_the_coarsest_measured_within_the_share(small, tmp_path, capsys,
                                                                 target, size):
    """|ΔFS| + standard error against the finest size, within target / 3; H/r̄ 10 would
    fail the slope-size check (2 m < 10 r_max); surface subsets do not count. The
    limit-equilibrium searches likewise, against the method's finest search."""
    chart = tmp_path / "speed_accuracy.csv"
    chart.write_text(CHART, encoding="utf-8")
    assert main(["-q", "plan", str(small), "--set", f"target_error={target}",
                 "--set", f"planner.measurements=[{chart}]"]) == 0
    out = capsys.readouterr().out
    line = next(x for x in out.splitlines() if "particle size" in x)
    if target == 0.05:  # 3 × 3 is 2.4 % off the finest (15), 5 × 5 0.08 %
        assert "bishop's own search: 5 × 5 centres × 5 radii" in out
    if size is None:
        assert "(H/r̄ 27): the study's: no measured size within" in line
    else:
        assert f"H/r̄ {size}, the coarsest measured size" in line
        assert f"(H/r̄ {size}):" in line  # the radii planned


def test_planner_band_is_read_as_fs_window_with_a_note(small, capsys):
    """``planner.band``, the FS window's old name, still plans the same, with a note."""
    from geoslope.study.config import StudyError, load_study
    from geoslope.study.planner import make_plan

    with pytest.warns(FutureWarning, match=r"planner\.band is now planner\.fs_window"):
        old = load_study(small, ["planner.band=0.05"])
    new = load_study(small, ["planner.fs_window=0.05"])
    assert old.config.planner == new.config.planner and new.config.planner.fs_window == 0.05
    with pytest.warns(FutureWarning):  # the planned study is derived from it
        a = make_plan(old)
    b = make_plan(new)
    assert a.candidates == b.candidates < make_plan(load_study(small)).candidates
    assert "within 5% of it" in format_plan(a)
    with pytest.raises(StudyError, match="keep fs_window") as info:
        load_study(small, ["planner.band=0.05", "planner.fs_window=0.05"])
    assert [where for where, _ in info.value.errors] == ["planner"]


def test_auto_resolution_is_refused_in_a_sweep(small, capsys):
    assert main(["-q", "validate", str(small), "--set", "resolution=auto",
                 "--set", "seeds=2"]) == 2
    assert "resolution: auto plans one run" in capsys.readouterr().err


def test_a_planned_graded_packing_is_in_the_overrides_particles_and_times(small, monkeypatch):
    """With a measured graded run within the share and faster, the planned study is graded
    (its `source.grading` the proposal), the expected particles are the graded estimate and
    the expected source time is the graded run's own."""
    import geoslope.study.planner as planner
    from geoslope.study.config import load_study

    study = load_study(small)
    proposed = planner.make_plan(study)  # no measurements: proposed, not planned
    band = proposed.grading["fine_region"]
    full, graded = _runs(band, 1.502, 4.0)
    monkeypatch.setattr(planner, "_measurements", lambda _: ([], full, graded))
    plan = planner.make_plan(study)
    assert plan.graded and plan.grading["fine_region"] == band
    assert any(o.startswith("source.grading=") for o in plan.overrides)
    assert plan.study.source.params.grading.coarse_factor == 2.0  # the planned study's
    assert plan.particles == round(proposed.particles * plan.graded_ratio)
    assert plan.particles < proposed.particles
    assert plan.times["source"] == pytest.approx(4.0)
    error, how = plan.errors["graph method (mohr-coulomb)"]["particle size"]
    assert error == pytest.approx(0.002 / 1.5) and how == "measured (graded run)"
