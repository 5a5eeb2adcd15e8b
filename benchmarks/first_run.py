"""A study's first run on a fresh clone: cold Numba cache, no calibration cache.

    python benchmarks/first_run.py [--study configs/paper-case.yaml] [--repo .]
                                   [--keep DIR] [--warm]

Clones the repository's committed HEAD (`--repo`) into a temporary folder, then runs
``geoslope run STUDY`` from the clone with ``NUMBA_CACHE_DIR`` and ``XDG_CACHE_HOME``
empty (the shipped calibration is what a fresh install has) and the process tracer of
``benchmarks/compile_trace`` on ``PYTHONPATH``: every Numba compilation (only cache misses
compile) and every stage line of every process, the study's and its spawned workers'.
Prints one row a stage of the study's process (wall, CPU and compile CPU seconds, the
functions compiled), one row a worker process, the end to end wall and CPU (every process)
and the load average before and after, then the functions whose compilation cost most.
``--warm`` runs the study a second time on the same caches, for the warm figures. Run it
on a quiet machine: the load is in the table.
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
from collections import defaultdict
from pathlib import Path

from geoslope.io.tables import text_table

TRACER = Path(__file__).resolve().parent / "compile_trace"


def _records(trace: Path) -> dict[int, list[dict]]:
    """Trace records by process id, in time order."""
    out = {}
    for f in trace.glob("*.jsonl"):
        out[int(f.stem)] = [json.loads(line) for line in f.read_text().splitlines()]
    return out


def _compiles(recs: list[dict], t0: float = -1.0, t1: float = float("inf")) -> list[dict]:
    """The outermost compilations that ended in [t0, t1] (their callees' included)."""
    return [r for r in recs if r["kind"] == "compile" and r["depth"] == 0 and t0 <= r["t"] <= t1]


def _stage_rows(recs: list[dict]) -> list[dict]:
    """One row a stage of the study's process, from its stage lines (``name ...`` to
    ``name done in``): wall, CPU, compile CPU, functions compiled."""
    notes = [r for r in recs if r["kind"] == "note"]
    rows, start = [], None
    prev = recs[0]
    for r in notes:
        msg = r["message"]
        if msg.endswith(" ..."):
            start = (msg[:-4], r)
        elif start is not None and msg.startswith(f"{start[0]} done in"):
            name, s = start
            c = _compiles(recs, s["t"], r["t"])
            rows.append({"stage": name, "wall s": f"{r['t'] - s['t']:.1f}",
                         "CPU s": f"{r['cpu'] - s['cpu']:.1f}",
                         "compile CPU s": f"{sum(x['inclusive_cpu'] for x in c):.1f}",
                         "compiled": len(c), "before it, CPU s": f"{s['cpu'] - prev['cpu']:.1f}"})
            prev, start = r, None
    end = recs[-1]
    c = _compiles(recs, prev["t"])
    rows.append({"stage": "(the rest: figures, files)", "wall s": f"{end['t'] - prev['t']:.1f}",
                 "CPU s": f"{end['cpu'] - prev['cpu']:.1f}",
                 "compile CPU s": f"{sum(x['inclusive_cpu'] for x in c):.1f}",
                 "compiled": len(c), "before it, CPU s": ""})
    return rows


def _worker_rows(by_pid: dict[int, list[dict]], main: int) -> list[dict]:
    """One row a spawned process (its multiprocessing name): its life, CPU, compile CPU."""
    rows = []
    for pid, recs in sorted(by_pid.items()):
        if pid == main or not recs:
            continue
        name = recs[-1].get("name") or "(ended without exit)"
        c = _compiles(recs)
        rows.append({"process": name, "pid": pid,
                     "wall s": f"{recs[-1]['t'] - recs[0]['t']:.1f}",
                     "CPU s": f"{recs[-1]['cpu']:.1f}",
                     "compile CPU s": f"{sum(x['inclusive_cpu'] for x in c):.1f}",
                     "compiled": len(c)})
    return rows


def _top_functions(by_pid: dict[int, list[dict]], n: int = 15) -> list[dict]:
    """The functions whose own compilation (callees' apart) cost most CPU, over every
    process and signature."""
    cost, count, procs = defaultdict(float), defaultdict(int), defaultdict(set)
    for pid, recs in by_pid.items():
        for r in recs:
            if r["kind"] == "compile":
                cost[r["function"]] += r["exclusive_cpu"]
                count[r["function"]] += 1
                procs[r["function"]].add(pid)
    top = sorted(cost, key=cost.get, reverse=True)[:n]
    return [{"function": f, "own compile CPU s": f"{cost[f]:.1f}", "compilations": count[f],
             "processes": len(procs[f])} for f in top]


def run_once(clone: Path, study: Path, folder: Path, caches: Path, label: str) -> dict:
    """One traced `geoslope run` of `study` from `clone` on the caches under `caches`."""
    trace = folder / f"trace-{label}"
    trace.mkdir(parents=True)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(map(str, (TRACER, clone,
                                                                 clone / "plugins"))),
           "NUMBA_CACHE_DIR": str(caches / "numba"), "XDG_CACHE_HOME": str(caches / "xdg"),
           "GEOSLOPE_TRACE_DIR": str(trace), "MPLBACKEND": "Agg"}
    load0 = os.getloadavg()[0]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "geoslope.cli", "run", str(study), "-o",
                           str(folder / f"out-{label}")], cwd=clone, env=env,
                          stderr=subprocess.PIPE, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    (folder / f"{label}.log").write_text(proc.stderr)
    if proc.returncode:
        sys.exit(f"{label} run failed (exit {proc.returncode}); its log: {folder}/{label}.log")
    by_pid = _records(trace)
    main = min(by_pid, key=lambda p: by_pid[p][0]["t"])
    return {"label": label, "wall": wall, "load": (load0, os.getloadavg()[0]),
            "cpu": (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime),
            "stages": _stage_rows(by_pid[main]), "workers": _worker_rows(by_pid, main),
            "top": _top_functions(by_pid), "compile": sum(
                r["inclusive_cpu"] for recs in by_pid.values() for r in _compiles(recs))}


