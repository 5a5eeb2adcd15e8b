"""Compiling ahead: the references that need no packing, run once in a spawned process while
the source builds the packing, so that the kernels they compile on a first run (cold Numba
cache) are cached by the time the study's own process needs them (docs/performance.md,
"The first run")."""

from __future__ import annotations

import multiprocessing
import threading

from geoslope.model.slip_surface import SlipSurface
from geoslope.runtime.progress import configure
from geoslope.study.calls import evaluate
from geoslope.study.config import Study

__all__ = ["WarmUp"]

_SURFACES = 2
"""Trial surfaces each reference is run on: its kernels compile on the first."""


def _compiled_any(run) -> bool:
    """Run `run()`; whether Numba compiled anything meanwhile (a cache miss)."""
    from numba.core import event

    with event.install_recorder("numba:compile") as rec:
        run()
    return bool(rec.buffer)


def _warm(references: list, sections: list[str], scene, surfaces: list[SlipSurface],
          seed: int, threads: int) -> None:
    """Evaluate each reference on `surfaces` on `threads` Numba threads, results dropped;
    stop after the first if it compiled nothing (the cache is warm)."""
    import numba

    numba.set_num_threads(threads)
    configure("quiet")
    for k, (ref, section) in enumerate(zip(references, sections, strict=True)):
        compiled = _compiled_any(lambda r=ref, s=section: evaluate(r, s, scene, surfaces, None,
                                                                   seed))
        if k == 0 and not compiled:
            return


class WarmUp:
    """The study's references that need no packing (``needs_state`` False: the
    limit-equilibrium ones), evaluated on its first trial surfaces in a spawned process, on
    as many Numba threads as the study's process will run them on, while this process
    builds the packing: on a cold cache their compilation takes a core the source leaves
    idle while it compiles the DEM's kernels. Started only when the study has a source,
    such references, and two threads or more, from the main thread of a process that may
    start others (not in a sweep's worker). `wait` before running those references here
    (two processes compiling one function into one cache may crash); `close` ends it."""

    def __init__(self, study: Study, surfaces: list[SlipSurface] | None,
                 threads_then: int) -> None:
        import numba

        picked = [(k, ref) for k, ref in enumerate(study.references) if not ref.needs_state]
        shared = (multiprocessing.current_process().daemon
                  or threading.current_thread() is not threading.main_thread())
        self.process = None
        if (study.source is None or not picked or not surfaces or shared
                or numba.get_num_threads() < 2):
            return
        # spawned, not forked: a threading layer (GNU OpenMP) may not survive a fork
        self.process = multiprocessing.get_context("spawn").Process(
            target=_warm, daemon=True, name="geoslope warm-up",
            args=([ref for _, ref in picked], [f"references.{k}" for k, _ in picked],
                  study.scene, surfaces[:_SURFACES], study.config.seed, threads_then))
        self.process.start()

    def wait(self) -> None:
        """Until the warm-up has ended (its failure is not this study's: the study's own
        evaluation of the references reports any)."""
        if self.process is not None:
            self.process.join()
            self.process = None

    def close(self) -> None:
        """End the warm-up, finished or not."""
        if self.process is not None:
            self.process.kill()
            self.process.join()
            self.process = None
