"""Where the graph FS differs from Bishop's: cohesion, friction and driving terms per circle.

    python benchmarks/friction_decomposition.py --state DIR/state.h5 [--study STUDY.yaml]
        [--limit F ...] [--limit-search] [--normal-force packing limit-equilibrium]

Scores every trial circle of the study on a saved packing with the default graph method's
Mohr–Coulomb weights and with Bishop's slices, and splits each FS into its moments about the
centre (per m of thickness, divided by r, kN/m):

- driving D: the packing's ΣE1 / Bishop's Σ W sin α;
- cohesion C: Σ c·ℓ over the bonded crossings / Σ c·ℓ of the slices;
- friction Φ: Σ tanφ·Fn′ (band-averaged, as the weights take it) / Σ tanφ·N′ of Bishop's
  slices at their FS, N′ = (W − c ℓ sin α / F) / m_α;
- graph FS = Σ E2pre / Σ E1 (the default's FS of the circle), Bishop's FS.

Table 1: over the circles with a valid sequence and a Bishop FS, the median (p5–p95) of each
graph / Bishop ratio, and the minimum graph FS. Table 2: on the graph's critical circle and on
Bishop's critical circle of the grid, each term, and the friction of the toe, middle and crest
thirds of the surface's x span. Each table for each ``normal_force`` of the weights
(``packing``: the DEM's forces; ``limit-equilibrium``: `geoslope_weights.limit_normal`), on
the packing as given (at rest) and, with
``--limit F``, for the packing relaxed at strength / F (`geoslope_dem.reference.limit_state`;
``--limit-search``: at the DEM strength reduction's last stable trial).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from geoslope_dem.params import ReductionParams
from geoslope_dem.reference.limit_state import limit_state, relaxed_state
from geoslope_lem.methods import slice_table

from geoslope.method.path_search import trace_sequences
from geoslope.model.state import ParticleState
from geoslope.roles.registry import get_registry
from geoslope.study.config import load_study

ROOT = Path(__file__).resolve().parents[1]
TERMS = ("driving", "cohesion", "friction", "FS")


def plugin(role: str, name: str, **params):
    cls = get_registry().get(role, name)
    return cls(cls.Params(**params))


def thirds(x: np.ndarray, values: np.ndarray, toe: float, crest: float) -> np.ndarray:
    """(3,) sums of `values` over the toe, middle and crest thirds of [toe, crest] in x."""
    xi = np.clip((x - toe) / (crest - toe), 0.0, 1.0 - 1e-12)
    return np.bincount((3 * xi).astype(int), weights=values, minlength=3)


def graph_terms(state, seq, surface, scene, weights) -> dict:
    """Graph terms of one circle (module docstring), kN/m; 'by third' (3,)."""
    t = weights.terms(state, seq, surface, scene)
    ends = surface.ground_crossings(scene) if seq.crossings is None else seq.crossings
    per = 1e3 * state.thickness * surface.radius
    toe, crest = sorted(ends[:, 0]) if scene.facing == -1 else sorted(ends[:, 0])[::-1]
    return {"driving": t.e1.sum() / per, "cohesion": t.cohesive.sum() / per,
            "friction": t.friction.sum() / per,
            "FS": np.maximum(t.cohesive + t.friction, 0.0).sum() / t.e1.sum(),
            "by third": thirds(state.point[seq.contacts, 0], t.friction / per, toe, crest)}


def bishop_terms(scene, surface, fs: float) -> dict:
    """Bishop's terms of one circle at its FS `fs`, kN/m; 'by third' (3,)."""
    sl = slice_table(scene, surface, 100)
    sin, cos = np.sin(sl["alpha"]), np.cos(sl["alpha"])
    n = (sl["weight"] - sl["cohesion"] * sl["length"] * sin / fs) / (cos + sin * sl["tan_phi"]
                                                                      / fs)
    friction = sl["tan_phi"] * n / 1e3
    x = sl["x_mid"] if scene.facing == -1 else -sl["x_mid"]
    toe, crest = (sl["x"][0], sl["x"][-1]) if scene.facing == -1 else (-sl["x"][0],
                                                                       -sl["x"][-1])
    return {"driving": (sl["weight"] * sin).sum() / 1e3,
            "cohesion": (sl["cohesion"] * sl["length"]).sum() / 1e3,
            "friction": friction.sum(), "FS": fs, "by third": thirds(x, friction, toe, crest)}


