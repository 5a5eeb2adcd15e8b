"""Layers in the numba-dem packing (docs/method.md §1, "Layers"): bonds and friction per
layer, the weaker layer's between two layers, per-layer calibration, restarts."""

import dataclasses
import logging

import numpy as np
import pytest
from geoslope_dem import calibrated_slope
from geoslope_dem.engine.model import DemModel, Physics
from geoslope_dem.lab import calibration as cal
from geoslope_dem.params import DemParams, ReductionParams
from geoslope_dem.plugin import DemStrengthReduction, NumbaDem
from geoslope_dem.slope import LayerMicro, build_slope, layer_thickness, thin_layers

import geoslope
from geoslope.study.config import SceneConfig

SMALL = {"height": 1.5, "angle": 60.0, "toe": (1.0, 0.8), "width": 5.0, "base": 0.0}
"""The slope of the `small_scene` fixture (conftest)."""
R = 0.075
SEAM = {"cohesion": 6e3, "friction_angle": 8.0, "unit_weight": 17e3}
BELOW = {"cohesion": 30e3, "friction_angle": 20.0}


def seam_scene(seam=SEAM, below=BELOW, thickness=0.5) -> geoslope.Scene:
    """The conftest slope (H 1.5 m, crest y 2.3 m) with a flat seam 0.9 m below the crest."""
    return SceneConfig(**SMALL, weak_layer={"thickness": thickness, "depth": 0.9,
                                            "material": seam, "below": below}).build()


SOURCE = DemParams(rolling_friction=0.05,
                   layers={"seam": {"friction": 0.04, "rolling_friction": 0.01,
                                    "bond_factor": 2.0},
                           "below": {"friction": 0.2}})


@pytest.fixture(scope="module")
def layered():
    scene = seam_scene()
    return scene, NumbaDem(SOURCE).load(scene, seed=10007)


def pair_layers(state):
    layer = state.extras["layers"].arrays["index"]
    return layer, layer[state.i], layer[state.j]


def test_the_packing_has_every_layer_and_records_it(layered):
    scene, state = layered
    layer, li, lj = pair_layers(state)
    assert "collapsed" not in state.provenance
    assert set(np.unique(layer)) == {0, 1, 2}, "particles in the soil, the seam and below"
    assert [d["name"] for d in state.provenance["layers"]] == ["soil", "seam", "below"]
    assert sum(d["particles"] for d in state.provenance["layers"]) == state.n_particles
    assert np.any(li != lj), "contacts across the layer boundaries"
    # each particle's layer is where its centre was when it was bonded: within the relief
    moved = layer != scene.layer_index(state.xy)
    assert moved.mean() < 0.05


def test_every_bond_has_its_layers_strength_and_cross_layer_bonds_the_weaker(layered):
    scene, state = layered
    _, li, lj = pair_layers(state)
    ell = state.provenance["length_per_contact_m"]
    factor = np.array([1.0, 2.0, 1.0])  # the source's, the seam's own, the source's
    c = np.array([lay.material.cohesion for lay in scene.layers])
    rule = c * state.thickness * ell * factor  # the factor rule per layer (N)
    table = state.extras["layers"].arrays
    np.testing.assert_allclose(table["nbs"], rule, rtol=1e-12)
    np.testing.assert_allclose(table["sbs"], rule, rtol=1e-12)
    b = state.bonded
    want = np.minimum(rule[li], rule[lj])
    np.testing.assert_allclose(state.nbs[b], want[b], rtol=1e-12)
    np.testing.assert_allclose(state.sbs[b], want[b], rtol=1e-12)
    cross = b & (li != lj)
    assert cross.sum() > 10
    # the seam (12 kN·ℓ) is weaker than the soil (20) and the soil below (30)
    assert np.all(state.nbs[cross] == np.minimum(rule[li], rule[lj])[cross])
    assert np.all(state.nbs[cross & ((li == 1) | (lj == 1))] == rule[1])
    assert len(np.unique(state.nbs[b])) == 3


