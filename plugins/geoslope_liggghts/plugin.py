"""`liggghts` particle source: a packing computed by LIGGGHTS, read from its text dumps.

Reads one frame of a ``dump custom`` atom file and the frame of the same time
step of a ``dump local`` file written from ``compute pair/gran/local``, turns
them into a `geoslope.ParticleState` (docs/liggghts.md): quasi-2D projection,
geoslope's contact conventions, contact bonds assigned at import (LIGGGHTS-PUBLIC
has no bonded-particle model), wall segments with reactions reconstructed from
the per-atom force balance.
"""

from __future__ import annotations

import logging
import re
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

import geoslope

from .convert import (
    PLANES,
    AtomTable,
    ContactTable,
    atoms_from_frame,
    box_walls,
    contacts_from_frame,
    wall_reactions,
)
from .dump import DumpFrame, MissingTimestep, read_dump_frame
from .script import ScriptInfo, find_script, read_script

log = logging.getLogger("geoslope")

__all__ = ["LiggghtsParams", "WallSpec", "Liggghts", "register_particle_sources"]

_COMPUTE_COLUMN = re.compile(r"^c_([^\[\]]+)(\[\d+\])?$")


class WallSpec(geoslope.PluginParams):
    name: str = Field(description="label, e.g. 'base'")
    segment: tuple[tuple[float, float], tuple[float, float]] = Field(
        description="end points [[u0, v0], [u1, v1]] in plane coordinates (m)")


class LiggghtsParams(geoslope.PluginParams):
    atoms: geoslope.InputFile = Field(description="dump custom file: id x y z radius "
                                      "[mass fx fy fz vx vy vz ...]")
    pairs: geoslope.InputFile = Field(description="dump local file of compute pair/gran/local")
    timestep: int | None = Field(None, ge=0, description="time step to read; default: the "
                                 "atom file's last frame (the pair file must have it too)")
    plane: Literal["xy", "xz", "yz"] = Field("xy", description="LIGGGHTS axes mapped to "
                                             "geoslope's x and y")
    tolerance: float | None = Field(None, gt=0, description="largest out-of-plane spread of the "
                                    "centres (m); default 0.1 x the smallest radius")
    pair_keywords: list[str] | None = Field(
        None, description="keywords of the compute pair/gran/local (any order); default: read "
        "from `script` or from log.liggghts / the one in.* file next to the pair file")
    history_width: int = Field(3, ge=0, description="columns of the 'history' keyword")
    script: geoslope.InputFile | None = Field(
        None, description="LIGGGHTS input script or log.liggghts (units, gravity, keywords)")
    gravity: tuple[float, float] | None = Field(
        None, description="gravity in the plane (m/s^2); default from the script's fix "
        "gravity, else (0, -9.81)")
    density: float | None = Field(None, gt=0, description="particle density (kg/m^3) for the "
                                  "masses if the atom file has no mass column: "
                                  "rho*pi*r^2*thickness")
    thickness: float = Field(1.0, gt=0, description="out-of-plane thickness the masses and "
                             "forces refer to (m); 1 for a LIGGGHTS 'dimension 2' run")
    bonds: Literal["cohesion", "given", "none"] = Field(
        "cohesion", description="contact bonds at every contact: strength from the scene's "
        "cohesion (docs/method.md §1), given nbs/sbs, or none")
    nbs: float | None = Field(None, ge=0, description="normal bond strength (N), bonds: given")
    sbs: float | None = Field(None, ge=0, description="shear bond strength (N), bonds: given")
    walls: Literal["box", "none"] | list[WallSpec] = Field(
        "box", description="'box': base, left and right walls on the box bounds; or a list "
        "of {name, segment}; 'none'")

    @model_validator(mode="after")
    def _bond_values(self) -> LiggghtsParams:
        given = self.nbs is not None or self.sbs is not None
        if self.bonds == "given" and (self.nbs is None or self.sbs is None):
            raise ValueError("bonds: 'given' needs both nbs and sbs (N)")
        if self.bonds != "given" and given:
            raise ValueError(f"nbs/sbs are only used with bonds: given (bonds is {self.bonds!r})")
        return self


