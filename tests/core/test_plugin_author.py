"""The plugin author's contract (docs/plugin-authoring.md), tried with the third-party-style
plugins of `tests.core.author_plugins` on the small committed packing: surface kinds whose
geometry is checked where it is used, criteria that read packing fields, read-only inputs, a
built-in extended through the public API, `check_plugin` for kinds and with a run, references
that declare the kinds they take, and the `plugins` / `--params` / `show` commands."""

from __future__ import annotations

import logging
from importlib.metadata import EntryPoint
from pathlib import Path

import numpy as np
import pytest

import geoslope
from geoslope import cli
from geoslope.io.output import summary_table, write_outputs
from geoslope.model import slip_surface
from geoslope.roles import registry
from geoslope.study.calls import frozen
from geoslope.study.checks import preflight
from geoslope.study.config import StudyError, parse_study
from geoslope.study.run import run_study
from geoslope.testing import PluginContractError, check_plugin, private_imports

from ..small_study import SMALL, small_study
from . import author_plugins as ap

SCENE = {"height": 2.0, "angle": 60.0, "toe": [1.5, 1.0], "width": 9.0}
GRID = ("  centers: {x: [0.5, 3.0, 0.5], y: [3.0, 5.5, 0.5]}\n"
        "  radii: {through_toe: true, extra: 4, step: 0.3}\n")


@pytest.fixture
def authors(monkeypatch):
    """The process registry with the author's module registered by hand (no entry point)."""
    reg = registry.PluginRegistry()
    reg.register(ap, "author-plugins")
    monkeypatch.setattr(registry, "_REGISTRY", reg)
    return reg


def kind_study(kind: str, rest: str = "") -> str:
    """`small_study`'s circles, made by `KindCircles` as surfaces of `kind`."""
    head = small_study().split("surfaces:")[0]
    return head + f"surfaces:\n  plugin: kind-circles\n  kind: {kind}\n" + GRID + rest


# --- 1. the geometry of a kind is checked where it is used, and names the kind ---------------

def test_a_nan_signed_distance_is_an_error_naming_the_kind(authors):
    study = parse_study(kind_study("holed-circle", "outputs: {figures: false}\n"))
    with pytest.raises(slip_surface.SurfaceKindError,
                       match=r"surface kind 'holed-circle' \(class HoledCircle, module "
                             r"tests\.core\.author_plugins.*signed_distance\(\) returned \d+ "
                             r"non-finite distance"):
        run_study(study)


def test_a_short_frame_is_blamed_on_its_kind_not_on_the_weights(authors):
    study = parse_study(kind_study("short-frame", "weights: {plugin: mohr-coulomb}\n"
                                   "outputs: {figures: false}\n"))
    with pytest.raises(slip_surface.SurfaceKindError) as err:
        run_study(study)
    text = str(err.value)
    assert text.startswith("surface kind 'short-frame' (class ShortFrame, module "
                           "tests.core.author_plugins"), text
    assert "frame() returned S′ of shape" in text
    assert "met by weights plugin 'mohr-coulomb'" in text  # who met it comes after


def test_the_built_in_kinds_refuse_non_finite_parameters():
    """The built-in kinds are not checked per call: they refuse what would make NaN."""
    with pytest.raises(ValueError, match="circle: expected a finite centre"):
        geoslope.CircularSurface((np.nan, 4.0), 3.0)
    with pytest.raises(ValueError, match="circle: expected a finite centre"):
        geoslope.CircularSurface((1.0, 4.0), np.inf)
    with pytest.raises(ValueError, match="polyline vertices: expected >= 2 finite points"):
        geoslope.PolylineSurface(np.array([[0.0, 3.0], [1.0, np.nan], [3.0, 1.2]]))


def test_the_checks_leave_a_kept_contract_bit_for_bit(authors):
    """A circle under another name scores exactly as the circle: the checks change nothing."""
    plain = run_study(parse_study(kind_study("plain-circle", "search: false\n")))
    circle = run_study(parse_study(small_study("search: false\n")))
    assert {s.kind for s in plain.surfaces} == {"plain-circle"}
    np.testing.assert_array_equal(plain.variants[0].fs, circle.variants[0].fs)
    assert np.isfinite(plain.variants[0].fs).sum() > 5


# --- 2. criteria read packing fields; inputs are read-only -----------------------------------

def test_a_criterion_gets_the_packing_field_it_reads(authors):
    study = parse_study(small_study("criterion: {plugin: bonded-share, share: 0.5}\n"
                                    "search: false\n"))
    res = run_study(study)
    seen = study.variants[0].criterion.seen
    valid = [q for q in res.sequences if q.valid]
    n, first, writeable = seen[0]  # the first call: every sequence, in order
    assert n == len(valid)
    np.testing.assert_array_equal(first, np.concatenate([res.state.bonded[q.contacts]
                                                         for q in valid]))
    assert not writeable
    assert 0 < np.isfinite(res.variants[0].fs).sum() <= len(valid)


