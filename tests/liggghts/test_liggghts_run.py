"""Acceptance: a real LIGGGHTS run of configs/liggghts/slope.in, imported and analysed.

Runs a small slope (about 400 disks, a few seconds) once per module, then checks
the import against the run and pushes the packing through a whole study.
"""

from __future__ import annotations

import re
import shutil
import subprocess

import numpy as np
import pytest
from geoslope_liggghts.convert import touching_walls

import geoslope
from geoslope.study.config import parse_study
from geoslope.study.run import run_study

from .conftest import RHO, SLOPE_IN, load

pytestmark = [
    pytest.mark.skipif(shutil.which("liggghts") is None, reason="LIGGGHTS is not installed"),
    pytest.mark.slow,
]
RMIN, RMAX = 0.03, 0.06
GEOMETRY = dict(W=3.0, tx=1.0, ty=0.6, H=1.2, angle=60.0)
SCENE = dict(height=1.2, angle=60.0, toe=(1.0, 0.6), width=3.0)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """(folder with the dumps and log.liggghts, number of atoms LIGGGHTS reports at the end)."""
    folder = tmp_path_factory.mktemp("liggghts")
    variables = {**GEOMETRY, "rmin": RMIN, "rmax": RMAX}
    cmd = ["liggghts", "-in", str(SLOPE_IN)]
    for k, v in variables.items():
        cmd += ["-var", k, str(v)]
    if shutil.which("stdbuf"):
        cmd = ["stdbuf", "-o0", *cmd]
    out = subprocess.run(cmd, cwd=folder, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0 and "ERROR" not in out.stdout, out.stdout[-2000:] + out.stderr
    n_final = int(re.findall(r"with (\d+) atoms", out.stdout)[-1])
    return folder, n_final


@pytest.fixture(scope="module")
def state(run):
    folder, _ = run
    return load(geoslope.slope_scene(**SCENE), atoms=folder / "atoms.dump",
                pairs=folder / "pairs.dump")


def test_particle_count_and_radii_match_the_run(run, state):
    _, n_final = run
    assert state.n_particles == n_final > 200
    assert RMIN <= state.radius.min() and state.radius.max() <= RMAX
    # uniform radii in [rmin, rmax]: mean (rmin + rmax) / 2
    assert state.radius.mean() == pytest.approx(0.5 * (RMIN + RMAX), rel=0.05)
    np.testing.assert_allclose(state.mass, RHO * np.pi * state.radius ** 2, rtol=2e-5)


def test_settled_particles_balance_their_weight(state):
    total = state.contact_force_sum()
    free = (touching_walls(state.xy, state.radius, state.walls) < 0) & (
        np.bincount(np.r_[state.i, state.j], minlength=state.n_particles) > 0)
    weight = np.linalg.norm(state.weight, axis=1)
    residual = np.linalg.norm(total + state.weight, axis=1) / weight
    assert free.sum() > 0.7 * state.n_particles
    assert np.median(residual[free]) < 0.05


def test_base_reaction_equals_the_total_weight(state):
    base = state.walls.force[state.walls.names.index("base")]
    assert base[1] == pytest.approx(state.weight[:, 1].sum(), rel=0.02)


def test_imported_packing_runs_through_a_circular_study(run, tmp_path):
    folder, _ = run
    text = f"""
seed: 3
scene: {{height: 1.2, angle: 60.0, toe: [1.0, 0.6], width: 3.0,
         material: {{cohesion: 2000.0}}}}
source: {{plugin: liggghts, atoms: {folder / 'atoms.dump'}, pairs: {folder / 'pairs.dump'}}}
graph: {{plugin: void-cells}}
surfaces: {{plugin: circular, centers: {{x: [0.6, 1.4, 0.4], y: [2.2, 2.6, 0.4]}},
           radii: {{through_toe: true, extra: 2, step: 0.2}}}}
weights: {{plugin: paper}}
criterion: {{plugin: broken-fraction}}
outputs: {{dir: {tmp_path / 'out'}, figures: false}}
"""
    result = run_study(parse_study(text, tmp_path / "study.yaml"))
    assert result.counts["particles"] == result.state.n_particles
    assert result.graph.n_vertices > 0.3 * result.state.n_particles
    assert result.counts["valid_sequences"] > 0
    (variant,) = result.variants
    grid = ~result.searched  # the circle search may go on to circles that slide at F_0
    assert np.all(np.isin(variant.status[grid], [0, 1, 2]))
    assert np.all(variant.fs[variant.status == 0] > 0)
