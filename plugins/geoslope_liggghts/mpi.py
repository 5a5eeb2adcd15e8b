"""Running LIGGGHTS under ``mpirun``: the command, its environment, and a run that leaves
nothing behind.

`run_logged` starts the command in its own process group (session), reads its merged
stdout/stderr line by line, and in ``finally`` terminates the group (SIGTERM, then SIGKILL
after `GRACE` s) if any of it still runs: an exception, a Ctrl-C (SIGINT) or a SIGTERM to
this process (turned into `Interrupted` while the run lasts, in the main thread) stops
LIGGGHTS and mpirun with it. LIGGGHTS' ``ERROR`` lines (``ERROR: ...``, ``ERROR on proc
N: ...``) are collected and raised as one `LiggghtsError`.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = ["GRACE", "LiggghtsError", "Interrupted", "mpirun_command", "mpi_env",
           "available_cores", "run_logged", "version_of"]

GRACE = 5.0
"""Seconds between SIGTERM and SIGKILL of a run's process group."""

_ERROR = re.compile(r"^ERROR( on proc \d+)?:")
_VERSION = re.compile(r"^LIGGGHTS \((Version [^,)]*)")


class LiggghtsError(RuntimeError):
    """LIGGGHTS or mpirun failed: `lines` its ERROR lines (or the output's tail), `output`
    all its output lines."""

    def __init__(self, message: str, lines: list[str], output: list[str]) -> None:
        super().__init__(message)
        self.lines, self.output = lines, output


class Interrupted(KeyboardInterrupt):
    """This process received SIGTERM while LIGGGHTS ran."""


def available_cores() -> int:
    """Cores this process may run on (``sched_getaffinity``, else ``os.cpu_count``)."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def mpirun_command(ranks: int, liggghts: str, deck: Path, mpirun: str = "mpirun",
                   mpirun_args: tuple[str, ...] | list[str] = (),
                   hostfile: Path | None = None) -> list[str]:
    """``mpirun [args] [--hostfile F] -np ranks liggghts -in deck -log none`` (as root,
    Open MPI's ``--allow-run-as-root`` comes from `mpi_env`); output unbuffered."""
    host = ["--hostfile", str(hostfile)] if hostfile is not None else []
    return [mpirun, *mpirun_args, *host, "-np", str(ranks), liggghts, "-in", str(deck),
            "-log", "none", "-echo", "none"]


def mpi_env() -> dict[str, str]:
    """This process's environment, plus Open MPI's run-as-root consent when euid is 0."""
    env = dict(os.environ)
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        env.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
        env.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
    return env


def version_of(lines: list[str]) -> str | None:
    """The ``Version ...`` LIGGGHTS prints first (e.g. 'Version LIGGGHTS-PUBLIC 3.8.0'),
    from its output `lines`; None if absent."""
    for line in lines[:50]:
        if m := _VERSION.match(line.strip()):
            return m.group(1)
    return None


@contextmanager
def _sigterm_raises() -> Iterator[None]:
    """While inside, SIGTERM raises `Interrupted` (main thread only; else a no-op)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise Interrupted(f"signal {signum}")

    old = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def _stop(proc: subprocess.Popen) -> None:
    """Terminate, then kill, the process group of `proc` if anything of it still runs."""
    for sig, wait in ((signal.SIGTERM, GRACE), (signal.SIGKILL, GRACE)):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(wait)
        except subprocess.TimeoutExpired:
            continue
        try:  # the leader is gone; ranks of its group may still be exiting
            os.killpg(proc.pid, 0)
        except ProcessLookupError:
            return


def run_logged(cmd: list[str], cwd: Path, on_line: Callable[[str], None],
               env: dict[str, str] | None = None) -> list[str]:
    """Run `cmd` in `cwd`, pass each output line to `on_line`, return all lines.

    Raises
    ------
    LiggghtsError
        The output has ERROR lines, or the command exits non-zero (message: the ERROR
        lines, else the last 20 lines).
    Interrupted / KeyboardInterrupt
        SIGTERM / SIGINT to this process; the run's process group is gone by then.
    """
    lines: list[str] = []
    with _sigterm_raises():
        proc = subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                stdin=subprocess.DEVNULL, text=True, errors="replace",
                                env=env, start_new_session=True)
        try:
            for line in proc.stdout:
                lines.append(line.rstrip("\n"))
                on_line(lines[-1])
            code = proc.wait()
        finally:
            proc.stdout.close()
            _stop(proc)
    errors = [x.strip() for x in lines if _ERROR.match(x.strip())]
    if errors or code != 0:
        shown = errors or lines[-20:]
        raise LiggghtsError(f"exit code {code}:\n  " + "\n  ".join(dict.fromkeys(shown)),
                            shown, lines)
    return lines
