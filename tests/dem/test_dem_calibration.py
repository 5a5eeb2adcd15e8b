"""Calibration micro -> macro on a small specimen: reaches its targets, is cached, is written."""

import json

import numpy as np
import pytest
from geoslope_dem.lab import calibration as cal
from geoslope_dem.lab.biaxial import biaxial, specimens
from geoslope_dem.lab.calibration_figure import calibration_figure
from geoslope_dem.params import CalibrationParams, DemParams

import geoslope

LAB = cal.LabSettings(pressures=(15e3, 30e3, 45e3), width=1.5, height=3.0, seed=5,
                      inertial_number=2e-4, max_strain=0.03, max_iterations=8)
TRUTH = {"kn": 2.6e7, "friction": 0.3, "bond": 8000.0}


@pytest.fixture(scope="module")
def calibrated(tmp_path_factory):
    """Targets measured on the calibration's own specimen (consolidated with its starting
    micro parameters) at known micro parameters, so they are reachable; the calibration
    starts 8 % away in kn and μp and 20 % away in the bond strength, on a fixed specimen."""
    run = DemParams().run()
    start = cal.with_micro(run, TRUTH["kn"] / 1.08, TRUTH["friction"] / 1.08, 0.0)
    spec = specimens(start, list(LAB.pressures), LAB.width, LAB.height, LAB.seed)
    truth = biaxial(cal.with_micro(run, TRUTH["kn"], TRUTH["friction"], TRUTH["bond"]),
                    TRUTH["bond"], TRUTH["bond"], list(LAB.pressures), LAB.width, LAB.height,
                    LAB.seed, consolidated=spec, inertial_number=LAB.inertial_number,
                    max_strain=LAB.max_strain)
    targets = {"cohesion": truth.peak.cohesion, "friction_angle": truth.peak.friction_angle,
               "young": truth.young}
    cache = tmp_path_factory.mktemp("calibration")
    return start, targets, cache, cal.calibrate(start, targets, LAB, cache,
                                                start_bond=1.2 * TRUTH["bond"])


def test_calibration_reaches_its_targets(calibrated):
    _, targets, _, res = calibrated
    assert res.cohesion == pytest.approx(targets["cohesion"], rel=0.05)
    assert res.friction_angle == pytest.approx(targets["friction_angle"], rel=0.05)
    assert res.young == pytest.approx(targets["young"], rel=0.05)
    assert res.ks / res.kn == pytest.approx(0.2)
    last = res.history[-1]
    assert (last["kn"], last["friction"], last["bond"]) == (res.kn, res.friction, res.bond)


def test_second_call_reads_the_cache(calibrated, monkeypatch):
    run, targets, cache, res = calibrated
    files = list(cache.glob("*.json"))
    assert [f.stem for f in files] == [res.key]
    assert json.loads(files[0].read_text())["kn"] == res.kn
    assert not list(cache.glob("*.partial"))

    def no_dem(*args, **kw):
        raise AssertionError("the cached calibration ran the DEM again")

    monkeypatch.setattr(cal, "biaxial", no_dem)
    again = cal.calibrate(run, targets, LAB, cache, start_bond=1.2 * TRUTH["bond"])
    assert (again.kn, again.friction, again.bond, again.cohesion) == \
        (res.kn, res.friction, res.bond, res.cohesion)
    # other targets are another calibration
    assert cal.cache_key(run, LAB, {**targets, "young": 2 * targets["young"]}) != res.key


