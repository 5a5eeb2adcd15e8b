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
from pathlib import Path

import numpy as np
from geoslope_dem.lab.oedometer import oedometer_moduli, relief_scale

from geoslope.study.config import load_study

CONFIG = Path(__file__).resolve().parents[1] / "configs" / "paper-case.yaml"


def stiffened(k: float) -> list[str]:
    """`--set` overrides multiplying the particle and wall stiffnesses of the config by k."""
    p = load_study(CONFIG).source.params
    names = ("kn", "ks", "wall_kn", "wall_ks")
    return [f"source.{name}={k * getattr(p, name)!r}" for name in names]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--stiffness", type=float, nargs="+", default=[1.0, 4.0])
    args = ap.parse_args()
    print("| k | seed | p95 (mm) | max (mm) | bonds broken | E (MPa) | ν | u (mm) "
          "| p95 / u | max / u | build (s) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for k in args.stiffness:
        study = load_study(CONFIG, stiffened(k))
        scene, moduli = study.scene, None
        for seed in args.seeds:
            t0 = time.perf_counter()
            state = study.source.load(scene, seed)
            build = time.perf_counter() - t0
            p = state.provenance
            if moduli is None:
                strength = float(state.nbs[state.bonded][0])
                moduli = oedometer_moduli(study.source.params.run(), seed=1, nbs=strength,
                                          sbs=strength, size=3.0)
            u = relief_scale(state, scene, moduli)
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
