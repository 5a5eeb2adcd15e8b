"""The field catalogue: every named quantity a plugin can read or write (Landlab style).

A plugin declares ``reads`` and ``writes`` as tuples of names from `FIELDS`. Each field
lives at one *location* (`LOCATIONS`): an object of the data model that one role, or the
core, produces. A field is *required* when every producer of its location fills it (the
data model's constructor insists on it); an *optional* field keeps the data model's
default (zeros, empty) unless its producer fills it, and then the producer must declare it
in ``writes``. The checks built on the catalogue:

- at registration, and in `geoslope.testing.check_plugin`: every name is in the
  catalogue, a plugin writes only at its role's location (`geoslope.Plugin.writes_at`)
  (`declaration_problems`);
- before a study runs (`geoslope.study.checks.preflight`): every field a stage reads is provided
  by the core, or by a plugin of an earlier stage that writes it (`unmet_reads`);
- while it runs: an output that carries an optional field its plugin did not declare is
  refused (`undeclared_writes`). The test is cheap: an attribute's length or ``np.any``.

docs/plugin-authoring.md lists the catalogue.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["FieldInfo", "FIELDS", "LOCATIONS", "CORE_LOCATIONS", "EDGE_STATE_FIELDS",
           "declaration_problems",
           "unmet_reads", "undeclared_writes", "provided"]


@dataclass(frozen=True)
class FieldInfo:
    """One field: where it lives, its units, dtype, shape and meaning.

    ``name`` is the attribute path on the object of its location (``walls.force`` is
    ``state.walls.force``). ``shape`` uses N particles, M contacts, V vertices, E graph
    edges, K edges of one sequence, S sequences, W walls.
    """

    name: str
    location: str
    units: str
    dtype: str
    shape: str
    doc: str
    optional: bool = False


LOCATIONS: dict[str, str] = {
    "scene": "the study's `scene` section (`geoslope.Scene`), made by the core",
    "state": "the packing (`geoslope.ParticleState`), made by the particle source",
    "graph": "the void graph (`geoslope.VoidGraph`), made by the graph builder",
    "surfaces": "the trial surfaces (`geoslope.SlipSurface` list), made by the surface "
                "generator",
    "sequence": "one trial surface's edge sequence (`geoslope.EdgeSequence`), made by the "
                "core's path search",
    "weights": "the weights of one sequence (`geoslope.EdgeWeights`), made by the weight "
               "model",
    "reduction": "the flat per-edge arrays the strength-reduction engine hands a failure "
                 "criterion at one trial factor",
}
"""Location -> what it is and who makes it."""

CORE_LOCATIONS = ("scene", "sequence", "reduction")
"""Locations the core fills: their fields need no plugin."""


def _f(name: str, location: str, units: str, dtype: str, shape: str, doc: str,
       optional: bool = False) -> tuple[str, FieldInfo]:
    return name, FieldInfo(name, location, units, dtype, shape, doc, optional)


FIELDS: dict[str, FieldInfo] = dict([
    _f("ground", "scene", "m", "float64", "(P, 2)", "ground surface polyline, x increasing"),
    _f("layers", "scene", "m, N/m³, Pa, deg", "Layer", "(L,)",
       "soil layers top to bottom: upper boundary and material (γ, c, φ, E, ν)"),
    _f("water_table", "scene", "m", "float64", "(P, 2) or None", "phreatic line"),
    _f("tension_crack_depth", "scene", "m", "float64", "()", "depth of the tension crack"),
    _f("tension_crack_water", "scene", "-", "float64", "()",
       "fraction of the tension crack's depth filled with water, 0-1"),
    _f("xy", "state", "m", "float64", "(N, 2)", "particle centres"),
    _f("radius", "state", "m", "float64", "(N,)", "particle radii, > 0"),
    _f("mass", "state", "kg", "float64", "(N,)", "particle masses per thickness"),
    _f("i", "state", "-", "int64", "(M,)", "first particle of each contact, i < j"),
    _f("j", "state", "-", "int64", "(M,)", "second particle of each contact"),
    _f("point", "state", "m", "float64", "(M, 2)", "contact points"),
    _f("normal", "state", "-", "float64", "(M, 2)", "unit contact normals from i to j"),
    _f("gravity", "state", "m/s²", "float64", "(2,)", "gravitational acceleration"),
    _f("velocity", "state", "m/s", "float64", "(N, 2)", "particle velocities", True),
    _f("fixed", "state", "-", "bool", "(N,)", "particles held in place", True),
    _f("fn", "state", "N", "float64", "(M,)",
       "normal contact force on j from i, > 0 in compression", True),
    _f("fs", "state", "N", "float64", "(M,)", "shear contact force on j along "
       "t = (-n_y, n_x)", True),
    _f("bonded", "state", "-", "bool", "(M,)", "a contact bond is intact", True),
    _f("nbs", "state", "N", "float64", "(M,)", "normal (tensile) bond strength", True),
    _f("sbs", "state", "N", "float64", "(M,)", "shear bond strength", True),
    _f("walls.segments", "state", "m", "float64", "(W, 2, 2)", "wall end points", True),
    _f("walls.force", "state", "N", "float64", "(W, 2)",
       "force the particles exert on each wall", True),
    _f("vertex_xy", "graph", "m", "float64", "(V, 2)",
       "void-cell centroids; row 0, the outside, is NaN"),
    _f("vertex_area", "graph", "m²", "float64", "(V,)", "void-cell polygon areas"),
    _f("vertex_boundary", "graph", "-", "bool", "(V,)", "the cell borders the outside"),
    _f("edge_contact", "graph", "-", "int64", "(E,)", "the contact each dual edge crosses"),
    _f("edge_vertices", "graph", "-", "int64", "(E, 2)",
       "the faces left and right of each contact i -> j"),
    _f("contact_edge", "graph", "-", "int64", "(M,)", "dual edge of each contact, -1 if none"),
    _f("face_ptr", "graph", "-", "int64", "(V+1,)", "CSR pointer of face_particles", True),
    _f("face_particles", "graph", "-", "int64", "(P,)",
       "the particles around each face, in traversal order", True),
    _f("dropped_contacts", "graph", "-", "int64", "(D,)",
       "contacts left out because their segments crossed", True),
    _f("surfaces", "surfaces", "m", "SlipSurface", "(S,)", "the trial slip surfaces"),
    _f("vertices", "sequence", "-", "int64", "(K+1,)", "void-graph vertices along the path"),
    _f("edges", "sequence", "-", "int64", "(K,)", "dual edges crossed, crest side first"),
    _f("contacts", "sequence", "-", "int64", "(K,)", "the state's contact of each edge"),
    _f("mass_particle", "sequence", "-", "int64", "(K,)",
       "the particle of each crossed contact on the sliding-mass side"),
    _f("in_mass", "sequence", "-", "bool", "(N,)", "particles of the sliding mass"),
    _f("crossings", "sequence", "m", "float64", "(2, 2) or None",
       "the surface's ground crossings, crest side first"),
    _f("e1", "weights", "N·m (circle), N (polyline)", "float64", "(K,)",
       "sliding moment E1, > 0 when the contact holds the mass back"),
    _f("e2_pre", "weights", "as e1", "float64", "(K,)",
       "anti-sliding moment while the bond is intact, >= 0"),
    _f("e2_post", "weights", "as e1", "float64", "(K,)",
       "anti-sliding moment once broken that the softening law scales, >= 0"),
    _f("e3", "weights", "-", "bool", "(K,)", "broken from the start (unbonded contact)"),
    _f("tension", "weights", "-", "bool", "(K,)", "the contact is in tension (fn < 0)", True),
    _f("e2_fixed", "weights", "as e1", "float64", "(K,)",
       "anti-sliding moment once broken that softening leaves alone, >= 0", True),
    _f("broken", "reduction", "-", "bool", "(E,)", "E3 of every edge at this trial factor"),
    _f("load", "reduction", "as e1", "float64", "(E,)", "plain load after the cascade"),
    _f("capacity", "reduction", "as e1", "float64", "(E,)",
       "E2pre/F intact, (e2_fixed + ratio·E2post)/F broken"),
    _f("ptr", "reduction", "-", "int64", "(S+1,)", "each sequence's slice of the flat arrays"),
])
"""Field name -> `FieldInfo`, grouped by location."""

EDGE_STATE_FIELDS: dict[str, str] = {
    n: "contact" if f.shape.startswith("(M") else "particle" for n, f in FIELDS.items()
    if f.location == "state" and f.shape.startswith(("(M", "(N"))}
"""The packing's fields a failure criterion can read, one value per edge: per contact (at
the edge's contact) or per particle (at the edge's sliding-mass particle)."""


def declaration_problems(cls: type) -> list[str]:
    """What is wrong with a plugin class's ``reads`` / ``writes`` against the catalogue.

    Each name must be a catalogue field; ``writes`` may only name fields at the role's
    location (``cls.writes_at``); a plugin that reads packing fields must set
    ``needs_state = True`` if its role has that switch. Returns one sentence a problem.
    """
    problems = []
    for attr in ("reads", "writes"):
        names = getattr(cls, attr, ())
        if not isinstance(names, tuple) or not all(isinstance(n, str) for n in names):
            problems.append(f"{attr} must be a tuple of field names (geoslope.FIELDS), got "
                            f"{names!r}")
            continue
        unknown = [n for n in names if n not in FIELDS]
        if unknown:
            problems.append(f"{attr} names unknown field(s) {', '.join(map(repr, unknown))}; "
                            "the fields are those of geoslope.FIELDS")
    writes = getattr(cls, "writes", ())
    wrong = [n for n in writes if n in FIELDS and FIELDS[n].location != cls.writes_at]
    if wrong:
        where = f"{cls.writes_at!r} fields" if cls.writes_at else "no fields"
        problems.append(f"writes {', '.join(map(repr, wrong))}, but a {cls.role} plugin "
                        f"writes {where}")
    reads_state = [n for n in getattr(cls, "reads", ())
                   if n in FIELDS and FIELDS[n].location == "state"]
    not_per_edge = [n for n in reads_state if n not in EDGE_STATE_FIELDS]
    if getattr(cls, "role", "") == "criterion" and not_per_edge:
        problems.append(f"reads packing field(s) {', '.join(map(repr, not_per_edge))}, but a "
                        "criterion gets packing fields per edge: only those per contact (M) or "
                        "per particle (N)")
    if reads_state and getattr(cls, "needs_state", True) is False:
        problems.append(f"reads packing field(s) {', '.join(map(repr, reads_state))} but "
                        "sets needs_state = False")
    return problems


def provided(location: str, writer: Any | None) -> set[str]:
    """The fields at `location` a study has when `writer` (a plugin or None) makes it."""
    if location in CORE_LOCATIONS:
        return {n for n, f in FIELDS.items() if f.location == location}
    if writer is None:
        return set()
    return {n for n, f in FIELDS.items() if f.location == location and not f.optional} | set(
        writer.writes)


def unmet_reads(plugin: Any, available: Iterable[str]) -> list[str]:
    """The fields `plugin` reads that are not in `available`, in declaration order."""
    have = set(available)
    return [n for n in plugin.reads if n not in have]


def _carries(obj: Any, name: str) -> bool:
    value = obj
    for part in name.split("."):
        value = getattr(value, part, None)
    if value is None:
        return False
    arr = np.asarray(value)
    return bool(arr.size) and bool(np.any(arr))


def undeclared_writes(plugin: Any, obj: Any) -> list[str]:
    """Optional fields at the plugin's location that `obj` carries but `plugin` does not
    declare in ``writes``. A field counts as carried when it is non-empty and not all zero."""
    return [n for n, f in FIELDS.items()
            if f.location == plugin.writes_at and f.optional and n not in plugin.writes
            and _carries(obj, n)]
