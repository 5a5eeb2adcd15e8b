"""The references stage of a study: the references on the packing (the DEM ones, which take
most of a study's time) side by side in worker processes, the others in this one meanwhile."""

from __future__ import annotations

import multiprocessing
import signal
import threading
import time
import traceback
from multiprocessing.connection import wait

import numpy as np

from geoslope.model.slip_surface import SlipSurface
from geoslope.model.state import ParticleState
from geoslope.roles.base import ReferenceResult
from geoslope.runtime import threads as budget
from geoslope.runtime.progress import configure, mode, note, stage, stage_done
from geoslope.study.calls import evaluate, plugin_label
from geoslope.study.config import Study

__all__ = ["side_by_side", "threads_beside", "SideBySide", "evaluate_references"]

_STOP = {signal.SIGINT, signal.SIGTERM}


def _reference_done(timings: dict, name: str, result: ReferenceResult) -> None:
    fs = result.fs_min
    stage_done(timings, f"reference:{name}", f"FS {fs:.3f}" if np.isfinite(fs) else
               f"no FS ({result.notes or 'the method gave none'})")


def _evaluate_alone(answer, jobs, running, total: int) -> None:
    """`evaluate` in a worker process of the job (threads, progress mode, `evaluate`'s
    arguments) received from the connection `jobs`, on `threads` Numba threads, its
    kernels' budget a share of `total` among the `running` workers
    (`geoslope.runtime.threads`); sends ("ok", result, seconds) or ("error", exception,
    traceback) through the connection `answer`. Ctrl-C stays blocked: the parent ends it."""
    import numba

    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGTERM})
    threads, progress, *args = jobs.recv()
    jobs.close()
    numba.set_num_threads(threads)
    budget.share(running, total)
    configure("lines" if progress == "bars" else progress)  # bars of two processes collide
    t0 = time.perf_counter()
    try:
        answer.send(("ok", evaluate(*args), time.perf_counter() - t0))
    except BaseException as exc:  # the parent raises it
        text = traceback.format_exc()
        try:
            answer.send(("error", exc, text))
        except Exception:  # an exception that does not pickle
            answer.send(("error", RuntimeError(f"{type(exc).__name__}: {exc}"), text))


def side_by_side(study: Study) -> list[str]:
    """The references `run_study` runs side by side, one worker process each on an equal
    share of the Numba threads: those that run on the packing (``needs_state``: the DEM
    references, which take most of a study's time), when there are two or more of them and
    as many threads, and this is the main thread of a process that may start others (not
    a daemon, such as a Dask worker process of a sweep, nor one of its worker threads: the
    sweep's cases share the cores already); [] otherwise."""
    import numba

    names = [ref.name for ref in study.references if ref.needs_state]
    alone = len(names) < 2 or numba.get_num_threads() < 2
    shared = (multiprocessing.current_process().daemon
              or threading.current_thread() is not threading.main_thread())
    return [] if alone or shared else names


