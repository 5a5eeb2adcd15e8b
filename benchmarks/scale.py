"""How the analysis grows with the packing: time and peak memory per stage at ≈5k, 50k, 200k
particles, with the log-log slope of each stage.

    python benchmarks/scale.py [--sizes 5000 50000 200000] [--state PATH] [--out DIR]
        [--plot docs/img/scale.png] [--json] [--liggghts-steps N]
    python benchmarks/scale.py --end-to-end liggghts-run numba-dem --out DIR
        [--plot docs/img/scale_end_to_end.png] [--threads 2] [--recorded]

The packings are the paper case's settled packing (``--state``: a ``state.h5`` or results
file of ``configs/paper-case.yaml``; default: benchmarks/analysis_speed.py's cache) tiled into
the paper slope scaled by s = sqrt(size / 4976): H = 6 s m, width 16 s m, the same disks
(r = 0.05–0.1 m). It is a packing for timing the analysis stages only, not a settled slope:
a rectangle of the foundation (15.5 m × 2.5 m, away from the walls) is repeated with its
contacts, bonds and forces, disks whose centre leaves the ground are dropped, and pairs of
disks of neighbouring tiles closer than 25 % of the mean radius get an unbonded contact with
no force. Gravity and the unit weight are divided by s, so that γH/c, and so the FS, stay of
the paper case's order and every surface meets the strength reduction's scan as there. The
study is configs/paper-case.yaml with its centre grid and radius step scaled by s (the same
number of trial circles at every size), Bishop as the only reference (the DEM references
are off: they are a DEM cost, docs/performance.md), the circle search on.

Each size runs in its own process (its peak memory alone). Per stage: wall time, CPU time
of the process (all threads) and peak resident memory during the stage (VmHWM, reset at
the stage's start through /proc/self/clear_refs). Stages: graph, sequences, reduction
(weights, strength reduction, FS map), search, reference:bishop, results (writing
results.h5), figures, show (``geoslope show`` in a fresh process: its own wall, CPU, peak).
Numba kernels are compiled by a warm-up at ≈1/10 of the smallest size first. The slope of
each stage is the least-squares fit of log(CPU) (and of log(wall)) on log(particles).

``--liggghts-steps N`` then writes the liggghts-run deck of each size's scene (the real
scaled slope, its own gravity) and runs N steps of each of its stages on 2 MPI ranks (the
fill, the cohesion stage, the cut, the equilibrium: far from rest), then imports the dumps:
seconds per step before and after the cut, LIGGGHTS' memory, the import's time and peak,
and the full run extrapolated from the measured step counts of full runs at 5k, 20k and 50k
(`LIGGGHTS_STEPS`) at the measured cost per step.

``--end-to-end liggghts-run numba-dem`` instead runs each size from nothing, as a user
would: `geoslope run` of the paper case scaled by s (`end_to_end_config`, γH / c kept:
liggghts-run with gravity and γ / s, numba-dem with c and its bonds × s) in its own process,
measured from outside
(`_run_measured`: wall, CPU and peak of its whole process tree), its stage times, counts,
the DEM's steps and FS read from its results file. A size's ``run.json`` in ``--out`` is
reused, so that the 200k runs (an hour or more each) are run once and tabulated again.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import yaml
from scipy.spatial import cKDTree

import geoslope

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "paper-case.yaml"
CACHE = Path(__file__).resolve().parent / ".cache" / "paper_state.h5"
PAPER_PARTICLES = 4976
TILE = ((0.25, 15.75), (0.25, 2.75))  # (x0, x1), (y0, y1) of the repeated foundation block, m
SEAM_GAP = 0.25  # a seam contact: a gap below this × mean radius
STAGES = ("graph", "sequences", "reduction", "search", "reference:bishop", "results",
          "figures", "show")


def _block(paper: geoslope.ParticleState, mask: np.ndarray, shift: tuple[float, float]
           ) -> dict[str, np.ndarray]:
    """The particles of `mask` moved by `shift` (m) with the contacts among them."""
    index = np.cumsum(mask) - 1
    c = mask[paper.i] & mask[paper.j]
    out = {"xy": paper.xy[mask] + shift, "radius": paper.radius[mask],
           "mass": paper.mass[mask], "i": index[paper.i[c]], "j": index[paper.j[c]],
           "point": paper.point[c] + shift}
    out.update({k: getattr(paper, k)[c] for k in ("normal", "fn", "fs", "bonded", "nbs",
                                                   "sbs")})
    return out


def _joined(blocks: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """The blocks as one packing, contact indices offset; ``tile``: each particle's block."""
    offs = np.cumsum([0] + [len(b["xy"]) for b in blocks])
    out = {k: np.concatenate([b[k] + (o if k in "ij" else 0) for b, o in zip(
        blocks, offs, strict=False)]) for k in blocks[0]}
    out["tile"] = np.repeat(np.arange(len(blocks)), np.diff(offs))
    return out


