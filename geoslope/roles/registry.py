"""The plugin manager: finds plugins through the ``geoslope`` entry-point group.

Built-in plugins are registered exactly like third-party ones (pyproject's
``[project.entry-points.geoslope]``). A plugin module that fails to import is
reported in `PluginRegistry.errors` and skipped; the rest keep working.
Set ``GEOSLOPE_TRACE_HOOKS=1`` to print every hook call.
"""

from __future__ import annotations

import difflib
import os
import sys
import traceback
from dataclasses import dataclass
from importlib.metadata import entry_points

import numpy as np
import pluggy

from geoslope.model.fields import declaration_problems
from geoslope.model.slip_surface import SlipSurface, surface_kinds
from geoslope.roles import hookspecs
from geoslope.roles.base import ROLES, Plugin

__all__ = ["PluginRegistry", "PluginError", "get_registry", "surface_from_params",
           "plugin_class", "ENTRY_POINT_GROUP"]

ENTRY_POINT_GROUP = "geoslope"

HOOKS: dict[str, str] = {role: cls.hook for role, cls in ROLES.items()}
"""Role -> the hook its plugins register with (`geoslope.roles.base`)."""


class PluginError(LookupError):
    """An unknown plugin name, with the valid choices."""


@dataclass
class LoadError:
    entry_point: str
    module: str
    error: str


@dataclass
class PluginInfo:
    role: str
    name: str
    cls: type[Plugin]
    package: str
    version: str
    description: str


class PluginRegistry:
    """Plugins by role and name."""

    def __init__(self, load_entry_points: bool = True) -> None:
        self.pm = pluggy.PluginManager("geoslope")
        self.pm.add_hookspecs(hookspecs)
        self.errors: list[LoadError] = []
        self.warnings: list[str] = []
        self._dists: dict[str, tuple[str, str]] = {}
        self.rejected: dict[tuple[str, str], str] = {}
        """(role, name) -> why that plugin class was refused (see `errors`)."""
        if os.environ.get("GEOSLOPE_TRACE_HOOKS"):
            self.pm.trace.root.setwriter(lambda s: print(s, end="", file=sys.stderr))
            self.pm.enable_tracing()
        if load_entry_points:
            self._load_entry_points()
        self._index: dict[str, dict[str, PluginInfo]] | None = None

    def _load_entry_points(self) -> None:
        for ep in entry_points(group=ENTRY_POINT_GROUP):
            if self.pm.has_plugin(ep.name):
                continue
            try:
                module = ep.load()
            except Exception as exc:  # a broken plugin must never take the others down
                tb = traceback.format_exception_only(type(exc), exc)[-1].strip()
                self.errors.append(LoadError(ep.name, ep.value, tb))
                continue
            dist = ep.dist
            self._dists[ep.name] = ((dist.name, dist.version) if dist is not None
                                    else (ep.value.split(".")[0], "?"))
            self.pm.register(module, name=ep.name)

    def register(self, module, name: str | None = None) -> None:
        """Register a plugin module or object by hand (tests, notebooks)."""
        self.pm.register(module, name=name)
        self._index = None

    def _hook_results(self, hook: str) -> list[tuple[str, list]]:
        """(plugin name, the classes it returned) for every module implementing `hook`.

        Each implementation is called through pluggy, alone (``subset_hook_caller``), so
        tracing sees every call and an exception is charged to its own plugin.
        """
        out = []
        plugins = self.pm.get_plugins()
        for impl in getattr(self.pm.hook, hook).get_hookimpls():
            plugin_name = self.pm.get_name(impl.plugin) or "?"
            caller = self.pm.subset_hook_caller(hook, [p for p in plugins
                                                       if p is not impl.plugin])
            try:
                results = caller()
            except Exception as exc:
                self.errors.append(LoadError(plugin_name, hook, repr(exc)))
                continue
            out.append((plugin_name, [c for r in results for c in (r or [])]))
        return out

    def _build_index(self) -> dict[str, dict[str, PluginInfo]]:
        index: dict[str, dict[str, PluginInfo]] = {role: {} for role in ROLES}
        self.rejected = {}
        for role, hook in HOOKS.items():
            for plugin_name, classes in self._hook_results(hook):
                package, version = self._dists.get(plugin_name, (plugin_name, "?"))
                for cls in classes:
                    if not (isinstance(cls, type) and issubclass(cls, ROLES[role])):
                        self.errors.append(LoadError(plugin_name, hook,
                                                     f"{cls!r} is not a {ROLES[role].__name__}"))
                        continue
                    problems = declaration_problems(cls)
                    if problems:
                        why = (f"{role} plugin {cls.name!r} ({package}, {cls.__module__}."
                               f"{cls.__qualname__}): " + "; ".join(problems))
                        self.errors.append(LoadError(plugin_name, hook, why))
                        self.rejected[(role, cls.name)] = why
                        continue
                    if cls.name in index[role]:
                        self.warnings.append(
                            f"{role} plugin {cls.name!r} registered twice; "
                            f"using the one from {package}")
                    index[role][cls.name] = PluginInfo(role, cls.name, cls, package, version,
                                                       cls.description)
        return index

    @property
    def index(self) -> dict[str, dict[str, PluginInfo]]:
        if self._index is None:
            self._index = self._build_index()
        return self._index

    def names(self, role: str) -> list[str]:
        return sorted(self.index[role])

    def get(self, role: str, name: str) -> type[Plugin]:
        """The plugin class for `role` named `name`; PluginError lists the choices."""
        if role not in ROLES:
            raise PluginError(f"unknown role {role!r}; roles are {', '.join(ROLES)}")
        try:
            return self.index[role][name].cls
        except KeyError:
            if (role, name) in self.rejected:
                raise PluginError(f"{self.rejected[role, name]}; it was not loaded") from None
            choices = self.names(role)
            close = difflib.get_close_matches(str(name), choices, n=3)
            hint = f" Did you mean {', '.join(map(repr, close))}?" if close else ""
            raise PluginError(
                f"no {role} plugin named {name!r}.{hint} Installed: "
                f"{', '.join(choices) or '(none)'}") from None


