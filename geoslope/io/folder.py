"""An output folder that is safe to reuse: the run's lock, its staging folder, and the
manifest of what geoslope wrote there (docs/results-format.md, "Output folders").

geoslope removes or replaces a file only if the folder's `MANIFEST` (written by geoslope,
marked ``"written_by": "geoslope"``) lists it with the sha256 it still has. A run writes
into a staging folder inside the output folder; only when every output is complete are
they moved into place (``os.replace``, one file at a time, the manifest covering the old and
the new files meanwhile), so the earlier results stay whole until then. One run at a time
holds the folder's `LOCK` (``fcntl.flock``); a second is refused, naming the first.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
import shutil
import socket
import time
from pathlib import Path

from geoslope.runtime.progress import note

__all__ = ["OutputFolder", "FolderError", "MANIFEST", "LOCK", "MARKER", "sha256"]

MANIFEST = "outputs.json"
"""In an output folder: the files geoslope wrote there and their sha256, as JSON."""
LOCK = ".geoslope.lock"
"""In an output folder: the lock of the run writing there (its pid, host, start)."""
MARKER = "geoslope"
"""The manifest's ``written_by``: what makes it geoslope's own."""
_STAGING = ".geoslope-staging-"
_PROTECTED = ("results.h5", "state.h5")  # refused before any work if not provably ours
_PACKING = "state.h5"


class FolderError(ValueError):
    """The output folder cannot be used (in use, foreign manifest, files not ours)."""


def sha256(path: Path) -> str:
    """Hex sha256 of the file at `path`."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _study_id(study_path: Path | str | None) -> str:
    return str(Path(study_path).resolve()) if study_path else ""


