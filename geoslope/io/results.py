"""The HDF5 results file (layout in docs/results-format.md).

Files are built in memory, written to ``NAME.<pid>.partial`` next to the final name and
renamed only once complete, so a crash never leaves a truncated file under the final name. Reading
checks the layout and names the file and what is missing or damaged.
"""

from __future__ import annotations

import errno
import io
import json
import os
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import h5py
import numpy as np

from geoslope.model.hdf5 import write_dataset
from geoslope.model.slip_surface import SlipSurface, surface_kinds
from geoslope.model.state import ParticleState, read_state
from geoslope.model.status import Status
from geoslope.model.void_graph import VoidGraph
from geoslope.roles.registry import surface_from_params

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["write_graph", "read_graph", "atomic_h5", "write_error", "Results", "load_results"]


def write_error(path: Path, exc: OSError) -> OSError:
    """One line for a failed write of `path`: a full disk or the file-size limit said so."""
    full = exc.errno in (errno.ENOSPC, errno.EFBIG, errno.EDQUOT) or any(
        s in str(exc) for s in ("No space left", "File too large", "Disk quota"))
    why = ("the disk is full or the file-size limit (ulimit -f) is reached" if full
           else str(exc) or type(exc).__name__)
    return OSError(f"{path}: could not be written: {why}; the earlier outputs are untouched")


@contextmanager
def atomic_h5(path: str | Path):
    """Build the file in memory, then write it to ``path.<pid>.partial`` and rename that to
    `path`: a failure leaves nothing under either name. A failed write (a full disk, the
    file-size limit) is `write_error`; HDF5 never sees it, so it cannot leave HDF5 unable to
    close the file (which crashed the process at exit)."""
    path = Path(path)
    tmp = path.with_name(f"{path.name}.{os.getpid()}.partial")
    image = io.BytesIO()
    with h5py.File(image, "w") as h5:
        yield h5
    try:
        with open(tmp, "wb") as f:
            f.write(image.getbuffer())
            f.flush()
            os.fsync(f.fileno())  # whole on disk before it takes the name
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise write_error(path, exc) from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


GRAPH_FIELDS = ("vertex_xy", "vertex_area", "vertex_boundary", "edge_contact",
                "edge_vertices", "contact_edge", "face_ptr", "face_particles",
                "dropped_contacts")


def write_graph(g: h5py.Group, graph: VoidGraph) -> None:
    gr = g.require_group("graph")
    for name in GRAPH_FIELDS:
        write_dataset(gr, name, getattr(graph, name))


def read_graph(g: h5py.Group) -> VoidGraph:
    gr = g["graph"]
    return VoidGraph(**{name: gr[name][()] for name in GRAPH_FIELDS if name in gr})


