"""The graph method's circle search on a saved packing: grid minimum against searched minimum.

    python benchmarks/graph_search.py [--study configs/paper-case.yaml]
                                      [--state /path/to/state.h5]

Runs the study's graph method (its own weights, reduction) on the saved packing (a
``state.h5`` of a run: no DEM), with Bishop as the only reference, on two starting sets:
the study's circle grid and the default grid of the circular generator (no ``centers`` /
``radii``: placed from the scene, off Bishop's critical circle). Each row: the starting
set's size, its minimum graph FS, the searched minimum, the circles the search scored,
its seconds, Bishop's FS of the graph's grid-critical and searched-critical circle, and
Bishop's own search. The search is timed after a warm-up run (Numba compiled).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import yaml

from geoslope.io.tables import text_table
from geoslope.runtime.progress import configure
from geoslope.study.config import parse_study
from geoslope.study.run import run_study


def study_text(path: Path, state: Path, default_grid: bool) -> str:
    """The study of `path` on the packing `state`, Bishop its only reference."""
    cfg = yaml.safe_load(path.read_text(encoding="utf-8"))
    cfg["source"] = {"plugin": "state-file", "path": str(state)}
    cfg["references"] = [{"plugin": "bishop"}]
    cfg["outputs"] = {"figures": False}
    if default_grid:
        cfg["surfaces"] = {"plugin": "circular"}
    return yaml.safe_dump(cfg, sort_keys=False)


def row(label: str, res) -> dict:
    v, bishop = res.variants[0], res.references["bishop"]
    grid = ~res.searched
    fs_grid = np.where(grid & v.slid, v.fs, np.nan)
    k_grid = int(np.nanargmin(fs_grid))
    return {"starting set": label, "circles": int(grid.sum()),
            "grid FS": f"{fs_grid[k_grid]:.4f}", "searched FS": f"{v.fs_min:.4f}",
            "change": f"{v.fs_min / fs_grid[k_grid] - 1:+.2%}",
            "evaluations": int(res.searched.sum()), "search s": f"{res.timings['search']:.1f}",
            "Bishop, grid-critical": f"{bishop.fs[k_grid]:.4f}",
            "Bishop, searched-critical": f"{bishop.fs[v.critical]:.4f}",
            "Bishop search": f"{bishop.fs_min:.4f}",
            "searched circle": "({:.3f}, {:.3f}) r {:.3f}".format(*res.surfaces[v.critical].params)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", default="configs/paper-case.yaml")
    ap.add_argument("--state", default="/work/runs/baseline/state.h5")
    args = ap.parse_args()
    configure("quiet")
    rows = []
    for label, default in (("study grid", False), ("default grid", True)):
        text = study_text(Path(args.study), Path(args.state), default)
        study = parse_study(text, Path(args.study).resolve())
        if not rows:
            run_study(parse_study(text, Path(args.study).resolve(),
                                  ["search.max_evaluations=5"]))  # compiles the kernels
        t0 = time.perf_counter()
        res = run_study(study)
        print(f"{label}: {time.perf_counter() - t0:.1f} s in all", flush=True)
        rows.append(row(label, res))
    print(text_table([list(rows[0]), *[[str(x) for x in r.values()] for r in rows]],
                     markdown=True))


if __name__ == "__main__":
    main()
