"""`liggghts-run` particle source: the study runs LIGGGHTS itself, on MPI ranks.

From the scene it writes the input deck (`geoslope_liggghts.deck`), runs ``mpirun -np N
liggghts`` (`geoslope_liggghts.mpi`: its own process group, stopped in ``finally``),
follows LIGGGHTS' thermo lines as progress (step, KE, simulated time), and imports the
final dumps with the `liggghts` source. Each stage of the deck ends with a restart file,
and writes a checkpoint every `checkpoint_every` chunks; run again on the same `workdir`
with the same deck, a stopped run resumes from the last of them (`resume_point`).
Bonds: LIGGGHTS-PUBLIC has cohesion models, no breakable bonds, so the bond rule is
applied at import: every contact of the settled packing is bonded with NBS = SBS =
c · thickness · ℓ (`geoslope.cohesion_bond_strength`, the graph method's cohesion rule).
The masses and forces are scaled by one factor so that the packing weighs the scene's unit
weight (statics is linear in the load).
Provenance: the deck, LIGGGHTS' version, the ranks, the command, the stage summaries.
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
import time
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

import geoslope

from .convert import atoms_from_frame
from .deck import (
    FILES,
    STAGES,
    DeckInputs,
    Resume,
    checkpoint_file,
    fill_top,
    lattice_spacing,
    restart_file,
    terminal_velocity_for,
    write_deck,
    write_fill,
)
from .dump import read_dump_frame
from .fill import FILL_DATA
from .importer import Liggghts, LiggghtsParams
from .mpi import LiggghtsError, available_cores, mpi_env, mpirun_command, run_logged, version_of

__all__ = ["LiggghtsRunParams", "LiggghtsRun", "MPIRUN_ARGS", "LOG", "resume_point",
           "stage_times"]

MPIRUN_ARGS = ("--oversubscribe", "--mca", "mpi_yield_when_idle", "1")
"""Default extra ``mpirun`` arguments: run -np N on N cores whatever Open MPI counts as
slots, and yield the core while waiting (the machine may be shared)."""
LOG = "log.liggghts"
"""LIGGGHTS' output, written line by line as it runs (kept on failure)."""
MIN_LAYERS = 3
"""The thinnest soil column must hold this many largest diameters."""


