"""A packing of disks with its contacts and walls: the output of every particle source.

Units are SI throughout (m, N, kg, s), 2D, per `thickness` metres out of plane.

Sign conventions
----------------
For contact k between particles ``i[k] < j[k]``:

- ``normal[k]`` is the unit vector from the centre of i to the centre of j;
- ``fn[k]`` is the normal force exerted on j by i, **positive in compression**
  (the force on j is ``fn * normal + fs * t``: compression pushes j away from i);
- ``fs[k]`` is the shear force on j along the tangent ``t = (-n_y, n_x)``;
- ``nbs, sbs`` are the contact-bond strengths in tension and shear (N);
  ``bonded`` says whether a bond is present now.

So the total force that i exerts on j is ``F_ij = fn * n + fs * t``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from geoslope.model.hdf5 import write_dataset

__all__ = ["ExtraGroup", "ParticleState", "Walls", "contact_force_vectors",
           "distance_to_segments", "particles_touching_walls", "write_state", "read_state",
           "STATE_LAYOUT"]


def distance_to_segments(points: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """(K, W) distance (m) from points (K, 2) to line segments (W, 2, 2)."""
    p0 = segments[:, 0]
    e = segments[:, 1] - p0
    ee = np.maximum(np.einsum("wd,wd->w", e, e), 1e-300)
    rel = points[:, None, :] - p0[None]
    t = np.clip(np.einsum("kwd,wd->kw", rel, e) / ee, 0.0, 1.0)
    return np.linalg.norm(rel - t[..., None] * e[None], axis=2)


def _as(name: str, a: Any, dtype: Any, shape: tuple) -> np.ndarray:
    arr = np.ascontiguousarray(a, dtype=dtype)
    if arr.ndim != len(shape):
        raise ValueError(f"{name}: expected {len(shape)}-d array of shape {shape}, got {arr.shape}")
    for got, want in zip(arr.shape, shape, strict=True):
        if want is not None and got != want:
            raise ValueError(f"{name}: expected shape {shape}, got {arr.shape}")
    return arr


@dataclass
class Walls:
    """Rigid walls as line segments.

    Attributes
    ----------
    segments : (W, 2, 2) float
        End points ``segments[w] = [[x0, y0], [x1, y1]]`` (m).
    force : (W, 2) float
        Total force the particles exert on each wall (N); the base wall of a
        settled pile carries ``-sum(weight)`` in y, i.e. ``force[:, 1] < 0``.
    names : list of str
        One label per wall (``"base"``, ``"left"``, ...).
    """

    segments: np.ndarray = field(default_factory=lambda: np.zeros((0, 2, 2)))
    force: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    names: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.segments = _as("walls.segments", self.segments, np.float64, (None, 2, 2))
        w = len(self.segments)
        self.force = _as("walls.force", self.force, np.float64, (w, 2))
        if not self.names:
            self.names = [f"wall{k}" for k in range(w)]
        if len(self.names) != w:
            raise ValueError(f"walls.names: expected {w} names, got {len(self.names)}")

    def distance(self, points: np.ndarray) -> np.ndarray:
        """(K, W) distance (m) from each of the points (K, 2) to each wall segment."""
        return distance_to_segments(np.atleast_2d(points), self.segments)


def particles_touching_walls(state: ParticleState, gap: float = 0.0) -> np.ndarray:
    """(N,) bool: the particle's disk comes within `gap` (m) of a wall segment.

    Geometric test against ``state.walls.segments``: distance from the centre to
    the segment <= radius + gap.
    """
    if len(state.walls.segments) == 0:
        return np.zeros(state.n_particles, bool)
    return (state.walls.distance(state.xy) <= state.radius[:, None] + gap).any(axis=1)


RESERVED_GROUPS = ("state", "contacts", "walls", "graph", "surfaces", "sequences", "map",
                   "variants", "references", "timings")
"""Group names of the results file itself, refused as `ParticleState.extras` names."""


@dataclass
class ExtraGroup:
    """Arrays and attributes a particle source adds to the results (e.g. its calibration),
    written under ``/<name>`` of the results file and of ``state.h5``.

    attrs : JSON-able scalars, strings or lists. arrays : name -> numpy array.
    units : array name -> unit string (optional, stored as the dataset's ``units``).
    """

    attrs: dict = field(default_factory=dict)
    arrays: dict = field(default_factory=dict)
    units: dict = field(default_factory=dict)


@dataclass
class ParticleState:
    """Disks, contacts and walls of a 2D packing.

    Attributes
    ----------
    xy : (N, 2) float
        Centres (m).
    radius : (N,) float
        Radii (m), > 0.
    mass : (N,) float
        Masses per `thickness` (kg).
    velocity : (N, 2) float
        Velocities (m/s).
    fixed : (N,) bool
        Particles held in place (none by default).
    i, j : (M,) int64
        Contact pairs, ``i < j``.
    point : (M, 2) float
        Contact points (m).
    normal : (M, 2) float
        Unit normals from i to j.
    fn : (M,) float
        Normal force on j from i (N), positive in compression.
    fs : (M,) float
        Shear force on j along ``t = (-n_y, n_x)`` (N).
    bonded : (M,) bool
        A contact bond is intact.
    nbs, sbs : (M,) float
        Normal and shear bond strengths as forces (N).
    gravity : (2,) float
        Gravitational acceleration (m/s²), e.g. ``(0, -9.81)``.
    thickness : float
        Out-of-plane thickness the masses and forces refer to (m).
    walls : Walls
        Wall segments and their reactions.
    provenance : dict
        Free-form, JSON-able: source plugin, seed, bond-strength rule, ...
    extras : dict[str, ExtraGroup]
        Named groups the source adds to the results file (``/<name>``); see
        docs/results-format.md. Names must not be those of the file's own groups.
    """

    xy: np.ndarray
    radius: np.ndarray
    mass: np.ndarray
    velocity: np.ndarray | None = None
    fixed: np.ndarray | None = None
    i: np.ndarray | None = None
    j: np.ndarray | None = None
    point: np.ndarray | None = None
    normal: np.ndarray | None = None
    fn: np.ndarray | None = None
    fs: np.ndarray | None = None
    bonded: np.ndarray | None = None
    nbs: np.ndarray | None = None
    sbs: np.ndarray | None = None
    gravity: np.ndarray = field(default_factory=lambda: np.array([0.0, -9.81]))
    thickness: float = 1.0
    walls: Walls = field(default_factory=Walls)
    provenance: dict = field(default_factory=dict)
    extras: dict = field(default_factory=dict)

    CONTACT_FIELDS = ("i", "j", "point", "normal", "fn", "fs", "bonded", "nbs", "sbs")

    def __post_init__(self) -> None:
        self.xy = _as("xy", self.xy, np.float64, (None, 2))
        n = len(self.xy)
        self.radius = _as("radius", self.radius, np.float64, (n,))
        self.mass = _as("mass", self.mass, np.float64, (n,))
        if n and not np.all(self.radius > 0):
            raise ValueError("radius: every radius must be > 0")
        self.velocity = _as(
            "velocity", np.zeros((n, 2)) if self.velocity is None else self.velocity,
            np.float64, (n, 2))
        self.fixed = _as(
            "fixed", np.zeros(n, bool) if self.fixed is None else self.fixed, bool, (n,))
        m = 0 if self.i is None else len(np.asarray(self.i))
        defaults = {
            "i": np.zeros(0, np.int64), "j": np.zeros(0, np.int64),
            "point": np.zeros((m, 2)), "normal": np.zeros((m, 2)),
            "fn": np.zeros(m), "fs": np.zeros(m), "bonded": np.zeros(m, bool),
            "nbs": np.zeros(m), "sbs": np.zeros(m),
        }
        specs = {
            "i": (np.int64, (m,)), "j": (np.int64, (m,)),
            "point": (np.float64, (m, 2)), "normal": (np.float64, (m, 2)),
            "fn": (np.float64, (m,)), "fs": (np.float64, (m,)), "bonded": (bool, (m,)),
            "nbs": (np.float64, (m,)), "sbs": (np.float64, (m,)),
        }
        for name, (dtype, shape) in specs.items():
            value = getattr(self, name)
            setattr(self, name, _as(name, defaults[name] if value is None else value,
                                    dtype, shape))
        if m:
            if not np.all(self.i < self.j):
                raise ValueError("i, j: every contact must have i < j")
            if self.j.max() >= n or self.i.min() < 0:
                raise ValueError(f"i, j: particle index out of range [0, {n})")
        self.gravity = _as("gravity", self.gravity, np.float64, (2,))
        self.thickness = float(self.thickness)
        if not isinstance(self.walls, Walls):
            raise TypeError("walls: expected a geoslope.Walls")
        for name, group in self.extras.items():
            if name in RESERVED_GROUPS or not name.isidentifier():
                raise ValueError(f"extras: group name {name!r} is reserved or not an "
                                 f"identifier (reserved: {', '.join(RESERVED_GROUPS)})")
            if not isinstance(group, ExtraGroup):
                raise TypeError(f"extras[{name!r}]: expected a geoslope.ExtraGroup")

    @property
    def n_particles(self) -> int:
        return len(self.xy)

    @property
    def n_contacts(self) -> int:
        return len(self.i)

    @property
    def weight(self) -> np.ndarray:
        """Gravity force on each particle, (N, 2) in N."""
        return self.mass[:, None] * self.gravity[None, :]

    def contact_force_sum(self) -> np.ndarray:
        """Net contact force on each particle, (N, 2) in N (walls and gravity excluded)."""
        f = contact_force_vectors(self)
        total = np.zeros((self.n_particles, 2))
        np.add.at(total, self.j, f)
        np.add.at(total, self.i, -f)
        return total

    def subset_contacts(self, keep: np.ndarray) -> ParticleState:
        """A copy holding only the contacts selected by the boolean or index array `keep`."""
        kw = {f.name: getattr(self, f.name) for f in fields(self)}
        for name in self.CONTACT_FIELDS:
            kw[name] = getattr(self, name)[keep]
        return ParticleState(**kw)

    def save(self, path: str | Path, group: str = "/") -> None:
        """Write to HDF5 (see docs/results-format.md: groups ``state``, ``contacts``, ``walls``)."""
        with h5py.File(path, "a") as h5:
            write_state(h5.require_group(group), self)

    @classmethod
    def load(cls, path: str | Path, group: str = "/") -> ParticleState:
        """Read a state written by :meth:`save` or found in a results file; ValueError
        naming the file when it is not one or is damaged."""
        try:
            with h5py.File(path, "r") as h5:
                if group not in h5:
                    raise ValueError(f"{path}: no group {group!r}")
                return read_state(h5[group])
        except OSError as exc:
            raise ValueError(f"{path}: damaged or not an HDF5 file, HDF5 cannot read it "
                             f"({exc})") from None


def contact_force_vectors(state: ParticleState) -> np.ndarray:
    """Force that particle ``i[k]`` exerts on ``j[k]``, (M, 2) in N (``fn n + fs t``)."""
    n = state.normal
    t = np.stack([-n[:, 1], n[:, 0]], axis=1)
    return state.fn[:, None] * n + state.fs[:, None] * t


def write_state(g: h5py.Group, s: ParticleState) -> None:
    """Groups ``state``, ``contacts``, ``walls`` under g."""
    st = g.require_group("state")
    write_dataset(st, "xy", s.xy, "m")
    write_dataset(st, "radius", s.radius, "m")
    write_dataset(st, "mass", s.mass, "kg")
    write_dataset(st, "velocity", s.velocity, "m/s")
    write_dataset(st, "fixed", s.fixed)
    st.attrs["gravity"] = s.gravity
    st.attrs["thickness"] = s.thickness
    st.attrs["provenance"] = json.dumps(s.provenance, default=str)
    c = g.require_group("contacts")
    units = {"point": "m", "fn": "N", "fs": "N", "nbs": "N", "sbs": "N"}
    for name in ParticleState.CONTACT_FIELDS:
        write_dataset(c, name, getattr(s, name), units.get(name))
    w = g.require_group("walls")
    write_dataset(w, "segments", s.walls.segments, "m")
    write_dataset(w, "force", s.walls.force, "N")
    w.attrs["names"] = json.dumps(s.walls.names)
    st.attrs["extras"] = json.dumps(sorted(s.extras))
    for name, extra in s.extras.items():
        e = g.require_group(name)
        for key, value in extra.attrs.items():
            e.attrs[key] = value if isinstance(value, (int, float, str, bool)) \
                else json.dumps(value, default=str)
        for key, arr in extra.arrays.items():
            write_dataset(e, key, arr, extra.units.get(key))


def _read_extra(g: h5py.Group) -> ExtraGroup:
    return ExtraGroup(attrs=dict(g.attrs.items()),
                      arrays={k: v[()] for k, v in g.items() if isinstance(v, h5py.Dataset)},
                      units={k: v.attrs["units"] for k, v in g.items()
                             if isinstance(v, h5py.Dataset) and "units" in v.attrs})


STATE_LAYOUT = {"state": ("xy", "radius", "mass"), "contacts": ParticleState.CONTACT_FIELDS,
                "walls": ("segments", "force")}
"""The datasets every state (and results) file has, by group (velocity, fixed optional)."""


def _check_layout(g: h5py.Group) -> None:
    """ValueError naming the file and the first dataset or attribute of `STATE_LAYOUT` that
    `g` lacks."""
    what = ("a geoslope state file has " + "; ".join(f"{grp}/{', '.join(names)}"
                                                      for grp, names in STATE_LAYOUT.items())
            + ": see docs/results-format.md")
    where = g.file.filename
    for grp, names in STATE_LAYOUT.items():
        for name in names:
            if not isinstance(g.get(f"{grp}/{name}"), h5py.Dataset):
                raise ValueError(f"{where}: no dataset '{grp}/{name}' ({what})")
    for grp, key in (("state", "gravity"), ("state", "thickness"), ("walls", "names")):
        if key not in g[grp].attrs:
            raise ValueError(f"{where}: no attribute {key!r} of '{grp}' ({what})")


def read_state(g: h5py.Group) -> ParticleState:
    """The packing under `g`; ValueError naming the file if its layout is not a state's or
    its arrays do not fit together."""
    _check_layout(g)
    st, c, w = g["state"], g["contacts"], g["walls"]
    try:
        return ParticleState(
            xy=st["xy"][()], radius=st["radius"][()], mass=st["mass"][()],
            velocity=st["velocity"][()] if "velocity" in st else None,
            fixed=st["fixed"][()] if "fixed" in st else None,
            **{name: c[name][()] for name in ParticleState.CONTACT_FIELDS},
            gravity=st.attrs["gravity"], thickness=float(st.attrs["thickness"]),
            walls=Walls(w["segments"][()], w["force"][()], json.loads(w.attrs["names"])),
            provenance=json.loads(st.attrs.get("provenance", "{}")),
            extras={name: _read_extra(g[name])
                    for name in json.loads(st.attrs.get("extras", "[]"))},
        )
    except (ValueError, KeyError, TypeError) as exc:
        raise ValueError(f"{g.file.filename}: not a valid state: {exc}") from None
