"""The paper's weights on the paper's case, and what moves their FS.

    python benchmarks/paper_accuracy.py [--seeds 5]

Runs configs/paper-case.yaml with the factor bond rule (not the calibration) and the
`paper-fixed-point` method for several DEM seeds and bond factors, and analyses the
seed-1 packing with one setting changed at a time (failure threshold and criterion,
impact factor, load-passing mode, friction rule): the sensitivity tables of
docs/validation.md, "The paper's weights: what moves their FS". Prints markdown tables:
graph FS beside the Bishop critical FS of the same scene (the rigorous reference,
≈ 1.335; log-spiral upper bound ≈ 1.36) and the DEM strength reduction where run.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from geoslope.method.path_search import trace_sequences
from geoslope.roles.registry import get_registry
from geoslope.study.config import Variant, load_study
from geoslope.study.run import analyse

CONFIG = Path(__file__).resolve().parents[1] / "configs" / "paper-case.yaml"


FACTOR_RULE = ["source.calibrate=false", "source.bond_rule=cohesion", "method=paper-fixed-point"]
"""The settings these tables were made for: bonds = factor · c · ℓ, the paper's weights."""


def packing(overrides: list[str], seed: int):
    study = load_study(CONFIG, FACTOR_RULE + overrides)
    t0 = time.perf_counter()
    state = study.source.load(study.scene, seed)
    graph = study.graph.build(state)
    surfaces = study.surfaces.generate(study.scene, state)
    seqs = trace_sequences(graph, state, study.scene, surfaces, study.config.sequences)
    return study, state, graph, surfaces, seqs, time.perf_counter() - t0


def graph_fs(study, state, graph, surfaces, seqs, variant=None, reduction=None) -> float:
    v = analyse(variant or study.variants[0], state, study.scene, surfaces, seqs,
                graph.n_vertices, reduction or study.config.reduction)
    return v.fs_min


def plugin(role: str, name: str, **params):
    cls = get_registry().get(role, name)
    return cls(cls.Params(**params))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seeds", type=int, default=5)
    args = ap.parse_args()
    base = load_study(CONFIG)
    bishop = plugin("references", "bishop").evaluate(base.scene, [], None, 1).fs_min
    print(f"Bishop critical FS of the scene: {bishop:.3f}\n")

    print("| DEM seed | particles | bonds broken at wall removal | graph FS | / Bishop |")
    print("|---|---|---|---|---|")
    fs_seeds = []
    first = None
    for seed in range(1, args.seeds + 1):
        run = packing(["source.bond_factor=3.0"], seed)
        study, state = run[0], run[1]
        fs = graph_fs(*run[:5])
        fs_seeds.append(fs)
        first = first or run
        print(f"| {seed} | {state.n_particles} | {state.provenance.get('bonds_broken', '?')} | "
              f"{fs:.3f} | {fs / bishop:.3f} |")
    fs_seeds = np.array(fs_seeds)
    print(f"| mean ± sd | | | {fs_seeds.mean():.3f} ± {fs_seeds.std(ddof=1):.3f} | "
          f"{fs_seeds.mean() / bishop:.3f} |\n")

    print("| bond factor (NBS = SBS = factor · c · ℓ) | graph FS | / Bishop |")
    print("|---|---|---|")
    for factor in (1.0, 2.0, 3.0, 4.0):
        try:
            run = packing([f"source.bond_factor={factor}"], 1)
        except ValueError as exc:
            print(f"| {factor:g} | slope does not stand in the DEM ({str(exc)[:60]}…) | |")
            continue
        fs = graph_fs(*run[:5])
        print(f"| {factor:g} | {fs:.3f} | {fs / bishop:.3f} |")
    print()

    study, state, graph, surfaces, seqs, _ = first
    main_v = study.variants[0]
    rows = [("default (broken-fraction 0.9, impact 2, fixed-point, macro tanφ)", main_v, None)]
    for thr in (0.5, 0.7, 1.0):
        rows.append((f"broken-fraction threshold {thr}", Variant(
            "t", main_v.weights, main_v.softening,
            plugin("criterion", "broken-fraction", threshold=thr)), None))
    for crit in ("cut-through", "moment-balance"):
        rows.append((f"criterion {crit}", Variant("c", main_v.weights, main_v.softening,
                                                  plugin("criterion", crit)), None))
    for imp in (1.0, 1.5, 3.0):
        rows.append((f"impact factor {imp:g}", Variant(
            "i", plugin("weights", "paper", impact_factor=imp), main_v.softening,
            main_v.criterion), None))
    rows.append(("friction rule: particle μp = 0.1", Variant(
        "f", plugin("weights", "paper", friction="particle"), main_v.softening,
        main_v.criterion), None))
    progressive = study.config.reduction.model_copy(update={"mode": "progressive"})
    rows.append(("load passing: progressive (the paper read literally)", main_v, progressive))
    rows.append(("progressive, impact factor 1", Variant(
        "pi", plugin("weights", "paper", impact_factor=1.0), main_v.softening,
        main_v.criterion), progressive))
    print("| setting (seed 1) | graph FS | / Bishop |")
    print("|---|---|---|")
    for label, variant, red in rows:
        fs = graph_fs(study, state, graph, surfaces, seqs, variant, red)
        text = f"{fs:.3f}" if np.isfinite(fs) else f"> {study.config.reduction.stop}"
        print(f"| {label} | {text} | {fs / bishop:.3f} |")


if __name__ == "__main__":
    main()
