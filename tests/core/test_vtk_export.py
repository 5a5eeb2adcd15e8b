"""outputs.vtk: the packing, the contacts, the void graph and the FS map as VTK files that
meshio (what ParaView reads) opens with every field named in the docs."""

from __future__ import annotations

import json

import meshio
import numpy as np
import pytest

from geoslope.io.output import write_outputs
from geoslope.study.config import parse_study
from geoslope.study.run import run_study

from ..small_study import small_study

STUDY = small_study("outputs: {figures: false, vtk: true}\n")


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("vtk")
    res = run_study(parse_study(STUDY))
    written = write_outputs(res, out)
    return res, out, written


def test_vtk_files_hold_the_named_fields(run):
    res, out, written = run
    s, g, v = res.state, res.graph, res.variants[0]
    names = {p.name for p in written}
    assert {"packing.vtu", "contacts.vtu", "voids.vtu"} <= names
    manifest = json.loads((out / "outputs.json").read_text())["files"]
    assert names <= set(manifest)  # replaced by the next run
    assert not list(out.glob("*.partial*"))

    pack = meshio.read(out / "packing.vtu")
    assert np.allclose(pack.points[:, :2], s.xy) and np.all(pack.points[:, 2] == 0)
    for name, want in (("radius", s.radius), ("mass", s.mass), ("velocity", s.velocity)):
        assert np.allclose(pack.point_data[name][:, :2] if name == "velocity"
                           else pack.point_data[name], want), name

    con = meshio.read(out / "contacts.vtu")
    lines = con.cells_dict["line"]
    assert np.array_equal(lines, np.column_stack([s.i, s.j]))
    data = {k: val[0] for k, val in con.cell_data.items()}
    assert np.allclose(data["fn"], s.fn) and np.allclose(data["fs"], s.fs)
    assert np.array_equal(data["bonded"].astype(bool), s.bonded)
    crossed = res.sequences[v.critical].contacts
    assert np.all(np.isfinite(data["e1"][crossed])) and np.all(np.isfinite(data["e2_pre"][crossed]))
    assert np.isnan(np.delete(data["e1"], crossed)).all()
    assert set(np.unique(data["broken"][crossed])) <= {0, 1} and data["broken"][crossed].any()
    assert (np.delete(data["broken"], crossed) == -1).all()

    voids = meshio.read(out / "voids.vtu")
    vid = voids.point_data["vertex"]
    assert np.array_equal(vid, np.arange(1, g.n_vertices))
    assert np.allclose(voids.points[:, :2], g.vertex_xy[1:])
    fs = voids.point_data["fs"]
    assert np.nanmin(fs) == pytest.approx(v.fs_min)  # the FS map's minimum is the slope's FS
    assert np.allclose(voids.point_data["area"], g.vertex_area[1:])
    edges = voids.cells_dict["line"]
    assert edges.min() >= 0 and edges.max() < g.n_vertices - 1
    assert len(edges) == len(voids.cell_data["contact"][0]) > 0.9 * g.n_edges


def test_critical_edges_reproduce_the_surface_fs(run):
    from geoslope.io.vtk_export import critical_edges

    res, _, _ = run
    crit = critical_edges(res)
    assert crit["fs"][0] == pytest.approx(res.variants[0].fs_min)
