"""Results for pandas: the per-surface table of a results file, a sweep's summary."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import geoslope
from geoslope.io.output import write_outputs
from geoslope.study.config import parse_study
from geoslope.study.run import run_study

from ..small_study import small_study

STUDY = small_study("""\
variants:
  - {name: peak}
  - {name: half, softening: {plugin: half-angle}}
references: [{plugin: bishop}]
outputs: {figures: false}
""")


def test_per_surface_table(tmp_path):
    res = run_study(parse_study(STUDY))
    write_outputs(res, tmp_path)
    results = geoslope.load_results(tmp_path / "results.h5")
    df = results.to_dataframe()
    n = len(res.surfaces)
    assert len(df) == n and df.index.name == "surface"
    assert {"kind", "center_x", "center_y", "radius", "valid", "reason", "fs", "status",
            "status_label", "broken_fraction", "fs_graph_half", "status_graph_half",
            "fs_bishop", "flags_bishop"} <= set(df.columns)
    peak, half = res.variants
    assert df["fs"].min() == pytest.approx(peak.fs_min)
    assert df["fs_graph_half"].min() == pytest.approx(half.fs_min)
    bishop = res.references["bishop"]  # its minimum may lie on a circle of its own search
    assert np.allclose(df["fs_bishop"], bishop.fs, equal_nan=True)
    assert df["fs_bishop"].min() >= bishop.fs_min - 1e-9
    assert results.reference_critical("bishop") == bishop.critical  # its search's circle
    crit = df.loc[df["fs"].idxmin()]
    assert (crit["center_x"], crit["center_y"], crit["radius"]) == pytest.approx(
        tuple(res.surfaces[peak.critical].params))
    assert set(df.loc[df["status"] == 0, "status_label"]) == {"slid"}
    assert df["valid"].dtype == bool and isinstance(df, pd.DataFrame)
    assert np.isnan(df.loc[~df["valid"], "fs"]).all()
