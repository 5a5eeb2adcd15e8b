"""What the importer needs from a LIGGGHTS input script or its log file.

``log.liggghts`` echoes every input command, after variable substitution when
there was any, so it is the most reliable source; an input script works too when
its lines use no ``${...}`` variables. Read are: ``units``, ``dimension``,
``fix ... gravity g vector gx gy gz`` and ``compute ID group pair/gran/local kw ...``.

The column layout of ``compute pair/gran/local`` is fixed by LIGGGHTS, whatever
order the keywords are given in (LIGGGHTS-PUBLIC 3.8, measured): see `PAIR_KEYWORDS`.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from geoslope_liggghts.dump import read_bytes

__all__ = ["PAIR_KEYWORDS", "PAIR_DEFAULT_KEYWORDS", "ScriptInfo", "read_script",
           "pair_layout", "find_script"]

PAIR_KEYWORDS: dict[str, int] = {
    "pos": 6, "vel": 6, "id": 3, "force": 3, "force_normal": 3, "force_tangential": 3,
    "torque": 3, "history": 3, "contactArea": 1, "delta": 1, "heatFlux": 1,
    "contactPoint": 3, "ms_id": 2,
}
"""Keyword -> number of columns, in the order LIGGGHTS writes them. ``history`` has 3
columns for ``tangential history`` (pass another width to `pair_layout` if needed)."""

PAIR_DEFAULT_KEYWORDS = ("pos", "vel", "id", "force", "torque", "history", "contactArea")
"""What ``compute pair/gran/local`` writes when it is given no keyword."""


@dataclass
class ScriptInfo:
    """Settings found in an input script or log file (None where absent).

    gravity : (3,) float, the acceleration vector of ``fix gravity`` (m/s²).
    pair_computes : compute ID -> its pair/gran/local keywords.
    warnings : LIGGGHTS's own ``WARNING`` lines of a log file (with their tab-indented
        continuation lines), each as ``line N: message``.
    """

    path: Path | None = None
    units: str | None = None
    dimension: int | None = None
    gravity: np.ndarray | None = None
    pair_computes: dict[str, tuple[str, ...]] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)


def read_script(path: str | Path) -> ScriptInfo:
    """Parse `path` (an input script or ``log.liggghts``); later lines override earlier ones."""
    path = Path(path)
    info = ScriptInfo(path=path)
    text = read_bytes(path, "LIGGGHTS script").decode(errors="replace")
    lines = text.splitlines()
    for line_no, line in enumerate(lines, start=1):
        if line.startswith("WARNING"):  # LIGGGHTS's output, not an echoed command
            more = [x.strip() for x in itertools.takewhile(lambda x: x.startswith("\t"),
                                                           lines[line_no:])]
            message = " ".join([line.partition(":")[2].strip(), *more]).strip()
            info.warnings.append(f"line {line_no}: {message}")
            continue
        words = line.split("#", 1)[0].split()
        if not words or any("${" in w or "$(" in w for w in words):
            continue
        cmd = words[0]
        if cmd == "units" and len(words) > 1:
            info.units = words[1]
        elif cmd == "dimension" and len(words) > 1:
            info.dimension = int(words[1]) if words[1].isdigit() else None
        elif cmd == "fix" and len(words) >= 8 and words[3] == "gravity" and words[5] == "vector":
            try:
                g, vec = float(words[4]), np.array([float(w) for w in words[6:9]])
            except ValueError:
                raise ValueError(f"{path}: line {line_no}: expected 'fix ID group gravity "
                                 f"g vector x y z' with numbers, got {line.strip()!r}") from None
            norm = float(np.linalg.norm(vec))
            if norm > 0:
                info.gravity = g * vec / norm
        elif cmd == "compute" and len(words) >= 4 and words[3] == "pair/gran/local":
            kws = tuple(w for w in words[4:] if w in PAIR_KEYWORDS)
            info.pair_computes[words[1]] = kws or PAIR_DEFAULT_KEYWORDS
    return info


def find_script(folder: Path) -> Path | None:
    """``log.liggghts`` in `folder`, else the one ``in.*`` / ``*.in`` file there, else None."""
    log = folder / "log.liggghts"
    if log.is_file():
        return log
    found = sorted(set(folder.glob("in.*")) | set(folder.glob("*.in")))
    return found[0] if len(found) == 1 else None


def pair_layout(keywords: tuple[str, ...] | list[str],
                history_width: int = 3) -> dict[str, slice]:
    """Column slices of each keyword in a ``dump local`` of ``compute pair/gran/local``.

    Parameters
    ----------
    keywords : the keywords given to the compute, in any order (duplicates ignored).
    history_width : number of ``history`` columns (3 for ``tangential history``).

    Returns
    -------
    dict keyword -> slice into the entry columns, in LIGGGHTS' fixed order.
    """
    unknown = [k for k in keywords if k not in PAIR_KEYWORDS]
    if unknown:
        raise ValueError(f"pair_keywords: unknown keyword(s) {unknown}; expected some of "
                         f"{', '.join(PAIR_KEYWORDS)}")
    widths = {**PAIR_KEYWORDS, "history": history_width}
    out, col = {}, 0
    for kw in PAIR_KEYWORDS:
        if kw in keywords:
            out[kw] = slice(col, col + widths[kw])
            col += widths[kw]
    return out