class OutputFolder:
    """``with OutputFolder(dir, study_path) as out:`` write into ``out.staging``, then
    ``out.commit(paths)``; leaving the block without a commit keeps the earlier outputs
    (and the new packing, ``staging/state.h5``, as `state.h5` or ``state.unfinished.h5``).

    The folder of another study (its manifest names another study file) is refused, so are
    a foreign `MANIFEST` and a ``results.h5`` or ``state.h5`` geoslope cannot prove it
    wrote. Files in `keep` (the study's inputs) are never removed.
    """

    def __init__(self, path: str | Path, study_path: Path | str | None = None,
                 keep: set[Path] = frozenset()) -> None:
        self.path = Path(path)
        self.study = _study_id(study_path)
        self.keep = {Path(k).resolve() for k in keep}
        self.staging = self.path / f"{_STAGING}{os.getpid()}"
        self.files: dict[str, list[str]] = {}  # the earlier run's, name -> sha256s
        self.committed = False
        self._lock: int | None = None

    # -- entering: lock, manifest, staging ------------------------------------------
    def __enter__(self) -> OutputFolder:
        self.path.mkdir(parents=True, exist_ok=True)
        self._take_lock()
        try:
            self._check()
            if (self.path / "outputs.txt").is_file():
                note(f"{self.path / 'outputs.txt'} is left alone: geoslope lists what it "
                     f"writes in {MANIFEST}")
            shutil.rmtree(self.staging, ignore_errors=True)  # ours: named after our pid
            self.staging.mkdir()
        except BaseException:
            self._release()
            raise
        return self

    def _check(self) -> None:
        """Read the manifest; FolderError if it is foreign or another study's, or if a
        `_PROTECTED` file is not provably geoslope's."""
        self.files = self._read_manifest()
        for name in _PROTECTED:
            if (self.path / name).is_file() and not self.ours(name):
                raise FolderError(
                    f"{self.path / name}: not written by geoslope here (not in "
                    f"{self.path / MANIFEST}, or changed since): it is left alone; move it "
                    "away or choose another output folder (-o)")

    def problem(self) -> str | None:
        """Why a run could not use the folder now (None: it can), without side effects:
        what `__enter__` would refuse, and a lock another run holds."""
        if not self.path.is_dir():
            return None
        try:
            self._check()
        except FolderError as exc:
            return str(exc)
        lock = self.path / LOCK
        if not lock.is_file():
            return None
        fd = os.open(lock, os.O_RDONLY)
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except OSError:
            return f"{self.path}: in use by another geoslope run ({_holder(os.pread(fd, 4096, 0))})"
        finally:
            os.close(fd)  # releases the shared lock taken
        return None

    def _take_lock(self) -> None:
        fd = os.open(self.path / LOCK, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = _holder(os.pread(fd, 4096, 0))
            os.close(fd)
            raise FolderError(f"{self.path}: in use by another geoslope run ({holder}); "
                              "wait for it to end or choose another output folder (-o)"
                              ) from None
        earlier = os.pread(fd, 4096, 0)
        if earlier.strip():
            self._take_over(earlier)
        info = {"pid": os.getpid(), "host": socket.gethostname(),
                "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "staging": self.staging.name}
        os.ftruncate(fd, 0)
        os.pwrite(fd, json.dumps(info).encode(), 0)
        self._lock = fd

    def _take_over(self, earlier: bytes) -> None:
        """The lock of a run that ended without releasing it (killed): taken over, its
        staging folder (named in the lock) removed."""
        try:
            staging = json.loads(earlier).get("staging", "")
        except ValueError:
            staging = ""
        left = self.path / staging
        gone = staging.startswith(_STAGING) and "/" not in staging and left.is_dir()
        if gone:
            shutil.rmtree(left, ignore_errors=True)
        note(f"{self.path}: took over the lock of an earlier geoslope run that ended without "
             f"releasing it ({_holder(earlier)}, no longer running)"
             + (f"; removed its unfinished outputs {staging}" if gone else ""))

    def _read_manifest(self) -> dict[str, list[str]]:
        manifest = self.path / MANIFEST
        if not manifest.is_file():
            return {}
        try:
            data = json.loads(manifest.read_text())
            ok = isinstance(data, dict) and data.get("written_by") == MARKER
        except (ValueError, UnicodeDecodeError):
            ok = False
        if not ok:
            raise FolderError(f"{manifest}: not a geoslope manifest (no \"written_by\": "
                              f"\"{MARKER}\"); the folder is left alone: choose another "
                              "output folder (-o)")
        if data.get("study", "") != self.study:
            raise FolderError(
                f"{self.path}: holds the outputs of another study ({data.get('study') or '?'}"
                "); geoslope replaces only the outputs of the same study file: choose another "
                "output folder (-o), or remove them yourself")
        return {str(k): list(v) for k, v in data.get("files", {}).items()
                if "/" not in str(k) and isinstance(v, list)}

    def ours(self, name: str) -> bool:
        """Whether file `name` of the folder is one geoslope wrote, unchanged since."""
        path = self.path / name
        return name in self.files and path.is_file() and sha256(path) in self.files[name]

    # -- leaving: commit or keep ---------------------------------------------------
    def _write_manifest(self, files: dict[str, list[str]]) -> None:
        data = {"written_by": MARKER, "format": 1, "study": self.study,
                "updated": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
                "note": "files geoslope wrote here and their sha256; it removes or replaces "
                        "a file only if it is listed here and unchanged", "files": files}
        tmp = self.staging / MANIFEST
        tmp.write_text(json.dumps(data, indent=1) + "\n")
        os.replace(tmp, self.path / MANIFEST)

    def _free_name(self, name: str) -> str:
        """`name`, or ``STEM.new.SUFFIX`` (``.new2``, ...: a free name) when `name` is a file
        geoslope did not write."""
        if not (self.path / name).exists() or self.ours(name):
            return name
        p, k = Path(name), 1
        new = f"{p.stem}.new{p.suffix}"
        while (self.path / new).exists() and not self.ours(new):
            k += 1
            new = f"{p.stem}.new{k}{p.suffix}"
        note(f"{self.path / name} is not geoslope's: left alone, this run's is {new}")
        return new

    def commit(self, written: list[Path]) -> list[Path]:
        """Move the staged files `written` into the folder; remove the earlier run's files
        that this run did not write again (when unchanged); return the final paths."""
        staged = {p.name: p for p in written}
        if (self.staging / _PACKING).is_file():
            staged.setdefault(_PACKING, self.staging / _PACKING)
        sums = {name: sha256(p) for name, p in staged.items()}
        target = {name: self._free_name(name) for name in staged}
        both = {k: list(v) for k, v in self.files.items()}
        for name, digest in sums.items():
            both.setdefault(target[name], []).append(digest)
        self._write_manifest(both)  # until the end, old and new files are both provable
        for name, p in staged.items():
            os.replace(p, self.path / target[name])
        for name in set(self.files) - set(target.values()):
            path = self.path / name
            if self.ours(name) and path.resolve() not in self.keep:
                path.unlink()
        self._write_manifest({target[n]: [sums[n]] for n in staged})
        self.committed = True
        return [self.path / target[p.name] for p in written]

    def _keep_packing(self) -> Path | None:
        """After a failure: the new packing is kept (its DEM work is not lost); where."""
        packing = self.staging / _PACKING
        if not packing.is_file():
            return None
        name = _PACKING if not (self.path / _PACKING).exists() else "state.unfinished.h5"
        digest = sha256(packing)
        if (self.path / name).exists() and not self.ours(name) or \
                digest in self.files.get(_PACKING, []) and self.ours(_PACKING):
            return None  # not ours to replace, or the earlier packing itself
        self._write_manifest({**self.files, name: [digest]})
        os.replace(packing, self.path / name)
        note(f"the packing of this unfinished run is kept in {self.path / name}"
             + ("" if name == _PACKING else f" (the earlier {_PACKING} is untouched)"))
        return self.path / name

    def __exit__(self, kind, exc, tb) -> None:
        try:
            kept = None if self.committed or not self.staging.is_dir() else self._keep_packing()
            if exc is not None and len(exc.args) == 1 and isinstance(exc.args[0], str):
                # the error names the files where they are (would be) once it has left
                text = exc.args[0].replace(str(self.staging / _PACKING), str(kept)) \
                    if kept else exc.args[0]
                exc.args = (text.replace(str(self.staging), str(self.path)),)
        finally:
            shutil.rmtree(self.staging, ignore_errors=True)
            self._release()

    def _release(self) -> None:
        if self._lock is not None:
            os.ftruncate(self._lock, 0)  # not unlinked: a waiting run holds this inode
            os.close(self._lock)
            self._lock = None


def _holder(raw: bytes) -> str:
    """'pid N on HOST since T' of a lock file's text."""
    try:
        info = json.loads(raw)
        return f"pid {info['pid']} on {info['host']}, started {info['started']}"
    except (ValueError, KeyError, TypeError):
        return "a process whose lock file says nothing"
