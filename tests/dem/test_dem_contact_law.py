"""Two-disk checks of the contact law: series stiffness, energy, friction cap, bond strengths."""

import numpy as np
import pytest
from geoslope_dem.engine.model import DemModel, Physics, UnstableError

R = 0.075
NO_WALLS = np.zeros((0, 2, 2))


def pair(gap: float, physics: Physics, radius=(R, R)) -> DemModel:
    """Two disks on the x axis, surface gap `gap` (m; negative = overlap), no gravity."""
    xy = [[0.0, 0.0], [radius[0] + radius[1] + gap, 0.0]]
    return DemModel(np.array(xy), np.array(radius), physics, NO_WALLS, [], gravity=(0.0, 0.0))


def drive(model: DemModel, velocity, steps: int, record) -> list:
    """Impose `velocity` (no spin) on disk 1, disk 0 held, for `steps` steps; record each step."""
    model.free[0] = False
    out = []
    for _ in range(steps):
        model.v[1] = velocity
        model.w[1] = 0.0
        model.cycle(1)
        out.append(record(model))
    return out


def test_normal_force_is_series_stiffness_times_overlap():
    phys = Physics(kn=3e7)
    overlap = 1e-4
    m = pair(-overlap, phys, radius=(0.05, 0.1))
    m.cycle(1)
    k_series = phys.kn * phys.kn / (phys.kn + phys.kn)
    assert m.fn[0] == pytest.approx(k_series * overlap, rel=1e-9)
    # equal and opposite, pushing the disks apart
    assert m.f[1, 0] == pytest.approx(k_series * overlap, rel=1e-9)
    assert m.f[0, 0] == pytest.approx(-k_series * overlap, rel=1e-9)


def test_elastic_head_on_bounce_keeps_kinetic_energy():
    # leapfrog energy error ~ (dt / contact time)^2: 0.06 % at dt_safety 0.1, 1.7 % at 0.3
    phys = Physics(damping=0.0, dt_safety=0.1)
    m = pair(0.01, phys)
    m.v[:] = [[0.5, 0.0], [-0.5, 0.0]]
    ke0 = m.diagnostics()[1]
    m.cycle(1200)
    assert np.all(m.overlaps() < 0.0), "the disks should have separated again"
    assert m.v[0, 0] < 0 < m.v[1, 0], "the disks should have rebounded"
    assert m.diagnostics()[1] == pytest.approx(ke0, rel=0.01)


def test_shear_force_capped_by_friction():
    phys = Physics(friction=0.3)
    m = pair(-2e-4, phys)
    ratios = drive(m, (0.0, 0.01), 300, lambda mm: abs(mm.fs[0]) / mm.fn[0])
    assert max(ratios) <= 0.3 * (1 + 1e-12)
    assert ratios[-1] == pytest.approx(0.3, rel=1e-9), "sliding contact sits on the cap"
    assert ratios[0] < 0.3, "the shear force builds up from zero"


def test_bond_breaks_at_nbs_in_tension():
    phys = Physics()
    m = pair(0.0, phys)
    nbs = 500.0
    m.bond_touching(nbs, 1e9)
    assert m.bonded[0]
    speed = 1e-3
    tension = drive(m, (speed, 0.0), 400, lambda mm: (-mm.fn[0], bool(mm.bonded[0])))
    held = [t for t, b in tension if b]
    assert not tension[-1][1], "the bond should have broken"
    k_series = phys.kn / 2
    step_increment = k_series * speed * m.dt
    assert nbs - step_increment <= max(held) < nbs
    assert tension[-1][0] == 0.0, "a broken bond carries no tension"


def test_bond_breaks_at_sbs_in_shear():
    phys = Physics()
    m = pair(0.0, phys)
    sbs = 300.0
    m.bond_touching(1e9, sbs)
    speed = 1e-3
    shear = drive(m, (0.0, speed), 400, lambda mm: (abs(mm.fs[0]), bool(mm.bonded[0])))
    held = [s for s, b in shear if b]
    assert not shear[-1][1], "the bond should have broken"
    step_increment = phys.ks / 2 * speed * m.dt
    assert sbs - 1.01 * step_increment <= max(held) < sbs
    assert shear[-1][0] < 1e-6 * sbs, "broken, untouched: no friction without normal force"


def test_bond_friction_adds_to_the_shear_strength_in_compression():
    phys = Physics(bond_friction=0.5)
    m = pair(-1e-4, phys)  # pressed: fn = 1e7 N/m x 1e-4 m = 1000 N
    sbs = 300.0
    m.bond_touching(1e9, sbs)
    speed = 5e-3
    shear = drive(m, (0.0, speed), 600, lambda mm: (abs(mm.fs[0]), mm.fn[0], bool(mm.bonded[0])))
    held = [(s, fn) for s, fn, b in shear if b]
    assert not shear[-1][2], "the bond should have broken"
    s_max, fn_at_max = max(held)
    strength = sbs + 0.5 * fn_at_max
    assert strength - 1.01 * phys.ks / 2 * speed * m.dt <= s_max < strength
    assert s_max > 2 * sbs, "compression must raise the bond's shear strength"


def test_overlarge_time_step_is_caught_with_a_clear_message():
    # a disk resting on a held one: stable only for dt < 2 sqrt(2 m / kn), i.e. dt_safety < 2.8
    phys = Physics(dt_safety=5.0)
    m = DemModel(np.array([[0.0, 0.0], [0.0, 2 * R]]), np.array([R, R]), phys, NO_WALLS, [])
    m.free[0] = False
    with pytest.raises(UnstableError, match=r"dt = .* kn = .*dt_safety") as err:
        for _ in range(200):
            m.cycle(50)
    assert isinstance(err.value, ValueError)
    assert np.all(np.isfinite(m.x)) or "NaN" not in str(err.value)


def test_moderate_time_step_is_stable():
    m = DemModel(np.array([[0.0, 0.0], [0.0, 2 * R]]), np.array([R, R]), Physics(), NO_WALLS, [])
    m.free[0] = False
    m.cycle(5000)
    weight = m.mass[1] * 9.81
    assert m.fn[0] == pytest.approx(weight, rel=1e-3), "resting disk: contact force = weight"
