"""Writing a study's results: the HDF5 file (atomically) and its figures, into an
`OutputFolder`."""

from __future__ import annotations

import json
import platform
import time
from pathlib import Path

import h5py
import numpy as np

from geoslope.io.folder import OutputFolder
from geoslope.io.results import atomic_h5, write_error, write_graph
from geoslope.model.hdf5 import write_dataset
from geoslope.model.outcome import StudyResult
from geoslope.model.state import write_state
from geoslope.model.status import STATUS_LABELS

__all__ = ["write_results", "write_outputs", "write_staged", "summary_table"]


def _versions() -> dict[str, str]:
    import numba
    import scipy

    import geoslope

    return {"geoslope": geoslope.__version__, "python": platform.python_version(),
            "numpy": np.__version__, "scipy": scipy.__version__, "numba": numba.__version__,
            "h5py": h5py.__version__}


def _surfaces(g: h5py.Group, res: StudyResult) -> None:
    s = g.create_group("surfaces")
    n = len(res.surfaces)
    width = max(len(x.params) for x in res.surfaces)
    params = np.full((n, width), np.nan)
    for k, surf in enumerate(res.surfaces):
        params[k, :len(surf.params)] = surf.params
    write_dataset(s, "kind", np.array([x.kind for x in res.surfaces], dtype="S"))
    write_dataset(s, "params", params)
    write_dataset(s, "n_params", np.array([len(x.params) for x in res.surfaces]))
    s.attrs["facing"] = res.study.scene.facing
    if res.searched is not None:
        write_dataset(s, "searched", np.asarray(res.searched, bool))
    if res.sequences:
        write_dataset(s, "valid", np.array([q.valid for q in res.sequences]))
        write_dataset(s, "reason", np.array([q.reason for q in res.sequences], dtype="S"))
    if res.variants:
        v = res.variants[0]
        write_dataset(s, "fs", v.fs)
        write_dataset(s, "status", v.status)
        s.attrs["status_codes"] = json.dumps(STATUS_LABELS)


def _sequences(g: h5py.Group, res: StudyResult) -> None:
    q = g.create_group("sequences")
    write_dataset(q, "ptr", np.r_[0, np.cumsum([len(x) for x in res.sequences])])
    write_dataset(q, "vertex_ptr", np.r_[0, np.cumsum([len(x.vertices) for x in res.sequences])])
    for name in ("vertices", "edges", "contacts", "mass_particle"):
        write_dataset(q, name, np.concatenate([getattr(x, name) for x in res.sequences]))


def _variants(g: h5py.Group, res: StudyResult) -> None:
    vg = g.create_group("variants", track_order=True)  # read back in study order
    for v in res.variants:
        h = vg.create_group(v.name)
        write_dataset(h, "fs", v.fs)
        write_dataset(h, "status", v.status)
        write_dataset(h, "vertex_fs", v.vertex_fs)
        write_dataset(h, "broken_fraction", v.broken_fraction)
        if v.crack_depth is not None:
            write_dataset(h, "crack_depth", v.crack_depth)
        h.attrs["fs_min"] = v.fs_min
        h.attrs["critical_surface"] = -1 if v.critical is None else v.critical
        h.attrs["settings"] = json.dumps(v.settings)


def _references(g: h5py.Group, res: StudyResult) -> None:
    rg = g.create_group("references")
    for name, r in res.references.items():
        h = rg.create_group(name)
        write_dataset(h, "fs", r.fs)
        write_dataset(h, "flags", r.flags)
        h.attrs["fs_min"] = r.fs_min
        h.attrs["notes"] = r.notes
        if r.critical is not None:
            h.attrs["critical_kind"] = r.critical.kind
            h.attrs["critical_params"] = r.critical.params
        for key, arr in r.arrays.items():
            write_dataset(h, key, arr)


def _plan(g: h5py.Group, plan: dict) -> None:
    """``/plan``: the planner's figures as attrs (JSON where not a number or a string)."""
    p = g.create_group("plan")
    for key, value in plan.items():
        p.attrs[key] = value if isinstance(value, int | float | str) and value is not None \
            else json.dumps(value)


