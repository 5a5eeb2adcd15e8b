"""Surfaces that slide at the first trial factor are flagged, never reported as a plain FS."""

from __future__ import annotations

import numpy as np

import geoslope
from geoslope.io.output import write_results
from geoslope.study.config import parse_study
from geoslope.study.run import run_study

from .test_comparison import FIXTURE


def test_slid_at_start_is_flagged(tmp_path):
    text = f"""
scene: {{height: 2.0, angle: 60.0, toe: [1.5, 1.0], width: 9.0}}
source: {{plugin: state-file, path: {FIXTURE}}}
surfaces:
  plugin: circular
  centers: {{x: [0.5, 2.5, 0.5], y: [3.0, 5.0, 0.5]}}
  radii: {{through_toe: true, extra: 3, step: 0.3}}
reduction: {{start: 0.5, stop: 5.0}}
search: false
"""
    low = run_study(parse_study(text)).variants[0]
    # the same study with F_0 above the lowest FS: those surfaces slide at F_0
    f0 = float(np.nanmedian(low.fs))
    res = run_study(parse_study(text.replace("start: 0.5", f"start: {f0}")))
    v = res.variants[0]
    at_start = v.status == 3
    assert at_start.any()
    # fixed-point passing is path-independent: starting at F_0 breaks what the scan up to
    # F_0 broke, so exactly the surfaces with FS < F_0 (beyond the ±0.001 bisection) slide
    # at once
    clear_below = low.slid & (low.fs < f0 - 0.002)
    clear_above = ~low.slid | (low.fs > f0 + 0.002)
    assert np.all(at_start[clear_below]) and not np.any(at_start[clear_above])
    assert np.all(v.fs[at_start] == f0)
    assert v.status[v.critical] == 3
    write_results(res, tmp_path / "r.h5")
    r = geoslope.load_results(tmp_path / "r.h5")
    assert r.attrs["fs_min_status"] == f"<= {f0}"


def test_no_scored_surface_reads_no_valid_surface_with_the_reasons_counted():
    """Zero valid sequences is "no valid surface", never "> F_max" (which reads as safe)."""
    from geoslope.model.edge_sequence import EdgeSequence
    from geoslope.model.outcome import NO_VALID_SURFACE, VariantResult, invalid_reasons

    settings = {"reduction": {"start": 0.5, "stop": 5.0}}
    n = 4
    none = VariantResult("v", np.full(n, np.nan), np.full(n, 2), np.zeros(0), np.zeros(n),
                         settings)
    assert none.fs_label() == NO_VALID_SURFACE and none.fs_status() == NO_VALID_SURFACE
    safe = VariantResult("v", np.full(n, np.nan), np.array([2, 1, 1, 2]), np.zeros(0),
                         np.zeros(n), settings)
    assert safe.scored == 2 and safe.fs_label() == "> 5.0"
    empty = np.zeros(0, np.int64)
    seqs = [EdgeSequence(empty, empty, empty, empty, np.zeros(0, bool), valid=False, reason=r)
            for r in ("a", "b", "a")]
    seqs.append(EdgeSequence([0], empty, empty, empty, np.zeros(0, bool)))
    assert invalid_reasons(seqs) == {"a": 2, "b": 1}
