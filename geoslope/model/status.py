"""The outcome of the strength reduction on a trial surface, and how an FS is shown.

The codes are those stored in results files (``/surfaces/status``,
``/variants/<name>/status``; docs/results-format.md): their values never change.
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np

__all__ = ["Status", "STATUS_LABELS", "slid", "fs_status", "fs_label"]


class Status(IntEnum):
    """Per-surface outcome of the progressive strength reduction."""

    SLID = 0
    """It slid at a trial factor F_0 < F <= F_max: its FS is a number."""
    NOT_SLID = 1
    """It did not slide up to F_max ("> F_max"): FS NaN."""
    INVALID = 2
    """No valid edge sequence (see the sequence's reason): FS NaN."""
    SLID_AT_START = 3
    """It had already slid at the first trial factor F_0: FS = F_0, an upper bound."""

    @property
    def label(self) -> str:
        """The code's meaning in a few words, as stored in ``status_codes``."""
        return _LABELS[self]


_LABELS = {Status.SLID: "slid", Status.NOT_SLID: "> F_max", Status.INVALID: "invalid",
           Status.SLID_AT_START: "slid at F_0 (FS <= F_0)"}

STATUS_LABELS: dict[int, str] = {int(s): s.label for s in Status}
"""Code -> label, as results files store it (attribute ``status_codes``, JSON)."""


def slid(status: np.ndarray) -> np.ndarray:
    """(S,) bool: the surfaces of codes (S,) that slid up to F_max (`SLID`, `SLID_AT_START`)."""
    return np.isin(status, (Status.SLID, Status.SLID_AT_START))


def fs_status(status: int | None, start: float, stop: float) -> str:
    """How a factor of safety stands: ``slid``; ``<= F_0`` (slid at the first trial factor
    `start`); ``> F_max`` (`status` None or `NOT_SLID`: nothing slid up to `stop`);
    ``invalid``. F_0 and F_max are written as numbers (``<= 0.5``, ``> 5.0``)."""
    if status is None or status == Status.NOT_SLID:
        return f"> {stop}"
    if status == Status.SLID_AT_START:
        return f"<= {start}"
    return Status(status).label


def fs_label(fs: float, status: int | None, start: float, stop: float) -> str:
    """A factor of safety as shown in tables, logs and figures: ``1.453`` where it slid,
    else `fs_status` (``<= 0.5``, ``> 5.0``, ``invalid``)."""
    return f"{fs:.3f}" if status == Status.SLID else fs_status(status, start, stop)
