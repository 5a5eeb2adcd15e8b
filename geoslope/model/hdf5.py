"""HDF5 datasets with units: how the model's arrays are stored (docs/results-format.md)."""

from __future__ import annotations

from typing import Any

import h5py
import numpy as np

__all__ = ["write_dataset"]


def write_dataset(g: h5py.Group, name: str, data: Any, units: str | None = None) -> None:
    """Write `data` as dataset `name` of `g` (replacing one of that name), gzipped when it
    has more than 1024 elements, with a ``units`` attribute if given."""
    if name in g:
        del g[name]
    arr = np.asarray(data)
    kw = {"compression": "gzip", "compression_opts": 4} if arr.size > 1024 else {}
    ds = g.create_dataset(name, data=arr, **kw)
    if units:
        ds.attrs["units"] = units
