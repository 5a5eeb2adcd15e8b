"""geoslope plugins of the Numba DEM: the `numba-dem` particle source and the DEM
reference methods `dem-strength-reduction` and `dem-gravity-increase` (their parameters:
`geoslope_dem.params`).

Importing this module compiles nothing and imports no numba: the kernels are
imported when a plugin first runs.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

import geoslope
from geoslope_dem.params import DemParams, ReductionParams

if TYPE_CHECKING:
    from pathlib import Path


class NumbaDem(geoslope.ParticleSource):
    name = "numba-dem"
    description = "Numba 2D bonded-disk DEM: radius expansion, settle, bond, remove ground walls"
    Params = DemParams
    writes = ("xy", "radius", "mass", "i", "j", "point", "normal", "gravity", "velocity",
              "fixed", "fn", "fs", "bonded", "nbs", "sbs", "walls.segments", "walls.force")

    def load(self, scene: geoslope.Scene, seed: int) -> geoslope.ParticleState:
        from geoslope_dem.engine.model import dem_threads
        from geoslope_dem.slope import build_slope

        self.check(scene)
        with dem_threads(self.params.threads):
            if not self.params.calibrate:
                state = build_slope(scene, seed, self.params.run(scene))
            else:
                from geoslope_dem.calibrated_slope import calibrated_slope
                from geoslope_dem.lab.calibration_table import GIVEN

                state = calibrated_slope(scene, seed, self.params.run(scene),
                                         self.params.calibration,
                                         frozenset(GIVEN) & self.params.model_fields_set)
            return state if self.params.stress_state == "at-rest" else self._limit(state, scene)

    def _limit(self, state: geoslope.ParticleState, scene: geoslope.Scene
               ) -> geoslope.ParticleState:
        """`state` relaxed at `limit_factor`, or at the DEM strength reduction's last
        stable trial (`geoslope_dem.reference.limit_state`)."""
        from geoslope_dem.reference.limit_state import limit_state, relaxed_state

        params = ReductionParams()
        red = params.reduction("strength", state, scene)
        if self.params.limit_factor is None:
            return limit_state(state, red, params)
        return relaxed_state(state, red, self.params.limit_factor)

    def check(self, scene: geoslope.Scene) -> None:
        """`layers` names layers of the scene (with `calibrate`, only layers of c = 0);
        `grading.fine_region` covers some of its soil."""
        names = [lay.name for lay in scene.layers]
        if len(set(names)) != len(names) and self.params.layers:
            raise ValueError(f"layers: the scene's layer names repeat ({', '.join(names)}); "
                             "give the layers distinct names")
        unknown = [k for k in self.params.layers if k not in names]
        if unknown:
            raise ValueError(f"layers.{unknown[0]}: no such layer in the scene; its layers: "
                             f"{', '.join(names)}")
        if self.params.calibrate:
            for lay in scene.layers:
                given = self.params.layers.get(lay.name)
                keys = [] if given is None or not lay.material.cohesion > 0.0 else [
                    k for k, v in given.model_dump().items() if v is not None]
                if keys:
                    raise ValueError(
                        f"layers.{lay.name}.{keys[0]}: calibrate: true calibrates layer "
                        f"{lay.name!r} (c = {lay.material.cohesion:g} Pa > 0) and finds its "
                        "micro parameters itself; give layers only for layers of c = 0")
        g = self.params.grading
        if g is not None:
            field = g.field(self.params.rmin + self.params.rmax)
            if not field.fine_area(scene.polygon(), self.params.rmax) > 0.0:
                raise ValueError("grading.fine_region: the polygon covers none of the scene's "
                                 "soil; expected the region where the critical surfaces run")

    def figures(self, state: geoslope.ParticleState, outdir: Path, dpi: int) -> list[Path]:
        """``calibration.png`` if the state carries a calibration (docs/calibration.md)."""
        if "calibration" not in state.extras:
            return []
        from geoslope_dem.lab.calibration_figure import calibration_figure

        return [calibration_figure(state.extras["calibration"], outdir, dpi)]


def _not_modelled(scene: geoslope.Scene) -> str | None:
    """What of `scene` the DEM packing does not model (None: nothing)."""
    missing = [what for what, present in (
        ("a water table (the packing is dry)", scene.water_table is not None),
        ("a tension crack (the packing is whole)",
         scene.tension_crack_depth > 0 and not scene.tension_crack_water > 0),
        ("a water-filled tension crack (the packing is whole and dry)",
         scene.tension_crack_water > 0)) if present]
    return " and ".join(missing) or None


class _DemReference(geoslope.ReferenceMethod):
    """Common part of the DEM reference methods: one FS for the slope, none per surface.

    ``flags`` is 1 for every given surface (bit 0: "not evaluated per surface"); the
    DEM's own FS is ``fs_min``, NaN if the slope does not slide up to ``max_factor``, or if
    the scene has a water table or a tension crack, which the dry, whole packing does not
    model (the notes say "not modelled").
    ``critical`` is the slip surface the packing forms at the slid trial of smallest F,
    run on `surface_steps` longer (a polyline, `geoslope_dem.reference.failure_surface`;
    docs/validation.md "Where the DEM itself fails"); None if nothing slid.

    ``arrays``: every trial's ``factor``, ``slid`` (by ``criterion``), ``displacement``
    (mean above the toe, m), ``slid_<criterion>`` for every criterion, ``scales`` (T, 3)
    bond, friction and stiffness multipliers it ran, ``micro`` (T, 4) what they made
    of the largest NBS (N), μp, μ_r and kn (N/m), and its records ``series`` (S, 4:
    step, mean displacement m, ratio, kinetic energy J) with ``series_trial`` (S,);
    ``trial_steps`` the steps a trial may run (`steps` or `transit_times`); reduce
    macro: the strength map's ``map_<field>`` (`geoslope_dem.reference.run.map_arrays`);
    of the run the surface comes from: ``surface_factor`` (F),
    ``particle_displacement`` (N, 2) m, ``moved`` (N,) bool (the sliding mass),
    ``broken`` (M,) bool (bonds it broke, over the state's contacts), ``band_points``
    (K, 2) m (contacts joining mass and bed), ``circle_fit`` (cx, cy, r) m.
    """

    Params = ReductionParams
    needs_state = True
    reads = ("xy", "radius", "mass", "i", "j", "point", "normal", "gravity", "fn", "fs",
             "bonded", "nbs", "sbs", "walls.segments", "ground", "water_table",
             "tension_crack_depth", "tension_crack_water")
    mode: str = ""

    def evaluate(self, scene, surfaces, state, seed) -> geoslope.ReferenceResult:
        if state is None:
            raise ValueError(f"{self.name}: needs a particle state (needs_state = True)")
        dry = _not_modelled(scene)
        if dry is not None:  # a dry, uncracked packing would answer another question
            n = len(surfaces)
            return geoslope.ReferenceResult(fs=np.full(n, np.nan), flags=np.ones(n, np.int64),
                                            fs_min=float("nan"),
                                            notes=f"{self.name}: not modelled: {dry}")
        from geoslope_dem.reference.run import run_reference

        return run_reference(self.name, self.mode, self.params, scene, state, len(surfaces))


class DemStrengthReduction(_DemReference):
    name = "dem-strength-reduction"
    description = ("DEM strength reduction: the packing's c, tan φ divided by F (a strength map), "
                   "or its NBS, SBS and friction, until it slides")
    mode = "strength"


class DemGravityIncrease(_DemReference):
    name = "dem-gravity-increase"
    description = "DEM gravity increase: gravity multiplied by F until the slope slides"
    mode = "gravity"


@geoslope.hookimpl
def register_particle_sources():
    return [NumbaDem]


@geoslope.hookimpl
def register_reference_methods():
    return [DemStrengthReduction, DemGravityIncrease]
