"""`DemModel`: the arrays of a running DEM and the Python driver around the kernels.

Python only loops over chunks of steps; every step runs inside `run_steps`. The model's
arrays (``x``, ``v``, ``pi`` ...) are in the order the particles were given (external
ids) and may be read and changed between chunks. The kernels run on copies in Morton
order of the particles' cells (`geoslope_dem.engine.contacts`), taken at the start of each
chunk and written back at its end; the order is renewed when the list is rebuilt from
Python and when particles have moved more than a cell since it was set.

Every step forks and joins the kernel threads twice (`geoslope_dem.engine.integrate`), so the
threading layer's fork-join cost decides whether a second thread pays: on a 5,000-disk pile
two threads ran 2.0 × one thread with OpenMP and 1.0 × with TBB (docs/performance.md). This
module therefore asks Numba to prefer OpenMP, unless the user chose a layer
(``NUMBA_THREADING_LAYER`` or ``NUMBA_THREADING_LAYER_PRIORITY``); it takes effect if no
parallel kernel has run yet in the process. GNU OpenMP does not survive a fork: worker
processes are spawned (`geoslope.study.workers.side_by_side`).
"""

from __future__ import annotations

import dataclasses
import os
import time
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass

import numba
import numpy as np

import geoslope
from geoslope_dem.engine.contacts import build_lists, carry_history, cell_order
from geoslope_dem.engine.forces import (
    BOND_MU,
    DAMP,
    DT,
    GX,
    GY,
    KN,
    KN_WALL,
    KS,
    KS_WALL,
    MU_WALL,
    N_PRM,
)
from geoslope_dem.engine.integrate import critical_dt, diagnostics, run_steps
from geoslope_dem.engine.threads import ThreadChoice

if not {"NUMBA_THREADING_LAYER", "NUMBA_THREADING_LAYER_PRIORITY"} & set(os.environ):
    numba.config.THREADING_LAYER_PRIORITY = ["omp", "tbb", "workqueue"]

# per-particle arrays the kernels read (and those of them they write back)
_IN = ("x", "v", "w", "rad", "mass", "inertia", "free", "mu", "mur", "fsw", "fwall", "f",
       "mom")
_OUT = ("x", "v", "w", "fsw", "fwall", "f", "mom")
# fewest particles per kernel thread: below it a parallel sweep costs more than it saves
GRAIN = 2000


_chosen: int | None = None  # threads set by `dem_threads`


@contextmanager
def dem_threads(threads: int | None):
    """Run the DEM kernels inside on `threads` threads (None: `auto_threads`)."""
    global _chosen
    old, _chosen = _chosen, threads
    try:
        yield
    finally:
        _chosen = old


def auto_threads() -> int:
    """The most threads the kernels may use now (`geoslope.thread_budget`: Numba's setting,
    or a side-by-side worker's share, which grows as the other workers finish); each model
    then takes that many or one, whichever it measures faster (`geoslope_dem.engine.threads`)."""
    return geoslope.thread_budget()


def rolling_moments(state: geoslope.ParticleState) -> np.ndarray:
    """(C,) each contact's rolling moment (N·m) in `state` (``extras["rolling"]``), zero
    without; ValueError if it is not one per contact."""
    if "rolling" not in state.extras:
        return np.zeros(state.n_contacts)
    mr = state.extras["rolling"].arrays["moment"]
    if mr.shape != (state.n_contacts,):
        raise ValueError(f"extras['rolling'].moment: expected one moment per contact "
                         f"({state.n_contacts}), got shape {mr.shape}")
    return mr


