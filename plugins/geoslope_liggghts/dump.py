"""Readers for LAMMPS/LIGGGHTS text dumps: ``dump custom`` (atoms) and ``dump local`` (entries).

A dump file is a sequence of frames::

    ITEM: TIMESTEP
    92000
    ITEM: NUMBER OF ATOMS          (or: NUMBER OF ENTRIES)
    96
    ITEM: BOX BOUNDS ff ff pp      (triclinic: "xy xz yz ff ff pp" and 3 numbers a line)
    0 1.5
    0 2.1
    -0.5 0.5
    ITEM: ATOMS id type x y ...    (or: ITEM: ENTRIES c_pgl[1] c_pgl[2] ...)
    <one line of numbers per atom / entry>

Files may be gzip-compressed (``.gz``). Only the frame that is asked for is
converted to numbers (one ``np.loadtxt`` call on its rows); the other frames are only
located. Every error names the file, the 1-based line and what was expected.
"""

from __future__ import annotations

import gzip
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["DumpFrame", "MissingTimestep", "read_dump_frame", "dump_timesteps", "read_bytes"]

_FRAME = re.compile(rb"^ITEM: TIMESTEP[ \t\r]*$", re.MULTILINE)
_SECTIONS = {"atoms": (b"NUMBER OF ATOMS", b"ATOMS"), "entries": (b"NUMBER OF ENTRIES", b"ENTRIES")}
_KIND = {"atoms": "a dump custom file", "entries": "a dump local file"}


class MissingTimestep(ValueError):
    """The file has no frame at the requested time step."""


@dataclass(frozen=True)
class DumpFrame:
    """One frame of a dump file.

    Attributes
    ----------
    path : the file it came from.
    timestep : the LIGGGHTS time step number of the frame.
    box : (3, 2) float, ``[[xlo, xhi], [ylo, yhi], [zlo, zhi]]`` (m).
    periodic : (3,) bool, the box is periodic along x, y, z.
    columns : names from the ``ITEM: ATOMS`` / ``ITEM: ENTRIES`` header, in file order.
    data : (n, len(columns)) float, one row per atom / entry, in file order.
    first_line : 1-based line number of the first data row (row k is on line first_line + k).
    start_line : 1-based line number of the frame's 'ITEM: TIMESTEP'.
    """

    path: Path
    timestep: int
    box: np.ndarray
    periodic: np.ndarray
    columns: tuple[str, ...]
    data: np.ndarray
    first_line: int
    start_line: int

    def column(self, name: str) -> np.ndarray:
        """The column called `name`, (n,) float; ValueError naming the file if absent."""
        try:
            return self.data[:, self.columns.index(name)]
        except ValueError:
            raise ValueError(f"{self.path}: no column {name!r} in the header "
                             f"(line {self.first_line - 1}); columns are "
                             f"{' '.join(self.columns)}") from None

    def line_of(self, row: int) -> int:
        """1-based line number of data row `row`."""
        return self.first_line + int(row)


def read_bytes(path: Path, what: str = "dump file") -> bytes:
    """The bytes of file `path`, decompressed if they are gzip data (recognised by content).

    ValueError naming the file (`what` it is) when it cannot be read or is corrupt.
    """
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ValueError(f"{path}: cannot read the {what} ({exc.strerror})") from None
    if raw[:2] == b"\x1f\x8b":
        try:
            raw = gzip.decompress(raw)
        except (OSError, EOFError) as exc:
            raise ValueError(f"{path}: corrupt gzip file ({exc})") from None
    return raw


def _frame_starts(raw: bytes, path: Path) -> list[int]:
    starts = [m.start() for m in _FRAME.finditer(raw)]
    if not starts:
        raise ValueError(f"{path}: line 1: expected 'ITEM: TIMESTEP'; not a LIGGGHTS/LAMMPS "
                         "text dump")
    if raw[:starts[0]].strip():
        raise ValueError(f"{path}: line 1: expected 'ITEM: TIMESTEP', got "
                         f"{raw[:starts[0]].splitlines()[0][:60]!r}")
    return starts


