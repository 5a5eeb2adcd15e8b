"""The dense fill (`geoslope_liggghts.fill`): disks at a packing fraction without overlaps,
the data file LIGGGHTS reads back, and the deck that reads it."""

from __future__ import annotations

import re
import shutil
import subprocess

import numpy as np
import pytest
from scipy.spatial import cKDTree

from .run_helpers import small_scene, source


def _fill(fraction: float, seed: int = 1):
    from geoslope_liggghts.fill import dense_fill

    return dense_fill((0.0, 0.0), (2.0, 1.0), 0.04, 0.08, fraction, np.random.default_rng(seed))


@pytest.mark.parametrize("fraction", [0.6, 0.8])
def test_fill_reaches_its_fraction_inside_the_box_without_overlaps(fraction):
    xy, r = _fill(fraction)
    area = np.pi * np.sum(r ** 2)
    assert 2.0 * fraction - np.pi * 0.08 ** 2 < area <= 2.0 * fraction  # to within one disk
    assert 0.04 <= r.min() and r.max() <= 0.08
    assert np.all(xy - r[:, None] >= -1e-12) and np.all(xy[:, 0] + r <= 2.0 + 1e-12)
    assert np.all(xy[:, 1] + r <= 1.0 + 1e-12)
    i, j = cKDTree(xy).query_pairs(0.16, output_type="ndarray").T
    overlap = r[i] + r[j] - np.hypot(*(xy[i] - xy[j]).T)
    assert overlap.max() < 0.01 * 0.04


def test_fill_is_random_by_seed():
    a, b = _fill(0.7, 1)[0], _fill(0.7, 2)[0]
    assert a.shape != b.shape or not np.allclose(a, b)
    assert np.array_equal(_fill(0.7, 3)[0], _fill(0.7, 3)[0])


def test_fill_above_jamming_is_refused_naming_the_key():
    from geoslope_liggghts.fill import dense_fill

    with pytest.raises(ValueError, match="fill_fraction"):
        dense_fill((0.0, 0.0), (1.0, 1.0), 0.04, 0.08, 0.9, np.random.default_rng(1),
                   max_sweeps=50)


def test_deck_reads_the_data_file_instead_of_the_lattice():
    from geoslope_liggghts.deck import write_deck, write_fill

    d = source().deck_inputs(small_scene())  # the default: dense
    deck, data = write_deck(small_scene(), d, 1), write_fill(small_scene(), d, 1)
    assert "read_data fill.data" in deck and "create_atoms" not in deck
    assert "create_box" not in deck and "lattice" not in deck.split("read_data")[1]
    n = int(re.search(r"^(\d+) atoms$", data, re.M).group(1))
    rows = data.split("Atoms\n\n")[1].splitlines()
    assert len(rows) == n > 100
    lattice = source(fill="lattice").deck_inputs(small_scene())
    assert write_fill(small_scene(), lattice, 1) is None
    assert "create_atoms 1 region fill" in write_deck(small_scene(), lattice, 1)


@pytest.mark.skipif(shutil.which("liggghts") is None, reason="LIGGGHTS is not installed")
def test_liggghts_reads_the_data_file_back(tmp_path):
    """The disks LIGGGHTS holds after ``read_data`` are the file's: count, radii, centres."""
    from geoslope_liggghts.dump import read_dump_frame
    from geoslope_liggghts.fill import FILL_DATA, data_file

    xy, r = _fill(0.75)
    (tmp_path / FILL_DATA).write_text(data_file(xy, r, 2170.0, (0.0, 0.0), (2.0, 1.5)))
    (tmp_path / "in.read").write_text(
        "atom_style granular\natom_modify map array sort 0 0\ndimension 2\nboundary f f p\n"
        "newton off\ncommunicate single vel yes\nunits si\n"
        f"read_data {FILL_DATA}\n"
        "dump d all custom 1 back.dump id x y z radius mass\nrun 0\n")
    subprocess.run(["liggghts", "-in", "in.read"], cwd=tmp_path, check=True,
                   capture_output=True, timeout=60)
    frame = read_dump_frame(tmp_path / "back.dump", "atoms")
    order = np.argsort(frame.column("id"))
    np.testing.assert_allclose(frame.column("radius")[order], r, rtol=1e-5)  # %g: 6 digits
    np.testing.assert_allclose(frame.column("x")[order], xy[:, 0], atol=1e-5)
    np.testing.assert_allclose(frame.column("y")[order], xy[:, 1], atol=1e-5)
    # 2-D disks of unit thickness: m = ρ π r² (LIGGGHTS' 2-D granular mass)
    np.testing.assert_allclose(frame.column("mass")[order], 2170.0 * np.pi * r ** 2, rtol=1e-5)


def test_every_stage_ends_on_the_rest_criterion_with_a_cap():
    """Each settling stage runs `chunk` steps at a time until KE / (W r̄) is below its
    tolerance (100 × before the cut), at most `max_chunks` times, whatever the fill."""
    from geoslope_liggghts.deck import write_deck

    for fill in ("dense", "lattice"):
        d = source(fill=fill, chunk=500, max_chunks=7,
                   ke_tolerance=2e-6).deck_inputs(small_scene())
        lines = write_deck(small_scene(), d, 1).splitlines()
        for stage, tol in (("settle", 2e-4), ("cohesion", 2e-4), ("equilibrium", 2e-6)):
            k = lines.index(f'print "geoslope-stage {stage}"')
            assert lines[k + 1:k + 6] == [
                "variable k loop 1 7", f"label {stage}", "run 500",
                f'if "${{ratio}} < {tol:.6g}" then "jump SELF {stage}_done"', "next k"]
