"""Typed derived studies (`Study.derive`): key path -> Python value, validated as a study file."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from geoslope.study.config import StudyError, load_study, parse_study, set_item
from geoslope.study.sweep import resolved_config

STUDY = """
title: a study to derive from
seed: 1
scene: {height: 2.0, angle: 60.0, toe: [1.5, 1.0], width: 9.0, base: 0.0}
source: {plugin: numba-dem, rmin: 0.05, rmax: 0.1, bond_factor: 3.0, tolerance: 1.0e-3}
surfaces:
  plugin: circular
  centers: {x: [0.5, 3.0, 0.25], y: [3.0, 5.0, 0.25]}
  radii: {through_toe: true, extra: 6, step: 0.15}
references:
  - {plugin: bishop}
outputs: {dir: out, figures: false, overlay: bishop}
"""

CHANGES = {
    "scene.ground": [[0.0, 1.0], [1.5, 1.0], [2.65, 3.0], [6.0, 3.0]],
    "source.rmin": 0.04,
    "references.0.grid_nx": 5,
    "references.1": {"plugin": "spencer", "grid_ny": 7},  # one past the end: appended
    "references.1.n_radii": 4,  # into the item appended just before
    "outputs.overlay": None,
    "planner.fs_window": 0.05,
}
SET = ["scene.ground=[[0.0, 1.0], [1.5, 1.0], [2.65, 3.0], [6.0, 3.0]]", "source.rmin=0.04",
       "references.0.grid_nx=5", "references.1={plugin: spencer, grid_ny: 7}",
       "references.1.n_radii=4", "outputs.overlay=null", "planner.fs_window=0.05"]


@pytest.fixture
def path(tmp_path):
    p = tmp_path / "study.yaml"
    p.write_text(STUDY)
    return p


def _same(a, b) -> None:
    assert a.config.model_dump() == b.config.model_dump()
    assert resolved_config(a) == resolved_config(b)
    assert np.array_equal(a.scene.ground, b.scene.ground)
    assert [r.params for r in a.references] == [r.params for r in b.references]
    assert (a.text, a.path) == (b.text, b.path)


def test_derive_is_the_study_of_the_equivalent_set_items(path):
    study = load_study(path)
    derived = study.derive(CHANGES)
    _same(derived, load_study(path, SET))
    assert derived.source.params.rmin == 0.04 and derived.scene.xmax == 6.0
    assert [r.name for r in derived.references] == ["bishop", "spencer"]
    assert derived.references[1].params.n_radii == 4
    assert derived.config.outputs.dir == path.parent / "out"  # relative to the study file
    assert derived.changes == list(CHANGES.items())
    assert [set_item(k, v) for k, v in CHANGES.items()][1] == "source.rmin=0.04"


def test_derive_applies_after_the_study_overrides_and_composes(path):
    with_set = load_study(path, ["scene.height=2.5", "source.rmin=0.06"])
    derived = with_set.derive({"source.rmin": 0.04}).derive({"references.0.grid_nx": 5})
    _same(derived, load_study(path, ["scene.height=2.5", "source.rmin=0.06",
                                     "source.rmin=0.04", "references.0.grid_nx=5"]))
    assert derived.overrides == ["scene.height=2.5", "source.rmin=0.06"]
    assert derived.config.scene.height == 2.5 and derived.source.params.rmin == 0.04


def test_derive_leaves_the_original_and_the_given_values_alone(path):
    study = load_study(path)
    before = copy.deepcopy(study.config.model_dump())
    ground = study.scene.ground.copy()
    changes = copy.deepcopy(CHANGES)
    derived = study.derive(changes)
    assert study.config.model_dump() == before
    assert np.array_equal(study.scene.ground, ground) and study.changes == []
    assert [r.name for r in study.references] == ["bishop"]
    assert changes == CHANGES
    changes["scene.ground"][0][1] = 99.0  # the caller's value changed afterwards
    changes["references.1"]["plugin"] = "janbu"
    assert derived.changes == list(CHANGES.items())
    assert derived.derive({}).config.scene.ground[0] == (0.0, 1.0)
    assert [r.name for r in derived.derive({}).references] == ["bishop", "spencer"]


@pytest.mark.parametrize("key, value, says", [
    ("scene.height", -3, "greater than 0"),
    ("source.rmin", "fine", "valid number"),
    ("references.0.colour", "red", "unknown key"),
    ("scene.height.x", 1, "scene.height is 2.0, not a section"),
    ("references.5", {"plugin": "bishop"}, "expected an index 0..1"),
    ("planner.fs_window", 0, "greater than 0"),
])
def test_a_bad_value_is_the_study_error_of_the_set_item_naming_the_key(path, key, value,
                                                                       says):
    study = load_study(path)
    with pytest.raises(StudyError) as derived:
        study.derive({key: value})
    with pytest.raises(StudyError) as given:
        parse_study(study.text, study.path, [set_item(key, value)])
    assert derived.value.errors == given.value.errors
    where, message = derived.value.errors[0]
    assert key.split(".")[0] in where and says in message, derived.value.errors
    assert str(derived.value).startswith(f"{path}: ")


def test_errors_of_a_derived_study_are_located_at_the_change(path):
    derived = load_study(path).derive({"scene.ground": [[0.0, 1.0], [6.0, 3.0]]})
    err = derived.error([(("scene", "ground"), "too small")])
    assert err.errors == [("--set scene.ground=[[0.0, 1.0], [6.0, 3.0]]: scene.ground",
                           "too small")]
    assert derived.error([(("seed",), "bad")]).errors == [("line 3: seed", "bad")]
