"""Parity of the `liggghts-run` route with the numba-dem route on the paper case's scene.

    python benchmarks/liggghts_parity.py [--seeds 1 2 3] [--rmin 0.1 --rmax 0.2]
        [--ranks 2] [--routes numba-dem liggghts-run] [--out DIR]

Each route runs ``geoslope run`` in a subprocess, on the same scene, surfaces, sequences,
method (the default, mohr-coulomb) and reduction, with Bishop as the only reference:
numba-dem from configs/paper-case.yaml (at the full size its calibrated source; at another
size the cohesion rule with bond factor 3, `calibrate: false`: a calibration is per size),
liggghts-run from configs/paper-case-liggghts.yaml on `--ranks` MPI ranks. The table: route,
seed, particles, the searched graph FS, Bishop's FS, wall and CPU time of the run (s; CPU of
the process and its children: the DEM ranks too). The machine may be shared: the load
average is printed.
"""

from __future__ import annotations

import argparse
import os
import re
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = {"numba-dem": ROOT / "configs" / "paper-case.yaml",
           "liggghts-run": ROOT / "configs" / "paper-case-liggghts.yaml"}
FULL = (0.05, 0.1)
"""The paper case's radii (m): numba-dem keeps its calibration only at this size."""


def overrides(route: str, seed: int, rmin: float, rmax: float, ranks: int) -> list[str]:
    """``--set`` items of one run."""
    items = [f"seed={seed}", f"source.rmin={rmin}", f"source.rmax={rmax}",
             "references=[{plugin: bishop}]", "outputs.figures=false",
             "outputs.overlay=bishop"]
    if route == "liggghts-run":
        items.append(f"source.ranks={ranks}")
    elif (rmin, rmax) != FULL:
        items += ["source.calibrate=false", "source.bond_rule=cohesion",
                  "source.bond_factor=3.0"]
    return [x for item in items for x in ("--set", item)]


def run(route: str, seed: int, args: argparse.Namespace) -> dict:
    """One study run; its row of the table."""
    out = Path(args.out) / f"{route}-{seed}"
    cmd = [sys.executable, "-m", "geoslope.cli", "run", str(CONFIGS[route]), "-o", str(out),
           *overrides(route, seed, args.rmin, args.rmax, args.ranks)]
    env = {**os.environ, "GEOSLOPE_PROGRESS": "lines", "NUMBA_NUM_THREADS": str(args.ranks)}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=ROOT)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise RuntimeError(f"{route} seed {seed} failed:\n{proc.stderr[-3000:]}")
    graph = re.search(r"^graph: main +([\d.]+)", proc.stdout, re.M)
    bishop = re.search(r"^reference: bishop +([\d.]+)", proc.stdout, re.M)
    particles = re.search(r"source done in [\d.]+ s: (\d+) particles", proc.stderr)
    return {"route": route, "seed": seed, "particles": int(particles.group(1)),
            "graph": float(graph.group(1)), "bishop": float(bishop.group(1)), "wall": wall,
            "cpu": (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)}


def table(rows: list[dict]) -> str:
    lines = [f"{'route':<13} {'seed':>4} {'particles':>9} {'graph FS':>8} {'Bishop':>7} "
             f"{'wall s':>7} {'CPU s':>7}"]
    lines += [f"{r['route']:<13} {r['seed']:>4} {r['particles']:>9} {r['graph']:8.3f} "
              f"{r['bishop']:7.3f} {r['wall']:7.0f} {r['cpu']:7.0f}" for r in rows]
    routes = dict.fromkeys(r["route"] for r in rows)
    means = {k: sum(r["graph"] for r in rows if r["route"] == k)
             / sum(r["route"] == k for r in rows) for k in routes}
    lines += [f"{k:<13} mean graph FS {v:.3f}" for k, v in means.items()]
    if len(means) == 2:
        a, b = means.values()
        lines.append(f"difference of the means: {100 * (b / a - 1):+.1f} %")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--rmin", type=float, default=0.1)
    ap.add_argument("--rmax", type=float, default=0.2)
    ap.add_argument("--ranks", type=int, default=2, help="MPI ranks / Numba threads")
    ap.add_argument("--routes", nargs="+", default=list(CONFIGS), choices=list(CONFIGS))
    ap.add_argument("--out", default="results/liggghts-parity")
    args = ap.parse_args()
    load0 = os.getloadavg()[0]
    rows = [run(route, seed, args) for route in args.routes for seed in args.seeds]
    print(f"radii {args.rmin}-{args.rmax} m; load average {load0:.2f} at the start, "
          f"{os.getloadavg()[0]:.2f} at the end\n")
    print(table(rows))


if __name__ == "__main__":
    main()