class LiggghtsRunParams(geoslope.PluginParams):
    ranks: int | None = Field(None, ge=1, description="MPI ranks (mpirun -np); default the "
                              "thread budget (geoslope.thread_budget)")
    liggghts: str = Field("liggghts", description="LIGGGHTS executable (name on PATH or path)")
    mpirun: str = Field("mpirun", description="mpirun executable (name on PATH or path)")
    mpirun_args: list[str] = Field(list(MPIRUN_ARGS), description="extra mpirun arguments, "
                                   "before -np (e.g. --map-by node)")
    hostfile: geoslope.InputFile | None = Field(None, description="MPI host file (several "
                                                "nodes); ranks may then exceed local cores")
    rmin: float = Field(0.05, gt=0, description="smallest radius (m)")
    rmax: float = Field(0.1, gt=0, description="largest radius (m); radii uniform")
    density: float = Field(2170.0, gt=0, description="particle density (kg/m³)")
    gravity: float = Field(9.81, gt=0, description="gravity of the LIGGGHTS run (m/s²; a "
                           "centrifuge model: N × 9.81); at import the masses and forces are "
                           "scaled to the scene's unit weight")
    model: Literal["hooke", "hertz"] = Field("hertz", description="normal contact model: "
                                             "hooke/stiffness (kn, kt) or hertz (young, poisson)")
    kn: float = Field(1e7, gt=0, description="contact normal stiffness (N/m), hooke")
    kt: float = Field(2e6, gt=0, description="contact tangential stiffness (N/m), hooke")
    young: float = Field(5e8, gt=0, description="particle Young's modulus (Pa), hertz")
    poisson: float = Field(0.25, gt=0, lt=0.5, description="particle Poisson ratio, hertz")
    restitution: float = Field(0.3, gt=0, le=1, description="coefficient of restitution")
    friction: float = Field(0.5, ge=0, description="particle (and wall) friction coefficient")
    rolling_friction: float = Field(0.5, ge=0, description="rolling friction (epsd2); 0: none")
    cohesion_energy_density: float = Field(3e7, ge=0, description="sjkr cohesion (J/m³); "
                                           "0: none")
    dt: float | None = Field(None, gt=0, description="time step (s); default 0.2 √(m_min/kn) "
                             "(hooke; 1/11 of a light pair's period) or 0.4 × the Rayleigh time "
                             "(hertz)")
    ke_tolerance: float = Field(1e-6, gt=0, description="rest: KE < this × (weight × mean "
                                "radius); the settling before the cut stops at 100 ×")
    terminal_velocity: float | None = Field(None, gt=0, description="viscous drag: the "
                                            "largest fall speed of a mean disk (m/s); none at "
                                            "rest. It sets how fast every stage comes to rest "
                                            "(docs/liggghts.md); default "
                                            "geoslope_liggghts.deck.terminal_velocity_for the "
                                            "soil column and gravity: 2 up to g · column = "
                                            "9.81 × 9 m²/s², × √ of its ratio to that above")
    chunk: int = Field(2000, ge=1, description="steps between rest checks")
    settle_softening: float = Field(1.0, ge=1.0, description="the first settling (no "
                                    "cohesion) runs with the stiffness / this at dt × its "
                                    "square root; restored for the cohesion stage before the "
                                    "cut; 1: one stiffness throughout")
    fill: Literal["dense", "lattice"] = Field("dense", description="the fill before "
                                              "settling: disks placed at fill_fraction (a "
                                              "data file), or the falling jittered lattice "
                                              "(with terminal_velocity 4: the deck before "
                                              "24 Dec 2026)")
    fill_fraction: float = Field(0.7, gt=0.3, lt=0.8, description="packing fraction "
                                 "(Σπr² / box area) of the dense fill; 0.8 packed denser "
                                 "than the lattice (docs/liggghts.md)")
    max_chunks: int = Field(60, ge=1, description="rest checks per stage before giving up")
    checkpoint_every: int = Field(10, ge=0, description="chunks between a stage's "
                                  "checkpoints (LIGGGHTS restart files a stopped run resumes "
                                  "from, with the same workdir); 0: at the stages' ends only")
    bonds: Literal["cohesion", "none"] = Field("cohesion", description="bond rule at import: "
                                               "every contact, NBS = SBS = c·thickness·ℓ")
    match_unit_weight: bool = Field(True, description="scale masses and forces so that the "
                                    "packing weighs the scene's unit weight")
    workdir: geoslope.StudyPath | None = Field(None, description="folder for the deck, log "
                                               "and dumps (kept); default a temporary one")

    @model_validator(mode="after")
    def _radii(self) -> LiggghtsRunParams:
        if self.rmin > self.rmax:
            raise ValueError(f"rmin = {self.rmin} m is above rmax = {self.rmax} m")
        return self


