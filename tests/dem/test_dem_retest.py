"""Re-test of calibrated micro parameters on fresh specimens (geoslope_dem.lab.retest)."""

import pytest
from geoslope_dem.lab import calibration as cal
from geoslope_dem.lab.biaxial import biaxial
from geoslope_dem.lab.retest import RetestSettings, retest
from geoslope_dem.params import DemParams

LAB = cal.LabSettings(pressures=(15e3, 30e3, 45e3), width=1.5, height=3.0, seed=5,
                      inertial_number=2e-4, max_strain=0.03, max_iterations=4)
MICRO = {"kn": 2.6e7, "friction": 0.3, "bond": 8000.0}
LEVEL = 30e3
"""γH/2 of the re-test (Pa): LAB's pressures are 0.5, 1 and 1.5 × it."""


@pytest.fixture(scope="module")
def calibrated_and_retested(tmp_path_factory):
    """A tiny calibration started at MICRO, whose specimen is then consolidated with the
    micro parameters it ends at when the targets are those of MICRO's own specimen; and
    its re-test on three seeds, the calibration's among them, at the calibration's σ3."""
    start = cal.with_micro(DemParams().run(), MICRO["kn"], MICRO["friction"], 0.0)
    own = biaxial(cal.with_micro(start, MICRO["kn"], MICRO["friction"], MICRO["bond"]),
                  MICRO["bond"], MICRO["bond"], list(LAB.pressures), LAB.width, LAB.height,
                  LAB.seed, inertial_number=LAB.inertial_number, max_strain=LAB.max_strain)
    targets = {"cohesion": own.peak.cohesion, "friction_angle": own.peak.friction_angle,
               "young": own.young}
    found = cal.calibrate(start, targets, LAB, tmp_path_factory.mktemp("calibration"),
                          start_bond=MICRO["bond"])
    settings = RetestSettings(width=LAB.width, height=LAB.height, pressures=(0.5, 1.0, 1.5),
                              seeds=(LAB.seed, 6, 7), inertial_number=LAB.inertial_number,
                              max_strain=LAB.max_strain, tolerance=LAB.tolerance)
    # the calibration ends at its start up to rounding (exp(log x)); the re-test takes the
    # start's own kn, μp, so that its specimen of seed 5 is consolidated as the calibration's
    # was: a 1e-15 change of kn at consolidation moved this 100-disk specimen's c by 40 %
    # (13.6 -> 8.0 kPa; the DEM is chaotic, docs/calibration.md)
    return found, retest(start, start.physics.kn, start.physics.friction, MICRO["bond"],
                         targets, settings, LEVEL)


def test_retest_of_the_calibration_seed_reproduces_the_calibration(calibrated_and_retested):
    found, res = calibrated_and_retested
    assert [s.seed for s in res.seeds] == [LAB.seed, 6, 7]
    assert (found.kn, found.friction, found.bond) == pytest.approx(
        (MICRO["kn"], MICRO["friction"], MICRO["bond"]), rel=1e-9)
    mine = res.seeds[0]
    assert mine.cohesion == pytest.approx(found.cohesion, rel=LAB.tolerance)
    assert mine.friction_angle == pytest.approx(found.friction_angle, rel=LAB.tolerance)
    assert mine.young == pytest.approx(found.young, rel=LAB.tolerance)
    assert mine.n_particles == found.n_particles


def test_retest_reports_every_seed_and_judges_mean_and_scatter(calibrated_and_retested):
    _, res = calibrated_and_retested
    for s in res.seeds:
        assert s.cohesion > 0 and 0 < s.friction_angle < 90 and s.young > 0
        assert len(s.confining) == 3 and all(p > 0 for p in s.confining)
    assert len({s.young for s in res.seeds}) == 3  # fresh specimens, not one copied
    for name in ("cohesion", "friction_angle", "young"):
        v = res.values(name)
        assert res.mean(name) == pytest.approx(v.mean())
        assert v.min() <= res.mean(name) <= v.max()
    # the verdict follows its definition on the measured numbers
    expected = any(abs(res.mean(n) - res.targets[n]) > res.allowed(n) or res.sd(n) >
                   res.allowed(n) for n in ("cohesion", "friction_angle", "young"))
    assert res.holds is not expected
    # targets moved to the measured means: only the scatter can miss
    centred = type(res)(res.seeds, {n: res.mean(n) for n in res.targets}, res.settings,
                        res.level)
    assert all("scatter" in m for m in centred.misses())
    # targets twice the measured cohesion: a miss of the mean, named
    doubled = type(res)(res.seeds, {**res.targets, "cohesion": 2 * res.mean("cohesion")},
                        res.settings, res.level)
    assert any(m.startswith("cohesion mean") for m in doubled.misses())


def test_retest_refuses_bad_input_by_name():
    with pytest.raises(ValueError, match="seeds"):
        RetestSettings(width=1.0, height=1.0, seeds=(1, 2))
    with pytest.raises(ValueError, match="pressures"):
        RetestSettings(width=1.0, height=1.0, pressures=(0.5, -1.0))
    settings = RetestSettings(width=1.0, height=1.0)
    with pytest.raises(ValueError, match="young"):
        retest(DemParams().run(), 2e7, 0.1, 1e3, {"cohesion": 1e3, "friction_angle": 10},
               settings, 1e4)
