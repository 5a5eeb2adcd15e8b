"""Where the graph FS differs from Bishop's: cohesion, friction and driving terms per circle.

    python benchmarks/friction_decomposition.py --state DIR/state.h5 [--study STUDY.yaml]
        [--limit F ...] [--limit-search]
        [--normal-force packing limit-equilibrium limit-columns] [--circle X,Y,R ...]

Scores every trial circle of the study on a saved packing with the default graph method's
Mohr–Coulomb weights and with Bishop's and Spencer's slices (SLICES each), and splits each FS
into its moments about the centre (per m of thickness, divided by r, kN/m):

- driving D: the packing's ΣE1 / the slices' Σ W sin α;
- cohesion C: Σ c·ℓ over the bonded crossings / Σ c·ℓ of the slices;
- friction Φ: Σ tanφ·Fn′ (band-averaged, as the weights take it) / Σ tanφ·N′ of the slices
  at their solution (Bishop: X = 0; Spencer: X = λ E, force and moment equilibrium);
- graph FS = Σ E2pre / Σ E1 (the default's FS of the circle), the slices' FS.

Table 1: over the circles with a valid sequence and a Bishop FS, the median (p5–p95) of each
graph / Bishop ratio and of the friction's graph / Spencer ratio (over the circles Spencer
solves), and the minimum graph FS. Table 2: on the graph's, Bishop's and Spencer's critical
circles of the grid (Spencer's: the least FS among the circles it solves) and on any
``--circle``, each term, and the friction of the toe, middle and crest thirds of the
surface's x span, graph : Bishop : Spencer (nan: Spencer has no solution there), and for
``limit-columns`` the columns' own N before the least change (`columns_alone`): their friction
/ Bishop's, and the horizontal force they leave unbalanced against Bishop's (its last
interslice force), kN/m: 0 is horizontal equilibrium. Last, the friction's graph / Bishop
median binned by Bishop's horizontal imbalance H / ΣW (its last interslice force over the
mass's weight, in the sign of geoslope_lem's slice march). Each table
for each ``normal_force`` of the weights (``packing``: the DEM's forces;
``limit-equilibrium``, ``limit-columns``: `geoslope_weights.limit_normal`), on the packing
as given (at rest) and, with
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
from geoslope_lem import kernels as K
from geoslope_lem.flags import DEFAULT_REJECT, FLAGS, reject_mask
from geoslope_lem.geometry import pack_scene, pack_surfaces
from geoslope_lem.methods import Solver, evaluate_surfaces, slice_table
from geoslope_weights.crossed_contacts import crossed_contacts
from geoslope_weights.limit_normal import column_normal
from geoslope_weights.mohr_coulomb import band_average, surface_lengths
from scipy.optimize import brentq

import geoslope
from geoslope.method.path_search import trace_sequences
from geoslope.model.state import ParticleState
from geoslope.roles.registry import get_registry
from geoslope.study.config import load_study

ROOT = Path(__file__).resolve().parents[1]
TERMS = ("driving", "cohesion", "friction", "FS")
SLICES = 100
LAMBDAS = np.linspace(0.0, 1.5, 16)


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
    alone = (columns_alone(state, seq, surface, scene, weights)
             if weights.params.normal_force == "limit-columns" else (np.nan, np.nan))
    return {"driving": t.e1.sum() / per, "cohesion": t.cohesive.sum() / per,
            "friction": t.friction.sum() / per, "columns alone": alone,
            "FS": np.maximum(t.cohesive + t.friction, 0.0).sum() / t.e1.sum(),
            "by third": thirds(state.point[seq.contacts, 0], t.friction / per, toe, crest)}


def columns_alone(state, seq, surface, scene, weights) -> tuple[float, float]:
    """`limit-columns` before its least change, on one dry circle: (friction of the columns'
    own N, Σ tanφ N_col R, and the horizontal force their limit tractions leave unbalanced,
    Σ(−N_col N′ − T S′)_x − ΣFc_x), kN/m, at the circle's final F."""
    t = weights.terms(state, seq, surface, scene)
    _, fc, points, s_dir, n_out, arm, _ = crossed_contacts(state, seq, surface)
    fs = np.maximum(t.cohesive + t.friction, 0.0).sum() / t.e1.sum()
    ends = surface.ground_crossings(scene) if seq.crossings is None else seq.crossings
    position = surface.arc_position(points)
    ell = surface_lengths(position, tuple(surface.arc_position(ends)))
    vertical = band_average(position, fc[:, 1], ell,
                            weights.params.normal_band * float(state.radius.mean()))
    tan_phi, cohesive = scene.material.tan_phi, t.cohesive / arm
    g = n_out + (tan_phi / fs) * s_dir
    normal = column_normal(vertical, cohesive, g, s_dir, fs, weights.params.column_m_alpha)
    normal = np.where(np.isnan(normal), t.friction / (tan_phi * arm), normal)
    traction = -normal[:, None] * n_out - ((cohesive + tan_phi * normal) / fs)[:, None] * s_dir
    per = 1e3 * state.thickness
    return (float((tan_phi * normal * arm).sum() / (per * surface.radius)),
            float((traction[:, 0] - fc[:, 0]).sum() / per))