def test_a_source_that_does_not_write_the_field_is_named_truthfully(authors):
    state_file = geoslope.plugin_class("source", "state-file")

    class Thin(state_file):
        name = "thin-state"
        writes = ("xy", "radius", "mass", "i", "j", "point", "normal", "gravity", "fn", "fs")

    ap.SOURCES.append(Thin)
    authors.register(type(ap)("thin"), "thin")  # a new module: the index is rebuilt
    try:
        text = small_study("criterion: {plugin: bonded-share}\n").replace(
            "plugin: state-file", "plugin: thin-state")
        with pytest.raises(StudyError, match="bonded: source plugin 'thin-state' does not "
                                             "write it"):
            preflight(parse_study(text))
        preflight(parse_study(small_study("criterion: {plugin: bonded-share}\n")))
    finally:
        ap.SOURCES.remove(Thin)


def test_a_criterion_that_changes_its_inputs_is_an_error(authors):
    study = parse_study(small_study("criterion: {plugin: in-place}\nsearch: false\n"))
    with pytest.raises(ValueError, match=r"criterion plugin 'in-place'.*slid\(\) at F = .* "
                                         r"read-only.*work on a copy"):
        run_study(study)


@pytest.mark.parametrize("section,name", [("weights", "scribbler"), ("graph", "scrawl")])
def test_plugins_that_write_into_the_packing_are_an_error(authors, section, name):
    study = parse_study(small_study(f"{section}: {{plugin: {name}}}\nsearch: false\n"))
    with pytest.raises(ValueError, match=rf"{section} plugin '{name}'.*modified an input in "
                                         r"place.*read-only"):
        run_study(study)


def test_the_packing_is_writable_again_after_a_plugin_failed():
    state = geoslope.ParticleState.load(SMALL)
    with pytest.raises(ValueError, match="read-only"), frozen(state):
        assert not (state.xy.flags.writeable or state.walls.force.flags.writeable)
        state.fn[0] = 0.0
    assert state.xy.flags.writeable and state.fn.flags.writeable
    assert state.walls.force.flags.writeable


# --- 3. a built-in extended through the public API -------------------------------------------

def test_a_subclass_of_the_mohr_coulomb_weights_scales_the_cohesion(authors):
    """c × 0.5 in the subclass is the built-in on a scene with c × 0.5, exactly (in
    every normal-force mode: the limit-state normal forces take the scaled c too)."""
    assert ap.MohrCoulomb.__name__ == "MohrCoulombWeights"
    assert not private_imports(Path(ap.__file__))
    check_plugin(ap.ScaledCohesion)
    for normal in ("packing", "limit-equilibrium", "limit-columns"):
        scaled = run_study(parse_study(small_study(
            f"weights: {{plugin: scaled-cohesion, cohesion_scale: 0.5, normal_force: {normal}}}"
            "\nsearch: false\n")))
        halved = run_study(parse_study(small_study(
            f"weights: {{plugin: mohr-coulomb, normal_force: {normal}}}\nsearch: false\n")
            .replace("width: 9.0}", "width: 9.0, material: {cohesion: 10.0e3}}")))
        np.testing.assert_array_equal(scaled.variants[0].fs, halved.variants[0].fs)
        assert np.isfinite(scaled.variants[0].fs).any()


def test_plugin_class_names_the_choices():
    with pytest.raises(registry.PluginError, match="no weights plugin named 'nope'.*"
                                                   "mohr-coulomb"):
        geoslope.plugin_class("weights", "nope")


# --- 4. check_plugin for kinds, and a run on a small packing --------------------------------

def test_check_plugin_takes_a_surface_kind_and_its_geometry():
    check_plugin(ap.PlainCircle)
    check_plugin(ap.PlainCircle((1.0, 4.0), 3.2))
    check_plugin(geoslope.PolylineSurface(np.array([[0.0, 3.0], [1.0, 0.8], [3.0, 1.2]])))
    with pytest.raises(PluginContractError, match=r"surface kind 'holed-circle'.*non-finite"):
        check_plugin(ap.HoledCircle((1.0, 4.0), 3.2))
    with pytest.raises(PluginContractError, match=r"frame\(\) returned S′ of shape \(100, 2\)"):
        check_plugin(ap.ShortFrame((1.0, 4.0), 3.2))


def test_check_plugin_finds_a_kind_whose_normal_points_into_the_mass():
    class Inward(geoslope.CircularSurface):
        kind = "inward-test"

        def frame(self, p):
            s, n, arm = super().frame(p)
            return s, -n, arm

    with pytest.raises(PluginContractError, match="N′ must point out of the sliding mass"):
        check_plugin(Inward((1.0, 4.0), 3.2))


