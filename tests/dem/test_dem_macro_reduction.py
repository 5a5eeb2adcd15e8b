"""Strength reduction of the macro strength (a strength map) and the failure criteria, on
small specimens and the small bonded slope; `reduce: micro` as before."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from geoslope_dem.lab import calibration as cal
from geoslope_dem.lab import strength_map as sm
from geoslope_dem.lab.biaxial import NotAtRest, biaxial
from geoslope_dem.lab.envelope import peak_strength
from geoslope_dem.params import ReductionParams
from geoslope_dem.plugin import DemGravityIncrease, DemStrengthReduction
from geoslope_dem.reference.criteria import energy_jump, energy_slid, verdicts
from geoslope_dem.reference.reduction import Reduction, trial
from geoslope_dem.reference.run import _reduce_notes
from pydantic import ValidationError

LAB = cal.LabSettings(pressures=(15e3, 30e3, 45e3), width=1.5, height=3.0, seed=5,
                      inertial_number=2e-4, max_strain=0.03, max_iterations=8)
TRUTH = {"kn": 2.6e7, "friction": 0.3, "bond": 8000.0}
REFERENCE = Path(__file__).with_name("test_dem_micro_reduction_reference.npz")


@pytest.fixture(scope="module")
def mapped(reachable_calibration):
    """`reachable_calibration` and its strength map at F = 1, 1.3."""
    start, spec, _, cache, found = reachable_calibration
    return start, spec, found, cache, sm.strength_map(start, LAB, found, (1.0, 1.3), cache)


def test_the_map_reproduces_its_own_points(mapped):
    start, spec, found, _, smap = mapped
    assert [p.factor for p in smap.points] == [1.0, 1.3] and all(p.met for p in smap.points)
    point = smap.points[1]
    goal = sm.reduced_targets(found.targets, 1.3)
    again = biaxial(cal.with_micro(start, point.kn, point.friction, point.bond), point.bond,
                    point.bond, list(LAB.pressures), LAB.width, LAB.height, LAB.seed,
                    consolidated=spec, inertial_number=LAB.inertial_number,
                    max_strain=LAB.max_strain)
    # met as the calibration judges: E and the peak strength τ(σ) (docs/calibration.md)
    _, se = peak_strength(*np.array([t.peak for t in again.tests]).T, LAB.judged_stresses())
    miss = cal.misfits(again.young, again.peak.cohesion, again.peak.friction_angle, list(se),
                       goal, LAB)
    assert miss["E"] <= 1.0 and miss["strength"] <= 1.0 + 1e-3  # c, φ, se rounded to the grid
    assert (again.peak.cohesion, again.young) == pytest.approx((point.cohesion, point.young))


def test_macro_trial_parameters_fall_with_the_factor(mapped):
    *_, smap = mapped
    scales = np.array([smap.scales(f) for f in np.linspace(1.0, 1.3, 7)])
    np.testing.assert_allclose(scales[0], 1.0)
    assert np.all(np.diff(scales[:, 0]) < 0) and np.all(np.diff(scales[:, 1]) < 0)
    with pytest.raises(ValueError, match="outside the strength map"):
        smap.scales(1.5)


def test_the_trial_material_is_the_maps_at_its_points_and_between(mapped):
    *_, found, _, smap = mapped
    point = smap.points[1]
    at = sm.trial_material(found, smap, point.factor)
    assert (at.kn, at.bond, at.friction) == pytest.approx((point.kn, point.bond, point.friction))
    assert at.targets == sm.reduced_targets(found.targets, point.factor)
    assert sm.trial_material(found, smap, 1.0).bond == pytest.approx(found.bond)
    between = sm.trial_material(found, smap, 1.15)
    assert point.bond < between.bond < found.bond
    assert between.targets["cohesion"] == pytest.approx(found.targets["cohesion"] / 1.15)


def test_the_map_is_cached(mapped, monkeypatch):
    start, _, found, cache, smap = mapped
    assert len(list(cache.glob("map-*.json"))) == 1 and not list(cache.glob("*.partial"))

    def no_dem(*args, **kw):
        raise AssertionError("the cached map ran the DEM again")

    monkeypatch.setattr(sm, "calibrate", no_dem)
    monkeypatch.setattr(sm, "lab_specimens", no_dem)
    again = sm.strength_map(start, LAB, found, (1.3, 1.0), cache)
    assert (again.points, again.key) == (smap.points, smap.key)
    assert np.isnan(again.unreachable) and np.isnan(smap.unreachable)


def test_a_map_ends_at_the_first_factor_whose_material_does_not_stand_at_rest(
        mapped, monkeypatch, caplog):
    """A point whose specimens fail on their at-rest stress path (NotAtRest) ends the
    ladder as unreachable, logged; the points below it stay, the trials stop there."""
    start, _, found, cache, smap = mapped
    real = sm.map_point

    def weak_above(run, lab, calibration, factor, *args):
        if factor > 1.3:
            raise NotAtRest("biaxial consolidation: the bonded specimen does not stand")
        return real(run, lab, calibration, factor, *args)

    monkeypatch.setattr(sm, "map_point", weak_above)
    monkeypatch.setattr(sm, "lab_specimens", lambda *a: None)
    ladder = sm.strength_map(start, LAB, found, (1.0, 1.3, 1.6, 2.0), cache)
    assert ladder.unreachable == 1.6 and [p.factor for p in ladder.points] == [1.0, 1.3]
    assert ladder.points == smap.points
    assert "F = 1.6 unreachable" in caplog.text
    notes = _reduce_notes(ladder)
    assert "unreachable from F = 1.6 (its specimens did not come to rest" in notes
    assert "closest" not in notes  # no missed point to name: the last one was met
    with pytest.raises(ValueError, match="unreachable from F = 1.6"):
        ladder.scales(1.45)


def test_a_macro_reduction_runs_the_maps_micro_parameters(mapped, small_scene):
    from geoslope_dem.calibrated_slope import inputs_record
    from geoslope_dem.slope import build_slope

    start, _, found, cache, smap = mapped
    state = build_slope(small_scene, 3, cal.with_micro(start, found.kn, found.friction,
                                                       found.bond))
    summary = {"key": found.key, "target_c": found.targets["cohesion"],
               "target_phi": found.targets["friction_angle"],
               "target_E": found.targets["young"]}
    state.provenance.update(bond_rule="calibrated", calibration=summary,
                            calibration_inputs=inputs_record(start, LAB, cache,
                                                             1.2 * TRUTH["bond"]))
    params = ReductionParams(reduce="macro", map_factors=[1.0, 1.3], steps=3000,
                             surface_steps=0,
                             criterion="displacement")
    res = DemStrengthReduction(params).evaluate(small_scene, [], state, seed=0)
    assert "reduce macro" in res.notes
    np.testing.assert_allclose(res.arrays["scales"], [smap.scales(f)
                                                      for f in res.arrays["factor"]])
    assert res.arrays["factor"].max() <= 1.3 and list(res.arrays["map_factor"]) == [1.0, 1.3]
    micro = DemStrengthReduction(params.model_copy(update={"reduce": "micro"})).evaluate(
        small_scene, [], state, seed=0)
    assert "reduce micro" in micro.notes
    np.testing.assert_allclose(micro.arrays["scales"][:, 0], 1.0 / micro.arrays["factor"])
    np.testing.assert_allclose(res.arrays["micro"][:, 1],
                               found.friction * res.arrays["scales"][:, 1])


def test_micro_reduction_is_as_before(small_scene, bonded):
    """Bit-identical to the trials of the code of 24 Dec 2026, since the walls keep their
    friction (reference file written by it, same scene, seed and steps; the micro
    reduction of before the strength map and the criteria, with the walls' friction / F)."""
    ref = np.load(REFERENCE)
    red = Reduction(mode="strength", physics=ReductionParams().physics(bonded.provenance),
                    toe_level=float(small_scene.toe[1]), steps=3000)
    for f in (1.5, 3.0):
        t = trial(bonded, red, f)
        np.testing.assert_array_equal(t.displacement, ref[f"displacement_{f}"])
        np.testing.assert_array_equal(t.broken, ref[f"broken_{f}"])
        assert t.slid == bool(ref[f"slid_{f}"])


def test_criteria_on_a_stable_and_a_failing_trial(small_scene, bonded):
    red = Reduction(mode="strength", physics=ReductionParams().physics(bonded.provenance),
                    toe_level=float(small_scene.toe[1]), stop_when_slid=True)
    stable, failing = trial(bonded, red, 0.5), trial(bonded, red, 5.0)
    assert not stable.verdict["displacement"] and not stable.verdict["energy"]
    assert failing.verdict["displacement"] and failing.verdict["energy"]
    assert stable.series[-1, 2] < red.tolerance and stable.series[0, 0] == 0
    assert failing.series[-1, 0] == failing.steps and failing.series.shape[1] == 4


def test_the_energy_criterion_on_decay_creep_and_jump():
    t = np.arange(60.0)
    rise = np.r_[np.linspace(0, 1, 5), np.ones(55)]
    assert not energy_slid(rise * np.exp(-0.1 * t))  # damped to rest
    creep = np.r_[0.0, 1.0, 0.6, 0.4, 0.3 + 1e-4 * np.arange(56)]  # transient, then steady
    assert energy_slid(creep) and not energy_slid(np.r_[creep[:4], 0.3 * np.exp(-0.1 * t[4:])])
    assert energy_slid(np.exp(0.05 * t))  # accelerating
    series = np.stack([t * 200, 0.2 * t / 60, np.full(60, 1e-5), np.exp(-0.1 * t)], axis=1)
    assert verdicts(series, 0.1, 1e-4) == {"displacement": True, "ratio": False,
                                           "energy": False, "displacement-or-ratio": True}
    f = np.array([1.4, 1.0, 1.2, 1.3, 1.1])
    assert energy_jump(f, np.where(f > 1.25, 1e2, 1e-3) * (1 + f)) == pytest.approx(1.25)


@pytest.mark.parametrize("bad, key", [({"reduce": "macroo"}, "reduce"),
                                      ({"criterion": "kinetic"}, "criterion"),
                                      ({"map_factors": [1.2, 1.5]}, "map_factors"),
                                      ({"map_factors": [0.0, 1.0]}, "map_factors"),
                                      ({"reduction": "macro"}, "reduction")])
def test_bad_keys_are_refused_by_name(bad, key):
    with pytest.raises(ValidationError, match=key):
        ReductionParams(**bad)


def test_macro_needs_a_calibrated_packing_and_a_strength_reduction(small_scene, bonded):
    with pytest.raises(ValueError, match="needs a calibrated packing"):
        DemStrengthReduction(ReductionParams(reduce="macro")).evaluate(small_scene, [], bonded,
                                                                      0)
    with pytest.raises(ValueError, match="dem-strength-reduction only"):
        DemGravityIncrease(ReductionParams(reduce="macro")).evaluate(small_scene, [], bonded, 0)
    layered = dataclasses.replace(bonded, provenance={
        **bonded.provenance, "bond_rule": "calibrated", "calibration_inputs": {},
        "calibration": {"layers": ["a", "b"]}})
    with pytest.raises(ValueError, match="one calibrated material"):
        DemStrengthReduction(ReductionParams(reduce="macro")).evaluate(small_scene, [],
                                                                      layered, 0)
    assert "reduce micro" in DemStrengthReduction(ReductionParams(steps=200, reduce="auto")
                                                  ).evaluate(small_scene, [], layered, 0
                                                             ).notes  # micro: cannot map


def test_a_map_ends_where_its_targets_become_unreachable():
    def point(f, met):
        return sm.MapPoint(f, 1e8, 1e4 / f, 0.3 / f**1.5, 0.0, 2e4 / f, 15.0, 2e7, met, 3)

    smap = sm.StrengthMap((point(1.0, True), point(1.5, True), point(2.0, False)), 2.0, "k",
                          0.0)
    assert smap.span == (1.0, 1.5)
    bond, mu, kn = smap.scales(1.2)
    assert (bond, mu, kn) == pytest.approx((1 / 1.2, 1.2**-1.5, 1.0))
    with pytest.raises(ValueError, match="unreachable from F = 2"):
        smap.scales(1.75)
    assert sm.StrengthMap.from_json(smap.to_json()).points == smap.points
