"""How far the paper's DEM slope moves when its face walls go, against the elastic scale.

    python benchmarks/slope_relief.py [--seeds 1 2 3] [--stiffness 1 4]

For each stiffness factor k (kn, ks and the wall stiffnesses × k) the packing's moduli
are measured by the virtual oedometer (geoslope_dem.oedometer) and each seed's slope is
built as configs/paper-case.yaml builds it. Prints a markdown table: the displacement
after wall removal (p95, max), bonds broken, E and ν of the packing, and the elastic
relief scale u = γ H² (1 − ν²) / E (K0 = 1); a last line gives u for the paper's macro
E = 20 MPa, ν = 0.2 with Jaky's K0 = 1 − sin φ.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from geoslope_dem.oedometer import oedometer_moduli
from geoslope_dem.packing import polygon_area
from geoslope_dem.plugin import DemParams, NumbaDem

import geoslope


def params(k: float) -> DemParams:
    return DemParams(bond_factor=3.0, kn=2e7 * k, ks=0.4e7 * k, wall_kn=2e7 * k,
                     wall_ks=0.4e7 * k)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--stiffness", type=float, nargs="+", default=[1.0, 4.0])
    args = ap.parse_args()
    scene = geoslope.slope_scene()
    print("| k | seed | p95 (mm) | max (mm) | bonds broken | E (MPa) | ν | u (mm) "
          "| p95 / u | max / u | build (s) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for k in args.stiffness:
        moduli = None
        for seed in args.seeds:
            t0 = time.perf_counter()
            state = NumbaDem(params(k)).load(scene, seed)
            build = time.perf_counter() - t0
            p = state.provenance
            if moduli is None:
                strength = float(state.nbs[state.bonded][0])
                moduli = oedometer_moduli(params(k).run(), seed=1, nbs=strength, sbs=strength,
                                          size=3.0)
            gamma = float(np.linalg.norm(state.weight.sum(axis=0))) / polygon_area(
                scene.polygon())
            u = gamma * scene.height**2 * (1 - moduli.poisson**2) / moduli.young
            p95 = p["p95_displacement_after_wall_removal_m"]
            umax = p["max_displacement_after_wall_removal_m"]
            print(f"| {k:g} | {seed} | {1e3 * p95:.1f} | {1e3 * umax:.1f} | "
                  f"{p['bonds_broken']} / {p['bonds_installed']} | {moduli.young / 1e6:.2f} | "
                  f"{moduli.poisson:.3f} | {1e3 * u:.0f} | {p95 / u:.2f} | {umax / u:.2f} | "
                  f"{build:.0f} |", flush=True)
    mat = scene.material
    k0 = 1 - np.sin(np.radians(mat.friction_angle))
    u = k0 * mat.unit_weight * scene.height**2 * (1 - mat.poisson**2) / mat.young
    print(f"\npaper macro (E = {mat.young / 1e6:g} MPa, ν = {mat.poisson:g}, K0 = 1 − sin φ = "
          f"{k0:.2f}): u = K0 γ H² (1 − ν²) / E = {1e3 * u:.0f} mm")


if __name__ == "__main__":
    main()
