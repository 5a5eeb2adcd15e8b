"""Named graph-method presets (`geoslope.roles.presets`, docs/method.md §5)."""

from __future__ import annotations

from pathlib import Path

import pytest

from geoslope.roles.presets import DEFAULT_METHOD, METHODS, with_method
from geoslope.study.config import StudyError, parse_study

DATA = Path(__file__).parents[1] / "data" / "slope_small.h5"
SOURCE = (f"source: {{plugin: state-file, path: {DATA}}}\n"
          "scene: {height: 2.0, angle: 60.0, toe: [1.5, 1.0], width: 9.0, base: 0.0}\n"
          "surfaces: {plugin: circular, centers: {x: [1.0, 2.0, 0.5], y: [3.0, 4.0, 0.5]},\n"
          "           radii: {through_toe: true}}\n")


def test_with_method_fills_merges_and_replaces():
    out = with_method({"weights": {"impact_factor": 3.0},
                       "criterion": {"plugin": "cut-through"}}, "paper")
    assert out["weights"] == {**METHODS["paper"]["weights"], "impact_factor": 3.0}
    assert out["criterion"] == {"plugin": "cut-through"}           # another plugin wins whole
    assert out["reduction"] == {"mode": "progressive"}
    assert out["softening"] == {"plugin": "none"}
    with pytest.raises(KeyError, match="choices: mohr-coulomb, paper"):
        with_method({}, "bishop")


def test_a_study_without_method_gets_the_default():
    study = parse_study(SOURCE)
    (main,) = study.variants
    preset = METHODS[DEFAULT_METHOD]
    assert main.weights.name == preset["weights"]["plugin"]
    assert main.criterion.name == preset["criterion"]["plugin"]
    assert main.reduction.mode == preset["reduction"]["mode"]


def test_variants_compare_methods_on_one_study():
    study = parse_study(SOURCE + "reduction: {stop: 3.0}\nvariants:\n"
                        "  - {name: literal, method: paper}\n"
                        "  - {name: fp, method: paper, reduction: {mode: fixed-point}}\n"
                        "  - {name: mc, method: mohr-coulomb, weights: {residual_cohesion: 0.5}}\n")
    literal, fp, mc = study.variants
    assert (literal.weights.name, literal.reduction.mode) == ("paper", "progressive")
    assert literal.reduction.stop == 3.0                            # the study's settings stay
    assert fp.reduction.mode == "fixed-point" and fp.criterion.name == "broken-fraction"
    assert mc.weights.params.residual_cohesion == 0.5 and mc.weights.load_passing == "run"


@pytest.mark.parametrize("text, where, what", [
    ("method: spline\n", "method", "unknown method 'spline'"),
    ("variants:\n  - {name: a, method: janbu}\n", "variants.0.method", "choices"),
    ("reduction: {mode: progressive}\n", "reduction.mode", "needs mode 'fixed-point'"),
    ("variants:\n  - {name: a, reduction: {step: -1}}\n", "variants.0.reduction.step",
     "greater than 0"),
])
def test_bad_methods_are_refused_by_key(text, where, what):
    with pytest.raises(StudyError) as err:
        parse_study(SOURCE + text)
    assert where in str(err.value) and what in str(err.value)