class LiggghtsRun(geoslope.ParticleSource):
    name = "liggghts-run"
    description = "Run LIGGGHTS (mpirun -np N) on the scene and import its settled packing"
    Params = LiggghtsRunParams
    writes = Liggghts.writes
    """As `liggghts`; bonds by the cohesion rule at import; masses, forces scaled to γ."""

    def ranks(self) -> int:
        """The MPI rank count: `ranks`, else the thread budget (at most the local cores)."""
        p = self.params
        return p.ranks if p.ranks is not None else min(geoslope.thread_budget(),
                                                       available_cores())

    def deck_inputs(self, scene: geoslope.Scene) -> DeckInputs:
        """The deck's settings for `scene` from the params (time step and drag filled in)."""
        p = self.params
        fields = {k: getattr(p, k) for k in DeckInputs.__dataclass_fields__ if hasattr(p, k)}
        v_t = p.terminal_velocity
        if v_t is None:
            v_t = terminal_velocity_for(float(scene.ground[:, 1].max()) - scene.base,
                                        p.gravity)
        return DeckInputs(**{**fields, "dt": p.dt if p.dt is not None else self._dt(),
                             "terminal_velocity": v_t})

    def _dt(self) -> float:
        p = self.params
        if p.model == "hooke":
            m = p.density * math.pi * p.rmin ** 2
            return 0.2 * math.sqrt(m / max(p.kn, p.kt))  # 1/11 of a light pair's period
        shear = p.young / (2 * (1 + p.poisson))
        rayleigh = math.pi * p.rmin * math.sqrt(p.density / shear) / (
            0.1631 * p.poisson + 0.8766)
        return 0.4 * rayleigh

    def check(self, scene: geoslope.Scene) -> None:
        """Executables found, rank count within the cores, a scene the deck can fill."""
        p = self.params
        for key in ("liggghts", "mpirun"):
            if shutil.which(getattr(p, key)) is None:
                raise ValueError(f"source.{key}: {getattr(p, key)!r} is not an executable "
                                 "on PATH (install Debian's liggghts and openmpi-bin, or give "
                                 "its path)")
        ranks, cores = self.ranks(), available_cores()
        if p.hostfile is None and ranks > cores:
            raise ValueError(f"source.ranks: {ranks} MPI ranks, but this machine has {cores} "
                             "cores for this process; use at most that, or a hostfile")
        self._check_scene(scene)

    def _check_scene(self, scene: geoslope.Scene) -> None:
        p = self.params
        x = scene.ground[:, 0]
        if np.any(np.diff(x) <= 0):
            raise ValueError("scene: the deck cuts the packing to the ground line, which "
                             "must run with x increasing")
        column = float(scene.ground[:, 1].min()) - scene.base
        need = MIN_LAYERS * 2 * p.rmax
        if column < need:
            raise ValueError(f"source.rmax: {p.rmax} m disks are too big for the slope: its "
                             f"thinnest soil column is {column:.3g} m, at least {MIN_LAYERS} "
                             f"largest diameters ({need:.3g} m) are needed")
        a = lattice_spacing(p.rmax)
        if scene.xmax - scene.xmin < 2 * a + MIN_LAYERS * 2 * p.rmax:
            raise ValueError(f"scene.width: the domain ({scene.xmax - scene.xmin:.3g} m) is "
                             f"too narrow for the fill lattice of {a:.3g} m spacing "
                             f"(source.rmax = {p.rmax} m)")
        if fill_top(scene, p.rmin, p.rmax) <= scene.base + a:
            raise ValueError(f"scene: no fill row fits above the base (source.rmax = {p.rmax})")

    def load(self, scene: geoslope.Scene, seed: int) -> geoslope.ParticleState:
        """Write the deck, run LIGGGHTS, import its final dumps (module docstring)."""
        self.check(scene)
        p = self.params
        if p.workdir is not None:
            p.workdir.mkdir(parents=True, exist_ok=True)
            return self._run_in(Path(p.workdir), scene, seed)
        with tempfile.TemporaryDirectory(prefix="liggghts-run-") as tmp:
            return self._run_in(Path(tmp), scene, seed)

    def _run_in(self, folder: Path, scene: geoslope.Scene, seed: int) -> geoslope.ParticleState:
        p, ranks = self.params, self.ranks()
        inputs = self.deck_inputs(scene)
        deck = write_deck(scene, inputs, seed)
        follow = _Follow(inputs.dt)
        resume = resume_point(folder, deck)
        t_fill, earlier = time.process_time(), 0.0
        if resume is None:
            _start_afresh(folder, deck, write_fill(scene, inputs, seed))
            run_deck = "in.deck"
        else:
            for line in (folder / LOG).read_text().splitlines():
                follow(line)  # the stages already run: steps, atom counts, unsettled
            earlier = sum(loop["seconds"] for loop in follow.loops.values())
            run_deck = "resume.deck"
            (folder / run_deck).write_text(write_deck(scene, inputs, seed, resume))
        t_fill = time.process_time() - t_fill
        cmd = mpirun_command(ranks, p.liggghts, Path(run_deck), p.mpirun, p.mpirun_args,
                             p.hostfile)
        t0, c0 = time.perf_counter(), os.times()
        try:
            with (geoslope.progress_bar(desc=f"LIGGGHTS on {ranks} ranks", unit="step") as bar,
                  (folder / LOG).open("a") as log):
                if resume is not None:
                    log.write(f"geoslope-resumed {resume}\n")
                follow.bar = bar

                def on_line(line: str) -> None:
                    log.write(line + "\n")
                    log.flush()
                    follow(line)

                lines = run_logged(cmd, folder, on_line, mpi_env())
        except LiggghtsError as exc:
            where = f" (deck and output in {folder})" if p.workdir is not None else ""
            what = (f"LIGGGHTS on {ranks} MPI ranks failed" if version_of(exc.output)
                    else "mpirun failed before LIGGGHTS started (source.mpirun, "
                    "source.mpirun_args, source.hostfile)")
            raise ValueError(f"source (liggghts-run): {what}, {exc}{where}; command: "
                             f"{' '.join(cmd)}") from None
        c1 = os.times()
        _drop_checkpoints(folder)
        run_info = {"resumed": None if resume is None else str(resume),
                    "earlier_attempts_s": earlier, "fill_cpu_s": t_fill,
                    "wall_s": time.perf_counter() - t0,
                    "cpu_s": (c1.children_user + c1.children_system
                              - c0.children_user - c0.children_system)}
        return self._import(folder, scene, seed, deck, cmd, lines, follow, run_info)

    def _import(self, folder: Path, scene: geoslope.Scene, seed: int, deck: str,
                cmd: list[str], lines: list[str], follow: _Follow,
                run_info: dict) -> geoslope.ParticleState:
        p = self.params
        importer = Liggghts(LiggghtsParams(atoms=folder / FILES["atoms"],
                                           pairs=folder / FILES["pairs"],
                                           script=folder / "in.deck", bonds=p.bonds))
        state = importer.load(scene, seed)  # bonds from the geometry only: scaling keeps them
        factor = _match_weight(state, scene) if p.match_unit_weight else 1.0
        moved = _moved(folder, state.xy.shape[0])
        limit = max(scene.height / 20.0, 5.0 * p.rmax)
        p95 = float(np.percentile(moved, 95)) if len(moved) else 0.0
        reasons = [f"{stage} did not come to rest (KE ratio {r} > tolerance)"
                   for stage, r in follow.unsettled]
        if p95 > limit:
            reasons.append(f"5 % of its particles moved more than {p95:.2f} m after the cut "
                           f"(limit max(H/20, 5 r_max) = {limit:.2f} m): the slope slumped")
        state.provenance.update({
            "source": self.name, "engine": "LIGGGHTS", "liggghts_version": version_of(lines),
            "ranks": self.ranks(), "command": " ".join(cmd), "input_deck": deck,
            "deck_doc": "docs/liggghts.md", "steps": follow.step, "ke_ratio": follow.ratio,
            "atoms_per_stage": follow.atoms,  # [first, last] count; a drop: atoms lost
            "stage_times": follow.loops,
            **run_info, "unit_weight_mass_factor": factor,
            "bond_rule": p.bonds if p.bonds == "none" else "cohesion, applied at import",
            "bonds_note": "LIGGGHTS-PUBLIC has no breakable bonds: the packing settled with "
                          "sjkr cohesion and rolling friction; its contacts are bonded at "
                          "import (NBS = SBS = c·thickness·ℓ)",
            "max_displacement_after_cut_m": float(moved.max(initial=0.0)),
            "p95_displacement_after_cut_m": p95,
            **({"collapsed": "; ".join(reasons)} if reasons else {}),
        })
        return state