def _seams(p: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Unbonded, unloaded contacts between near disks of different blocks."""
    xy, rad = p["xy"], p["radius"]
    pairs = cKDTree(xy).query_pairs(2.0 * rad.max() + SEAM_GAP * rad.mean(),
                                    output_type="ndarray")
    pi, pj = pairs[:, 0], pairs[:, 1]
    d = np.linalg.norm(xy[pj] - xy[pi], axis=1)
    near = (p["tile"][pi] != p["tile"][pj]) & (d - rad[pi] - rad[pj] < SEAM_GAP * rad.mean())
    pi, pj, d = pi[near], pj[near], d[near]
    n = (xy[pj] - xy[pi]) / d[:, None]
    zero = np.zeros(len(pi))
    return {"i": pi, "j": pj, "point": xy[pi] + rad[pi, None] * n, "normal": n, "fn": zero,
            "fs": zero, "bonded": zero.astype(bool), "nbs": zero, "sbs": zero}


def tiled_state(paper: geoslope.ParticleState, scene: geoslope.Scene, s: float
                ) -> geoslope.ParticleState:
    """The paper packing's foundation block `TILE` repeated over `scene` (the paper slope
    scaled by `s`; the bottom row with the paper's base layer, which touches the base
    wall), gravity / s; see the module docstring."""
    (x0, x1), (y0, y1) = TILE
    x, y = paper.xy.T
    inner = (x > x0) & (x < x1) & (y > y0) & (y < y1)
    bottom = (x > x0) & (x < x1) & (y < y1)
    top = float(np.max(scene.ground_y(np.array([scene.xmin, scene.xmax]))))
    cols = int(np.ceil((scene.xmax - scene.xmin) / (x1 - x0)))
    rows = int(np.ceil((top - scene.base) / (y1 - y0)))
    p = _joined([_block(paper, bottom if b == 0 else inner,
                        (scene.xmin - x0 + a * (x1 - x0), scene.base + b * (y1 - y0)))
                 for a in range(cols) for b in range(rows)])
    seam = _seams(p)
    m = len(seam["i"])
    c = {k: np.concatenate([p[k], seam[k]]) for k in seam}
    xy, rad = p["xy"], p["radius"]
    ok = (xy[:, 0] - rad > scene.xmin) & (xy[:, 0] + rad < scene.xmax) & (
        xy[:, 1] < scene.ground_y(xy[:, 0]))
    keep = ok[c["i"]] & ok[c["j"]]
    new = np.cumsum(ok) - 1
    i, j = new[c["i"][keep]], new[c["j"][keep]]
    flip = i > j  # i < j by the state's rule: the normal turns round (fn, fs do not)
    sign = np.where(flip, -1.0, 1.0)
    walls = geoslope.Walls(paper.walls.segments * s, paper.walls.force * 0.0, paper.walls.names)
    return geoslope.ParticleState(
        xy=xy[ok], radius=rad[ok], mass=p["mass"][ok], i=np.minimum(i, j), j=np.maximum(i, j),
        point=c["point"][keep], normal=c["normal"][keep] * sign[:, None], fn=c["fn"][keep],
        fs=c["fs"][keep], bonded=c["bonded"][keep], nbs=c["nbs"][keep],
        sbs=c["sbs"][keep], gravity=paper.gravity / s, thickness=paper.thickness,
        walls=walls, provenance={"source": "benchmarks/scale.py tiled", "scale": s,
                                 "seam_contacts": int(keep[len(keep) - m:].sum())})


def _scaled_geometry(cfg: dict, s: float) -> dict:
    """`cfg` (a study) with its scene's height, width and toe and its circles' centre grid and
    radius step × `s`."""
    sc = cfg["scene"]
    sc["height"], sc["width"] = sc["height"] * s, sc["width"] * s
    sc["toe"] = [v * s for v in sc["toe"]]
    surf = cfg["surfaces"]
    for axis in ("x", "y"):
        surf["centers"][axis] = [v * s for v in surf["centers"][axis]]
    surf["radii"]["step"] *= s
    return cfg


def scaled_config(s: float, state_path: Path, outdir: Path) -> dict:
    """configs/paper-case.yaml scaled by `s`, its source the tiled packing, Bishop alone."""
    cfg = _scaled_geometry(yaml.safe_load(CONFIG.read_text()), s)
    material = cfg["scene"]["material"]
    material["unit_weight"] = float(material["unit_weight"]) / s
    cfg["source"] = {"plugin": "state-file", "path": str(state_path)}
    cfg["references"] = [{"plugin": "bishop"}]
    cfg["limits"] = {"particles": 1_000_000}
    cfg["outputs"] = {"dir": str(outdir), "figures": True, "dpi": 150}
    return cfg


def _hwm_mib() -> float:
    with open("/proc/self/status") as f:
        line = next(x for x in f if x.startswith("VmHWM"))
    return int(line.split()[1]) / 1024


@contextmanager
def measured(rows: list[dict], name: str):
    """Append {stage, wall, cpu, peak_mib} of the block to `rows`."""
    with open("/proc/self/clear_refs", "w") as f:
        f.write("5")  # resets VmHWM to the present RSS
    t0, c0 = time.perf_counter(), time.process_time()
    yield
    rows.append({"stage": name, "wall": time.perf_counter() - t0,
                 "cpu": time.process_time() - c0, "peak_mib": _hwm_mib()})


SHOW = ("import sys; from geoslope.cli import main; code = main(['show', sys.argv[1]]); "
        "print(open('/proc/self/status').read(), file=sys.stderr); sys.exit(code)")


def _show(path: Path) -> dict:
    """`geoslope show path` in a fresh process: its wall, CPU and peak memory (its own VmHWM:
    a child's ru_maxrss on Linux counts the parent's memory it forked from)."""
    t0, before = time.perf_counter(), resource.getrusage(resource.RUSAGE_CHILDREN)
    proc = subprocess.Popen([sys.executable, "-c", SHOW, str(path)], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    _, err = proc.communicate()
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode:
        raise RuntimeError(f"geoslope show {path} failed ({proc.returncode}): {err[-500:]}")
    hwm = next(x for x in err.splitlines() if x.startswith("VmHWM"))
    return {"stage": "show", "wall": time.perf_counter() - t0,
            "cpu": after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime,
            "peak_mib": int(hwm.split()[1]) / 1024}


def one_size(size: int, paper_path: Path, work: Path) -> dict:
    """Every stage at `size` particles (this process alone): {particles, contacts, rows}."""
    from geoslope.io.figures import study_figures
    from geoslope.io.output import write_results
    from geoslope.model.outcome import StudyResult
    from geoslope.study import run
    from geoslope.study.config import load_study
    from geoslope.study.workers import evaluate_references

    s = float(np.sqrt(size / PAPER_PARTICLES))
    work.mkdir(parents=True, exist_ok=True)
    state_path, cfg_path = work / "state.h5", work / "study.yaml"
    cfg = scaled_config(s, state_path, work / "out")
    cfg_path.write_text(yaml.safe_dump(cfg))
    rows: list[dict] = []
    paper = geoslope.ParticleState.load(paper_path)
    scene = load_study(cfg_path, [f"source.path={paper_path}"]).scene
    with measured(rows, "packing (tiled)"):
        state = tiled_state(paper, scene, s)
        state.save(state_path)
    study = load_study(cfg_path)
    timings: dict[str, float] = {}
    surfaces = run.preflight(study)
    with measured(rows, "graph"):
        graph = run._graph(study, state, timings)
    with measured(rows, "sequences"):
        seqs = run._sequences(study, graph, state, surfaces, timings)
    with measured(rows, "reduction"):
        variants = run._reduction(study, graph, state, surfaces, seqs, timings)
    with measured(rows, "search"):
        surfaces, seqs, variants, searched = run.search_circles(
            study, graph, state, surfaces, seqs, variants, timings)
    with measured(rows, "reference:bishop"):
        refs = evaluate_references(study, surfaces, state, timings)
    res = StudyResult(study, state, graph, surfaces, seqs, variants, refs, timings,
                      run._counts(surfaces, seqs, state, graph), searched=searched)
    out = work / "out"
    out.mkdir(exist_ok=True)
    with measured(rows, "results"):
        path = write_results(res, out / "results.h5")
    with measured(rows, "figures"):
        study_figures(res, out, dpi=150)
    rows.append(_show(path))
    return {"size": size, "particles": state.n_particles, "contacts": state.n_contacts,
            "surfaces": len(surfaces), "searched": int(searched.sum()),
            "mean_sequence": float(np.mean([len(q) for q in seqs if q.valid])),
            "fs": variants[0].fs_min,
            "bishop": refs["bishop"].fs_min, "results_mib": path.stat().st_size / 2**20,
            "rows": rows}


LIGGGHTS_STEPS = {1.0: (10_000, 10_000, 10_000), 2.005: (20_000, 10_000, 12_000),
                  3.170: (32_000, 14_000, 16_000)}
"""Steps of full liggghts-runs of the paper case scaled by s with the default deck (dense
fill, v_t 2; docs/performance.md, "Where the steps go": 5k seed 1, 20k, 50k): the settling of
the fill, the cohesion stage, after the cut. A size between is interpolated, one beyond
extrapolated, stage by stage on log(steps) against log(s) (beyond 50k: the slopes from 20k
to 50k, 1.03 for the settling, 0.73 for the cohesion stage, 0.63 after the cut)."""
CUT_SHARE = 0.7
"""Atoms left by the cut / atoms in the fill (measured 0.64 / 0.68 / 0.70 at 5k / 20k / 50k)."""


def _steps(s: float) -> np.ndarray:
    """(3,) steps of each stage of a full run of the scene scaled by `s` (`LIGGGHTS_STEPS`)."""
    ls = np.log(list(LIGGGHTS_STEPS))
    lsteps = np.log(np.array(list(LIGGGHTS_STEPS.values()), float))
    x = np.log(s)
    k = int(np.clip(np.searchsorted(ls, x) - 1, 0, len(ls) - 2))
    slope = (lsteps[k + 1] - lsteps[k]) / (ls[k + 1] - ls[k])
    return np.exp(lsteps[k] + slope * (x - ls[k]))


def _atom_steps(s: float, fill_atoms: int) -> float:
    """Atom-steps of a full liggghts-run of the scene scaled by `s` (`_steps`, `CUT_SHARE`)."""
    settle, cohesion, after = _steps(s)
    return (settle + cohesion) * fill_atoms + after * CUT_SHARE * fill_atoms


def liggghts_cost(size: int, steps: int, work: Path) -> dict:
    """`steps` steps of each settling stage of the liggghts-run deck of the scaled scene on
    2 ranks (the fill, its cohesion stage, the cut, the equilibrium: far from rest), then
    the import of its dumps: CPU per atom-step, LIGGGHTS' memory, the import's time and
    peak, and the atom-steps of a full run (`_atom_steps`)."""
    import re

    from geoslope_liggghts.deck import FILES, write_deck, write_fill
    from geoslope_liggghts.fill import FILL_DATA
    from geoslope_liggghts.importer import Liggghts, LiggghtsParams
    from geoslope_liggghts.mpi import mpi_env, mpirun_command, run_logged
    from geoslope_liggghts.run import LiggghtsRun, LiggghtsRunParams

    from geoslope.study.config import load_study

    s = float(np.sqrt(size / PAPER_PARTICLES))
    folder = work / f"liggghts-{size}"
    folder.mkdir(parents=True, exist_ok=True)
    cfg = scaled_config(s, folder / "none.h5", folder)
    cfg["scene"]["material"]["unit_weight"] *= s  # the real slope: LIGGGHTS' own gravity
    cfg["source"] = {"plugin": "liggghts-run", "ranks": 2}
    (folder / "study.yaml").write_text(yaml.safe_dump(cfg))
    scene = load_study(folder / "study.yaml").scene
    src = LiggghtsRun(LiggghtsRunParams(ranks=2, chunk=steps, max_chunks=1))
    inputs = src.deck_inputs(scene)
    (folder / "in.deck").write_text(write_deck(scene, inputs, 1))
    fill = write_fill(scene, inputs, 1)
    if fill is not None:
        (folder / FILL_DATA).write_text(fill)
    t0, ru0 = time.perf_counter(), resource.getrusage(resource.RUSAGE_CHILDREN)
    lines = run_logged(mpirun_command(2, "liggghts", Path("in.deck"),
                                      mpirun_args=src.params.mpirun_args), folder,
                       lambda line: None, mpi_env())
    ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    text = "\n".join(lines)
    loops = [(float(a), int(b), int(c)) for a, b, c in re.findall(
        r"Loop time of ([0-9.eE+-]+) on \d+ procs for (\d+) steps with (\d+)", text)
        if int(b) > 0]
    mem = [float(x) for x in re.findall(r"Memory usage per processor = ([0-9.eE+-]+)", text)]
    rows: list[dict] = []
    with measured(rows, "import"):
        state = Liggghts(LiggghtsParams(atoms=folder / FILES["atoms"],
                                        pairs=folder / FILES["pairs"],
                                        script=folder / "in.deck")).load(scene, 1)
    cpu = ru1.ru_utime + ru1.ru_stime - ru0.ru_utime - ru0.ru_stime
    atom_steps = sum(n * a for _, n, a in loops)
    return {"size": size, "scale": s, "fill_atoms": loops[0][2], "cut_particles":
            state.n_particles, "steps": sum(n for _, n, _ in loops),
            "wall": time.perf_counter() - t0, "cpu": cpu, "cpu_per_atom_step": cpu / atom_steps,
            "wall_per_atom_step": sum(t for t, _, _ in loops) / atom_steps,
            "memory_mib_2_ranks": 2 * max(mem, default=float("nan")),
            "import": rows[0], "full_atom_steps": _atom_steps(s, loops[0][2])}


def extrapolated(rows: list[dict], reference: Path | None) -> None:
    """Each row's full run in CPU hours: its atom-steps at the CPU per atom-step of a real
    full run (`reference`: the results or state file of the paper case's liggghts-run, its
    provenance cpu_s), × the short runs' measured growth of the cost per atom-step from the
    smallest size; without `reference`, at the short runs' own cost (an underestimate: the
    falling fill has few contacts)."""
    base = rows[0]["cpu_per_atom_step"]
    rate = base
    if reference is not None:
        prov = geoslope.ParticleState.load(reference).provenance
        rate = prov["cpu_s"] / _atom_steps(1.0, prov["atoms_per_stage"]["settle"][0])
    for r in rows:
        r["full_cpu_h"] = r["full_atom_steps"] * rate * r["cpu_per_atom_step"] / base / 3600


NUMBA_STEPS_5K = (8_400, 32_200)
"""Steps of the paper case's numba-dem packing (seed 1, 4976 particles, its provenance):
the radius expansion (fixed: 80 stages of 100 steps and the unloading), the settling and
the equilibrium (27,000 + 5,200, extrapolated × sqrt(N / 4976))."""


def numba_cost(size: int, steps: int, work: Path, paper: geoslope.ParticleState,
               threads: int) -> dict:
    """`steps` steps of numba-dem on `threads` threads on the tiled packing of `size` (built
    by `one_size` in `work`), the paper packing's micro parameters, under gravity: seconds
    per step, the model's peak memory, and the full packing extrapolated."""
    from geoslope_dem.engine.model import DemModel, Physics

    state = geoslope.ParticleState.load(work / str(size) / "state.h5")
    prov = paper.provenance
    physics = Physics(kn=prov["kn"], ks=prov["ks"], friction=prov["friction"],
                      wall_kn=prov["kn"], wall_ks=prov["ks"], wall_friction=prov["friction"],
                      damping=prov["damping"], density=2170.0)
    rows: list[dict] = []
    with measured(rows, "numba-dem"):
        model = DemModel(state.xy, state.radius, physics, state.walls.segments,
                         state.walls.names, gravity=(0.0, -9.81), threads=threads)
        model.cycle(10, strict=False)  # compiled, lists built
        t0, c0 = time.perf_counter(), time.process_time()
        model.cycle(steps, strict=False)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    fixed, grows = NUMBA_STEPS_5K
    full = fixed + grows * np.sqrt(state.n_particles / 4976)
    return {"size": size, "particles": state.n_particles, "steps": steps, "threads": threads,
            "s_per_step": wall / steps, "cpu_per_step": cpu / steps,
            "peak_mib": rows[0]["peak_mib"], "full_steps": full,
            "full_wall_h": full * wall / steps / 3600}


