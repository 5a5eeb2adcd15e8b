"""DEM reference methods: strength reduction and gravity increase.

Each trial restarts the DEM from the given settled state (positions, velocities,
shear forces, bonds) with the strengths or the load changed by a factor F:

- ``strength``, reduce ``micro``: NBS, SBS and the material's friction coefficients
  (particles, the bonds' friction and the rolling friction) divided by F; the walls keep
  their friction (they are the domain's boundary, not its material);
- ``strength``, reduce ``macro``: the micro parameters a strength map gives the packing
  c / F, atan(tan φ / F) and the same E with (`geoslope_dem.lab.strength_map`): NBS, SBS
  times its bond scale, the material's friction coefficients times its friction scale, the
  stiffnesses times its stiffness scale;
- ``gravity``: gravity multiplied by F;
- ``tilt``: gravity rotated by δ towards the downslope side (its magnitude kept), so that
  the face stands at β + δ with tan(β + δ) = F tan β (the tilt test: a cohesionless
  slope's F is then tan φ_operative / tan β, its own φ read on the slope).

A trial records its series every `RECORD_EVERY` steps and is judged by `criterion`
(`geoslope_dem.reference.criteria`: displacement, ratio, energy, or displacement-or-ratio,
the mean displacement above the toe level exceeding `slide_displacement` (m) or the
unbalanced-force ratio not below `tolerance` after `steps` steps); every criterion's
verdict is kept. It stops early once the ratio is below `tolerance`. With
`stop_when_slid` a trial ends as soon as that displacement is passed (checked every
200 steps): a sliding mass does not come back, so the verdict is the full run's, at a
fraction of its steps. The search brackets F upward from `start` in `step`s, then
bisects to `precision`.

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
from geoslope_dem.lab.strength_map import StrengthMap
from geoslope_dem.reference.criteria import RECORD_EVERY, verdicts


@dataclass(frozen=True)
class Reduction:
    """One trial's settings: mode "strength", "gravity" or "tilt", steps, criterion and its
    thresholds, whether a trial ends once it has slid; `strength_map`: reduce the macro
    strength by it (None: divide the micro strengths by F); `face_angle` β (deg) and
    `downslope` (+1 or -1, the x sign of the way the face looks): the tilt's."""

    mode: str
    physics: Physics
    steps: int = 20_000
    slide_displacement: float = 0.1
    tolerance: float = 1e-4
    toe_level: float = -np.inf
    stop_when_slid: bool = False
    criterion: str = "displacement-or-ratio"
    strength_map: StrengthMap | None = field(default=None, repr=False)
    face_angle: float = 0.0
    downslope: float = -1.0


@dataclass(frozen=True)
class Trial:
    """Outcome of one trial.

    factor : trial factor F. slid : the reduction's criterion says it slid.
    mean_displacement : mean displacement of the particles above the toe level (m).
    displacement : (N, 2) final minus initial centre of each particle (m).
    broken : (M,) bool over the state's contacts: bonded at the start, not at the end.
    steps : DEM steps it ran. series : (K, 4) its records (step, mean displacement m,
    ratio, kinetic energy J). verdict : each criterion's (`criteria.CRITERIA`).
    scales : (bond, friction, stiffness) multipliers of the state's micro parameters it
    ran (gravity: ones). model, x0 : its model as it ended and the initial centres
    (N, 2) m, if kept (`extend`).
    """

    factor: float
    slid: bool
    mean_displacement: float
    displacement: np.ndarray
    broken: np.ndarray
    steps: int = 0
    series: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)), repr=False)
    verdict: dict = field(default_factory=dict)
    scales: tuple[float, float, float] = (1.0, 1.0, 1.0)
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
    scales = (1.0, 1.0, 1.0)
    if red.mode == "strength" and red.strength_map is None:
        model.reduce_strength(factor)
        scales = (1.0 / factor, 1.0 / factor, 1.0)
    elif red.mode == "strength":
        scales = red.strength_map.scales(factor)
        model.scale_strength(*scales)
    elif red.mode == "gravity":
        model.set_gravity(state.gravity * factor)
    elif red.mode == "tilt":
        model.set_gravity(tilted(state.gravity, red.face_angle, red.downslope, factor))
    else:
        raise ValueError(f"mode: expected 'strength', 'gravity' or 'tilt', got {red.mode!r}")
    done = _run(state, red, factor, model, model.x.copy(), red.steps, keep)
    return replace(done, scales=scales)


