"""`state-file` particle source: a `ParticleState` saved to HDF5 (by `ParticleState.save`
or inside a results file), so analyses run from fixtures without a DEM run."""

from __future__ import annotations

import h5py
from pydantic import Field

import geoslope


class StateFileParams(geoslope.PluginParams):
    path: geoslope.InputFile = Field(description="HDF5 file holding the state")
    group: str = Field("/", description="group inside the file (a results file's is '/')")


class StateFile(geoslope.ParticleSource):
    name = "state-file"
    description = "Load a saved ParticleState from an HDF5 file"
    Params = StateFileParams
    writes = ("xy", "radius", "mass", "i", "j", "point", "normal", "gravity", "velocity",
              "fixed", "fn", "fs", "bonded", "nbs", "sbs", "walls.segments", "walls.force")
    """Whatever the saved state holds."""

    def _read(self) -> geoslope.ParticleState:
        """The state under `group`; ValueError naming the file: not HDF5, no state, or
        arrays that do not fit together (lengths, radii, contact indices)."""
        path, group = self.params.path, self.params.group
        try:
            with h5py.File(path, "r") as h5:
                if group not in h5 or "state" not in h5[group]:
                    raise ValueError(f"{path}: no 'state' group under {group!r}")
        except OSError as exc:
            raise ValueError(f"{path}: not a readable HDF5 file ({exc})") from None
        try:
            return geoslope.ParticleState.load(path, group)
        except (ValueError, KeyError) as exc:
            raise ValueError(f"{path}: not a valid state: {exc}") from None

    def check(self, scene: geoslope.Scene) -> None:
        """The file holds a valid state under `group`, a packing of `scene`
        (`Scene.packing_problems`)."""
        state = self._read()
        problems = scene.packing_problems(state.xy, state.radius)
        if problems:
            raise ValueError(f"{self.params.path}: " + "; ".join(problems))

    def load(self, scene: geoslope.Scene, seed: int) -> geoslope.ParticleState:
        path = self.params.path
        self.check(scene)
        state = self._read()
        state.provenance = {**state.provenance, "loaded_from": str(path)}
        return state


@geoslope.hookimpl
def register_particle_sources():
    return [StateFile]