def write_results(res: StudyResult, path: str | Path) -> Path:
    """Write the results file to ``path`` (via ``path.partial``, renamed when complete)."""
    path = Path(path)
    main = res.variants[0] if res.variants else None
    with atomic_h5(path) as h5:
        h5.attrs["fs_min"] = main.fs_min if main else np.nan
        h5.attrs["fs_min_status"] = "no graph analysis" if main is None else main.fs_status()
        h5.attrs["critical_surface"] = -1 if main is None or main.critical is None \
            else main.critical
        h5.attrs["config"] = res.study.text
        h5.attrs["config_resolved"] = res.study.config.model_dump_json()
        h5.attrs["study_path"] = str(res.study.path or "")
        h5.attrs["title"] = res.study.config.title
        h5.attrs["seed"] = res.study.config.seed
        h5.attrs["created"] = time.strftime("%Y-%m-%dT%H:%M:%S%z")
        h5.attrs["counts"] = json.dumps(res.counts)
        for k, v in _versions().items():
            h5.attrs[f"{k}_version"] = v
        if res.state is not None:
            write_state(h5, res.state)
        if res.graph is not None:
            write_graph(h5, res.graph)
        _surfaces(h5, res)
        if res.sequences:
            _sequences(h5, res)
        if main is not None:
            m = h5.create_group("map")
            write_dataset(m, "vertex_fs", main.vertex_fs)
            _variants(h5, res)
        _references(h5, res)
        if res.plan is not None:
            _plan(h5, res.plan)
        t = h5.create_group("timings")
        for k, v in res.timings.items():
            t.attrs[k] = v
    return path


def describe_surface(surface) -> str:
    """One short line for a slip surface (`SlipSurface.describe`), "-" for none."""
    return "-" if surface is None else surface.describe()


def summary_table(res: StudyResult) -> str:
    """Plain-text summary: FS per variant and reference, counts, timings."""
    rows = [f"{'analysis':28s} {'FS':>8s}  critical surface"]
    for v in res.variants:
        surf = "-" if v.critical is None else describe_surface(res.surfaces[v.critical])
        rows.append(f"{'graph: ' + v.name:28s} {v.fs_label():>8s}  {surf}")
    for name, r in res.references.items():
        surf = describe_surface(r.critical)
        if np.isfinite(r.fs_min):
            rows.append(f"{'reference: ' + name:28s} {r.fs_min:8.3f}  {surf}")
        else:
            rows.append(f"{'reference: ' + name:28s} {'n/a':>8s}  "
                        f"{r.notes or 'the method gave no FS'}")
    rows.append("counts: " + ", ".join(f"{k} {v}" for k, v in res.counts.items()))
    rows.append("timings: " + ", ".join(f"{k} {v:.1f} s" for k, v in res.timings.items()))
    return "\n".join(rows)


def write_staged(res: StudyResult, staging: str | Path) -> list[Path]:
    """Results file and figures into the folder `staging`; return their paths. An
    `OSError` (a full disk) names the file, or the folder when the writer did not."""
    staging = Path(staging)
    written: list[Path] = []
    try:
        written.append(write_results(res, staging / "results.h5"))
        if len(res.variants) > 1:
            from geoslope.analysis.comparison import compare, write_csv

            written.append(write_csv(compare(res.variants), staging / "variants.csv"))
        config = res.study.config.outputs
        if config.figures:
            from geoslope.io.figures import study_figures

            written += study_figures(res, staging, dpi=config.dpi)
            if res.study.source is not None and res.state is not None:
                written += res.study.source.figures(res.state, staging, config.dpi)
        if config.vtk:
            from geoslope.io.vtk_export import write_vtk

            written += write_vtk(res, staging)
    except OSError as exc:
        if exc.filename or str(staging) in str(exc):
            raise
        raise write_error(staging / "(figures)", exc) from None
    return written


def write_outputs(res: StudyResult, outdir: str | Path) -> list[Path]:
    """Results file and figures into `outdir` (`OutputFolder`: locked, written aside, then
    moved into place and listed in its `MANIFEST`); return their paths."""
    keep = res.study.input_files() | ({res.study.path} if res.study.path else set())
    with OutputFolder(outdir, res.study.path, keep) as folder:
        return folder.commit(write_staged(res, folder.staging))
