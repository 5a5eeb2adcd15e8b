"""void-cells: face traversal, counts, sides, dangling edges, crossings, wall faces."""

from __future__ import annotations

import logging

import numpy as np
import pytest
from geoslope_graph.plugin import VoidCells
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

import geoslope

from .packings import hex_state, random_state, state_from_pairs


def n_components(state, graph) -> int:
    e = graph.edge_contact
    adj = coo_matrix((np.ones(len(e)), (state.i[e], state.j[e])), shape=(state.n_particles,) * 2)
    return connected_components(adj, directed=False)[0]


def directed_sides_ok(state, graph) -> bool:
    """Every contact i->j runs along its left face's cycle, and j->i along its right face's."""
    n = state.n_particles
    sizes = np.diff(graph.face_ptr)
    face = np.repeat(np.arange(graph.n_vertices), sizes)
    p = graph.face_particles
    nxt = np.arange(len(p)) + 1
    last = graph.face_ptr[1:] - 1
    nxt[last[sizes > 0]] = graph.face_ptr[:-1][sizes > 0]
    have = set(zip(face.tolist(), (p * n + p[nxt]).tolist(), strict=True))
    ci, cj = state.i[graph.edge_contact], state.j[graph.edge_contact]
    for (left, right), a, b in zip(graph.edge_vertices, ci, cj, strict=True):
        if left != geoslope.OUTSIDE and (left, a * n + b) not in have:
            return False
        if right != geoslope.OUTSIDE and (right, b * n + a) not in have:
            return False
    return True


@pytest.mark.parametrize("nx, ny", [(6, 5), (11, 9)])
def test_hex_lattice_every_void_is_a_triangle(builder, nx, ny):
    r = 0.05
    state = hex_state(nx, ny, r)
    g = builder.build(state)
    assert state.n_contacts == 3 * nx * ny - 2 * nx - 2 * ny + 1
    assert g.n_edges == state.n_contacts
    assert g.n_vertices - 1 == 2 * (nx - 1) * (ny - 1)
    assert np.all(np.diff(g.face_ptr)[1:] == 3)
    np.testing.assert_allclose(g.vertex_area[1:], np.sqrt(3) * r ** 2, rtol=1e-9)
    tri = g.face_particles.reshape(-1, 3)
    np.testing.assert_allclose(g.vertex_xy[1:], state.xy[tri].mean(axis=1), atol=1e-12)
    outer = (g.edge_vertices == geoslope.OUTSIDE).any(axis=1)
    assert outer.sum() == 2 * (nx - 1) + 2 * (ny - 1)
    assert g.vertex_boundary.sum() == len(np.unique(g.edge_vertices[outer].max(axis=1)))
    assert directed_sides_ok(state, g)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_random_packing_euler_and_two_sides(seed):
    state = random_state(400, seed)
    g = VoidCells(VoidCells.Params(gap=0.02)).build(state)
    assert g.n_edges > state.n_particles  # the packing really has cycles
    faces = g.n_vertices  # bounded cells + the single outside face
    assert state.n_particles - g.n_edges + faces == 1 + n_components(state, g)
    # each contact has two sides; each side's face runs along it in the right direction
    assert np.all(np.diff(g.face_ptr)[1:] >= 3)
    assert directed_sides_ok(state, g)
    assert np.all(g.vertex_area[1:] > 0)
    # every half-edge is on exactly one face: bounded faces hold all but the outer ones
    sides = np.r_[g.edge_vertices[:, 0], g.edge_vertices[:, 1]]
    assert np.sum(sides != geoslope.OUTSIDE) == len(g.face_particles)


def ring_with_rattlers():
    """12 touching disks on a ring, one rattler inside touching one of them, one outside."""
    r, k = 0.05, 12
    big = r / np.sin(np.pi / k)
    a = 2 * np.pi * np.arange(k) / k
    ring = big * np.stack([np.cos(a), np.sin(a)], axis=1)
    inner = ring[0] * (big - 2 * r) / big
    outer = ring[3] * (big + 2 * r) / big
    xy = np.vstack([ring, inner, outer])
    return state_from_pairs(xy, np.full(len(xy), r), 1e-9), ring


def test_rattler_dangling_edges(builder):
    state, ring = ring_with_rattlers()
    g = builder.build(state)
    assert g.n_edges == 14 and g.n_vertices == 2
    loops = g.edge_vertices[:, 0] == g.edge_vertices[:, 1]
    assert loops.sum() == 2
    sides = {tuple(s) for s in g.edge_vertices[loops]}
    assert sides == {(1, 1), (0, 0)}  # the inner rattler's edge on both sides of the cell
    x, y = ring.T
    polygon = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    assert g.vertex_area[1] == pytest.approx(polygon, rel=1e-12)
    np.testing.assert_allclose(g.vertex_xy[1], [0, 0], atol=1e-12)
    assert np.diff(g.face_ptr)[1] == 14  # 12 ring sides + the spike walked out and back
    assert np.count_nonzero(g.face_particles == 12) == 1
    assert state.n_particles - g.n_edges + g.n_vertices == 1 + n_components(state, g)