def test_every_particle_has_its_layers_friction(layered):
    _, state = layered
    layer, _, _ = pair_layers(state)
    own = state.extras["particle_friction"].arrays
    np.testing.assert_array_equal(own["friction"], np.array([0.1, 0.04, 0.2])[layer])
    np.testing.assert_array_equal(own["rolling_friction"], np.array([0.05, 0.01, 0.05])[layer])
    np.testing.assert_array_equal(state.extras["layers"].arrays["friction"], [0.1, 0.04, 0.2])


def test_a_contact_slides_and_rolls_at_the_smaller_friction_of_its_two_disks():
    # disk 0 held, disk 1 pressed onto it and dragged along the tangent: |fs| reaches
    # min(μ_a, μ_b) fn; spun: |mr| reaches min(μr_a, μr_b) R̄ fn
    for mu, mur in (((0.3, 0.12), (0.2, 0.05)), ((0.12, 0.3), (0.05, 0.2))):
        m = DemModel(np.array([[0.0, 0.0], [2 * R - 2e-4, 0.0]]), np.array([R, R]),
                     Physics(), np.zeros((0, 2, 2)), [], gravity=(0.0, 0.0))
        m.set_particle_friction(np.array(mu), np.array(mur))
        m.free[0] = False
        ratios, moments = [], []
        for _ in range(300):
            m.v[1] = (0.0, 0.01)
            m.w[1] = 2.0
            m.cycle(1)
            ratios.append(abs(m.fs[0]) / m.fn[0])
            moments.append(abs(m.mr[0]) / (0.5 * R * m.fn[0]))
        assert max(ratios) <= 0.12 * (1 + 1e-12)
        assert ratios[-1] == pytest.approx(0.12, rel=1e-9)
        assert moments[-1] == pytest.approx(0.05, rel=1e-9)


def test_a_restart_from_the_state_file_keeps_each_particles_friction_and_divides_it(
        layered, tmp_path):
    _, saved = layered
    saved.save(tmp_path / "state.h5")
    state = geoslope.ParticleState.load(tmp_path / "state.h5")
    for group in ("layers", "particle_friction"):
        for name, arr in saved.extras[group].arrays.items():
            np.testing.assert_array_equal(state.extras[group].arrays[name], arr)
    model = DemModel.from_state(state, Physics())
    np.testing.assert_array_equal(model.mu, state.extras["particle_friction"].arrays["friction"])
    model.reduce_strength(2.0)
    np.testing.assert_array_equal(
        model.mur, state.extras["particle_friction"].arrays["rolling_friction"] / 2.0)
    scene = seam_scene()
    with pytest.raises(ValueError, match="leave friction out"):
        DemStrengthReduction(ReductionParams(friction=0.3)).evaluate(scene, [], state, 0)


def test_a_cohesionless_seam_has_no_bonds_and_keeps_its_particles():
    scene = seam_scene(seam={"cohesion": 0.0, "friction_angle": 10.0})
    state = NumbaDem(DemParams(layers={"seam": {"friction": 0.05}})).load(scene, seed=3)
    layer, li, lj = pair_layers(state)
    seam = (li == 1) | (lj == 1)
    assert not state.bonded[seam].any()
    assert state.bonded[~seam].any()
    assert np.sum(layer == 1) > 50, "the seam's unbonded particles are not removed as loose"
    assert state.extras["layers"].arrays["nbs"][1] == 0.0


