"""`void-cells` graph builder: void cells by half-edge face traversal of the contact graph.

Contacts
    The state's own contact list is used (docs/method.md §2): a contact enters the
    graph while its bond holds or while its overlap ``r_i + r_j - |x_j - x_i|``
    is at least ``-gap``. No extra near pairs are searched: a dual edge must
    stand for a contact of the state (``edge_contact``), and a pair the particle
    source did not list carries no force.
Crossings
    Two contact segments that properly cross (possible only with large
    overlaps) make the graph non-planar: the weaker one (smaller ``|fn|``) is
    dropped, listed in ``dropped_contacts`` and a warning is logged.
Outside
    Vertex 0 is the outside. It gathers (a) the outer face of every connected
    component (the face of non-positive signed area: clockwise, or zero for a
    tree of contacts) — along walls this is already the outside, since walls
    are not part of the contact graph — and (b) bounded faces all of whose
    particles touch a wall (slivers closed only by wall-side particles, e.g. in
    a corner): their void is bounded by the wall, not by particles.
    A component floating inside a void of another has its outer face merged
    into the outside as well. `face_ptr` row 0 (the outside) lists no particles.
Imports
    The Numba kernels (`geoslope_graph.faces`) load on the first `build`, so that
    listing plugins compiles and imports no Numba.
"""

from __future__ import annotations

import logging

import numpy as np
from pydantic import Field

import geoslope

log = logging.getLogger(__name__)


class VoidCellsParams(geoslope.PluginParams):
    gap: float | None = Field(
        None, ge=0, description="contact tolerance (m): pairs with overlap >= -gap are "
        "contacts; default 1e-3 x the mean radius")


class VoidCells(geoslope.GraphBuilder):
    name = "void-cells"
    description = "Void cells by planar half-edge face traversal of the contact graph"
    Params = VoidCellsParams
    reads = ("xy", "radius", "i", "j", "fn", "bonded", "walls.segments")
    writes = ("vertex_xy", "vertex_area", "vertex_boundary", "edge_contact", "edge_vertices",
              "contact_edge", "face_ptr", "face_particles", "dropped_contacts")

    def build(self, state: geoslope.ParticleState) -> geoslope.VoidGraph:
        from geoslope_graph.faces import crossing_pairs, drop_crossings

        gap = self.params.gap
        if gap is None:
            gap = 1e-3 * float(state.radius.mean()) if state.n_particles else 0.0
        used = graph_contacts(state, gap)
        pairs = crossing_pairs(state.i[used], state.j[used], state.xy)
        dropped = np.zeros(0, np.int64)
        if len(pairs):
            keep = drop_crossings(pairs, np.abs(state.fn[used]), len(used))
            dropped = used[~keep]
            used = used[keep]
            log.warning("void-cells: %d crossing contact segment pair(s); dropped the weaker "
                        "contact(s) %s", len(pairs), dropped[:20].tolist())
        return assemble(state, used, dropped, gap)


def graph_contacts(state: geoslope.ParticleState, gap: float) -> np.ndarray:
    """Indices of the contacts that enter the graph: bonded, or overlap >= -gap."""
    d = state.xy[state.j] - state.xy[state.i]
    overlap = state.radius[state.i] + state.radius[state.j] - np.hypot(d[:, 0], d[:, 1])
    return np.flatnonzero(state.bonded | (overlap >= -gap)).astype(np.int64)


def assemble(state: geoslope.ParticleState, used: np.ndarray, dropped: np.ndarray,
             gap: float) -> geoslope.VoidGraph:
    """Trace the faces of the contacts `used` and build the `VoidGraph`."""
    from geoslope_graph.faces import face_geometry, trace_faces

    face_of, ptr, particles = trace_faces(state.i[used], state.j[used], state.xy)
    area, centroid = face_geometry(ptr, particles, state.xy)
    bounded = area > 0
    if len(state.walls.segments) and bounded.any():
        touch = geoslope.particles_touching_walls(state, gap)
        all_touch = np.logical_and.reduceat(touch[particles], ptr[:-1])
        bounded &= ~all_touch
    faces = np.flatnonzero(bounded)
    vid = np.zeros(len(area), np.int64)
    vid[faces] = np.arange(1, len(faces) + 1)
    edge_vertices = np.stack([vid[face_of[0::2]], vid[face_of[1::2]]], axis=1)
    n_v = len(faces) + 1
    boundary = np.zeros(n_v, bool)
    outer = edge_vertices.min(axis=1) == geoslope.OUTSIDE
    boundary[edge_vertices[outer].ravel()] = True
    boundary[geoslope.OUTSIDE] = False
    contact_edge = np.full(state.n_contacts, -1, np.int64)
    contact_edge[used] = np.arange(len(used))
    sizes = np.diff(ptr)[faces]
    face_ptr = np.zeros(n_v + 1, np.int64)
    face_ptr[2:] = np.cumsum(sizes)
    face_particles = particles[np.repeat(bounded, np.diff(ptr))]
    return geoslope.VoidGraph(
        vertex_xy=np.vstack([[np.nan, np.nan], centroid[faces]]),
        vertex_area=np.r_[0.0, area[faces]],
        vertex_boundary=boundary,
        edge_contact=used,
        edge_vertices=edge_vertices,
        contact_edge=contact_edge,
        face_ptr=face_ptr,
        face_particles=face_particles,
        dropped_contacts=dropped,
    )


@geoslope.hookimpl
def register_graph_builders():
    return [VoidCells]
