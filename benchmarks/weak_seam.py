"""ACADS 3(a) on a DEM packing: the graph-native noncircular search against the published
FS, the graph's best circle and the limit-equilibrium references (docs/validation.md,
"Weak seam: ACADS 3(a) on a DEM packing").

    python benchmarks/weak_seam.py [--seeds 1 2] [--config configs/acads-3a-dem.yaml]
                                   [--figures DIR]

For each seed the study is run as it is (numba-dem packing, `graph-path`, the references
Bishop, Spencer and M–P with their noncircular search); then, on the same packing, the
graph method scores a grid of circles (the graph's best circle), the published ACADS 3(b)
polyline and the Spencer and M–P critical polylines; Spencer and M–P score the graph-path
surface; and the graph-path surface is weighed once more with every contact of a cohesive
layer counted as bonded (how much cohesion the packing's unbonded contacts take away; those
contacts split into bonds broken when the face walls went, pairs with a seam particle and
contacts never bonded, `all_bonded_ratio`), and its crossings are split by layer
(`by_layer`). With two seeds or more, each seed's graph-path surface is then scored on every
other seed's packing (`transfer`): what the search found that belongs to the slope, not to
the one packing it searched; the surface of least mean FS on the other packings is the
estimate that no one packing's contact forces pick (as a sweep over seeds gives it,
docs/sweeps.md "Held-out packings"). A calibrated packing (``calibrate: true``,
configs/acads-3a-dem-calibrated.yaml) also prints the macro values its calibration reached.
Prints a markdown table per seed (the slice methods' FS with their flags where they have
any, `geoslope_lem.flags`) and the 1-minute load average; ``--figures DIR`` writes each
seed's study figures (`geoslope.io.figures.study_figures`) into DIR/seed-N.
"""

from __future__ import annotations

import argparse
import copy
import os
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml
from geoslope_lem.flags import flag_names
from geoslope_lem.methods import Solver, evaluate_surfaces
from geoslope_surfaces.graph_path import capacity

import geoslope
from geoslope.io.results import atomic_h5
from geoslope.model.state import write_state
from geoslope.study.config import parse_study
from geoslope.study.run import run_study
from geoslope.study.sweep import held_out_means

CONFIG = Path(__file__).resolve().parents[1] / "configs" / "acads-3a-dem.yaml"
BAND = (1.24, 1.27)
"""ACADS 3(a) referee band of the critical noncircular FS (docs/lem-verification.md)."""
ACADS_3B = np.array([(41.85, 27.75), (44.0, 26.5), (63.5, 27.0), (73.31, 40.0)])
"""ACADS 3(b)'s specified surface (docs/lem-verification.md)."""
CIRCLES = {"plugin": "circular", "centers": {"x": [44.0, 58.0, 1.0], "y": [38.0, 56.0, 1.5]},
           "radii": {"range": [12.0, 30.0, 1.0]}}
"""The circle grid of the graph's best circle: that of configs/acads-3a-weak-seam.yaml,
twice as fine."""


def extended(vertices: np.ndarray, rise: float = 0.4) -> geoslope.PolylineSurface:
    """The polyline with each end piece prolonged by `rise` (m) out of the ground, so that
    its ground crossings lie inside it (the edge-sequence search needs them)."""
    v = np.asarray(vertices, float)
    a = v[0] + rise * (v[0] - v[1]) / np.linalg.norm(v[0] - v[1])
    b = v[-1] + rise * (v[-1] - v[-2]) / np.linalg.norm(v[-1] - v[-2])
    return geoslope.PolylineSurface(np.vstack([a, v, b]), -1)


def versus(fs: float) -> str:
    """FS against the referee band: the distance to its nearer end, % (0 inside)."""
    lo, hi = BAND
    off = 0.0 if lo <= fs <= hi else (fs - lo) / lo if fs < lo else (fs - hi) / hi
    return f"{100 * off:+.1f} %"


def in_seam(surface: geoslope.SlipSurface, scene: geoslope.Scene) -> float:
    """Fraction of the surface's length below the ground that runs in the seam."""
    lengths = surface.layer_lengths(scene)
    names = [lay.name for lay in scene.layers]
    return float(lengths[names.index("seam")] / lengths.sum())