def test_one_material_in_two_layers_is_the_homogeneous_packing_bit_for_bit(small_scene,
                                                                             bonded):
    # the per-layer path with equal layers reduces to one set of micro parameters
    split = dataclasses.replace(small_scene, layers=[
        *small_scene.layers, geoslope.Layer(small_scene.material, np.array([[0.0, 1.4],
                                                                             [5.0, 1.4]]),
                                            "lower")])
    state = NumbaDem(DemParams()).load(split, seed=10007)
    assert "particle_friction" not in bonded.extras and "layers" not in bonded.extras
    for name in ("xy", "radius", "mass", "velocity", "i", "j", "fn", "fs", "bonded", "nbs",
                 "sbs"):
        np.testing.assert_array_equal(getattr(state, name), getattr(bonded, name),
                                      err_msg=name)
    assert set(np.unique(state.extras["layers"].arrays["index"])) == {0, 1}


def test_thin_layers_are_warned_about(caplog):
    thin = seam_scene(thickness=0.3)
    np.testing.assert_allclose(layer_thickness(thin)[1], 0.3, rtol=1e-9)
    with caplog.at_level(logging.WARNING, logger="geoslope"):
        warned = thin_layers(thin, 0.05, 0.1)
    assert len(warned) == 1 and "'seam'" in warned[0] and "2.0 mean particle" in warned[0]
    assert "'seam'" in caplog.text
    assert thin_layers(seam_scene(thickness=0.5), 0.05, 0.1) == []


def test_layer_names_and_clashes_are_refused_before_any_work(small_scene):
    with pytest.raises(ValueError, match=r"layers\.sam: no such layer.*soil"):
        NumbaDem(DemParams(layers={"sam": {"friction": 0.1}})).load(small_scene, seed=1)
    with pytest.raises(ValueError, match=r"layers\.seam\.bond_factor: calibrate: true"):
        DemParams(calibrate=True, layers={"seam": {"bond_factor": 2.0}})
    with pytest.raises(ValueError, match=r"calibrate: true finds the bond strengths.*bond_rule"):
        DemParams(calibrate=True, bond_rule="cohesion", layers={"seam": {"friction": 0.1}})
    # a calibrated layer (c > 0) takes nothing from `layers`: refused before the calibration
    calibrated = NumbaDem(DemParams(calibrate=True, layers={
        "seam": {"friction": 0.03}, "below": {"rolling_friction": 0.1}}))
    with pytest.raises(ValueError, match=r"layers\.below\.rolling_friction: calibrate: true "
                       r"calibrates layer 'below' \(c = 30000 Pa > 0\)"):
        calibrated.load(seam_scene(seam={"cohesion": 0.0, "friction_angle": 10.0}), seed=1)
    with pytest.raises(ValueError, match="bond_factor needs bond_rule 'cohesion'"):
        DemParams(bond_rule="none", layers={"seam": {"bond_factor": 2.0}})


def stand_in_calibration(monkeypatch) -> list[dict]:
    """Replace `calibrate` by a stand-in whose micro parameters tell the materials apart
    (μp 0.1 + c / 1e6, S 0.02 c, μ_r 0); returns the list of the targets it was called with."""
    calls = []

    def fake(run, targets, lab, cache_dir=None, start_bond=None):
        assert run.layers == (), "the specimen is one material"
        calls.append(targets)
        c = targets["cohesion"]
        return cal.Calibration(
            kn=run.physics.kn, ks=run.physics.ks, friction=0.1 + c / 1e6,
            rolling_friction=0.0, bond=0.02 * c, cohesion=c,
            friction_angle=targets["friction_angle"], young=targets["young"], poisson=0.2,
            residual_cohesion=0.0, residual_friction_angle=targets["friction_angle"],
            confining=list(lab.pressures), n_particles=1, targets=dict(targets), history=[],
            curves={}, seconds=0.0, key=f"k{c:g}",
            consolidated_friction=run.physics.friction,
            consolidated_rolling_friction=run.physics.rolling_friction)

    monkeypatch.setattr(calibrated_slope, "calibrate", fake)
    return calls