def _timestep_at(raw: bytes, start: int, path: Path) -> int:
    """The time step number on the line after the 'ITEM: TIMESTEP' at byte `start`."""
    lines = raw[start:start + 200].split(b"\n", 2)
    line_no = raw.count(b"\n", 0, start) + 2
    try:
        return int(lines[1])
    except (IndexError, ValueError):
        got = lines[1][:40] if len(lines) > 1 else b"end of file"
        raise ValueError(f"{path}: line {line_no}: expected the time step number after "
                         f"'ITEM: TIMESTEP', got {got!r}") from None


def dump_timesteps(path: str | Path) -> list[int]:
    """Time step numbers of all frames in the file, in file order."""
    path = Path(path)
    raw = read_bytes(path)
    return [_timestep_at(raw, s, path) for s in _frame_starts(raw, path)]


class _Lines:
    """Header lines of one frame with their 1-based line numbers."""

    def __init__(self, block: bytes, first_line: int, path: Path) -> None:
        self.lines = block.split(b"\n")
        self.k = 0
        self.first_line = first_line
        self.path = path

    @property
    def line_no(self) -> int:
        return self.first_line + self.k

    def next(self, what: str) -> bytes:
        if self.k >= len(self.lines) or (self.k == len(self.lines) - 1 and not self.lines[-1]):
            raise ValueError(f"{self.path}: line {self.line_no}: truncated frame: expected "
                             f"{what}, got end of frame")
        line = self.lines[self.k].rstrip(b"\r")
        self.k += 1
        return line

    def fail(self, what: str, got: bytes) -> ValueError:
        return ValueError(f"{self.path}: line {self.line_no - 1}: expected {what}, "
                          f"got {got[:60].decode(errors='replace')!r}")


def _parse_header(lines: _Lines, section: str) -> tuple[int, int, np.ndarray, np.ndarray,
                                                         tuple[str, ...]]:
    count_item, cols_item = _SECTIONS[section]
    lines.next("'ITEM: TIMESTEP'")
    raw_ts = lines.next("the time step number")
    try:
        timestep = int(raw_ts)
    except ValueError:
        raise lines.fail("the time step number", raw_ts) from None
    item = lines.next(f"'ITEM: {count_item.decode()}'")
    if item.strip() != b"ITEM: " + count_item:
        raise lines.fail(f"'ITEM: {count_item.decode()}' ({_KIND[section]})", item)
    raw_n = lines.next("the number of rows")
    try:
        n = int(raw_n)
    except ValueError:
        raise lines.fail("the number of rows", raw_n) from None
    item = lines.next("'ITEM: BOX BOUNDS'")
    if not item.startswith(b"ITEM: BOX BOUNDS"):
        raise lines.fail("'ITEM: BOX BOUNDS ...'", item)
    flags = [f for f in item[len(b"ITEM: BOX BOUNDS"):].split() if f not in (b"xy", b"xz", b"yz")]
    periodic = np.array([f.startswith(b"p") for f in flags] if len(flags) == 3
                        else [False] * 3)
    box = np.zeros((3, 2))
    for d in range(3):
        raw_b = lines.next("a box bounds line 'lo hi'")
        try:
            lo, hi = (float(v) for v in raw_b.split()[:2])
        except ValueError:
            raise lines.fail("a box bounds line 'lo hi'", raw_b) from None
        box[d] = lo, hi
    item = lines.next(f"'ITEM: {cols_item.decode()} <columns>'")
    if not item.startswith(b"ITEM: " + cols_item):
        raise lines.fail(f"'ITEM: {cols_item.decode()} <columns>'", item)
    columns = tuple(c.decode() for c in item[len(b"ITEM: ") + len(cols_item):].split())
    if not columns:
        raise lines.fail("column names after 'ITEM: " + cols_item.decode() + "'", item)
    return timestep, n, box, periodic, columns


