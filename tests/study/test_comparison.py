"""A comparison study computes the packing and the graph once and analyses every variant."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import geoslope
from geoslope.io.output import write_outputs
from geoslope.roles.registry import get_registry
from geoslope.study.config import parse_study
from geoslope.study.run import run_study

FIXTURE = Path(__file__).resolve().parents[1] / "data" / "slope_small.h5"

STUDY = f"""
seed: 1
scene: {{height: 2.0, angle: 60.0, toe: [1.5, 1.0], width: 9.0}}
source: {{plugin: state-file, path: {FIXTURE}}}
surfaces:
  plugin: circular
  centers: {{x: [0.5, 2.5, 0.5], y: [3.0, 5.0, 0.5]}}
  radii: {{through_toe: true, extra: 3, step: 0.3}}
variants:
  - {{name: peak, softening: {{plugin: none}}}}
  - {{name: half, softening: {{plugin: half-angle}}}}
  - {{name: ratio1, softening: {{plugin: residual-ratio, ratio: 1.0}}}}
  - {{name: impact1, weights: {{plugin: paper, impact_factor: 1.0}}}}
outputs: {{figures: true}}
"""


def test_source_and_graph_run_once(tmp_path, monkeypatch):
    reg = get_registry()
    calls = {"load": 0, "build": 0}
    source_cls = reg.get("source", "state-file")
    graph_cls = reg.get("graph", "void-cells")
    real_load, real_build = source_cls.load, graph_cls.build

    def load(self, scene, seed):
        calls["load"] += 1
        return real_load(self, scene, seed)

    def build(self, state):
        calls["build"] += 1
        return real_build(self, state)

    monkeypatch.setattr(source_cls, "load", load)
    monkeypatch.setattr(graph_cls, "build", build)
    study = parse_study(STUDY, tmp_path / "cmp.yaml")
    res = run_study(study)
    assert calls == {"load": 1, "build": 1}
    assert [v.name for v in res.variants] == ["peak", "half", "ratio1", "impact1"]
    peak, half, ratio1, impact1 = res.variants
    # residual-ratio with r = 1 is the peak friction: identical results on the same sequences
    np.testing.assert_array_equal(peak.fs, ratio1.fs)
    np.testing.assert_array_equal(peak.vertex_fs, ratio1.vertex_fs)
    # the variants differ where they should
    assert not np.array_equal(peak.fs, impact1.fs)
    written = write_outputs(res, tmp_path / "out")
    names = {p.name for p in written}
    assert {"results.h5", "fs_map_comparison.png", "comparison.png"} <= names
    r = geoslope.load_results(tmp_path / "out" / "results.h5")
    assert set(r.variants) == {"peak", "half", "ratio1", "impact1"}
    for v in res.variants:
        assert r.variants[v.name]["fs_min"] == v.fs_min or np.isnan(v.fs_min)
        # the map's minimum is the variant's FS
        assert np.nanmin(np.where(np.isfinite(v.vertex_fs), v.vertex_fs, np.nan)) == v.fs_min


KEY_PATH = f"""
seed: 1
scene: {{height: 2.0, angle: 60.0, toe: [1.5, 1.0], width: 9.0}}
source: {{plugin: state-file, path: {FIXTURE}}}
method: paper-fixed-point
surfaces:
  plugin: circular
  centers: {{x: [0.5, 2.5, 0.5], y: [3.0, 5.0, 0.5]}}
  radii: {{through_toe: true, extra: 3, step: 0.3}}
softening: {{plugin: residual-ratio}}
variants: {{softening.ratio: [1.0, 0.5, 0.25, 0.1]}}
outputs: {{figures: true}}
"""


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """The small slope with residual-ratio variants given by key path, run and written."""
    out = tmp_path_factory.mktemp("swept")
    study = parse_study(KEY_PATH, out / "swept.yaml")
    res = run_study(study)
    return res, write_outputs(res, out / "out"), out / "out"


def test_variants_by_key_path(swept):
    res, _, _ = swept
    names = [f"softening.ratio={r}" for r in (1.0, 0.5, 0.25, 0.1)]
    assert [v.name for v in res.variants] == names
    assert [v.softening.params.ratio for v in res.study.variants] == [1.0, 0.5, 0.25, 0.1]
    assert {v.softening.name for v in res.study.variants} == {"residual-ratio"}
    # the paper weights soften friction only: lower residual friction, no FS rises
    for a, b in zip(res.variants, res.variants[1:], strict=False):
        both = a.slid & b.slid
        assert np.all(b.fs[both] <= a.fs[both])


def test_the_table_counts_are_the_arrays(swept):
    res, written, out = swept
    names = {p.name for p in written}
    assert {"variants.csv", "comparison.png", "fs_difference.png", "fs_vs_parameter.png"} <= names
    table = pd.read_csv(out / "variants.csv")
    assert list(table["variant"]) == [v.name for v in res.variants]
    base = res.variants[0]
    for v, (_, row) in zip(res.variants, table.iterrows(), strict=True):
        both = v.slid & base.slid
        d = v.fs[both] - base.fs[both]
        tie = np.flatnonzero(v.slid & (v.fs == np.min(v.fs[v.slid])))
        assert row["fs_min"] == v.fs_min and row["tied"] == len(tie)
        assert str(row["critical_surfaces"]).split() == [str(k) for k in tie]
        assert v.critical in tie
        assert row["slid"] == v.slid.sum()
        assert (row["fell"], row["rose"], row["unchanged"]) == ((d < 0).sum(), (d > 0).sum(),
                                                                 (d == 0).sum())
        assert row["newly_slid"] == (v.slid & ~base.slid).sum()
        assert row["no_longer_slid"] == (base.slid & ~v.slid).sum()
        assert row["dfs_mean"] == pytest.approx(d.mean()) and row["dfs_min"] == pytest.approx(
            d.min())
        bands = [c for c in table.columns if c.startswith("v_")]
        assert sum(row[c] for c in bands) == len(v.vertex_fs)
        assert row["v_fs<1"] == (v.vertex_fs < 1.0).sum()
        assert row["v_fs1.25-1.5"] == ((v.vertex_fs >= 1.25) & (v.vertex_fs < 1.5)).sum()
        assert row["v_no_fs"] == (~np.isfinite(v.vertex_fs)).sum()
    assert table["fell"].iloc[-1] > 0 and table["rose"].iloc[-1] == 0


def test_show_lists_the_variants_in_study_order(swept, capsys):
    from geoslope import cli

    res, _, out = swept
    assert cli.main(["show", str(out / "results.h5")]) == 0
    shown = capsys.readouterr().out
    at = [shown.index(f"variant {v.name}: FS") for v in res.variants]
    assert at == sorted(at)
    assert f"critical surface {res.variants[0].critical}" in shown
    assert "ΔFS mean" in shown  # the comparison table
    assert cli.main(["show", "--json", str(out / "results.h5")]) == 0
    d = json.loads(capsys.readouterr().out)
    assert list(d["variants"]) == [v.name for v in res.variants]
    assert [r["tied"] for r in d["comparison"]] == [
        int((v.slid & (v.fs == v.fs_min)).sum()) for v in res.variants]
