"""The corpus of bad studies and files (tests/data/bad/): every one is refused before any
work, with exit code != 0, no traceback, and a message naming the file and the key or line.

Each ``*.yaml`` there ends with comments: what is wrong, ``# expect: TEXT`` lines the error
must contain, optionally ``# args: ...`` (extra command-line arguments) and ``# own-output``
(the case is about the output folder: ``run`` gets no ``-o``).
"""

from __future__ import annotations

import shlex
from pathlib import Path

import pytest

from geoslope.cli import main
from geoslope.roles.base import ParticleSource
from geoslope.roles.registry import get_registry

BAD = Path(__file__).resolve().parents[1] / "data" / "bad"
STUDIES = sorted(BAD.glob("*.yaml"))


class WorkStarted(BaseException):
    """Raised if a study gets as far as its particle source (not caught by the CLI)."""


@pytest.fixture(autouse=True)
def no_work(monkeypatch):
    """Any particle source that starts loading fails the test."""
    def refuse(self, scene, seed):
        raise WorkStarted(f"{self.name} started: the study was not refused before work")

    reg = get_registry()
    for cls in reg.index["source"].values():
        monkeypatch.setattr(reg.get("source", cls.name), "load", refuse)
    monkeypatch.setattr(ParticleSource, "load", refuse)


def meta(path: Path) -> tuple[list[str], list[str], bool]:
    """(expected texts, extra arguments, own output) from a case's trailing comments."""
    lines = path.read_text().splitlines()
    expect = [x.removeprefix("# expect: ") for x in lines if x.startswith("# expect: ")]
    args = [a for x in lines if x.startswith("# args: ")
            for a in shlex.split(x.removeprefix("# args: "))]
    return expect, args, "# own-output" in lines


def test_corpus_is_large_enough():
    assert len(STUDIES) >= 30
    assert all(meta(p)[0] for p in STUDIES), "every case states what its error must say"


@pytest.mark.parametrize("study", STUDIES, ids=[p.stem for p in STUDIES])
@pytest.mark.parametrize("command", ["validate", "run"])
def test_bad_study_is_refused(study, command, tmp_path, capsys):
    expect, args, own_output = meta(study)
    out = tmp_path / "out"
    argv = [command, str(study), *args]
    if command == "run" and not own_output:
        argv += ["-o", str(out)]
    code = main(argv)
    err = capsys.readouterr().err
    assert code != 0
    assert "Traceback" not in err
    assert err.startswith(f"{study}:") or f"{study}: " in err, err
    for text in expect:
        assert text in err, f"{text!r} not in:\n{err}"
    assert not out.exists()


@pytest.mark.parametrize("name, expect", [
    ("binary.yaml", "not a YAML text file: byte 0x89 at offset 0"),
    ("no_such_study.yaml", "cannot read the study file"),
])
def test_unreadable_study_file(name, expect, capsys):
    path = BAD / "files" / name
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"{path}:") and expect in err, err


@pytest.mark.parametrize("name, expect", [
    ("foreign.h5", "not a readable HDF5 file"),
    ("not_a_folder.txt", "not a readable HDF5 file"),
    ("no_such.h5", "no such file"),
])
def test_show_refuses_foreign_files(name, expect, capsys):
    path = BAD / "files" / name
    assert main(["show", str(path)]) == 1
    err = capsys.readouterr().err
    assert f"{path}: " in err and expect in err and "Traceback" not in err, err


def test_show_refuses_an_hdf5_file_geoslope_did_not_write(tmp_path, capsys):
    import h5py

    path = tmp_path / "other.h5"
    with h5py.File(path, "w") as h5:
        h5["x"] = [1, 2, 3]
    assert main(["show", str(path)]) == 1
    assert f"{path}: an HDF5 file, but neither" in capsys.readouterr().err
