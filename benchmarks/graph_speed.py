"""Speed of the void-graph build and of the edge-sequence search.

Run: ``python benchmarks/graph_speed.py [--circles 2000] [--state paper_state.h5]``

Packings: the settled DEM fixture ``tests/data/slope_small.h5`` (~1,000 disks,
2 m slope) and the paper slope filled with a hexagonal lattice of r = 0.08 m
(~4,800 disks). Circles: a grid of centres, radii through the toe plus larger
ones, sized to give about the requested count. Kernels are compiled (and
cached) by a warm-up call first; times are wall-clock, best of ``--repeat``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

import geoslope
from geoslope.method.path_search import trace_sequences

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def best_of(repeat: int, fn):
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def circles(scene: geoslope.Scene, n: int) -> list[geoslope.SlipSurface]:
    """n circles: a grid of centres above the slope face refined until at least n of its
    circles (through the toe plus 9 larger) cut the slope, then n of them evenly picked."""
    import logging

    from geoslope_surfaces.plugin import Circular

    logging.getLogger("geoslope_surfaces").setLevel(logging.WARNING)
    h = scene.height
    x0, x1 = scene.toe[0] - 0.5 * h, scene.crest[0] + 0.2 * h
    y0, y1 = scene.crest[1] + 0.1 * h, scene.crest[1] + 1.0 * h
    per_axis = 4
    while True:
        gen = Circular(Circular.Params(
            centers={"x": [x0, x1, (x1 - x0) / (per_axis - 1)],
                     "y": [y0, y1, (y1 - y0) / (per_axis - 1)]},
            radii={"through_toe": True, "extra": 9, "step": 0.04 * h}))
        surfaces = gen.generate(scene, None)
        if len(surfaces) >= n:
            pick = np.linspace(0, len(surfaces) - 1, n).round().astype(int)
            return [surfaces[k] for k in pick]
        per_axis += 1


def packings(extra: str | None):
    from tests.graph.packings import slope_lattice

    if extra:
        yield f"{Path(extra).name} (paper scene)", geoslope.ParticleState.load(extra), \
            geoslope.slope_scene()

    fixture = ROOT / "tests" / "data" / "slope_small.h5"
    if fixture.exists():
        scene = geoslope.slope_scene(height=2.0, angle=60.0, toe=(1.5, 1.0), width=9.0, base=0.0)
        yield "DEM fixture slope_small.h5", geoslope.ParticleState.load(fixture), scene
    state, scene = slope_lattice(0.08)
    yield "paper slope, hex lattice r=0.08", state, scene


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--circles", type=int, default=2000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--state", help="an extra HDF5 state of the paper slope (e.g. a DEM run)")
    args = ap.parse_args()
    from geoslope_graph.plugin import VoidCells

    builder = VoidCells()
    rows = []
    for label, state, scene in packings(args.state):
        surfaces = circles(scene, args.circles)
        trace_sequences(builder.build(state), state, scene, surfaces[:2])  # warm-up / compile
        t_graph, graph = best_of(args.repeat, lambda s=state: builder.build(s))
        t_seq, seqs = best_of(args.repeat, lambda g=graph, s=state, sc=scene, su=surfaces:
                              trace_sequences(g, s, sc, su))
        valid = sum(q.valid for q in seqs)
        rows.append((label, state.n_particles, state.n_contacts, graph.n_vertices, t_graph,
                     len(surfaces), valid, t_seq, len(surfaces) / t_seq))
    head = ("packing", "disks", "contacts", "cells", "graph s", "circles", "valid",
            "sequences s", "surfaces/s")
    print(" | ".join(head))
    print(" | ".join("---" for _ in head))
    for r in rows:
        print(f"{r[0]} | {r[1]} | {r[2]} | {r[3]} | {r[4]:.3f} | {r[5]} | {r[6]} | {r[7]:.3f} | "
              f"{r[8]:.0f}")


if __name__ == "__main__":
    main()