E2E_CONFIGS = {"liggghts-run": ROOT / "configs" / "paper-case-liggghts.yaml",
               "numba-dem": CONFIG}
E2E_NUMBA_SOURCE = {"kn": 1.259e8, "ks": 2.518e7, "friction": 0.227, "bond_rule": "given",
                    "max_steps": 400_000}
E2E_NUMBA_BOND = 13_780.0
"""numba-dem's source at every size of ``--end-to-end``, besides configs/paper-case.yaml's
disks: the micro parameters the paper case's calibration finds (kn, ks, μp and NBS = SBS =
`E2E_NUMBA_BOND` N at s = 1; docs/calibration.md), given, the bonds × s with c; no
virtual-lab calibration (its cost is the specimen's, not the slope's); a stage's step cap
twice the default (the settling grows ∝ √N)."""
E2E_STAGES = ("source", "graph", "sequences", "reduction", "search", "reference:bishop")


def end_to_end_config(backend: str, s: float, outdir: Path) -> dict:
    """The paper case scaled by `s` for a full run with `backend`: heights, widths, toe,
    centre grid and radius step × s, the same disks, Bishop alone; γH / c kept at the paper
    case's, so that the slope stands for its equilibrium to end. liggghts-run:
    configs/paper-case-liggghts.yaml with gravity and γ / s (the sjkr cohesion cannot grow
    with s: the paper case's stresses and overlaps at every size; with c and g unchanged
    the 200k slope slid, Bishop 0.460: docs/performance.md). numba-dem:
    configs/paper-case.yaml with `E2E_NUMBA_SOURCE`, the real γ, c and the bonds × s."""
    cfg = _scaled_geometry(yaml.safe_load(E2E_CONFIGS[backend].read_text()), s)
    if backend == "numba-dem":
        disks = {k: cfg["source"][k] for k in ("plugin", "rmin", "rmax", "density")}
        cfg["source"] = {**disks, **E2E_NUMBA_SOURCE, "nbs": E2E_NUMBA_BOND * s,
                         "sbs": E2E_NUMBA_BOND * s}
        material = cfg["scene"]["material"]
        material["cohesion"] = float(material["cohesion"]) * s
    else:
        cfg["source"]["workdir"] = str(outdir / "work")
        cfg["source"]["gravity"] = 9.81 / s
        material = cfg["scene"]["material"]
        material["unit_weight"] = float(material["unit_weight"]) / s
    cfg["references"] = [{"plugin": "bishop"}]
    cfg["limits"] = {"particles": 1_000_000}
    cfg["outputs"] = {"dir": str(outdir), "figures": True, "dpi": 150}
    return cfg


