"""Output folders that are safe: geoslope removes or replaces only the files its manifest
proves it wrote; the earlier results stay whole until the new ones are complete (a run
killed while writing, or failing late, leaves them); one run at a time per folder."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

import geoslope
from geoslope.cli import main
from geoslope.io.folder import LOCK, MANIFEST, FolderError, OutputFolder, sha256

from ..small_study import small_study

QUICK = small_study("references: [{plugin: bishop}]\nsearch: {enabled: false}\n"
                    "outputs: {figures: false}\n")

# `geoslope run` in a subprocess that stops in the middle of writing results.h5 (its 5th
# dataset), after creating the file PAUSED, and sleeps there
PAUSED_RUN = textwrap.dedent("""
    import sys, time
    from pathlib import Path
    import geoslope.io.output as output
    from geoslope.cli import main
    real, calls = output.write_dataset, [0]
    def slow(*args, **kw):
        calls[0] += 1
        if calls[0] == 5:
            Path(sys.argv[1]).touch()
            time.sleep(600)
        return real(*args, **kw)
    output.write_dataset = slow
    sys.exit(main(sys.argv[2:]))
""")


@pytest.fixture
def earlier(tmp_path: Path) -> tuple[Path, Path, dict[str, str]]:
    """A study file, and its folder with the results of an earlier run of it."""
    study, out = tmp_path / "study.yaml", tmp_path / "out"
    study.write_text(QUICK)
    assert main(["-q", "run", str(study), "-o", str(out)]) == 0
    return study, out, {n: sha256(out / n) for n in ("results.h5", "state.h5")}


def _files(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}


def test_a_folder_of_the_users_files_with_an_outputs_txt_loses_nothing(tmp_path, capsys):
    study, out = tmp_path / "study.yaml", tmp_path / "mine"
    study.write_text(QUICK)
    out.mkdir()
    for name in ("notes.txt", "fs_map.png", "packing.png", "results.h5.partial", "data.csv"):
        (out / name).write_text(f"the user's own {name}")
    (out / "outputs.txt").write_text("fs_map.png\npacking.png\nnotes.txt\ndata.csv\n")
    mine = _files(out)
    assert main(["run", str(study), "-o", str(out)]) == 0
    assert f"{out / 'outputs.txt'} is left alone" in capsys.readouterr().err
    after = _files(out)
    assert {k: after[k] for k in mine} == mine  # every file of the user's, unchanged
    manifest = json.loads((out / MANIFEST).read_text())
    assert manifest["written_by"] == "geoslope" and manifest["study"] == str(study.resolve())
    assert manifest["files"] == {n: [sha256(out / n)] for n in ("results.h5", "state.h5")}


def test_a_results_file_geoslope_did_not_write_is_refused_before_any_work(tmp_path, capsys):
    study, out = tmp_path / "study.yaml", tmp_path / "theirs"
    study.write_text(QUICK)
    out.mkdir()
    (out / "results.h5").write_bytes(b"someone else's results")
    assert main(["run", str(study), "-o", str(out)]) == 2  # refused as validate refuses it
    err = capsys.readouterr().err
    assert f"-o {out}: cannot write the results: {out / 'results.h5'}: not written by " \
           "geoslope here" in err
    assert "source ..." not in err  # before the packing was loaded
    assert (out / "results.h5").read_bytes() == b"someone else's results"
    assert [p.name for p in out.iterdir()] == ["results.h5"]  # nothing added


def test_another_studys_folder_is_refused_and_keeps_its_state(earlier, tmp_path, capsys):
    # decided: an output folder belongs to the study file that first wrote there; a run of
    # another study into it is refused (its state.h5 may hold hours of DEM work)
    _, out, before = earlier
    other = tmp_path / "other.yaml"
    other.write_text(QUICK.replace("seed: 10037", "seed: 10037\ntitle: another study"))
    assert main(["run", str(other), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"-o {out}: cannot write the results: {out}: holds the outputs of another study " \
           f"({tmp_path / 'study.yaml'})" in err
    assert {n: sha256(out / n) for n in before} == before


def test_a_foreign_manifest_is_refused(tmp_path, capsys):
    study, out = tmp_path / "study.yaml", tmp_path / "foreign"
    study.write_text(QUICK)
    out.mkdir()
    (out / MANIFEST).write_text('{"files": {"notes.txt": ["0"]}}')
    (out / "notes.txt").write_text("mine")
    assert main(["run", str(study), "-o", str(out)]) == 2
    assert f"{out / MANIFEST}: not a geoslope manifest" in capsys.readouterr().err
    assert (out / "notes.txt").read_text() == "mine"


def test_a_rerun_replaces_its_own_files_and_only_unchanged_ones(tmp_path):
    out = tmp_path / "out"
    with OutputFolder(out, "s.yaml") as folder:
        for name in ("results.h5", "fig.png", "edited.png"):
            (folder.staging / name).write_text(f"first {name}")
        folder.commit([folder.staging / n for n in ("results.h5", "fig.png", "edited.png")])
    (out / "edited.png").write_text("the user edited this figure")
    with OutputFolder(out, "s.yaml") as folder:
        (folder.staging / "results.h5").write_text("second")
        written = folder.commit([folder.staging / "results.h5"])
    assert written == [out / "results.h5"] and (out / "results.h5").read_text() == "second"
    assert not (out / "fig.png").exists()  # the earlier run's, unchanged: removed
    assert (out / "edited.png").read_text() == "the user edited this figure"
    files = json.loads((out / MANIFEST).read_text())["files"]
    assert files == {"results.h5": [sha256(out / "results.h5")]}


def test_a_run_failing_late_leaves_the_earlier_results(earlier, monkeypatch, capsys):
    from geoslope.study import workers

    study, out, before = earlier

    def late(*args, **kw):  # the last stage fails, after the packing and the graph work
        raise ValueError("references: the reference failed late")

    monkeypatch.setattr(workers, "evaluate", late)
    assert main(["-q", "run", str(study), "-o", str(out)]) == 1
    assert "the reference failed late" in capsys.readouterr().err
    assert {n: sha256(out / n) for n in before} == before
    assert geoslope.load_results(out / "results.h5").fs_min > 0
    assert sorted(p.name for p in out.iterdir()) == [LOCK, MANIFEST, "results.h5", "state.h5"]


def _paused(out: Path, study: Path, tmp_path: Path) -> tuple[subprocess.Popen, Path]:
    """A run of `study` into `out` stopped in the middle of writing results.h5."""
    marker, err = tmp_path / "paused", tmp_path / "paused.err"
    run = subprocess.Popen([sys.executable, "-c", PAUSED_RUN, str(marker), "run", str(study),
                            "-o", str(out)], stdout=subprocess.DEVNULL, stderr=err.open("w"))
    deadline = time.monotonic() + 300
    while not marker.exists() and run.poll() is None and time.monotonic() < deadline:
        time.sleep(0.2)
    assert marker.exists(), err.read_text()
    return run, err


def test_a_run_killed_while_writing_leaves_the_earlier_results(earlier, tmp_path, capsys):
    study, out, before = earlier
    run, _ = _paused(out, study, tmp_path)
    run.send_signal(signal.SIGKILL)
    run.wait(timeout=30)
    assert {n: sha256(out / n) for n in before} == before
    assert geoslope.load_results(out / "results.h5").fs_min > 0
    # the next run takes over the dead run's lock and removes its unfinished outputs
    assert main(["run", str(study), "-o", str(out)]) == 0
    err = capsys.readouterr().err
    assert f"took over the lock of an earlier geoslope run that ended without releasing it " \
           f"(pid {run.pid} on" in err and f"removed its unfinished outputs " \
           f".geoslope-staging-{run.pid}" in err
    assert sorted(p.name for p in out.iterdir()) == [LOCK, MANIFEST, "results.h5", "state.h5"]


def test_two_runs_into_one_folder_the_second_is_refused_naming_the_first(earlier, tmp_path,
                                                                         capsys):
    study, out, before = earlier
    run, _ = _paused(out, study, tmp_path)
    try:
        assert main(["run", str(study), "-o", str(out)]) == 2
        err = capsys.readouterr().err
        assert f"{out}: in use by another geoslope run (pid {run.pid} on " in err
        assert "source ..." not in err
    finally:
        run.kill()
        run.wait(timeout=30)
    assert {n: sha256(out / n) for n in before} == before


def test_the_lock_is_released_and_a_folder_error_is_a_value_error(tmp_path):
    with OutputFolder(tmp_path, "a.yaml"):
        with pytest.raises(FolderError, match=f"pid {os.getpid()} on"):
            OutputFolder(tmp_path, "a.yaml").__enter__()
    with OutputFolder(tmp_path, "a.yaml") as again:  # released
        assert again.staging.is_dir()
    assert not again.staging.exists() and (tmp_path / LOCK).read_text() == ""
    assert issubclass(FolderError, ValueError)


def test_validate_refuses_what_run_would(earlier, tmp_path, capsys):
    study, out, _ = earlier
    assert main(["validate", str(study), "-o", str(out)]) == 0  # its own folder
    other = tmp_path / "other.yaml"
    other.write_text(QUICK)
    assert main(["validate", str(other), "-o", str(out)]) == 2
    assert "holds the outputs of another study" in capsys.readouterr().err
    with OutputFolder(out, study):  # a run holds the folder
        assert main(["validate", str(study), "-o", str(out)]) == 2
        assert f"in use by another geoslope run (pid {os.getpid()} on" in \
            capsys.readouterr().err


def test_a_new_output_under_the_name_of_a_users_file_is_written_beside_it(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "fs_map.png").write_text("the user's figure")
    (out / "fs_map.new.png").write_text("another of the user's")
    with OutputFolder(out, "s.yaml") as folder:
        (folder.staging / "fs_map.png").write_text("geoslope's")
        written = folder.commit([folder.staging / "fs_map.png"])
    assert written == [out / "fs_map.new2.png"]
    assert [(out / n).read_text() for n in ("fs_map.png", "fs_map.new.png", "fs_map.new2.png")
            ] == ["the user's figure", "another of the user's", "geoslope's"]
