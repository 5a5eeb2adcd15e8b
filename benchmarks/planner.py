"""The planner against the full model (issue 13): same study, same run, FS and wall time.

    python benchmarks/planner.py [STUDY.yaml] [-o DIR] [--target-error E] [--no-warm]
        [--measurements FILE ...] [--set KEY.PATH=VALUE ...]

Runs ``geoslope run STUDY`` (default configs/paper-case.yaml) three times in this process:
a warm-up full run (Numba and calibration caches; its time is reported as "cold"), the full
run, then the planned run (``resolution: auto`` at ``--target-error``, default 0.02; the full
run's results.h5 is its measured full run, `planner.measurements`, for the expected time).
Prints per run the particles, surfaces scored, graph FS, each reference's FS and the wall
time (end to end, the plan included) with its stages; then the planned run's FS against the
full run's (relative difference) and its share of the full run's time, and the plan's
expected time and error beside what was measured. ``--no-warm`` skips the warm-up;
``--measurements`` adds measured runs for the plan (a ``speed_accuracy.csv`` of `geoslope
chart` on the study: the particle size and the limit-equilibrium searches by measured
convergence).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

from geoslope import load_results
from geoslope.cli import main as geoslope
from geoslope.io.tables import text_table
from geoslope.study.config import set_item

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "configs" / "paper-case.yaml"


def _run(study: Path, out: Path, sets: list[str]) -> tuple[float, dict]:
    args = ["-q", "run", str(study), "-o", str(out)]
    for s in sets:
        args += ["--set", s]
    t0 = time.perf_counter()
    code = geoslope(args)
    seconds = time.perf_counter() - t0
    if code:
        raise SystemExit(f"geoslope run failed ({code}): {' '.join(args)}")
    r = load_results(out / "results.h5")
    counts = json.loads(r.attrs["counts"])
    return seconds, {"fs": float(r.fs_min), "counts": counts, "timings": dict(r.timings),
                     "refs": {n: float(g["fs_min"]) for n, g in r.references.items()}}


def _plan_attrs(path: Path) -> dict:
    import h5py

    with h5py.File(path) as h5:
        if "plan" not in h5:
            return {}
        return {k: (json.loads(v) if isinstance(v, str) and v[:1] in "[{n" else v)
                for k, v in h5["plan"].attrs.items() if k != "text"}


def _pct(a: float, b: float) -> str:
    return f"{100 * (a / b - 1):+.2f} %" if math.isfinite(a) and math.isfinite(b) else "—"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("study", nargs="?", type=Path, default=PAPER)
    ap.add_argument("-o", "--output", type=Path, default=ROOT / "results" / "planner")
    ap.add_argument("--target-error", type=float, default=0.02)
    ap.add_argument("--no-warm", action="store_true")
    ap.add_argument("--measurements", nargs="+", type=Path, default=[], metavar="FILE",
                    help="more planner.measurements, e.g. a speed_accuracy.csv of this study")
    ap.add_argument("--set", action="append", default=[], metavar="KEY.PATH=VALUE")
    args = ap.parse_args(argv)
    out = args.output
    runs: dict[str, tuple[float, dict]] = {}
    if not args.no_warm:
        runs["full, cold (warm-up)"] = _run(args.study, out / "warm", args.set)
    runs["full"] = _run(args.study, out / "full", args.set)
    planned_sets = args.set + ["resolution=auto", f"target_error={args.target_error!r}"]
    measured = [str(p.resolve()) for p in args.measurements] + [str(out / "full" /
                                                                    "results.h5")]
    planned_sets.append(set_item("planner.measurements", measured))
    runs["planned"] = _run(args.study, out / "planned", planned_sets)
    refs = list(runs["full"][1]["refs"])
    head = ["run", "particles", "surfaces", "graph FS", *refs, "seconds", "stages (s)"]
    cells = [head]
    for name, (sec, r) in runs.items():
        cells.append([name, str(r["counts"].get("particles", "—")), str(r["counts"]["surfaces"]),
                      f"{r['fs']:.4f}", *(f"{r['refs'].get(n, math.nan):.4f}" for n in refs),
                      f"{sec:.1f}", ", ".join(f"{k} {v:.1f}" for k, v in r["timings"].items())])
    print(text_table(cells, rule=True))
    (ts, p), (tf, f) = runs["planned"], runs["full"]
    print(f"\nplanned against full (target_error {args.target_error:g}): graph FS "
          f"{_pct(p['fs'], f['fs'])}, " + ", ".join(f"{n} {_pct(p['refs'][n], f['refs'][n])}"
                                                    for n in refs)
          + f"; time {ts:.1f} s of {tf:.1f} s = {ts / tf:.2f} of the full run's")
    plan = _plan_attrs(out / "planned" / "results.h5")
    if plan:
        exp = plan.get("expected_seconds")
        print(f"the plan expected {exp:.1f} s" if isinstance(exp, float) else
              "the plan gave no expected time (no measured full run)", end="")
        errs = plan.get("expected_error") or {}
        print("; expected error " + ", ".join(f"{m} ≤ {100 * e:.2f} %" for m, e in errs.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
