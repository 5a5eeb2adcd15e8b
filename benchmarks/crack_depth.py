"""The minimum FS against the depth of a dry tension crack (docs/validation.md, "Plausibility").

    python benchmarks/crack_depth.py [--methods bishop spencer] [--depths 0 0.1 ... 0.8]

A 2 m slope at 45° (c 5 kPa, φ 20°, γ 18 kN/m³; Rankine's tension zone 0.79 m), 21 × 21
centres × 41 radii: per depth, the circles that cut the slope and each method's minimum
over them. One table; the crack depth is refused past Rankine's depth, so the depths stop
there.
"""

from __future__ import annotations

import argparse

import numpy as np
from geoslope_lem.methods import Solver, evaluate_surfaces

import geoslope
from geoslope.study.checks import critical_crack_depth

MATERIAL = geoslope.Material(unit_weight=18e3, cohesion=5e3, friction_angle=20.0)


def scene(depth: float) -> geoslope.Scene:
    return geoslope.slope_scene(height=2.0, angle=45.0, toe=(2.0, 1.0), width=10.0,
                                material=MATERIAL, tension_crack_depth=depth)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--methods", nargs="+", default=["bishop", "spencer"])
    p.add_argument("--depths", type=float, nargs="+",
                   default=[round(z, 2) for z in np.arange(0.0, 0.85, 0.1)])
    args = p.parse_args()
    circles = [geoslope.CircularSurface((cx, cy), r) for cx in np.linspace(1, 6, 21)
               for cy in np.linspace(3.2, 8, 21) for r in np.linspace(0.5, 8, 41)]
    print(f"Rankine's tension zone: {critical_crack_depth(MATERIAL):.3f} m")
    print("| crack depth (m) | circles | " + " | ".join(args.methods) + " |")
    print("|---|---|" + "---|" * len(args.methods))
    for z in args.depths:
        sc = scene(z)
        cut = [c for c in circles if c.cuts(sc)]
        fs = [np.nanmin(evaluate_surfaces(sc, cut, Solver(m))[0]) for m in args.methods]
        print(f"| {z:g} | {len(cut)} | " + " | ".join(f"{f:.3f}" for f in fs) + " |",
              flush=True)


if __name__ == "__main__":
    main()
