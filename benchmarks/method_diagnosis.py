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
   paper's intact capacity against the Mohr–Coulomb one.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from geoslope.agreement import agreement, subsample_min_drift
from geoslope.config import Variant, load_study
from geoslope.methods import METHODS
from geoslope.path_search import trace_sequences
from geoslope.plugins import get_registry
from geoslope.state import ParticleState
from geoslope.status import Status
from geoslope.study import analyse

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
    seqs = trace_sequences(graph, state, study.scene, surfaces, band=study.config.sequences.band)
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


if __name__ == "__main__":
    main()
