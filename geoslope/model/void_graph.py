"""The void graph: void cells of a packing as vertices, particle contacts as dual edges."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["VoidGraph", "OUTSIDE"]

OUTSIDE = 0
"""Vertex index of the outside face (the unbounded face and the faces along walls)."""


@dataclass
class VoidGraph:
    """Planar dual of the contact graph.

    Vertex 0 is the outside (`OUTSIDE`); vertices 1..V-1 are bounded void cells.

    Attributes
    ----------
    vertex_xy : (V, 2) float
        Centroid of each void cell (m); row 0 (outside) is NaN.
    vertex_area : (V,) float
        Area of each void cell polygon through the particle centres (m²); 0 for the outside.
    vertex_boundary : (V,) bool
        The cell shares a contact with the outside.
    edge_contact : (E,) int64
        Index into the state's contacts of the contact each dual edge crosses.
    edge_vertices : (E, 2) int64
        The faces on the left and on the right of the directed segment i -> j of that
        contact. The two may coincide (a dangling edge: both sides are the same face).
    contact_edge : (M,) int64
        Inverse map: the dual edge of each contact, -1 for contacts left out
        (gap too wide, or dropped because its segment crossed a stronger one).
    face_ptr, face_particles : (V+1,), (P,) int64
        CSR list of the particles around each face, in traversal order.
    dropped_contacts : (D,) int64
        Contacts dropped because their centre-to-centre segments crossed.
    """

    vertex_xy: np.ndarray
    vertex_area: np.ndarray
    vertex_boundary: np.ndarray
    edge_contact: np.ndarray
    edge_vertices: np.ndarray
    contact_edge: np.ndarray
    face_ptr: np.ndarray = field(default_factory=lambda: np.zeros(1, np.int64))
    face_particles: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    dropped_contacts: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))

    def __post_init__(self) -> None:
        self.vertex_xy = np.ascontiguousarray(self.vertex_xy, np.float64).reshape(-1, 2)
        v = len(self.vertex_xy)
        self.vertex_area = np.ascontiguousarray(self.vertex_area, np.float64)
        self.vertex_boundary = np.ascontiguousarray(self.vertex_boundary, bool)
        self.edge_contact = np.ascontiguousarray(self.edge_contact, np.int64)
        self.edge_vertices = np.ascontiguousarray(self.edge_vertices, np.int64).reshape(-1, 2)
        self.contact_edge = np.ascontiguousarray(self.contact_edge, np.int64)
        self.face_ptr = np.ascontiguousarray(self.face_ptr, np.int64)
        self.face_particles = np.ascontiguousarray(self.face_particles, np.int64)
        self.dropped_contacts = np.ascontiguousarray(self.dropped_contacts, np.int64)
        if self.vertex_area.shape != (v,) or self.vertex_boundary.shape != (v,):
            raise ValueError(f"vertex_area, vertex_boundary: expected shape ({v},)")
        if len(self.edge_contact) != len(self.edge_vertices):
            raise ValueError("edge_contact and edge_vertices must have the same length")
        if len(self.edge_vertices) and (self.edge_vertices.min() < 0
                                        or self.edge_vertices.max() >= v):
            raise ValueError(f"edge_vertices: vertex index out of range [0, {v})")

    @property
    def n_vertices(self) -> int:
        return len(self.vertex_xy)

    @property
    def n_edges(self) -> int:
        return len(self.edge_contact)

    def to_networkx(self):
        """A `networkx.MultiGraph`: nodes carry ``xy, area, boundary``; edges carry ``contact``."""
        import networkx as nx

        g = nx.MultiGraph()
        for v in range(self.n_vertices):
            g.add_node(v, xy=tuple(self.vertex_xy[v]), area=float(self.vertex_area[v]),
                       boundary=bool(self.vertex_boundary[v]), outside=v == OUTSIDE)
        for e, (a, b) in enumerate(self.edge_vertices):
            g.add_edge(int(a), int(b), key=e, contact=int(self.edge_contact[e]))
        return g
