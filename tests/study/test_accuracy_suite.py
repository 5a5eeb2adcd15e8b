"""The accuracy suite: its studies (configs/accuracy/) and benchmarks/accuracy_suite.py."""

from __future__ import annotations

import csv
import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from geoslope_lem.logspiral import log_spiral_fs

from geoslope.study.config import load_study

ROOT = Path(__file__).resolve().parents[2]
SUITE = ROOT / "configs" / "accuracy"


def _suite_module():
    spec = importlib.util.spec_from_file_location("accuracy_suite",
                                                  ROOT / "benchmarks" / "accuracy_suite.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault(spec.name, module)  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def test_paper_case_of_the_suite_is_configs_paper_case():
    mine = yaml.safe_load((SUITE / "paper-case.yaml").read_text())
    paper = yaml.safe_load((ROOT / "configs" / "paper-case.yaml").read_text())
    for section in ("scene", "source", "graph", "sequences"):
        assert _numbers(mine.get(section)) == _numbers(paper.get(section)), section


def _numbers(obj):
    """`obj` with YAML 1.1's number strings ("18.5e3") as floats, as the study loader reads them."""
    if isinstance(obj, dict):
        return {k: _numbers(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_numbers(v) for v in obj]
    if isinstance(obj, str):
        try:
            return float(obj)
        except ValueError:
            return obj
    return obj


def _flat(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict) and f"{prefix}{k}" != "scene":
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def test_every_suite_study_is_the_template_with_only_its_scene_and_size():
    suite = _suite_module()
    template = _flat(yaml.safe_load(suite.TEMPLATE.read_text()))
    files = sorted(SUITE.glob("*.yaml"))
    assert sorted(p.stem for p in files) == sorted(s.name for s in suite.SLOPES)
    for slope in suite.SLOPES:
        study = yaml.safe_load((SUITE / f"{slope.name}.yaml").read_text())
        assert study == suite.suite_study(slope), f"{slope.name}: rerun --write-configs"
        flat = _flat(study)
        changed = {k for k in set(flat) | set(template) if flat.get(k) != template.get(k)}
        assert changed <= set(suite.SCENE_KEYS), (slope.name, changed)
        src = study["source"]
        r = (src["rmin"] + src["rmax"]) / 2
        assert study["scene"]["height"] / r == pytest.approx(80, rel=2e-3)
        assert src["rmax"] / src["rmin"] == pytest.approx(2, rel=2e-3)
        for key in ("kn", "ks", "friction", "rolling_friction", "bond_friction",
                    "calibration"):
            assert key not in src, (slope.name, key)
        assert set(study["surfaces"]) == {"plugin"}, slope.name


def _grid_if_needed(path: Path) -> list[str]:
    """A placeholder circle grid while the circular plugin places none by itself (before the
    default grid of issue #28 item 1): the rest of the study is what is checked here."""
    from geoslope_surfaces.plugin import CircularParams

    if not CircularParams.model_fields["centers"].is_required():
        return []
    sc = yaml.safe_load(path.read_text())["scene"]
    x, h = sc["toe"][0], sc["height"]
    return [f"surfaces.centers={{x: [{x}, {x + h}, {h / 4}], y: [{h * 1.5}, {h * 2}, {h / 4}]}}",
            f"surfaces.radii=[{1.2 * h}]"]


def test_suite_studies_validate_and_span_the_issue_ranges():
    suite = _suite_module()
    slopes = [suite.load_slope(str(p)) for p in sorted(SUITE.glob("*.yaml"))]
    parts = {s.name: s.part for s in slopes}
    calibration = [n for n, p in parts.items() if p == "calibration"]
    assert "paper-case" in calibration and len(calibration) <= 2
    others = [s for s in slopes if s.name != "paper-case"]
    assert len(others) >= 6
    beta, phi, ratio = [], [], []
    for s in others:
        sc = load_study(s.path, overrides=_grid_if_needed(s.path)).config.scene
        assert s.raw["title"].startswith(s.part + ":")
        beta.append(sc.angle)
        phi.append(sc.material.friction_angle)
        ratio.append(sc.material.cohesion / (sc.material.unit_weight * sc.height))
    assert min(beta) <= 30 and max(beta) >= 75
    assert min(phi) <= 5 and max(phi) >= 35
    assert min(ratio) <= 0.02 + 1e-9 and max(ratio) >= 0.25 - 1e-9


TINY = """
title: "validation: tiny (H 2 m, 60°)"
scene: {height: 2.0, angle: 60.0, toe: [1.5, 1.0], width: 9.0}
source: {plugin: numba-dem, bond_factor: 3.0}
surfaces:
  plugin: circular
  centers: {x: [0.5, 3.0, 0.25], y: [3.0, 5.5, 0.25]}
  radii: {through_toe: true, extra: 6, step: 0.15}
references:
  - {plugin: bishop}
  - {plugin: spencer}
  - {plugin: log-spiral}
  - {plugin: dem-strength-reduction, steps: 4000}
"""


@pytest.mark.slow
def test_suite_runs_caches_and_reuses_the_packing(tmp_path, capsys):
    suite = _suite_module()
    study = tmp_path / "tiny.yaml"
    study.write_text(TINY)
    cache, table = tmp_path / "cache", tmp_path / "table.csv"
    args = ["--slopes", str(study), "--seeds", "1", "--quick", "--cache", str(cache)]
    assert suite.main(args + ["--csv", str(table), "--markdown"]) == 0
    first = capsys.readouterr()
    assert "validation part: tiny" in first.out and "calibration part: (none)" in first.out
    rows = list(csv.DictReader(table.open()))
    assert [r["variant"] for r in rows] == list(suite.METHODS)
    row = rows[0]
    assert float(row["bishop"]) > 1 and np.isfinite(float(row["spencer"]))
    # log-spiral upper bound of the 2 m, 60° slope, c 20 kPa, φ 15° (tests/lem)
    assert float(row["log_spiral"]) == pytest.approx(
        log_spiral_fs(2.0, 60.0, 20e3, 15.0, 18.5e3), rel=1e-3)
    graph = float(row["graph_mean"])
    assert np.isfinite(graph) and float(row["graph_bishop"]) == pytest.approx(
        graph / float(row["bishop"]))
    assert -1 <= float(row["spearman"]) <= 1 and float(row["drift30_pct"]) >= 0
    assert "| validation | tiny |" in first.out
    # a rerun reads the cache; another variant set reuses the packing, no DEM build
    assert suite.main(args + ["--markdown"]) == 0
    again = capsys.readouterr()
    assert "cached" in again.err and again.out.split("\n\n")[1] == first.out.split("\n\n")[1]
    assert suite.main(args + ["--variants", "mohr-coulomb"]) == 0
    other = capsys.readouterr()
    assert "packing from state-" in other.err
    assert len(list((cache / "tiny").glob("state-*.h5"))) == 1


@pytest.mark.slow
def test_a_packing_that_fails_is_a_row_with_the_scene_references(tmp_path, capsys):
    suite = _suite_module()
    study = tmp_path / "broken.yaml"
    study.write_text(TINY.replace("bond_factor: 3.0", "bond_factor: 3.0, max_steps: 50"))
    table = tmp_path / "table.csv"
    assert suite.main(["--slopes", str(study), "--seeds", "1", "--quick", "--cache",
                       str(tmp_path / "cache"), "--csv", str(table)]) == 0
    out = capsys.readouterr().out
    row = next(csv.DictReader(table.open()))
    assert "did not reach" in row["errors"] and "no result: 1 seed(s)" in out
    assert float(row["bishop"]) > 1 and np.isfinite(float(row["bishop_grid"]))
    assert row["dem_srm"] == "nan"
