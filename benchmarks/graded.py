"""A graded packing against the uniform one (docs/planner.md item 4): same study, same run.

    python benchmarks/graded.py [STUDY.yaml] [-o DIR] [--seeds 1 2 3] [--dem-seeds 1]
        [--set KEY.PATH=VALUE ...]

For each seed, runs ``geoslope run STUDY`` (default configs/paper-case.yaml) with the
study's uniform packing and with the graded one the planner proposes (`geoslope plan`: fine
within the domain margin of the candidate surfaces, ``planner.coarse_factor`` × coarser
beyond). The seeds of ``--dem-seeds`` keep the study's references; the others run Bishop
only (the graph method and Bishop on its critical circle). Prints per run the particles
(fine / transition / coarse), the graph FS, Bishop's FS on the graph's critical circle, the
DEM references' FS, the stage times; then the graded runs against the uniform ones (mean
and spread of the relative differences over the seeds). The results.h5 of a seed's uniform
and graded runs are what ``planner.measurements`` reads to plan the graded packing.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path

import h5py
import numpy as np

from geoslope.cli import main as geoslope
from geoslope.io.tables import text_table
from geoslope.study.config import load_study, set_item
from geoslope.study.planner import make_plan

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "configs" / "paper-case.yaml"


def _run(study: Path, out: Path, sets: list[str]) -> dict:
    args = ["-q", "run", str(study), "-o", str(out), "--set", "outputs.figures=false"]
    for s in sets:
        args += ["--set", s]
    t0 = time.perf_counter()
    if geoslope(args):
        raise SystemExit(f"geoslope run failed: {' '.join(args)}")
    seconds = time.perf_counter() - t0
    with h5py.File(out / "results.h5") as h5:
        fs = h5["surfaces/fs"][:]
        k = int(np.nanargmin(fs))
        prov = json.loads(h5["state"].attrs["provenance"])
        return {"seconds": seconds, "graph": float(fs[k]),
                "bishop": float(h5["references/bishop/fs"][k]),
                "refs": {n: float(g.attrs["fs_min"]) for n, g in h5["references"].items()
                         if "factor" in g},
                "particles": json.loads(h5.attrs["counts"])["particles"],
                "grading": prov.get("grading"),
                "timings": {k: float(v) for k, v in h5["timings"].attrs.items()}}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("study", nargs="?", type=Path, default=PAPER)
    ap.add_argument("-o", "--output", type=Path, default=ROOT / "results" / "graded")
    ap.add_argument("--seeds", nargs="+", type=int, default=[1, 2, 3])
    ap.add_argument("--dem-seeds", nargs="*", type=int, default=[1])
    ap.add_argument("--set", action="append", default=[], metavar="KEY.PATH=VALUE")
    args = ap.parse_args(argv)
    plan = make_plan(load_study(args.study, args.set))
    if plan.grading is None:
        raise SystemExit(f"the planner proposes no graded packing: {plan.grading_note}")
    graded = set_item("source.grading", plan.grading)
    print(plan.grading_note)
    runs: dict[tuple[str, int], dict] = {}
    for seed in args.seeds:
        sets = [*args.set, f"seed={seed}"]
        if seed not in args.dem_seeds:
            sets += ["references=[{plugin: bishop}]", "outputs.overlay=bishop"]
        for kind, extra in (("uniform", []), ("graded", [graded])):
            runs[kind, seed] = _run(args.study, args.output / f"{kind}{seed}", sets + extra)
    refs = sorted({n for r in runs.values() for n in r["refs"]})
    cells = [["run", "seed", "particles (fine/trans./coarse)", "graph FS", "Bishop on it",
              *refs, "seconds", "stages (s)"]]
    for (kind, seed), r in runs.items():
        g = r["grading"]
        parts = f" ({g['fine_particles']}/{g['transition_particles']}/" \
                f"{g['coarse_particles']})" if g else ""
        cells.append([kind, str(seed), f"{r['particles']:,}{parts}", f"{r['graph']:.4f}",
                      f"{r['bishop']:.4f}", *(f"{r['refs'][n]:.4f}" if n in r["refs"] else "—"
                                              for n in refs),
                      f"{r['seconds']:.1f}",
                      ", ".join(f"{k} {v:.1f}" for k, v in r["timings"].items())])
    print(text_table(cells, rule=True))
    for what in ("graph", "bishop", *refs, "seconds", "particles"):
        d = [(runs["graded", s][what] if what in runs["graded", s] else
              runs["graded", s]["refs"].get(what, math.nan)) /
             (runs["uniform", s][what] if what in runs["uniform", s] else
              runs["uniform", s]["refs"].get(what, math.nan)) - 1.0 for s in args.seeds]
        d = [x for x in d if math.isfinite(x)]
        if d:
            sd = f" ± {100 * statistics.stdev(d):.2f}" if len(d) > 1 else ""
            print(f"graded against uniform, {what}: {100 * statistics.mean(d):+.2f}{sd} % "
                  f"({len(d)} seed{'s' if len(d) > 1 else ''}: "
                  + ", ".join(f"{100 * x:+.2f}" for x in d) + ")")
    return 0


if __name__ == "__main__":
    sys.exit(main())
