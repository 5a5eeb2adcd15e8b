"""Limit-state normal forces of the Mohr–Coulomb weights (docs/method.md §5b,
"Limit-state normal forces")."""

import numpy as np
import pytest
from geoslope_weights.crossed_contacts import crossed_contacts
from geoslope_weights.limit_normal import limit_normal
from geoslope_weights.mohr_coulomb import MohrCoulombParams, MohrCoulombWeights, surface_lengths

import geoslope

from .conftest import SCENE

LIMIT = MohrCoulombWeights(MohrCoulombParams(normal_force="limit-equilibrium"))
COLUMNS = MohrCoulombWeights(MohrCoulombParams(normal_force="limit-columns"))


def arc(k: int = 40, r: float = 5.0, span: tuple[float, float] = (200.0, 330.0)):
    """Frame of k crossings on a circular arc about the origin, polar angles `span` (°):
    S′, N′ (k, 2), arm (k,)."""
    t = np.linspace(*np.radians(span), k)
    n_out = np.stack([np.cos(t), np.sin(t)], axis=1)
    s_dir = np.stack([-n_out[:, 1], n_out[:, 0]], axis=1)
    return s_dir, n_out, np.full(k, r)


def limit_tractions(normal, cohesive, tan_phi, fs, s_dir, n_out, arm):
    """Bed-on-mass forces (k, 2) and sliding moments (k,) of a limit state at `fs`."""
    shear = (cohesive + tan_phi * normal) / fs
    return -normal[:, None] * n_out - shear[:, None] * s_dir, shear * arm


def solve(normal, cohesive, tan_phi, force, s_dir, n_out, arm, e1, columns=False):
    """limit_normal on a dry arc; `columns`: started from the columns' vertical equilibrium
    with the bed's vertical forces ``force[:, 1]``."""
    k = len(normal)
    return limit_normal(normal, cohesive, tan_phi, force, s_dir, n_out, arm, np.full(k, 0.1),
                        e1, np.zeros(k), np.zeros(2), np.ones(k, bool),
                        (force[:, 1], 0.2) if columns else None)


@pytest.mark.parametrize("columns", [False, True])
def test_a_limit_state_is_its_own_fixed_point(columns):
    # tractions that already mobilise c + σ tanφ by one F everywhere and balance the mass
    # are the limit state: nothing to change, column by column too
    rng = np.random.default_rng(3)
    s_dir, n_out, arm = arc()
    normal, cohesive = rng.uniform(1e3, 5e3, 40), rng.uniform(1e3, 2e3, 40)
    tan_phi = np.full(40, np.tan(np.radians(25)))
    force, e1 = limit_tractions(normal, cohesive, tan_phi, 1.3, s_dir, n_out, arm)
    out, fs = solve(normal, cohesive, tan_phi, force, s_dir, n_out, arm, e1, columns)
    assert fs == pytest.approx(1.3, rel=1e-9)
    np.testing.assert_allclose(out, normal, rtol=1e-9)


def test_the_columns_drop_a_self_balanced_horizontal_squeeze():
    # a limit state plus horizontal tractions h_k that balance themselves (Σh = 0, no
    # moment about the centre: the at-rest lateral squeeze of the mass) loads the toe and
    # crest normals; the columns' vertical equilibrium finds the limit state again, the
    # uniform least change alone keeps part of the squeeze
    rng = np.random.default_rng(5)
    s_dir, n_out, arm = arc(span=(210.0, 320.0))         # m_α > 0.2 everywhere
    normal, cohesive = rng.uniform(1e3, 5e3, 40), rng.uniform(1e3, 2e3, 40)
    tan_phi = np.full(40, np.tan(np.radians(25)))
    force, e1 = limit_tractions(normal, cohesive, tan_phi, 1.3, s_dir, n_out, arm)
    basis = np.stack([np.ones(40), s_dir[:, 0] * arm], axis=1)
    h = 2e3 * np.sign(n_out[:, 0])                       # toe and crest pushed inward
    h -= basis @ np.linalg.lstsq(basis, h, rcond=None)[0]
    squeezed = force + h[:, None] * np.array([1.0, 0.0])
    e1_sq = -np.einsum("ij,ij->i", squeezed, s_dir) * arm
    assert e1_sq.sum() == pytest.approx(e1.sum(), rel=1e-9)
    at_rest = -np.einsum("ij,ij->i", squeezed, n_out)
    assert np.abs(at_rest - normal).max() > 500.0
    out, fs = solve(at_rest, cohesive, tan_phi, squeezed, s_dir, n_out, arm, e1_sq, True)
    assert fs == pytest.approx(1.3, rel=1e-6)            # the fixed point's tolerance
    np.testing.assert_allclose(out, normal, rtol=1e-5)
    _, fs_uniform = solve(at_rest, cohesive, tan_phi, squeezed, s_dir, n_out, arm, e1_sq)
    assert abs(fs_uniform - 1.3) > 0.01


