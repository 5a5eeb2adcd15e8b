"""The minimum FS against the depth of a dry tension crack (docs/validation.md, "Plausibility").

    python benchmarks/crack_depth.py [--methods bishop spencer] [--depths 0 0.1 ... 0.8]

A 2 m slope at 45° (c 5 kPa, φ 20°, γ 18 kN/m³; Rankine's tension zone 0.79 m), 21 × 21
centres × 41 radii: per depth d, the circles that cut the slope and each method's minimum
over them with the crack at d alone (``tension_crack_steps`` 0) and the least over the
depths k·H/K up to d (the scene's default K, `Scene.crack_depths`), with the CPU time of
each. One table; the crack depth is refused past Rankine's depth, so the depths stop there.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from geoslope_lem.methods import Solver, evaluate_surfaces

import geoslope
from geoslope.study.checks import critical_crack_depth

MATERIAL = geoslope.Material(unit_weight=18e3, cohesion=5e3, friction_angle=20.0)


def scene(depth: float, **kw) -> geoslope.Scene:
    return geoslope.slope_scene(height=2.0, angle=45.0, toe=(2.0, 1.0), width=10.0,
                                material=MATERIAL, tension_crack_depth=depth, **kw)


def least(sc: geoslope.Scene, circles: list, method: str) -> tuple[float, float]:
    """(the method's minimum FS over `circles`, its CPU time in s)."""
    t0 = time.process_time()
    fs = np.nanmin(evaluate_surfaces(sc, circles, Solver(method))[0])
    return float(fs), time.process_time() - t0


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--methods", nargs="+", default=["bishop", "spencer"])
    p.add_argument("--depths", type=float, nargs="+",
                   default=[round(z, 2) for z in np.arange(0.0, 0.85, 0.1)])
    args = p.parse_args()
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
