"""The plugin contract is declared once and enforced: roles, hooks, fields, the public API.

Purpose-made bad plugins check that each check refuses what it is meant to refuse.
"""

from __future__ import annotations

import inspect
import types
from pathlib import Path

import numpy as np
import pytest

import geoslope
from geoslope.model.fields import FIELDS, LOCATIONS
from geoslope.roles import hookspecs
from geoslope.roles.base import ROLES
from geoslope.roles.presets import DEFAULT_METHOD, METHODS
from geoslope.roles.registry import HOOKS, PluginError, PluginRegistry
from geoslope.study.checks import preflight
from geoslope.study.config import DEFAULT_PLUGINS, StudyConfig, StudyError, parse_study
from geoslope.study.run import run_study
from geoslope.testing import PluginContractError, check_plugin, private_imports

from ..small_study import small_study

PLUGINS = Path(__file__).resolve().parents[2] / "plugins"


def test_a_role_is_declared_once():
    specs = {n for n in vars(hookspecs) if n.startswith("register_")}
    assert set(HOOKS.values()) == specs and HOOKS == {r: c.hook for r, c in ROLES.items()}
    assert set(ROLES) <= set(StudyConfig.model_fields)
    assert DEFAULT_PLUGINS == {r: c.default for r, c in ROLES.items() if not c.many}
    for role in ("weights", "softening", "criterion"):
        assert DEFAULT_PLUGINS[role] == METHODS[DEFAULT_METHOD][role]["plugin"]
    for cls in ROLES.values():
        assert cls.writes_at is None or cls.writes_at in LOCATIONS


def test_every_field_is_catalogued_with_units_and_shape():
    for name, f in FIELDS.items():
        assert f.name == name and f.location in LOCATIONS
        assert f.units and f.dtype and f.shape.startswith("(") and f.doc


# --- public API -----------------------------------------------------------------------

def test_builtin_plugins_use_only_the_public_api():
    found = [hit for path in sorted(PLUGINS.rglob("*.py")) for hit in private_imports(path)]
    assert not found, "\n".join(found)


def test_the_public_api_check_refuses_a_plugin_that_imports_internals():
    bad = ("import geoslope\n"
           "import geoslope.method.bond_strength\n"
           "from geoslope.method.path_search import trace_sequences\n"
           "from geoslope import study, Scene\n"
           "def f(s):\n"
           "    from geoslope.io.results import write_state\n"
           "    return geoslope.method.strength_reduction.reduce_strength, geoslope.Scene\n")
    found = private_imports(bad, "bad.py")
    assert [h.split(": ", 1)[1] for h in found] == [
        "imports geoslope.method.bond_strength, not public",
        "imports from geoslope.method.path_search, not public",
        "imports geoslope.study, not in geoslope.__all__",
        "imports from geoslope.io.results, not public",
        "uses geoslope.method, not in geoslope.__all__",
    ], found
    assert found[0].startswith("bad.py:2:")


def test_hooks_are_called_through_pluggy_and_traced(monkeypatch, capsys):
    monkeypatch.setenv("GEOSLOPE_TRACE_HOOKS", "1")
    reg = PluginRegistry()
    assert reg.names("graph") == ["void-cells"]
    err = capsys.readouterr().err
    for hook in HOOKS.values():
        assert hook in err, err[:2000]
    assert "finish register_graph_builders" in err


# --- field checks on purpose-made bad plugins ---------------------------------------

class _Params(geoslope.PluginParams):
    pass


def _registry(*classes: type) -> PluginRegistry:
    """The installed plugins plus `classes`, registered by a module of their own."""
    module = types.ModuleType("geoslope_test_bad")
    for cls in classes:
        hook = cls.hook

        def impl(cls=cls):
            return [cls]

        impl.__name__ = hook
        setattr(module, hook, geoslope.hookimpl(impl))
    reg = PluginRegistry()
    reg.register(module, name="bad-test-plugins")
    return reg


def _criterion(**attrs) -> type:
    body = {"name": "bad-criterion", "description": "a bad criterion (test)",
            "slid": lambda self, e1, broken, load, capacity, ptr, factor: np.zeros(0, bool),
            **attrs}
    return type("BadCriterion", (geoslope.FailureCriterion,), body)


def test_a_plugin_naming_an_unknown_field_is_refused_at_registration():
    reg = _registry(_criterion(reads=("e1", "no_such_field")))
    assert "bad-criterion" not in reg.names("criterion")
    why = [e.error for e in reg.errors if "bad-criterion" in e.error]
    assert why and "'no_such_field'" in why[0] and "BadCriterion" in why[0]
    with pytest.raises(PluginError, match="unknown field.*no_such_field.*not loaded"):
        reg.get("criterion", "bad-criterion")


