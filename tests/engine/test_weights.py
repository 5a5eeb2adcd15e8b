"""The paper weight model on hand-built contacts (docs/method.md §5a)."""

import math

import numpy as np
import pytest
from geoslope_weights.paper import PaperWeights, PaperWeightsParams
from pydantic import ValidationError

import geoslope

TAN15 = math.tan(math.radians(15.0))
SURFACE = geoslope.CircularSurface((0.0, 10.0), 10.0)  # facing -x: S' = (-1, 0) at (0, 0)
SCENE = geoslope.slope_scene()


def state(xy, i, j, fn, fs, bonded, nbs, sbs):
    xy = np.asarray(xy, float)
    i, j = np.asarray(i), np.asarray(j)
    d = xy[j] - xy[i]
    n = d / np.hypot(d[:, 0], d[:, 1])[:, None]
    point = 0.5 * (xy[i] + xy[j])
    return geoslope.ParticleState(xy=xy, radius=np.full(len(xy), 0.1), mass=np.ones(len(xy)),
                                  i=i, j=j, point=point, normal=n, fn=fn, fs=fs, bonded=bonded,
                                  nbs=nbs, sbs=sbs)


def sequence(contacts, mass_particle):
    c = np.asarray(contacts)
    return geoslope.EdgeSequence(vertices=np.zeros(len(c) + 1, np.int64), edges=c, contacts=c,
                                 mass_particle=mass_particle, in_mass=np.zeros(6, bool))


# Three contacts under the circle centre O = (0, 10), radius 10, contact points on y = 0.
#  A: mass 0 at (0, .1) = i, bed 1 at (0, -.1) = j; n = (0, -1), t = (1, 0); fn = 100,
#     fs = -30. Force on j from i = fn n + fs t = (-30, -100); on the mass Fc = (30, 100).
#     At (0, 0): arm 10, N' = (0, -1), S' = (-1, 0).  E1 = -(Fc.S') 10 = 300 (holds back).
#     Qs = 60/30 = 2 -> E2pre = 600.  Fn' = -Fc.N' = 100 -> E2post = tan15 * 100 * 10.
#  B: bed 2 at (1, -.1) = i, mass 3 at (1, .1) = j; n = (0, 1), t = (-1, 0); tension
#     fn = -50, fs = 20: Fc = fn n + fs t = (-20, -50). At (1, 0): d = (1, -10), arm
#     sqrt(101), S' = (-10, -1)/sqrt(101): E1 = -(200 + 50) = -250 (drives).
#     Qs = 60/20 = 3, Qn = 100/50 = 2 -> E2pre = 250 * 2 = 500; E2post = 0 (tension).
#  C: mass 4 at (-1, .1) = i, bed 5 at (-1, -.1) = j, unbonded, fn = 80, fs = 0:
#     Fc = (0, 80); at (-1, 0): d = (-1, -10), S' = (-10, 1)/sqrt(101): E1 = -80;
#     Fn' = -Fc.N' = 800/sqrt(101) -> E2post = tan15 * 800; E3 = 1;
#     Qs capped at max_strength_ratio (fs = 0) -> E2pre = 80 * 1000.
STATE = state([(0, .1), (0, -.1), (1, -.1), (1, .1), (-1, .1), (-1, -.1)], [0, 2, 4],
              [1, 3, 5], fn=[100, -50, 80], fs=[-30, 20, 0], bonded=[True, True, False],
              nbs=[100, 100, 100], sbs=[60, 60, 60])
SEQ = sequence([0, 1, 2], [0, 3, 4])


def test_hand_example():
    w = PaperWeights().weights(STATE, SEQ, SURFACE, SCENE)
    np.testing.assert_allclose(w.e1, [300, -250, -80], rtol=1e-12)
    np.testing.assert_allclose(w.e2_pre, [600, 500, 80_000], rtol=1e-12)
    np.testing.assert_allclose(w.e2_post, [TAN15 * 1000, 0, TAN15 * 800], rtol=1e-12)
    np.testing.assert_array_equal(w.e3, [False, False, True])
    np.testing.assert_array_equal(w.tension, [False, True, False])


def test_numbering_of_the_pair_does_not_matter():
    # contact A again with the bed as particle 0 = i and the mass as 1 = j:
    # n = (0, 1), t = (-1, 0); the same Fc = (30, 100) = fn n + fs t -> fn = 100, fs = -30
    s = state([(0, -.1), (0, .1)], [0], [1], fn=[100], fs=[-30], bonded=[True], nbs=[100],
              sbs=[60])
    w = PaperWeights().weights(s, sequence([0], [1]), SURFACE, SCENE)
    assert w.e1[0] == pytest.approx(300) and w.e2_pre[0] == pytest.approx(600)


def test_e1_is_the_driving_moment_of_a_resting_particle():
    # a particle of weight mg resting at x = 2 on a vertical contact: Fc = (0, mg). The
    # weight's moment about O = (0, 10) turning the mass toward -x (clockwise) is 2 mg.
    mg = 7.0
    s = state([(2, .1), (2, -.1)], [0], [1], fn=[mg], fs=[0], bonded=[True], nbs=[1], sbs=[1])
    w = PaperWeights().weights(s, sequence([0], [0]), SURFACE, SCENE)
    assert w.e1[0] == pytest.approx(2 * mg)


def test_particle_friction_option_and_params():
    p = PaperWeightsParams(friction="particle", particle_friction=0.1)
    w = PaperWeights(p).weights(STATE, SEQ, SURFACE, SCENE)
    np.testing.assert_allclose(w.e2_post, [100.0, 0, 80.0], rtol=1e-12)
    assert PaperWeights(PaperWeightsParams(impact_factor=1.5)).impact_factor == 1.5
    for bad in ({"impact_factor": 0}, {"friction": "micro"}, {"cap": 1}):
        with pytest.raises(ValidationError):
            PaperWeightsParams(**bad)


def test_polyline_uses_forces():
    line = geoslope.PolylineSurface([(-5, 0), (5, 0)])  # S' = (-1, 0), N' = (0, -1), arm 1
    w = PaperWeights().weights(STATE, SEQ, line, SCENE)
    np.testing.assert_allclose(w.e1, [30, -20, 0], atol=1e-12)


def test_mass_particle_must_belong_to_contact():
    with pytest.raises(ValueError, match=r"mass_particle\[1\]"):
        PaperWeights().weights(STATE, sequence([0, 1], [0, 5]), SURFACE, SCENE)


def test_force_convention_is_the_states():
    from geoslope_weights.crossed_contacts import bed_on_mass_force

    c = np.arange(3)
    np.testing.assert_array_equal(bed_on_mass_force(STATE, c, STATE.j[c]),
                                  geoslope.contact_force_vectors(STATE))
    np.testing.assert_array_equal(bed_on_mass_force(STATE, c, STATE.i[c]),
                                  -geoslope.contact_force_vectors(STATE))