def _table(rows: list[dict]) -> str:
    return text_table([list(rows[0]), *([str(v) for v in r.values()] for r in rows)], rule=True)


def report(run: dict) -> None:
    print(f"\n## {run['label']}: {run['wall']:.1f} s wall, {run['cpu']:.1f} s CPU in every "
          f"process ({run['compile']:.1f} s of it compiling), load average "
          f"{run['load'][0]:.2f} before, {run['load'][1]:.2f} after\n")
    print(_table(run["stages"]))
    if run["workers"]:
        print()
        print(_table(run["workers"]))
    if run["top"]:
        print("\nthe costliest compilations (own CPU, callees apart):")
        print(_table(run["top"]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", default="configs/paper-case.yaml",
                    help="the study, relative to the repository")
    ap.add_argument("--repo", default=str(Path(__file__).resolve().parents[1]))
    ap.add_argument("--keep", help="work in this (new) folder and keep it")
    ap.add_argument("--warm", action="store_true", help="then run again on the warm caches")
    args = ap.parse_args()
    folder = Path(args.keep or tempfile.mkdtemp(prefix="geoslope-first-run-"))
    folder.mkdir(parents=True, exist_ok=not args.keep)
    clone = folder / "repo"
    subprocess.run(["git", "clone", "-q", args.repo, str(clone)], check=True)
    commit = subprocess.run(["git", "-C", str(clone), "rev-parse", "--short", "HEAD"],
                            check=True, capture_output=True, text=True).stdout.strip()
    study = clone / args.study
    print(f"commit {commit}, {os.cpu_count()} cores, study {args.study}, in {folder}")
    report(run_once(clone, study, folder, folder / "caches", "cold"))
    if args.warm:
        report(run_once(clone, study, folder, folder / "caches", "warm"))


if __name__ == "__main__":
    main()
