"""Macro strength reduction of an unbonded packing of given micro parameters: its friction
map φ(s), and the tilt test's gravity; the criteria's brackets on the same trials."""

import numpy as np
import pytest
from geoslope_dem.lab import friction_map as fm
from geoslope_dem.lab import strength_map as sm
from geoslope_dem.params import DemParams, ReductionParams
from geoslope_dem.reference.criteria import bracket
from geoslope_dem.reference.reduction import tilted
from pydantic import ValidationError


@pytest.mark.parametrize("beta,factor,side", [(25.0, 1.0, -1.0), (25.0, 1.6, -1.0),
                                              (60.0, 1.2, 1.0)])
def test_the_tilt_keeps_gravity_and_steepens_the_face(beta, factor, side):
    g = tilted(np.array([0.0, -9.81]), beta, side, factor)
    assert np.hypot(*g) == pytest.approx(9.81)
    delta = np.degrees(np.arctan2(abs(g[0]), -g[1]))
    assert np.tan(np.radians(beta + delta)) == pytest.approx(factor * np.tan(np.radians(beta)))
    assert g[0] == 0.0 if factor == 1.0 else np.sign(g[0]) == side
    with pytest.raises(ValueError, match="face angle"):
        tilted(np.array([0.0, -9.81]), 90.0, side, factor)


def test_a_criterions_bracket_on_trials_another_chose():
    f = [1.0, 1.25, 1.5, 1.375, 1.4375]
    assert bracket(f, [False, False, True, False, True]) == (1.375, 1.4375)
    assert bracket(f, [False, True, True, True, True]) == (1.0, 1.25)
    lo, hi = bracket(f, [False] * 5)
    assert lo == 1.5 and np.isnan(hi)
    lo, hi = bracket([1.0, 2.0], [True, True])
    assert np.isnan(lo) and hi == 1.0


def test_a_map_without_bonds_scales_friction_only():
    def point(f, mu):
        return sm.MapPoint(f, 2e7, 0.0, mu, mu, 0.0, 30.0 / f, 2e7, True, 3)

    smap = sm.StrengthMap((point(1.0, 0.5), point(2.0, 0.1)), float("nan"), "k", 0.0)
    bond, mu, kn = smap.scales(np.sqrt(2.0))
    assert bond == 1.0 and kn == pytest.approx(1.0) and mu == pytest.approx(np.sqrt(0.2))


@pytest.mark.parametrize("bad", [{"friction_scales": [0.5, 0.2]},
                                 {"friction_scales": [1.0, 0.0]},
                                 {"map_confinement": [0.0, 1.0]},
                                 {"map_seeds": [1, 1]}, {"map_seeds": []}])
def test_bad_map_keys_are_refused_by_name(bad):
    with pytest.raises(ValidationError, match=next(iter(bad))):
        ReductionParams(**bad)


def test_the_friction_map_is_the_mean_of_its_specimens_and_is_cached(tmp_path, monkeypatch):
    monkeypatch.setattr(fm, "SPECIMEN_WIDTH", 8.0)
    run = DemParams(friction=0.5, rolling_friction=0.5, bond_rule="none").run()
    args = (run, (20e3, 40e3), (1.0, 0.2))
    smap = fm.friction_map(*args, seeds=(3, 4), cache_dir=tmp_path)
    angles = fm.specimen_angles(*args, seeds=(3, 4), cache_dir=tmp_path)
    one, weak = smap.points
    assert (one.factor, one.friction, one.rolling_friction) == (1.0, 0.5, 0.5)
    assert weak.friction == pytest.approx(0.1) and weak.rolling_friction == pytest.approx(0.1)
    # the map is the specimens' mean, not one specimen's; each specimen weakens too
    assert len(angles[1.0]) == len(angles[0.2]) == 2 and angles[1.0][0] != angles[1.0][1]
    assert one.friction_angle == pytest.approx(np.mean(angles[1.0]))
    assert weak.friction_angle == pytest.approx(np.mean(angles[0.2]))
    assert all(w < s for w, s in zip(angles[0.2], angles[1.0], strict=True)) and weak.met
    assert weak.factor == pytest.approx(np.tan(np.radians(one.friction_angle))
                                        / np.tan(np.radians(weak.friction_angle)))
    assert smap.scales(weak.factor) == pytest.approx((1.0, 0.2, 1.0))
    # one seed of the two is that specimen alone
    alone = fm.friction_map(*args, seeds=(4,), cache_dir=tmp_path)
    assert alone.points[0].friction_angle == pytest.approx(angles[1.0][1])
    assert alone.key != smap.key

    def no_dem(*a, **k):
        raise AssertionError("the cached map ran the DEM")

    monkeypatch.setattr(fm, "biaxial", no_dem)
    monkeypatch.setattr(fm, "specimens", no_dem)
    again = fm.friction_map(*args, seeds=(4, 3), cache_dir=tmp_path)
    assert (again.points, again.key) == (smap.points, smap.key)
    with pytest.raises(ValueError, match="friction_scales"):
        fm.friction_map(run, (20e3, 40e3), (0.5, 0.2), cache_dir=tmp_path)
    with pytest.raises(ValueError, match="map_seeds"):
        fm.friction_map(*args, seeds=(3, 3), cache_dir=tmp_path)


def test_a_trial_lasts_a_number_of_transit_times_not_of_steps(small_scene, bonded):
    from geoslope_dem.reference.reduction import trial_steps

    params = ReductionParams()
    ph = params.physics({"kn": 2e7, "ks": 0.4e7})
    dt = ph.dt_safety * np.sqrt(124.5 / 2e7)
    n = trial_steps(124.5, ph, 4.0, 9.81, 24.0)
    assert n % 200 == 0 and 0 <= n - 24.0 * np.sqrt(4.0 / 9.81) / dt < 200
    # radii × 2/3 (H / r̄ 20 -> 30): masses × 4/9, dt × 2/3, 1.5 × the steps, same time
    finer = trial_steps(124.5 * 4 / 9, ph, 4.0, 9.81, 24.0)
    assert finer * dt * 2 / 3 == pytest.approx(n * dt, rel=0.02)
    assert trial_steps(124.5, ph, 16.0, 9.81, 24.0) == pytest.approx(2 * n, rel=0.02)
    timed = ReductionParams(transit_times=24.0)
    red = timed.reduction("strength", bonded, small_scene)
    assert red.steps == trial_steps(float(bonded.mass.min()), params.physics(
        bonded.provenance), small_scene.height, 9.81, 24.0) != 3000
    assert ReductionParams(steps=3000).reduction("strength", bonded, small_scene).steps == 3000
    default = ReductionParams().reduction("strength", bonded, small_scene).steps
    assert default == trial_steps(float(bonded.mass.min()), params.physics(bonded.provenance),
                                  small_scene.height, 9.81, ReductionParams().transit_times)
    with pytest.raises(ValidationError, match="transit_times"):
        ReductionParams(transit_times=0)
    with pytest.raises(ValidationError, match="steps .* or transit_times, not both"):
        ReductionParams(steps=3000, transit_times=24.0)