def test_calibrate_calibrates_each_distinct_layer_material_once(monkeypatch, tmp_path):
    # three layers, two materials with c > 0 (the soil twice), one with c = 0: two
    # calibrations
    scene = seam_scene(seam={"cohesion": 0.0, "friction_angle": 10.0}, below=None)
    calls = stand_in_calibration(monkeypatch)
    params = DemParams(calibrate=True, friction=0.3, calibration={"cache_dir": str(tmp_path)})
    state = NumbaDem(params).load(scene, seed=10007)
    assert [t["cohesion"] for t in calls] == [20e3]
    layer, li, lj = pair_layers(state)
    table = state.extras["layers"].arrays
    np.testing.assert_allclose(table["nbs"], [400.0, 0.0, 400.0])
    np.testing.assert_allclose(table["friction"], [0.12, 0.3, 0.12])
    assert not state.bonded[(li == 1) | (lj == 1)].any()
    np.testing.assert_allclose(state.nbs[state.bonded], 400.0)
    g = state.extras["calibration"].attrs
    assert g["layers"] == ["soil", "seam", "below"]
    assert g["layer_calibrated"] == [True, False, True]
    assert g["layer_nbs"] == [400.0, 0.0, 400.0] and g["layer_key"] == ["k20000", "", "k20000"]
    assert state.provenance["bond_rule"] == "calibrated"

    calls.clear()
    scene = seam_scene(seam={"cohesion": 5e3, "friction_angle": 10.0})
    state = NumbaDem(params).load(scene, seed=10007)
    assert sorted(t["cohesion"] for t in calls) == [5e3, 20e3, 30e3]
    _, li, lj = pair_layers(state)
    rule = np.array([400.0, 100.0, 600.0])
    b = state.bonded
    np.testing.assert_allclose(state.nbs[b], np.minimum(rule[li], rule[lj])[b])
    np.testing.assert_allclose(state.extras["particle_friction"].arrays["friction"],
                               (0.1 + np.array([20e3, 5e3, 30e3]) / 1e6)[layer_of(state)])


def test_calibrate_gives_a_cohesionless_layer_its_own_friction_from_layers(monkeypatch,
                                                                          tmp_path):
    # the c = 0 seam's friction and rolling friction given in `layers` reach its particles
    # (not the source's 0.3, 0.2); the calibrated layers keep the calibration's
    scene = seam_scene(seam={"cohesion": 0.0, "friction_angle": 10.0}, below=None)
    calls = stand_in_calibration(monkeypatch)
    own = DemParams(calibrate=True, friction=0.3, rolling_friction=0.2,
                    calibration={"cache_dir": str(tmp_path)},
                    layers={"seam": {"friction": 0.035, "rolling_friction": 0.01}})
    state = NumbaDem(own).load(scene, seed=10007)
    assert [t["cohesion"] for t in calls] == [20e3]
    layer = layer_of(state)
    assert np.sum(layer == 1) > 50
    particle = state.extras["particle_friction"].arrays
    np.testing.assert_allclose(particle["friction"], np.array([0.12, 0.035, 0.12])[layer],
                               rtol=1e-12)
    np.testing.assert_array_equal(particle["rolling_friction"],
                                  np.array([0.0, 0.01, 0.0])[layer])
    g = state.extras["calibration"].attrs
    assert g["layer_friction"] == pytest.approx([0.12, 0.035, 0.12], rel=1e-12)
    assert g["layer_rolling_friction"] == [0.0, 0.01, 0.0]
    _, li, lj = pair_layers(state)
    assert not state.bonded[(li == 1) | (lj == 1)].any()


def layer_of(state):
    return state.extras["layers"].arrays["index"]


def test_layer_micro_parameters_reach_the_slope_run():
    run = SOURCE.run(seam_scene())
    assert run.layers == (LayerMicro(), LayerMicro(bond_factor=2.0, friction=0.04,
                                                   rolling_friction=0.01),
                          LayerMicro(friction=0.2))
    assert SOURCE.run().layers == ()
    with pytest.raises(ValueError, match="3 layers"):
        build_slope(seam_scene(), 1, dataclasses.replace(run, layers=run.layers[:2]))
