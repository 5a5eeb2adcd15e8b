"""Strength reduction with progressive failure (docs/method.md §6), many sequences at once.

Every sequence s is a slice ``ptr[s]:ptr[s+1]`` of flat edge arrays. At a trial
factor F each edge k has

- a **capacity** ``E2pre[k] / F`` while its bond is intact, and
  ``(E2fixed[k] + E2post[k] * ratio(D)) / F`` once broken, where ``ratio`` is the
  sequence's `SofteningLaw`, D the fraction of the sequence's edges broken so far (read
  from a table of ``ratio(k / n)``, k = 0 .. n, made once per call: `ratio_table`) and
  E2fixed the part of the post-break strength that softening does not touch (a
  residual cohesion; 0 for the paper's weights);
- a **load** ``E1[k] + received[k] - passed[k]`` (plain values, same units as E1).

One trial F runs a *cascade* of synchronous sweeps on each sequence:

1. every intact edge whose load exceeds its intact capacity breaks (E3 = 1);
   D and the broken capacities are updated;
2. every broken edge whose load exceeds its capacity passes the excess
   ``x = load - capacity`` on and keeps exactly its capacity. The excess goes half
   to the nearest intact edge on each side along the sequence, or all of it to
   the one side that has an intact edge (at an end of the sequence, or when the
   other side is all broken). The nearest intact edges are taken from the broken
   set at the start of this step. If an edge has an excess and **no intact edge is
   left** in the sequence, the sequence has slid (the cascade stops there);
3. each receiving edge, with received amount ``a`` in this sweep, breaks if
   ``load + impact_factor * a > E2pre / F`` (the impact check, paper §4.2.1);
   then it keeps ``load + a`` (the plain value) whether it broke or not.

Sweeps repeat until a sweep passes nothing on. Each sweep that passes something
either breaks a new bond or is followed by a sweep that passes nothing, so a
cascade ends after at most 2K + 1 sweeps. Broken bonds and loads persist from one
trial F to the next (capacities only shrink as F grows, so broken edges pass on
more). After the cascade, the `FailureCriterion` is called once for all
sequences still standing at that F (once per distinct F during the bisection); it
receives the engine's arrays and must not modify them.

F runs over ``start, start + step, ...`` (``start + k * step`` up to ``stop``);
a sequence that slides at F_hi is then bisected between the last standing F_lo
(restarting each time from the saved state at F_lo) and F_hi until the bracket
is at most ``2 * tolerance`` wide; its FS is the bracket's midpoint, within
±tolerance of the bracketed threshold.

Path dependence (``mode="progressive"``): because passed loads are
kept and go to the nearest intact edges *at the time of passing*, and the impact
factor acts only on what arrives at once, the FS is not guaranteed to be monotone
in the bond strengths or the friction: a stronger bond that breaks later releases
its load in one jump, and its impact can break neighbours a gradual transfer would
have spared (tests/engine show a 3-edge example). ``mode="fixed-point"`` is the
order-independent variant: at each F the loads are recomputed from E1 for the
current broken set (each maximal run of broken edges passes its total excess
``sum(max(E1 - capacity, 0))`` half to the intact edge bounding it on each side, all
to the only one at an end), an intact edge breaks when
``E1 + impact_factor * received > E2pre / F``, repeated to the least fixed point.
The loads on intact edges only grow with the broken set and the capacities only
shrink with F, so the broken set grows monotonically with F (persistence holds by
construction) and the FS never falls when any bond or friction is raised, for the
monotone criteria (`broken-fraction`, `cut-through`, `moment-balance`) and softening
laws whose ratio(D) does not grow with the damage D (for the exponential law: residual <= peak).

``passing="run"`` (fixed-point only) makes a run of broken edges one yielded zone:
it carries its summed capacity and passes on only its net overload
``max(sum(E1 - capacity), 0)``. With E2post = E2pre (no strength lost at yield) the
sequence then slides exactly when ``sum(E1) > sum(E2pre) / F`` (the Mohr–Coulomb
limit of the surface, docs/method.md §"Mohr–Coulomb weights"); with E2post < E2pre the
yielded zone spreads and the FS falls toward the residual strength. Because an edge
joining a run can lower the run's net overload, the monotonicity argument above does
not carry over; the broken set still only grows within one F and persists across F.

Conventions of the result: ``fs = NaN`` means "> F_max": the sequence did not
slide up to ``stop`` (never a number). A sequence that slides already at
``start`` has no standing bracket: its FS is reported as ``start`` and flagged in
``below_start`` (FS ≤ start).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from geoslope.method.settings import ReductionConfig
from geoslope.model.edge_sequence import EdgeWeights
from geoslope.roles.base import READ_ONLY_HINT, FailureCriterion, SofteningLaw, read_only
from geoslope.runtime.progress import progress_bar

__all__ = ["ReductionResult", "reduce_strength", "pack_weights", "ratio_table", "law_ratio"]


@dataclass
class ReductionResult:
    """FS per sequence and the edge state at failure.

    Attributes
    ----------
    fs : (S,) float
        Factor of safety; NaN when the sequence did not slide up to ``stop`` ("> F_max").
    slid : (S,) bool
        The sequence slid at some F ≤ stop.
    below_start : (S,) bool
        It slid already at the first trial F; ``fs`` is then ``start``, an upper bound.
    first_break_factor : (S,) float
        Smallest evaluated F whose state holds a bond broken by the reduction
        (not one unbonded from the start); NaN if none broke.
    broken : (E,) bool
        E3 of every edge in the state where the sequence slid (the lowest sliding F
        evaluated), or at ``stop`` for sequences that did not slide.
    load : (E,) float
        Plain load of every edge in that state (units of E1).
    capacity : (E,) float
        Capacity of every edge in that state (units of E1).
    ptr : (S+1,) int64
        Sequence s owns edges ``ptr[s]:ptr[s+1]`` of the flat arrays, in sequence order.
    factors : (T,) float
        The coarse trial factors that were scanned.
    """

    fs: np.ndarray
    slid: np.ndarray
    below_start: np.ndarray
    first_break_factor: np.ndarray
    broken: np.ndarray
    load: np.ndarray
    capacity: np.ndarray
    ptr: np.ndarray
    factors: np.ndarray

    def edges(self, s: int) -> slice:
        """The slice of the flat edge arrays that belongs to sequence ``s``."""
        return slice(int(self.ptr[s]), int(self.ptr[s + 1]))


@numba.njit(cache=True)
def _ratio(table, t0, n_broken):
    """The softening ratio of a sequence with ``n_broken`` broken edges: ``table[t0 + n_broken]``.

    The one place the engine reads a `SofteningLaw`: `ratio_table` holds ``ratio(k / n)`` for
    every k = 0 .. n of each sequence of n edges, so any law is evaluated exactly.
    """
    return table[t0 + n_broken]


@numba.njit(cache=True)
def _share(arrivals, lo, hi, x):
    """Pass x half to each intact edge lo, hi; all of it to the one that exists (-1: none)."""
    if lo >= 0 and hi >= 0:
        arrivals[lo] += 0.5 * x
        arrivals[hi] += 0.5 * x
    elif lo >= 0:
        arrivals[lo] += x
    else:
        arrivals[hi] += x


@numba.njit(cache=True)
def _cascade_one(a, b, f, impact, e1, e2pre, e2post, e2fix, table, t0, broken, load, cap,
                 arrivals, left, right):
    """Run one cascade on the edges a:b at factor f, in place; True if the sequence slid.

    ``broken`` and ``load`` hold the state on entry and are updated; ``cap`` receives
    the capacities of the final state. ``arrivals``, ``left`` and ``right`` are scratch.
    """
    n_broken = 0
    for k in range(a, b):
        if broken[k]:
            n_broken += 1
    slid = False
    while True:
        for k in range(a, b):  # step 1: plain breaks
            if not broken[k] and load[k] > e2pre[k] / f:
                broken[k] = True
                n_broken += 1
        ratio = _ratio(table, t0, n_broken)
        any_excess = False
        for k in range(a, b):
            if broken[k] and load[k] > (e2fix[k] + e2post[k] * ratio) / f:
                any_excess = True
                break
        if not any_excess:
            break
        last = -1  # nearest intact edge on each side, from the current broken set
        for k in range(a, b):
            left[k] = last
            if not broken[k]:
                last = k
        last = -1
        for k in range(b - 1, a - 1, -1):
            right[k] = last
            if not broken[k]:
                last = k
        for k in range(a, b):
            arrivals[k] = 0.0
        for k in range(a, b):  # step 2: pass the excess on
            if not broken[k]:
                continue
            c = (e2fix[k] + e2post[k] * ratio) / f
            x = load[k] - c
            if x <= 0.0:
                continue
            lo, hi = left[k], right[k]
            if lo < 0 and hi < 0:
                slid = True
                break
            load[k] = c
            _share(arrivals, lo, hi, x)
        if slid:
            break
        for k in range(a, b):  # step 3: impact check, then keep the plain load
            x = arrivals[k]
            if x > 0.0:
                if load[k] + impact * x > e2pre[k] / f:
                    broken[k] = True
                    n_broken += 1
                load[k] += x
    ratio = _ratio(table, t0, n_broken)
    for k in range(a, b):
        cap[k] = ((e2fix[k] + e2post[k] * ratio) if broken[k] else e2pre[k]) / f
    return slid


@numba.njit(cache=True)
def _fixed_point_one(a, b, f, impact, e1, e2pre, e2post, e2fix, table, t0, broken, load, cap,
                     arrivals, net_runs):
    """Order-independent cascade (``mode="fixed-point"``) on edges a:b at factor f, in place.

    Loads are recomputed from E1 for the current broken set: every maximal run of
    broken edges passes its excess half to the intact edge bounding it on each side
    (all to the one that exists); an intact edge breaks when
    ``E1 + impact * received > E2pre / f``. Repeated until no new break (with "edge"
    passing the least fixed point, which grows monotonically with f and with weaker
    bonds or friction). True if a run with excess has no intact edge to pass to.

    The excess of a run is ``sum(max(E1 - capacity, 0))`` ("edge" passing: each
    broken edge sheds its own overload) or, with ``net_runs``,
    ``max(sum(E1 - capacity), 0)`` ("run" passing: the run yields as one plastic
    zone, its edges below capacity take up the overload of the others).
    """
    n_broken = 0
    for k in range(a, b):
        if broken[k]:
            n_broken += 1
    slid = False
    while True:
        ratio = _ratio(table, t0, n_broken)
        for k in range(a, b):
            arrivals[k] = 0.0
        k = a
        while k < b:  # runs of broken edges pass their excess to the bounding intact edges
            if not broken[k]:
                k += 1
                continue
            start = k
            excess = 0.0
            while k < b and broken[k]:
                x = e1[k] - (e2fix[k] + e2post[k] * ratio) / f
                excess += x if net_runs else max(x, 0.0)
                k += 1
            lo = start - 1 if start > a else -1
            hi = k if k < b else -1
            if excess > 0.0:
                if lo < 0 and hi < 0:
                    slid = True
                else:
                    _share(arrivals, lo, hi, excess)
        if slid:
            break
        new = False
        for k in range(a, b):
            if not broken[k] and e1[k] + impact * arrivals[k] > e2pre[k] / f:
                broken[k] = True
                n_broken += 1
                new = True
        if not new:
            break
    ratio = _ratio(table, t0, n_broken)
    for k in range(a, b):
        if broken[k]:
            cap[k] = (e2fix[k] + e2post[k] * ratio) / f
            load[k] = min(e1[k], cap[k])
        else:
            cap[k] = e2pre[k] / f
            load[k] = e1[k] + arrivals[k]
    if net_runs:
        _spread_run_loads(a, b, e1, broken, load, cap)
    return slid


@numba.njit(cache=True)
def _spread_run_loads(a, b, e1, broken, load, cap):
    """Loads of "run" passing: a broken run carries min(ΣE1, Σcapacity), shared by capacity."""
    k = a
    while k < b:
        if not broken[k]:
            k += 1
            continue
        start = k
        total_e1 = 0.0
        total_cap = 0.0
        while k < b and broken[k]:
            total_e1 += e1[k]
            total_cap += cap[k]
            k += 1
        carried = min(total_e1, total_cap)
        for q in range(start, k):
            load[q] = carried * cap[q] / total_cap if total_cap > 0.0 else carried / (k - start)


@numba.njit(cache=True, parallel=True)
def _advance(seqs, factors, ptr, fixed_point, net_runs, impact, e1, e2pre, e2post, e2fix,
             initial, table, src_broken, src_load, broken, load, cap, arrivals, left, right, slid,
             engine_broke):
    """Copy the state of each sequence in ``seqs`` from src to dst and cascade it at factors[s].

    Writes ``slid[s]`` (no intact edge left to take a load) and ``engine_broke[s]``
    (the state holds a bond broken by the reduction). The sequences are independent (each
    writes only its own edges and entries), so they run on the Numba threads.
    """
    for m in numba.prange(len(seqs)):
        s = seqs[m]
        a, b = ptr[s], ptr[s + 1]
        for k in range(a, b):
            broken[k] = src_broken[k]
            load[k] = src_load[k]
        t0 = a + s  # sequence s's ratio table: table[t0 + n_broken], n_broken = 0 .. b - a
        if fixed_point:
            slid[s] = _fixed_point_one(a, b, factors[s], impact, e1, e2pre, e2post, e2fix, table,
                                       t0, broken, load, cap, arrivals, net_runs)
        else:
            slid[s] = _cascade_one(a, b, factors[s], impact, e1, e2pre, e2post, e2fix, table, t0,
                                   broken, load, cap, arrivals, left, right)
        any_new = False
        for k in range(a, b):
            if broken[k] and not initial[k]:
                any_new = True
                break
        engine_broke[s] = any_new


@numba.njit(cache=True)
def _copy_state(seqs, ptr, src_broken, src_load, src_cap, dst_broken, dst_load, dst_cap):
    """Copy the edge state of the sequences ``seqs`` from src to dst."""
    for s in seqs:
        for k in range(ptr[s], ptr[s + 1]):
            dst_broken[k] = src_broken[k]
            dst_load[k] = src_load[k]
            dst_cap[k] = src_cap[k]


@numba.njit(cache=True)
def _edge_index(seqs, ptr):
    """Flat edge indices of the sequences ``seqs`` in order, and their compact ptr."""
    sub_ptr = np.zeros(len(seqs) + 1, np.int64)
    for m in range(len(seqs)):
        sub_ptr[m + 1] = sub_ptr[m] + ptr[seqs[m] + 1] - ptr[seqs[m]]
    idx = np.empty(sub_ptr[-1], np.int64)
    for m in range(len(seqs)):
        a = ptr[seqs[m]]
        for q in range(sub_ptr[m + 1] - sub_ptr[m]):
            idx[sub_ptr[m] + q] = a + q
    return idx, sub_ptr


def pack_weights(weights: list[EdgeWeights]) -> tuple[np.ndarray, ...]:
    """Flatten per-sequence weights: (e1, e2_pre, e2_post, e2_fixed, e3, ptr), ptr (S+1,) int64.

    Raises ValueError for an empty sequence or negative E2 values.
    """
    lengths = np.array([len(w.e1) for w in weights], np.int64)
    for s in np.flatnonzero(lengths == 0):
        raise ValueError(f"weights[{s}]: empty sequence; score only valid, non-empty sequences")
    ptr = np.zeros(len(weights) + 1, np.int64)
    np.cumsum(lengths, out=ptr[1:])

    def cat(name, dtype):
        if not weights:
            return np.zeros(0, dtype)
        return np.ascontiguousarray(np.concatenate([getattr(w, name) for w in weights]), dtype)

    e1, e2pre, e2post, e2fix, e3 = (cat("e1", np.float64), cat("e2_pre", np.float64),
                                    cat("e2_post", np.float64), cat("e2_fixed", np.float64),
                                    cat("e3", np.bool_))
    arrays = (("e1", e1), ("e2_pre", e2pre), ("e2_post", e2post), ("e2_fixed", e2fix))
    for name, arr in arrays:
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"weights: {name} holds non-finite values")
    for name, arr in arrays[1:]:
        if np.any(arr < 0):
            raise ValueError(f"weights: {name} must be >= 0")
    return e1, e2pre, e2post, e2fix, e3, ptr


def law_ratio(law: SofteningLaw, damage: np.ndarray) -> np.ndarray:
    """``law.ratio(damage)`` for damages (n,) in [0, 1], checked: (n,) finite ratios >= 0.

    Raises ValueError naming the law when its ``ratio`` fails or returns anything else.
    """
    name = type(law).__name__
    try:
        out = np.asarray(law.ratio(damage), np.float64)
    except Exception as exc:
        raise ValueError(f"laws: {name}.ratio(D) on an array of damages (n,) raised "
                         f"{type(exc).__name__}: {exc}; ratio() must take a NumPy array of "
                         "broken fractions and return one ratio each") from exc
    if out.shape != damage.shape:
        raise ValueError(f"laws: {name}.ratio(D) returned shape {out.shape} for damages of "
                         f"shape {damage.shape}; it must return one ratio per damage")
    bad = ~(np.isfinite(out) & (out >= 0))
    if np.any(bad):
        k = int(np.argmax(bad))
        raise ValueError(f"laws: {name}.ratio(D) must be finite and >= 0, got {out[k]} at "
                         f"D = {damage[k]:.6g}")
    return out


def ratio_table(laws: list[SofteningLaw] | SofteningLaw, ptr: np.ndarray) -> np.ndarray:
    """(E + S,) softening ratios the engine reads (`_ratio`), from one law or one per sequence.

    Sequence s of n = ptr[s+1] - ptr[s] edges owns entries ``ptr[s] + s + k`` = ratio(k / n),
    k = 0 .. n: every broken fraction it can reach, so any law is evaluated exactly.
    """
    n_s = len(ptr) - 1
    if isinstance(laws, SofteningLaw):
        laws = [laws] * n_s
    if len(laws) != n_s:
        raise ValueError(f"laws: expected one SofteningLaw or {n_s}, got {len(laws)}")
    n = np.diff(ptr)
    owner = np.repeat(np.arange(n_s), n + 1)
    damage = (np.arange(len(owner)) - (ptr[:-1] + np.arange(n_s))[owner]) / n[owner]
    table = np.empty(len(owner))
    groups: dict[int, tuple[SofteningLaw, list[int]]] = {}
    for s, law in enumerate(laws):
        groups.setdefault(id(law), (law, []))[1].append(s)
    for law, seqs in groups.values():
        rows = np.isin(owner, seqs) if len(groups) > 1 else slice(None)
        table[rows] = law_ratio(law, damage[rows])
    return table


class _Engine:
    """The flat state of one `reduce_strength` call: a 'lo' (last standing) and 'hi' state."""

    def __init__(self, e1, e2pre, e2post, e2fix, e3, ptr, table, impact, criterion, fixed_point,
                 net_runs, fields):
        self.e1, self.e2pre, self.e2post, self.e2fix = e1, e2pre, e2post, e2fix
        self.initial, self.ptr = e3, ptr
        self.table = table
        self.impact, self.fixed_point = impact, fixed_point
        self.criterion, self.criterion_label = criterion
        self.net_runs = net_runs
        self.fields = fields
        n_e, n_s = len(e1), len(ptr) - 1
        self.lo = (e3.copy(), e1.copy(), np.zeros(n_e))
        self.hi = (e3.copy(), e1.copy(), np.zeros(n_e))
        self.trial = (e3.copy(), e1.copy(), np.zeros(n_e))
        self.scratch = (np.zeros(n_e), np.zeros(n_e, np.int64), np.zeros(n_e, np.int64))
        # what the criterion gets: read-only views of the engine's arrays, made once
        self.views: dict = {id(a): read_only(a) for a in (e1, ptr, *self.lo, *self.hi,
                                                            *self.trial)}
        self.views["fields"] = {name: read_only(v) for name, v in fields.items()}
        self.slid_rule = np.zeros(n_s, np.bool_)
        self.engine_broke = np.zeros(n_s, np.bool_)
        self.first_break = np.full(n_s, np.nan)

    def evaluate(self, seqs: np.ndarray, factors: np.ndarray, dst: tuple) -> np.ndarray:
        """Cascade the lo state of ``seqs`` at factors[s] into ``dst``; (len(seqs),) slid."""
        _advance(seqs, factors, self.ptr, self.fixed_point, self.net_runs, self.impact, self.e1,
                 self.e2pre, self.e2post, self.e2fix, self.initial, self.table, self.lo[0],
                 self.lo[1], *dst, *self.scratch, self.slid_rule, self.engine_broke)
        broke = seqs[self.engine_broke[seqs]]
        self.first_break[broke] = np.fmin(self.first_break[broke], factors[broke])
        slid = self.slid_rule[seqs].copy()
        for f in np.unique(factors[seqs[~slid]]):
            group = np.flatnonzero(~slid)
            group = group[factors[seqs[group]] == f]
            slid[group] = self._criterion(seqs[group], dst, float(f))
        return slid

    def _criterion(self, seqs: np.ndarray, state: tuple, f: float) -> np.ndarray:
        broken, load, cap = state
        if len(seqs) == len(self.ptr) - 1:  # all sequences, in order: no gather needed
            v = self.views
            arrays = (v[id(self.e1)], v[id(broken)], v[id(load)], v[id(cap)], v[id(self.ptr)])
            fields = self.views["fields"]
        else:  # fresh copies: made read-only in place
            idx, sub_ptr = _edge_index(seqs, self.ptr)
            arrays = (self.e1[idx], broken[idx], load[idx], cap[idx], sub_ptr)
            fields = {name: value[idx] for name, value in self.fields.items()}
            for a in (*arrays, *fields.values()):
                a.flags.writeable = False
        try:
            out = np.asarray(self.criterion.slid(*arrays, f, **fields))
        except Exception as exc:
            hint = (f"; {READ_ONLY_HINT}" if isinstance(exc, ValueError)
                    and "read-only" in str(exc) else "")
            raise ValueError(f"{self.criterion_label}: slid() at F = {f:.4g} raised "
                             f"{type(exc).__name__}: {exc}{hint}") from exc
        if out.shape != (len(seqs),):
            raise ValueError(f"{self.criterion_label}: slid() at F = {f:.4g} returned shape "
                             f"{out.shape}, expected ({len(seqs)},): one bool per sequence")
        odd = out[~np.isin(out, (0, 1))] if out.dtype != np.bool_ else out[:0]
        if len(odd):
            raise ValueError(f"{self.criterion_label}: slid() at F = {f:.4g} returned "
                             f"{out.dtype} values other than 0 / 1 (e.g. {odd[0]}), expected "
                             "one bool per sequence")
        return out.astype(bool)

    def keep(self, seqs: np.ndarray, src: tuple, dst: tuple) -> None:
        _copy_state(seqs, self.ptr, *src, *dst)


def reduce_strength(weights: list[EdgeWeights], criterion: FailureCriterion,
                    laws: list[SofteningLaw] | SofteningLaw,
                    settings: ReductionConfig = ReductionConfig(), impact_factor: float = 2.0,
                    passing: str = "edge", criterion_label: str | None = None,
                    fields: dict[str, np.ndarray] | None = None) -> ReductionResult:
    """Factor of safety of every sequence by progressive strength reduction.

    Parameters
    ----------
    weights : list of EdgeWeights, length S
        E1, E2pre, E2post (same units: N·m for circles, N for polylines) and the
        initial E3 of each sequence's edges, in sequence order. Sequences must be
        non-empty.
    criterion : FailureCriterion
        Decides, after each cascade, which standing sequences have slid.
    laws : SofteningLaw or list of S
        Friction ratio after a break as a function of the sequence's broken fraction D;
        ``ratio`` is evaluated (vectorised) at every D = k / n a sequence of n edges can
        reach, so a law of any shape is honoured exactly (`ratio_table`).
    settings : ReductionConfig
        The study's ``reduction`` section: the coarse scan of trial factors
        ``start + k * step <= stop``, the half-width ``tolerance`` of the final bisection
        bracket and the ``mode``. "progressive" is the paper read literally
        (docs/method.md §6): loads are passed edge by edge and kept, and the impact factor
        multiplies only the load arriving in a sweep. "fixed-point" (default) recomputes
        the loads from E1 for the broken set and applies the impact factor to all
        received load; its result does not depend on the order of breaks, and FS
        provably never falls when bonds or friction are raised (see the module
        docstring).
    impact_factor : float
        Multiplier (> 0) on passed-on load for the breakage check (paper §4.2.1).
    passing : {"edge", "run"}
        How a run of broken edges sheds load in "fixed-point" mode: "edge" (default)
        passes the sum of each broken edge's own overload; "run" treats the run as one
        yielded zone and passes only its net overload ``max(sum(E1 - capacity), 0)``,
        so broken edges below their capacity take up the others' (plastic
        redistribution, docs/method.md). "run" needs ``mode="fixed-point"``.
    criterion_label : str, optional
        How errors of ``criterion.slid`` name the criterion (default: its name and module).
    fields : dict of str to (E,) arrays, optional
        Packing fields the criterion reads, per edge: keyword arguments of ``slid``.

    Returns
    -------
    ReductionResult
        See the module docstring for the exact semantics.
    """
    if not (impact_factor > 0 and math.isfinite(impact_factor)):
        raise ValueError(f"impact_factor: expected a finite number > 0, got {impact_factor}")
    start, step, stop, mode = settings.start, settings.step, settings.stop, settings.mode
    if passing not in ("edge", "run"):
        raise ValueError(f"passing: expected 'edge' or 'run', got {passing!r}")
    if passing == "run" and mode != "fixed-point":
        raise ValueError("passing 'run' needs mode 'fixed-point' (the progressive mode passes "
                         "load edge by edge)")
    e1, e2pre, e2post, e2fix, e3, ptr = pack_weights(weights)
    n_s = len(weights)
    label = criterion_label or f"criterion plugin {criterion.name!r} ({criterion.__module__})"
    eng = _Engine(e1, e2pre, e2post, e2fix, e3, ptr, ratio_table(laws, ptr),
                  float(impact_factor), (criterion, label), mode == "fixed-point",
                  passing == "run", dict(fields or {}))
    scan = start + step * np.arange(int(math.floor((stop - start) / step + 1e-9)) + 1)
    fs_hi = np.full(n_s, np.nan)
    active = np.arange(n_s, dtype=np.int64)
    factors = np.zeros(n_s)
    with progress_bar(len(scan), desc="strength reduction", unit="F") as bar:
        for f in scan:
            if len(active) == 0:
                break
            factors[active] = f
            slid = eng.evaluate(active, factors, eng.hi)
            fs_hi[active[slid]] = f
            active = active[~slid]
            eng.keep(active, eng.hi, eng.lo)
            bar.update(1)
    fs, below_start = _bisect(eng, fs_hi, start, step, settings.tolerance)
    broken, load, cap = eng.hi
    return ReductionResult(fs=fs, slid=np.isfinite(fs_hi), below_start=below_start,
                           first_break_factor=eng.first_break, broken=broken.copy(),
                           load=load.copy(), capacity=cap.copy(), ptr=ptr, factors=scan)


def _bisect(eng: _Engine, fs_hi: np.ndarray, start: float, step: float,
            tolerance: float) -> tuple[np.ndarray, np.ndarray]:
    """Refine every slid sequence between F_hi - step (saved lo state) and F_hi.

    Returns (fs, below_start); ``eng.hi`` ends as the state at each final F_hi.
    """
    below_start = np.isclose(fs_hi, start, rtol=0.0, atol=1e-12)
    seqs = np.flatnonzero(np.isfinite(fs_hi) & ~below_start).astype(np.int64)
    hi = fs_hi.copy()
    lo = fs_hi - step
    mid = np.zeros(len(fs_hi))
    while len(seqs) and np.max(hi[seqs] - lo[seqs]) > 2.0 * tolerance:
        mid[seqs] = 0.5 * (lo[seqs] + hi[seqs])
        slid = eng.evaluate(seqs, mid, eng.trial)
        hi[seqs[slid]] = mid[seqs[slid]]
        lo[seqs[~slid]] = mid[seqs[~slid]]
        eng.keep(seqs[slid], eng.trial, eng.hi)
        eng.keep(seqs[~slid], eng.trial, eng.lo)
    fs = np.where(below_start, start, 0.5 * (lo + hi))
    return fs, below_start