def decompose(study, state, surfaces, bishop: np.ndarray, normal_force: str
              ) -> tuple[list[int], list, list]:
    """(circle indices, graph terms, Bishop terms) of the circles with a valid sequence of
    at least 10 crossings and a finite Bishop FS, the weights' Fn′ by `normal_force`."""
    graph = study.graph.build(state)
    seqs = trace_sequences(graph, state, study.scene, surfaces, study.config.sequences)
    weights = plugin("weights", "mohr-coulomb", normal_force=normal_force)
    keep = [k for k, s in enumerate(seqs) if s.valid and len(s) >= 10 and np.isfinite(bishop[k])]
    g = [graph_terms(state, seqs[k], surfaces[k], study.scene, weights) for k in keep]
    b = [bishop_terms(study.scene, surfaces[k], bishop[k]) for k in keep]
    return keep, g, b


def report(label: str, surfaces, keep, g, b) -> None:
    """Print tables 1 and 2 (module docstring) of one state."""
    ratio = {t: np.array([x[t] / y[t] for x, y in zip(g, b, strict=True)]) for t in TERMS}
    fs_g = np.array([x["FS"] for x in g])
    fs_b = np.array([y["FS"] for y in b])
    kg, kb = int(np.argmin(fs_g)), int(np.argmin(fs_b))
    cells = " | ".join(f"{np.median(r):.3f} ({np.percentile(r, 5):.3f}–"
                       f"{np.percentile(r, 95):.3f})" for r in ratio.values())
    print(f"| {label} | {len(keep)} | {cells} | {fs_g[kg]:.3f} | {fs_b[kg]:.3f} | "
          f"{fs_b[kb]:.3f} |")
    rows = []
    for name, k in (("graph critical", kg), ("Bishop critical", kb)):
        gt, bt = g[k], b[k]
        third = " / ".join(f"{x:.1f}:{y:.1f}" for x, y in zip(gt["by third"], bt["by third"],
                                                                 strict=True))
        rows.append(f"| {label} | {name} {surfaces[keep[k]].describe()} | "
                    + " | ".join(f"{gt[t]:.3f} : {bt[t]:.3f}" if t == "FS" else
                                 f"{gt[t]:.1f} : {bt[t]:.1f}" for t in TERMS)
                    + f" | {gt['friction'] / bt['friction']:.3f} | {third} |")
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--study", default=str(ROOT / "configs" / "paper-case.yaml"))
    ap.add_argument("--state", required=True, help="a saved packing (state.h5 of a run)")
    ap.add_argument("--limit", type=float, nargs="*", default=[],
                    help="also relax the packing at strength / F and decompose it")
    ap.add_argument("--normal-force", nargs="+", default=["packing", "limit-equilibrium"],
                    help="the Mohr–Coulomb weights' normal_force settings to score")
    ap.add_argument("--limit-search", action="store_true",
                    help="also at the DEM strength reduction's last stable trial")
    args = ap.parse_args()
    study = load_study(args.study)
    state = ParticleState.load(args.state)
    surfaces = study.surfaces.generate(study.scene, state)
    bishop = plugin("references", "bishop", search=False).evaluate(
        study.scene, surfaces, state, 1).fs
    red = ReductionParams().reduction("strength", state, study.scene)
    states = [("at rest", state, 0.0)]
    for f in args.limit:
        t0 = time.perf_counter()
        states.append((f"limit F={f:.3f}", relaxed_state(state, red, f),
                       time.perf_counter() - t0))
    if args.limit_search:
        t0 = time.perf_counter()
        relaxed = limit_state(state, red, ReductionParams())
        states.append((f"limit (last stable F={relaxed.provenance['limit_factor']:.3f})",
                       relaxed, time.perf_counter() - t0))
    print(f"{Path(args.study).name}, {args.state}: {state.n_particles} particles, "
          f"{len(surfaces)} circles\n")
    print("| state | circles | driving g/B | cohesion g/B | friction g/B | FS g/B | graph min FS "
          "| its Bishop FS | Bishop min |\n|---|---|---|---|---|---|---|---|---|")
    rows = []
    for label, s, seconds in states:
        if seconds:
            p = s.provenance
            label += (f", {seconds:.0f} s DEM ({p['limit_steps']} steps, ratio "
                      f"{p['limit_ratio']:.1e}, {p['limit_bonds_broken']} bonds broken)")
        for normal in args.normal_force:
            rows += report(f"{label}, Fn′ {normal}", surfaces,
                           *decompose(study, s, surfaces, bishop, normal))
    print("\n| state | circle | driving g : B | cohesion g : B | friction g : B | FS g : B | "
          "friction g/B | friction toe / middle / crest g:B |\n|---|---|---|---|---|---|---|---|")
    print("\n".join(rows))


if __name__ == "__main__":
    main()
