"""References on the packing run side by side in worker processes, with the answers they
give one after the other."""

from __future__ import annotations

import os

import numba
import numpy as np
import pytest

import geoslope
from geoslope.study.config import parse_study
from geoslope.study.run import run_study

from ..small_study import small_study

STUDY = small_study("""references:
  - {plugin: dem-strength-reduction, steps: 3000, precision: 0.05}
  - {plugin: bishop}
  - {plugin: dem-gravity-increase, steps: 3000, precision: 0.05}
""")


def test_side_by_side_gives_the_sequential_answers(capfd):
    threads = numba.get_num_threads()
    if threads < 2:  # CI and this machine have 2 cores
        raise RuntimeError("needs 2 Numba threads to run the references side by side")
    side = run_study(parse_study(STUDY))
    assert "side by side in 2 processes" in capfd.readouterr().err
    numba.set_num_threads(1)
    try:
        alone = run_study(parse_study(STUDY))
    finally:
        numba.set_num_threads(threads)
    assert "side by side" not in capfd.readouterr().err
    assert list(side.references) == list(alone.references) == [
        "dem-strength-reduction", "bishop", "dem-gravity-increase"]
    for name, ref in side.references.items():
        other = alone.references[name]
        assert ref.fs_min == other.fs_min and np.isfinite(ref.fs_min), name
        assert ref.notes == other.notes
        for key, value in ref.arrays.items():
            np.testing.assert_array_equal(value, other.arrays[key])
    assert {"reference:dem-strength-reduction", "reference:dem-gravity-increase"} <= set(
        side.timings)


def test_not_side_by_side_in_a_daemon_or_alone(monkeypatch):
    import multiprocessing

    from geoslope.study.workers import side_by_side

    study = parse_study(STUDY)
    assert side_by_side(study) == ["dem-strength-reduction", "dem-gravity-increase"]
    monkeypatch.setattr(multiprocessing.current_process(), "daemon", True)  # a Dask worker
    assert side_by_side(study) == []
    monkeypatch.undo()
    import threading

    seen = []
    thread = threading.Thread(target=lambda: seen.append(side_by_side(study)))
    thread.start()
    thread.join()
    assert seen == [[]]
    one = parse_study(STUDY.replace("  - {plugin: dem-gravity-increase, steps: 3000, "
                                    "precision: 0.05}\n", ""))
    assert side_by_side(one) == []


def test_side_by_side_starts_before_the_analysis_and_ends_with_a_failure(capfd, monkeypatch):
    import multiprocessing

    import geoslope.method.path_search

    def fail(*args, **kwargs):
        raise RuntimeError("the analysis failed")

    threads = numba.get_num_threads()
    long_refs = STUDY.replace("steps: 3000", "steps: 200000")
    monkeypatch.setattr(geoslope.method.path_search, "trace_sequences", fail)
    try:
        run_study(parse_study(long_refs))
    except RuntimeError as err:
        assert "the analysis failed" in str(err)
    else:
        raise AssertionError("the failing analysis did not raise")
    err = capfd.readouterr().err
    assert err.index("side by side in 2 processes") < err.index("graph ...")
    assert multiprocessing.active_children() == []  # the workers are ended, not waited for
    assert numba.get_num_threads() == threads


def test_wall_time_counts_the_side_by_side_references_by_the_longest():
    from geoslope.study.planner import wall_seconds

    study = parse_study(STUDY)
    times = {"source": 10.0, "graph": 1.0, "sequences": 2.0, "reduction": 2.0,
             "reference:bishop": 1.0, "reference:dem-strength-reduction": 30.0,
             "reference:dem-gravity-increase": 25.0}
    assert wall_seconds(times, study) == 10.0 + 6.0 + 30.0
    assert wall_seconds(times, study, overlapped=True) == 10.0 + 30.0
    times["reference:dem-strength-reduction"] = times["reference:dem-gravity-increase"] = 4.0
    assert wall_seconds(times, study, overlapped=True) == 10.0 + 6.0  # the analysis longer


class _DiesTest(geoslope.ReferenceMethod):
    """A reference on the packing whose worker process dies (as one killed for memory)."""

    name = "dies-test"
    needs_state = True

    def evaluate(self, scene, surfaces, state, seed):
        os._exit(3)


def test_a_worker_that_dies_is_reported_not_waited_for(capfd):
    import multiprocessing

    study = parse_study(STUDY)
    study.references[0] = _DiesTest()
    with pytest.raises(RuntimeError, match=r"dies-test.*ended without an answer \(exit code 3"):
        run_study(study)
    assert multiprocessing.active_children() == []


class _FailsTest(_DiesTest):
    """A reference on the packing that raises in its worker."""

    name = "fails-test"

    def evaluate(self, scene, surfaces, state, seed):
        raise ValueError("no answer on this packing")


def test_an_error_in_a_worker_is_raised_here():
    study = parse_study(STUDY)
    study.references[2] = _FailsTest()
    with pytest.raises(ValueError, match="no answer on this packing") as err:
        run_study(study)
    assert any("in the worker process of" in n for n in err.value.__notes__)


def test_a_workers_thread_budget_grows_as_the_others_finish(monkeypatch):
    import multiprocessing

    from geoslope_dem.engine.model import auto_threads

    from geoslope.runtime import threads
    assert geoslope.thread_budget() == numba.get_num_threads()  # a plain process
    running = multiprocessing.get_context("spawn").Value("i", 2)
    monkeypatch.setattr(threads, "_shared", None)
    threads.share(running, 2)
    monkeypatch.setattr(os, "getloadavg", lambda: (0.5, 0.5, 0.5))
    assert geoslope.thread_budget() == auto_threads() == 1  # two workers on two threads
    running.value = 1  # the other worker finished
    assert geoslope.thread_budget() == auto_threads() == min(2, numba.config.NUMBA_NUM_THREADS)