def test_a_columns_limit_traction_has_the_packings_vertical_force():
    # −N_col N′ − (C + tanφ N_col)/F S′, the bed's limit traction on the column, has the
    # vertical component V the packing's bed exerts there: each column's weight less its
    # interslice shear is kept
    from geoslope_weights.limit_normal import column_normal

    rng = np.random.default_rng(6)
    s_dir, n_out, _ = arc(30, span=(215.0, 320.0))
    vertical, cohesive = rng.uniform(1e3, 8e3, 30), rng.uniform(0.0, 3e3, 30)
    tan_phi, fs = np.tan(np.radians(30)), 1.4
    g = n_out + (tan_phi / fs) * s_dir
    normal = column_normal(vertical, cohesive, g, s_dir, fs, 0.2)
    assert np.isfinite(normal).all()
    traction = -normal[:, None] * n_out - ((cohesive + tan_phi * normal) / fs)[:, None] * s_dir
    np.testing.assert_allclose(traction[:, 1], vertical, rtol=1e-12)


def test_a_column_too_steep_for_its_vertical_equation_keeps_the_packings_force():
    # m_α = −(N′_y + tanφ/F S′_y) below m_min: the crossing starts from the packing's N
    from geoslope_weights.limit_normal import column_normal

    s_dir, n_out, _ = arc(5)
    g = n_out + 0.5 * s_dir
    out = column_normal(np.full(5, 1e3), np.zeros(5), g, s_dir, 1.0, 0.2)
    m_alpha = -g[:, 1]
    assert np.all(np.isnan(out[m_alpha < 0.2]))
    np.testing.assert_allclose(out[m_alpha >= 0.2], 1e3 / m_alpha[m_alpha >= 0.2])


def test_corrected_tractions_balance_the_mass_at_their_own_fs():
    # normal forces that do not fit the shear: the result satisfies both force equations
    # with T* = (C + tanφ N*) / F* and F* the moment ratio
    rng = np.random.default_rng(4)
    s_dir, n_out, arm = arc()
    normal, cohesive = rng.uniform(1e3, 5e3, 40), rng.uniform(1e3, 2e3, 40)
    tan_phi = np.full(40, np.tan(np.radians(25)))
    force, e1 = limit_tractions(normal, cohesive, tan_phi, 1.3, s_dir, n_out, arm)
    biased = normal * np.linspace(2.0, 0.5, 40)          # at-rest: toe-heavy
    out, fs = solve(biased, cohesive, tan_phi, force, s_dir, n_out, arm, e1)
    shear = (cohesive + tan_phi * out) / fs
    balance = (out[:, None] * n_out + shear[:, None] * s_dir).sum(axis=0)
    np.testing.assert_allclose(balance, -force.sum(axis=0), rtol=1e-5)
    assert fs == pytest.approx((np.maximum(cohesive + tan_phi * out, 0) * arm).sum()
                               / e1.sum(), rel=1e-9)
    assert not np.allclose(out, biased)


