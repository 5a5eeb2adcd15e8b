"""Throughput of numba-dem (1 and 2 threads) against LIGGGHTS (1 and 2 MPI ranks) on the
same settled quasi-2D pile, plus the wall-clock time of the paper slope from nothing to
equilibrium.

    python benchmarks/dem_throughput.py [--sizes 5000 20000 80000] [--steps 3000]
        [--repeat 3] [--quick] [--json] [--no-paper] [--profile]

All four runs start from the same settled pile (built by numba-dem, written to a
LIGGGHTS data file): disks r = 0.05–0.1 m, ρ = 2170 kg/m³, contact stiffness kn = 1e7,
kt = 2e6 N/m (numba-dem: particle stiffnesses 2e7 / 0.4e7 in series), μ = 0.1, gravity,
a box with base and side walls, `--steps` steps with all contacts active. LIGGGHTS runs
`dimension 2` with `fix enforce2d`, `gran model hooke/stiffness tangential history`;
two ranks split the box in x (`processors * 1 1`). Throughput = particles × steps / loop
time, the median of `--repeat` runs, the four codes interleaved in each repeat (the
machine is shared: compare within one run; the load average is printed).

Bytes per particle-step: the estimated traffic of numba-dem's two sweeps (contacts, then
particles), every array element read or written once per sweep that uses it, the
particle data the contact sweep reads counted once per particle. Memory per particle:
every array of the model (its arrays in the caller's order and the kernels' copies in
cell order) over the particle count; LIGGGHTS's "Memory usage per processor" × ranks
over the particle count. `--json` prints a list of {disks, numba_1, numba_2,
liggghts_1, liggghts_2} (particle-steps/s) instead of the table.

`--profile` adds where each code's time goes, in ns per particle-step (wall clock: run it
on a quiet machine): numba-dem's contact sweep (`pair_forces`), wall contacts, particle
sweep (gather, integration, drift), list builds (one build's time × builds per step) and
the rest (the step loop, thread fork and join), each kernel timed alone on the pile after
the throughput run; LIGGGHTS's own breakdown of that run (Pair, Neigh, Comm, and Modify +
Output + Other: integration, walls, gravity).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numba
import numpy as np
from geoslope_dem.engine.contacts import build_lists
from geoslope_dem.engine.forces import pair_forces, wall_forces
from geoslope_dem.engine.integrate import _advance
from geoslope_dem.engine.model import DemModel, Physics, dem_threads
from geoslope_dem.engine.packing import expand, polygon_walls, random_disks
from geoslope_dem.slope import SlopeRun, build_slope
from geoslope_liggghts.mpi import mpi_env, mpirun_command
from geoslope_liggghts.run import MPIRUN_ARGS

import geoslope

LIGGGHTS = "/usr/bin/liggghts"
SEED = 10007


def settled_pile(n: int) -> tuple[geoslope.ParticleState, float, float]:
    """A box pile of about n disks settled under gravity; returns (state, width, height)."""
    area = n * np.pi * (0.05**2 + 0.05 * 0.1 + 0.1**2) / 3 / 0.82
    width = np.sqrt(2 * area)
    height = area / width
    poly = np.array([[0, 0], [width, 0], [width, height], [0, height]])
    xy, r = random_disks(poly, 0.05, 0.1, 0.18, np.random.default_rng(SEED))
    model = DemModel(xy, r, Physics(), polygon_walls(poly), ["base", "right", "top", "left"])
    expand(model, r)
    model.cycle_to_equilibrium(1e-3, 50_000, desc="settle pile")
    inside = (model.x[:, 0] > 0) & (model.x[:, 0] < width) & (model.x[:, 1] > 0)
    model.remove(inside)  # a disk pushed through a wall during the expansion, if any
    return model.to_state({}), width, height


def numba_rate(state: geoslope.ParticleState, steps: int, threads: int,
               profile: bool = False) -> tuple[float, dict]:
    """(particle-steps/s, profile in ns per particle-step or {}) of numba-dem."""
    model = DemModel.from_state(state, Physics())
    model.threads = threads
    model.cycle(200)  # compiled already; caches hot
    builds = model.rebuilds
    t0 = time.perf_counter()
    model.cycle(steps)
    wall = time.perf_counter() - t0
    n = state.n_particles
    if not profile:
        return n * steps / wall, {}
    builds = (model.rebuilds - builds) / steps
    old = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        parts = _kernel_times(model, min(steps, 300))
    finally:
        numba.set_num_threads(old)
    parts["list builds"] *= builds
    ns = {k: v / n * 1e9 for k, v in parts.items()}
    total = wall / steps / n * 1e9
    return n * steps / wall, ns | {"rest": total - sum(ns.values()), "total": total}


def _kernel_times(model: DemModel, reps: int) -> dict[str, float]:
    """Seconds per call of each kernel of a step, on the model's current lists."""
    model._load()
    k, prm = model._k, model.prm
    pairs, csr, walls, cf = model._pairs, model._csr, model._walls, model._cf
    rolling = bool(k["mur"].max(initial=0.0) > 0.0)
    old = (pairs[0], pairs[1], pairs[3], pairs[4], pairs[5], pairs[6], pairs[7])
    calls = {
        "contacts": lambda: pair_forces(k["x"], k["v"], k["w"], k["rad"], k["mu"], k["mur"],
                                        rolling, *pairs, prm, cf),
        "walls": lambda: wall_forces(k["x"], k["v"], k["w"], k["rad"], model.seg, model.wvel,
                                     walls[0], walls[1], k["fsw"], k["fwall"], prm),
        "particles": lambda: _advance(k["x"], k["v"], k["w"], k["rad"], k["mass"],
                                      k["inertia"], k["free"], model._x_build, pairs, csr,
                                      walls, cf, k["fsw"], k["fwall"], prm, k["f"], k["mom"],
                                      True, rolling),
        "list builds": lambda: build_lists(k["x"], k["rad"], model._ext, model.seg,
                                           model.skin, old),
    }
    out = {}
    for name, call in calls.items():
        count = reps if name != "list builds" else max(reps // 20, 3)
        call()
        t0 = time.perf_counter()
        for _ in range(count):
            call()
        out[name] = (time.perf_counter() - t0) / count
    return out


def traffic(state: geoslope.ParticleState) -> tuple[float, float]:
    """(bytes moved per particle-step, estimated; bytes of memory per particle)."""
    model = DemModel.from_state(state, Physics())
    n = len(model.x)
    # contact sweep, per pair: pi pj, fn written, fs read and written, bonded, nbs sbs, cf
    contact = 16 + 8 + 16 + 1 + 16 + 16
    # particle sweep, per pair (both ends): CSR entry, cf, fs
    gather = 2 * (8 + 16 + 8)
    # particle sweep, per particle: x v w read and written, rad mass inertia free x_build
    # read, f mom written, CSR and wall-CSR pointers; x v w rad and the particle and
    # rolling friction read by the contact sweep
    particle = (2 * (16 + 16 + 8) + 8 + 8 + 8 + 1 + 16 + 16 + 8 + 8 + 8
                + (16 + 16 + 8 + 8 + 8 + 8))
    arrays = [a for a in vars(model).values() if isinstance(a, np.ndarray)]
    arrays += list(model._k.values()) + [model._cf, model._x_build]
    arrays += [a for t in (model._pairs, model._csr, model._walls) for a in t]
    return (particle + len(model.pi) / n * (contact + gather),
            sum(a.nbytes for a in arrays) / n)


LMP_INPUT = """\
atom_style sphere
atom_modify map array
dimension 2
boundary f f p
newton off
communicate single vel yes
processors * 1 1
units si
read_data {data}
neighbor {skin} bin
neigh_modify delay 0
fix m1 all property/global kn peratomtypepair 1 1e7
fix m2 all property/global kt peratomtypepair 1 2e6
fix m3 all property/global gamman peratomtypepair 1 500
fix m4 all property/global gammat peratomtypepair 1 0
fix m5 all property/global coefficientFriction peratomtypepair 1 0.1
pair_style gran model hooke/stiffness tangential history
pair_coeff * *
timestep {dt}
fix gravi all gravity 9.81 vector 0.0 -1.0 0.0
fix wb all wall/gran model hooke/stiffness tangential history primitive type 1 yplane 0.0
fix wl all wall/gran model hooke/stiffness tangential history primitive type 1 xplane 0.0
fix wr all wall/gran model hooke/stiffness tangential history primitive type 1 xplane {width}
fix integr all nve/sphere
fix e2d all enforce2d
thermo {steps}
run 200
run {steps}
"""


def liggghts_run(state: geoslope.ParticleState, width: float, height: float, steps: int,
                 ranks: int, tmp: Path) -> tuple[float, float, dict]:
    """(particle-steps/s, bytes of memory per particle, its time breakdown in ns per
    particle-step) of LIGGGHTS on `ranks` MPI ranks."""
    x, rad, dt = state.xy, state.radius, DemModel.from_state(state, Physics()).dt
    data = tmp / "pile.data"
    if not data.exists():
        lines = [f"{k + 1} 1 {2 * rad[k]:.10g} 2170 {x[k, 0]:.10g} {x[k, 1]:.10g} 0"
                 for k in range(len(x))]
        lo = np.minimum(x.min(axis=0), 0.0) - 0.2
        hi = np.maximum(x.max(axis=0), (width, height)) + 0.2
        data.write_text(f"LIGGGHTS data\n\n{len(x)} atoms\n1 atom types\n\n"
                        f"{lo[0]:.10g} {hi[0]:.10g} xlo xhi\n{lo[1]:.10g} {hi[1]:.10g} ylo yhi\n"
                        "-0.5 0.5 zlo zhi\n\nAtoms\n\n" + "\n".join(lines) + "\n")
    inp = tmp / "in.pile"
    inp.write_text(LMP_INPUT.format(data=data, skin=0.2 * rad.min(), dt=dt, width=width,
                                    steps=steps))
    cmd = mpirun_command(ranks, LIGGGHTS, inp, mpirun_args=MPIRUN_ARGS)
    out = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp, env=mpi_env())
    loops = re.findall(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+)",
                       out.stdout)
    mem = re.findall(r"Memory usage per processor = ([0-9.eE+-]+) Mbytes", out.stdout)
    if out.returncode != 0 or not loops or int(loops[-1][1]) != ranks:
        raise RuntimeError(f"LIGGGHTS failed:\n{out.stdout[-2000:]}\n{out.stderr[-2000:]}")
    t, procs, nsteps, natoms = loops[-1]
    memory = float(mem[-1]) * 2**20 * ranks / int(natoms) if mem else float("nan")
    last = out.stdout[out.stdout.rindex("Loop time of"):]
    parts = {name: float(v) for name, v in
             re.findall(r"^(\w+)\s+time \(%\) = ([0-9.eE+-]+)", last, re.M)}
    per = 1e9 / (int(natoms) * int(nsteps))
    breakdown = {"Pair": parts.get("Pair", 0.0) * per, "Neigh": parts.get("Neigh", 0.0) * per,
                 "Comm": parts.get("Comm", 0.0) * per,
                 "Modify+Other": sum(parts.get(k, 0.0) for k in ("Modify", "Outpt", "Other"))
                 * per, "total": float(t) * per}
    return int(natoms) * int(nsteps) / float(t), memory, breakdown


