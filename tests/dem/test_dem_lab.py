"""Virtual biaxial and direct-shear tests on small packings: known limits, not fixed numbers."""

import numpy as np
import pytest
from geoslope_dem.lab.biaxial import _elastic, biaxial, biaxial_test, specimens
from geoslope_dem.lab.direct_shear import direct_shear
from geoslope_dem.lab.envelope import fit_principal, fit_shear
from geoslope_dem.params import DemParams

PRESSURES = [20e3, 40e3, 60e3]  # Pa
SIZE = (1.5, 3.0)  # m: about 200 disks of the paper's radii


@pytest.fixture(scope="module")
def cohesionless():
    """Unbonded packings at μp = 0.1 and 0.5, same seed."""
    return {mu: biaxial(DemParams(friction=mu).run(), 0.0, 0.0, PRESSURES, *SIZE, seed=3,
                        max_strain=0.03)
            for mu in (0.1, 0.5)}


def test_fits_recover_an_exact_envelope():
    c, phi = 15e3, 25.0
    s3 = np.array([10e3, 30e3, 70e3])
    n = np.tan(np.radians(45 + phi / 2)) ** 2
    mc = fit_principal(s3, s3 * n + 2 * c * np.sqrt(n))
    assert mc.cohesion == pytest.approx(c, rel=1e-9)
    assert mc.friction_angle == pytest.approx(phi, rel=1e-9)
    sigma = np.array([10e3, 50e3, 90e3])
    ms = fit_shear(sigma, c + sigma * np.tan(np.radians(phi)))
    assert (ms.cohesion, ms.friction_angle) == pytest.approx((c, phi), rel=1e-9)


def test_plane_strain_elastic_constants_are_exact():
    young, nu = 20e6, 0.25
    ds1, ds3 = np.linspace(0, 3e4, 10), np.linspace(0, 5e3, 10)  # σ3 need not stay constant
    eyy = ((1 - nu**2) * ds1 - nu * (1 + nu) * ds3) / young
    exx = ((1 - nu**2) * ds3 - nu * (1 + nu) * ds1) / young
    assert _elastic(ds1, ds3, exx, eyy) == pytest.approx((young, nu), rel=1e-12)


def test_cohesionless_packing_has_no_cohesion(cohesionless):
    for lab in cohesionless.values():
        mean_s3 = np.mean(PRESSURES)
        # c ≈ 0 within the scatter of the fit (and small against the stresses)
        assert abs(lab.peak.cohesion) < max(2.0 * lab.peak.cohesion_se, 0.05 * mean_s3)
        assert abs(lab.residual.cohesion) < max(2.0 * lab.residual.cohesion_se,
                                                0.05 * mean_s3)
        for t in lab.tests:
            assert t.bonds == 0
            # the servo holds σ3 at the peak within a few per cent
            assert t.peak[0] == pytest.approx(t.confining, rel=0.1)
            assert t.peak[1] > t.peak[0]


def test_friction_angle_grows_with_particle_friction(cohesionless):
    lo, hi = cohesionless[0.1].peak, cohesionless[0.5].peak
    assert hi.friction_angle - lo.friction_angle > 2.0 * np.hypot(lo.friction_se,
                                                                  hi.friction_se)


def test_bonds_give_cohesion_and_break_in_the_test():
    run = DemParams(friction=0.1).run()
    lab = biaxial(run, 3000.0, 3000.0, PRESSURES, *SIZE, seed=3, max_strain=0.03)
    assert lab.peak.cohesion > 3.0 * lab.peak.cohesion_se
    assert lab.young > 0 and 0.0 < lab.poisson < 0.5
    for t in lab.tests:
        assert t.bonds > 0 and 0 < t.broken <= t.bonds
        # loaded past the peak: the deviator falls from its maximum
        assert np.argmax(t.deviator) < len(t.deviator) - 1
        assert t.residual[1] - t.residual[0] < t.peak[1] - t.peak[0]


def test_direct_shear_bonded_beats_unbonded():
    run = DemParams(friction=0.3).run()
    kw = dict(normals=[20e3, 60e3], length=2.0, height=1.0, seed=3, max_shift=0.06,
              inertial_number=1e-3)
    loose = direct_shear(run, 0.0, 0.0, **kw)
    bonded = direct_shear(run, 3000.0, 3000.0, **kw)
    for a, b in zip(loose.tests, bonded.tests, strict=True):
        assert b.peak[1] > a.peak[1] > 0.0
        assert a.peak[0] == pytest.approx(a.normal, rel=0.1)
    assert bonded.peak.cohesion > loose.peak.cohesion


def test_bad_input_is_refused_by_name():
    run = DemParams().run()
    (spec,) = specimens(run, [1e4], 1.0, 1.0, seed=3)
    with pytest.raises(ValueError, match="confining"):
        biaxial_test(spec, 0.0, run.physics, 0.0, 0.0)
    with pytest.raises(ValueError, match="max_strain"):
        biaxial_test(spec, 1e4, run.physics, 0.0, 0.0, max_strain=0.9)
    with pytest.raises(ValueError, match="pressures"):
        biaxial(run, 0.0, 0.0, [1e4], 1.0, 1.0, seed=3)
    with pytest.raises(ValueError, match=r"(unbalanced-force ratio|relative stress error).*"
                                         r"max_steps = 40"):
        biaxial_test(spec, 3e4, run.physics, 0.0, 0.0, max_steps=40)