@dataclass
class Results:
    """A results file read back: attributes and arrays, see docs/results-format.md."""

    path: Path
    attrs: dict
    state: ParticleState | None
    graph: VoidGraph | None
    surfaces: dict[str, np.ndarray]
    map: dict[str, np.ndarray]
    references: dict[str, dict]
    timings: dict[str, float]
    variants: dict[str, dict] = field(default_factory=dict)

    def surface(self, k: int) -> SlipSurface:
        """Trial surface k as a `SlipSurface` of its stored kind (`surface_from_params`)."""
        n = int(self.surfaces["n_params"][k])
        return surface_from_params(self.surfaces["kind"][k].decode(),
                                   self.surfaces["params"][k][:n],
                                   int(self.surfaces.get("facing", -1)))

    def reference_critical(self, name: str) -> SlipSurface | None:
        """The critical surface reference `name` found, None if it gave none."""
        r = self.references[name]
        if "critical_kind" not in r:
            return None
        return surface_from_params(str(r["critical_kind"]), r["critical_params"],
                                   int(self.surfaces.get("facing", -1)))

    @property
    def fs_min(self) -> float:
        return float(self.attrs["fs_min"])

    @property
    def config(self) -> str:
        return str(self.attrs["config"])

    def to_dataframe(self) -> pd.DataFrame:
        """The per-surface table, one row a trial surface (pandas).

        Columns: ``kind``; the kind's `SlipSurface.param_names` when every surface is of
        one kind that names its parameters (circles: ``center_x, center_y, radius``, m),
        else ``params`` (the stored parameters); ``valid, reason`` of the edge sequence;
        ``fs, status, status_label, broken_fraction`` of the first graph-method variant
        (``fs`` NaN unless it slid: see docs/results-format.md), ``fs_graph_<name>``,
        ``status_graph_<name>`` of the others; ``fs_<reference>, flags_<reference>``.
        """
        import pandas as pd

        sf = self.surfaces
        if not sf:
            return pd.DataFrame()
        kind = np.char.decode(sf["kind"].astype("S"))
        cols: dict[str, Any] = {"kind": kind}
        cls = surface_kinds().get(kind[0]) if len(set(kind)) == 1 else None
        names = None if cls is None else cls.param_names
        if names and np.all(sf["n_params"] == len(names)):
            cols.update(zip(names, sf["params"][:, :len(names)].T, strict=True))
        else:
            cols["params"] = [row[:n].tolist() for row, n in zip(sf["params"], sf["n_params"],
                                                                 strict=True)]
        for key in ("valid", "reason"):
            if key in sf:
                cols[key] = np.char.decode(sf[key]) if key == "reason" else sf[key]
        given = json.loads(self.attrs.get("config_resolved", "{}")).get("variants") or []
        order = [v["name"] for v in given if v.get("name") in self.variants]
        order += sorted(set(self.variants) - set(order))  # the study's order, first = main
        for k, name in enumerate(order):
            v, tag = self.variants[name], "" if k == 0 else f"_graph_{name}"
            cols[f"fs{tag}"] = v["fs"]
            cols[f"status{tag}"] = v["status"]
            if k == 0:
                cols["status_label"] = [Status(int(x)).label for x in v["status"]]
                cols["broken_fraction"] = v["broken_fraction"]
        for name, r in self.references.items():
            cols[f"fs_{name}"] = r["fs"]
            cols[f"flags_{name}"] = r["flags"]
        return pd.DataFrame(cols).rename_axis("surface")


def _group_dict(g: h5py.Group) -> dict:
    out: dict = {k: v for k, v in g.attrs.items()}
    for k, v in g.items():
        out[k] = _group_dict(v) if isinstance(v, h5py.Group) else v[()]
    return out


def _check_layout(h5: h5py.File, path: Path) -> None:
    """ValueError naming `path` and the first thing a geoslope results file lacks."""
    what = ("a geoslope results file has root attributes fs_min, config and the datasets "
            "surfaces/kind, params, n_params: see docs/results-format.md")
    for name in ("fs_min", "config"):
        if name not in h5.attrs:
            raise ValueError(f"{path}: no root attribute {name!r} ({what})")
    for name in ("kind", "params", "n_params"):
        if not isinstance(h5.get(f"surfaces/{name}"), h5py.Dataset):
            raise ValueError(f"{path}: no dataset 'surfaces/{name}' ({what})")


def load_results(path: str | Path) -> Results:
    """Read a results file written by ``geoslope run``; ValueError naming the file when it
    is not one (its layout) or is damaged."""
    path = Path(path)
    try:
        with h5py.File(path, "r") as h5:
            _check_layout(h5, path)
            return _results(h5, path)
    except OSError as exc:
        raise ValueError(f"{path}: damaged or not an HDF5 file, HDF5 cannot read it ({exc})"
                         ) from None


def _results(h5: h5py.File, path: Path) -> Results:
    attrs = dict(h5.attrs.items())
    state = read_state(h5) if "state" in h5 else None
    graph = read_graph(h5) if "graph" in h5 else None
    return Results(
        path=path, attrs=attrs, state=state, graph=graph,
        surfaces=_group_dict(h5["surfaces"]),
        map=_group_dict(h5["map"]) if "map" in h5 else {},
        references=_group_dict(h5["references"]) if "references" in h5 else {},
        timings={k: float(v) for k, v in h5["timings"].attrs.items()}
        if "timings" in h5 else {},
        variants=_group_dict(h5["variants"]) if "variants" in h5 else {},
    )
