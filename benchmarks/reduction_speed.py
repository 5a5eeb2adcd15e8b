"""Speed of the strength-reduction engine: random sequences through the whole F range.

Run: ``python benchmarks/reduction_speed.py [--sequences 2000] [--edges 100]``.
Prints a table of sequences per second for each mode and failure criterion, on a
slope-like set (FS about 1-3) and a "strong" set (bonds and friction ×10: nothing
slides, every sequence runs through the whole F range to F_max). The first,
warm-up call compiles or loads the Numba kernels and is not timed.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import geoslope
from geoslope.method.settings import ReductionConfig
from geoslope.method.strength_reduction import reduce_strength


def random_weights(n_seq: int, n_edges: int, seed: int) -> list[geoslope.EdgeWeights]:
    """Sequences shaped like a slope's: E1 mostly > 0, bond capacity 1-8 × E1, 5 % unbonded."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n_seq):
        k = max(5, int(rng.normal(n_edges, 0.1 * n_edges)))
        e1 = rng.lognormal(0.0, 0.5, k) * np.where(rng.random(k) < 0.9, 1.0, -0.3)
        out.append(geoslope.EdgeWeights(
            e1=e1, e2_pre=np.abs(e1) * rng.uniform(1.0, 8.0, k),
            e2_post=np.abs(e1) * rng.uniform(0.2, 0.8, k), e3=rng.random(k) < 0.05))
    return out


class _BrokenFraction(geoslope.FailureCriterion):
    """Broken fraction >= 0.9 of the load-carrying edges (the default criterion's rule)."""

    name = "bench-broken-fraction"

    def slid(self, e1, broken, load, capacity, ptr, factor):
        seg = np.repeat(np.arange(len(ptr) - 1), np.diff(ptr))
        carrying = e1 > 0
        n = np.bincount(seg, weights=carrying, minlength=len(ptr) - 1)
        nb = np.bincount(seg, weights=carrying & broken, minlength=len(ptr) - 1)
        return (n > 0) & (nb >= 0.9 * n)


class _Never(geoslope.FailureCriterion):
    """Slides only by the engine's own rule (no intact edge left)."""

    name = "bench-never"

    def slid(self, e1, broken, load, capacity, ptr, factor):
        return np.zeros(len(ptr) - 1, bool)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sequences", type=int, default=2000)
    ap.add_argument("--edges", type=int, default=100)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    weights = random_weights(args.sequences, args.edges, seed=1)
    law = geoslope.SofteningLaw(peak=1.0, residual=0.5, decay=0.3)
    reduce_strength(weights[:10], _Never(), law)  # compile / load the cache
    strong = [geoslope.EdgeWeights(w.e1, 10 * w.e2_pre, 10 * w.e2_post, w.e3) for w in weights]
    print(f"{'set':<8}{'mode':<13}{'criterion':<23}{'sequences':>10}{'edges':>8}"
          f"{'time (s)':>10}{'seq/s':>8}{'slid':>6}{'median FS':>10}")
    for label, seqs in (("slope", weights), ("strong", strong)):
        for mode in ("progressive", "fixed-point"):
            for crit in (_BrokenFraction(), _Never()):
                best = np.inf
                for _ in range(args.repeat):
                    t0 = time.perf_counter()
                    res = reduce_strength(seqs, crit, law, settings=ReductionConfig(mode=mode))
                    best = min(best, time.perf_counter() - t0)
                median = np.nanmedian(res.fs) if res.slid.any() else np.nan
                print(f"{label:<8}{mode:<13}{crit.name:<23}{len(seqs):>10}{res.ptr[-1]:>8}"
                      f"{best:>10.3f}{len(seqs) / best:>8.0f}{int(res.slid.sum()):>6}"
                      f"{median:>10.3f}")


if __name__ == "__main__":
    main()
