"""LIGGGHTS frames -> `geoslope.ParticleState` in geoslope's 2D conventions.

Plane: a 3D LIGGGHTS coordinate triple (x, y, z) maps to geoslope's (u, v) by
the `plane` name: ``"xy"`` -> (x, y), ``"xz"`` -> (x, z), ``"yz"`` -> (y, z);
the remaining coordinate is out of plane and must be (nearly) constant.

Contacts (geoslope/model/state.py): for the pair (i, j), i < j by index in the
id-sorted atom table, ``normal`` is the unit vector from i to j, ``fn`` the
normal force on j, positive in compression (repulsion: the force on j points
along +normal), ``fs`` the force on j along ``t = (-n_y, n_x)``. LIGGGHTS'
pair/gran/local force is the force on ``id1``; the force on ``id2`` is its
negative.

Walls: LIGGGHTS primitive walls do not appear in the pair dump. The force a
particle receives from walls is reconstructed as
``F_wall = F_total - m g - sum(contact forces on it)`` with ``F_total`` the
atom dump's ``fx fy fz`` (which include gravity); it is assigned to the wall
segment the particle touches, and the wall's reaction is minus the sum.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import geoslope

from .dump import DumpFrame
from .script import pair_layout

__all__ = ["PLANES", "AtomTable", "ContactTable", "atoms_from_frame", "contacts_from_frame",
           "wall_reactions", "touching_walls", "box_walls"]

PLANES: dict[str, tuple[int, int, int]] = {"xy": (0, 1, 2), "xz": (0, 2, 1), "yz": (1, 2, 0)}
"""Plane name -> (LIGGGHTS axis of geoslope u, of v, out-of-plane axis)."""

_AXES = "xyz"


@dataclass
class AtomTable:
    """Atoms of one frame sorted by id, already in plane coordinates.

    ids (N,) int64 ascending; xy (N, 2) m; radius (N,) m; mass (N,) kg or None;
    velocity (N, 2) m/s (zero if the dump has none); force (N, 2) N, the total
    force including gravity, or None.
    """

    ids: np.ndarray
    xy: np.ndarray
    radius: np.ndarray
    mass: np.ndarray | None
    velocity: np.ndarray
    force: np.ndarray | None


@dataclass
class ContactTable:
    """Contacts in geoslope conventions (see the module docstring); i < j."""

    i: np.ndarray
    j: np.ndarray
    point: np.ndarray
    normal: np.ndarray
    fn: np.ndarray
    fs: np.ndarray
    duplicates: int


def _vector(frame: DumpFrame, prefix: str, plane: tuple[int, int, int],
            suffix: str = "") -> np.ndarray | None:
    """(n, 2) in-plane components of a per-atom vector (``vx vy vz``...), None if absent."""
    names = [f"{prefix}{_AXES[a]}{suffix}" for a in plane[:2]]
    if not all(n in frame.columns for n in names):
        return None
    return np.stack([frame.column(n) for n in names], axis=1)


def atoms_from_frame(frame: DumpFrame, plane: str, tolerance: float) -> AtomTable:
    """Check and sort the atoms of a ``dump custom`` frame, project them onto `plane`.

    Parameters
    ----------
    frame : an "atoms" frame with at least ``id x y z radius`` columns.
    plane : "xy", "xz" or "yz".
    tolerance : largest accepted spread (max - min) of the out-of-plane coordinate (m).

    Raises
    ------
    ValueError
        Missing column (naming the header line), duplicate or non-integer ids,
        non-positive radius, out-of-plane spread above `tolerance`.
    """
    axes = PLANES[plane]
    for name in ("id", "x", "y", "z", "radius"):
        frame.column(name)
    ids_f = frame.column("id")
    ids = ids_f.astype(np.int64)
    if np.any(ids != ids_f):
        row = int(np.flatnonzero(ids != ids_f)[0])
        raise ValueError(f"{frame.path}: line {frame.line_of(row)}: expected an integer atom id, "
                         f"got {ids_f[row]}")
    order = np.argsort(ids, kind="stable")
    sorted_ids = ids[order]
    dup = np.flatnonzero(np.diff(sorted_ids) == 0)
    if dup.size:
        rows = order[dup[0]:dup[0] + 2]
        raise ValueError(f"{frame.path}: lines {frame.line_of(rows[0])} and "
                         f"{frame.line_of(rows[1])}: atom id {sorted_ids[dup[0]]} appears twice")
    data = frame.data[order]
    pos = data[:, [frame.columns.index(a) for a in _AXES]]
    radius = data[:, frame.columns.index("radius")]
    if np.any(radius <= 0):
        row = int(order[np.flatnonzero(radius <= 0)[0]])
        raise ValueError(f"{frame.path}: line {frame.line_of(row)}: expected radius > 0, "
                         f"got {frame.data[row, frame.columns.index('radius')]}")
    w = pos[:, axes[2]]
    spread = float(np.ptp(w)) if len(w) else 0.0
    if spread > tolerance:
        raise ValueError(
            f"{frame.path}: not a quasi-2D packing in the {plane} plane: the {_AXES[axes[2]]} "
            f"coordinates spread over {spread:.6g} m (from {w.min():.6g} to {w.max():.6g}), "
            f"more than tolerance = {tolerance:.6g} m; choose another plane or raise tolerance")

    def vec(prefix: str, suffix: str = "") -> np.ndarray | None:
        v = _vector(frame, prefix, axes, suffix)
        return None if v is None else v[order]

    velocity = vec("v")
    return AtomTable(
        ids=sorted_ids, xy=np.ascontiguousarray(pos[:, list(axes[:2])]), radius=radius,
        mass=data[:, frame.columns.index("mass")] if "mass" in frame.columns else None,
        velocity=np.zeros((len(ids), 2)) if velocity is None else velocity,
        force=vec("f"))


def _index_of(atoms: AtomTable, ids_f: np.ndarray, frame: DumpFrame, atoms_path) -> np.ndarray:
    ids = ids_f.astype(np.int64)
    pos = np.searchsorted(atoms.ids, ids)
    pos = np.minimum(pos, max(len(atoms.ids) - 1, 0))
    bad = (ids != ids_f) | (len(atoms.ids) == 0) | (atoms.ids[pos] != ids)
    if np.any(bad):
        row = int(np.flatnonzero(bad)[0])
        raise ValueError(f"{frame.path}: line {frame.line_of(row)}: atom id {ids_f[row]:g} is not "
                         f"in the atom dump {atoms_path} (time step {frame.timestep})")
    return pos


def contacts_from_frame(frame: DumpFrame, atoms: AtomTable, keywords: tuple[str, ...],
                        plane: str, history_width: int = 3,
                        atoms_path: object = "") -> ContactTable:
    """Contacts of a ``dump local`` frame of ``compute pair/gran/local``, in geoslope conventions.

    Parameters
    ----------
    frame : an "entries" frame.
    atoms : the atom table of the same time step (from `atoms_from_frame`).
    keywords : the compute's keywords; must include ``id`` and ``force`` or both
        ``force_normal`` and ``force_tangential``.
    plane : "xy", "xz" or "yz".
    history_width : number of ``history`` columns.
    atoms_path : the atom file, for error messages.

    Returns
    -------
    ContactTable
        One contact per pair (entries listed twice, e.g. by two MPI ranks, are
        counted in ``duplicates`` and kept once). Contact points come from
        ``contactPoint`` if written, else the middle of the overlap on the centre line
        (overlap from ``delta`` if written: %g positions are too coarse for it).
        Along a periodic in-plane box direction the normal uses the nearest image.
    """
    layout = pair_layout(tuple(keywords), history_width)
    ncol = max((s.stop for s in layout.values()), default=0)
    if ncol != len(frame.columns):
        raise ValueError(
            f"{frame.path}: line {frame.first_line - 1}: the pair/gran/local keywords "
            f"{' '.join(layout)} give {ncol} columns, the header has {len(frame.columns)}; "
            "set pair_keywords (and history_width) to the keywords of your compute")
    if "id" not in layout:
        raise ValueError(f"{frame.path}: pair_keywords must include 'id' to tell which atoms "
                         "touch")
    if "force" not in layout and not {"force_normal", "force_tangential"} <= set(layout):
        raise ValueError(f"{frame.path}: pair_keywords must include 'force' (or both "
                         "'force_normal' and 'force_tangential')")
    axes = PLANES[plane]
    d = frame.data
    cid = d[:, layout["id"]]
    a = _index_of(atoms, cid[:, 0], frame, atoms_path)
    b = _index_of(atoms, cid[:, 1], frame, atoms_path)
    if np.any(a == b):
        row = int(np.flatnonzero(a == b)[0])
        raise ValueError(f"{frame.path}: line {frame.line_of(row)}: a contact of atom "
                         f"{cid[row, 0]:g} with itself")
    if "force" in layout:
        f3 = d[:, layout["force"]]
    else:
        f3 = d[:, layout["force_normal"]] + d[:, layout["force_tangential"]]
    f_on_a = f3[:, list(axes[:2])]
    i, j = np.minimum(a, b), np.maximum(a, b)
    key = i * max(len(atoms.ids), 1) + j
    _, first = np.unique(key, return_index=True)
    first.sort()
    duplicates = len(key) - len(first)
    i, j, a, f_on_a, rows = i[first], j[first], a[first], f_on_a[first], first
    f_on_j = np.where((a == j)[:, None], f_on_a, -f_on_a)
    dvec = atoms.xy[j] - atoms.xy[i]
    for k, axis in enumerate(axes[:2]):
        if frame.periodic[axis]:
            length = frame.box[axis, 1] - frame.box[axis, 0]
            dvec[:, k] -= length * np.round(dvec[:, k] / length)
    dist = np.linalg.norm(dvec, axis=1)
    if np.any(dist == 0):
        row = int(rows[np.flatnonzero(dist == 0)[0]])
        raise ValueError(f"{frame.path}: line {frame.line_of(row)}: atoms {cid[row, 0]:g} and "
                         f"{cid[row, 1]:g} sit at the same position")
    normal = dvec / dist[:, None]
    t = np.stack([-normal[:, 1], normal[:, 0]], axis=1)
    if "contactPoint" in layout:
        point = d[rows][:, layout["contactPoint"]][:, list(axes[:2])]
    else:
        delta = (d[rows, layout["delta"].start] if "delta" in layout
                 else atoms.radius[i] + atoms.radius[j] - dist)
        point = atoms.xy[i] + normal * (atoms.radius[i] - 0.5 * delta)[:, None]
    return ContactTable(i=i, j=j, point=np.ascontiguousarray(point), normal=normal,
                        fn=np.einsum("kd,kd->k", f_on_j, normal),
                        fs=np.einsum("kd,kd->k", f_on_j, t), duplicates=duplicates)


def box_walls(box: np.ndarray, plane: str) -> geoslope.Walls:
    """Base, left and right walls along the in-plane box bounds (the top left open)."""
    (u0, u1), (v0, v1) = box[list(PLANES[plane][:2])]
    segments = [[[u0, v0], [u1, v0]], [[u0, v0], [u0, v1]], [[u1, v0], [u1, v1]]]
    return geoslope.Walls(segments=np.array(segments, float), force=np.zeros((3, 2)),
                          names=["base", "left", "right"])


def touching_walls(xy: np.ndarray, radius: np.ndarray, walls: geoslope.Walls,
                   gap: float = 1e-3) -> np.ndarray:
    """(N,) int: the nearest wall each disk touches (distance <= r (1 + gap)), -1 for none."""
    if len(walls.segments) == 0:
        return np.full(len(xy), -1, np.int64)
    dist = walls.distance(xy)
    nearest = np.argmin(dist, axis=1)
    touch = dist[np.arange(len(xy)), nearest] <= radius * (1.0 + gap)
    return np.where(touch, nearest, -1).astype(np.int64)


def wall_reactions(state: geoslope.ParticleState, total_force: np.ndarray,
                   walls: geoslope.Walls) -> geoslope.Walls:
    """Walls with their reactions reconstructed from the per-atom force balance.

    Parameters
    ----------
    state : the packing with its contacts (geoslope conventions).
    total_force : (N, 2) total force on each particle (N), gravity included
        (LIGGGHTS' ``fx fy``).
    walls : the wall segments.

    Returns
    -------
    Walls
        Same segments; ``force[w]`` = the force the particles exert on wall w,
        ``-sum(F_total - m g - sum contact forces)`` over the particles touching it.
    """
    from_walls = total_force - state.weight - state.contact_force_sum()
    owner = touching_walls(state.xy, state.radius, walls)
    force = np.zeros((len(walls.segments), 2))
    hit = owner >= 0
    np.add.at(force, owner[hit], -from_walls[hit])
    return geoslope.Walls(segments=walls.segments, force=force, names=list(walls.names))
