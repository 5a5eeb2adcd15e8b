"""graph-path: the minimum-ratio dual path (Dinkelbach on a DAG) and the generator that
searches critical noncircular surfaces on the void graph (docs/method.md §3a)."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest
from geoslope_surfaces import graph_path, ratio_path
from geoslope_surfaces.graph_path import (
    GraphPath,
    admissible_polyline,
    convex_fit,
    lower_hull,
    turns,
)
from geoslope_surfaces.ratio_path import Dag, min_ratio_path

import geoslope
from geoslope.model.status import Status
from geoslope.study.checks import preflight
from geoslope.study.config import parse_study
from geoslope.study.run import run_study
from geoslope.testing import check_plugin, private_imports

from ..small_study import SMALL


def layered_dag(layers: int, width: int):
    """s, then `layers` layers of `width` nodes joined layer to layer by every edge, then t.

    Returns (dag, s, t, node(layer, k)).
    """
    def node(layer: int, k: int) -> int:
        return 1 + layer * width + k

    s, t = 0, 1 + layers * width
    tail, head = [], []
    for k in range(width):
        tail.append(s)
        head.append(node(0, k))
        tail.append(node(layers - 1, k))
        head.append(t)
    for layer in range(layers - 1):
        for k, q in itertools.product(range(width), repeat=2):
            tail.append(node(layer, k))
            head.append(node(layer + 1, q))
    rank = np.r_[-1.0, np.repeat(np.arange(layers), width), layers].astype(float)
    return Dag(np.array(tail), np.array(head), rank), s, t, node


def all_paths(dag: Dag, s: int, t: int) -> list[list[int]]:
    """Every s-t path of a small DAG, as lists of edge indices (depth-first)."""
    out, stack = [], [(s, [])]
    while stack:
        v, path = stack.pop()
        if v == t:
            out.append(path)
            continue
        for e in np.flatnonzero(dag.tail == v):
            stack.append((int(dag.head[e]), [*path, int(e)]))
    return out


def test_planted_cheapest_ratio_path_is_found():
    # every edge has capacity / load >= 1.5 except the planted path's, at exactly 1.2: the
    # ratio of a path is the load-weighted mean of its edges' ratios, so the planted path
    # (ratio 1.2) is the unique optimum and any other path lies above 1.2
    dag, s, t, node = layered_dag(layers=7, width=6)
    rng = np.random.default_rng(3)
    load = rng.uniform(0.5, 2.0, len(dag.tail))
    cap = rng.uniform(1.5, 3.0, len(dag.tail)) * load
    picks = rng.integers(0, 6, 7)
    chain = [s, *(node(layer, k) for layer, k in enumerate(picks)), t]
    planted = [int(np.flatnonzero((dag.tail == a) & (dag.head == b))[0])
               for a, b in itertools.pairwise(chain)]
    cap[planted] = 1.2 * load[planted]
    res = min_ratio_path(dag, cap, load, s, t)
    assert res.edges.tolist() == planted
    assert res.ratio == pytest.approx(1.2, rel=1e-12)


@pytest.mark.parametrize("seed", range(6))
def test_min_ratio_matches_exhaustive_search_with_loads_of_both_signs(seed):
    dag, s, t, _ = layered_dag(layers=4, width=3)
    rng = np.random.default_rng(seed)
    load = rng.normal(0.5, 1.0, len(dag.tail))
    cap = rng.uniform(0.0, 2.0, len(dag.tail))
    allowed = rng.random(len(dag.tail)) > 0.15
    ratios = [cap[p].sum() / load[p].sum() for p in all_paths(dag, s, t)
              if all(allowed[p]) and load[p].sum() > 0]
    res = min_ratio_path(dag, cap, load, s, t, allowed)
    assert res.ratio == pytest.approx(min(ratios), rel=1e-10)
    assert all(allowed[res.edges])


def test_dinkelbach_lambda_falls_and_ends_at_the_ratio_of_its_path():
    dag, s, t, _ = layered_dag(layers=12, width=8)
    rng = np.random.default_rng(11)
    load = rng.normal(1.0, 1.0, len(dag.tail))
    cap = rng.uniform(0.5, 3.0, len(dag.tail))
    res = min_ratio_path(dag, cap, load, s, t, tolerance=1e-12)
    lam = np.array(res.lambdas)
    assert len(lam) >= 2  # the largest-load path it starts from is not the optimum
    assert np.all(np.diff(lam) < 0)
    assert lam[-1] == res.ratio == pytest.approx(cap[res.edges].sum() / load[res.edges].sum(),
                                                 rel=1e-14)
    # at the optimum F(λ) = min Σ(c − λ l) is 0: no path has a lower ratio
    value, _ = dag.cheapest(cap, load, np.ones(len(cap), bool), res.ratio, s, t)
    assert -1e-9 * cap[res.edges].sum() <= value <= 1e-9 * cap[res.edges].sum()
    assert res.residual <= 1e-9


def test_dag_and_solver_refuse_bad_input():
    with pytest.raises(ValueError, match="lower to a higher rank"):
        Dag(np.array([0, 1]), np.array([1, 0]), np.array([0.0, 1.0]))
    dag, s, t, _ = layered_dag(layers=2, width=2)
    m = len(dag.tail)
    with pytest.raises(ValueError, match="positive load"):
        min_ratio_path(dag, np.ones(m), -np.ones(m), s, t)
    with pytest.raises(ValueError, match="no path"):
        min_ratio_path(dag, np.ones(m), np.ones(m), s, t, allowed=dag.head != t)


@pytest.mark.parametrize("curve", [lower_hull, convex_fit])
def test_admissible_polyline_is_convex_with_limited_turns(curve):
    scene = geoslope.slope_scene()
    rng = np.random.default_rng(0)
    x = np.linspace(2.5, 10.0, 80)  # a noisy bowl from below the toe to behind the crest
    y = 2.5 + 6.3 * ((x - 2.5) / 7.5) ** 2 + rng.normal(0.0, 0.08, len(x))
    points = np.stack([x, y], axis=1)
    v = curve(points)
    assert np.all(np.diff(v[:, 0]) > 0) and np.all(turns(v) >= -1e-12)
    if curve is lower_hull:  # below every point
        assert np.all(y >= np.interp(x, v[:, 0], v[:, 1]) - 1e-12)
    else:  # through the middle of the noise
        assert abs(np.mean(y - np.interp(x, v[:, 0], v[:, 1]))) < 0.02
    v = admissible_polyline(v, scene, math.radians(10.0), 0.1)
    inner = v[1:-1]
    assert np.all(np.diff(v[:, 0]) > 0)
    assert np.all(turns(inner) >= -1e-12) and np.all(turns(inner) <= math.radians(10.0) + 1e-9)
    assert v[0, 1] > scene.ground_y(v[0, 0]) and v[-1, 1] > scene.ground_y(v[-1, 0])
    assert geoslope.PolylineSurface(v, scene.facing).cuts(scene)


def test_contract_and_public_imports():
    check_plugin(GraphPath)
    for module in (graph_path, ratio_path):
        assert not private_imports(Path(module.__file__))
    with pytest.raises(ValueError, match="needs_analysis"):
        GraphPath().generate(geoslope.slope_scene(), None)


STUDY = f"""
seed: 1
scene: {{height: 2.0, angle: 60.0, toe: [1.5, 1.0], width: 9.0}}
source: {{plugin: state-file, path: {SMALL}}}
surfaces: {{plugin: graph-path, k: 4, windows: [3, 2], max_turn: 25.0}}
reduction: {{stop: 20.0}}
"""


@pytest.mark.parametrize("method", ["mohr-coulomb", "paper"])
def test_candidates_on_a_dem_packing_are_admissible_and_scored(tmp_path, method):
    study = parse_study(STUDY + f"method: {method}\n", tmp_path / "gp.yaml")
    res = run_study(study)
    scene = study.scene
    assert 1 <= len(res.surfaces) <= 4
    for s, q in zip(res.surfaces, res.sequences, strict=True):
        assert isinstance(s, geoslope.PolylineSurface) and s.cuts(scene)
        v = s.vertices
        assert np.all(np.diff(v[:, 0]) > 0)
        inner = turns(v[1:-1])  # the pieces above the ground at each end are left out
        assert np.all(inner >= -1e-9) and np.all(inner <= math.radians(25.0) + 1e-9)
        assert q.valid, q.reason  # one clean sliding mass, away from the walls
    main = res.variants[0]
    assert np.all(main.status == Status.SLID)
    if method == "mohr-coulomb":
        # perfectly plastic Mohr–Coulomb weights: a surface's FS is its Σ E2pre / Σ E1, the
        # ratio the candidates are ranked by, so the engine finds them in the same order
        assert np.all(np.diff(main.fs) >= -2 * study.variants[0].reduction.tolerance)


def test_polish_lowers_the_ratio_moving_vertices_below_the_ground_in_its_steps(
        tmp_path, monkeypatch):
    calls = []
    original = graph_path.polish

    def recorded(candidate, scene, context, max_turn, step, rounds=3):
        out = original(candidate, scene, context, max_turn, step, rounds)
        calls.append((candidate, out, step, scene))
        return out

    monkeypatch.setattr(graph_path, "polish", recorded)
    run_study(parse_study(STUDY, tmp_path / "gp.yaml"))
    assert len(calls) == graph_path.GraphPathParams().polish
    assert any(out.ratio < before.ratio for before, out, _, _ in calls)
    for before, out, step, scene in calls:
        assert out.ratio <= before.ratio
        moved = out.surface.vertices - before.surface.vertices
        assert np.all(moved[:, 0] == 0.0)
        finest = step / 4  # r_max, halved twice
        assert np.allclose(moved[:, 1] / finest, np.round(moved[:, 1] / finest), atol=1e-9)
        # a moved vertex stays in the ground (the ends, above it, never move)
        k = np.flatnonzero(moved[:, 1] != 0.0)
        v = out.surface.vertices[k]
        assert np.all(v[:, 1] < scene.ground_y(v[:, 0]))
        assert moved[0, 1] == moved[-1, 1] == 0.0


def test_a_study_without_a_packing_is_refused(tmp_path):
    text = ("scene: {height: 2.0, angle: 60.0, toe: [1.5, 1.0], width: 9.0}\n"
            "surfaces: {plugin: graph-path}\n")
    with pytest.raises(ValueError, match="needs the packing"):
        preflight(parse_study(text, tmp_path / "bad.yaml"))


@pytest.mark.parametrize("bad, key", [({"pivots": [0.0]}, "pivots"),
                                      ({"entry": [1.0, 0.5]}, "entry"),
                                      ({"windows": [0, 2]}, "windows")])
def test_bad_params_name_the_key(bad, key):
    with pytest.raises(ValueError, match=key):
        GraphPath.Params(**bad)


SEAM_STUDY = """\
title: "ACADS 3(a), reduced size"
seed: 3
scene:
  height: 1.2
  angle: 26.565051177
  toe: [1.0, 0.7]
  width: 5.0
  base: 0.0
  material: {unit_weight: 18.84e3, cohesion: 2.8e3, friction_angle: 20}
  weak_layer:
    thickness: 0.2
    elevation: 0.6
    dip: 0
    material: {unit_weight: 18.84e3, cohesion: 0, friction_angle: 10}
