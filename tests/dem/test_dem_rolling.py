"""Rolling resistance of the numba-dem contact law (`geoslope_dem.engine.forces`).

Moments counter-clockwise positive; R̄ = r_a r_b / (r_a + r_b); the moment on a disk is
capped at μ_r R̄ Fn. Beds are fixed disks of radius `BED` (m) ≫ r, so that R̄ → r.
"""

from pathlib import Path

import numpy as np
import pytest
from geoslope_dem.engine.model import DemModel, Physics

R = 0.05
BED = 100.0
G = 9.81
REFERENCE = Path(__file__).with_name("test_dem_rolling_reference.npz")


def small_box(physics: Physics, walls: bool = True) -> DemModel:
    """A 7 × 6 jittered grid of overlapping disks (partly bonded, spinning) in a walled box."""
    rng = np.random.default_rng(3)
    r = rng.uniform(0.068, 0.079, 42)
    gx, gy = np.meshgrid(np.arange(7), np.arange(6))
    xy = np.column_stack([0.1 + 0.15 * gx.ravel(), 0.1 + 0.15 * gy.ravel()])
    xy += rng.uniform(-0.01, 0.01, xy.shape)
    box = np.array([[[0.0, 0.0], [1.1, 0.0]], [[1.1, 0.0], [1.1, 1.5]],
                    [[0.0, 1.5], [0.0, 0.0]]])
    if walls:
        m = DemModel(xy, r, physics, box, ["base", "right", "left"])
    else:
        m = DemModel(xy, r, physics, np.zeros((0, 2, 2)), [], gravity=(0.0, 0.0))
    m.bond_touching(4e4, 2e4)
    m.v[:] = rng.uniform(-0.05, 0.05, m.v.shape)
    m.w[:] = rng.uniform(-1.0, 1.0, m.w.shape)
    return m


def on_bed(physics: Physics, gravity=(0.0, -G)) -> DemModel:
    """Disk 1 (radius R) resting on top of the fixed disk 0 (radius BED) at its static overlap."""
    m = DemModel(np.array([[0.0, 0.0], [0.0, BED + R]]), np.array([BED, R]), physics,
                 np.zeros((0, 2, 2)), [], gravity=gravity)
    m.free[0] = False
    kn = physics.kn / 2.0  # particle stiffnesses in series
    m.x[1, 1] -= m.mass[1] * -gravity[1] / kn
    return m


def rbar() -> float:
    return BED * R / (BED + R)


def test_zero_rolling_friction_reproduces_the_previous_contact_law():
    # reference: the same run with the contact law before rolling resistance existed
    ref = np.load(REFERENCE)
    for phys in (Physics(friction=0.5), Physics(friction=0.5, rolling_friction=0.0)):
        m = small_box(phys)
        for _ in range(3):
            m.cycle(300, strict=False)
        for name in ("x", "v", "w", "fn", "fs", "f", "mom", "bonded", "pi", "pj"):
            np.testing.assert_array_equal(getattr(m, name), ref[name], err_msg=name)
        assert not m.mr.any()
        state = m.to_state({})
        assert "rolling" not in state.extras and "rolling_friction" not in state.provenance


