"""VTK files of a study run, for ParaView (``outputs: {vtk: true}``, docs/sweeps.md).

Written with meshio: pure Python on numpy, a small install, and its ``.vtu`` (VTK XML
unstructured grid) files open in ParaView; pyvista would pull in the whole VTK library
for the same files. Points are 3D with z = 0 (2D model, per metre of thickness).

- ``packing.vtu``: one vertex cell a particle; point data radius (m), mass (kg),
  velocity (m/s), fixed.
- ``contacts.vtu``: one line a contact, between the particle centres; cell data fn, fs
  (N, fn > 0 compression), nbs, sbs (N), bonded and, on the graph method's critical
  surface, e1, e2_pre, e2_post (N·m for circles, N for polylines; NaN elsewhere) and
  broken (1 broken at failure, 0 intact, -1 not crossed by the critical surface).
- ``voids.vtu``: the void graph; points are the void cells (the outside, vertex 0, left
  out), lines its dual edges; point data vertex (index), area (m²), boundary and fs,
  the FS map (NaN where no sequence passes or none through the cell slid: the map's inf
  would spoil ParaView's colour range); cell data contact.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from geoslope.model.outcome import StudyResult

__all__ = ["write_vtk", "critical_edges"]


def _xyz(xy: np.ndarray) -> np.ndarray:
    return np.column_stack([xy, np.zeros(len(xy))])


def _write(path: Path, points, cells, point_data=None, cell_data=None) -> Path:
    import meshio

    mesh = meshio.Mesh(points, cells, point_data=point_data or {},
                       cell_data={k: [v] for k, v in (cell_data or {}).items()})
    tmp = path.with_name(path.name + ".partial")
    try:
        meshio.write(tmp, mesh, file_format="vtu")
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def critical_edges(res: StudyResult) -> dict[str, np.ndarray] | None:
    """E1, E2 and the broken flag at failure of the contacts on the critical surface of the
    first variant, by its reduction run again on that one sequence, with the tension crack
    at the depth of its FS (`VariantResult.crack_depth`); None if none slid."""
    from geoslope.method.strength_reduction import reduce_strength

    if not res.variants or res.variants[0].critical is None:
        return None
    variant, c = res.study.variants[0], res.variants[0].critical
    seq, scene = res.sequences[c], res.study.scene
    if res.variants[0].crack_depth is not None and len(scene.crack_depths()) > 1:
        scene = scene.with_crack(res.variants[0].crack_depth[c])
    w = variant.weights.weights(res.state, seq, res.surfaces[c], scene)
    red = variant.reduction
    out = reduce_strength([w], variant.criterion, variant.softening.law(scene.material.tan_phi),
                          red, impact_factor=variant.weights.impact_factor,
                          passing=variant.weights.load_passing)
    return {"contacts": seq.contacts, "e1": w.e1, "e2_pre": w.e2_pre, "e2_post": w.e2_post,
            "broken": out.broken[out.edges(0)], "fs": out.fs}


def write_vtk(res: StudyResult, outdir: str | Path) -> list[Path]:
    """``packing.vtu``, ``contacts.vtu`` and ``voids.vtu`` into `outdir` (those the run
    has data for); return their paths."""
    outdir = Path(outdir)
    written: list[Path] = []
    s = res.state
    if s is None:
        return written
    points = _xyz(s.xy)
    written.append(_write(outdir / "packing.vtu", points,
                          [("vertex", np.arange(s.n_particles).reshape(-1, 1))],
                          point_data={"radius": s.radius, "mass": s.mass,
                                      "velocity": _xyz(s.velocity),
                                      "fixed": s.fixed.astype(np.int8)}))
    m = s.n_contacts
    e1, e2_pre, e2_post = (np.full(m, np.nan) for _ in range(3))
    broken = np.full(m, -1, np.int8)
    crit = critical_edges(res) if res.graph is not None else None
    if crit is not None:
        k = crit["contacts"]
        e1[k], e2_pre[k], e2_post[k] = crit["e1"], crit["e2_pre"], crit["e2_post"]
        broken[k] = crit["broken"]
    written.append(_write(outdir / "contacts.vtu", points,
                          [("line", np.column_stack([s.i, s.j]))],
                          cell_data={"fn": s.fn, "fs": s.fs, "nbs": s.nbs, "sbs": s.sbs,
                                     "bonded": s.bonded.astype(np.int8), "e1": e1,
                                     "e2_pre": e2_pre, "e2_post": e2_post, "broken": broken}))
    g = res.graph
    if g is not None:
        a, b = g.edge_vertices.T
        keep = (a != 0) & (b != 0) & (a != b)  # not the outside, not a dangling edge
        fs = res.variants[0].vertex_fs if res.variants else np.full(g.n_vertices, np.nan)
        fs = np.where(np.isfinite(fs), fs, np.nan)
        written.append(_write(outdir / "voids.vtu", _xyz(g.vertex_xy[1:]),
                              [("line", g.edge_vertices[keep] - 1)],
                              point_data={"vertex": np.arange(1, g.n_vertices),
                                          "area": g.vertex_area[1:],
                                          "boundary": g.vertex_boundary[1:].astype(np.int8),
                                          "fs": fs[1:]},
                              cell_data={"contact": g.edge_contact[keep]}))
    return written