@dataclass(frozen=True)
class Physics:
    """Micro parameters. Stiffnesses are particle stiffnesses (N/m); contacts use them in series.

    `rolling_friction` μ_r (-): rolling resistance of particle pairs, moment capped at
    μ_r R̄ Fn (`geoslope_dem.engine.forces`); 0 (default) = none. `friction` and
    `rolling_friction` are every particle's at the start; a model may then give each
    particle its own (`DemModel.set_particle_friction`).
    """

    kn: float = 2e7
    ks: float = 0.4e7
    friction: float = 0.1
    wall_kn: float = 2e7
    wall_ks: float = 0.4e7
    wall_friction: float = 0.1
    damping: float = 0.7
    dt_safety: float = 0.3
    density: float = 2170.0
    bond_friction: float = 0.0
    rolling_friction: float = 0.0

    def vector(self, dt: float, gravity: np.ndarray) -> np.ndarray:
        prm = np.zeros(N_PRM)
        prm[[KN, KS, KN_WALL, KS_WALL, MU_WALL, DAMP, DT, GX, GY, BOND_MU]] = (
            self.kn, self.ks, self.wall_kn, self.wall_ks, self.wall_friction,
            self.damping, dt, gravity[0], gravity[1], self.bond_friction)
        return prm


class UnstableError(ValueError):
    """The time step is too large for the stiffness (NaN or runaway motion)."""


