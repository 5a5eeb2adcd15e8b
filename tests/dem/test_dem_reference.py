"""DEM strength reduction and gravity increase on a small bonded slope."""

import dataclasses

import numpy as np
import pytest
from geoslope_dem.params import ReductionParams
from geoslope_dem.plugin import DemGravityIncrease, DemStrengthReduction

import geoslope


@pytest.fixture(scope="module")
def slope(small_scene, bonded):
    return small_scene, bonded


def bracket(result) -> tuple[float, float]:
    """The tightest (stood, slid) pair of trial factors."""
    f, slid = result.arrays["factor"], result.arrays["slid"]
    return f[~slid].max(), f[slid].min()


def test_strength_reduction_brackets_a_factor_above_one(slope):
    scene, state = slope
    res = DemStrengthReduction(ReductionParams()).evaluate(scene, [None] * 3, state, seed=0)
    assert 1.0 < res.fs_min < 4.0
    lo, hi = bracket(res)
    assert hi - lo <= 0.01 and lo <= res.fs_min <= hi
    assert res.fs.shape == (3,) and np.all(np.isnan(res.fs))
    assert "slid" in res.notes


def test_halved_strengths_halve_the_reduction_factor(slope):
    scene, state = slope
    full = DemStrengthReduction(ReductionParams()).evaluate(scene, [], state, seed=0)
    ph = ReductionParams().physics(state.provenance)
    n = state.n_particles  # the material's strengths halved, the walls' friction kept
    own = {"friction": np.full(n, ph.friction / 2),
           "rolling_friction": np.full(n, ph.rolling_friction / 2)}
    weak = dataclasses.replace(state, nbs=state.nbs / 2, sbs=state.sbs / 2, extras={
        **state.extras, "particle_friction": geoslope.ExtraGroup(arrays=own)})
    half = DemStrengthReduction(ReductionParams(start=0.5, step=0.125)).evaluate(
        scene, [], weak, seed=0)
    assert half.fs_min == pytest.approx(full.fs_min / 2, abs=0.01)


def test_gravity_increase_exceeds_one_and_needs_a_state(slope):
    scene, state = slope
    res = DemGravityIncrease(ReductionParams()).evaluate(scene, [], state, seed=0)
    assert 1.0 < res.fs_min < 4.0
    lo, hi = bracket(res)
    assert hi - lo <= 0.01
    with pytest.raises(ValueError, match="needs a particle state"):
        DemGravityIncrease(ReductionParams()).evaluate(scene, [], None, seed=0)
    assert DemGravityIncrease.needs_state and DemStrengthReduction.needs_state


def test_strength_reduction_divides_every_strength_of_the_material(slope):
    from geoslope_dem.engine.forces import BOND_MU, MU_WALL
    from geoslope_dem.engine.model import DemModel, Physics

    _, state = slope
    physics = Physics(friction=0.3, wall_friction=0.2, bond_friction=0.5, rolling_friction=0.1)
    model = DemModel.from_state(state, physics)
    model.mu[::2] = 0.15  # particles of their own friction (layers) are divided alike
    before = model.prm[[MU_WALL, BOND_MU]].copy()
    mu, mur = model.mu.copy(), model.mur.copy()
    nbs, sbs = model.nbs.copy(), model.sbs.copy()
    model.reduce_strength(1.25)
    np.testing.assert_allclose(model.prm[[MU_WALL, BOND_MU]], before / [1.0, 1.25])
    np.testing.assert_allclose(model.mu, mu / 1.25)
    np.testing.assert_allclose(model.mur, mur / 1.25)
    np.testing.assert_allclose(model.nbs, nbs / 1.25)
    np.testing.assert_allclose(model.sbs, sbs / 1.25)


def test_dem_references_refuse_water_and_cracks_they_do_not_model(slope):
    scene, state = slope
    for cls in (DemStrengthReduction, DemGravityIncrease):
        for wet in (dataclasses.replace(scene, water_table=np.array([[0.0, 1.5], [9.0, 2.5]])),
                    dataclasses.replace(scene, tension_crack_depth=0.3),
                    dataclasses.replace(scene, tension_crack_depth=0.3,
                                        tension_crack_water=1.0)):
            out = cls(ReductionParams()).evaluate(wet, [], state, 1)
            assert np.isnan(out.fs_min) and "not modelled" in out.notes
            assert ("water-filled" in out.notes) == (wet.tension_crack_water > 0)


def test_trials_that_slide_end_early_with_the_full_runs_verdict(slope):
    from geoslope_dem.reference.reduction import Reduction, trial

    scene, state = slope
    red = Reduction(mode="strength", physics=ReductionParams().physics(state.provenance),
                    toe_level=float(scene.toe[1]))
    early = dataclasses.replace(red, stop_when_slid=True)
    verdicts = []
    for factor in (1.0, 3.0):  # stands, slides
        full, short = trial(state, red, factor), trial(state, early, factor)
        assert short.slid == full.slid
        verdicts.append(full.slid)
        if full.slid:
            assert short.mean_displacement > red.slide_displacement
            assert short.steps < full.steps == red.steps
        else:
            assert short.steps == full.steps
            np.testing.assert_array_equal(short.displacement, full.displacement)
    assert verdicts == [False, True]


def test_a_kept_trial_runs_on_to_the_rerun_from_the_start(slope):
    from geoslope_dem.reference.reduction import Reduction, extend, trial

    scene, state = slope
    red = Reduction(mode="strength", physics=ReductionParams().physics(state.provenance),
                    toe_level=float(scene.toe[1]), steps=2000, stop_when_slid=True)
    kept = trial(state, red, 3.0, keep=True)
    assert kept.slid and kept.model is not None and kept.steps == 2000
    on = extend(state, red, kept, 5000)
    rerun = trial(state, dataclasses.replace(red, steps=5000, stop_when_slid=False), 3.0)
    assert on.steps == rerun.steps == 5000 and on.model is None
    np.testing.assert_array_equal(on.displacement, rerun.displacement)
    np.testing.assert_array_equal(on.broken, rerun.broken)