@pytest.mark.parametrize("model", [LIMIT, COLUMNS], ids=["uniform", "columns"])
def test_on_the_packing_the_limit_tractions_carry_the_mass_and_give_its_fs(traced, model):
    state, surfaces, seqs = traced
    tan_phi = SCENE.material.tan_phi
    for surface, seq in zip(surfaces, seqs, strict=True):
        t = model.terms(state, seq, surface, SCENE)
        _, fc, _, s_dir, n_out, arm, _ = crossed_contacts(state, seq, surface)
        fs = np.maximum(t.cohesive + t.friction, 0.0).sum() / t.e1.sum()
        w = model.weights(state, seq, surface, SCENE)
        assert w.e2_pre.sum() / w.e1.sum() == pytest.approx(fs)
        normal = t.friction / (tan_phi * arm)
        shear = (t.cohesive / arm + tan_phi * normal) / fs
        carried = (normal[:, None] * n_out + shear[:, None] * s_dir).sum(axis=0)
        weight = state.weight[seq.in_mass].sum(axis=0)  # (2,) N, downward
        # the bed's limit tractions on the mass, −(N* N′ + T* S′), hold up its weight (to the
        # packing's own ΣFc = −W, 2 % on these cuts) and push it by nothing horizontally
        assert carried[1] == pytest.approx(weight[1], rel=0.02)
        assert abs(carried[0]) < 0.02 * abs(weight[1])


@pytest.mark.parametrize("model", [LIMIT, COLUMNS], ids=["uniform", "columns"])
def test_without_friction_the_normal_force_changes_nothing(traced, model):
    state, surfaces, seqs = traced
    scene = geoslope.slope_scene(height=2.0, angle=60.0, toe=(1.5, 1.0), width=9.0, base=0.0,
                                 material=geoslope.Material(friction_angle=0.0))
    plain = MohrCoulombWeights(MohrCoulombParams(normal_force="packing"))
    for surface, seq in zip(surfaces, seqs, strict=True):
        a = plain.weights(state, seq, surface, scene)
        b = model.weights(state, seq, surface, scene)
        assert b.e2_pre.sum() / b.e1.sum() == pytest.approx(a.e2_pre.sum() / a.e1.sum())


@pytest.mark.parametrize("model", [LIMIT, COLUMNS], ids=["uniform", "columns"])
def test_with_water_and_a_crack_the_limit_tractions_carry_the_packings_load_and_thrust(traced,
                                                                                      model):
    # pore forces U below the table join the normal forces, the crack's crossings carry
    # nothing, and the water in the crack pushes the mass toward the facing side
    import dataclasses

    state, surfaces, seqs = traced
    wet = dataclasses.replace(SCENE, water_table=np.array([[0.0, 2.5], [9.0, 2.5]]),
                              tension_crack_depth=0.4, tension_crack_water=1.0)
    tan_phi = SCENE.material.tan_phi
    for surface, seq in zip(surfaces, seqs, strict=True):
        t = model.terms(state, seq, surface, wet)
        _, fc, points, s_dir, n_out, arm, _ = crossed_contacts(state, seq, surface)
        assert t.crack.any() and np.all(t.cohesive[t.crack] == 0)
        assert np.all(t.friction[t.crack] == 0) and np.all(t.e1[t.crack] == 0)
        ell = surface_lengths(surface.arc_position(points),
                              tuple(surface.arc_position(seq.crossings)))
        pore = wet.pore_pressure(points) * ell * state.thickness
        fs = np.maximum(t.cohesive + t.friction, 0.0).sum() / t.e1.sum()
        normal = t.friction / (tan_phi * arm)
        shear = (t.cohesive / arm + tan_phi * normal) / fs
        free = ~t.crack
        carried = ((normal + pore)[free, None] * n_out[free]
                   + shear[free, None] * s_dir[free]).sum(axis=0)
        push = np.array([wet.facing * wet.crack_thrust * state.thickness, 0.0])
        np.testing.assert_allclose(carried, push - fc.sum(axis=0), rtol=1e-5,
                                   atol=1e-5 * abs(fc.sum(axis=0)).max())