class DemModel:
    """A 2D disk DEM: particles, a Verlet pair list with history, segment walls.

    Parameters
    ----------
    xy : (N, 2) centres (m). radius : (N,) radii (m). physics : micro parameters.
    walls : (W, 2, 2) wall segments (m). wall_names : W labels.
    gravity : (2,) m/s². thickness : out-of-plane thickness (m); mass = ρ π r² thickness.
    skin : Verlet skin (m), default 0.2 × the smallest radius. threads : kernel threads
    (None: as set around the run by `dem_threads`, else up to `auto_threads`, as many as
    its chunks run fastest on, `geoslope_dem.engine.threads`), at most one per `GRAIN` particles;
    results do not depend on it.
    """

    def __init__(self, xy: np.ndarray, radius: np.ndarray, physics: Physics,
                 walls: np.ndarray, wall_names: list[str], gravity=(0.0, -9.81),
                 thickness: float = 1.0, skin: float | None = None,
                 threads: int | None = None) -> None:
        self.threads = threads
        self.x = np.ascontiguousarray(xy, np.float64).copy()
        n = len(self.x)
        self.rad = np.ascontiguousarray(radius, np.float64).copy()
        self.physics = physics
        self.thickness = float(thickness)
        self.v = np.zeros((n, 2))
        self.w = np.zeros(n)
        self.free = np.ones(n, bool)
        self.mu = np.full(n, physics.friction)
        self.mur = np.full(n, physics.rolling_friction)
        self.gravity = np.asarray(gravity, np.float64)
        self.skin = 0.2 * float(self.rad.min()) if skin is None else float(skin)
        self.set_mass(physics.density * np.pi * self.rad**2 * self.thickness)
        self.f = np.zeros((n, 2))
        self.mom = np.zeros(n)
        self.seg = np.zeros((0, 2, 2))
        self.wvel = np.zeros((0, 2))
        self.wall_names: list[str] = []
        self.set_walls(np.asarray(walls, np.float64).reshape(-1, 2, 2), wall_names)
        self.pi = np.zeros(0, np.int64)
        self.pj = np.zeros(0, np.int64)
        self.fs = np.zeros(0)
        self.mr = np.zeros(0)
        self.bonded = np.zeros(0, bool)
        self.nbs = np.zeros(0)
        self.sbs = np.zeros(0)
        self.rebuild()
        self.steps = 0
        self.rebuilds = 0  # Verlet list builds inside the kernels
        self.broken = 0
        self._threads = ThreadChoice()

    # -- setup ---------------------------------------------------------------------------
    def set_walls(self, seg: np.ndarray, names: list[str]) -> None:
        """Replace the walls; walls kept by name keep their shear history and velocity."""
        old = {nm: k for k, nm in enumerate(self.wall_names)}
        fsw = np.zeros((len(self.x), len(seg)))
        wvel = np.zeros((len(seg), 2))
        for k, nm in enumerate(names):
            if nm in old:
                fsw[:, k] = self.fsw[:, old[nm]]
                wvel[k] = self.wvel[old[nm]]
        self.seg = np.ascontiguousarray(seg, np.float64)
        self.wall_names = list(names)
        self.fsw = fsw
        self.wvel = wvel
        self.fwall = np.zeros((len(self.x), len(seg), 2))
        if hasattr(self, "_ext"):
            self.rebuild()

    def set_physics(self, physics: Physics) -> None:
        """Replace the micro parameters (stiffnesses, friction, damping, ...), every
        particle's friction and rolling friction included; the time step follows from the
        current masses, gravity is kept."""
        self.physics = physics
        self.set_particle_friction(physics.friction, physics.rolling_friction)
        self.set_mass(self.mass)

    def set_wall_velocity(self, velocity: dict[str, tuple[float, float]]) -> None:
        """Velocities (m/s) of the walls named in `velocity`; walls translate with them
        during `cycle` (the others keep theirs, zero unless set)."""
        for nm, vel in velocity.items():
            self.wvel[self.wall_names.index(nm)] = vel

    def set_mass(self, mass: np.ndarray) -> None:
        """Set masses (kg), disk moments of inertia and the time step from them."""
        self.mass = np.ascontiguousarray(mass, np.float64).copy()
        self.inertia = 0.5 * self.mass * self.rad**2
        self.dt = self.physics.dt_safety * critical_dt(self.mass,
                                                        self.physics.vector(1.0, self.gravity))
        self.prm = self.physics.vector(self.dt, self.gravity)

    def set_gravity(self, gravity) -> None:
        self.gravity = np.asarray(gravity, np.float64)
        self.prm[GX], self.prm[GY] = self.gravity

    def set_friction(self, friction: float | np.ndarray | None,
                     wall_friction: float | None = None) -> None:
        """Particle friction coefficient μp (one for all, or (N,) per particle; None: kept)
        and, if given, the walls' one."""
        if friction is not None:
            self.mu[:] = friction
        if wall_friction is not None:
            self.prm[MU_WALL] = wall_friction

    def set_particle_friction(self, friction: float | np.ndarray,
                              rolling_friction: float | np.ndarray) -> None:
        """Particle friction μp and rolling friction μ_r, one for all or (N,) per particle;
        a pair uses the smaller of its two particles' (`geoslope_dem.engine.forces`)."""
        self.mu = np.ascontiguousarray(np.broadcast_to(friction, len(self.x)), np.float64).copy()
        self.mur = np.ascontiguousarray(np.broadcast_to(rolling_friction, len(self.x)),
                                        np.float64).copy()

    def reduce_strength(self, factor: float) -> None:
        """Divide every strength of the material by `factor` (> 0): NBS, SBS, the
        particles' friction coefficients, the bonds' friction and the rolling friction. The
        walls keep theirs: they are the domain's boundary, not its material
        (docs/validation.md, "The walls are not the material")."""
        self.nbs /= factor
        self.sbs /= factor
        self.mu /= factor
        self.mur /= factor
        self.prm[BOND_MU] /= factor

    def scale_strength(self, bond: float, friction: float, stiffness: float = 1.0) -> None:
        """Multiply NBS and SBS by `bond`, the material's friction coefficients (particles,
        the bonds' friction, the rolling friction) by `friction` and the particle and wall
        stiffnesses by `stiffness` (the time step follows; gravity and the walls' friction
        are kept, as in `reduce_strength`)."""
        self.nbs *= bond
        self.sbs *= bond
        self.mu *= friction
        self.mur *= friction
        p = self.physics
        self.physics = dataclasses.replace(
            p, kn=p.kn * stiffness, ks=p.ks * stiffness, wall_kn=p.wall_kn * stiffness,
            wall_ks=p.wall_ks * stiffness, bond_friction=p.bond_friction * friction)
        self.set_mass(self.mass)

    def rebuild(self) -> None:
        """Rebuild the Verlet list now (after radii or positions were changed from outside)
        and renew the internal order."""
        n = len(self.x)
        self._ext = cell_order(self.x, 2.0 * float(self.rad.max()) + self.skin)
        self._x_sort = self.x.copy()
        self._k = {name: np.ascontiguousarray(getattr(self, name)[self._ext]) for name in _IN}
        inv = np.empty(n, np.int64)
        inv[self._ext] = np.arange(n)
        self._pairs, self._csr, self._walls = build_lists(
            self._k["x"], self._k["rad"], self._ext, self.seg, self.skin,
            (inv[self.pi], inv[self.pj], self.fs, self.mr, self.bonded, self.nbs, self.sbs))
        self._cf = np.zeros((len(self._pairs[0]), 2))
        self._x_build = self._k["x"].copy()
        self._seg_build = self.seg.copy()
        self._store_pairs()

    def _load(self) -> None:
        """Copy the model's arrays into the kernels' (internal order)."""
        for name in _IN:
            np.take(getattr(self, name), self._ext, axis=0, out=self._k[name])
        rank = self._csr[3]
        for name, k in (("fs", 3), ("mr", 4), ("bonded", 5), ("nbs", 6), ("sbs", 7)):
            np.take(getattr(self, name), rank, out=self._pairs[k])

    def _store(self) -> None:
        """Copy the kernels' arrays back into the model's (external order)."""
        for name in _OUT:
            getattr(self, name)[self._ext] = self._k[name]
        self._store_pairs()

    def _store_pairs(self) -> None:
        rank = self._csr[3]
        for k, name in enumerate(("pi", "pj", "fn", "fs", "mr", "bonded", "nbs", "sbs")):
            arr = self._pairs[k]
            out = np.empty_like(arr)
            out[rank] = self._ext[arr] if k < 2 else arr
            setattr(self, name, out)

    def set_pairs(self, i, j, fs, mr, bonded, nbs, sbs) -> None:
        """Impose pair history (e.g. from a saved state's contacts, in any order)."""
        self.fs, self.mr, self.bonded, self.nbs, self.sbs = carry_history(
            len(self.x), (np.asarray(i, np.int64), np.asarray(j, np.int64),
                          np.asarray(fs, float), np.asarray(mr, float),
                          np.asarray(bonded, bool), np.asarray(nbs, float),
                          np.asarray(sbs, float)), self.pi, self.pj)

    def bond_touching(self, nbs: float | np.ndarray, sbs: float | np.ndarray,
                      where: np.ndarray | None = None) -> int:
        """Bond every touching pair (overlap >= 0) with strengths (N; one for all, or (P,)
        per listed pair), only the pairs of `where` ((P,) bool) if given; returns the count."""
        touch = self.overlaps() >= 0.0
        if where is not None:
            touch &= where
        self.bonded = self.bonded | touch
        self.nbs = np.where(touch, nbs, self.nbs)
        self.sbs = np.where(touch, sbs, self.sbs)
        return int(touch.sum())

    def remove(self, keep: np.ndarray) -> None:
        """Delete the particles where `keep` is False; pairs of kept ones keep their history."""
        keep = np.asarray(keep, bool)
        new_index = np.cumsum(keep) - 1
        both = keep[self.pi] & keep[self.pj]
        for name in _IN:
            setattr(self, name, np.ascontiguousarray(getattr(self, name)[keep]))
        pi, pj = new_index[self.pi[both]], new_index[self.pj[both]]
        history = (self.fs[both], self.mr[both], self.bonded[both], self.nbs[both],
                   self.sbs[both])
        self.pi, self.pj = np.zeros(0, np.int64), np.zeros(0, np.int64)
        self.rebuild()
        self.set_pairs(pi, pj, *history)

    def bond_counts(self) -> np.ndarray:
        """(N,) number of intact bonds of each particle."""
        n = len(self.x)
        b = self.bonded
        return np.bincount(self.pi[b], minlength=n) + np.bincount(self.pj[b], minlength=n)

    def overlaps(self) -> np.ndarray:
        """(P,) overlap of each listed pair (m), negative for a gap."""
        d = np.linalg.norm(self.x[self.pj] - self.x[self.pi], axis=1)
        return self.rad[self.pi] + self.rad[self.pj] - d

    # -- running -------------------------------------------------------------------------
    def cycle(self, nsteps: int, strict: bool = True) -> float:
        """Advance `nsteps` steps; returns the unbalanced-force ratio.

        Raises UnstableError on NaN and, if `strict`, on a particle moving more than a
        quarter of the smallest radius in one step or an overlap above half a radius
        (neither happens in a stable quasi-static run).
        """
        if np.max(np.abs(self.x - self._x_sort), initial=0.0) > 2.0 * self.rad.max():
            self.rebuild()  # the particles left the cells of their order
        self._load()
        k = self._k
        given = self.threads or _chosen
        threads = max(1, min(given or auto_threads(), numba.config.NUMBA_NUM_THREADS,
                             len(self.x) // GRAIN))
        if given is None:
            threads = self._threads.pick(threads)
        old = numba.get_num_threads()
        numba.set_num_threads(threads)
        t0 = time.perf_counter()
        try:
            self._pairs, self._csr, self._walls, self._cf, broken, rebuilds = run_steps(
                int(nsteps), k["x"], k["v"], k["w"], k["rad"], k["mass"], k["inertia"],
                k["free"], k["mu"], k["mur"], self._ext, self._x_build, self._seg_build,
                self.skin, self._pairs, self._csr, self._walls, self._cf, self.seg, self.wvel,
                k["fsw"], k["fwall"], self.prm, k["f"], k["mom"])
        finally:
            numba.set_num_threads(old)
        if given is None:
            self._threads.record(time.perf_counter() - t0, nsteps * len(self.x))
        self._store()
        self.steps += int(nsteps)
        self.broken += int(broken)
        self.rebuilds += int(rebuilds)
        ratio, ke, ovmax, vmax = self.diagnostics()
        runaway = vmax * self.dt > 0.25 * self.rad.min() or ovmax > 0.5
        bad = not np.isfinite(ke) or not np.all(np.isfinite(self.x)) or (strict and runaway)
        if bad:
            p = self.physics
            raise UnstableError(
                f"DEM unstable after {self.steps} steps: time step dt = {self.dt:.3g} s is too "
                f"large for the stiffness kn = {p.kn:.3g} N/m (ks = {p.ks:.3g}, wall "
                f"{p.wall_kn:.3g} N/m; sqrt(m_min/k) = {self.dt / p.dt_safety:.3g} s, "
                f"max overlap {ovmax:.2f} r, max speed {vmax:.3g} m/s). Fix: lower dt_safety "
                f"(now {p.dt_safety}; 0.3 is safe) or the stiffness.")
        return ratio

    def diagnostics(self) -> tuple[float, float, float, float]:
        """(ratio, kinetic energy J, max overlap / radius, max speed m/s) of the last step."""
        return diagnostics(self.x, self.v, self.w, self.rad, self.mass, self.inertia, self.free,
                           self.pi, self.pj, self.fn, self.fs, self.f, self.prm)

    def cycle_to_equilibrium(self, tol: float, max_steps: int, desc: str = "DEM",
                             chunk: int = 200, until: Callable[[DemModel], bool] | None = None
                             ) -> tuple[float, int]:
        """Cycle until the unbalanced-force ratio < `tol`, `until(self)` (checked every
        `chunk` steps) or `max_steps`; returns (ratio, steps)."""
        done = 0
        ratio = np.inf
        with geoslope.progress_bar(total=max_steps, desc=desc, unit="step") as bar:
            while done < max_steps:
                nst = min(chunk, max_steps - done)
                ratio = self.cycle(nst)
                done += nst
                bar.update(nst)
                bar.set_postfix(ratio=f"{ratio:.2e}", refresh=False)
                stop = until is not None and until(self)  # called every chunk
                if ratio < tol or stop:
                    break
        return float(ratio), done

    # -- output --------------------------------------------------------------------------
    def wall_reactions(self) -> np.ndarray:
        """(W, 2) force the particles exert on each wall (N)."""
        return -self.fwall.sum(axis=0)

    def to_state(self, provenance: dict) -> geoslope.ParticleState:
        """The current packing as a `ParticleState`: touching or bonded pairs become contacts.

        With rolling resistance (μ_r > 0) the provenance records ``rolling_friction`` (the
        largest particle's) and the contacts' rolling moments (on j, N m, CCW > 0) go to
        ``extras["rolling"]`` (array ``moment``); particles whose friction is not the
        physics' (layers; a packing bonded, then made frictionless) put theirs in
        ``extras["particle_friction"]`` (arrays ``friction``,
        ``rolling_friction`` (N,)); `from_state` restarts with both.
        """
        ov = self.overlaps()
        keep = (ov > 0.0) | self.bonded
        i, j = self.pi[keep], self.pj[keep]
        d = self.x[j] - self.x[i]
        n = d / np.linalg.norm(d, axis=1)[:, None]
        point = self.x[i] + (self.rad[i] - 0.5 * ov[keep])[:, None] * n
        walls = geoslope.Walls(segments=self.seg.copy(), force=self.wall_reactions(),
                               names=list(self.wall_names))
        provenance, extras = dict(provenance), {}
        if len(self.mu) and (np.any(self.mu != self.physics.friction)
                             or np.any(self.mur != self.physics.rolling_friction)):
            extras["particle_friction"] = geoslope.ExtraGroup(
                arrays={"friction": self.mu.copy(), "rolling_friction": self.mur.copy()})
        if len(self.mur) and self.mur.max() > 0.0:
            provenance["rolling_friction"] = float(self.mur.max())
            extras["rolling"] = geoslope.ExtraGroup(arrays={"moment": self.mr[keep].copy()},
                                                    units={"moment": "N m"})
        return geoslope.ParticleState(
            xy=self.x.copy(), radius=self.rad.copy(), mass=self.mass.copy(),
            velocity=self.v.copy(), fixed=~self.free, i=i, j=j, point=point, normal=n,
            fn=self.fn[keep].copy(), fs=self.fs[keep].copy(), bonded=self.bonded[keep].copy(),
            nbs=self.nbs[keep].copy(), sbs=self.sbs[keep].copy(), gravity=self.gravity.copy(),
            thickness=self.thickness, walls=walls, provenance=provenance, extras=extras)

    @classmethod
    def from_state(cls, state: geoslope.ParticleState, physics: Physics) -> DemModel:
        """Restart from a saved state: positions, velocities, walls, shear forces, rolling
        moments (``extras["rolling"]``, zero without), bonds and, if the state has
        ``extras["particle_friction"]`` (layers), each particle's friction (else
        `physics`' for all).

        The state's masses are kept (not recomputed from `physics.density`).
        """
        model = cls(state.xy, state.radius, physics, state.walls.segments,
                    list(state.walls.names), state.gravity, state.thickness)
        model.set_mass(state.mass)
        model.v = state.velocity.copy()
        model.free = ~state.fixed
        model.set_pairs(state.i, state.j, state.fs, rolling_moments(state), state.bonded,
                        state.nbs, state.sbs)
        if "particle_friction" in state.extras:
            own = state.extras["particle_friction"].arrays
            for name in ("friction", "rolling_friction"):
                if np.shape(own.get(name)) != (state.n_particles,):
                    raise ValueError(f"extras['particle_friction'].{name}: expected one value "
                                     f"per particle ({state.n_particles}), got shape "
                                     f"{np.shape(own.get(name))}")
            model.set_particle_friction(own["friction"], own["rolling_friction"])
        return model
