"""HDF5 datasets with units: how the model's arrays are stored (docs/results-format.md)."""

from __future__ import annotations

from typing import Any

import h5py
import numpy as np

__all__ = ["write_dataset"]

COMPRESS_ABOVE = 1024
"""Datasets of more elements than this are chunked and compressed."""
CHUNK_BYTES = 1 << 18
"""Target chunk size (bytes): whole rows, so a reader of any rows decompresses few chunks."""


def write_dataset(g: h5py.Group, name: str, data: Any, units: str | None = None) -> None:
    """Write `data` as dataset `name` of `g` (replacing one of that name), with a ``units``
    attribute if given. One of more than `COMPRESS_ABOVE` elements is chunked by whole rows
    (about `CHUNK_BYTES` a chunk) and compressed (byte shuffle, then gzip level 1: on the
    results of a 50,000-particle run half the size of plain gzip 4, and faster to write and
    read; docs/performance.md, "Scale"); any HDF5 reader reads it unchanged."""
    if name in g:
        del g[name]
    arr = np.asarray(data)
    kw = {}
    if arr.size > COMPRESS_ABOVE:
        rows = max(1, min(arr.shape[0], CHUNK_BYTES // max(arr[0].nbytes, 1)))
        kw = {"chunks": (rows, *arr.shape[1:]), "shuffle": True, "compression": "gzip",
              "compression_opts": 1}
    ds = g.create_dataset(name, data=arr, **kw)
    if units:
        ds.attrs["units"] = units
