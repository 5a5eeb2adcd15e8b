"""Honest output: a readable stage log when stderr is not a terminal, -q, -v/-q after the
subcommand, --version, NaN with its reason, a reused output folder whose own files stay, and
`show` on every file a run writes."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import h5py
import pytest

import geoslope
from geoslope.cli import main

from ..small_study import small_study

STUDY = small_study("references: [{plugin: bishop}]\noutputs: {dir: out, figures: false}\n",
                    title="small slope from the committed packing")
LINE = re.compile(r"^\[\d\d:\d\d:\d\d\] +\S")


@pytest.fixture
def study(tmp_path: Path) -> Path:
    path = tmp_path / "small.yaml"
    path.write_text(STUDY)
    return path


def test_redirected_run_writes_a_stage_log(study, tmp_path):
    log = tmp_path / "run.log"
    with log.open("w") as err:
        done = subprocess.run([sys.executable, "-m", "geoslope.cli", "run", str(study)],
                              stdout=subprocess.PIPE, stderr=err, text=True, timeout=300)
    assert done.returncode == 0, log.read_text()
    lines = log.read_text().splitlines()
    assert lines and all(LINE.match(x) for x in lines), lines
    text = "\n".join(lines)
    assert "\r" not in text  # no progress-bar redraws in a log
    for stage in ("checks passed: 51 trial surfaces cut the slope (of 180 tried)",
                  "source done in", "1063 particles, 2018 contacts",
                  "graph done in", "sequences done in", "reduction done in",
                  "search done in", "reference:bishop done in"):
        assert stage in text, (stage, text)
    fs = re.search(r"search done in [\d.]+ s: .*main: [\d.]+ on the starting set, "
                   r"([\d.]+) searched", text)
    assert fs and fs.group(1) in done.stdout  # the log's FS is the summary's


def test_quiet_after_the_subcommand(study, tmp_path, capsys):
    assert main(["run", str(study), "-q", "-o", str(tmp_path / "q")]) == 0
    captured = capsys.readouterr()
    assert captured.err == ""
    assert "graph: main" in captured.out
    assert main(["validate", str(study), "-v"]) == 0


def test_version(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.strip() == f"geoslope {geoslope.__version__}"


def test_reused_folder_holds_this_run_beside_the_users_files(study, tmp_path, capsys):
    out = tmp_path / "reused"
    out.mkdir()
    mine = ("fs_map.png", "packing.png", "results.h5.partial", "fs_map.partial.png")
    for name in mine:
        (out / name).write_bytes(b"old")
    (out / "outputs.txt").write_text("# an earlier run\nfs_map.png\npacking.png\n")
    (out / "notes.txt").write_text("the user's own file")
    assert main(["-q", "run", str(study), "-o", str(out)]) == 0
    # none of these is in a geoslope manifest: all are left alone (docs/results-format.md)
    assert sorted(p.name for p in out.iterdir()) == sorted(
        [*mine, "notes.txt", "outputs.txt", ".geoslope.lock", "outputs.json", "results.h5",
         "state.h5"])
    assert sorted(json.loads((out / "outputs.json").read_text())["files"]) == ["results.h5",
                                                                               "state.h5"]


def test_rerun_from_the_checkpoint_keeps_it(study, tmp_path):
    out = tmp_path / "again"
    assert main(["-q", "run", str(study), "-o", str(out)]) == 0
    rerun = f"source: {{plugin: state-file, path: {out / 'state.h5'}}}"
    study.write_text(re.sub(r"source: .*", rerun, STUDY))
    assert main(["-q", "run", str(study), "-o", str(out)]) == 0
    assert (out / "state.h5").is_file() and (out / "results.h5").is_file()
    resolved = json.loads(geoslope.load_results(out / "results.h5").attrs["config_resolved"])
    assert resolved["outputs"]["dir"] == str(out)  # -o, not the study's outputs.dir


def test_show_reads_results_and_state_and_gives_nan_reasons(study, tmp_path, capsys):
    out = tmp_path / "shown"
    assert main(["-q", "run", str(study), "-o", str(out), "--set", "reduction.stop=0.6"]) == 0
    summary = capsys.readouterr().out
    assert "graph: main" in summary and "> 0.6" in summary
    assert main(["show", str(out / "results.h5")]) == 0
    shown = capsys.readouterr().out
    assert "FS (graph method): n/a (> 0.6)" in shown
    assert "variant main: FS n/a (no surface slid)" in shown
    assert main(["show", str(out / "state.h5")]) == 0
    shown = capsys.readouterr().out
    assert "a packing (state file)" in shown and "particles 1063, contacts 2018" in shown
    with h5py.File(out / "results.h5", "r+") as h5:
        h5["references/bishop"].attrs["fs_min"] = float("nan")
        h5["references/bishop"].attrs["notes"] = "bishop: no circle converged"
    assert main(["show", str(out / "results.h5")]) == 0
    assert "reference bishop: FS n/a (bishop: no circle converged)" in capsys.readouterr().out
    # the same summary as JSON: numbers that are not FS values are null, with the reason
    assert main(["show", "--json", str(out / "results.h5")]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["kind"] == "results" and d["fs"] is None and d["fs_status"] == "> 0.6"
    assert d["references"]["bishop"] == {"fs": None, "notes": "bishop: no circle converged"}
    assert d["variants"] == {"main": None} and d["counts"]["particles"] == 1063
    assert main(["show", "--json", str(out / "state.h5")]) == 0
    d = json.loads(capsys.readouterr().out)
    assert (d["kind"], d["particles"], d["contacts"]) == ("state", 1063, 2018)


def test_line_progress_for_long_loops(monkeypatch, capsys):
    from geoslope.runtime import progress
    monkeypatch.setenv("GEOSLOPE_PROGRESS_INTERVAL", "0")
    progress.configure("lines")
    try:
        with progress.progress_bar(total=200, desc="settle", unit="step") as bar:
            bar.update(100)
            bar.set_postfix(ratio="3.1e-04", refresh=False)
            bar.update(100)
    finally:
        progress.configure(None)
    lines = capsys.readouterr().err.splitlines()
    assert all(LINE.match(x) for x in lines) and len(lines) == 3, lines
    assert "settle: 100/200 step (50 %)" in lines[0]
    assert "settle: 200/200 step (100 %), ratio 3.1e-04" in lines[1]
    assert lines[2].endswith("(done)")


@pytest.mark.parametrize("command", ["validate", "run"])
def test_output_option_that_names_a_file_is_refused(study, tmp_path, command, capsys):
    target = tmp_path / "a_file"
    target.write_text("not a folder")
    assert main([command, str(study), "-o", str(target)]) == 2
    assert f"-o {target}: cannot write the results: {target} exists and is not a folder" in \
        capsys.readouterr().err
    assert target.read_text() == "not a folder"


def test_a_reference_without_fs_says_why(study, tmp_path, monkeypatch, capsys):
    import numpy as np

    from geoslope.roles.registry import get_registry

    def no_answer(self, scene, surfaces, state, seed):
        n = len(surfaces)
        return geoslope.ReferenceResult(fs=np.full(n, np.nan), flags=np.ones(n, np.int64),
                                        fs_min=float("nan"), notes="no slide up to F = 4.0")

    monkeypatch.setattr(get_registry().get("references", "bishop"), "evaluate", no_answer)
    assert main(["run", str(study), "-o", str(tmp_path / "nan")]) == 0
    captured = capsys.readouterr()
    assert re.search(r"^reference: bishop +n/a  no slide up to F = 4.0$", captured.out, re.M)
    assert "reference:bishop done in" in captured.err
    assert "no FS (no slide up to F = 4.0)" in captured.err
