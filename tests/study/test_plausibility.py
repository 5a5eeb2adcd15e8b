"""Plausibility before work (docs/validation.md, "Plausibility"): units, the packing against
the scene, what lies against the ground, and messages that point at the fix. The refusals
themselves are cases of the bad-study corpus (tests/data/bad/); here: the warnings, the
checks' thresholds on both sides, and the tension crack's mechanics."""

from __future__ import annotations

import dataclasses
import logging
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from geoslope_lem.methods import Solver, evaluate_surfaces

import geoslope
from geoslope.cli import main
from geoslope.study.chart import _source_seconds
from geoslope.study.checks import critical_crack_depth, plausibility, preflight
from geoslope.study.config import StudyError, parse_study

from ..small_study import small_study

SCENE = "scene: {height: 2.0, angle: 60.0, toe: [1.5, 1.0], width: 9.0}"


def study_with(scene_extra: str = "", rest: str = ""):
    text = small_study(rest).replace(SCENE, SCENE[:-1] + scene_extra + "}")
    return parse_study(text, Path("plausible.yaml"))


def test_the_committed_small_study_is_plausible():
    assert plausibility(study_with()) == ([], [])


def test_a_friction_angle_below_1_6_is_warned_not_refused(caplog):
    study = study_with(", material: {friction_angle: 0.26}")
    refuse, warn = plausibility(study)
    assert refuse == []
    assert [p for p, _ in warn] == [("scene", "material", "friction_angle")]
    with caplog.at_level(logging.WARNING, logger="geoslope"):
        preflight(study)
    assert "scene.material.friction_angle: 0.26°: degrees expected" in caplog.text


@pytest.mark.parametrize("extra, refused", [
    (", material: {cohesion: 20}", True),      # 20 Pa in a 2 m slope: c / (γH) 5e-4
    (", material: {cohesion: 200}", False),    # 200 Pa: small, but Pa
    (", material: {cohesion: 0}", False),      # cohesionless
    (", material: {unit_weight: 18.5}", True),
    (", material: {unit_weight: 180}", False),  # warned (outside 5,000-40,000), not refused
])
def test_unit_thresholds(extra, refused):
    refuse, _ = plausibility(study_with(extra))
    assert bool(refuse) == refused, refuse


def test_a_tension_crack_is_refused_past_rankines_depth_or_the_slope():
    mat = geoslope.Material()   # c 20 kPa, γ 18.5 kN/m³, φ 15°: 2c/γ·tan(52.5°) = 2.82 m
    assert critical_crack_depth(mat) == pytest.approx(2 * 20e3 / 18.5e3 * np.tan(np.radians(52.5)))
    assert not plausibility(study_with(", tension_crack_depth: 1.9"))[0]
    assert plausibility(study_with(", tension_crack_depth: 2.0"))[0]    # the 2 m slope
    weak = ", material: {cohesion: 2000, friction_angle: 30}"           # 2c/γ·√3 = 0.37 m
    assert not plausibility(study_with(weak + ", tension_crack_depth: 0.35"))[0]
    [(key, msg)] = plausibility(study_with(weak + ", tension_crack_depth: 0.4"))[0]
    assert key == ("scene", "tension_crack_depth") and "Rankine" in msg


def small_scene(z: float) -> geoslope.Scene:
    mat = geoslope.Material(unit_weight=18e3, cohesion=5e3, friction_angle=20.0)
    return geoslope.slope_scene(height=2.0, angle=45.0, toe=(2.0, 1.0), width=10.0,
                                material=mat, tension_crack_depth=z)


CIRCLES = [geoslope.CircularSurface((cx, cy), r) for cx in np.linspace(1, 6, 11)
           for cy in np.linspace(3.2, 8, 11) for r in np.linspace(0.5, 8, 31)]


def test_a_deeper_crack_drops_no_surface_and_past_every_surface_changes_nothing():
    """Before, circles that never reached the crack's depth were dropped: a 2.5 m crack in
    this 2 m slope left 96 of 1,067 circles and Bishop's minimum 7.21 (1.57 without)."""
    counts, fs = [], []
    for z in (0.0, 0.5, 1.5, 3.5, 5.0):
        scene = small_scene(z)
        cut = [s for s in CIRCLES if s.cuts(scene)]
        counts.append(len(cut))
        fs.append(evaluate_surfaces(scene, cut, Solver("bishop"))[0])
    assert counts[0] > 1000 and len(set(counts)) == 1
    deepest = max(c.crack_depth(small_scene(10.0)) for c in CIRCLES if c.cuts(small_scene(0)))
    assert deepest < 3.5
    np.testing.assert_array_equal(fs[3], fs[4])   # both deeper than every circle reaches


def test_the_crack_depths_are_steps_of_h_over_k_that_nest():
    np.testing.assert_array_equal(small_scene(0.0).crack_depths(), [0.0])
    np.testing.assert_allclose(small_scene(0.6).crack_depths(), [0, 0.25, 0.5, 0.6])
    deeper = set(small_scene(1.0).crack_depths())
    assert set(small_scene(0.5).crack_depths()) <= deeper and len(deeper) == 5
    alone = dataclasses.replace(small_scene(0.6), tension_crack_steps=0)
    np.testing.assert_array_equal(alone.crack_depths(), [0.6])
    with pytest.raises(ValueError, match="tension_crack_steps"):
        dataclasses.replace(small_scene(0.6), tension_crack_steps=-1)
    with pytest.raises(StudyError, match="tension_crack_steps"):
        study_with(", tension_crack_depth: 0.5, tension_crack_steps: -1")


