"""The `liggghts` source on the committed LIGGGHTS fixture: conventions, physics, errors."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
from geoslope_liggghts.convert import touching_walls

from geoslope.method.bond_strength import length_per_crossed_contact

from .conftest import CED, DATA, KN, RHO, RMAX, RMIN, frames, load, write_frames

PAIR_KW = ["id", "force", "contactArea", "delta", "contactPoint"]


def _pairs_last():
    return np.loadtxt(frames(DATA / "pairs.dump")[-1][9:])


def _atoms_last():
    return np.loadtxt(frames(DATA / "atoms.dump")[-1][9:])


def test_particles_match_the_atom_dump(fixture_state):
    a = _atoms_last()
    order = np.argsort(a[:, 0])
    s = fixture_state
    assert s.n_particles == len(a)
    np.testing.assert_array_equal(s.radius, a[order, 12])
    np.testing.assert_array_equal(s.xy, a[order][:, 2:4])
    assert RMIN <= s.radius.min() and s.radius.max() <= RMAX
    # LIGGGHTS 'dimension 2' mass is a 1 m thick disk: rho pi r^2 (to %g precision)
    np.testing.assert_allclose(s.mass, RHO * np.pi * s.radius ** 2, rtol=2e-5)
    assert s.provenance["units"] == "si" and s.provenance["dimension"] == 2


def test_liggghts_warnings_are_carried_and_printed(caplog):
    """log.liggghts's own WARNING (the contact model is not whitelisted) reaches the provenance
    and the log, with its line."""
    with caplog.at_level("WARNING", logger="geoslope"):
        s = load()
    (warning,) = s.provenance["liggghts_warnings"]
    assert warning.startswith("line 137: The contact model you specified is not located in "
                              "any whitelist. Because of this")
    assert "LIGGGHTS warned: line 137: The contact model" in caplog.text


def test_normal_force_is_compression_positive_and_follows_the_contact_law(fixture_state):
    """Hooke/stiffness + sjkr at rest: fn = kn delta - ced * contactArea, > 0 in compression."""
    p = _pairs_last()
    law = KN * p[:, 7] - CED * p[:, 6]
    s = fixture_state
    assert np.all(s.i < s.j) and s.n_contacts == len(p)
    assert np.median(np.abs(s.fn - law) / np.abs(law)) < 1e-3
    assert np.all(s.fn[p[:, 7] > 1e-5] > 0)
    np.testing.assert_allclose(np.linalg.norm(s.normal, axis=1), 1.0, atol=1e-12)
    # the contact point lies on the centre line, inside both disks
    d_i = np.linalg.norm(s.point - s.xy[s.i], axis=1)
    d_j = np.linalg.norm(s.point - s.xy[s.j], axis=1)
    assert np.all(d_i < s.radius[s.i] * 1.01) and np.all(d_j < s.radius[s.j] * 1.01)


def test_settled_particles_balance_their_weight(fixture_state):
    """Sum of contact forces + weight ~ 0 for particles off the walls (checks fn and fs signs)."""
    s = fixture_state
    free = (touching_walls(s.xy, s.radius, s.walls) < 0) & (
        np.bincount(np.r_[s.i, s.j], minlength=s.n_particles) > 0)
    residual = np.linalg.norm(s.contact_force_sum() + s.weight, axis=1)
    weight = np.linalg.norm(s.weight, axis=1)
    assert free.sum() > 0.6 * s.n_particles
    assert np.median(residual[free] / weight[free]) < 0.05
    # flipping the shear sign breaks the balance: the check can fail
    flipped = s.subset_contacts(np.arange(s.n_contacts))
    flipped.fs = -flipped.fs
    bad = np.linalg.norm(flipped.contact_force_sum() + s.weight, axis=1)
    assert np.median(bad[free] / weight[free]) > 0.05


def test_base_reaction_equals_the_weight(fixture_state):
    s = fixture_state
    walls = dict(zip(s.walls.names, s.walls.force, strict=True))
    total_weight = s.weight.sum(axis=0)
    assert s.walls.names == ["base", "left", "right"]
    assert walls["base"][1] == pytest.approx(total_weight[1], rel=0.02)
    # smooth side walls carry no vertical load; they are pushed outwards
    assert abs(walls["left"][1]) < 0.01 * abs(total_weight[1]) and walls["left"][0] < 0
    assert walls["right"][0] > 0
    assert s.provenance["wall_forces"].startswith("reconstructed")


def test_rattlers_are_the_atoms_without_pair_entries(fixture_state):
    p = _pairs_last()
    a = _atoms_last()
    loose = set(a[:, 0].astype(int)) - set(p[:, 0].astype(int)) - set(p[:, 1].astype(int))
    assert fixture_state.provenance["rattlers"] == len(loose)


def test_cohesion_bond_rule(fixture_state):
    s = fixture_state
    c = 20e3
    ell = length_per_crossed_contact(s, seed=1)
    assert np.all(s.bonded)
    np.testing.assert_allclose(s.nbs, c * s.thickness * ell)
    np.testing.assert_array_equal(s.sbs, s.nbs)
    assert s.provenance["bond_rule"] == "cohesion" and s.provenance["ell"] == pytest.approx(ell)
    assert RMIN < ell < 4 * RMAX  # about one contact per particle diameter along a line


def test_given_and_no_bonds():
    s = load(bonds="given", nbs=100.0, sbs=50.0)
    assert np.all(s.bonded) and np.all(s.nbs == 100.0) and np.all(s.sbs == 50.0)
    s = load(bonds="none")
    assert not s.bonded.any() and not s.nbs.any()
    with pytest.raises(ValueError, match="'given' needs both nbs and sbs"):
        load(bonds="given", nbs=1.0)
    with pytest.raises(ValueError, match="only used with bonds: given"):
        load(sbs=1.0)


def test_permuted_and_gzipped_inputs_give_the_same_state(fixture_state):
    for kw in ({"atoms": DATA / "atoms_permuted.dump"},
               {"atoms": DATA / "atoms.dump.gz", "pairs": DATA / "pairs.dump.gz",
                "script": DATA / "log.liggghts"}):
        s = load(**kw)
        np.testing.assert_array_equal(s.xy, fixture_state.xy)
        np.testing.assert_array_equal(s.i, fixture_state.i)
        np.testing.assert_allclose(s.fn, fixture_state.fn, rtol=1e-12)


def test_an_earlier_frame_is_less_settled(fixture_state):
    first = int(frames(DATA / "atoms.dump")[0][1])
    s = load(timestep=first)
    assert s.provenance["timestep"] == first < fixture_state.provenance["timestep"]
    assert not np.array_equal(s.xy, fixture_state.xy)


def test_xz_plane_maps_z_to_y(tmp_path, fixture_state):
    """Swap y and z in both dumps: imported in the xz plane it is the same packing."""
    atoms = frames(DATA / "atoms.dump")[-1]
    cols = atoms[8].split()[2:]
    swap = {"y": "z", "z": "y", "vy": "vz", "vz": "vy", "fy": "fz", "fz": "fy"}
    atoms[8] = "ITEM: ATOMS " + " ".join(swap.get(c, c) for c in cols)
    atoms[6], atoms[7] = atoms[7], atoms[6]
    pairs = frames(DATA / "pairs.dump")[-1]
    rows = np.loadtxt(pairs[9:])
    rows[:, [4, 5]] = rows[:, [5, 4]]
    rows[:, [9, 10]] = rows[:, [10, 9]]
    pairs[9:] = [" ".join(f"{v:.9g}" for v in r) for r in rows]
    write_frames(tmp_path / "a.dump", [atoms])
    write_frames(tmp_path / "p.dump", [pairs])
    s = load(atoms=tmp_path / "a.dump", pairs=tmp_path / "p.dump", plane="xz",
             pair_keywords=PAIR_KW, gravity=(0.0, -9.81))
    np.testing.assert_array_equal(s.xy, fixture_state.xy)
    np.testing.assert_allclose(s.fn, fixture_state.fn, rtol=1e-9)
    np.testing.assert_allclose(s.fs, fixture_state.fs, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(s.walls.force, fixture_state.walls.force, rtol=1e-6)


def test_mass_from_density_when_the_dump_has_none(tmp_path, fixture_state):
    atoms = frames(DATA / "atoms.dump")[-1]
    cols = atoms[8].split()[2:]
    k = cols.index("mass")
    atoms[8] = "ITEM: ATOMS " + " ".join(c for c in cols if c != "mass")
    atoms[9:] = [" ".join(v for n, v in enumerate(r.split()) if n != k) for r in atoms[9:]]
    write_frames(tmp_path / "atoms.dump", [atoms])
    shutil.copy(DATA / "pairs.dump", tmp_path / "pairs.dump")
    with pytest.raises(ValueError, match=r"atoms.dump: no 'mass' column \(line 9\); add mass"):
        load(atoms=tmp_path / "atoms.dump", script=DATA / "log.liggghts")
    s = load(atoms=tmp_path / "atoms.dump", script=DATA / "log.liggghts", density=RHO)
    np.testing.assert_allclose(s.mass, fixture_state.mass, rtol=2e-5)


def test_duplicate_pair_entries_are_kept_once(tmp_path, fixture_state):
    """With MPI a pair can be listed by two ranks, possibly with id1 and id2 swapped."""
    pairs = frames(DATA / "pairs.dump")[-1]
    r = pairs[12].split()
    r[0], r[1] = r[1], r[0]
    r[3:6] = [f"{-float(v):g}" for v in r[3:6]]
    pairs.append(" ".join(r))
    pairs[3] = str(int(pairs[3]) + 1)
    write_frames(tmp_path / "pairs.dump", [pairs])
    shutil.copy(DATA / "atoms.dump", tmp_path / "atoms.dump")
    s = load(atoms=tmp_path / "atoms.dump", pairs=tmp_path / "pairs.dump", pair_keywords=PAIR_KW)
    assert s.provenance["duplicate_pair_entries"] == 1
    np.testing.assert_array_equal(s.fn, fixture_state.fn)


def test_keywords_inferred_from_the_log_or_refused(copy_dir):
    assert load().provenance["pair_keywords"] == PAIR_KW
    with pytest.raises(ValueError, match=r"cannot tell what the 11 columns of compute pgl are "
                                         r"\(no log.liggghts or single in.\* file next to"):
        load(atoms=copy_dir / "atoms.dump", pairs=copy_dir / "pairs.dump")
    with pytest.raises(ValueError, match=r"line \d+: the pair/gran/local keywords id force give 6 "
                                         r"columns, the header has 11"):
        load(atoms=copy_dir / "atoms.dump", pairs=copy_dir / "pairs.dump",
             pair_keywords=["force", "id"])
    with pytest.raises(ValueError, match=r"unknown keyword\(s\) \['forces'\]"):
        load(pair_keywords=["id", "forces"])
    script = copy_dir / "in.test"
    script.write_text("units lj\ncompute pgl all pair/gran/local id force contactArea delta "
                      "contactPoint\n")
    with pytest.raises(ValueError, match=r"in.test: 'units lj': the importer expects 'units si'"):
        load(atoms=copy_dir / "atoms.dump", pairs=copy_dir / "pairs.dump")
    script.write_text("compute pgl all pair/gran/local contactPoint delta id force contactArea\n"
                      "fix g all gravity 9.81 vector 0 0 -1\n")
    s = load(atoms=copy_dir / "atoms.dump", pairs=copy_dir / "pairs.dump")
    assert s.provenance["pair_keywords_from"].startswith("compute pgl in")
    np.testing.assert_allclose(s.gravity, [0.0, 0.0])  # gravity along z is out of the xy plane


def test_out_of_plane_spread_is_refused(tmp_path):
    atoms = frames(DATA / "atoms.dump")[-1]
    zcol = atoms[8].split()[2:].index("z")
    row = atoms[20].split()
    row[zcol] = "0.02"
    atoms[20] = " ".join(row)
    write_frames(tmp_path / "atoms.dump", [atoms])
    with pytest.raises(ValueError, match=r"not a quasi-2D packing in the xy plane: the z "
                                         r"coordinates spread over 0.02 m .* tolerance = 0.003"):
        load(atoms=tmp_path / "atoms.dump", script=DATA / "log.liggghts")
    s = load(atoms=tmp_path / "atoms.dump", script=DATA / "log.liggghts", tolerance=0.05)
    assert s.n_particles == len(atoms) - 9


def test_pair_ids_missing_from_the_atom_dump(tmp_path):
    atoms = frames(DATA / "atoms.dump")[-1]
    pair_frames = frames(DATA / "pairs.dump")
    line = sum(len(f) for f in pair_frames[:-1]) + 10
    gone = pair_frames[-1][9].split()[0]
    kept = [r for r in atoms[9:] if r.split()[0] != gone]
    atoms = atoms[:9] + kept
    atoms[3] = str(len(kept))
    write_frames(tmp_path / "atoms.dump", [atoms])
    with pytest.raises(ValueError, match=rf"pairs.dump: line {line}: atom id {gone} is not in the "
                                         r"atom dump .*atoms.dump \(time step \d+\)"):
        load(atoms=tmp_path / "atoms.dump", script=DATA / "log.liggghts")


def test_mismatched_timesteps(tmp_path):
    atoms = frames(DATA / "atoms.dump")
    atoms[-1][1] = "999999"
    write_frames(tmp_path / "atoms.dump", atoms)
    with pytest.raises(ValueError, match=r"mismatched time steps: .*atoms.dump: line \d+: frame "
                                         r"at time step 999999, but .*pairs.dump: no frame at "
                                         r"time step 999999"):
        load(atoms=tmp_path / "atoms.dump", script=DATA / "log.liggghts")


def test_missing_column_and_duplicate_id(tmp_path):
    atoms = frames(DATA / "atoms.dump")[-1]
    atoms[8] = atoms[8].replace("radius", "rad")
    write_frames(tmp_path / "atoms.dump", [atoms])
    with pytest.raises(ValueError, match=r"atoms.dump: no column 'radius' in the header "
                                         r"\(line 9\)"):
        load(atoms=tmp_path / "atoms.dump", script=DATA / "log.liggghts")
    atoms = frames(DATA / "atoms.dump")[-1]
    atoms[12] = atoms[10]
    write_frames(tmp_path / "atoms.dump", [atoms])
    with pytest.raises(ValueError, match=r"lines 11 and 13: atom id \d+ appears twice"):
        load(atoms=tmp_path / "atoms.dump", script=DATA / "log.liggghts")


def test_study_section_validation_reports_missing_files(tmp_path):
    from geoslope.study.config import StudyError, parse_study

    text = "source: {plugin: liggghts, atoms: nope.dump, pairs: nope2.dump, plane: xw}\n"
    with pytest.raises(StudyError) as err:
        parse_study(text, tmp_path / "s.yaml")
    msg = str(err.value)
    assert "source.atoms" in msg and "no such file" in msg and "source.plane" in msg


def test_contact_point_from_delta_without_contact_point_column(tmp_path, fixture_state):
    """Without contactPoint the point is rebuilt mid-overlap on the centre line, as LIGGGHTS'."""
    pairs = frames(DATA / "pairs.dump")[-1]
    pairs[8] = "ITEM: ENTRIES " + " ".join(f"c_pgl[{k}]" for k in range(1, 9))
    pairs[9:] = [" ".join(r.split()[:8]) for r in pairs[9:]]
    write_frames(tmp_path / "pairs.dump", [pairs])
    s = load(pairs=tmp_path / "pairs.dump", pair_keywords=["id", "force", "contactArea", "delta"])
    gap = np.linalg.norm(s.point - fixture_state.point, axis=1)
    assert np.max(gap) < 1e-3 * s.radius.min()


def test_given_walls_and_no_walls(fixture_state):
    base = fixture_state.walls.segments[0].tolist()
    s = load(walls=[{"name": "floor", "segment": base}])
    assert s.walls.names == ["floor"]
    # the side walls are smooth: the floor alone gets the base's vertical reaction
    assert s.walls.force[0, 1] == pytest.approx(fixture_state.walls.force[0, 1], rel=1e-9)
    assert s.provenance["walls"] == "given"
    s = load(walls="none")
    assert len(s.walls.segments) == 0 and s.provenance["walls"] == "none"