def _run_measured(cmd: list[str], env: dict[str, str]) -> dict:
    """Run `cmd`, its output passed on to stderr (the study's progress): wall (s), CPU (user +
    system of it and every descendant it waited for, s) and peak resident memory (the
    largest single process of that tree, MiB: `os.wait4`'s ru_maxrss), its start (UTC) and
    the 15-minute load average at its end."""
    t0, start = time.perf_counter(), time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)
    tail: list[str] = []
    for line in proc.stdout:
        sys.stderr.write(line)
        tail = (tail + [line])[-20:]
    _, status, ru = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode:
        raise RuntimeError(f"{' '.join(cmd)} failed ({proc.returncode}):\n{''.join(tail)}")
    return {"wall": time.perf_counter() - t0, "cpu": ru.ru_utime + ru.ru_stime,
            "peak_mib": ru.ru_maxrss / 1024, "start": start, "load": os.getloadavg()[2]}


def end_to_end(backend: str, size: int, out: Path, threads: int) -> dict:
    """`geoslope run` of `end_to_end_config` at `size` particles in its own process, or the
    record of an earlier one (``run.json`` in its folder): the measured run and, from its
    results file, the stage times, counts, the DEM's steps, graph FS and Bishop."""
    folder = out / f"{backend}-{size}"
    record = folder / "run.json"
    if record.exists():
        return json.loads(record.read_text())
    folder.mkdir(parents=True, exist_ok=True)
    s = float(np.sqrt(size / PAPER_PARTICLES))
    (folder / "study.yaml").write_text(yaml.safe_dump(end_to_end_config(backend, s, folder),
                                                      sort_keys=False))
    env = {**os.environ, "NUMBA_NUM_THREADS": str(threads)}
    measured_run = _run_measured([sys.executable, "-m", "geoslope.cli", "run",
                                  str(folder / "study.yaml")], env)
    return record_run(backend, size, folder, threads, measured_run)