def slice_terms(scene, surface, method: str, fs: float, lam: float) -> dict:
    """Terms of one circle by a slice method at its solution (FS `fs`, interslice λ `lam`),
    kN/m; 'by third' (3,). Each slice's N′ is read off the method's own slice march
    (`geoslope_lem.kernels._march`, run over the first m slices: the march is sequential from
    the toe, so its horizontal-resistance sum grows by one slice's shear strength × cos α)."""
    sl = slice_table(scene, surface, SLICES)
    if sl["crack_thrust"]:
        raise SystemExit("slice_terms: the march over the first m slices drops a crack's thrust")
    packed = pack_scene(scene)
    kind, par, _ = pack_surfaces([surface], packed.mirror)
    n, xs = len(sl["weight"]), sl["x"]
    centre = K.moment_centre(kind[0], par[0], n, xs, sl["y_base"])
    fb = (np.sin(np.pi * (xs - xs[0]) / (xs[-1] - xs[0])) if method == "morgenstern-price"
          else np.ones(n + 1))
    args = (sl["weight"], sl["alpha"], sl["length"], sl["cohesion"], sl["tan_phi"],
            sl["pore_force"], sl["x_mid"], sl["y_base"], *centre, 0.0, 0.0)
    marches = [K._march(fs, lam, fb, False, m, *args) for m in range(n + 1)]
    h_res = [r[3] for r in marches]
    strength = np.diff(h_res) / np.cos(sl["alpha"])          # c ℓ + tanφ N′ per slice
    friction = (strength - sl["cohesion"] * sl["length"]) / 1e3
    x = sl["x_mid"] if scene.facing == -1 else -sl["x_mid"]
    toe, crest = (xs[0], xs[-1]) if scene.facing == -1 else (-xs[0], -xs[-1])
    return {"driving": (sl["weight"] * np.sin(sl["alpha"])).sum() / 1e3,
            "cohesion": (sl["cohesion"] * sl["length"]).sum() / 1e3,
            "friction": friction.sum(), "FS": fs, "by third": thirds(x, friction, toe, crest),
            "H left": marches[-1][0] * 1e-3, "weight": sl["weight"].sum() * 1e-3}


def rigorous_curves(scene, surface, lams: np.ndarray, half_sine: bool) -> np.ndarray:
    """(2, L) the F that solves the force and the moment equation alone of Spencer's
    (X = λE) or, `half_sine`, Morgenstern–Price's (X = λ sin(π x̂) E) slices at each λ of `lams`
    (NaN where none in 0.5–3): where the curves do not cross, the method has no solution."""
    sl = slice_table(scene, surface, SLICES)
    packed = pack_scene(scene)
    kind, par, _ = pack_surfaces([surface], packed.mirror)
    n, xs = len(sl["weight"]), sl["x"]
    centre = K.moment_centre(kind[0], par[0], n, xs, sl["y_base"])
    fb = np.sin(np.pi * (xs - xs[0]) / (xs[-1] - xs[0])) if half_sine else np.ones(n + 1)
    args = (n, sl["weight"], sl["alpha"], sl["length"], sl["cohesion"], sl["tan_phi"],
            sl["pore_force"], sl["x_mid"], sl["y_base"], *centre, sl["crack_thrust"],
            sl["crack_thrust_y"], sl["weight"].sum(), sl["x_mid"][-1] - sl["x_mid"][0])
    grid, out = np.linspace(0.5, 3.0, 251), np.full((2, len(lams)), np.nan)
    for j, lam in enumerate(lams):
        for i in (0, 1):
            def residual(f, lam=lam, i=i):
                return K._residuals(f, lam, fb, *args)[i]
            r = np.array([residual(f) for f in grid])
            hit = np.flatnonzero(np.sign(r[:-1]) != np.sign(r[1:]))
            if len(hit):
                out[i, j] = brentq(residual, grid[hit[0]], grid[hit[0] + 1])
    return out


