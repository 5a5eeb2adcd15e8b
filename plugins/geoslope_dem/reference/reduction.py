"""DEM reference methods: strength reduction and gravity increase.

Each trial restarts the DEM from the given settled state (positions, velocities,
shear forces, bonds) with the strengths or the load changed by a factor F:

- ``strength``: NBS, SBS and the friction coefficients (particles, walls, the bonds'
  friction and the rolling friction) divided by F;
- ``gravity``: gravity multiplied by F.

Criterion for "slid": after `steps` steps the unbalanced-force ratio has not come
below `tolerance` (the slope keeps moving), or the mean displacement of the
particles above the toe level exceeds `slide_displacement` (m). With `stop_when_slid`
a trial ends as soon as that displacement is passed (checked every 200 steps): a sliding
mass does not come back, so the verdict is the full run's, at a fraction of its steps.
The search brackets F upward from `start` in `step`s, then bisects to `precision`.

Every trial keeps its displacement field and the bonds it broke, so that the
failure surface can be read off the first trial that slid
(`geoslope_dem.reference.failure_surface`); the slid trial of smallest F also keeps its running
model, so that `extend` runs it on instead of from the start.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

import geoslope
from geoslope_dem.engine.model import DemModel, Physics


@dataclass(frozen=True)
class Reduction:
    """One trial's settings: mode "strength" or "gravity", steps, criterion thresholds,
    whether a trial ends once it has slid."""

    mode: str
    physics: Physics
    steps: int = 20_000
    slide_displacement: float = 0.1
    tolerance: float = 1e-4
    toe_level: float = -np.inf
    stop_when_slid: bool = False


@dataclass(frozen=True)
class Trial:
    """Outcome of one trial.

    factor : trial factor F. slid : the criterion above says it slid.
    mean_displacement : mean displacement of the particles above the toe level (m).
    displacement : (N, 2) final minus initial centre of each particle (m).
    broken : (M,) bool over the state's contacts: bonded at the start, not at the end.
    steps : DEM steps it ran. model, x0 : its model as it ended and the initial centres
    (N, 2) m, if kept (`extend`).
    """

    factor: float
    slid: bool
    mean_displacement: float
    displacement: np.ndarray
    broken: np.ndarray
    steps: int = 0
    model: DemModel | None = field(default=None, repr=False, compare=False)
    x0: np.ndarray | None = field(default=None, repr=False, compare=False)


def broken_bonds(state: geoslope.ParticleState, model: DemModel) -> np.ndarray:
    """(M,) bool: the state's bonded contacts whose pair no longer holds a bond in `model`."""
    n = state.n_particles
    held = model.pi[model.bonded].astype(np.int64) * n + model.pj[model.bonded]
    return state.bonded & ~np.isin(state.i.astype(np.int64) * n + state.j, held)


def trial(state: geoslope.ParticleState, red: Reduction, factor: float,
          keep: bool = False) -> Trial:
    """Run one trial at `factor` from `state`; `keep`: the Trial keeps its model."""
    model = DemModel.from_state(state, red.physics)
    if red.mode == "strength":
        model.reduce_strength(factor)
    elif red.mode == "gravity":
        model.set_gravity(state.gravity * factor)
    else:
        raise ValueError(f"mode: expected 'strength' or 'gravity', got {red.mode!r}")
    return _run(state, red, factor, model, model.x.copy(), red.steps, keep)


def extend(state: geoslope.ParticleState, red: Reduction, done: Trial, steps: int) -> Trial:
    """Trial `done` run on to `steps` steps in all without stopping once slid: its kept model
    runs on (the steps of a run from the start are the same, so is the result), else it
    is rerun from `state`."""
    red = replace(red, steps=steps, stop_when_slid=False)
    if done.model is None:
        return trial(state, red, done.factor)
    return _run(state, red, done.factor, done.model, done.x0, steps - done.steps, False,
                done.steps)


def _run(state: geoslope.ParticleState, red: Reduction, factor: float, model: DemModel,
         x0: np.ndarray, steps: int, keep: bool, before: int = 0) -> Trial:
    """Cycle `model` (started from `x0`, `before` steps ago) up to `steps` more steps."""
    body = x0[:, 1] > red.toe_level

    def mean_displacement(m: DemModel) -> float:
        return float(np.linalg.norm(m.x[body] - x0[body], axis=1).mean()) if body.any() else 0.0

    def has_slid(m: DemModel) -> bool:
        return red.stop_when_slid and mean_displacement(m) > red.slide_displacement

    ratio, ran = model.cycle_to_equilibrium(red.tolerance, steps, until=has_slid,
                                            desc=f"DEM {red.mode} F={factor:.3f}")
    mean_disp = mean_displacement(model)
    slid = bool(ratio >= red.tolerance or mean_disp > red.slide_displacement)
    kept = {"model": model, "x0": x0} if keep and slid else {}
    return Trial(factor, slid, mean_disp, model.x - x0, broken_bonds(state, model),
                 before + ran, **kept)


def reduction_factor(state: geoslope.ParticleState, red: Reduction, start: float = 1.0,
                     step: float = 0.25, max_factor: float = 4.0, precision: float = 0.01
                     ) -> tuple[float, list[Trial]]:
    """Bracket and bisect the factor at which the slope slides.

    Returns
    -------
    fs : midpoint of the final bracket (width <= `precision`); NaN if it stands up to
        `max_factor`, or if it slides already at the smallest F > 0 tried below `start`.
    trials : every trial, in order; the slid one of smallest F keeps its model.
    """
    trials: list[Trial] = []

    def run(f: float) -> bool:
        new = trial(state, red, f, keep=True)
        if new.slid:  # only the slid trial of smallest F keeps its model
            trials[:] = [replace(t, model=None, x0=None) if t.model is not None else t
                         for t in trials]
        trials.append(new)
        return new.slid

    if run(start):
        hi, lo = start, start - step
        while lo > 0 and run(lo):
            hi, lo = lo, lo - step
        if lo <= 0:
            return float("nan"), trials
    else:
        lo, hi = start, start + step
        while hi <= max_factor and not run(hi):
            lo, hi = hi, hi + step
        if hi > max_factor:
            return float("nan"), trials
    while hi - lo > precision:
        mid = 0.5 * (lo + hi)
        if run(mid):
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi), trials
