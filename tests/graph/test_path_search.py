"""Edge sequences: path structure, partition, orientation, validity, moment balance."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from geoslope_graph.plugin import VoidCells

import geoslope
from geoslope.method.path_search import (
    SequencesConfig,
    SequenceTracer,
    trace_sequence,
    trace_sequences,
)

from .packings import equilibrium_forces, slope_lattice, state_from_pairs

R = 0.1
CIRCLES = [((3.8, 10.8), 7.8), ((4.0, 9.4), 6.4), ((5.0, 12.0), 8.0), ((6.0, 10.0), 4.0),
           ((3.0, 12.5), 9.8)]  # the paper's sample and Janbu circles, face, shallow, base
FIXTURE = Path(__file__).resolve().parents[1] / "data" / "slope_small.h5"


@pytest.fixture(scope="module")
def lattice():
    """The paper slope filled with a hex lattice (~3,100 disks), statically admissible forces."""
    state, scene = slope_lattice(R)
    equilibrium_forces(state, support=state.xy[:, 1] < scene.base + 1.5 * R)
    return state, scene, VoidCells().build(state)


def circles(scene, specs=CIRCLES):
    return [geoslope.CircularSurface(c, r, scene.facing) for c, r in specs]


def bed_on_mass_force(state, seq) -> np.ndarray:
    """(K, 2) force of the bed particle on the mass particle of each crossed contact (N)."""
    f = geoslope.contact_force_vectors(state)[seq.contacts]  # on j from i
    return f * np.where(state.j[seq.contacts] == seq.mass_particle, 1.0, -1.0)[:, None]


def moments(state, seq, surface) -> tuple[float, float]:
    """(sum E1 over the sequence, driving moment of the mass's weight about the centre)."""
    s, _, arm = surface.frame(state.point[seq.contacts])
    e1 = -(bed_on_mass_force(state, seq) * s).sum(axis=1) * arm
    m = seq.in_mass
    sw, _, aw = surface.frame(state.xy[m])
    return float(e1.sum()), float(((state.weight[m] * sw).sum(axis=1) * aw).sum())


def check_partition(state, graph, seq) -> None:
    """No graph contact joins mass to bed except the crossed ones; each crossed one does."""
    c = graph.edge_contact
    split = seq.in_mass[state.i[c]] != seq.in_mass[state.j[c]]
    assert set(c[split].tolist()) == set(seq.contacts.tolist())
    assert seq.in_mass[seq.mass_particle].all()
    other = np.where(state.i[seq.contacts] == seq.mass_particle, state.j[seq.contacts],
                     state.i[seq.contacts])
    assert not seq.in_mass[other].any()


def test_sequences_are_dual_paths_outside_to_outside(lattice):
    state, scene, graph = lattice
    for surface, seq in zip(circles(scene), trace_sequences(graph, state, scene,
                                                            circles(scene)), strict=True):
        assert seq.valid, seq.reason
        v, e = seq.vertices, seq.edges
        assert v[0] == v[-1] == geoslope.OUTSIDE and np.all(v[1:-1] != geoslope.OUTSIDE)
        ends = np.sort(graph.edge_vertices[e], axis=1)
        np.testing.assert_array_equal(ends, np.sort(np.stack([v[:-1], v[1:]], axis=1), axis=1))
        assert len(np.unique(v[1:-1])) == len(v) - 2  # a simple path
        np.testing.assert_array_equal(seq.contacts, graph.edge_contact[e])
        # ordered crest -> toe, and never farther from the surface than the band
        crest, toe = surface.ground_crossings(scene)
        p = state.point[seq.contacts]
        assert np.hypot(*(p[0] - crest)) < np.hypot(*(p[0] - toe))
        assert np.hypot(*(p[-1] - toe)) < np.hypot(*(p[-1] - crest))
        assert np.abs(surface.signed_distance(p)).max() <= 3.0 * R + 1e-12


def test_partition_and_mass_follow_the_circle(lattice):
    state, scene, graph = lattice
    below = scene.below_ground(state.xy)
    for surface, seq in zip(circles(scene), trace_sequences(graph, state, scene,
                                                            circles(scene)), strict=True):
        check_partition(state, graph, seq)
        d = surface.signed_distance(state.xy)
        band = 3.0 * R
        assert seq.in_mass[(d < -band) & below].all()  # deep inside: in the mass
        assert not seq.in_mass[d > band].any()  # outside the circle: in the bed
        # the path hugs the surface: the mass is the circle's to within a few percent
        inside = ((d < 0) & below).sum()
        assert abs(seq.in_mass.sum() - inside) < 0.05 * inside


def test_sum_e1_equals_weight_moment_on_admissible_forces(lattice):
    state, scene, graph = lattice
    for surface, seq in zip(circles(scene), trace_sequences(graph, state, scene,
                                                            circles(scene)), strict=True):
        e1, drive = moments(state, seq, surface)
        assert drive > 0
        assert e1 == pytest.approx(drive, rel=1e-8)


def test_slope_facing_plus_x_puts_the_mass_on_the_left_of_the_path():
    scene = geoslope.slope_scene(facing=1, toe=(12.0, 3.0))
    state, scene = slope_lattice(R, scene)
    equilibrium_forces(state, support=state.xy[:, 1] < scene.base + 1.5 * R)
    graph = VoidCells().build(state)
    mirrored = circles(scene, [((16.0 - c[0], c[1]), r) for c, r in CIRCLES[:3]])
    for surface, seq in zip(mirrored, trace_sequences(graph, state, scene, mirrored),
                            strict=True):
        assert seq.valid, seq.reason
        check_partition(state, graph, seq)
        assert surface.signed_distance(state.xy[seq.in_mass]).max() < 0.3
        e1, drive = moments(state, seq, surface)
        assert drive > 0 and e1 == pytest.approx(drive, rel=1e-8)


def test_invalid_surfaces_are_flagged(lattice):
    state, scene, graph = lattice
    air = geoslope.CircularSurface((8.0, 12.0), 2.0)
    seq = trace_sequence(graph, state, scene, air)
    assert not seq.valid and "ground" in seq.reason and seq.in_mass.shape == (state.n_particles,)
    # a point wall on a particle deep inside the mass of the first circle
    surface = circles(scene)[0]
    p = int(np.argmin(np.hypot(*(state.xy - [6.0, 5.5]).T)))
    touching = state.xy[p] + [0.0, -R]
    walled = state_from_pairs(state.xy, state.radius, 1e-6 * R,
                              walls=geoslope.Walls(segments=[[touching, touching]],
                                                   force=np.zeros((1, 2))))
    seq = trace_sequence(VoidCells().build(walled), walled, scene, surface)
    assert not seq.valid and "wall" in seq.reason


def test_a_gap_across_the_slope_leaves_no_path_in_the_band(lattice):
    state, scene, _ = lattice
    keep = ~((state.xy[:, 0] > 6.0) & (state.xy[:, 0] < 6.3))
    cut = state_from_pairs(state.xy[keep], state.radius[keep], 1e-6 * R, walls=state.walls)
    seq = trace_sequence(VoidCells().build(cut), cut, scene, circles(scene)[0])
    assert not seq.valid and "band" in seq.reason
    assert not seq.in_mass.any() and len(seq) == 0


def test_tracer_rejects_bad_input(lattice):
    state, scene, graph = lattice
    with pytest.raises(ValueError, match="band"):
        SequenceTracer(graph, state, scene, settings=SequencesConfig(band=0.0))
    with pytest.raises(ValueError, match="contact_edge"):
        SequenceTracer(graph, state.subset_contacts(np.arange(10)), scene)


@pytest.mark.skipif(not FIXTURE.exists(), reason="tests/data/slope_small.h5 not there yet")
def test_sum_e1_equals_weight_moment_on_settled_dem_packing():
    from geoslope_surfaces.plugin import Circular

    state = geoslope.ParticleState.load(FIXTURE)
    # the fixture's scene, from tests/data/slope_small.yaml
    scene = geoslope.slope_scene(height=2.0, angle=60.0, toe=(1.5, 1.0), width=9.0, base=0.0)
    graph = VoidCells().build(state)
    gen = Circular(Circular.Params(centers={"x": [1.0, 3.0, 0.5], "y": [3.5, 6.0, 0.5]},
                                   radii={"through_toe": True, "extra": 4, "step": 0.3}))
    surfaces = gen.generate(scene, state)
    seqs = trace_sequences(graph, state, scene, surfaces)
    checked = 0
    for surface, seq in zip(surfaces, seqs, strict=True):
        if not seq.valid:
            continue
        check_partition(state, graph, seq)
        e1, drive = moments(state, seq, surface)
        assert e1 == pytest.approx(drive, rel=0.02), (surface, e1, drive)
        checked += 1
    assert checked >= 0.9 * len(surfaces) >= 50


def test_polyline_sequences_partition_cleanly(lattice):
    from geoslope_surfaces.polyline import Polyline

    state, scene, graph = lattice
    surfaces = Polyline(Polyline.Params(count=20, seed=1)).generate(scene, state)
    seqs = trace_sequences(graph, state, scene, surfaces)
    assert sum(q.valid for q in seqs) >= 18
    for surface, seq in zip(surfaces, seqs, strict=True):
        if seq.valid:
            check_partition(state, graph, seq)
            d = surface.signed_distance(state.xy)
            assert seq.in_mass[(d < -3 * R) & scene.below_ground(state.xy)].all()
            assert not seq.in_mass[d > 3 * R].any()


def test_packing_below_the_scene_ground_is_reported(lattice, caplog):
    from geoslope.method.path_search import ground_misfit

    state, scene, graph = lattice
    tracer = SequenceTracer(graph, state, scene)
    gap, _ = ground_misfit(tracer.point[tracer.outer_edges], scene, R, 3 * R)
    assert gap < 3 * R  # the lattice fills the scene to within a radius or two
    high = geoslope.slope_scene(height=7.0)  # a crest 1 m above the packing's top
    with caplog.at_level("WARNING"):
        tracer = SequenceTracer(graph, state, high)
    assert "from the scene's ground" in caplog.text
    gap, x = ground_misfit(tracer.point[tracer.outer_edges], high, R, 3 * R)
    assert gap == pytest.approx(1.0, abs=3 * R) and x > high.crest[0]
    seq = tracer.trace(geoslope.CircularSurface((3.8, 11.8), 8.8))
    assert not seq.valid and "crest-side" in seq.reason


class _AnyCurve(geoslope.SlipSurface):
    """A circle seen only through the generic SlipSurface interface (no circle fast path)."""

    def __init__(self, circle: geoslope.CircularSurface) -> None:
        self.circle = circle

    def signed_distance(self, p):
        return self.circle.signed_distance(p)

    def sample(self, n=200):
        return self.circle.sample(n)


def test_circle_fast_path_gives_the_generic_sequences():
    state = geoslope.ParticleState.load(FIXTURE)
    scene = geoslope.slope_scene(height=2.0, angle=60.0, toe=(1.5, 1.0), width=9.0, base=0.0)
    graph = VoidCells().build(state)
    specs = [((x, y), r) for x in (0.5, 1.5, 2.5) for y in (3.0, 4.0) for r in (2.5, 3.0, 3.5)]
    fast = trace_sequences(graph, state, scene, circles(scene, specs))
    slow = trace_sequences(graph, state, scene, [_AnyCurve(c) for c in circles(scene, specs)])
    assert sum(s.valid for s in fast) >= 5
    for a, b in zip(fast, slow, strict=True):
        assert (a.valid, a.reason) == (b.valid, b.reason)
        for name in ("vertices", "edges", "contacts", "mass_particle", "in_mass"):
            assert np.array_equal(getattr(a, name), getattr(b, name)), name


@pytest.mark.skipif(not FIXTURE.exists(), reason="tests/data/slope_small.h5 not there yet")
def test_a_detached_cluster_in_the_sliding_mass_is_not_scored():
    """Cut every contact across one circle: the block inside it hangs on nothing. A surface
    whose mass holds it is invalid with that reason, never scored; intact, it is valid."""
    from geoslope.method.path_search import detached_particles, particles_touching_walls

    state = geoslope.ParticleState.load(FIXTURE)
    scene = geoslope.slope_scene(height=2.0, angle=60.0, toe=(1.5, 1.0), width=9.0, base=0.0)
    centre, radius = np.array([1.5, 3.75]), 3.0
    inside = np.hypot(*(state.xy - centre).T) < radius
    cut = state.subset_contacts(np.flatnonzero(inside[state.i] == inside[state.j]))
    anchored = particles_touching_walls(cut, 1e-3 * float(cut.radius.mean()))
    detached = detached_particles(cut, anchored)
    block = inside & (np.bincount(np.r_[cut.i, cut.j], minlength=cut.n_particles) > 0)
    np.testing.assert_array_equal(detached, block)
    assert not detached_particles(state, anchored).any()
    surface = geoslope.CircularSurface((1.5, 3.75), 2.7)
    assert trace_sequence(VoidCells().build(state), state, scene, surface).valid
    seq = trace_sequence(VoidCells().build(cut), cut, scene, surface)
    assert not seq.valid and "detached" in seq.reason


@pytest.mark.skipif(not FIXTURE.exists(), reason="tests/data/slope_small.h5 not there yet")
def test_rattlers_in_the_sliding_mass_are_counted_and_past_the_tolerance_not_scored():
    """Strip every contact of a patch of particles inside the mass: they become rattlers,
    whose weight no contact force carries. ΣE1 then misses exactly their weight's moment;
    past `rattler_weight` the surface is invalid with that reason, below it is scored."""
    from geoslope.method.path_search import rattlers

    state = geoslope.ParticleState.load(FIXTURE)
    scene = geoslope.slope_scene(height=2.0, angle=60.0, toe=(1.5, 1.0), width=9.0, base=0.0)
    surface = geoslope.CircularSurface((1.5, 3.75), 2.7)
    graph = VoidCells().build(state)
    intact = trace_sequence(graph, state, scene, surface)
    assert intact.valid and not rattlers(state).any()
    patch = np.flatnonzero(intact.in_mass)[::9][:25]
    lone = np.isin(state.i, patch) | np.isin(state.j, patch)
    holed = state.subset_contacts(np.flatnonzero(~lone))
    np.testing.assert_array_equal(np.flatnonzero(rattlers(holed)), np.sort(patch))
    share = holed.mass[patch].sum() / holed.mass[intact.in_mass].sum()  # patch in the mass
    assert 0.01 < share < 0.2
    graph = VoidCells().build(holed)
    strict = trace_sequences(graph, holed, scene, [surface],
                             settings=SequencesConfig(rattler_weight=share / 2))[0]
    assert not strict.valid and "rattlers" in strict.reason
    loose = trace_sequences(graph, holed, scene, [surface],
                            settings=SequencesConfig(rattler_weight=2 * share))[0]
    # no contact joins a rattler to the mass: the flood fill leaves it out, and with it
    # its weight, which no crossed contact carries
    assert loose.valid and not loose.in_mass[patch].any()


@pytest.mark.skipif(not FIXTURE.exists(), reason="tests/data/slope_small.h5 not there yet")
def test_a_cluster_floating_inside_the_mass_is_found_though_the_flood_fill_misses_it():
    """Cut the contacts around a small block deep in the mass: no contact joins it to the
    mass, so the flood fill leaves it out, yet it lies inside the surface and no force
    carries it. The surface is invalid ("detached"), not scored without its weight."""
    from geoslope.method.path_search import rattlers

    state = geoslope.ParticleState.load(FIXTURE)
    scene = geoslope.slope_scene(height=2.0, angle=60.0, toe=(1.5, 1.0), width=9.0, base=0.0)
    surface = geoslope.CircularSurface((1.5, 3.75), 2.7)
    intact = trace_sequence(VoidCells().build(state), state, scene, surface)
    middle = state.xy[intact.in_mass].mean(axis=0)
    block = np.hypot(*(state.xy - middle).T) < 0.2
    cut = state.subset_contacts(np.flatnonzero(block[state.i] == block[state.j]))
    assert block.sum() >= 3 and not rattlers(cut).any()
    seq = trace_sequence(VoidCells().build(cut), cut, scene, surface)
    assert not seq.valid and "detached" in seq.reason