def lem(scene, surfaces, method: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(FS, λ, flags) (S,) of every circle by one slice method, SLICES slices; FS NaN where a
    flag of geoslope_lem's default reject set is up (for Spencer mostly no_convergence: its
    force and moment equations have no common root on that circle)."""
    fs, flags, lam = evaluate_surfaces(scene, surfaces, Solver(method, slices=SLICES))
    return np.where(flags & reject_mask(DEFAULT_REJECT), np.nan, fs), lam, flags


def decompose(study, state, surfaces, refs: dict, normal_force: str
              ) -> tuple[list[int], list, dict]:
    """(circle indices, graph terms, {method: terms, None where it has no FS}) of the circles
    with a valid sequence of at least 10 crossings and a Bishop FS, the weights' Fn′ by
    `normal_force`; `refs` {method: (FS, λ, flags)} of every circle."""
    graph = study.graph.build(state)
    seqs = trace_sequences(graph, state, study.scene, surfaces, study.config.sequences)
    weights = plugin("weights", "mohr-coulomb", normal_force=normal_force)
    keep = [k for k, s in enumerate(seqs) if s.valid and len(s) >= 10
            and np.isfinite(refs["bishop"][0][k])]
    g = [graph_terms(state, seqs[k], surfaces[k], study.scene, weights) for k in keep]
    lt = {m: [slice_terms(study.scene, surfaces[k], m, r[0][k], r[1][k])
              if np.isfinite(r[0][k]) else None for k in keep] for m, r in refs.items()}
    return keep, g, lt


def table2_row(label: str, name: str, scene, surface, gt: dict, bt: dict, st: dict | None,
               gaps: dict) -> str:
    """One row of table 2 (module docstring); where Spencer has no solution (`st` None),
    `gaps` [circle] says how far apart its two equations stay (`rigorous_curves`)."""
    circle = surface.describe()
    if st is None and circle not in gaps:
        gaps[circle] = f"{circle}: no Spencer solution; over λ {LAMBDAS[0]}–{LAMBDAS[-1]}"
        for method, half_sine in (("Spencer", False), ("M-P half-sine", True)):
            f_force, f_moment = rigorous_curves(scene, surface, LAMBDAS, half_sine)
            gaps[circle] += (f"; {method}'s force equation alone gives F "
                             f"{np.nanmin(f_force):.3f}–{np.nanmax(f_force):.3f}, its moment "
                             f"equation {np.nanmin(f_moment):.3f}–{np.nanmax(f_moment):.3f}")
    st = st or {"friction": np.nan, "FS": np.nan, "by third": np.full(3, np.nan)}
    third = " / ".join(f"{x:.1f}:{y:.1f}:{z:.1f}" for x, y, z in
                       zip(gt["by third"], bt["by third"], st["by third"], strict=True))
    return (f"| {label} | {name} {circle} | "
            + " | ".join(f"{gt[t]:.1f} : {bt[t]:.1f}" for t in TERMS[:2])
            + f" | {gt['friction']:.1f} : {bt['friction']:.1f} : {st['friction']:.1f}"
            + f" | {gt['FS']:.3f} : {bt['FS']:.3f} : {st['FS']:.3f}"
            + f" | {gt['friction'] / bt['friction']:.3f} | "
            f"{gt['friction'] / st['friction']:.3f} | {third} | "
            f"{gt['columns alone'][0] / bt['friction']:.3f}, {gt['columns alone'][1]:.1f} : "
            f"{bt['H left']:.1f} |")


def report(label: str, scene, surfaces, keep, g, lt: dict, gaps: dict, given: int,
           by_imbalance: list) -> list[str]:
    """Print table 1's row (module docstring) of one state; return its table 2 rows. The
    last `given` surfaces (``--circle``) are in table 2 only. Appends to `by_imbalance` the
    friction's g / B median by how far Bishop's slices are from horizontal equilibrium."""
    grid = [j for j, k in enumerate(keep) if k < len(surfaces) - given]
    b, s = lt["bishop"], lt["spencer"]
    ratio = {t: np.array([g[j][t] / b[j][t] for j in grid]) for t in TERMS}
    ratio["friction g/S"] = np.array([g[j]["friction"] / s[j]["friction"] for j in grid
                                      if s[j] is not None])
    fs_g = np.array([g[j]["FS"] for j in grid])
    fs_b = np.array([b[j]["FS"] for j in grid])
    fs_s = np.array([np.inf if s[j] is None else s[j]["FS"] for j in grid])
    cells = " | ".join(f"{np.median(r):.3f} ({np.percentile(r, 5):.3f}–"
                       f"{np.percentile(r, 95):.3f})" for r in ratio.values())
    kg, kb, ks = (grid[int(np.argmin(f))] for f in (fs_g, fs_b, fs_s))
    imbalance = np.array([b[j]["H left"] / b[j]["weight"] for j in grid])
    bins = [(-np.inf, -0.05), (-0.05, -0.02), (-0.02, 0.02), (0.02, 0.05), (0.05, 0.1),
            (0.1, np.inf)]
    by_imbalance.append(f"{label}: friction g / B median (n) where Bishop's slices leave "
                        "H / ΣW in " + ", ".join(
                            f"[{lo:.0%}, {hi:.0%}): {np.median(ratio['friction'][m]):.3f} "
                            f"({int(m.sum())})" for lo, hi in bins
                            if (m := (imbalance >= lo) & (imbalance < hi)).any()))
    print(f"| {label} | {len(grid)} ({len(ratio['friction g/S'])}) | {cells} | "
          f"{g[kg]['FS']:.3f} | {b[kg]['FS']:.3f} | {b[kb]['FS']:.3f} |")
    picks = [("graph critical", kg), ("Bishop critical", kb), ("Spencer critical", ks)]
    picks += [("given", j) for j in range(len(keep)) if j not in set(grid)]
    return [table2_row(label, name, scene, surfaces[keep[j]], g[j], b[j], s[j], gaps)
            for name, j in picks]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--study", default=str(ROOT / "configs" / "paper-case.yaml"))
    ap.add_argument("--state", required=True, help="a saved packing (state.h5 of a run)")
    ap.add_argument("--limit", type=float, nargs="*", default=[],
                    help="also relax the packing at strength / F and decompose it")
    ap.add_argument("--normal-force", nargs="+",
                    default=["packing", "limit-equilibrium", "limit-columns"],
                    help="the Mohr–Coulomb weights' normal_force settings to score")
    ap.add_argument("--circle", nargs="*", default=[], metavar="X,Y,R",
                    help="also these circles (m), in table 2 (e.g. the searched minima)")
    ap.add_argument("--limit-search", action="store_true",
                    help="also at the DEM strength reduction's last stable trial")
    args = ap.parse_args()
    study = load_study(args.study)
    state = ParticleState.load(args.state)
    given = [geoslope.CircularSurface((x, y), r, facing=study.scene.facing)
             for x, y, r in (map(float, c.split(",")) for c in args.circle)]
    surfaces = study.surfaces.generate(study.scene, state) + given
    refs = {m: lem(study.scene, surfaces, m) for m in ("bishop", "spencer")}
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
    flags = refs["spencer"][2]
    print(f"Spencer: {int(np.isfinite(refs['spencer'][0]).sum())} of the circles solved "
          f"({int((flags & FLAGS['no_convergence'] > 0).sum())} no_convergence), "
          f"{int((flags & FLAGS['interslice_tension'] > 0).sum())} with interslice tension\n")
    print("| state | circles (with Spencer) | driving g/B | cohesion g/B | friction g/B | FS g/B "
          "| friction g/S | graph min FS | its Bishop FS | Bishop min |\n" + "|---" * 10 + "|")
    rows, gaps, by_imbalance = [], {}, []
    for label, s, seconds in states:
        if seconds:
            p = s.provenance
            label += (f", {seconds:.0f} s DEM ({p['limit_steps']} steps, ratio "
                      f"{p['limit_ratio']:.1e}, {p['limit_bonds_broken']} bonds broken)")
        for normal in args.normal_force:
            rows += report(f"{label}, Fn′ {normal}", study.scene, surfaces,
                           *decompose(study, s, surfaces, refs, normal), gaps, len(given),
                           by_imbalance)
    print("\n| state | circle | driving g : B | cohesion g : B | friction g : B : S | "
          "FS g : B : S | friction g/B | friction g/S | friction toe / middle / crest g:B:S | "
          "columns alone: friction g/B, H left g : B |\n" + "|---" * 10 + "|")
    print("\n".join(rows))
    print("\n" + "\n".join(gaps.values()))
    print("\n" + "\n".join(by_imbalance))


if __name__ == "__main__":
    main()
