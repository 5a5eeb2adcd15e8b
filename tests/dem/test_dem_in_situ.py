"""In-situ blocks (`geoslope_dem.lab.in_situ`): a cut keeps exactly the state's particles and
bonds, its stress is the walls', and a block cut along a specimen's own walls tests as the
specimen does."""

import copy

import numpy as np
import pytest
from geoslope_dem.lab.biaxial import biaxial_test, specimens
from geoslope_dem.lab.box import box_size, box_stresses
from geoslope_dem.lab.in_situ import (
    Cut,
    block_stress,
    crest_cuts,
    cut_block,
    depth_cuts,
    in_situ_biaxial,
)
from geoslope_dem.params import DemParams

import geoslope

PRESSURE = 30e3  # Pa
SIZE = (1.5, 3.0)  # m: about 200 disks of the paper's radii
BOND = 3000.0  # N


@pytest.fixture(scope="module")
def specimen():
    """(run, consolidated unbonded specimen, its bonded state) at `PRESSURE`."""
    run = DemParams(friction=0.3).run()
    (spec,) = specimens(run, [PRESSURE], *SIZE, seed=3)
    bonded = copy.deepcopy(spec)
    bonded.bond_touching(BOND, BOND)
    return run, spec, bonded.to_state({"source": "test"})


def _pairs(i, j, n):
    return set((np.minimum(i, j).astype(np.int64) * n + np.maximum(i, j)).tolist())


def test_cut_keeps_exactly_the_particles_and_bonds_inside(specimen):
    run, _, state = specimen
    cut = Cut(0.3, 1.2, 0.5, 2.4)
    block = cut_block(state, run.physics, cut)
    inside = cut.inside(state.xy)
    assert 0 < inside.sum() < state.n_particles
    np.testing.assert_array_equal(block.x, state.xy[inside])
    np.testing.assert_array_equal(block.mass, state.mass[inside])
    index = np.cumsum(inside) - 1
    kept = state.bonded & inside[state.i] & inside[state.j]
    n = len(block.x)
    assert _pairs(block.pi[block.bonded], block.pj[block.bonded], n) == _pairs(
        index[state.i[kept]], index[state.j[kept]], n)
    assert np.all(block.nbs[block.bonded] == BOND) and np.all(block.gravity == 0.0)
    # the walls touch the outermost particles and overlap none
    w, h = box_size(block)
    x0, y0 = block.seg[3, 0, 0], block.seg[0, 0, 1]
    assert np.min(block.x[:, 0] - block.rad - x0) == pytest.approx(0.0, abs=1e-12)
    assert np.min(x0 + w - block.x[:, 0] - block.rad) == pytest.approx(0.0, abs=1e-12)
    assert np.min(block.x[:, 1] - block.rad - y0) == pytest.approx(0.0, abs=1e-12)
    assert np.min(y0 + h - block.x[:, 1] - block.rad) == pytest.approx(0.0, abs=1e-12)


def test_block_stress_is_the_walls_stress(specimen):
    _, spec, state = specimen
    w, h = box_size(spec)
    x0, y0, inset = spec.seg[3, 0, 0], spec.seg[0, 0, 1], 0.2
    sxx, syy = block_stress(state, Cut(x0 + inset, x0 + w - inset, y0 + inset,
                                       y0 + h - inset))
    walls = box_stresses(spec, w, h)
    assert walls == pytest.approx((PRESSURE, PRESSURE), rel=0.02)
    # Love–Weber inside against the wall reactions: the mean pressure of ~100 disks
    assert 0.5 * (sxx + syy) == pytest.approx(0.5 * sum(walls), rel=0.1)


def test_block_cut_along_the_walls_tests_as_the_specimen(specimen):
    run, spec, state = specimen
    w, h = box_size(spec)
    x0, y0 = spec.seg[3, 0, 0], spec.seg[0, 0, 1]
    lab = biaxial_test(spec, PRESSURE, run.physics, BOND, BOND, max_strain=0.03)
    cut = in_situ_biaxial(state, run.physics, [Cut(x0, x0 + w, y0, y0 + h)],
                          [PRESSURE, 2 * PRESSURE], max_strain=0.03)
    first = cut.biaxial.tests[0]
    assert cut.bonds == (lab.bonds,) and first.bonds == 0  # its own bonds, none added
    assert first.peak[1] == pytest.approx(lab.peak[1], rel=0.05)
    assert 0 < first.broken <= lab.bonds


def test_at_rest_needs_two_compressed_blocks(bonded):
    """On the shared small bonded slope (conftest): the in-situ stress of a block behind the
    crest grows with depth; at rest needs two cuts, in compression (near the crest σxx is
    tensile)."""
    physics = DemParams().physics()
    deep, shallow = Cut(3.0, 4.8, 0.1, 0.8), Cut(2.6, 4.4, 1.5, 2.2)
    (sxx1, syy1), (sxx0, syy0) = block_stress(bonded, deep), block_stress(bonded, shallow)
    assert syy1 > syy0 > 0.0 and sxx1 > sxx0
    with pytest.raises(ValueError, match="at least 2 cuts"):
        in_situ_biaxial(bonded, physics, [deep], None)
    with pytest.raises(ValueError, match="in compression"):
        in_situ_biaxial(bonded, physics, [deep, shallow], None)


def test_crest_cuts_lie_in_the_body_below_the_ground():
    scene = geoslope.slope_scene()
    cuts = crest_cuts(scene, 2.0, 4.0, 3, 0.5, 0.4)
    for a, b in zip(cuts, cuts[1:], strict=False):
        assert b.x0 >= a.x1
    for c in cuts:
        corners = np.array([[c.x0, c.y1], [c.x1, c.y1], [c.x0, c.y0], [c.x1, c.y0]])
        assert np.all(scene.ground_y(corners[:, 0]) - corners[:, 1] >= 0.5 - 1e-9)
        assert c.x0 >= scene.crest[0] + 0.4 - 1e-9 and c.x1 <= scene.xmax - 0.4 + 1e-9
    with pytest.raises(ValueError, match="do not fit"):
        crest_cuts(scene, 3.0, 4.0, 4, 0.5, 0.4)


def test_bad_cuts_are_refused(specimen):
    run, _, state = specimen
    with pytest.raises(ValueError, match="x0 < x1"):
        Cut(1.0, 0.5, 0.0, 1.0)
    with pytest.raises(ValueError, match="particles, expected at least"):
        cut_block(state, run.physics, Cut(0.0, 0.2, 0.0, 0.2))
    with pytest.raises(ValueError, match="1 or one per pressure"):
        in_situ_biaxial(state, run.physics, [Cut(0, 1, 0, 1)] * 2, [1e4, 2e4, 3e4])
    with pytest.raises(ValueError, match="leaves the ground"):
        depth_cuts(geoslope.slope_scene(), 8.0, 2.0, 2.0, [0.5])
