"""Speed of the graph-method analysis on the paper's packing, stage by stage.

    python benchmarks/analysis_speed.py [--state PATH] [--repeat 3]

Without --state, the paper packing is built once with numba-dem (the default scene) and
cached in benchmarks/.cache/paper_state.h5. Prints, per stage, the best wall time of
`--repeat` runs (Numba caches warm) and surfaces per second, for the paper-case config's
circle grid (≥ 2,000 circles).
"""

from __future__ import annotations

import argparse
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np

import geoslope
from geoslope.method.path_search import trace_sequences
from geoslope.method.strength_reduction import reduce_strength
from geoslope.study.config import load_study

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "paper-case.yaml"
CACHE = Path(__file__).resolve().parent / ".cache" / "paper_state.h5"


def paper_state(study, path: Path | None) -> geoslope.ParticleState:
    if path is not None:
        return geoslope.ParticleState.load(path)
    if CACHE.exists():
        return geoslope.ParticleState.load(CACHE)
    print("building the paper packing with numba-dem (once) ...")
    t0 = time.perf_counter()
    state = study.source.load(study.scene, study.config.seed)
    print(f"  {state.n_particles} particles in {time.perf_counter() - t0:.1f} s")
    CACHE.parent.mkdir(exist_ok=True)
    state.save(CACHE)
    return state


class Stopwatch:
    """``with clock(name):`` keeps the best time per name in `best`."""

    def __init__(self, best: dict[str, float]) -> None:
        self.best = best

    @contextmanager
    def __call__(self, name: str):
        t0 = time.perf_counter()
        yield
        self.best[name] = min(self.best.get(name, np.inf), time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--state", type=Path, help="a saved ParticleState to analyse")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    study = load_study(CONFIG)
    state = paper_state(study, args.state)
    variant = study.variants[0]
    scene, cfg = study.scene, study.config
    best: dict[str, float] = {}
    clock = Stopwatch(best)
    for _ in range(args.repeat):
        with clock("graph build"):
            graph = study.graph.build(state)
        with clock("surfaces"):
            surfaces = study.surfaces.generate(scene, state)
        with clock("sequences"):
            seqs = trace_sequences(graph, state, scene, surfaces, cfg.sequences)
        valid = [k for k, s in enumerate(seqs) if s.valid]
        with clock("weights"):
            weights = [variant.weights.weights(state, seqs[k], surfaces[k], scene)
                       for k in valid]
        law = variant.softening.law(scene.material.tan_phi)
        with clock("reduction"):
            red = reduce_strength(weights, variant.criterion, law, variant.reduction,
                                  impact_factor=variant.weights.impact_factor,
                                  passing=variant.weights.load_passing)
    n = len(surfaces)
    total = sum(best.values())
    print(f"\npaper packing: {state.n_particles} particles, {state.n_contacts} contacts; "
          f"{n} circles, {len(valid)} valid sequences, "
          f"mean length {np.mean([len(seqs[k]) for k in valid]):.0f} edges; "
          f"FS min {np.nanmin(np.where(red.slid, red.fs, np.nan)):.3f}\n")
    print(f"| {'stage':12s} | {'time (s)':>9s} | {'surfaces/s':>11s} |")
    print(f"|{'-' * 14}|{'-' * 11}|{'-' * 13}|")
    for name, t in best.items():
        print(f"| {name:12s} | {t:9.3f} | {n / t:11.0f} |")
    print(f"| {'total':12s} | {total:9.3f} | {n / total:11.0f} |")


if __name__ == "__main__":
    main()