def resume_point(folder: Path, deck: str) -> Resume | None:
    """The last restart in `folder` (a finished stage's, or the checkpoint of the stage
    after it), if `folder` holds this very deck (``in.deck``) and its log; None: start
    afresh."""
    path = folder / "in.deck"
    if not (path.is_file() and (folder / LOG).is_file() and path.read_text() == deck):
        return None
    point = None
    for stage in STAGES:
        if (folder / restart_file(stage)).is_file():
            point = Resume(stage)
            continue
        chunks = _checkpoints(folder, stage)
        return Resume(stage, max(chunks)) if chunks else point
    return point


def _checkpoints(folder: Path, stage: str) -> dict[int, Path]:
    """{chunks: file} of the checkpoints of `stage` in `folder`."""
    found = {}
    for path in folder.glob(checkpoint_file(stage, "*")):
        chunks = path.name[len(stage) + 1:-len(".restart")]
        if chunks.isdigit():
            found[int(chunks)] = path
    return found


def _drop_checkpoints(folder: Path) -> None:
    """Remove every stage's checkpoints (a finished run has its stages' restarts) and any
    restart file left half-written (``*.part``)."""
    for stage in STAGES:
        for path in _checkpoints(folder, stage).values():
            path.unlink()
    for path in folder.glob("*.restart.part"):
        path.unlink()


