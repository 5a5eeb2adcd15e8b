"""docs/liggghts.md tells the truth: its example's figures are what the study gives; bad
numbers in a dump are refused by file and line."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from geoslope.cli import main

from .conftest import DATA, frames, load, write_frames

ROOT = Path(__file__).resolve().parents[2]


def documented_table() -> dict[str, tuple[float, list[float]]]:
    """Analysis name -> (FS, critical circle) from the summary shown in docs/liggghts.md."""
    text = (ROOT / "docs" / "liggghts.md").read_text()
    block = re.search(r"```\nanalysis +FS +critical surface\n(.*?)```", text, re.S)
    assert block, "summary table of the example not found in docs/liggghts.md"
    rows = re.findall(r"^(\S.*?) +([\d.]+) +circle \[([^\]]*)\]$", block.group(1), re.M)
    return {name: (float(fs), [float(x) for x in circle.split()]) for name, fs, circle in rows}


def test_documented_example_reproduces(tmp_path, capsys):
    documented = documented_table()
    assert set(documented) == {"graph: main", "reference: bishop"}
    code = main(["-q", "run", str(ROOT / "configs" / "liggghts-import.yaml"), "-o",
                 str(tmp_path), "--set", "outputs.figures=false"])
    out = capsys.readouterr().out
    assert code == 0
    for name, (fs, circle) in documented.items():
        row = re.search(rf"^{re.escape(name)} +([\d.]+) +circle \[([^\]]*)\]$", out, re.M)
        assert row, (name, out)
        assert float(row.group(1)) == pytest.approx(fs, abs=0.0015), name
        assert [float(x) for x in row.group(2).split()] == pytest.approx(circle, abs=0.002)


@pytest.mark.parametrize("value", ["nan", "inf", "-inf"])
def test_non_finite_pair_force_is_refused_by_line(tmp_path, value):
    f = frames(DATA / "pairs.dump")
    last = f[-1]
    row = 9 + 4  # the fifth entry of the last frame
    parts = last[row].split()
    parts[3] = value  # force x on id1
    last[row] = " ".join(parts)
    bad = write_frames(tmp_path / "pairs.dump", f)
    line = sum(len(x) for x in f[:-1]) + row + 1
    with pytest.raises(ValueError, match=rf"pairs.dump: line {line}: non-finite value .*"
                                         r"'c_pgl\[4\]'"):
        load(pairs=bad)