def measure(n: int, steps: int, repeat: int, profile: bool = False) -> dict:
    """Median throughputs of the four runs on one settled pile of about n disks (and, with
    `profile`, each run's time breakdown from the last repeat)."""
    with dem_threads(None):
        state, width, height = settled_pile(n)
    runs: dict[str, list[float]] = {k: [] for k in ("numba_1", "numba_2", "liggghts_1",
                                                    "liggghts_2")}
    lmem = float("nan")
    profiles: dict[str, dict] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for rep in range(repeat):
            last = profile and rep == repeat - 1
            for t in (1, 2):
                rate, profiles[f"numba_{t}"] = numba_rate(state, steps, t, last)
                runs[f"numba_{t}"].append(rate)
            if shutil.which(LIGGGHTS) and shutil.which("mpirun"):
                for ranks in (1, 2):
                    rate, lmem, profiles[f"liggghts_{ranks}"] = liggghts_run(
                        state, width, height, steps, ranks, Path(tmp))
                    runs[f"liggghts_{ranks}"].append(rate)
    row = {"disks": state.n_particles}
    row.update({k: float(np.median(v)) if v else None for k, v in runs.items()})
    bytes_step, memory = traffic(state)
    return row | {"_bytes": bytes_step, "_memory": memory, "_lmemory": lmem,
                  "_profiles": profiles}


