"""How many threads each run of the DEM kernels takes: measured, not assumed.

Every step forks and joins the kernel threads twice, so a second thread pays only while it
has a core of its own. When another process holds one (a second study, a test run, a
compiler), each barrier waits for the thread the scheduler took away, and two threads ran
2 to 70 times slower than one on this project's 2-core machine (docs/performance.md,
"Sharing the cores"). The kernels' results do not depend on the thread count
(tests/dem/test_dem_threads.py), so `ThreadChoice` may switch between chunks: it runs the
allowed count (`geoslope.thread_budget`) or one, and times every chunk per
particle-step. When a chunk runs more than twice as slow as the chunks before it, it times
one chunk of the other count and one of this count again, and keeps the faster; every
`probe` chunks it times one chunk of the other count; a probe that changes nothing doubles
the wait before the next (up to 8 × `probe`). New models start from the count the last one
settled on.
"""

from __future__ import annotations

__all__ = ["ThreadChoice"]

_settled: int | None = None  # the count the last measuring model found faster


class ThreadChoice:
    """Thread counts of one model's chunks by their measured speed (module docstring).

    `pick(budget)` gives the count of the next chunk, 1 or `budget`; `record(seconds,
    work)` takes that chunk's wall time (s) and work (particles × steps). The first chunk
    of a model is not timed (it loads the kernels and builds the lists)."""

    def __init__(self, probe: int = 40, slowdown: float = 2.0) -> None:
        self.probe, self.slowdown = probe, slowdown
        self.rate: dict[int, float] = {}  # threads -> seconds per particle-step
        self.calls = 0
        self.wait = probe  # chunks from one probe to the next
        self.next = probe
        self.counts = (1, 1)  # the counts of the last pick
        self.queue: list[int] = []  # counts to time next, one chunk each
        self.current: tuple[int, bool] = (0, False)  # the last pick: (threads, timed apart)

    def _best(self, budget: int) -> int:
        if self.rate:
            return min(self.rate, key=self.rate.__getitem__)
        return _settled if _settled in (1, budget) else budget

    def pick(self, budget: int) -> int:
        if budget <= 1:
            self.current = (0, False)  # nothing to choose: not timed
            return 1
        self.calls += 1
        self.counts = (1, budget)
        self.queue = [c for c in self.queue if c in self.counts]
        best = self._best(budget)
        other = 1 if best == budget else budget
        if not self.queue and (self.calls >= self.next or (
                _settled is None and other not in self.rate and self.calls >= 3)):
            self.queue = [other]
        self.current = (self.queue.pop(0), True) if self.queue else (best, False)
        return self.current[0]

    def record(self, seconds: float, work: float) -> None:
        global _settled
        threads, apart = self.current
        if self.calls <= 1 or work <= 0 or threads == 0:
            return
        rate = seconds / work
        old = self.rate.get(threads)
        if apart:  # one fresh chunk
            if threads != min(self.rate, key=self.rate.__getitem__, default=threads):
                kept = min(self.rate.values()) <= rate
                self.wait = min(2 * self.wait, 8 * self.probe) if kept else self.probe
                self.next = self.calls + self.wait
            self.rate[threads] = rate
        elif old is not None and rate > self.slowdown * old:  # time both counts afresh
            self.queue = [c for c in self.counts if c != threads] + [threads]
        else:
            self.rate[threads] = rate if old is None else 0.5 * (old + rate)
        if len(self.rate) > 1:
            _settled = min(self.rate, key=self.rate.__getitem__)
