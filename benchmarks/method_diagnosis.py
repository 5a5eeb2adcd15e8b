"""Why the paper's weights do not rank surfaces, and what the Mohr–Coulomb weights change.

    python benchmarks/method_diagnosis.py [--study configs/paper-case.yaml] [--seed 1]
                                          [--state DIR/state.h5]

Builds the study's packing once (or reads a saved one), traces every trial circle, scores
them with Bishop and with each graph-method setting below, and prints two markdown tables:

1. per setting: the critical FS, Bishop's FS of that circle, the median and p5–p95 of
   graph / Bishop per circle, Spearman ρ with Bishop, and the drift of the minimum over
   random 30 % subsamples of the scored circles (docs/validation.md, "Why the paper's
   weights do not rank surfaces");
2. what the contacts of the crossed sequences carry: the share of crossed contacts that
   push the mass (E1 < 0), the share of ΣE1 carried by the top 10 % of contacts, and the
   paper's intact capacity against the Mohr–Coulomb one;
3. on the `mohr-coulomb` critical circle and on Bishop's critical circle of the grid, the
   terms of each FS: driving moment / r, cohesion, friction and Σ N′ (kN per m) of the
   packing (ΣE1, c·Σℓ, tanφ·Σ N′ band-averaged) against Bishop's slices at their FS, and
   N′ summed over eighths of the surface's x span (docs/validation.md, "Accuracy suite").
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from geoslope_lem.methods import slice_table
from geoslope_weights.crossed_contacts import crossed_contacts
from geoslope_weights.mohr_coulomb import band_average, surface_lengths

from geoslope.analysis.agreement import agreement, subsample_min_drift
from geoslope.method.path_search import trace_sequences
from geoslope.model.state import ParticleState
from geoslope.model.status import Status
from geoslope.roles.presets import METHODS
from geoslope.roles.registry import get_registry
from geoslope.study.config import Variant, load_study
from geoslope.study.run import analyse

ROOT = Path(__file__).resolve().parents[1]


def plugin(role: str, name: str, **params):
    cls = get_registry().get(role, name)
    return cls(cls.Params(**params))


def method_variant(study, label: str, method: str, weights: dict | None = None,
                   criterion: str | None = None, mode: str | None = None) -> Variant:
    preset = METHODS[method]
    w = {k: v for k, v in preset["weights"].items() if k != "plugin"} | (weights or {})
    red = study.config.reduction.model_copy(update={"mode": mode or preset["reduction"]["mode"]})
    return Variant(label, plugin("weights", preset["weights"]["plugin"], **w),
                   plugin("softening", "none"),
                   plugin("criterion", criterion or preset["criterion"]["plugin"]), red)


SETTINGS = [
    ("paper, literal (progressive, impact 2, broken-fraction 0.9)", "paper", {}, None, None),
    ("paper, fixed-point (the former default)", "paper-fixed-point", {}, None, None),
    ("paper, fixed-point, impact factor 1", "paper-fixed-point", {"impact_factor": 1.0}, None,
     None),
    ("mohr-coulomb, edge-by-edge passing", "mohr-coulomb", {"load_passing": "edge"}, None,
     None),
    ("mohr-coulomb, criterion broken-fraction 0.9", "mohr-coulomb", {}, "broken-fraction",
     None),
    ("mohr-coulomb, per-contact normal force (normal_band 0)", "mohr-coulomb",
     {"normal_band": 0.0}, None, None),
    ("mohr-coulomb, tension cut-off (no friction, full cohesion in tension)", "mohr-coulomb",
     {"tension": "cutoff"}, None, None),
    ("mohr-coulomb, the packing's normal forces (normal_force packing)", "mohr-coulomb",
     {"normal_force": "packing"}, None, None),
    ("mohr-coulomb, brittle (residual_cohesion 0.8)", "mohr-coulomb",
     {"residual_cohesion": 0.8}, None, None),
    ("**mohr-coulomb (default)**", "mohr-coulomb", {}, None, None),
]


def contact_stats(study, state, surfaces, seqs) -> dict[str, float]:
    """What the crossed contacts carry, over all valid sequences (module docstring, table 2)."""
    paper, mc = plugin("weights", "paper"), plugin("weights", "mohr-coulomb")
    pushing, top, ratio = [], [], []
    for surface, seq in zip(surfaces, seqs, strict=True):
        if not seq.valid or len(seq) < 10:
            continue
        wp = paper.weights(state, seq, surface, study.scene)
        wm = mc.weights(state, seq, surface, study.scene)
        pushing.append(np.mean(wp.e1 < 0))
        pos = np.sort(np.maximum(wp.e1, 0))[::-1]
        top.append(pos[:max(1, len(pos) // 10)].sum() / max(wp.e1.sum(), 1e-300))
        ratio.append(wp.e2_pre.sum() / wm.e2_pre.sum())
    return {"crossed contacts with E1 < 0 (push the mass)": np.median(pushing),
            "share of ΣE1 on the top 10 % of contacts": np.median(top),
            "paper ΣE2pre / Mohr–Coulomb ΣE2pre": np.median(ratio)}


def strength_terms(study, state, surface, seq, bishop_fs: float, bins: int = 8) -> dict:
    """FS terms of one circle, packing against Bishop's slices (module docstring, table 3):
    kN per m of thickness; ``"N′ by x"`` two (bins,) arrays over equal x spans."""
    scene, mc = study.scene, plugin("weights", "mohr-coulomb")
    _, fc, points, _, n_out, _, e1 = crossed_contacts(state, seq, surface)
    ends = surface.ground_crossings(scene) if seq.crossings is None else seq.crossings
    position = surface.arc_position(points)
    ell = surface_lengths(position, tuple(surface.arc_position(ends)))
    normal = band_average(position, -np.einsum("ij,ij->i", fc, n_out), ell,
                          mc.params.normal_band * float(state.radius.mean())) / state.thickness
    sl = slice_table(scene, surface, 200)
    m_alpha = np.cos(sl["alpha"]) + np.sin(sl["alpha"]) * sl["tan_phi"] / bishop_fs
    n_slices = (sl["weight"] - sl["cohesion"] * sl["length"] * np.sin(sl["alpha"])
                / bishop_fs) / m_alpha
    mat = scene.material
    edges = np.linspace(ends[:, 0].min(), ends[:, 0].max(), bins + 1)
    return {"driving / r": (e1.sum() / state.thickness / surface.radius,
                            (sl["weight"] * np.sin(sl["alpha"])).sum()),
            "cohesion": (mat.cohesion * ell.sum(), (sl["cohesion"] * sl["length"]).sum()),
            "friction": (mat.tan_phi * normal.sum(), (sl["tan_phi"] * n_slices).sum()),
            "Σ N′": (normal.sum(), n_slices.sum()),
            "N′ by x": (np.histogram(points[:, 0], edges, weights=normal)[0],
                        np.histogram(sl["x_mid"], edges, weights=n_slices)[0])}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--study", default=str(ROOT / "configs" / "paper-case.yaml"))
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--state", help="a saved packing (state.h5 of a run); skips the DEM")
    args = ap.parse_args()
    study = load_study(args.study)
    state = (ParticleState.load(args.state) if args.state
             else study.source.load(study.scene, args.seed))
    graph = study.graph.build(state)
    surfaces = study.surfaces.generate(study.scene, state)
    seqs = trace_sequences(graph, state, study.scene, surfaces, study.config.sequences)
    bishop = plugin("references", "bishop").evaluate(study.scene, surfaces, state, args.seed).fs
    b_min = np.nanmin(bishop)
    print(f"{Path(args.study).name}, seed {args.seed}: {state.n_particles} particles, "
          f"{sum(s.valid for s in seqs)} valid sequences of {len(surfaces)} circles; "
          f"Bishop minimum over these circles {b_min:.3f}\n")
    print("| setting | critical FS | / Bishop min | Bishop FS of that circle | graph / Bishop "
          "median (p5–p95) | Spearman ρ | 30 % subsample drift |")
    print("|---|---|---|---|---|---|---|")
    for label, method, weights, criterion, mode in SETTINGS:
        variant = method_variant(study, label, method, weights, criterion, mode)
        v = analyse(variant, state, study.scene, surfaces, seqs, graph.n_vertices,
                    variant.reduction)
        fs = np.where(v.status == Status.SLID, v.fs, np.nan)
        a = agreement(fs, bishop)
        k = v.critical
        crit_b = f"{bishop[k]:.3f}" if k is not None else "—"
        print(f"| {label} | {v.fs_min:.3f} | {v.fs_min / b_min:.3f} | {crit_b} | "
              f"{a.ratio_p50:.2f} ({a.ratio_p5:.2f}–{a.ratio_p95:.2f}) | {a.spearman:.2f} | "
              f"{100 * subsample_min_drift(fs):+.1f} % |")
    print("\n| over the crossed sequences (median) | value |\n|---|---|")
    for key, value in contact_stats(study, state, surfaces, seqs).items():
        print(f"| {key} | {value:.2f} |")
    fs = np.where(v.status == Status.SLID, v.fs, np.nan)  # the default, last in SETTINGS
    print("\n| circle | graph FS | Bishop FS | term (kN/m) | packing | slices |\n"
          "|---|---|---|---|---|---|")
    for label, k in (("mohr-coulomb critical", v.critical),
                     ("Bishop critical", int(np.nanargmin(np.where(np.isnan(fs), np.nan,
                                                                   bishop))))):
        terms = strength_terms(study, state, surfaces[k], seqs[k], bishop[k])
        head = f"| {label} {surfaces[k].describe()} | {fs[k]:.3f} | {bishop[k]:.3f} "
        for name, (dem, lem) in terms.items():
            cells = ((" ".join(f"{x / 1e3:.0f}" for x in dem), " ".join(f"{x / 1e3:.0f}"
                      for x in lem)) if name == "N′ by x" else (f"{dem / 1e3:.1f}",
                                                                 f"{lem / 1e3:.1f}"))
            print(head + f"| {name} | {cells[0]} | {cells[1]} |")
            head = "| | | "


if __name__ == "__main__":
    main()