def _compute_id(columns: tuple[str, ...], path) -> str:
    ids = {m.group(1) for c in columns if (m := _COMPUTE_COLUMN.match(c))}
    if len(ids) != 1 or not all(_COMPUTE_COLUMN.match(c) for c in columns):
        raise ValueError(f"{path}: expected the ENTRIES columns of one compute (c_ID[1] "
                         f"c_ID[2] ...), got {' '.join(columns)}")
    return ids.pop()


class Liggghts(geoslope.ParticleSource):
    name = "liggghts"
    description = "Import a LIGGGHTS packing from dump custom + dump local (pair/gran/local)"
    Params = LiggghtsParams
    writes = ("xy", "radius", "mass", "i", "j", "point", "normal", "gravity", "velocity",
              "fn", "fs", "bonded", "nbs", "sbs", "walls.segments", "walls.force")
    """Centres projected onto `plane`; mass from the dump, or density·πr²·thickness; bond
    strengths by the `bonds` rule (in provenance); wall forces reconstructed from fx fy
    minus weight and contacts."""

    def _script(self) -> ScriptInfo:
        p = self.params
        path = p.script if p.script is not None else find_script(p.pairs.parent)
        return read_script(path) if path is not None else ScriptInfo()

    def _keywords(self, columns: tuple[str, ...], info: ScriptInfo) -> tuple[tuple[str, ...], str]:
        p = self.params
        if p.pair_keywords is not None:
            return tuple(p.pair_keywords), "pair_keywords"
        cid = _compute_id(columns, p.pairs)
        if cid in info.pair_computes:
            return info.pair_computes[cid], f"compute {cid} in {info.path}"
        where = f"{info.path} has no 'compute {cid} ... pair/gran/local'" if info.path else (
            f"no log.liggghts or single in.* file next to {p.pairs}")
        raise ValueError(f"{p.pairs}: cannot tell what the {len(columns)} columns of compute "
                         f"{cid} are ({where}); set pair_keywords to the keywords of the compute "
                         "(e.g. [id, force, contactArea, delta, contactPoint]) or script")

    def _gravity(self, info: ScriptInfo) -> tuple[np.ndarray, str]:
        if self.params.gravity is not None:
            return np.array(self.params.gravity, float), "gravity"
        if info.gravity is not None:
            return info.gravity[list(PLANES[self.params.plane][:2])], f"fix gravity in {info.path}"
        return np.array([0.0, -9.81]), "default"

    def _frames(self) -> tuple[ScriptInfo, DumpFrame, DumpFrame]:
        """The script's settings and the atom and pair frames of one time step."""
        p = self.params
        info = self._script()
        if info.units is not None and info.units != "si":
            raise ValueError(f"{info.path}: 'units {info.units}': the importer expects 'units si'")
        atoms_frame = read_dump_frame(p.atoms, "atoms", p.timestep)
        try:
            pairs_frame = read_dump_frame(p.pairs, "entries", atoms_frame.timestep)
        except MissingTimestep as exc:
            raise ValueError(f"mismatched time steps: {p.atoms}: line {atoms_frame.start_line}: "
                             f"frame at time step {atoms_frame.timestep}, but {exc}") from None
        return info, atoms_frame, pairs_frame

    def _tables(self) -> tuple[ScriptInfo, DumpFrame, AtomTable, ContactTable, tuple, str]:
        """The script's settings, the atom frame, its atoms and contacts in geoslope's
        conventions, and the pair keywords and where they came from; ValueError naming the
        file and line of what is wrong (ids, radii, self-contacts, the 2-D spread)."""
        p = self.params
        info, atoms_frame, pairs_frame = self._frames()
        keywords, keywords_from = self._keywords(pairs_frame.columns, info)
        radius = atoms_frame.column("radius")
        tolerance = p.tolerance if p.tolerance is not None else (
            0.1 * float(radius.min()) if len(radius) else 0.0)
        atoms = atoms_from_frame(atoms_frame, p.plane, tolerance)
        contacts = contacts_from_frame(pairs_frame, atoms, keywords, p.plane, p.history_width,
                                       p.atoms)
        return info, atoms_frame, atoms, contacts, keywords, keywords_from

    def check(self, scene: geoslope.Scene) -> None:
        """Everything `load` reads, but the bonds and walls: the script, both frames, the
        atoms and contacts, and the packing against the scene (`Scene.packing_problems`)."""
        _, _, atoms, _, _, _ = self._tables()
        problems = scene.packing_problems(atoms.xy, atoms.radius)
        if problems:
            raise ValueError(f"{self.params.atoms}: " + "; ".join(problems))

    def load(self, scene: geoslope.Scene, seed: int) -> geoslope.ParticleState:
        """Read the dumps and build the packing (module docstring); ValueError on bad input."""
        p = self.params
        info, atoms_frame, atoms, contacts, keywords, keywords_from = self._tables()
        if atoms.mass is not None:
            mass = atoms.mass
        elif p.density is not None:
            mass = p.density * np.pi * atoms.radius ** 2 * p.thickness
        else:
            raise ValueError(f"{p.atoms}: no 'mass' column (line {atoms_frame.first_line - 1}); "
                             "add mass to the dump custom or set density")
        gravity, gravity_from = self._gravity(info)
        m = len(contacts.i)
        state = geoslope.ParticleState(
            xy=atoms.xy, radius=atoms.radius, mass=mass, velocity=atoms.velocity,
            i=contacts.i, j=contacts.j, point=contacts.point, normal=contacts.normal,
            fn=contacts.fn, fs=contacts.fs, bonded=np.zeros(m, bool), gravity=gravity,
            thickness=p.thickness)
        bond_info = self._bonds(state, scene, seed)
        walls, wall_info = self._walls(state, atoms.force, atoms_frame.box)
        state.walls = walls
        n_touch = np.zeros(state.n_particles, np.int64)
        np.add.at(n_touch, state.i, 1)
        np.add.at(n_touch, state.j, 1)
        state.provenance = {
            "source": self.name, "atoms": str(p.atoms), "pairs": str(p.pairs),
            "timestep": int(atoms_frame.timestep), "plane": p.plane, "units": info.units or
            "si (assumed)", "dimension": info.dimension, "pair_keywords": list(keywords),
            "pair_keywords_from": keywords_from, "gravity_from": gravity_from,
            "duplicate_pair_entries": int(contacts.duplicates),
            "rattlers": int(np.sum(n_touch == 0)), "seed": int(seed), **bond_info, **wall_info,
            "liggghts_warnings": info.warnings,
        }
        for warning in info.warnings:
            log.warning("%s: LIGGGHTS warned: %s", info.path,
                        warning if len(warning) < 240 else warning[:240] + " ...")
        return state

    def _bonds(self, state: geoslope.ParticleState, scene: geoslope.Scene, seed: int) -> dict:
        """Set bonded/nbs/sbs on every contact by the `bonds` rule; return provenance entries."""
        p = self.params
        if p.bonds == "none" or state.n_contacts == 0:
            return {"bond_rule": p.bonds}
        if p.bonds == "given":
            nbs, sbs, extra = p.nbs, p.sbs, {}
        else:
            c = scene.material.cohesion
            nbs, ell = geoslope.cohesion_bond_strength(state, c, seed=seed)
            sbs = nbs
            extra = {"cohesion": c, "ell": ell}
        state.bonded[:] = True
        state.nbs[:] = nbs
        state.sbs[:] = sbs
        return {"bond_rule": p.bonds, "nbs": float(nbs), "sbs": float(sbs), **extra}

    def _walls(self, state: geoslope.ParticleState, total_force: np.ndarray | None,
               box: np.ndarray) -> tuple[geoslope.Walls, dict]:
        p = self.params
        if p.walls == "none":
            return geoslope.Walls(), {"walls": "none"}
        if p.walls == "box":
            walls = box_walls(box, p.plane)
        else:
            walls = geoslope.Walls(segments=np.array([w.segment for w in p.walls], float),
                                   force=np.zeros((len(p.walls), 2)),
                                   names=[w.name for w in p.walls])
        if total_force is None:
            return walls, {"walls": "segments only",
                           "wall_forces": "unknown: the atom dump has no fx fy fz columns"}
        return wall_reactions(state, total_force, walls), {
            "walls": "box" if p.walls == "box" else "given",
            "wall_forces": "reconstructed: -(F_total - m g - sum of contact forces) of the "
                           "particles touching each wall"}


@geoslope.hookimpl
def register_particle_sources():
    return [Liggghts]