def test_check_plugin_runs_a_plugin_on_a_small_packing(authors):
    check_plugin(ap.ScaledCohesion, run=SMALL, scene=SCENE)
    check_plugin(ap.BondedShare, run=geoslope.ParticleState.load(SMALL), scene=SCENE)
    with pytest.raises(PluginContractError, match=r"run on the packing: ValueError: criterion "
                                                  r"plugin 'in-place'.*read-only"):
        check_plugin(ap.InPlace, run=SMALL, scene=SCENE)


# --- 5. the commands -------------------------------------------------------------------------

def test_plugins_lists_the_surface_kinds_and_who_defines_them(authors, capsys):
    assert cli.main(["plugins"]) == 0
    out = capsys.readouterr().out.split("surface kinds:")[1]
    assert "circle" in out and "geoslope.model.slip_surface.CircularSurface" in out
    assert "plain-circle" in out and "tests.core.author_plugins.PlainCircle" in out
    assert "references that cannot take it: bishop, janbu, morgenstern-price" in out


def test_params_of_a_plugin_that_failed_to_load_says_why(monkeypatch, capsys):
    broken = EntryPoint(name="quarter", value="geoslope_quarter_missing", group="geoslope")
    real = registry.entry_points
    monkeypatch.setattr(registry, "entry_points",
                        lambda group: [*real(group=group), broken])
    monkeypatch.setattr(registry, "_REGISTRY", None)
    assert cli.main(["plugins", "--params", "quarter"]) == 1
    err = capsys.readouterr().err
    assert "the plugin module 'quarter' failed to load" in err
    assert "No module named 'geoslope_quarter_missing'" in err


# --- 6. references that cannot take a kind: warned, not evaluated, the rest kept -------------

def test_a_reference_that_cannot_take_the_kind_is_warned_and_marked(authors, tmp_path, caplog,
                                                                     monkeypatch):
    study = parse_study(kind_study("plain-circle", "search: false\nreferences: [{plugin: "
                                   "bishop, search: false}, {plugin: log-spiral}]\n"))
    with caplog.at_level(logging.WARNING, logger="geoslope"):
        surfaces = preflight(study)
    assert "references plugin 'bishop'" in caplog.text
    assert "cannot take surface kind plain-circle (it takes circle, polyline)" in caplog.text
    assert "log-spiral" not in caplog.text  # it takes any kind
    res = run_study(study, surfaces=surfaces)
    bishop = res.references["bishop"]
    assert np.isnan(bishop.fs).all() and np.isnan(bishop.fs_min)
    assert bishop.notes == ("bishop: not evaluated: cannot take surface kind plain-circle "
                            "(takes circle, polyline)")
    assert np.isfinite(res.references["log-spiral"].fs_min)
    assert np.isfinite(res.variants[0].fs).sum() > 5  # the graph results are kept
    write_outputs(res, tmp_path)
    assert "not evaluated: cannot take surface kind plain-circle" in summary_table(res)
    shown = cli.results_summary(tmp_path / "results.h5")
    assert "not evaluated" in shown["references"]["bishop"]["notes"]

    # without the plugin that defines the kind, show still works and says what it skipped
    monkeypatch.delitem(slip_surface._KINDS, "plain-circle")
    shown = cli.results_summary(tmp_path / "results.h5")
    crit = shown["critical_surface"]
    assert crit["kind"] == "plain-circle" and len(crit["params"]) == 3
    assert "unknown surface kind 'plain-circle'" in crit["note"]
    assert cli.main(["show", str(tmp_path / "results.h5")]) == 0


def test_a_reference_gets_the_surfaces_of_its_kinds_and_nan_on_the_others(authors):
    """With the circle search on, the searched circles are circles: Bishop scores them, and
    exactly as it scores them alone; the plain circles get NaN."""
    study = parse_study(kind_study("plain-circle", "references: [{plugin: bishop, search: "
                                   "false}]\nsearch: {max_evaluations: 12}\n"))
    res = run_study(study)
    kinds = np.array([s.kind for s in res.surfaces])
    fs = res.references["bishop"].fs
    assert (kinds == "circle").any() and (kinds == "plain-circle").any()
    assert np.isnan(fs[kinds == "plain-circle"]).all()
    alone = [s for s in res.surfaces if s.kind == "circle"]
    ref = geoslope.plugin_class("references", "bishop")
    bishop = ref(ref.Params(search=False))
    np.testing.assert_array_equal(fs[kinds == "circle"],
                                  bishop.evaluate(study.scene, alone, None, 0).fs)
    assert "not evaluated on" in res.references["bishop"].notes