def record_run(backend: str, size: int, folder: Path, threads: int, measured_run: dict
               ) -> dict:
    """The row of a finished full run in `folder` (its results.h5 and `measured_run`: wall,
    cpu, peak_mib, start, load; ``threads``: LIGGGHTS' ranks where it ran), written
    atomically to ``folder/run.json``."""
    from geoslope.io.results import load_results

    res = load_results(folder / "results.h5")
    prov = res.state.provenance
    row = {"backend": backend, "size": size, "threads": int(prov.get("ranks", threads)),
           "particles": res.state.n_particles, "contacts": res.state.n_contacts,
           "stages": {k: res.timings.get(k, float("nan")) for k in E2E_STAGES},
           "steps": int(prov.get("steps", prov.get("settle_steps", 0)
                                 + prov.get("equilibrium_steps", 0))), "fs": res.fs_min,
           "bishop": float(res.references["bishop"]["fs_min"]),
           "results_mib": (folder / "results.h5").stat().st_size / 2**20, **measured_run}
    if prov.get("resumed"):  # the stopped attempts' LIGGGHTS time, from the log
        row["resumed"] = prov["resumed"]
        row["earlier_attempts_s"] = prov["earlier_attempts_s"]
        row["wall"] += row["earlier_attempts_s"]
        row["stages"]["source"] += row["earlier_attempts_s"]
    tmp = folder / "run.json.tmp"
    tmp.write_text(json.dumps(row, indent=1))
    tmp.replace(folder / "run.json")
    return row


