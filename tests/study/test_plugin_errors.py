"""A plugin that fails or returns the wrong thing is named in the error, before any FS."""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pytest
from geoslope_criteria.plugin import BrokenFraction
from geoslope_weights.mohr_coulomb import MohrCoulombWeights

import geoslope
from geoslope.config import parse_study
from geoslope.study import analyse

from ..small_study import small_study

STUDY = small_study("outputs: {figures: false}\n")


@pytest.fixture(scope="module")
def traced():
    from geoslope.path_search import trace_sequences

    study = parse_study(STUDY)
    state = study.source.load(study.scene, 1)
    graph = study.graph.build(state)
    surfaces = study.surfaces.generate(study.scene, state)
    seqs = trace_sequences(graph, state, study.scene, surfaces)
    return study, state, graph, surfaces, seqs


def run(traced, variant):
    study, state, graph, surfaces, seqs = traced
    return analyse(variant, state, study.scene, surfaces, seqs, graph.n_vertices,
                   variant.reduction)


class Short(MohrCoulombWeights):
    name = "short"

    def weights(self, state, sequence, surface, scene):
        w = super().weights(state, sequence, surface, scene)
        return geoslope.EdgeWeights(w.e1[:-1], w.e2_pre[:-1], w.e2_post[:-1], w.e3[:-1])


class Raising(MohrCoulombWeights):
    name = "raising"

    def weights(self, state, sequence, surface, scene):
        raise ZeroDivisionError("no")


class Linear(geoslope.SofteningLaw):
    def ratio(self, damage):
        return 1.0 - 0.5 * np.asarray(damage)


class LinearSoftening(geoslope.SofteningModel):
    name = "linear"

    def law(self, tan_phi: float) -> geoslope.SofteningLaw:
        return Linear()


class Failing(BrokenFraction):
    name = "failing"

    def slid(self, e1, broken, load, capacity, ptr, factor):
        raise KeyError("boom")


@pytest.mark.parametrize("role, plugin, pattern", [
    ("weights", Short(), r"weights plugin 'short': weights\(\) on surface \d+ returned (\d+) "
                         r"edges for a sequence of (\d+) "),
    ("weights", Raising(), r"weights plugin 'raising' \(tests\.study\.test_plugin_errors\): "
                           r"weights\(\) on surface \d+ raised ZeroDivisionError: no"),
    ("softening", LinearSoftening(), r"softening plugin 'linear': law\(\) returned a Linear "
                                     r"that overrides ratio\(\)"),
    ("criterion", Failing(), r"criterion plugin 'failing' \(tests\.study\.test_plugin_errors\)"
                             r": slid\(\) at F = 0\.5 raised KeyError"),
])
def test_a_bad_plugin_is_named(traced, role, plugin, pattern):
    variant = dataclasses.replace(traced[0].variants[0], **{role: plugin})
    with pytest.raises(ValueError) as err:
        run(traced, variant)
    found = re.search(pattern, str(err.value))
    assert found, str(err.value)
    if found.groups():  # one edge short of the sequence
        assert int(found.group(1)) == int(found.group(2)) - 1


def test_good_plugins_still_score(traced):
    v = run(traced, traced[0].variants[0])
    assert math.isfinite(v.fs_min) and v.fs_min > 1.0