@pytest.mark.parametrize("attrs,message", [
    ({"reads": ("e1", "bogus")}, "unknown field(s) 'bogus'"),
    ({"writes": ("e1",)}, "writes 'e1', but a criterion plugin writes no fields"),
    ({"reads": ["e1"]}, "reads must be a tuple"),
    ({"name": "Bad_Name"}, "name 'Bad_Name'"),
    ({"description": ""}, "description"),
    ({"slid": lambda self, e1, broken: None}, "slid(self, e1, broken): the role's signature"),
])
def test_check_plugin_refuses_bad_declarations(attrs, message):
    with pytest.raises(PluginContractError) as err:
        check_plugin(_criterion(**attrs))
    assert message in str(err.value) and "BadCriterion" in str(err.value)


def test_check_plugin_refuses_a_missing_method_and_undocumented_params():
    from pydantic import Field

    class P(geoslope.PluginParams):
        k: float = Field(1.0)

    class NoBuild(geoslope.GraphBuilder):
        name = "no-build"
        description = "forgets build() (test)"
        Params = P

    with pytest.raises(PluginContractError) as err:
        check_plugin(NoBuild)
    assert "does not implement GraphBuilder.build()" in str(err.value)
    assert "parameter 'k' has no description" in str(err.value)


def test_check_plugin_refuses_state_reads_without_needs_state():
    class Peeks(geoslope.SurfaceGenerator):
        name = "peeks"
        description = "reads the packing but does not say it needs it (test)"
        reads = ("xy",)

        def generate(self, scene, state):
            return []

    with pytest.raises(PluginContractError, match="needs_state = False"):
        check_plugin(Peeks)


def _state_file(**attrs) -> type:
    """A state-file source whose declarations are `attrs` (the packing it loads is real)."""
    base = _registry().get("source", "state-file")
    return type("Sparse", (base,), {"name": "sparse", "description": "test", **attrs})


def test_a_source_that_writes_undeclared_fields_fails_the_run():
    sparse = _state_file(writes=("xy", "radius", "mass", "i", "j", "point", "normal"))
    check_plugin(sparse)
    reg = _registry(sparse)
    text = small_study("weights: {plugin: mohr-coulomb}\n").replace("state-file", "sparse")
    study = parse_study(text, registry=reg)
    surfaces = study.surfaces.generate(study.scene, None)  # past preflight's read check
    with pytest.raises(ValueError, match=r"source plugin 'sparse'.*load\(\) returned "
                                         r"field\(s\) .*fn, fs, bonded, nbs, sbs"):
        run_study(study, surfaces=surfaces)


def test_a_stage_whose_reads_nobody_writes_is_refused_before_the_run():
    sparse = _state_file(writes=("xy", "radius", "mass", "i", "j", "point", "normal", "fn",
                                 "fs", "bonded", "walls.segments"))
    reg = _registry(sparse)
    text = small_study("weights: {plugin: paper}\n").replace("state-file", "sparse")
    with pytest.raises(StudyError) as err:
        preflight(parse_study(text, registry=reg))
    msg = str(err.value)
    assert "weights plugin 'paper'" in msg and "study section weights" in msg
    assert "nbs: source plugin 'sparse' does not write it" in msg
    assert "sbs: source plugin 'sparse' does not write it" in msg


def test_needs_state_without_a_source_is_refused_at_validation():
    text = small_study("references: [{plugin: bishop}, {plugin: dem-strength-reduction}]\n")
    text = text.replace(text[text.index("source:"):text.index("surfaces:")], "")
    with pytest.raises(StudyError) as err:
        preflight(parse_study(text))
    msg = str(err.value)
    assert "references.1" in msg and "'dem-strength-reduction'" in msg
    assert "needs the packing" in msg and "references.0" not in msg


def test_the_builtin_studies_meet_their_reads(tmp_path):
    from geoslope.study.checks import contract_errors
    from geoslope.study.config import load_study

    configs = Path(__file__).resolve().parents[2] / "configs"
    for path in sorted(configs.glob("*.yaml")):
        assert contract_errors(load_study(path)) == [], path


def test_role_methods_have_contract_docstrings():
    for cls in ROLES.values():
        for name, value in vars(cls).items():
            func = value.fget if isinstance(value, property) else value
            if not name.startswith("_") and inspect.isfunction(func):
                assert func.__doc__ and len(func.__doc__) > 40, f"{cls.__name__}.{name}"
    for hook in HOOKS.values():
        assert getattr(hookspecs, hook).__doc__



def test_plugins_params_prints_the_schema_and_fields(capsys):
    from geoslope.cli import main

    assert main(["plugins", "--params", "paper"]) == 0
    out = capsys.readouterr().out
    assert "weights plugin 'paper'" in out and "impact_factor: float, default 2.0, > 0" in out
    assert "multiplier on passed-on load" in out
    assert "reads:" in out and "nbs                state     [N] (M,) float64" in out
    assert "writes:" in out and "e2_pre" in out
    assert main(["plugins", "--params", "dem-strength-reduction"]) == 0
    assert "needs_state" in capsys.readouterr().out
    assert main(["plugins", "--params", "graph-path"]) == 0
    assert "needs_analysis" in capsys.readouterr().out
    assert main(["plugins", "--params", "no-such-plugin"]) == 1
    assert "no plugin named 'no-such-plugin'; installed:" in capsys.readouterr().err