def _shares(references: int, threads: int) -> tuple[int, int, int]:
    """(workers, threads each, threads left to this process) of `references` side by side."""
    workers = min(references, threads)
    each = max(1, threads // workers)
    return workers, each, max(1, threads - workers * each)


def threads_beside(study: Study) -> int:
    """The Numba threads this process keeps while the study's `side_by_side` references run
    (all of them if none does)."""
    import numba

    threads = numba.get_num_threads()
    together = side_by_side(study)
    return _shares(len(together), threads)[2] if together else threads


class SideBySide:
    """The `side_by_side` references of a study, each in a spawned worker process on an
    equal share of the Numba threads (at most as many at once as threads). They start as
    soon as the packing and the surfaces are known; meanwhile this process goes on with
    the analysis on the threads left over (at least one); the last workers take up the
    threads the first free (`geoslope.runtime.threads`). `close` ends the workers,
    finished or not: a failure elsewhere does not wait for them, and a worker that dies
    (killed, out of memory) is reported, not waited for."""

    def __init__(self, study: Study, surfaces: list[SlipSurface], state: ParticleState):
        import numba

        together = side_by_side(study)
        self.indices = [k for k, ref in enumerate(study.references) if ref.name in together]
        self.threads = numba.get_num_threads()
        self.workers, each, left = _shares(len(self.indices), self.threads)
        note(f"references {', '.join(together)}: side by side in {self.workers} processes ...")
        # spawned, not forked: a threading layer (GNU OpenMP) may not survive a fork
        self.context = multiprocessing.get_context("spawn")
        self.jobs = {k: (each, mode(), study.references[k], f"references.{k}", study.scene,
                         surfaces, state, study.config.seed) for k in self.indices}
        self.labels = {k: plugin_label(study.references[k], f"references.{k}")
                       for k in self.indices}
        self.waiting = list(self.indices)
        self.running: dict[int, tuple] = {}
        self.count = self.context.Value("i", 0)  # workers running: their thread budget
        try:
            self._start()
        except BaseException:  # a signal while they start: none is left running
            self.close()
            raise
        numba.set_num_threads(left)

    def _start(self) -> None:
        while self.waiting and len(self.running) < self.workers:
            k = self.waiting.pop(0)
            receive, send = self.context.Pipe(duplex=False)
            job, give = self.context.Pipe(duplex=False)
            worker = self.context.Process(
                target=_evaluate_alone, args=(send, job, self.count, self.threads),
                daemon=True, name=f"geoslope {self.labels[k]}")
            with self.count.get_lock():
                self.count.value += 1
            # the worker inherits SIGINT and SIGTERM blocked, so a Ctrl-C at the terminal or
            # a batch system's SIGTERM to the process group gives no traceback from it: this
            # process ends it (`close`). Its job (the packing) goes through a pipe once it is
            # recorded as running, so that `close` ends it whenever a signal comes.
            signal.pthread_sigmask(signal.SIG_BLOCK, _STOP)
            try:
                worker.start()
                self.running[k] = (worker, receive)
            finally:
                signal.pthread_sigmask(signal.SIG_UNBLOCK, _STOP)
            send.close()  # the worker's end: its exit then reads as EOF here
            job.close()
            give.send(self.jobs[k])
            give.close()

    def results(self, names: list[str], timings: dict) -> dict[int, ReferenceResult]:
        """Wait for every worker; each result as it comes (its line printed, its time in
        `timings`, keyed ``reference:<name>``), by reference index."""
        out: dict[int, ReferenceResult] = {}
        while self.running:
            wait([conn for _, conn in self.running.values()], timeout=1.0)
            for k, (worker, conn) in list(self.running.items()):
                if not conn.poll():
                    continue
                try:
                    kind, value, extra = conn.recv()
                except EOFError:
                    worker.join()
                    raise RuntimeError(f"{self.labels[k]}: its worker process ended without "
                                       f"an answer (exit code {worker.exitcode})") from None
                del self.running[k]
                with self.count.get_lock():
                    self.count.value -= 1
                worker.join()
                if kind == "error":
                    value.add_note(f"in the worker process of {self.labels[k]}:\n{extra}")
                    raise value
                out[k], timings[f"reference:{names[k]}"] = value, extra
                _reference_done(timings, names[k], out[k])
            self._start()
        return out

    def close(self) -> None:
        import numba

        for worker, conn in self.running.values():
            worker.kill()  # SIGKILL: it may still have SIGTERM blocked
            worker.join()
            conn.close()
        self.running.clear()
        self.waiting.clear()
        numba.set_num_threads(self.threads)


def evaluate_references(study: Study, surfaces: list[SlipSurface],
                        state: ParticleState | None, timings: dict,
                        apart: SideBySide | None = None) -> dict[str, ReferenceResult]:
    """The references stage: every reference's result, in the study's order; those of
    `side_by_side` in worker processes (`apart`, else started and ended here), the others
    in this one meanwhile, each timed in `timings` as ``reference:<name>``."""
    seed = study.config.seed
    mine = apart is None and state is not None and bool(side_by_side(study))
    if mine:
        apart = SideBySide(study, surfaces, state)
    out: dict[int, ReferenceResult] = {}
    try:
        for k, ref in enumerate(study.references):
            if apart is None or k not in apart.indices:
                with stage(timings, f"reference:{ref.name}"):
                    out[k] = evaluate(ref, f"references.{k}", study.scene, surfaces, state,
                                      seed)
                _reference_done(timings, ref.name, out[k])
        if apart is not None:
            out.update(apart.results([ref.name for ref in study.references], timings))
    finally:
        if mine:
            apart.close()
    return {study.references[k].name: out[k] for k in sorted(out)}
