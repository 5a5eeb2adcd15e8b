"""Where methods fail: the cases of configs/cases/ at reduced size, each failure mode asserted
(benchmarks/failing_methods.py runs them at full size; docs/validation.md)."""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

import geoslope
from geoslope.study.config import load_study, parse_study
from geoslope.study.run import run_study

from ..small_study import small_study

ROOT = Path(__file__).resolve().parents[2]
CASES = ROOT / "configs" / "cases"


SLICES = ("bishop", "janbu", "spencer", "morgenstern-price")


def no_dem(path: Path, search: tuple[str, ...] = ()) -> list[str]:
    """Overrides that drop the packing and the references that need one, and the own
    circle search of the slice methods not in `search` (those read their FS on the
    study's circles)."""
    refs = [r | ({"search": False} if r["plugin"] in SLICES and r["plugin"] not in search
                 else {})
            for r in yaml.safe_load(path.read_text())["references"]
            if not str(r["plugin"]).startswith("dem-")]
    return ["source=null", "references=" + json.dumps(refs)]


def grid_min(result) -> float:
    """Smallest FS over the study's circles (NaN where the method has none)."""
    return float(np.nanmin(result.fs))


def _benchmark():
    spec = importlib.util.spec_from_file_location("failing_methods",
                                                  ROOT / "benchmarks" / "failing_methods.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault(spec.name, module)
    spec.loader.exec_module(module)
    return module


def references(name: str, search: tuple[str, ...] = ()) -> tuple[geoslope.Scene, dict]:
    """A case's scene and the scene-only references on its (reduced) trial circles; the
    slice methods in `search` also run their own circle search."""
    bench = _benchmark()
    path = CASES / f"{name}.yaml"
    study = load_study(path, bench.quick_overrides(path) + no_dem(path, search))
    surfaces = study.surfaces.generate(study.scene, None)
    return study.scene, {r.name: r.evaluate(study.scene, surfaces, None, 1)
                         for r in study.references if not r.needs_state}


def test_every_case_validates_and_has_a_reference():
    bench = _benchmark()
    paths = sorted(CASES.glob("*.yaml"))
    assert len(paths) >= 10
    for path in paths:
        study = load_study(path)
        assert study.config.title.startswith("case: ")
        ref = bench.reference(study.scene, bishop=1.0)
        assert np.isfinite(ref.fs) and ref.fs > 0, path.stem


def test_steep_cohesive_slope_spencer_and_mp_have_no_admissible_solution_on_many_circles():
    _, refs = references("steep-cohesive-80", search=("bishop",))
    for name in ("spencer", "morgenstern-price"):
        flags = refs[name].flags
        tension = (flags & (4 | 16 | 32)) != 0   # no_solution, negative_normal, interslice
        assert tension.mean() > 0.2, name
        # where the flags reject the circle there is no number
        assert np.all(np.isnan(refs[name].fs[(flags & 4) != 0]))
    ub = refs["log-spiral"].fs_min
    assert refs["bishop"].fs_min == pytest.approx(ub, rel=0.03)


def test_undrained_slope_matches_taylors_chart_where_methods_converge():
    """φ = 0: Bishop and the bound give Taylor's chart. Spencer and M–P fail to converge on
    most circles; where they do they equal Bishop (moment balance alone sets F when φ = 0),
    elsewhere they give no number, so their own minimum lies above Taylor's."""
    scene, refs = references("undrained-taylor-60")
    taylor = scene.material.cohesion / (0.191 * scene.material.unit_weight * scene.height)
    assert refs["log-spiral"].fs_min == pytest.approx(taylor, rel=0.005)
    assert grid_min(refs["bishop"]) == pytest.approx(taylor, rel=0.02)
    bishop = refs["bishop"].fs
    for name in ("spencer", "morgenstern-price"):
        fs = refs[name].fs
        ok = np.isfinite(fs) & np.isfinite(bishop)
        assert np.isnan(fs).mean() > 0.5 and ok.any(), name
        np.testing.assert_allclose(fs[ok], bishop[ok], rtol=1e-6)
        assert grid_min(refs[name]) >= grid_min(refs["bishop"]) - 1e-9, name


def test_cohesionless_slope_approaches_the_infinite_slope_from_above():
    scene, refs = references("cohesionless-infinite-25")
    infinite = np.tan(np.radians(35.0)) / np.tan(np.radians(25.0))
    assert refs["log-spiral"].fs_min == pytest.approx(infinite, rel=1e-9)
    for name in ("bishop", "spencer"):
        assert infinite * 0.995 < grid_min(refs[name]) < infinite * 1.05, name


def test_vertical_cut_is_a_vertical_cut():
    scene, refs = references("vertical-cut-90", search=("bishop",))
    face = np.diff(scene.ground, axis=0)
    assert face[:, 0].min() < 1e-3 and face[:, 1].max() == pytest.approx(5.0)
    assert np.isfinite(refs["log-spiral"].fs_min)
    assert refs["bishop"].fs_min == pytest.approx(refs["log-spiral"].fs_min, rel=0.05)


def test_capped_iterations_leave_no_number_where_they_did_not_converge():
    _, refs = references("lem-no-convergence")
    for name in ("spencer", "morgenstern-price"):
        stopped = (refs[name].flags & 2) != 0
        assert stopped.mean() > 0.5, name
        assert np.all(np.isnan(refs[name].fs[stopped])), name


def test_circles_that_leave_the_domain_are_dropped_and_counted():
    bench = _benchmark()
    path = CASES / "surfaces-leave-domain.yaml"
    study = load_study(path, bench.quick_overrides(path) + no_dem(path))
    tried = study.surfaces.count(study.scene)
    kept = study.surfaces.generate(study.scene, None)
    assert tried is not None and len(kept) < 0.7 * tried
    assert all(s.cuts(study.scene) for s in kept)


def test_pore_pressure_and_crack_lower_the_graph_fs_on_the_same_packing():
    """The graph method sees the water table, the crack and the crack's water (docs/method.md
    §5b), and its FS falls as the slices' does, on the same circles (no circle search)."""
    rest = "references:\n  - {plugin: bishop, search: false}\nsearch: false\n"
    water = "  water_table: [[0, 1.0], [1.5, 1.0], [3.0, 2.2], [9.0, 2.2]]\n"
    crack = "  tension_crack_depth: 0.4\n"
    full = crack + "  tension_crack_water: 1.0\n"
    out = {}
    for name, extra in (("dry", ""), ("water", water), ("crack", crack), ("full", full)):
        text = small_study(rest).replace(
            "scene: {height: 2.0, angle: 60.0, toe: [1.5, 1.0], width: 9.0}",
            "scene:\n  height: 2.0\n  angle: 60.0\n  toe: [1.5, 1.0]\n  width: 9.0\n" + extra)
        res = run_study(parse_study(text, Path(f"{name}.yaml")))
        out[name] = (res.variants[0].fs_min, np.nanmin(res.references["bishop"].fs))
    for name in ("water", "crack"):
        assert out[name][0] < out["dry"][0], name
        assert out[name][1] < out["dry"][1], name
    assert out["full"][0] < out["crack"][0] and out["full"][1] < out["crack"][1]


def test_water_in_the_crack_lowers_every_slice_method_and_the_bound_is_not_evaluated():
    _, dry = references("tension-crack-45")
    _, wet = references("tension-crack-water-45")
    for name in SLICES:
        assert grid_min(wet[name]) < grid_min(dry[name]), name
    assert np.isnan(wet["log-spiral"].fs_min) and "tension crack" in wet["log-spiral"].notes


def test_gentle_slope_reads_above_f_max_for_the_graph_and_a_number_for_the_slices():
    _, refs = references("gentle-safe-15")
    assert grid_min(refs["bishop"]) > 5.0
    bench = _benchmark()
    path = CASES / "gentle-safe-15.yaml"
    study = load_study(path, bench.quick_overrides(path) + ["references=[]"])
    res = run_study(study)
    v = res.variants[0]
    assert v.scored > 0 and v.fs_label() == "> 5.0" and np.isnan(v.fs_min)


def test_collapsed_and_unstable_dem_slopes_stop_the_study_with_the_packing_saved(tmp_path):
    bench = _benchmark()
    for name, why in (("dem-collapse-weak-bonds", "does not stand"),
                      ("dem-unstable-timestep", "dt_safety")):
        path = CASES / f"{name}.yaml"
        study = load_study(path, bench.quick_overrides(path) + ["references=[]"])
        checkpoint = tmp_path / f"{name}.h5"
        with pytest.raises(ValueError, match=why):
            run_study(study, checkpoint=checkpoint)
        if why == "does not stand":
            assert checkpoint.exists()


def test_tiny_packing_scores_what_it_can_and_counts_the_rest():
    """12 diameters high: each surface is scored or invalid with a stated reason, the
    reasons add up, and no invalid surface carries an FS."""
    from geoslope.model.outcome import invalid_reasons
    from geoslope.model.status import Status

    bench = _benchmark()
    path = CASES / "tiny-packing.yaml"
    res = run_study(load_study(path, bench.quick_overrides(path) + ["references=[]"]))
    v = res.variants[0]
    invalid = v.status == Status.INVALID
    assert sum(invalid_reasons(res.sequences).values()) == invalid.sum()
    assert all(q.reason for q in res.sequences if not q.valid)
    assert np.all(np.isnan(v.fs[invalid])) and v.scored == (~invalid).sum() > 0
    assert np.isfinite(v.fs_min) and v.fs_min == np.nanmin(v.fs)


def test_without_a_closed_form_the_reference_is_bishop_and_says_so():
    scene = geoslope.slope_scene(height=2.0, angle=60.0, toe=(1.5, 1.0), width=9.0)
    wet = dataclasses.replace(scene, water_table=np.array([[0.0, 1.5], [9.0, 2.5]]))
    bench = _benchmark()
    ref = bench.reference(wet, bishop=1.234)
    assert ref.fs == 1.234 and "Bishop" in ref.source


def test_rattlers_and_a_detached_cluster_are_refused_and_counted_never_scored():
    """The constructed packing (configs/cases/data/rattlers_detached.py, reproduced here
    from tests/data) has rattlers and a cluster floating in the sliding masses: every
    surface holding the cluster, or rattlers past `rattler_weight`, is invalid with its
    reason, counted, without an FS; the surfaces left are scored."""
    from geoslope.method.path_search import (
        SequencesConfig,
        detached_particles,
        particles_touching_walls,
        rattlers,
    )
    from geoslope.model.outcome import invalid_reasons
    from geoslope.model.status import Status

    spec = importlib.util.spec_from_file_location(
        "rattlers_detached", CASES / "data" / "rattlers_detached.py")
    make = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(make)
    built = make.build()
    saved = geoslope.ParticleState.load(make.TARGET)
    for name in ("radius", "mass", "i", "j", "fn", "fs", "bonded"):
        np.testing.assert_array_equal(getattr(saved, name), getattr(built, name), name)
    loose = np.flatnonzero(rattlers(saved))
    cluster = np.flatnonzero(detached_particles(
        saved, particles_touching_walls(saved, 1e-3 * float(saved.radius.mean()))))
    assert len(loose) > 10 and len(cluster) >= 3
    bench = _benchmark()
    path = CASES / "rattlers-detached.yaml"
    res = run_study(load_study(path, bench.quick_overrides(path) + ["references=[]"]))
    v = res.variants[0]
    why = invalid_reasons(res.sequences)
    assert any("detached" in k for k in why) and any("rattlers" in k for k in why)
    invalid = v.status == Status.INVALID
    assert sum(why.values()) == invalid.sum() and np.all(np.isnan(v.fs[invalid]))
    assert 0 < v.scored < len(res.surfaces)
    scene = res.study.scene
    for surface, seq in zip(res.surfaces, res.sequences, strict=True):
        if not seq.valid:
            continue
        lo, hi = np.sort(surface.ground_crossings(scene)[:, 0])

        def held(index, surface=surface, lo=lo, hi=hi):
            xy = saved.xy[index]
            return index[(surface.signed_distance(xy) < 0) & (xy[:, 0] > lo) & (xy[:, 0] < hi)]

        assert len(held(cluster)) == 0   # a floating cluster is never in a scored mass
        weight = saved.mass[held(loose)].sum()
        assert weight <= 0.01 * (weight + saved.mass[seq.in_mass].sum())
    # past the rattlers (the cluster's ring of them), the cluster alone still refuses a
    # surface: the flood fill, which follows contacts, never reaches it
    from geoslope.method.path_search import SequenceTracer

    tracer = SequenceTracer(res.graph, res.state, scene,
                            settings=SequencesConfig(rattler_weight=0.5))
    holding = [s for s in res.surfaces
               if (s.signed_distance(saved.xy[cluster]) < 0).all()]
    assert len(holding) > 10
    assert all("detached" in tracer.trace(s).reason for s in holding)


def test_a_miss_is_a_number_or_a_stated_bound_off_the_reference_by_more_than_the_accuracy():
    misses = _benchmark().misses
    assert not misses(1.05, None, 1.0, 0.10) and misses(1.2, None, 1.0, 0.10)
    assert not misses(float("nan"), None, 1.0, 0.10)          # a stated failure: no claim
    above = (5.0, np.inf)                                      # "> 5.0"
    assert not misses(float("nan"), above, 6.37, 0.10)
    assert not misses(float("nan"), above, 4.6, 0.10)
    assert misses(float("nan"), above, 3.29, 0.10)
    below = (0.0, 0.5)                                         # "<= 0.5"
    assert not misses(float("nan"), below, 0.52, 0.10) and misses(float("nan"), below, 0.6, 0.10)
