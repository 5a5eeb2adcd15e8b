"""Results files are written atomically: a failure mid-write leaves nothing under the final name."""

from __future__ import annotations

import numpy as np
import pytest

import geoslope
from geoslope.io import results
from geoslope.model import state as particle_state


def _state(n=20):
    rng = np.random.default_rng(0)
    return geoslope.ParticleState(xy=rng.random((n, 2)), radius=np.full(n, 0.05),
                                  mass=np.ones(n))


def _minimal(h5, fs_min: float) -> None:
    """The layout `load_results` checks: root fs_min, config; surfaces kind, params, n_params."""
    h5.attrs["fs_min"] = fs_min
    h5.attrs["config"] = "seed: 1"
    h5["surfaces/kind"] = np.array([b"circle"])
    h5["surfaces/params"] = np.array([[1.0, 2.0, 3.0]])
    h5["surfaces/n_params"] = np.array([3])


def test_failure_mid_write_leaves_no_file(tmp_path, monkeypatch):
    target = tmp_path / "results.h5"
    calls = {"n": 0}
    real_put = particle_state.write_dataset

    def failing_put(*a, **k):
        calls["n"] += 1
        if calls["n"] == 4:
            raise KeyboardInterrupt("simulated kill mid-write")
        return real_put(*a, **k)

    monkeypatch.setattr(particle_state, "write_dataset", failing_put)
    with pytest.raises(KeyboardInterrupt):
        with results.atomic_h5(target) as h5:
            particle_state.write_state(h5, _state())
    assert not target.exists()
    assert not list(tmp_path.iterdir()), "a partial file was left behind"


def test_complete_write_renames(tmp_path):
    target = tmp_path / "results.h5"
    with results.atomic_h5(target) as h5:
        particle_state.write_state(h5, _state())
        _minimal(h5, 1.5)
    assert target.exists() and [p.name for p in tmp_path.iterdir()] == ["results.h5"]
    r = results.load_results(target)
    assert r.fs_min == 1.5 and r.state.n_particles == 20


def test_existing_results_survive_a_failed_rewrite(tmp_path):
    target = tmp_path / "results.h5"
    with results.atomic_h5(target) as h5:
        _minimal(h5, 1.25)
    with pytest.raises(RuntimeError):
        with results.atomic_h5(target) as h5:
            h5.attrs["fs_min"] = 9.0
            raise RuntimeError("crash")
    assert results.load_results(target).fs_min == 1.25


def test_large_datasets_are_chunked_by_rows_and_compressed_and_read_back(tmp_path):
    """A state of many particles: its per-particle and per-contact arrays are chunked by
    whole rows, shuffled and gzipped, smaller than raw, and read back exactly."""
    import h5py

    n = 50_000
    rng = np.random.default_rng(1)
    xy = rng.random((n, 2)) * 100.0
    i = np.arange(n - 1)
    state = geoslope.ParticleState(xy=xy, radius=np.full(n, 0.05), mass=np.ones(n), i=i,
                                   j=i + 1, normal=np.tile([1.0, 0.0], (n - 1, 1)),
                                   fn=rng.random(n - 1))
    path = tmp_path / "state.h5"
    state.save(path)
    with h5py.File(path) as h5:
        for name in ("state/xy", "contacts/fn", "contacts/i", "contacts/normal"):
            ds = h5[name]
            assert ds.compression == "gzip" and ds.shuffle, name
            assert ds.chunks[1:] == ds.shape[1:] and ds.chunks[0] < ds.shape[0], name
            assert ds.id.get_storage_size() < ds.nbytes, name  # compressed: smaller than raw
        assert h5["state/radius"].id.get_storage_size() < 0.05 * h5["state/radius"].nbytes
    back = geoslope.ParticleState.load(path)
    np.testing.assert_array_equal(back.xy, xy)
    np.testing.assert_array_equal(back.fn, state.fn)
    np.testing.assert_array_equal(back.j, state.j)
