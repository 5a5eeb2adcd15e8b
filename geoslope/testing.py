"""Contract checks for plugin authors: run them in your plugin's tests.

``check_plugin(MyPlugin)`` raises `PluginContractError` listing everything the class
gets wrong against the contract of its role (docs/plugin-authoring.md): its name and
description, its parameter schema, its ``reads`` / ``writes`` against `geoslope.FIELDS`,
the method it must write and that method's signature. ``private_imports(path)`` lists
the imports of a plugin module that reach past geoslope's public API.
"""

from __future__ import annotations

import ast
import inspect
import re
from pathlib import Path

import geoslope
from geoslope.model.fields import declaration_problems
from geoslope.roles.base import ROLES, Plugin, PluginParams

__all__ = ["PluginContractError", "check_plugin", "contract_problems", "private_imports",
           "PUBLIC_MODULES"]

PUBLIC_MODULES = ("geoslope", "geoslope.testing")
"""The geoslope modules a plugin may import; of ``geoslope`` only the names in ``__all__``."""

_PUBLIC_SUBMODULES = {m.removeprefix("geoslope.") for m in PUBLIC_MODULES if "." in m}

NAME_PATTERN = re.compile(r"[a-z][a-z0-9-]*")


class PluginContractError(AssertionError):
    """A plugin class that breaks its role's contract; ``problems`` lists what."""

    def __init__(self, cls: type, problems: list[str]) -> None:
        self.problems = problems
        role = getattr(cls, "role", "") or "?"
        head = (f"{role} plugin {getattr(cls, 'name', '')!r} ({cls.__module__}."
                f"{cls.__qualname__}) breaks the plugin contract:")
        super().__init__("\n".join([head, *(f"  - {p}" for p in problems)]))


def _role_base(cls: type) -> type[Plugin] | None:
    return next((base for base in ROLES.values() if issubclass(cls, base)), None)


def _abstract(base: type[Plugin]) -> list[str]:
    """The methods a plugin of role `base` must write."""
    return [n for n, v in vars(base).items() if getattr(v, "__isabstractmethod__", False)]


def contract_problems(cls: type) -> list[str]:
    """Everything `cls` gets wrong against its role's contract (empty: it keeps it)."""
    if not isinstance(cls, type) or _role_base(cls) is None:
        return [f"{cls!r} is not a subclass of a role base class "
                f"({', '.join(c.__name__ for c in ROLES.values())})"]
    base = _role_base(cls)
    problems = []
    if not (isinstance(cls.name, str) and NAME_PATTERN.fullmatch(cls.name)):
        problems.append(f"name {cls.name!r}: lower case letters, digits and dashes, "
                        "starting with a letter")
    if not (isinstance(cls.description, str) and cls.description.strip()
            and "\n" not in cls.description):
        problems.append("description: one non-empty line, shown by `geoslope plugins`")
    if not (isinstance(cls.Params, type) and issubclass(cls.Params, PluginParams)):
        problems.append("Params must be a subclass of geoslope.PluginParams")
    else:
        if cls.Params.model_config.get("extra") != "forbid":
            problems.append("Params must forbid unknown keys (model_config extra='forbid')")
        for key, info in cls.Params.model_fields.items():
            if not info.description:
                problems.append(f"parameter {key!r} has no description (Field(description="
                                "...), with its units)")
    problems += declaration_problems(cls)
    if getattr(cls, "needs_analysis", False):
        if not cls.needs_state:
            problems.append("needs_analysis = True searches the packing: set needs_state = True")
        if cls.search is base.search:
            problems.append(f"needs_analysis = True but does not implement {base.__name__}."
                            "search()")
    for method in _abstract(base):
        impl = getattr(cls, method)
        if getattr(impl, "__isabstractmethod__", False):
            problems.append(f"does not implement {base.__name__}.{method}()")
            continue
        want = list(inspect.signature(getattr(base, method)).parameters)
        got = list(inspect.signature(impl).parameters)
        if got != want:
            problems.append(f"{method}({', '.join(got)}): the role's signature is "
                            f"{method}({', '.join(want)})")
    return problems


def check_plugin(cls: type) -> None:
    """Raise `PluginContractError` if `cls` breaks its role's contract (`contract_problems`)."""
    problems = contract_problems(cls)
    if problems:
        raise PluginContractError(cls, problems)


def private_imports(source: str | Path, filename: str = "<plugin>") -> list[str]:
    """The imports of one module that reach past geoslope's public API.

    `source` is the module's text or a path to it. Flags ``import geoslope.x`` and
    ``from geoslope.x import ...`` for modules not in `PUBLIC_MODULES`, ``from geoslope
    import y`` and ``geoslope.y`` for names not in ``geoslope.__all__``. Returns one
    ``file:line: what`` a finding.
    """
    if isinstance(source, Path):
        filename, source = str(source), source.read_text(encoding="utf-8")
    public = set(geoslope.__all__)
    found = []

    def flag(node: ast.AST, what: str) -> None:
        found.append(f"{filename}:{node.lineno}: {what}")

    for node in ast.walk(ast.parse(source, filename)):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("geoslope.") and alias.name not in PUBLIC_MODULES:
                    flag(node, f"imports {alias.name}, not public")
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            if node.module.startswith("geoslope.") and node.module not in PUBLIC_MODULES:
                flag(node, f"imports from {node.module}, not public")
            elif node.module == "geoslope":
                for alias in node.names:
                    if alias.name not in public | _PUBLIC_SUBMODULES:
                        flag(node, f"imports geoslope.{alias.name}, not in geoslope.__all__")
        elif (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
              and node.value.id == "geoslope" and node.attr not in public | _PUBLIC_SUBMODULES):
            flag(node, f"uses geoslope.{node.attr}, not in geoslope.__all__")
    return found
