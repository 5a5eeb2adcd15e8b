"""A first run's compiling ahead (`geoslope.study.warm_up`): the references that need no
packing run once in a spawned process beside the source; the study's answers are the same."""

from __future__ import annotations

import multiprocessing

import numba
import numpy as np

from geoslope.study.config import parse_study
from geoslope.study.run import run_study
from geoslope.study.warm_up import WarmUp, _compiled_any

from ..small_study import small_study

STUDY = small_study("""references:
  - {plugin: bishop}
  - {plugin: spencer}
""")


def test_warm_up_changes_no_answer_and_leaves_no_process():
    if numba.get_num_threads() < 2:  # CI and this machine have 2 cores
        raise RuntimeError("needs 2 Numba threads: the warm-up uses the second core")
    warm = run_study(parse_study(STUDY), warm_up=True)
    cold = run_study(parse_study(STUDY))
    assert not multiprocessing.active_children()
    for name in ("bishop", "spencer"):
        a, b = warm.references[name], cold.references[name]
        assert a.fs_min == b.fs_min and np.isfinite(a.fs_min), name
        np.testing.assert_array_equal(a.fs, b.fs)
    np.testing.assert_array_equal(warm.variants[0].fs, cold.variants[0].fs)


def test_warm_up_starts_only_with_a_source_and_references_without_packing():
    study = parse_study(STUDY)
    surfaces = [object()]
    started = WarmUp(study, surfaces, 1)
    try:
        assert (started.process is not None) == (numba.get_num_threads() >= 2)
    finally:
        started.close()
    assert started.process is None
    assert WarmUp(study, None, 1).process is None  # run_study without warm_up
    none = parse_study(small_study("references:\n  - {plugin: dem-gravity-increase}\n"))
    assert WarmUp(none, surfaces, 1).process is None


def test_compiled_any_sees_a_cache_miss_only():
    @numba.njit
    def twice(x):
        return 2 * x

    assert _compiled_any(lambda: twice(1))
    assert not _compiled_any(lambda: twice(2))
    assert _compiled_any(lambda: twice(1.5))  # a new signature compiles
