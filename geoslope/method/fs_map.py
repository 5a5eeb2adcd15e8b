"""The FS map: every void vertex takes the minimum FS of the sequences through it.

Conventions: a sequence with ``fs = NaN`` ("> F_max", it did not slide) counts
as +inf, so a vertex crossed only by such sequences gets +inf; a vertex no
sequence passes through gets NaN; the outside vertex 0 is always NaN. Invalid
sequences are skipped.
"""

from __future__ import annotations

import numpy as np

from geoslope.model.edge_sequence import EdgeSequence
from geoslope.model.void_graph import OUTSIDE

__all__ = ["FS_CLASSES", "vertex_fs", "critical"]


FS_CLASSES = np.array([0.0, 1.0, 1.25, 1.5, 1.75, 2.25, 2.5, 3.0, 1e9])
"""Class edges of the paper's FS map (Fig. 14): red, orange, yellow, green, cyan, blue, > 3."""

def vertex_fs(n_vertices: int, sequences: list[EdgeSequence], fs: np.ndarray) -> np.ndarray:
    """Minimum FS over the sequences through each vertex.

    Parameters
    ----------
    n_vertices : int
        V, the number of void-graph vertices (including the outside, 0).
    sequences : list of EdgeSequence, length S
    fs : (S,) float
        FS per sequence, NaN for "> F_max".

    Returns
    -------
    (V,) float
        Minimum FS per vertex: +inf where every sequence through it is "> F_max",
        NaN where none passes and at the outside vertex.
    """
    fs = np.asarray(fs, np.float64)
    if fs.shape != (len(sequences),):
        raise ValueError(f"fs: expected shape ({len(sequences)},), got {fs.shape}")
    out = np.full(n_vertices, np.inf)
    seen = np.zeros(n_vertices, bool)
    valid = [s for s, seq in enumerate(sequences) if seq.valid and len(seq.vertices)]
    if valid:
        verts = np.concatenate([sequences[s].vertices for s in valid])
        if verts.min() < 0 or verts.max() >= n_vertices:
            raise ValueError(f"sequences: vertex index out of range [0, {n_vertices})")
        vals = np.repeat(np.where(np.isnan(fs[valid]), np.inf, fs[valid]),
                         [len(sequences[s].vertices) for s in valid])
        np.minimum.at(out, verts, vals)
        seen[verts] = True
    out[~seen] = np.nan
    if n_vertices:
        out[OUTSIDE] = np.nan
    return out


def critical(fs: np.ndarray) -> int | None:
    """Index of the sequence with the smallest FS (the first on ties); None if none slid."""
    fs = np.asarray(fs, np.float64)
    if fs.size == 0 or np.all(np.isnan(fs)):
        return None
    return int(np.nanargmin(fs))
