"""The Numba threads a kernel may use now (`thread_budget`).

In a plain process that is Numba's setting, ``numba.get_num_threads()``. In a worker process
of the study runner's side-by-side references (`geoslope.study.workers.side_by_side`) it is the
worker's share of the threads the study had, and the share grows as the other workers
finish: a kernel that asks before each chunk of its work takes up the cores they free. Only
kernels whose results do not depend on the thread count should follow it (numba-dem's do).
"""

from __future__ import annotations

__all__ = ["thread_budget"]

_shared: tuple | None = None
"""In a side-by-side worker: (the running workers, a shared ``multiprocessing.Value``;
the threads of the study)."""


def thread_budget() -> int:
    """Threads (>= 1) a kernel may run on now (module docstring)."""
    import numba

    if _shared is None:
        return numba.get_num_threads()
    running, total = _shared
    return max(1, min(numba.config.NUMBA_NUM_THREADS, total // max(1, running.value)))


def share(running, total: int) -> None:
    """Make this process a side-by-side worker: `running` (a shared ``multiprocessing.Value``
    of the workers still running) of the `total` threads (set by `geoslope.study.workers`)."""
    global _shared
    _shared = (running, int(total))