def test_the_least_fs_over_the_crack_depths_cannot_rise_with_a_deeper_crack():
    """Baker (1981): the given depth is the deepest a crack opens; every surface takes its
    least FS over the depths k·H/K up to it (`Scene.crack_depths`). Depths on those steps
    (0.25 m here) have nested depth sets, so on the committed small packing the graph
    method's and Bishop's minima cannot rise with the depth: by construction, not by luck.
    Before, both rose (graph 3.036 at 1.0 m to 4.048 at 1.95 m). At d = 0 both are the
    uncracked run's, to the bit."""
    from geoslope.study.run import analyse, run_study

    res = run_study(study_with(rest="references: [{plugin: bishop}]\n"))
    variant, scene = res.study.variants[0], res.study.scene
    step = scene.height / scene.tension_crack_steps
    graph, bishop = [], []
    for z in (0.0, 2 * step, 4 * step, 6 * step, 7 * step):
        cracked = dataclasses.replace(scene, tension_crack_depth=z)
        v = analyse(variant, res.state, cracked, res.surfaces, res.sequences,
                    res.graph.n_vertices, variant.reduction)
        fs = evaluate_surfaces(cracked, res.surfaces, Solver("bishop"))[0]
        graph.append(v.fs_min)
        bishop.append(np.nanmin(fs))
        assert set(np.unique(v.crack_depth)) <= set(cracked.crack_depths())
        if z == 0:
            np.testing.assert_array_equal(v.fs, res.variants[0].fs)
            ref = res.references["bishop"].fs   # NaN where a rejected flag is set
            np.testing.assert_array_equal(fs[np.isfinite(ref)], ref[np.isfinite(ref)])
    assert np.all(np.diff(graph) <= 0) and np.all(np.diff(bishop) <= 0)
    assert graph[-1] < graph[0] and bishop[-1] < bishop[0]   # the crack does matter


def test_chart_source_time_leaves_the_calibration_out():
    res = SimpleNamespace(timings={"source": 205.0},
                          state=SimpleNamespace(provenance={"calibration_seconds_here": 201.0}))
    assert _source_seconds(res) == pytest.approx(4.0)
    res.state.provenance = {}
    assert _source_seconds(res) == 205.0


def test_packing_against_the_scene():
    scene = geoslope.slope_scene(height=0.6, angle=60.0, toe=(0.5, 0.3), width=1.5)
    rng = np.random.default_rng(1)
    xy = np.column_stack([rng.uniform(0, 1.5, 200), rng.uniform(0, 0.9, 200)])
    r = np.full(200, 0.02)
    assert scene.packing_problems(xy, r) == []
    outside, extent = scene.packing_problems(xy * 1000, r * 1000)
    assert "outside the scene's domain" in outside and "in mm?" in extent
    far = xy.copy()
    far[:40, 0] += 100.0
    assert scene.packing_problems(far, r)[0].startswith("40 particle(s) lie outside")
    bad = xy.copy()
    bad[17, 1] = np.nan
    assert scene.packing_problems(bad, r) == [
        f"particle 17 (of 200): centre ({bad[17, 0]:.4g}, nan) m is not finite (1 such)"]


@pytest.mark.parametrize("argv, expect", [
    (["--set", "scene.height=3", "validate", "S"], "--set goes after the subcommand"),
    (["validate", "S", "--set", "scene.height", "3"], "--set scene.height=3"),
])
def test_set_written_in_the_wrong_place_or_way(argv, expect, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert expect in err and "Traceback" not in err, err


def test_a_set_on_a_list_item_names_the_override_not_only_the_line(tmp_path, capsys):
    path = tmp_path / "refs.yaml"
    path.write_text(small_study("references:\n  - plugin: bishop\n  - plugin: spencer\n"
                                "    lambda_max: 3\n"))
    assert main(["validate", str(path), "--set", "references.1.plugin=log-spiral"]) == 2
    err = capsys.readouterr().err
    assert "references.1.lambda_max (with --set references.1.plugin=log-spiral)" in err, err


def test_a_non_finite_centre_from_a_source_names_the_source_and_the_particle(monkeypatch):
    from geoslope_io.state_file import StateFile

    from geoslope.study.run import run_study

    data = Path(__file__).resolve().parents[1] / "data"
    nan_file = data / "bad" / "files" / "state_nan_centre.h5"
    monkeypatch.setattr(StateFile, "check", lambda self, scene: None)  # past validate's check
    study = parse_study(small_study().replace(str(data / "slope_small.h5"), str(nan_file)))
    with pytest.raises(ValueError, match=r"source plugin 'state-file'.*particle 17 \(of 1063\)"
                                         r".*state_nan_centre\.h5"):
        run_study(study)


def test_a_water_table_above_the_toe_is_warned_above_the_crest_refused():
    toe_pond = ", water_table: [[0.0, 1.2], [9.0, 1.5]]"   # ground 1 m at the toe, 3 m crest
    refuse, warn = plausibility(study_with(toe_pond))
    assert refuse == [] and [p for p, _ in warn] == [("scene", "water_table")]
    [(key, msg)] = plausibility(study_with(", water_table: [[0.0, 1.2], [9.0, 3.2]]"))[0]
    assert key == ("scene", "water_table") and "above the crest" in msg