_REGISTRY: PluginRegistry | None = None


def get_registry(reload: bool = False) -> PluginRegistry:
    """The process-wide registry, loaded from entry points on first use."""
    global _REGISTRY
    if _REGISTRY is None or reload:
        _REGISTRY = PluginRegistry()
    return _REGISTRY


def plugin_class(role: str, name: str) -> type[Plugin]:
    """The installed plugin class of `role` named `name`, to subclass (docs/plugin-authoring.md,
    "Extending a built-in plugin"): ``class Mine(geoslope.plugin_class("weights",
    "mohr-coulomb"))``. Safe at the top of a plugin module, while the registry itself is
    loading it: it reads the entry-point modules' hooks directly (a module still being
    imported is skipped), not through the registry. PluginError lists the choices."""
    if role not in ROLES:
        raise PluginError(f"unknown role {role!r}; roles are {', '.join(ROLES)}")
    modules = [] if _REGISTRY is None else list(_REGISTRY.pm.get_plugins())
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        try:
            modules.append(ep.load())
        except Exception:  # the registry reports broken plugins
            continue
    names = set()
    for module in modules:
        hook = getattr(module, HOOKS[role], None)
        try:
            classes = (hook() or []) if callable(hook) else []
        except Exception:  # reported by the registry, charged to its plugin
            continue
        for cls in classes:
            if getattr(cls, "name", None) == name:
                return cls
            names.add(getattr(cls, "name", "?"))
    raise PluginError(f"no {role} plugin named {name!r} to extend; installed: "
                      f"{', '.join(sorted(names)) or '(none)'}")


def surface_from_params(kind: str, params: np.ndarray, facing: int = -1) -> SlipSurface:
    """Rebuild a surface from the (kind, params) stored in a results file.

    A kind not registered yet is looked for in the installed plugins: loading the
    plugin registry imports them, and their `SlipSurface` subclasses register.
    """
    if kind not in surface_kinds():
        get_registry()
    cls = surface_kinds().get(kind)
    if cls is None:
        raise ValueError(f"unknown surface kind {kind!r}; registered kinds: "
                         f"{', '.join(sorted(surface_kinds()))} (is the plugin that defines "
                         "it installed?)")
    return cls.from_params(np.asarray(params, float), facing)