def all_bonded_ratio(res, k: int) -> tuple[float, np.ndarray]:
    """(Σ capacity / Σ load of surface `k` with every contact between particles of cohesive
    layers counted as bonded, its cohesive crossings' shares (3,) unbonded by kind).

    The kinds, from the state: a broken bond keeps its strength (``nbs > 0``, not bonded;
    `geoslope_dem.engine.forces`), so (0) *broke*: a bond that broke after bonding (when the face
    walls went); (1) *seam pair*: a pair with a particle of a c = 0 layer (strength 0,
    never bonded); (2) *never bonded*: a contact of two cohesive particles with no bond
    record (not touching at bonding time; or a broken bond whose disks parted and touched
    again, which loses its record).
    """
    state, scene, q = res.state, res.study.scene, res.sequences[k]
    model, surface = res.study.variants[0].weights, res.surfaces[k]
    cohesive = np.array([lay.material.cohesion > 0 for lay in scene.layers])[
        scene.layer_index(state.point[q.contacts])]
    crossed = np.asarray(q.contacts)[cohesive]
    kinds = np.zeros(3)
    if len(crossed):
        layers = state.extras["layers"].arrays
        strength = layers["nbs"][layers["index"]]  # each particle's layer's NBS (N)
        free = ~state.bonded[crossed]
        broke = free & (state.nbs[crossed] > 0)
        seam = free & ~broke & (np.minimum(strength[state.i[crossed]],
                                           strength[state.j[crossed]]) <= 0)
        kinds = np.array([broke.mean(), seam.mean(), (free & ~broke & ~seam).mean()])
    saved = state.bonded.copy()
    try:
        state.bonded[crossed] = True
        w = model.weights(state, q, surface, scene)
    finally:
        state.bonded[:] = saved
    return float(capacity(w).sum() / w.e1.sum()), kinds


def by_layer(res, k: int) -> dict[str, tuple[float, float]]:
    """Surface `k`'s crossings split by the layer at the contact: name -> (Σ capacity /
    Σ load of its crossings, NaN if that load is not positive; its share of the surface's
    Σ load)."""
    state, scene, q = res.state, res.study.scene, res.sequences[k]
    w = res.study.variants[0].weights.weights(state, q, res.surfaces[k], scene)
    layer = scene.layer_index(state.point[q.contacts])
    cap, total, out = capacity(w), w.e1.sum(), {}
    for m, lay in enumerate(scene.layers):
        if np.any(layer == m):
            load = w.e1[layer == m].sum()
            out[lay.name] = (float(cap[layer == m].sum() / load) if load > 0 else np.nan,
                             float(load / total))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--config", type=Path, default=CONFIG)
    ap.add_argument("--figures", type=Path, default=None, help="write each seed's figures")
    args = ap.parse_args()
    base = yaml.safe_load(args.config.read_text())
    with tempfile.TemporaryDirectory() as kept:
        found = {seed: run_seed(base, seed, args, Path(kept)) for seed in args.seeds}
        if len(found) > 1:
            transfer(found, args.config)


def transfer(found: dict[int, tuple[dict, geoslope.SlipSurface]], config: Path) -> None:
    """Print the graph FS of each seed's graph-path surface on every seed's packing
    (`found`: seed -> (its study rerun from the saved packing, its surface))."""
    seeds = sorted(found)
    surfaces = [found[a][1] for a in seeds]
    table = np.array([run_study(parse_study(yaml.safe_dump(found[b][0]), config),
                                surfaces=surfaces).variants[0].fs for b in seeds]).T
    print("\n| graph-path surface of seed | " + " | ".join(f"on seed {b}" for b in seeds)
          + " |\n|---|" + "---|" * len(seeds))
    for a, row in zip(seeds, table, strict=True):
        print(f"| {a} | " + " | ".join(f"{f:.3f}" for f in row) + " |")
    own = np.diag(table)
    other = table[~np.eye(len(seeds), dtype=bool)]
    held_out, best = held_out_means(table)
    print(f"\nown packing: mean {own.mean():.3f}; the other packings: mean "
          f"{np.nanmean(other):.3f}, min {np.nanmin(other):.3f}. Least mean on the other "
          f"packings: seed {seeds[best]}'s surface, {held_out[best]:.3f} "
          f"({versus(held_out[best])}; {own[best]:.3f} on its own)")