def _start_afresh(folder: Path, deck: str, fill: str | None) -> None:
    """Write the deck and the fill's data file; drop a previous run's restarts and log."""
    _drop_checkpoints(folder)
    for stage in STAGES:
        (folder / restart_file(stage)).unlink(missing_ok=True)
    (folder / LOG).unlink(missing_ok=True)
    (folder / "in.deck").write_text(deck)
    if fill is not None:
        (folder / FILL_DATA).write_text(fill)


def stage_times(lines: list[str]) -> dict[str, dict[str, float]]:
    """LIGGGHTS' own time of each stage of a run's output (``log.liggghts``, every attempt
    of a resumed run): {stage: {"steps": n, "seconds": s, "atoms": the count at its first
    run, "atom_steps": Σ n × atoms}}, from its ``Loop time of s on N procs for n steps with
    M atoms`` lines (s: wall time of the ranks' loop)."""
    follow = _Follow(1.0)
    for line in lines:
        follow(line)
    return follow.loops


class _Follow:
    """Turns LIGGGHTS' output lines into progress: thermo rows (step atoms KE ratio cpu),
    the deck's ``geoslope-stage`` / ``geoslope-unsettled`` markers and the ``Loop time``
    line of every ``run``."""

    def __init__(self, dt: float) -> None:
        self.dt, self.bar, self.stage = dt, None, "setup"
        self.step, self.ratio = 0, float("nan")
        self.unsettled: list[tuple[str, str]] = []
        self.atoms: dict[str, list[int]] = {}  # stage -> [first, last] atom count
        self.loops: dict[str, dict[str, float]] = {}  # stage -> steps, seconds

    def __call__(self, line: str) -> None:
        words = line.split()
        if line.startswith("Loop time of") and len(words) > 11 and words[8].isdigit():
            steps, atoms = int(words[8]), int(words[11])
            loop = self.loops.setdefault(self.stage, {"steps": 0, "seconds": 0.0,
                                                      "atoms": atoms, "atom_steps": 0})
            loop["steps"] += steps
            loop["seconds"] += float(words[3])
            loop["atom_steps"] += steps * atoms
            return
        if line.startswith("geoslope-stage"):
            self.stage = words[1]
            return
        if line.startswith("geoslope-unsettled"):
            self.unsettled.append((words[1], words[2]))
            return
        if len(words) != 5 or not words[0].isdigit() or not words[1].isdigit():
            return
        try:
            step, ke, ratio = int(words[0]), float(words[2]), float(words[3])
        except ValueError:
            return
        self.atoms.setdefault(self.stage, [int(words[1])] * 2)[1] = int(words[1])
        if self.bar is not None:
            self.bar.set_postfix(stage=self.stage, KE=f"{ke:.3g} J",
                                 t=f"{step * self.dt:.3g} s")
            self.bar.update(max(step - self.step, 0))
        self.step, self.ratio = step, ratio


def _match_weight(state: geoslope.ParticleState, scene: geoslope.Scene) -> float:
    """Scale masses, contact and wall forces by γ A t / (g Σm); returns the factor."""
    g = float(np.hypot(*state.gravity))
    area = geoslope.polygon_area(scene.polygon())
    factor = scene.material.unit_weight * area * state.thickness / (g * state.mass.sum())
    state.mass *= factor
    state.fn *= factor
    state.fs *= factor
    state.walls.force *= factor
    return float(factor)


def _moved(folder: Path, n: int) -> np.ndarray:
    """(n,) distance (m) each final disk moved since the cut (cut.dump vs atoms.dump, by id)."""
    frames = [read_dump_frame(folder / FILES[k], "atoms") for k in ("cut", "atoms")]
    cut, final = (atoms_from_frame(f, "xy", np.inf) for f in frames)
    k = np.searchsorted(cut.ids, final.ids)
    k = np.minimum(k, len(cut.ids) - 1)
    found = cut.ids[k] == final.ids
    out = np.zeros(n)
    out[found] = np.linalg.norm(final.xy[found] - cut.xy[k[found]], axis=1)
    return out