def _bad_row(rows: list[bytes], ncol: int) -> tuple[int, str]:
    """Index of the first malformed data row and what is wrong with it (error path only)."""
    for k, row in enumerate(rows):
        parts = row.split()
        if len(parts) != ncol:
            return k, f"{ncol} numbers, got {len(parts)}"
        try:
            [float(p) for p in parts]
        except ValueError:
            return k, f"{ncol} numbers, got {row[:60].decode(errors='replace')!r}"
    return 0, f"{ncol} numbers a row"


def read_dump_frame(path: str | Path, section: str, timestep: int | None = None) -> DumpFrame:
    """Read one frame of a dump file.

    Parameters
    ----------
    path : a ``dump custom`` file (`section` = "atoms") or a ``dump local`` file
        (`section` = "entries"); gzip-compressed files are recognised by content.
    timestep : the time step to read; None for the last frame. If several frames
        carry the same time step, the last of them is read.

    Returns
    -------
    DumpFrame

    Raises
    ------
    ValueError
        Naming the file and line: not a dump, wrong section, truncated frame,
        a row with the wrong number of values, a non-number, NaN or inf; `MissingTimestep`
        (a ValueError) if no frame has `timestep`.
    """
    if section not in _SECTIONS:
        raise ValueError(f"section: expected one of {sorted(_SECTIONS)}, got {section!r}")
    path = Path(path)
    raw = read_bytes(path)
    starts = _frame_starts(raw, path)
    steps = [_timestep_at(raw, s, path) for s in starts]
    if timestep is None:
        k = len(starts) - 1
    elif timestep in steps:
        k = len(steps) - 1 - steps[::-1].index(timestep)
    else:
        shown = ", ".join(map(str, steps[:20])) + (", ..." if len(steps) > 20 else "")
        raise MissingTimestep(f"{path}: no frame at time step {timestep}; the file has {shown}")
    end = starts[k + 1] if k + 1 < len(starts) else len(raw)
    block = raw[starts[k]:end]
    lines = _Lines(block, raw.count(b"\n", 0, starts[k]) + 1, path)
    ts, n, box, periodic, columns = _parse_header(lines, section)
    head_line = lines.line_no - 1
    rows = lines.lines[lines.k:]
    while rows and not rows[-1].strip():
        rows.pop()
    if len(rows) < n:
        raise ValueError(f"{path}: line {lines.line_no + len(rows)}: truncated frame: time step "
                         f"{ts} declares {n} rows after line {head_line}, found {len(rows)}")
    if len(rows) > n:
        raise ValueError(f"{path}: line {lines.line_no + n}: time step {ts} declares {n} rows "
                         f"after line {head_line}; expected 'ITEM: TIMESTEP' or end of file, got "
                         f"{rows[n][:60].decode(errors='replace')!r}")
    ncol = len(columns)
    try:
        data = np.loadtxt(rows, dtype=np.float64, ndmin=2) if n else np.zeros((0, ncol))
    except ValueError:
        data = None
    if data is None or data.shape != (n, ncol):
        k_bad, what = _bad_row(rows, ncol)
        raise ValueError(f"{path}: line {lines.line_no + k_bad}: expected {what} "
                         f"(columns from line {head_line})")
    bad = ~np.isfinite(data)
    if bad.any():
        k_bad, c_bad = (int(v) for v in np.argwhere(bad)[0])
        raise ValueError(f"{path}: line {lines.line_no + k_bad}: non-finite value "
                         f"{data[k_bad, c_bad]} in column {columns[c_bad]!r} (columns from line "
                         f"{head_line}; {int(bad.any(axis=1).sum())} row(s) with NaN or inf)")
    if not np.all(np.isfinite(box)):
        raise ValueError(f"{path}: line {lines.first_line + 5}: non-finite box bounds "
                         f"{box.tolist()}")
    return DumpFrame(path=path, timestep=ts, box=box, periodic=periodic, columns=columns,
                     data=data, first_line=lines.line_no, start_line=lines.first_line)