def test_calibration_group_round_trips_and_plots(calibrated, tmp_path):
    _, _, _, res = calibrated
    group = cal.extra_group(res, LAB)
    state = geoslope.ParticleState(xy=np.zeros((1, 2)), radius=np.ones(1), mass=np.ones(1),
                                   extras={"calibration": group})
    state.save(tmp_path / "s.h5")
    back = geoslope.ParticleState.load(tmp_path / "s.h5").extras["calibration"]
    for name in ("c", "phi", "E", "nu", "target_c", "target_phi", "target_E", "kn", "ks",
                 "friction", "nbs", "sbs"):
        assert back.attrs[name] == pytest.approx(group.attrs[name]), name
    np.testing.assert_array_equal(back.arrays["sigma1_0"], res.curves["sigma1_0"])
    assert back.units["sigma1_0"] == "Pa"
    assert calibration_figure(back, tmp_path, dpi=50).is_file()
    with pytest.raises(ValueError, match="reserved"):
        geoslope.ParticleState(xy=np.zeros((1, 2)), radius=np.ones(1), mass=np.ones(1),
                               extras={"contacts": group})


def test_unreachable_targets_fail_by_name(tmp_path):
    lab = cal.LabSettings(pressures=(20e3, 40e3), width=1.0, height=1.0, max_strain=0.01,
                          inertial_number=1e-3, max_iterations=1)
    with pytest.raises(ValueError, match="max_iterations = 1"):
        cal.calibrate(DemParams().run(), {"cohesion": 1e9, "friction_angle": 80.0,
                                          "young": 1e12}, lab, tmp_path)
    with pytest.raises(ValueError, match="young"):
        cal.calibrate(DemParams().run(), {"cohesion": 1.0, "friction_angle": 1.0}, lab,
                      tmp_path)


def test_a_missed_calibration_gives_its_closest_iterate_only_when_asked(tmp_path, caplog):
    import dataclasses

    lab = cal.LabSettings(pressures=(20e3, 40e3), width=1.0, height=1.0, max_strain=0.01,
                          inertial_number=1e-3, max_iterations=2, on_miss="closest")
    targets = {"cohesion": 1e9, "friction_angle": 80.0, "young": 1e12}
    run = DemParams().run()
    res = cal.calibrate(run, targets, lab, tmp_path)
    assert not res.met and len(res.history) == 2
    scores = [max(abs(h["young"] / 1e12 - 1), abs(h["cohesion"] / 1e9 - 1)) / 0.05
              for h in res.history]
    # the closest iterate is the one returned
    k = int(np.argmin([max(sc, abs(h["friction_angle"] - 80.0) / 4.0)
                       for sc, h in zip(scores, res.history, strict=True)]))
    assert (res.kn, res.bond) == pytest.approx((res.history[k]["kn"], res.history[k]["bond"]))
    assert "missed its targets" in caplog.text
    caplog.clear()  # read back from the cache, the miss is warned about again
    assert cal.calibrate(run, targets, lab, tmp_path).kn == res.kn
    assert "cached calibration" in caplog.text and "missed its targets" in caplog.text
    # the cached miss is refused where a miss must fail
    with pytest.raises(ValueError, match="missed its targets"):
        cal.calibrate(run, targets, dataclasses.replace(lab, on_miss="fail"), tmp_path)


def test_params_refuse_a_bond_rule_with_calibrate():
    with pytest.raises(ValueError, match="bond_factor"):
        DemParams(calibrate=True, bond_factor=3.0)
    with pytest.raises(ValueError, match="pressures"):
        CalibrationParams(pressures=[1.0, -1.0, 2.0])
    assert DemParams(calibrate=True).calibration.pressures == [0.25, 0.5, 1.0, 1.5]


def test_rolling_friction_follows_particle_friction():
    """μ_r / μp is kept as given when the calibration changes μp, and left alone at μp = 0."""
    run = DemParams(friction=0.3, rolling_friction=0.15).run()
    p = cal.with_micro(run, 4e7, 0.45, 1000.0).physics
    assert (p.friction, p.rolling_friction) == pytest.approx((0.45, 0.225))
    p0 = cal.with_micro(DemParams(friction=0.0, rolling_friction=0.1).run(), 4e7, 0.2,
                        1000.0).physics
    assert p0.rolling_friction == pytest.approx(0.1)