def recorded_runs(out: Path, backends: list[str]) -> list[dict]:
    """The rows of the full runs already recorded under `out` (``BACKEND-SIZE/run.json``)
    for `backends`, by backend and size."""
    rows = []
    for backend in backends:
        found = {int(f.parent.name.rsplit("-", 1)[1]): f
                 for f in out.glob(f"{backend}-*/run.json")
                 if f.parent.name.rsplit("-", 1)[1].isdigit()}
        rows += [json.loads(found[size].read_text()) for size in sorted(found)]
    if not rows:
        raise SystemExit(f"--recorded: no {'/'.join(backends)} run.json under {out}")
    return rows


def end_to_end_table(rows: list[dict]) -> str:
    """One row a full run: stage wall times (s), the rest (start, results file, figures),
    the run's wall, CPU, peak, the DEM's steps and the FS."""
    head = ["backend", "particles", "contacts", *E2E_STAGES, "rest", "wall", "CPU",
            "peak MiB", "DEM steps", "graph FS", "Bishop"]
    lines = ["| " + " | ".join(head) + " |", "|---|" + "---:|" * (len(head) - 1)]
    for r in rows:
        st = [r["stages"][k] for k in E2E_STAGES]
        rest = r["wall"] - sum(x for x in st if x == x)
        cells = [f"{r['backend']} ({r['threads']})", f"{r['particles']:,}", f"{r['contacts']:,}",
                 *[f"{x:.1f}" for x in st], f"{rest:.1f}", f"{r['wall']:.0f}",
                 f"{r['cpu']:.0f}", f"{r['peak_mib']:.0f}", f"{r['steps']:,}",
                 f"{r['fs']:.3f}", f"{r['bishop']:.3f}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _liggghts_stages(folder: Path) -> dict[str, dict[str, float]]:
    """LIGGGHTS' loop time and steps of each deck stage of the run in `folder` (its log)."""
    from geoslope_liggghts.run import LOG, stage_times

    log = folder / "work" / LOG
    return stage_times(log.read_text().splitlines()) if log.is_file() else {}


def liggghts_stage_table(rows: list[dict], out: Path) -> str:
    """The liggghts-run rows' deck stages: steps, LIGGGHTS' loop time (s) and its wall time
    per atom-step (µs; `stage_times`: each run's steps × its atom count)."""
    from geoslope_liggghts.deck import STAGES

    lines = ["| particles (fill) | " + " | ".join(f"{k} steps | {k} (s)" for k in STAGES)
             + " | µs / atom-step |", "|---:|" + "---:|" * (2 * len(STAGES) + 1)]
    for r in (r for r in rows if r["backend"] == "liggghts-run"):
        times = _liggghts_stages(out / f"{r['backend']}-{r['size']}")
        if "settle" not in times:
            continue
        cells = [f"{r['particles']:,} ({times['settle']['atoms']:,})"]
        for k in STAGES:
            t = times.get(k, {"steps": 0, "seconds": 0.0})
            cells += [f"{t['steps']:,}", f"{t['seconds']:.0f}"]
        total = sum(t["seconds"] for t in times.values())
        work = sum(t["atom_steps"] for t in times.values())
        lines.append("| " + " | ".join([*cells, f"{1e6 * total / work:.3f}"]) + " |")
    return "\n".join(lines)


def end_to_end_plot(rows: list[dict], path: Path) -> None:
    """Log-log wall time of each stage and of the whole run, and peak memory, against the
    particle count; one line style a backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, am) = plt.subplots(1, 2, figsize=(11, 4.8))
    for backend, style in zip(sorted({r["backend"] for r in rows}), ("o-", "s--"),
                              strict=False):
        rs = sorted((r for r in rows if r["backend"] == backend), key=lambda r: r["particles"])
        n = [r["particles"] for r in rs]
        for k, (name, colour) in enumerate(zip(("wall", *E2E_STAGES),
                                               plt.cm.tab10.colors, strict=False)):
            t = [r["wall"] if name == "wall" else r["stages"][name] for r in rs]
            ax.loglog(n, t, style, color=colour, lw=2 if k == 0 else 1,
                      label=f"{backend}: {'whole run' if k == 0 else name}")
        am.loglog(n, [r["peak_mib"] for r in rs], style, label=backend)
    ax.set(xlabel="particles", ylabel="wall time (s)", title="end to end, per stage")
    am.set(xlabel="particles", ylabel="peak resident memory (MiB)", title="peak memory")
    ax.legend(fontsize=6, ncol=2)
    am.legend(fontsize=8)
    for a in (ax, am):
        a.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def paper_packing(path: Path | None) -> Path:
    """The paper packing to tile: `path`, else analysis_speed.py's cache (built once)."""
    if path is not None:
        return path
    if not CACHE.exists():
        subprocess.run([sys.executable, str(ROOT / "benchmarks" / "analysis_speed.py"),
                        "--repeat", "1"], check=True)
    return CACHE


def slopes(results: list[dict], key: str = "cpu") -> dict[str, float]:
    """Stage -> least-squares slope of log(`key`: "cpu" or "wall") on log(particles)."""
    n = np.log([r["particles"] for r in results])
    out = {}
    for name in [row["stage"] for row in results[0]["rows"]]:
        t = [next(x[key] for x in r["rows"] if x["stage"] == name) for r in results]
        out[name] = float(np.polyfit(n, np.log(t), 1)[0]) if len(results) > 1 else np.nan
    return out


def table(results: list[dict]) -> str:
    """The markdown table: size, stage, wall, CPU, peak MiB, each stage's slopes."""
    cpu, wall = slopes(results), slopes(results, "wall")
    lines = ["| particles | contacts | stage | wall (s) | CPU (s) | peak (MiB) | slope CPU | "
             "slope wall |", "|---:|---:|---|---:|---:|---:|---:|---:|"]
    for r in results:
        for x in r["rows"]:
            lines.append(f"| {r['particles']:,} | {r['contacts']:,} | {x['stage']} | "
                         f"{x['wall']:.2f} | {x['cpu']:.2f} | {x['peak_mib']:.0f} | "
                         f"{cpu[x['stage']]:.2f} | {wall[x['stage']]:.2f} |")
    lines += ["", "| particles | surfaces (searched) | mean sequence (edges) | graph FS | "
              "Bishop | results.h5 (MiB) |", "|---:|---:|---:|---:|---:|---:|"]
    lines += [f"| {r['particles']:,} | {r['surfaces']} ({r['searched']}) | "
              f"{r['mean_sequence']:.0f} | {r['fs']:.3f} | {r['bishop']:.3f} | "
              f"{r['results_mib']:.1f} |" for r in results]
    return "\n".join(lines)


def liggghts_table(rows: list[dict]) -> str:
    """The LIGGGHTS table: cost per atom-step, memory, the import, the extrapolated run."""
    lines = ["| scene for | fill atoms | steps | CPU s | CPU µs/atom-step | LIGGGHTS MiB "
             "(2 ranks) | import CPU s | import MiB | full run atom-steps | full run CPU h |",
             "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    lines += [f"| {r['size']:,} | {r['fill_atoms']:,} | {r['steps']} | {r['cpu']:.1f} | "
              f"{1e6 * r['cpu_per_atom_step']:.3f} | {r['memory_mib_2_ranks']:.0f} | "
              f"{r['import']['cpu']:.2f} | {r['import']['peak_mib']:.0f} | "
              f"{r['full_atom_steps']:.3g} | {r['full_cpu_h']:.2f} |" for r in rows]
    return "\n".join(lines)


def numba_table(rows: list[dict]) -> str:
    """The numba-dem table: per-step cost, memory, the extrapolated packing."""
    lines = ["| particles | threads | s/step (wall) | CPU s/step | peak MiB | full packing "
             "steps | full packing h (wall) |", "|---:|---:|---:|---:|---:|---:|---:|"]
    lines += [f"| {r['particles']:,} | {r['threads']} | {r['s_per_step']:.4f} | "
              f"{r['cpu_per_step']:.4f} | "
              f"{r['peak_mib']:.0f} | {r['full_steps']:,.0f} | {r['full_wall_h']:.2f} |"
              for r in rows]
    return "\n".join(lines)


def plot(results: list[dict], path: Path) -> None:
    """Log-log CPU time of each stage against the particle count, with N and N log N."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = np.array([r["particles"] for r in results], float)
    fit = slopes(results)
    fig, ax = plt.subplots(figsize=(7, 5))
    for name in fit:
        t = [next(x["cpu"] for x in r["rows"] if x["stage"] == name) for r in results]
        ax.loglog(n, t, "o-", label=f"{name} (slope {fit[name]:.2f})")
    ref = n / n[0]
    ax.loglog(n, ref, "k:", lw=1, label="∝ N (from 1 s)")
    ax.loglog(n, ref * np.log(n) / np.log(n[0]), "k--", lw=1, label="∝ N log N (from 1 s)")
    ax.set_xlabel("particles")
    ax.set_ylabel("CPU time (s)")
    ax.set_title("geoslope analysis stages against packing size")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[5000, 50000, 200000])
    ap.add_argument("--state", type=Path, help="the paper packing to tile (state.h5)")
    ap.add_argument("--out", type=Path, help="work folder (default: a temporary one)")
    ap.add_argument("--plot", type=Path, help="write the log-log plot here (PNG)")
    ap.add_argument("--json", action="store_true", help="print the measurements as JSON")
    ap.add_argument("--liggghts-steps", type=int, default=0, help="also run each size's "
                    "liggghts-run deck on 2 ranks for this many steps a stage (0: not)")
    ap.add_argument("--liggghts-reference", type=Path, help="results.h5 of a full "
                    "liggghts-run of the paper case: its CPU per atom-step extrapolates")
    ap.add_argument("--numba-steps", type=int, default=0, help="also run numba-dem for this "
                    "many steps on each size's packing (0: not)")
    ap.add_argument("--numba-threads", type=int, nargs="+", default=[1, 2],
                    help="numba-dem's thread counts for --numba-steps")
    ap.add_argument("--end-to-end", nargs="+", choices=sorted(E2E_CONFIGS), default=[],
                    help="instead: full runs of the scaled paper case with these sources "
                    "(a size's run.json in --out is reused)")
    ap.add_argument("--threads", type=int, default=2, help="NUMBA_NUM_THREADS of the full "
                    "runs (liggghts-run: its ranks are the study's, 2)")
    ap.add_argument("--recorded", action="store_true", help="with --end-to-end: tabulate "
                    "and plot every size already run under --out (its run.json), run none")
    ap.add_argument("--one", type=int, help=argparse.SUPPRESS)  # a size, in this process
    args = ap.parse_args()
    out = args.out or Path(tempfile.mkdtemp(prefix="geoslope-scale-"))
    if args.end_to_end:
        rows = (recorded_runs(out, args.end_to_end) if args.recorded else
                [end_to_end(b, size, out, args.threads) for b in args.end_to_end
                 for size in args.sizes])
        print(json.dumps(rows) if args.json else end_to_end_table(rows) + "\n\n"
              + liggghts_stage_table(rows, out))
        if args.plot:
            end_to_end_plot(rows, args.plot)
        return
    paper = paper_packing(args.state)
    if args.one:
        print(json.dumps(one_size(args.one, paper, out / str(args.one))))
        return
    results = []
    for size in [max(500, min(args.sizes) // 10), *args.sizes]:  # the first: warm-up
        proc = subprocess.run([sys.executable, __file__, "--one", str(size), "--state",
                               str(paper), "--out", str(out)], check=True,
                              capture_output=True, text=True)
        results.append(json.loads(proc.stdout.strip().splitlines()[-1]))
        print(f"{size}: {results[-1]['particles']} particles, "
              f"{sum(x['wall'] for x in results[-1]['rows']):.1f} s", file=sys.stderr)
    results = results[1:]
    lig = [liggghts_cost(size, args.liggghts_steps, out) for size in args.sizes
           if args.liggghts_steps]
    if lig:
        extrapolated(lig, args.liggghts_reference)
    dem = [numba_cost(size, args.numba_steps, out, geoslope.ParticleState.load(paper), threads)
           for size in args.sizes for threads in args.numba_threads if args.numba_steps]
    load = os.getloadavg()
    if args.json:
        print(json.dumps({"analysis": results, "liggghts": lig, "numba": dem}))
    else:
        print(table(results))
        if lig:
            print("\n" + liggghts_table(lig))
        if dem:
            print("\n" + numba_table(dem))
        print(f"\nload average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; {os.cpu_count()} "
              f"cores; work folder {out}")
    if args.plot:
        plot(results, args.plot)


if __name__ == "__main__":
    main()