source:
  plugin: numba-dem
  rmin: 0.025
  rmax: 0.05
  friction: 0.3
  rolling_friction: 0.3
  bond_rule: cohesion
  bond_factor: 3.0
  bond_friction: 0.364
  layers: {seam: {friction: 0.035, rolling_friction: 0.0}}
graph: {plugin: void-cells}
surfaces: {plugin: graph-path, windows: [3, 2], k: 3}
outputs: {figures: false}
"""
"""configs/acads-3a-dem.yaml scaled down (≈ 1,200 disks): a 2H:1V slope 1.2 m high (c / γH
0.124, φ 20°, as ACADS 3(a)) over a flat 0.2 m seam (c 0, φ 10°) 0.1 m under the toe. Measured
(seed 3): graph-path 0.99, the best of 354 circles 1.19 on the same packing."""


@pytest.fixture(scope="module")
def seam_slope(tmp_path_factory):
    """The reduced ACADS 3(a) study run with graph-path, and the same packing's circles."""
    from geoslope.io.results import atomic_h5
    from geoslope.model.state import write_state

    res = run_study(parse_study(SEAM_STUDY))
    saved = tmp_path_factory.mktemp("seam") / "state.h5"
    with atomic_h5(saved) as h5:
        write_state(h5, res.state)
    circles = SEAM_STUDY.replace("plugin: numba-dem", f"plugin: state-file\n  path: {saved}")
    circles = circles.split("  rmin:")[0] + "graph:" + circles.split("graph:")[1]
    circles = circles.replace(
        "surfaces: {plugin: graph-path, windows: [3, 2], k: 3}",
        "surfaces: {plugin: circular, centers: {x: [1.1, 2.5, 0.2], y: [1.7, 3.7, 0.25]},\n"
        "           radii: {range: [1.0, 3.2, 0.2]}}")
    return res, run_study(parse_study(circles))


@pytest.mark.slow
def test_on_a_seam_slope_the_path_runs_along_the_seam_below_every_circle(seam_slope):
    res, circles = seam_slope
    scene, path_fs, circle_fs = res.study.scene, res.variants[0], circles.variants[0]
    assert "collapsed" not in res.state.provenance
    assert circle_fs.scored > 100 and np.isfinite(circle_fs.fs_min)
    # the seam's mechanism: well below the best circle through the same packing
    assert path_fs.fs_min < 0.9 * circle_fs.fs_min
    best = res.surfaces[path_fs.critical]
    lengths = best.layer_lengths(scene)
    seam = [lay.name for lay in scene.layers].index("seam")
    # most of its length runs inside the 0.2 m seam (the rest: up to the crest and the toe)
    assert lengths[seam] > 0.5 * lengths.sum()
    # and it slides along the seam over more than half of the face's width
    v = best.vertices
    flat = v[(v[:, 1] < 0.6) & (v[:, 1] > 0.4)]
    assert np.ptp(flat[:, 0]) > 0.5 * (scene.crest[0] - scene.toe[0])
