"""Plugin discovery through entry points, failure isolation, a light import, a state round trip.

The core/plugin boundary is one row of the layer table (test_architecture.py).
"""

from __future__ import annotations

import subprocess
import sys

import h5py
import numpy as np
import pytest

from .conftest import run_cli


def test_third_party_plugin_is_listed_and_selectable(third_party, tmp_path):
    out = run_cli(["plugins"], site=third_party)
    assert out.returncode == 0, out.stderr
    assert "toy-circle" in out.stdout and "geoslope_toy 1.0" in out.stdout
    assert "toy-chord" in out.stdout
    study = tmp_path / "toy.yaml"
    study.write_text("surfaces: {plugin: toy-circle, radius: 6.4}\n"
                     "references: [{plugin: toy-chord, scale: 2.0}]\n"
                     "outputs: {dir: out, figures: false}\n")
    run = run_cli(["run", str(study)], site=third_party)
    assert run.returncode == 0, run.stderr
    with h5py.File(tmp_path / "out" / "results.h5") as h5:
        fs = h5["references/toy-chord/fs"][()]
        assert h5["surfaces/params"][0, 2] == 6.4
    # circle (4, 9.4), r 6.4: tangent to the ground at the toe (4, 3), leaves the crest
    # y = 9 at x = 4 + sqrt(6.4² - 0.4²); chord from the toe to there, by hand
    chord = np.hypot(np.sqrt(6.4**2 - 0.4**2), 6.0)
    assert fs.shape == (1,)
    assert fs[0] == pytest.approx(2.0 * 6.4 / chord, rel=5e-3)


def test_broken_plugin_is_reported_and_others_work(third_party):
    out = run_cli(["plugins"], site=third_party)
    assert out.returncode == 0
    assert "broken" in out.stdout and "this plugin is broken on purpose" in out.stdout
    assert "state-file" in out.stdout and "toy-circle" in out.stdout


def test_did_you_mean(third_party, tmp_path):
    study = tmp_path / "s.yaml"
    study.write_text("surfaces: {plugin: toy-circel}\n")
    out = run_cli(["validate", str(study)], site=third_party)
    assert out.returncode == 2
    assert "toy-circle" in out.stderr and "Did you mean" in out.stderr


def test_import_is_light():
    code = ("import sys, geoslope, geoslope.roles.registry, geoslope.study.config;"
            "geoslope.roles.registry.get_registry().index;"
            "print(sorted(m for m in ('numba', 'matplotlib') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]", f"import geoslope pulled in {out.stdout.strip()}"


def test_state_roundtrip(tmp_path):
    import geoslope

    rng = np.random.default_rng(3)
    s = geoslope.ParticleState(
        xy=rng.random((6, 2)), radius=rng.uniform(0.05, 0.1, 6), mass=rng.random(6),
        i=[0, 1, 2], j=[1, 3, 5], point=rng.random((3, 2)), normal=[[1, 0], [0, 1], [0.6, 0.8]],
        fn=[1.0, -2.0, 3.0], fs=[0.5, 0.1, -0.2], bonded=[True, False, True],
        nbs=[4.0, 4.0, 4.0], sbs=[4.0, 4.0, 4.0],
        walls=geoslope.Walls([[[0, 0], [1, 0]]], [[0.0, -3.0]], ["base"]),
        provenance={"source": "test", "seed": 3})
    s.save(tmp_path / "s.h5")
    t = geoslope.ParticleState.load(tmp_path / "s.h5")
    for name in ("xy", "radius", "mass", *geoslope.ParticleState.CONTACT_FIELDS):
        np.testing.assert_array_equal(getattr(s, name), getattr(t, name))
    assert t.walls.names == ["base"] and t.provenance["seed"] == 3
