"""The minimum FS against the depth of a dry tension crack (docs/validation.md, "Plausibility").

    python benchmarks/crack_depth.py [--methods bishop spencer] [--depths 0 0.1 ... 0.8]
    python benchmarks/crack_depth.py --packing [--depths 0 0.25 ... 1.95]

A 2 m slope at 45° (c 5 kPa, φ 20°, γ 18 kN/m³; Rankine's tension zone 0.79 m), 21 × 21
centres × 41 radii: per depth d, the circles that cut the slope and each method's minimum
over them with the crack at d alone (``tension_crack_steps`` 0) and the least over the
depths k·H/K up to d (the scene's default K, `Scene.crack_depths`), with the CPU time of
each. One table; the crack depth is refused past Rankine's depth, so the depths stop there.

``--packing``: the committed small packing (tests/data/slope_small.h5, 2 m at 60°, c 20 kPa,
φ 15°) with the tests' small study (its grid circles and the graph method's circle search,
run without a crack), the graph method (weights and strength reduction, `analyse`) and
Bishop on those circles, at d alone and the least ≤ d, with their CPU times.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import numpy as np
from geoslope_lem.methods import Solver, evaluate_surfaces

import geoslope
from geoslope.study.checks import critical_crack_depth

MATERIAL = geoslope.Material(unit_weight=18e3, cohesion=5e3, friction_angle=20.0)


def scene(depth: float, **kw) -> geoslope.Scene:
    return geoslope.slope_scene(height=2.0, angle=45.0, toe=(2.0, 1.0), width=10.0,
                                material=MATERIAL, tension_crack_depth=depth, **kw)


def timed(f, *args) -> tuple[float, float]:
    """(f(*args) as a float, its CPU time in s)."""
    t0 = time.process_time()
    out = float(f(*args))
    return out, time.process_time() - t0


def least(sc: geoslope.Scene, circles: list, method: str) -> tuple[float, float]:
    """(the method's minimum FS over `circles`, its CPU time in s)."""
    return timed(lambda: np.nanmin(evaluate_surfaces(sc, circles, Solver(method))[0]))


def packing_table(depths: list[float]) -> None:
    """The `--packing` table (module docstring)."""
    from geoslope.study.config import parse_study
    from geoslope.study.run import analyse, run_study

    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from tests.small_study import small_study

    res = run_study(parse_study(small_study(), Path("crack_depth.yaml")))
    v, scene = res.study.variants[0], res.study.scene
    print(f"{len(res.surfaces)} circles")
    print("| d (m) | depths | graph at d | graph least ≤ d | Bishop at d | Bishop least ≤ d "
          "| graph CPU s at d / least | Bishop CPU s at d / least |")
    print("|---|---|---|---|---|---|---|---|")
    for z in depths:
        row = []
        for k in (0, scene.tension_crack_steps):
            sc = dataclasses.replace(scene, tension_crack_depth=z, tension_crack_steps=k)
            row.append((timed(lambda sc=sc: analyse(v, res.state, sc, res.surfaces,
                                                    res.sequences, res.graph.n_vertices,
                                                    v.reduction).fs_min),
                        least(sc, res.surfaces, "bishop")))
        (g0, b0), (g1, b1) = row
        n = len(dataclasses.replace(scene, tension_crack_depth=z).crack_depths())
        print(f"| {z:g} | {n} | {g0[0]:.3f} | {g1[0]:.3f} | {b0[0]:.3f} | {b1[0]:.3f} | "
              f"{g0[1]:.2f} / {g1[1]:.2f} | {b0[1]:.2f} / {b1[1]:.2f} |", flush=True)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--methods", nargs="+", default=["bishop", "spencer"])
    p.add_argument("--depths", type=float, nargs="+")
    p.add_argument("--packing", action="store_true", help="the small packing's table")
    args = p.parse_args()
    if args.packing:
        packing_table(args.depths or [0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 1.95])
        return
    args.depths = args.depths or [round(z, 2) for z in np.arange(0.0, 0.85, 0.1)]
    circles = [geoslope.CircularSurface((cx, cy), r) for cx in np.linspace(1, 6, 21)
               for cy in np.linspace(3.2, 8, 21) for r in np.linspace(0.5, 8, 41)]
    print(f"Rankine's tension zone: {critical_crack_depth(MATERIAL):.3f} m")
    evaluate_surfaces(scene(0.0), circles[:2], Solver())  # compiles the kernels
    cols = [f"{m} {how}" for m in args.methods for how in ("at d", "least ≤ d")]
    print("| crack depth d (m) | depths tried | circles | " + " | ".join(cols)
          + " | CPU s at d / least |")
    print("|---|---|---|" + "---|" * len(cols) + "---|")
    for z in args.depths:
        sc, fixed = scene(z), scene(z, tension_crack_steps=0)
        cut = [c for c in circles if c.cuts(sc)]
        runs = [(least(fixed, cut, m), least(sc, cut, m)) for m in args.methods]
        fs = " | ".join(f"{a[0]:.3f} | {b[0]:.3f}" for a, b in runs)
        cpu = f"{sum(a[1] for a, _ in runs):.1f} / {sum(b[1] for _, b in runs):.1f}"
        print(f"| {z:g} | {len(sc.crack_depths())} | {len(cut)} | {fs} | {cpu} |", flush=True)


if __name__ == "__main__":
    main()