def run_seed(base: dict, seed: int, args: argparse.Namespace,
             kept: Path) -> tuple[dict, geoslope.SlipSurface]:
    """Run and print one seed (module docstring); returns the study rerun from its saved
    packing (without references) and its graph-path surface."""
    d = {**copy.deepcopy(base), "seed": seed, "outputs": {"figures": False}}
    t0 = time.perf_counter()
    res = run_study(parse_study(yaml.safe_dump(d), args.config))
    total = time.perf_counter() - t0
    scene, state, v = res.study.scene, res.state, res.variants[0]
    path = res.surfaces[v.critical]
    p = state.provenance
    saved = kept / f"seed-{seed}.h5"
    with atomic_h5(saved) as h5:
        write_state(h5, state)
    again = {**d, "source": {"plugin": "state-file", "path": str(saved)}, "references": []}
    t1 = time.perf_counter()
    circles = run_study(parse_study(yaml.safe_dump({**again, "surfaces": CIRCLES}), args.config))
    t_circles = time.perf_counter() - t1
    lem_critical = {name: r.critical for name, r in res.references.items()
                    if r.critical is not None and r.critical.kind == "polyline"}
    fixed = run_study(parse_study(yaml.safe_dump(again), args.config),
                      surfaces=[extended(ACADS_3B)] + [
                          extended(c.vertices) for c in lem_critical.values()])
    c = circles.variants[0]
    lem = {m: evaluate_surfaces(scene, [path], Solver(m))
           for m in ("spencer", "morgenstern-price")}
    if args.figures is not None:
        from geoslope.io.figures import study_figures

        (args.figures / f"seed-{seed}").mkdir(parents=True, exist_ok=True)
        study_figures(res, args.figures / f"seed-{seed}")
    touching = int(np.sum(~state.bonded & (state.nbs > 0)))
    print(f"\nseed {seed}: {state.n_particles} disks, {p['bonds_broken']} of "
          f"{p['bonds_installed']} bonds broke at wall removal ({touching} of them still "
          f"touching, with their record), p95 / max displacement "
          f"{1e3 * p['p95_displacement_after_wall_removal_m']:.0f} / "
          f"{1e3 * p['max_displacement_after_wall_removal_m']:.0f} mm; study "
          f"{total:.0f} s (source {res.timings['source']:.0f} s); load "
          f"{os.getloadavg()[0]:.1f}\n")
    if "calibration" in p:  # calibrate: true (docs/calibration.md)
        g = p["calibration"]
        print(f"calibrated soil (met: {g['met']}): c {g['c'] / 1e3:.1f} kPa, φ "
              f"{g['phi']:.1f}°, E {g['E'] / 1e6:.1f} MPa for targets "
              f"{g['target_c'] / 1e3:.1f} kPa, {g['target_phi']:.1f}°, "
              f"{g['target_E'] / 1e6:.1f} MPa; kn {g['kn']:.3g} N/m, μp "
              f"{g['friction']:.3f}, μ_r {g['rolling_friction']:.3f}, NBS = SBS "
              f"{g['nbs']:.0f} N; layer μp {g.get('layer_friction')}\n")
    print("| method | FS | vs published 1.24–1.27 | surface | time (s) |")
    print("|---|---|---|---|---|")
    print(f"| graph, `graph-path` (best of {len(res.surfaces)}) | **{v.fs_min:.3f}** | "
          f"{versus(v.fs_min)} | polyline, {100 * in_seam(path, scene):.0f} % of it "
          f"in the seam | {res.timings['surfaces']:.0f} |")
    best_circle = circles.surfaces[c.critical]
    print(f"| graph, circles (best of {c.scored}) | {c.fs_min:.3f} | {versus(c.fs_min)} | "
          f"{best_circle.describe()} | {t_circles:.0f} |")
    on = fixed.variants[0].fs
    print(f"| graph, on the ACADS 3(b) polyline | {on[0]:.3f} | {versus(on[0])} | 3(b) "
          "| - |")
    for fs, name in zip(on[1:], lem_critical, strict=True):
        print(f"| graph, on {name}'s critical polyline | {fs:.3f} | {versus(fs)} | "
              f"{name}'s | - |")
    intact, kinds = all_bonded_ratio(res, v.critical)
    print(f"| graph, `graph-path` surface, every cohesive contact bonded | {intact:.3f} | "
          f"{versus(intact)} | {100 * kinds.sum():.1f} % of its cohesive crossings "
          f"unbonded: {100 * kinds[0]:.1f} % bonds broken, {100 * kinds[1]:.1f} % pairs "
          f"with a seam particle, {100 * kinds[2]:.1f} % never bonded | - |")
    split = "; ".join(f"{name} {ratio:.3f} ({100 * share:.0f} % of the load)"
                      for name, (ratio, share) in by_layer(res, v.critical).items())
    print(f"| graph, `graph-path` surface by layer: Σ capacity / Σ load | - | - | {split} "
          "| - |")
    for name, r in res.references.items():
        print(f"| {name} | {r.fs_min:.3f} | {versus(r.fs_min)} | {r.critical.kind} | "
              f"{res.timings[f'reference:{name}']:.1f} |")
    for name, (fs, flags, _) in lem.items():
        flagged = ", ".join(flag_names(int(flags[0])))
        print(f"| {name} on the graph-path surface | {fs[0]:.3f} | {versus(fs[0])} | "
              f"graph-path's{'; flags: ' + flagged if flagged else ''} | - |")
    return again, path


if __name__ == "__main__":
    main()
