"""The kernels' results do not depend on the thread count, and repeat run to run."""

import numpy as np
import pytest
from geoslope_dem.engine import model as dem_model
from geoslope_dem.engine.model import DemModel, Physics

import geoslope


def _run(state: geoslope.ParticleState, threads: int, steps: int = 400) -> np.ndarray:
    """State after `steps` steps under a tilted gravity, on `threads` threads."""
    m = DemModel.from_state(state, Physics(rolling_friction=0.2, bond_friction=0.3))
    m.threads = threads
    m.set_gravity((4.0, -9.81))  # the slope moves: bonds break, lists are rebuilt
    m.cycle(steps)
    assert m.broken > 0 and m.rebuilds > 0
    return np.concatenate([m.x.ravel(), m.v.ravel(), m.w, m.fs, m.fn, m.mr, m.f.ravel(),
                           m.mom, m.bonded.astype(float)])


@pytest.mark.parametrize("threads", [1, 2])
def test_bit_identical_for_any_thread_count_and_run(bonded, monkeypatch, threads):
    monkeypatch.setattr(dem_model, "GRAIN", 1)  # let 2 threads run on the small slope
    reference = _run(bonded, 1)
    np.testing.assert_array_equal(_run(bonded, threads), reference)


def _chunks(choice, budget: int, seconds_per_work: dict[int, float], n: int) -> list[int]:
    """The counts `choice` picks over `n` chunks whose time per unit of work is
    `seconds_per_work`[threads]."""
    picked = []
    for _ in range(n):
        threads = choice.pick(budget)
        choice.record(seconds_per_work[threads], 1.0)
        picked.append(threads)
    return picked


def test_thread_choice_follows_the_measured_speed(monkeypatch):
    from geoslope_dem.engine import threads

    monkeypatch.setattr(threads, "_settled", None)
    choice = threads.ThreadChoice(probe=10)
    quiet = _chunks(choice, 2, {2: 1.0, 1: 2.0}, 200)  # two threads twice as fast
    assert quiet.count(1) <= 6 and quiet[-1] == 2  # the probes of one thread, rarer
    assert choice.wait == 80  # each probe that changed nothing doubled the wait, up to 8 ×
    shared = _chunks(choice, 2, {2: 50.0, 1: 2.0}, 50)  # another process takes a core
    assert shared[:2] == [2, 1] and shared[2:].count(2) <= 1  # one slow chunk, then one
    # thread but for a probe of two
    assert threads._settled == 1
    later = _chunks(choice, 2, {2: 1.0, 1: 2.0}, 200)  # the core is free again
    assert later[-50:].count(2) >= 48
    assert _chunks(threads.ThreadChoice(), 1, {1: 1.0}, 5) == [1] * 5  # one allowed
    fresh = threads.ThreadChoice()
    assert fresh.pick(2) == 2  # a new model starts where the last one settled


def test_a_chunk_without_a_choice_is_not_timed(monkeypatch):
    from geoslope_dem.engine import threads

    monkeypatch.setattr(threads, "_settled", None)
    choice = threads.ThreadChoice()
    _chunks(choice, 2, {2: 1.0, 1: 2.0}, 5)
    rates = dict(choice.rate)
    _chunks(choice, 1, {1: 1.5}, 3)  # one thread allowed: its chunks change no rate
    assert choice.rate == rates
