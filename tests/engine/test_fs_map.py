"""FS map: minimum FS over the sequences through each vertex, against brute force."""

import numpy as np
import pytest

import geoslope
from geoslope.method.fs_map import critical, vertex_fs


def seq(vertices):
    k = len(vertices) - 1
    z = np.zeros(k, np.int64)
    return geoslope.EdgeSequence(vertices=vertices, edges=z, contacts=z, mass_particle=z,
                                 in_mass=np.zeros(0, bool))


@pytest.mark.parametrize("seed", range(5))
def test_vertex_fs_is_brute_force_minimum(seed):
    rng = np.random.default_rng(seed)
    n_v = 40
    seqs = [seq(np.r_[0, rng.choice(np.arange(1, n_v), rng.integers(1, 10), replace=False), 0])
            for _ in range(30)]
    seqs.append(geoslope.EdgeSequence.invalid("left the band"))
    fs = rng.uniform(0.8, 3.0, len(seqs))
    fs[rng.random(len(seqs)) < 0.3] = np.nan
    got = vertex_fs(n_v, seqs, fs)
    for v in range(n_v):
        through = [fs[s] for s, q in enumerate(seqs) if q.valid and v in q.vertices]
        if v == geoslope.OUTSIDE or not through:
            assert np.isnan(got[v])
        else:
            assert got[v] == min(np.inf if np.isnan(f) else f for f in through)


def test_vertex_only_on_unslid_sequences_is_inf():
    got = vertex_fs(4, [seq([0, 1, 2, 0]), seq([0, 2, 0])], np.array([np.nan, 1.2]))
    assert np.isnan(got[0]) and got[1] == np.inf and got[2] == 1.2 and np.isnan(got[3])


def test_critical():
    assert critical(np.array([np.nan, 1.4, 1.2, 1.2])) == 2
    assert critical(np.array([np.nan, np.nan])) is None


def test_bad_shapes():
    with pytest.raises(ValueError, match="fs"):
        vertex_fs(3, [seq([0, 1, 0])], np.array([1.0, 2.0]))
    with pytest.raises(ValueError, match="vertex index"):
        vertex_fs(2, [seq([0, 5, 0])], np.array([1.0]))