@pytest.mark.parametrize("mu_r", [0.0, 0.1])
def test_rolling_disk_on_a_flat_bed(mu_r):
    # rolling without slip, moment at its cap M = mu_r R̄ m g, about the contact point:
    # 1.5 m r² α = -M, so a = mu_r R̄ g / (1.5 r) and the stopping distance s = v0² / (2 a)
    phys = Physics(friction=0.5, rolling_friction=mu_r, damping=0.0, dt_safety=0.1)
    m = on_bed(phys)
    v0 = 0.25  # stops within 0.05 m: the bed's curvature changes s by < 0.5 %
    m.w[1] = v0 / R  # counter-clockwise: rolls towards -x
    m.v[1, 0] = -v0
    decel = mu_r * rbar() * G / (1.5 * R) if mu_r else 0.0
    t_stop = v0 / decel if mu_r else 0.1
    n = int(1.5 * t_stop / m.dt)
    spin, ratio, slip, xc = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    for k in range(n):
        m.cycle(1)
        spin[k] = m.w[1]
        xc[k] = m.x[1, 0]
        slip[k] = m.v[1, 0] + m.w[1] * R
        ratio[k] = abs(m.mr[0]) / (mu_r * rbar() * m.fn[0]) if mu_r else 0.0
    # undamped elastic shear oscillation of the contact, amplitude ~ a / ω_s: no sliding
    assert np.abs(slip[: n // 2]).max() < 0.02 * v0, "rolls without slipping"
    if mu_r == 0.0:
        assert not m.mr.any()
        assert spin.min() == pytest.approx(v0 / R, rel=1e-3), "keeps rolling, no moment"
        return
    assert ratio.max() <= 1.0 + 1e-12, "moment above mu_r R̄ Fn"
    assert ratio[: n // 2].min() == pytest.approx(1.0, rel=1e-9), "rolls on the cap"
    s = v0**2 / (2 * decel)
    assert -xc[-1] == pytest.approx(s, rel=0.02)
    # stopped: what is left is the undamped elastic rebound of the rolling spring
    assert np.ptp(xc[-n // 4:]) < 1e-3 * s and np.abs(spin[-n // 4:]).max() < 0.02 * v0 / R


def test_rolling_moments_are_equal_and_opposite():
    # the moments on the disks of a pair sum to the couple of the shear force alone
    phys = Physics(friction=0.5, rolling_friction=0.3)
    m = DemModel(np.array([[0.0, 0.0], [0.14, 0.0]]), np.array([0.06, 0.09]), phys,
                 np.zeros((0, 2, 2)), [], gravity=(0.0, 0.0))
    m.free[0] = False
    m.w[1] = 3.0
    m.cycle(1)
    assert m.mr[0] < 0.0, "opposes the relative rotation w_b - w_a > 0"
    np.testing.assert_allclose(m.mom[1] + 0.09 * m.fs[0], m.mr[0], rtol=1e-12)
    np.testing.assert_allclose(m.mom[0] + 0.06 * m.fs[0], -m.mr[0], rtol=1e-12)
    # a packing: Σ moments = Σ over pairs of -(r_i + r_j) fs, the rolling moments cancel
    m = small_box(Physics(friction=0.5, rolling_friction=0.3), walls=False)
    m.cycle(200)
    assert np.abs(m.mr).max() > 0.1 * np.abs(m.mom).max()
    couple = -((m.rad[m.pi] + m.rad[m.pj]) * m.fs).sum()
    assert m.mom.sum() == pytest.approx(couple, rel=1e-9, abs=1e-9 * np.abs(m.mom).sum())


@pytest.mark.parametrize("factor", [0.95, 1.05])
def test_disk_on_an_incline(factor):
    # gravity tilted by θ, bed normal vertical: no slip (mu_p > tan θ) needs the shear force
    # m g sin θ, whose moment r m g sin θ the rolling moment must balance: the disk stays
    # put while r sin θ <= mu_r R̄ cos θ, i.e. tan θ <= mu_r R̄ / r, and rolls beyond
    mu_r = 0.3
    theta = np.arctan(factor * mu_r * rbar() / R)
    m = on_bed(Physics(friction=1.0, rolling_friction=mu_r),
               gravity=(G * np.sin(theta), -G * np.cos(theta)))
    x0 = m.x[1].copy()
    m.cycle(3000)
    moved = float(np.linalg.norm(m.x[1] - x0))
    if factor < 1.0:
        assert moved < 1e-4, "stays put below the threshold"
        assert abs(m.mr[0]) == pytest.approx(R * abs(m.fs[0]), rel=1e-3)
    else:
        assert moved > 5e-3, "rolls beyond the threshold"
        assert m.v[1, 0] > 0.0 and m.w[1] < 0.0, "rolls clockwise, towards +x"
        assert abs(m.v[1, 0] + m.w[1] * R) < 0.05 * m.v[1, 0], "rolls, does not slide"
        assert abs(m.fs[0]) < 0.5 * m.fn[0] and m.mr[0] == pytest.approx(
            mu_r * rbar() * m.fn[0], rel=1e-9), "shear below mu_p Fn, moment on its cap"


def test_rolling_moments_survive_a_state_round_trip():
    m = small_box(Physics(friction=0.5, rolling_friction=0.3))
    m.cycle(300, strict=False)
    state = m.to_state({"source": "test"})
    assert state.provenance["rolling_friction"] == 0.3
    back = DemModel.from_state(state, m.physics)
    keep = (m.overlaps() > 0.0) | m.bonded
    assert np.abs(m.mr[keep]).max() > 0.0
    saved = dict(zip(zip(m.pi[keep], m.pj[keep], strict=True), m.mr[keep], strict=True))
    restarted = [saved.get(pair, 0.0) for pair in zip(back.pi, back.pj, strict=True)]
    np.testing.assert_array_equal(back.mr, restarted)
    assert np.count_nonzero(back.mr) == np.count_nonzero(m.mr[keep])


def test_rolling_friction_reaches_the_source_and_the_dem_references():
    from geoslope_dem.params import DemParams, ReductionParams

    assert DemParams(rolling_friction=0.2).physics().rolling_friction == 0.2
    assert DemParams().physics().rolling_friction == 0.0
    assert ReductionParams().physics({"rolling_friction": 0.2}).rolling_friction == 0.2
    assert ReductionParams().physics({}).rolling_friction == 0.0
    assert ReductionParams(rolling_friction=0.1).physics(
        {"rolling_friction": 0.2}).rolling_friction == 0.1