def profile_table(rows: list[dict]) -> str:
    """Where the time goes, ns per particle-step, one line per code and size."""
    lines = []
    for code, keys in (("numba-dem", ("contacts", "walls", "particles", "list builds",
                                      "rest")),
                       ("LIGGGHTS", ("Pair", "Neigh", "Comm", "Modify+Other"))):
        lines.append(f"\n{code}, ns per particle-step (wall clock)")
        lines.append(f"{'disks':>7} {'run':>4} {'total':>7} " + " ".join(f"{k:>12}" for k in keys))
        prefix = "numba_" if code == "numba-dem" else "liggghts_"
        for r in rows:
            for t in (1, 2):
                p = r["_profiles"].get(f"{prefix}{t}")
                if not p:
                    continue
                run = f"{t}{'t' if prefix == 'numba_' else 'r'}"
                lines.append(f"{r['disks']:7d} {run:>4} {p['total']:7.1f} "
                             + " ".join(f"{p[k]:12.1f}" for k in keys))
    return "\n".join(lines)


def table(rows: list[dict]) -> str:
    def ratio(a, b):
        return f"{a / b:6.2f}" if a and b else "   n/a"

    def rate(v):
        return f"{v:10.3g}" if v else f"{'n/a':>10}"

    head = (f"{'disks':>7} {'numba 1t':>10} {'numba 2t':>10} {'LIG 1r':>10} {'LIG 2r':>10} "
            f"{'1t/1r':>6} {'2t/2r':>6} {'2t/1t':>6} {'2r/1r':>6} {'B/p-step':>9} "
            f"{'B/particle':>10} {'LIG B/part':>10}")
    lines = [head]
    for r in rows:
        lines.append(f"{r['disks']:7d} {rate(r['numba_1'])} {rate(r['numba_2'])} "
                     f"{rate(r['liggghts_1'])} {rate(r['liggghts_2'])} "
                     f"{ratio(r['numba_1'], r['liggghts_1'])} "
                     f"{ratio(r['numba_2'], r['liggghts_2'])} "
                     f"{ratio(r['numba_2'], r['numba_1'])} "
                     f"{ratio(r['liggghts_2'], r['liggghts_1'])} {r['_bytes']:9.0f} "
                     f"{r['_memory']:10.0f} {r['_lmemory']:10.0f}")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[5000, 20000, 80000])
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--quick", action="store_true",
                    help="5k and 20k disks, 2000 steps, one repeat, no paper slope (minutes)")
    ap.add_argument("--json", action="store_true", help="print JSON rows, no table")
    ap.add_argument("--no-paper", action="store_true")
    ap.add_argument("--profile", action="store_true",
                    help="also print where each code's time goes (ns per particle-step)")
    ap.add_argument("--paper-bond-factor", type=float, default=3.0,
                    help="bond strength / (c·ℓ) for the paper slope row")
    args = ap.parse_args()
    if args.quick:
        args.sizes, args.steps, args.repeat, args.no_paper = [5000, 20000], 2000, 1, True
    load0 = os.getloadavg()[0]
    rows = [measure(n, args.steps, args.repeat, args.profile) for n in args.sizes]
    load = f"load average {load0:.2f} at the start, {os.getloadavg()[0]:.2f} at the end"
    if args.json:
        print(json.dumps([{k: v for k, v in r.items() if not k.startswith("_")}
                          for r in rows]))
        print(load, file=sys.stderr)
        return
    print(f"\nparticle-steps/s, median of {args.repeat} ({args.steps} steps); {load}\n")
    print(table(rows))
    if args.profile:
        print(profile_table(rows))
    if not args.no_paper:
        t0 = time.perf_counter()
        state = build_slope(geoslope.slope_scene(), SEED,
                            SlopeRun(bond_factor=args.paper_bond_factor))
        wall = time.perf_counter() - t0
        p = state.provenance
        print(f"\npaper slope (default scene, bond strength {args.paper_bond_factor:g} × c·ℓ): "
              f"{state.n_particles} disks, {p['settle_steps'] + p['equilibrium_steps']} steps "
              f"after expansion, ratio {p['unbalanced_ratio']:.2e}, "
              f"{p['bonds_broken']}/{p['bonds_installed']} bonds broken, max displacement "
              f"{p['max_displacement_after_wall_removal_m'] * 1e3:.1f} mm (p95 "
              f"{p['p95_displacement_after_wall_removal_m'] * 1e3:.1f} mm): "
              f"{wall:.1f} s wall-clock")


if __name__ == "__main__":
    main()