def test_crossing_segments_drop_the_weaker(builder, caplog):
    xy = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    state = state_from_pairs(xy, np.full(4, 0.75), 0.0)
    assert state.n_contacts == 6  # four sides and both diagonals
    diag = np.flatnonzero((state.j - state.i) == 2)
    fn = np.ones(6)
    fn[diag] = [5.0, 2.0]
    state.fn = fn
    with caplog.at_level(logging.WARNING):
        g = builder.build(state)
    assert g.dropped_contacts.tolist() == [diag[1]]
    assert g.contact_edge[diag[1]] == -1 and g.contact_edge[diag[0]] >= 0
    assert g.n_vertices == 3 and np.allclose(g.vertex_area[1:], 0.5)
    assert "crossing" in caplog.text


def test_gap_selects_contacts():
    xy = np.array([[0.0, 0.0], [0.2 + 1e-4, 0.0], [0.5, 0.0]])
    state = state_from_pairs(xy, np.full(3, 0.1), 0.2)
    state.bonded[:] = False
    strict = VoidCells(VoidCells.Params(gap=5e-5)).build(state)
    loose = VoidCells(VoidCells.Params(gap=2e-4)).build(state)
    assert strict.n_edges == 0 and loose.n_edges == 1
    state.bonded[:] = True  # a bonded pair stays a contact however far apart
    assert VoidCells(VoidCells.Params(gap=0.0)).build(state).n_edges == state.n_contacts


def test_face_closed_only_by_wall_particles_is_outside():
    r = 0.1
    xy = np.array([[r, r], [3 * r, r], [r, 3 * r]])
    state = state_from_pairs(xy, np.full(3, r), 0.9 * r)
    builder = VoidCells(VoidCells.Params(gap=0.9 * r))
    assert builder.build(state).n_vertices == 2
    state.walls = geoslope.Walls(segments=[[[0, 0], [2, 0]], [[0, 0], [0, 2]]],
                                 force=np.zeros((2, 2)))
    g = builder.build(state)
    assert g.n_vertices == 1 and np.all(g.edge_vertices == geoslope.OUTSIDE)


def test_registered_through_entry_points():
    from geoslope.roles.registry import get_registry

    assert get_registry().get("graph", "void-cells") is VoidCells
    with pytest.raises(ValueError, match="gap"):
        VoidCells.Params(gap=-1.0)


def test_settled_dem_packing_euler_and_sides(builder):
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "data" / "slope_small.h5"
    if not path.exists():
        pytest.skip("tests/data/slope_small.h5 not there yet")
    state = geoslope.ParticleState.load(path)
    g = builder.build(state)
    assert state.n_particles - g.n_edges + g.n_vertices == 1 + n_components(state, g)
    assert directed_sides_ok(state, g)
    assert np.all(g.vertex_area[1:] > 0)
    # the cells tile each component: their areas add up to the area inside its outer loop
    from geoslope_graph.faces import face_geometry, trace_faces

    used = g.edge_contact
    _, ptr, particles = trace_faces(state.i[used], state.j[used], state.xy)
    area, _ = face_geometry(ptr, particles, state.xy)
    assert area[area > 0].sum() == pytest.approx(-area[area < 0].sum(), rel=1e-12)
    assert g.vertex_area.sum() == pytest.approx(area[area > 0].sum(), rel=1e-12)  # no wall slivers


def test_networkx_export_matches_the_arrays(builder):
    pytest.importorskip("networkx")
    state, _ = ring_with_rattlers()
    g = builder.build(state)
    nxg = g.to_networkx()
    assert nxg.number_of_nodes() == g.n_vertices and nxg.number_of_edges() == g.n_edges
    assert nxg.degree(1) == 12 + 2  # 12 ring contacts, the inner rattler's loop counts twice
    assert nxg.nodes[0]["outside"] and not nxg.nodes[1]["outside"]
    assert g.face_ptr[1] == 0  # the outside lists no particles


@settings(max_examples=40, deadline=None)
@given(n=st.integers(2, 150), seed=st.integers(0, 2 ** 31), reach=st.floats(0.0, 0.08))
def test_euler_holds_for_any_random_packing(n, seed, reach):
    state = random_state(n, seed, reach)
    g = VoidCells(VoidCells.Params(gap=reach)).build(state)
    assert state.n_particles - g.n_edges + g.n_vertices == 1 + n_components(state, g)
    assert directed_sides_ok(state, g)
    sides = np.r_[g.edge_vertices[:, 0], g.edge_vertices[:, 1]]
    assert np.sum(sides != geoslope.OUTSIDE) == len(g.face_particles)
