"""`liggghts-run` refuses bad input before (or at) the start, naming the key."""

from __future__ import annotations

import shutil

import pytest

from geoslope.study.config import parse_study

from .run_helpers import processes_in, small_scene, source

pytestmark = pytest.mark.skipif(shutil.which("liggghts") is None
                                or shutil.which("mpirun") is None,
                                reason="LIGGGHTS or mpirun is not installed")


def test_missing_liggghts(tmp_path, monkeypatch):
    with pytest.raises(ValueError, match=r"source\.liggghts: '/no/such/liggghts'"):
        source(liggghts="/no/such/liggghts").check(small_scene())
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(ValueError, match=r"source\.liggghts: 'liggghts' is not an executable"):
        source().check(small_scene())


def test_missing_mpirun():
    with pytest.raises(ValueError, match=r"source\.mpirun: 'no-such-mpirun'"):
        source(mpirun="no-such-mpirun").check(small_scene())


def test_failing_mpirun_names_its_keys_and_leaves_nothing(tmp_path):
    with pytest.raises(ValueError, match=r"mpirun failed .*source\.mpirun_args"):
        source(mpirun_args=["--no-such-option"], workdir=tmp_path).load(small_scene(), 1)
    assert processes_in(tmp_path) == []


def test_rank_count_above_the_cores():
    from geoslope_liggghts.mpi import available_cores

    with pytest.raises(ValueError, match=r"source\.ranks: \d+ MPI ranks, but this machine"):
        source(ranks=available_cores() + 1).check(small_scene())


def test_rank_count_zero_in_a_study(tmp_path):
    text = """
scene: {height: 0.9, angle: 45.0, toe: [1.0, 0.6], width: 3.0}
source: {plugin: liggghts-run, ranks: 0}
"""
    with pytest.raises(Exception, match=r"(?s)source\.ranks.*greater than or equal to 1"):
        parse_study(text, tmp_path / "study.yaml")


def test_particles_too_big_for_the_slope():
    with pytest.raises(ValueError, match=r"source\.rmax: 0.2 m disks are too big"):
        source(rmin=0.1, rmax=0.2).check(small_scene())


def test_domain_too_narrow():
    import geoslope

    scene = geoslope.slope_scene(height=0.9, angle=80.0, toe=(0.2, 0.6), width=0.7)
    with pytest.raises(ValueError, match=r"scene\.width: the domain"):
        source().check(scene)
