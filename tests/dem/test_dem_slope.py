"""Packings and slopes built by numba-dem: boxes, bonded and unbonded slopes, seeds, plugins."""

from pathlib import Path

import numpy as np
import pytest
from geoslope_dem.engine.model import DemModel, Physics
from geoslope_dem.engine.packing import expand, polygon_walls, random_disks
from geoslope_dem.lab.oedometer import Moduli, relief_scale
from geoslope_dem.params import DemParams
from geoslope_dem.plugin import NumbaDem

from geoslope.roles.registry import get_registry
from geoslope.study.config import load_study


def test_settled_box_base_reaction_equals_weight():
    poly = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.5], [0.0, 1.5]])
    xy, r = random_disks(poly, 0.05, 0.1, 0.2, np.random.default_rng(10009))
    phys = Physics(wall_friction=0.0)  # frictionless sides: the base must carry all the weight
    m = DemModel(xy, r, phys, polygon_walls(poly), ["base", "right", "top", "left"])
    expand(m, r)
    ratio, _ = m.cycle_to_equilibrium(1e-5, 100_000)
    assert ratio < 1e-5
    base, top = m.wall_reactions()[0], m.wall_reactions()[2]
    assert top[1] == pytest.approx(0.0, abs=1e-9), "the settled pile should leave the lid"
    assert base[1] == pytest.approx(-m.mass.sum() * 9.81, rel=5e-3)


def test_bonded_slope_stands(bonded):
    prov = bonded.provenance
    assert prov["unbalanced_ratio"] < 1e-4
    # measured 7–11 mm (p95) on this 1.5 m slope: the face relaxing once its walls go
    assert prov["p95_displacement_after_wall_removal_m"] < 0.015
    assert prov["max_displacement_after_wall_removal_m"] < 0.05
    assert prov["bonds_broken"] < 0.02 * prov["bonds_installed"]
    assert prov["ground_shortfall_m"] < 0.1, "the trimmed packing should fill the ground line"
    assert prov["bond_rule"] == "cohesion"
    assert bonded.bonded.mean() > 0.9
    assert bonded.nbs[bonded.bonded] == pytest.approx(
        20e3 * prov["length_per_contact_m"], rel=1e-12)
    assert sorted(bonded.walls.names) == ["base", "left", "right"]


def test_bonded_slope_contact_forces_balance_the_weight(bonded):
    s = bonded
    force = s.contact_force_sum()
    interior = s.walls.distance(s.xy).min(1) > s.radius
    residual = np.linalg.norm(force + s.weight, axis=1)[interior]
    weight = np.linalg.norm(s.weight, axis=1)[interior]
    assert np.max(residual / weight) < 0.02
    # the walls carry the whole weight
    total = np.abs(s.weight.sum(axis=0)).max()
    np.testing.assert_allclose(s.walls.force.sum(axis=0), s.weight.sum(axis=0), atol=1e-3 * total)
    # fn > 0 is compression: at rest under gravity most contacts are compressed
    assert (s.fn > 0).mean() > 0.7


def test_unbonded_slope_collapses(small_scene):
    state = NumbaDem(DemParams(bond_rule="none")).load(small_scene, seed=10007)
    assert state.provenance["max_displacement_after_wall_removal_m"] > 0.2
    assert not state.bonded.any()


def test_same_seed_identical_different_seed_same_statistics(small_scene):
    scene = small_scene
    params = DemParams(bond_rule="given", nbs=2000.0, sbs=2000.0)
    a = NumbaDem(params).load(scene, seed=10007)
    b = NumbaDem(params).load(scene, seed=10007)
    c = NumbaDem(params).load(scene, seed=10009)
    for name in ("xy", "radius", "velocity", "i", "j", "fn", "fs", "bonded"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert a.xy.shape != c.xy.shape or not np.array_equal(a.xy, c.xy)
    assert c.radius.mean() == pytest.approx(a.radius.mean(), rel=0.03)
    assert c.n_particles == pytest.approx(a.n_particles, rel=0.03)
    assert c.n_contacts / c.n_particles == pytest.approx(a.n_contacts / a.n_particles, rel=0.1)


def test_params_validation_and_registration():
    with pytest.raises(ValueError, match="rmax"):
        DemParams(rmin=0.1, rmax=0.05)
    with pytest.raises(ValueError, match="nbs"):
        DemParams(bond_rule="given")
    with pytest.raises(ValueError):
        DemParams(porosity=1.5)
    reg = get_registry()
    assert reg.get("source", "numba-dem") is NumbaDem
    assert "dem-strength-reduction" in reg.names("references")
    assert "dem-gravity-increase" in reg.names("references")


PAPER_CASE = Path(__file__).resolve().parents[2] / "configs" / "paper-case.yaml"


def test_paper_bonded_slope_stands_with_an_elastic_relief():
    study = load_study(PAPER_CASE)  # the packing of the README's main command, ≈5,100 disks
    scene = study.scene
    s = study.source.load(scene, study.config.seed)
    prov = s.provenance
    assert prov["unbalanced_ratio"] < 1e-4
    assert prov["bonds_broken"] < 0.01 * prov["bonds_installed"]
    # The face moves out when its walls go: the elastic relief of the lateral stress, of
    # order K0 γ H² (1 − ν²) / E with K0 ≤ 1 and E, ν of the calibrated packing (its virtual
    # biaxial tests, docs/calibration.md). A slide would exceed that scale; the slope must
    # stay inside it.
    assert prov["bond_rule"] == "calibrated"
    cal = s.extras["calibration"].attrs
    moduli = Moduli(young=cal["E"], poisson=cal["nu"], constrained=np.nan,
                    lateral_ratio=np.nan, pressure=np.nan, n_particles=int(cal["n_particles"]))
    relief = relief_scale(s, scene, moduli)
    # measured (seed 1, calibrated): p95 0.37, max 0.58 of `relief` (29 mm), 3 of 9,192
    # bonds broken (docs/calibration.md)
    assert prov["p95_displacement_after_wall_removal_m"] < 0.5 * relief
    assert prov["max_displacement_after_wall_removal_m"] < 1.5 * relief