def trial_steps(mass: float, physics: Physics, height: float, gravity: float,
                transit_times: float) -> int:
    """DEM steps of `transit_times` transit times √(H / g) / dt of a slope of height H =
    `height` (m) under `gravity` g (m/s²), dt the time step of `physics` with smallest
    particle mass `mass` (kg) (`DemModel`'s: dt_safety √(m_min / k_max)); rounded up to a
    multiple of `RECORD_EVERY`. dt ∝ r̄ at one H, so a finer packing runs more steps: the
    same physical time, not the same count (docs/validation.md, "Known cases")."""
    from geoslope_dem.engine.integrate import critical_dt

    dt = physics.dt_safety * critical_dt(np.array([mass]), physics.vector(1.0, np.zeros(2)))
    n = transit_times * np.sqrt(height / gravity) / dt
    return int(np.ceil(n / RECORD_EVERY)) * RECORD_EVERY


def tilted(gravity: np.ndarray, beta: float, downslope: float, factor: float) -> np.ndarray:
    """(2,) `gravity` (m/s²) rotated by δ = atan(F tan β) − β (β deg, 0 < β < 90) towards
    the x sign `downslope`, magnitude kept."""
    if not 0.0 < beta < 90.0:
        raise ValueError(f"tilt: expected a face angle 0 < β < 90°, got {beta}")
    b = np.radians(beta)
    delta = np.arctan(factor * np.tan(b)) - b
    g = float(np.hypot(*gravity))
    return np.array([downslope * g * np.sin(delta), -g * np.cos(delta)])


def extend(state: geoslope.ParticleState, red: Reduction, done: Trial, steps: int) -> Trial:
    """Trial `done` run on to `steps` steps in all without stopping once slid: its kept model
    runs on (the steps of a run from the start are the same, so is the result), else it
    is rerun from `state`."""
    red = replace(red, steps=steps, stop_when_slid=False)
    if done.model is None:
        return trial(state, red, done.factor)
    on = _run(state, red, done.factor, done.model, done.x0, steps - done.steps, False,
              done.steps)
    return replace(on, series=np.concatenate([done.series, on.series]), scales=done.scales)


def _run(state: geoslope.ParticleState, red: Reduction, factor: float, model: DemModel,
         x0: np.ndarray, steps: int, keep: bool, before: int = 0) -> Trial:
    """Cycle `model` (started from `x0`, `before` steps ago) up to `steps` more steps."""
    body = x0[:, 1] > red.toe_level

    def mean_displacement(m: DemModel) -> float:
        return float(np.linalg.norm(m.x[body] - x0[body], axis=1).mean()) if body.any() else 0.0

    rows: list[tuple[float, float, float, float]] = []

    def record(m: DemModel) -> bool:
        """Add a row to the series; True (stop) once slid and `stop_when_slid`."""
        ratio, energy, _, _ = m.diagnostics()
        rows.append((m.steps, mean_displacement(m), ratio, energy))
        return red.stop_when_slid and rows[-1][1] > red.slide_displacement

    record(model)  # the restart, before any step
    _, ran = model.cycle_to_equilibrium(red.tolerance, steps, until=record, chunk=RECORD_EVERY,
                                        desc=f"DEM {red.mode} F={factor:.3f}")
    series = np.array(rows, float)
    verdict = verdicts(series, red.slide_displacement, red.tolerance)
    slid = verdict[red.criterion]
    kept = {"model": model, "x0": x0} if keep and slid else {}
    return Trial(factor, slid, float(series[-1, 1]), model.x - x0, broken_bonds(state, model),
                 before + ran, series, verdict, **kept)


def reduction_factor(state: geoslope.ParticleState, red: Reduction, start: float = 1.0,
                     step: float = 0.25, max_factor: float = 4.0, precision: float = 0.01,
                     lowest: float = 0.0) -> tuple[float, list[Trial]]:
    """Bracket and bisect the factor at which the slope slides, trying F in
    [`lowest`, `max_factor`] (and > 0).

    Returns
    -------
    fs : midpoint of the final bracket (width <= `precision`); NaN if it stands up to
        `max_factor`, or if it slides already at the smallest F tried below `start`.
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
        while lo > 0 and lo >= lowest and run(lo):
            hi, lo = lo, lo - step
        if lo <= 0 or lo < lowest:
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
