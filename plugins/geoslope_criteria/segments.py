"""Sums over the sequences of the flat edge arrays the reduction engine hands the criteria:
``ptr`` (S+1,) gives each sequence's slice of the E edges."""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["segment_sum"]


def segment_sum(values: np.ndarray, ptr: np.ndarray) -> np.ndarray:
    """(S,) float: ``values`` (E,) summed over each sequence (0 for an empty one), in edge
    order (bit for bit the sums of ``np.bincount`` over the edges' sequence indices)."""
    return _segment_sum(np.asarray(values, np.float64), np.asarray(ptr, np.int64))


@numba.njit(cache=True)
def _segment_sum(values, ptr):
    out = np.zeros(len(ptr) - 1)
    for s in range(len(ptr) - 1):
        total = 0.0
        for k in range(ptr[s], ptr[s + 1]):
            total += values[k]
        out[s] = total
    return out
