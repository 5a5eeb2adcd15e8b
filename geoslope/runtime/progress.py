"""What a run tells the user while it works: stage lines and progress, on stderr.

Three modes, chosen by `configure` (the command line) or ``GEOSLOPE_PROGRESS``:

- ``bars``: tqdm bars (stderr is a terminal, or ``GEOSLOPE_PROGRESS=1``);
- ``lines``: one timestamped line per stage and, for long loops, one progress line
  every ``GEOSLOPE_PROGRESS_INTERVAL`` seconds (default 15): readable in a log file
  (stderr redirected, CI, nohup, cluster jobs);
- ``quiet``: nothing (``-q``, or ``GEOSLOPE_PROGRESS=0``).

Stage lines (`note`; a run's stages through `stage` and `stage_done`) are printed in the
``bars`` and ``lines`` modes.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Literal

from tqdm.auto import tqdm

__all__ = ["progress_bar", "note", "stage", "stage_done", "configure", "mode"]

Mode = Literal["bars", "lines", "quiet"]
_forced: Mode | None = None


def configure(new: Mode | None) -> None:
    """Force a mode for this process (None: decide from the environment and stderr)."""
    global _forced
    _forced = new


def mode() -> Mode:
    """The current mode (see the module docstring)."""
    if _forced is not None:
        return _forced
    env = os.environ.get("GEOSLOPE_PROGRESS")
    if env == "0":
        return "quiet"
    if env == "1" or sys.stderr.isatty():
        return "bars"
    return "lines"


def note(message: str) -> None:
    """One stage line on stderr (``[HH:MM:SS] message``), unless quiet."""
    if mode() != "quiet":
        print(f"[{time.strftime('%H:%M:%S')}] {message}", file=sys.stderr, flush=True)


@contextmanager
def stage(timings: dict[str, float], name: str) -> Iterator[None]:
    """Time stage `name` of a run into ``timings[name]`` (s, only if it ends without error);
    its line says when it starts, `stage_done` what it gave."""
    note(f"{name} ...")
    t0 = time.perf_counter()
    yield
    timings[name] = time.perf_counter() - t0


def stage_done(timings: dict[str, float], name: str, summary: str) -> None:
    """The line that ends stage `name`: its time (``timings[name]``, s) and `summary`."""
    note(f"{name} done in {timings[name]:.1f} s: {summary}")


class LineProgress:
    """A tqdm stand-in for logs: a line every `interval` seconds and one at the end."""

    def __init__(self, total: int | float | None, desc: str, unit: str,
                 interval: float) -> None:
        self.total, self.desc, self.unit, self.interval = total, desc, unit, interval
        self.n = 0
        self.postfix = ""
        self.start = self.last = time.monotonic()
        self.printed = False

    def _line(self, final: bool = False) -> None:
        elapsed = time.monotonic() - self.start
        count = f"{self.n:,}" + (f"/{self.total:,}" if self.total else "") + f" {self.unit}"
        pct = f" ({100 * self.n / self.total:.0f} %)" if self.total else ""
        tail = f", {self.postfix}" if self.postfix else ""
        note(f"  {self.desc}: {count}{pct}{tail}, {elapsed:.0f} s" + (" (done)" if final else ""))
        self.printed = True

    def update(self, n: int | float = 1) -> None:
        self.n += n
        now = time.monotonic()
        if now - self.last >= self.interval:
            self.last = now
            self._line()

    def set_postfix(self, ordered_dict=None, refresh: bool = True, **kw) -> None:
        items = {**(ordered_dict or {}), **kw}
        self.postfix = ", ".join(f"{k} {v}" for k, v in items.items())

    def close(self) -> None:
        if self.printed or time.monotonic() - self.start >= self.interval:
            self._line(final=True)
        self.printed = False
        self.start = self.last = float("inf")  # a second close prints nothing

    def __enter__(self) -> LineProgress:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def progress_bar(total: int | float | None = None, desc: str = "", unit: str = "it", **kw):
    """A tqdm bar, a `LineProgress` or a disabled bar, by `mode`."""
    current = mode()
    if current == "lines":
        return LineProgress(total, desc, unit,
                            float(os.environ.get("GEOSLOPE_PROGRESS_INTERVAL", 15)))
    return tqdm(total=total, desc=desc, unit=unit, disable=current == "quiet",
                dynamic_ncols=True, leave=False, **kw)
