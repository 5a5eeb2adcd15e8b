"""Fixtures for the LIGGGHTS importer tests: the committed LIGGGHTS dumps and edited copies."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

import geoslope
from geoslope.roles.registry import get_registry

DATA = Path(__file__).resolve().parents[1] / "data" / "liggghts"
SLOPE_IN = Path(__file__).resolve().parents[2] / "configs" / "liggghts" / "slope.in"
# the fixture slope (tests/data/liggghts/make_fixtures.sh); values of configs/liggghts/slope.in
FIXTURE_SCENE = dict(height=0.6, angle=60.0, toe=(0.5, 0.3), width=1.5)
KN, CED, RHO, RMIN, RMAX = 2.0e7, 3.0e7, 2170.0, 0.03, 0.06


def load(scene: geoslope.Scene | None = None, seed: int = 1, **params) -> geoslope.ParticleState:
    """Import with the `liggghts` plugin found by name, `params` as in a study's source section."""
    cls = get_registry().get("source", "liggghts")
    defaults = {"atoms": DATA / "atoms.dump", "pairs": DATA / "pairs.dump"}
    p = cls.Params.model_validate({**defaults, **params})
    return cls(p).load(scene or geoslope.slope_scene(**FIXTURE_SCENE), seed)


def frames(path: Path) -> list[list[str]]:
    """The lines of each frame of a text dump."""
    out: list[list[str]] = []
    for line in path.read_text().splitlines():
        if line.startswith("ITEM: TIMESTEP"):
            out.append([])
        out[-1].append(line)
    return out


def write_frames(path: Path, frame_list: list[list[str]]) -> Path:
    path.write_text("\n".join(line for f in frame_list for line in f) + "\n")
    return path


@pytest.fixture
def copy_dir(tmp_path: Path) -> Path:
    """A folder with copies of the fixture dumps but no log.liggghts."""
    for name in ("atoms.dump", "pairs.dump"):
        shutil.copy(DATA / name, tmp_path / name)
    return tmp_path


@pytest.fixture(scope="session")
def fixture_state() -> geoslope.ParticleState:
    return load()
