"""Trace a process for `benchmarks/first_run.py`: Numba compilations and geoslope's stage lines.

On PYTHONPATH with ``GEOSLOPE_TRACE_DIR`` set, every Python process (the study's and its
spawned workers) appends to ``$GEOSLOPE_TRACE_DIR/<pid>.jsonl`` one record per event:
``{"t": wall s (epoch), "cpu": process CPU s, "kind": "compile" | "note" | "exit", ...}``.
A compile record holds the function, its argument types, its inclusive and exclusive
(callees' own compilations subtracted) wall and CPU seconds (the process's CPU: a
compilation runs on one thread); only cache misses compile.
"""

import atexit
import json
import os
import sys
import time

_DIR = os.environ.get("GEOSLOPE_TRACE_DIR")


def _write(record: dict) -> None:
    record.update(t=time.time(), cpu=time.process_time())
    with open(os.path.join(_DIR, f"{os.getpid()}.jsonl"), "a") as f:
        f.write(json.dumps(record) + "\n")


_pending = {"numba.core.event", "geoslope.runtime.progress"}


def _check() -> None:
    """Install a hook as soon as its module has been imported (fully)."""
    for name in list(_pending):
        module = sys.modules.get(name)
        if module is not None and not getattr(module.__spec__, "_initializing", False):
            _pending.discard(name)
            (_hook_numba if name.startswith("numba") else _hook_progress)(module)


def _hook_numba(event) -> None:
    stack = []

    class Listener(event.Listener):
        def on_start(self, ev):
            stack.append([time.perf_counter(), time.process_time(), 0.0, 0.0])

        def on_end(self, ev):
            t0, c0, children, children_cpu = stack.pop()
            total, cpu = time.perf_counter() - t0, time.process_time() - c0
            if stack:
                stack[-1][2] += total
                stack[-1][3] += cpu
            f = ev.data["dispatcher"].py_func
            _write({"kind": "compile", "function": f"{f.__module__}.{f.__qualname__}",
                    "args": str(ev.data["args"]), "inclusive": total,
                    "exclusive": total - children, "inclusive_cpu": cpu,
                    "exclusive_cpu": cpu - children_cpu, "depth": len(stack)})

    event.register("numba:compile", Listener())


def _hook_progress(progress) -> None:
    note = progress.note

    def traced(message: str) -> None:
        _write({"kind": "note", "message": message})
        note(message)

    progress.note = traced


if _DIR:
    import builtins

    _real_import = builtins.__import__

    def _import(name, *args, **kw):
        module = _real_import(name, *args, **kw)
        if _pending:
            _check()
        return module

    builtins.__import__ = _import
    def _exit() -> None:
        mp = sys.modules.get("multiprocessing")
        _write({"kind": "exit", "name": mp.current_process().name if mp else "MainProcess"})

    atexit.register(_exit)
