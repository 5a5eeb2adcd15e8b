"""Failure criteria of an edge sequence (docs/method.md §6): when has a trial surface slid?

Every criterion works on the flat arrays the reduction engine hands over after the
cascade at one trial factor F (see `geoslope.FailureCriterion`): ``e1``, ``broken``
(E3), ``load`` and ``capacity`` per edge, ``ptr`` (S+1,) giving each sequence's
slice. They are vectorised over all sequences (`geoslope_criteria.segments`, imported
when a criterion first runs: listing the plugins loads no Numba). The engine's own rule
("an edge has load to pass on and no intact edge is left to take it") applies whichever
criterion is chosen.
"""

from __future__ import annotations

import numpy as np
from pydantic import Field

import geoslope


class BrokenFractionParams(geoslope.PluginParams):
    threshold: float = Field(0.9, gt=0.0, le=1.0,
                             description="fraction of load-carrying edges (E1 > 0) that "
                                         "must be broken for the sequence to slide")


class BrokenFraction(geoslope.FailureCriterion):
    """The paper's criterion: enough of the load-carrying edges are broken.

    A sequence has slid when ``n_broken / n_carrying >= threshold``, counting only
    the edges that carry load, E1 > 0 (an edge that pushes the mass forward,
    E1 <= 0, neither counts nor helps). A sequence with no load-carrying edge has
    nothing driving it and never slides by this criterion.
    """

    name = "broken-fraction"
    description = "Slid when the broken fraction of load-carrying edges (E1 > 0) hits a threshold"
    Params = BrokenFractionParams
    reads = ("e1", "broken", "ptr")

    def slid(self, e1, broken, load, capacity, ptr, factor):
        from geoslope_criteria.segments import segment_sum

        carrying = np.asarray(e1) > 0
        n_carrying = segment_sum(carrying, ptr)
        n_broken = segment_sum(carrying & np.asarray(broken, bool), ptr)
        return (n_carrying > 0) & (n_broken >= self.params.threshold * n_carrying)


class CutThrough(geoslope.FailureCriterion):
    """A run of broken edges from one end of the sequence to the other.

    The sequence has slid when its broken edges form one unbroken run that starts at
    the crest-side end and finishes at the toe-side end, i.e. when **every** edge of
    the sequence is broken (E3 = 1 on all of them) — the softened zone cuts through
    the slope, as in the continuum strength reduction the paper compares with. This
    is stricter than `broken-fraction` with threshold 1, which ignores edges with
    E1 <= 0.
    """

    name = "cut-through"
    description = "Slid when the broken edges run unbroken from end to end (all edges broken)"
    reads = ("broken", "ptr")

    def slid(self, e1, broken, load, capacity, ptr, factor):
        from geoslope_criteria.segments import segment_sum

        n_edges = np.diff(ptr)
        n_broken = segment_sum(np.asarray(broken, bool), ptr)
        return (n_edges > 0) & (n_broken == n_edges)


class MomentBalance(geoslope.FailureCriterion):
    """Global limit equilibrium of the sequence: ΣE1 > Σ capacity.

    The driving moment ΣE1 is compared with the resisting moment the sequence can
    supply at this F, the sum of the current capacities (E2pre/F on intact edges,
    E2post·ratio/F on broken ones). Note: the engine's cascade conserves load and
    leaves every edge at or below its capacity, so after a completed cascade ΣE1 ≤
    Σ capacity always holds; used with `geoslope.method.strength_reduction` this criterion
    therefore adds nothing to the engine's own rule, and the FS it gives is that of
    pure load redistribution (no count of broken bonds). It is the baseline to
    compare the bond-counting criteria against.
    """

    name = "moment-balance"
    description = "Slid when the sliding moment exceeds the summed capacities (ΣE1 > ΣE2/F)"
    reads = ("e1", "capacity", "ptr")

    def slid(self, e1, broken, load, capacity, ptr, factor):
        from geoslope_criteria.segments import segment_sum

        return segment_sum(e1, ptr) > segment_sum(capacity, ptr)


@geoslope.hookimpl
def register_failure_criteria():
    return [BrokenFraction, CutThrough, MomentBalance]
