"""A DEM slope that does not stand is flagged by its source and stops the study."""

from __future__ import annotations

import numpy as np
import pytest
from geoslope_dem.slope import collapse_reason

import geoslope
from geoslope.study.config import parse_study
from geoslope.study.run import run_study

SCENE = geoslope.slope_scene(height=2.0, angle=60.0, toe=(1.5, 1.0), width=9.0, base=0.0)


def test_collapse_reason_names_what_failed():
    small = np.full(1000, 0.01)
    assert collapse_reason(SCENE, 2000, 40, small, 0.1, 5e-5, 1e-4) == ""
    broken = collapse_reason(SCENE, 2000, 600, small, 0.1, 5e-5, 1e-4)
    assert "600 of its 2000 bonds broke (30 % > 25 %)" in broken
    moved = collapse_reason(SCENE, 2000, 40, np.r_[small, np.full(100, 2.0)], 0.1, 5e-5, 1e-4)
    assert "moved more than 2.00 m" in moved and "0.50 m" in moved
    assert "did not come to rest" in collapse_reason(SCENE, 2000, 0, small, 0.1, 3e-3, 1e-4)


def test_a_standing_slope_that_broke_a_few_bonds_is_logged_not_refused(caplog):
    """Frictional slopes of low cohesion break 6–9 % of their bonds and stand (p95 moves
    of millimetres): logged, not refused."""
    small = np.full(1000, 0.01)
    with caplog.at_level("WARNING"):
        assert collapse_reason(SCENE, 2000, 160, small, 0.1, 5e-5, 1e-4) == ""
    assert "160 of the slope's 2000 bonds broke" in caplog.text


STUDY = """
seed: 2
scene: {height: 2.0, angle: 60.0, toe: [1.5, 1.0], width: 9.0}
source: {plugin: numba-dem, bond_rule: none, max_steps: 30000}
surfaces:
  plugin: circular
  centers: {x: [0.5, 3.0, 0.5], y: [3.0, 5.5, 0.5]}
  radii: {through_toe: true}
"""


@pytest.mark.slow
def test_an_unbonded_steep_slope_collapses_and_stops_the_study(tmp_path):
    # cohesionless disks with μp = 0.1 cannot hold a 60° face: the study must stop after
    # the source with what collapsed, the packing saved, instead of analysing a heap
    checkpoint = tmp_path / "state.h5"
    with pytest.raises(ValueError, match="the slope does not stand: .*(moved|rest)") as err:
        run_study(parse_study(STUDY), checkpoint=checkpoint)
    assert str(checkpoint) in str(err.value)
    state = geoslope.ParticleState.load(checkpoint)
    assert state.provenance["collapsed"] and state.n_particles > 500
