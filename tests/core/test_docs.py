"""The plugin author guide stays true: its example plugin installs, lists and validates."""

from __future__ import annotations

import inspect
import re
import types
from pathlib import Path

from geoslope.model.fields import FIELDS
from geoslope.roles import hookspecs
from geoslope.roles.base import ROLES
from geoslope.testing import check_plugin

from .conftest import make_distribution, run_cli

DOC = Path(__file__).resolve().parents[2] / "docs" / "plugin-authoring.md"


def test_guide_names_every_role_and_hook():
    text = DOC.read_text()
    for role, cls in ROLES.items():
        assert f"`{role}`" in text and f"`{cls.__name__}`" in text
    hooks = [n for n in dir(hookspecs) if n.startswith("register_")]
    assert hooks
    assert "register_*" in text


def _signature(func, owner: str = "") -> str:
    """``Owner.name(arg: type, ...) -> type`` as the guide writes it (no ``self``)."""
    sig = inspect.signature(func)
    params = [p.name + (f": {p.annotation}" if p.annotation is not p.empty else "")
              + (f" = {p.default!r}" if p.default is not p.empty else "")
              for p in sig.parameters.values() if p.name != "self"]
    ret = "" if sig.return_annotation is sig.empty else f" -> {sig.return_annotation}"
    return f"{owner + '.' if owner else ''}{func.__name__}({', '.join(params)}){ret}"


def _contract_lines() -> list[str]:
    """The signature of every hook and every public method of every role base class."""
    lines = [_signature(getattr(hookspecs, n)) for n in vars(hookspecs)
             if n.startswith("register_")]
    for cls in ROLES.values():
        for name, value in vars(cls).items():
            if name.startswith("_"):
                continue
            if isinstance(value, property):
                ret = inspect.signature(value.fget).return_annotation
                lines.append(f"{cls.__name__}.{name} -> {ret}")
            elif inspect.isfunction(value):
                lines.append(_signature(value, cls.__name__))
    return lines


def test_guide_documents_every_hook_and_role_method_with_its_signature():
    text = DOC.read_text()
    lines = _contract_lines()
    assert len(lines) >= len(ROLES) * 2
    missing = [line for line in lines if f"`{line}`" not in text]
    assert not missing, "docs/plugin-authoring.md lacks (exactly as written):\n" + "\n".join(
        missing)


def test_guide_lists_every_field():
    text = DOC.read_text()
    for name, f in FIELDS.items():
        assert f"| `{name}` | {f.location} | {f.units} |" in text, name


def _example() -> str:
    code = re.search(r"`geoslope_quarter.py`:\n\n```python\n(.*?)```", DOC.read_text(), re.S)
    assert code, "example plugin block not found in the guide"
    return code.group(1)


def test_guide_example_plugin_passes_check_plugin():
    module = types.ModuleType("geoslope_quarter")
    exec(compile(_example(), "geoslope_quarter.py", "exec"), module.__dict__)
    check_plugin(module.Quarter)


def test_guide_example_plugin_works(tmp_path):
    site = tmp_path / "site"
    site.mkdir()
    make_distribution(site, "geoslope_quarter", "geoslope_quarter", _example(), "quarter")
    out = run_cli(["plugins"], site=site)
    assert out.returncode == 0 and "quarter" in out.stdout, out.stdout + out.stderr
    study = tmp_path / "s.yaml"
    study.write_text("seed: 1\nsoftening:\n  plugin: quarter\n  fraction: 2\n")
    out = run_cli(["validate", str(study)], site=site)
    assert out.returncode == 2
    assert "line 4: softening.fraction" in out.stderr, out.stderr
    study.write_text("softening: {plugin: quarter, fraction: 0.3}\n")
    out = run_cli(["validate", str(study)], site=site)
    assert "softening.fraction" not in out.stderr
