"""`geoslope chart`: every method timed and scored against the converged reference."""

from __future__ import annotations

import csv
import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

from geoslope.cli import main
from geoslope.study.chart import pareto_front

SMALL = """
title: small chart scene
seed: 1
scene: {height: 2.0, angle: 60.0, toe: [1.5, 1.0], width: 9.0, base: 0.0}
source: {plugin: numba-dem, rmin: 0.05, rmax: 0.1, bond_factor: 3.0, tolerance: 1.0e-3}
surfaces:
  plugin: circular
  centers: {x: [0.5, 3.0, 0.5], y: [3.0, 5.0, 0.5]}
  radii: {through_toe: true, extra: 3, step: 0.25}
references:
  - {plugin: bishop}
  - {plugin: dem-strength-reduction, steps: 3000, precision: 0.2}
outputs: {dir: out, dpi: 40, overlay: bishop}   # as the paper case: its graph runs drop it
"""

FAST = ["--quick", "--seeds", "1", "--sizes", "15", "study", "--dem-sizes", "15",
        "--lem-grids", "3", "5", "--reference-grid", "8"]


def _benchmark():
    """benchmarks/speed_accuracy.py as a module."""
    path = Path(__file__).resolve().parents[2] / "benchmarks" / "speed_accuracy.py"
    spec = importlib.util.spec_from_file_location("speed_accuracy_benchmark", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _dominated(t, e, i):
    return any(t[j] <= t[i] and e[j] <= e[i] and (t[j] < t[i] or e[j] < e[i])
               for j in range(len(t)) if j != i)


def test_pareto_front_of_synthetic_points():
    t = [1.0, 2.0, 3.0, 0.5, 10.0, 2.0, np.nan, 4.0]
    e = [0.10, 0.05, 0.20, 0.30, 0.01, 0.05, 0.0, np.nan]
    front = pareto_front(t, e)
    # (3, 0.2) is beaten by (1, 0.1); the NaN points never count; the equal pair both stay
    assert front.tolist() == [True, True, False, True, True, True, False, False]
    rng = np.random.default_rng(0)
    t, e = rng.lognormal(size=200), rng.lognormal(size=200)
    front = pareto_front(t, e)
    for i in range(200):
        assert front[i] == (not _dominated(t, e, i))
    assert not pareto_front([], []).any()


@pytest.fixture
def small_study(tmp_path):
    path = tmp_path / "small.yaml"
    path.write_text(SMALL)
    return path


def test_radius_changes_give_the_mean_radius_and_keep_the_ratio(small_study):
    from geoslope.study.chart import STUDY_SIZE, radius_changes
    from geoslope.study.config import load_study

    study = load_study(small_study)
    changes = radius_changes(study, 40.0)
    assert set(changes) == {"source.rmin", "source.rmax"}
    assert 0.5 * (changes["source.rmin"] + changes["source.rmax"]) == pytest.approx(2.0 / 40)
    assert changes["source.rmax"] / changes["source.rmin"] == pytest.approx(2.0)
    assert radius_changes(study, STUDY_SIZE) == {}
    assert study.derive(changes).source.radius_range() == (changes["source.rmin"],
                                                           changes["source.rmax"])


def test_chart_of_a_small_scene(small_study, tmp_path, capsys):
    out = tmp_path / "chart"
    assert main(["-q", "chart", str(small_study), *FAST, "-o", str(out)]) == 0
    table = capsys.readouterr().out
    assert "reference: bishop, search 8×8 centres × 8 radii" in table
    with (out / "speed_accuracy.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert (out / "speed_accuracy.png").stat().st_size > 0
    methods = {r["method"] for r in rows}
    assert {"bishop", "spencer", "log-spiral", "graph method (mohr-coulomb)",
            "dem-strength-reduction"} <= methods
    graph = [r for r in rows if r["family"] == "graph"]
    assert len(graph) == 3  # H/r̄ = 15, the study's own size, and 30 % of its surfaces
    for r in rows:
        assert math.isfinite(float(r["seconds"])) and float(r["seconds"]) > 0, r
        assert math.isfinite(float(r["error"])) and float(r["error"]) >= 0, r
        assert int(r["seeds"]) >= 1
    ref = [r for r in rows if r["reference"] == "True"]
    assert len(ref) == 1 and float(ref[0]["error"]) == 0 and ref[0]["pareto"] == "False"
    t = [float(r["seconds"]) for r in rows if r["reference"] == "False"]
    e = [float(r["error"]) for r in rows if r["reference"] == "False"]
    on = [r["pareto"] == "True" for r in rows if r["reference"] == "False"]
    assert any(on)
    for i, flag in enumerate(on):
        assert flag == (not _dominated(t, e, i))  # the drawn front is the non-dominated set
    side = _benchmark().side_by_side({"small": out / "speed_accuracy.csv"})
    lines = side.splitlines()
    assert len(lines) == 3 and lines[2].startswith("| small | ") and " s, " in lines[2]
    for r in graph:  # stage times add up to the row's time
        stages = sum(float(r[f"time_{s}"] or 0) for s in ("source", "surfaces", "graph",
                                                          "sequences", "reduction", "search"))
        assert stages == pytest.approx(float(r["seconds"]), rel=1e-9)


@pytest.mark.parametrize("args, message", [
    (["--densities", "0"], "--densities"),
    (["--seeds", "1", "1"], "--seeds"),
    (["--sizes", "5"], "--sizes 5.0: the study at this size cannot run"),
    (["--reference", "dem-strength-reduction"], "--reference"),
    (["--lem-grids", "5", "--reference-grid", "3"], "--reference-grid"),
])
def test_bad_options_name_the_option(small_study, args, message, capsys):
    assert main(["-q", "chart", str(small_study), *args]) == 1
    assert message in capsys.readouterr().err


def test_output_that_is_a_file_is_refused_before_work(small_study, tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["-q", "chart", str(small_study), "-o", str(blocker)]) == 1
    assert f"-o {blocker}" in capsys.readouterr().err


def test_chart_honours_every_sequences_key(tmp_path, monkeypatch):
    """The chart's graph runs, at full and at reduced surface density, trace the sequences
    with the study's whole ``sequences`` section (it once passed the band alone)."""
    import geoslope.method.path_search as path_search
    from geoslope.method.settings import SequencesConfig

    path = tmp_path / "small.yaml"
    path.write_text(SMALL.replace("  - {plugin: dem-strength-reduction, steps: 3000, "
                                  "precision: 0.2}\n", "")
                    + "sequences: {band: 2.5, rattler_weight: 0.3}\n")
    wanted = SequencesConfig(band=2.5, rattler_weight=0.3)
    assert set(SequencesConfig.model_fields) == {"band", "rattler_weight"}, \
        "a new sequences key: give it a value other than its default above"
    seen = []
    real = path_search.trace_sequences

    def spy(graph, state, scene, surfaces, settings=SequencesConfig()):
        seen.append((len(surfaces), settings))
        return real(graph, state, scene, surfaces, settings)

    monkeypatch.setattr(path_search, "trace_sequences", spy)
    assert main(["-q", "chart", str(path), "--seeds", "1", "--sizes", "study",
                 "--densities", "1", "0.5", "--lem-grids", "3", "--reference-grid", "3",
                 "-o", str(tmp_path / "chart")]) == 0
    counts = sorted({n for n, _ in seen})
    assert len(counts) == 2 and counts[0] == round(counts[1] / 2)  # all and half the surfaces
    for _, settings in seen:
        assert settings == wanted
