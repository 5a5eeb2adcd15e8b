"""Writing a study's results: the HDF5 file (atomically) and its figures."""

from __future__ import annotations

import json
import platform
import time
from pathlib import Path

import h5py
import numpy as np

from geoslope.io.results import atomic_h5, write_graph
from geoslope.model.hdf5 import write_dataset
from geoslope.model.outcome import StudyResult
from geoslope.model.state import write_state
from geoslope.model.status import STATUS_LABELS

__all__ = ["write_results", "write_outputs", "summary_table", "prepare_output_dir", "MANIFEST"]

MANIFEST = "outputs.txt"
"""In an output folder: the files the last run wrote there, one name a line."""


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


def prepare_output_dir(outdir: str | Path, keep: set[Path] = frozenset()) -> list[Path]:
    """Make `outdir` ready for a new run; return the files removed.

    Creates the folder, then removes what an earlier run left: the files its
    `MANIFEST` lists, ``results.h5`` and ``state.h5``, and any ``*.partial*`` file of
    an interrupted run. Files in `keep` (the study's inputs) stay.
    """
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    manifest = outdir / MANIFEST
    names = {"results.h5", "state.h5", MANIFEST}
    if manifest.is_file():
        names |= {n.strip() for n in manifest.read_text().splitlines()
                  if n.strip() and "/" not in n and not n.startswith("#")}
    stale = [outdir / n for n in sorted(names)] + sorted(outdir.glob("*.partial*"))
    keep = {Path(k).resolve() for k in keep}
    removed = []
    for path in stale:
        if path.is_file() and path.resolve() not in keep:
            path.unlink()
            removed.append(path)
    return removed


def write_outputs(res: StudyResult, outdir: str | Path) -> list[Path]:
    """Results file and figures into `outdir`, listed in its `MANIFEST`; return their paths."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    written = [write_results(res, outdir / "results.h5")]
    if len(res.variants) > 1:
        from geoslope.analysis.comparison import compare, write_csv

        written.append(write_csv(compare(res.variants), outdir / "variants.csv"))
    if res.study.config.outputs.figures:
        from geoslope.io.figures import study_figures

        written += study_figures(res, outdir, dpi=res.study.config.outputs.dpi)
        if res.study.source is not None and res.state is not None:
            written += res.study.source.figures(res.state, outdir, res.study.config.outputs.dpi)
    if res.study.config.outputs.vtk:
        from geoslope.io.vtk_export import write_vtk

        written += write_vtk(res, outdir)
    names = [p.name for p in written] + (["state.h5"] if (outdir / "state.h5").is_file() else [])
    (outdir / MANIFEST).write_text("# files the last geoslope run wrote here; the next run in "
                                   "this folder removes them first\n" + "\n".join(names) + "\n")
    return written
