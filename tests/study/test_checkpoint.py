"""A failure after the particle source loses no work: the packing is saved first."""

from __future__ import annotations

import numpy as np
import pytest

import geoslope
from geoslope.roles.registry import get_registry
from geoslope.study.config import parse_study
from geoslope.study.run import run_study

from .test_comparison import FIXTURE, STUDY


def test_packing_survives_a_failing_later_stage(tmp_path, monkeypatch):
    def broken_build(self, state):
        raise RuntimeError("graph stage crashed")

    monkeypatch.setattr(get_registry().get("graph", "void-cells"), "build", broken_build)
    checkpoint = tmp_path / "out" / "state.h5"
    with pytest.raises(ValueError, match=r"graph plugin 'void-cells' .*: build\(\) raised "
                                         "RuntimeError: graph stage crashed"):
        run_study(parse_study(STUDY), checkpoint=checkpoint)
    saved = geoslope.ParticleState.load(checkpoint)
    original = geoslope.ParticleState.load(FIXTURE)
    np.testing.assert_array_equal(saved.xy, original.xy)
    np.testing.assert_array_equal(saved.fn, original.fn)
    assert not (tmp_path / "out" / "results.h5").exists()
