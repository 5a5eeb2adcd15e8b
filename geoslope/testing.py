"""Contract checks for plugin authors: run them in your plugin's tests.

``check_plugin(MyPlugin)`` raises `PluginContractError` listing everything the class
gets wrong against the contract of its role (docs/plugin-authoring.md): its name and
description, its parameter schema, its ``reads`` / ``writes`` against `geoslope.FIELDS`,
the method it must write and that method's signature. Given a surface kind (or one surface
of it) it checks the kind (`kind_problems`); with ``run=`` a packing it also runs the plugin
in a small study on it (`run_problems`). ``private_imports(path)`` lists the imports of a
plugin module that reach past geoslope's public API.
"""

from __future__ import annotations

import ast
import inspect
import json
import re
import tempfile
import types
from pathlib import Path

import numpy as np

import geoslope
from geoslope.model.fields import EDGE_STATE_FIELDS, declaration_problems
from geoslope.model.slip_surface import SlipSurface, surface_kinds
from geoslope.model.state import ParticleState
from geoslope.roles.base import ROLES, Plugin, PluginParams

__all__ = ["PluginContractError", "check_plugin", "contract_problems", "kind_problems",
           "run_problems", "private_imports", "PUBLIC_MODULES"]

PUBLIC_MODULES = ("geoslope", "geoslope.testing")
"""The geoslope modules a plugin may import; of ``geoslope`` only the names in ``__all__``."""

_PUBLIC_SUBMODULES = {m.removeprefix("geoslope.") for m in PUBLIC_MODULES if "." in m}

NAME_PATTERN = re.compile(r"[a-z][a-z0-9-]*")


class PluginContractError(AssertionError):
    """A plugin class that breaks its role's contract; ``problems`` lists what."""

    def __init__(self, cls: type, problems: list[str]) -> None:
        self.problems = problems
        what = (f"surface kind {cls.kind!r}" if isinstance(cls, type)
                and issubclass(cls, SlipSurface) else
                f"{getattr(cls, 'role', '') or '?'} plugin {getattr(cls, 'name', '')!r}")
        head = f"{what} ({cls.__module__}.{cls.__qualname__}) breaks the plugin contract:"
        super().__init__("\n".join([head, *(f"  - {p}" for p in problems)]))


def _role_base(cls: type) -> type[Plugin] | None:
    return next((base for base in ROLES.values() if issubclass(cls, base)), None)


def _abstract(base: type[Plugin]) -> list[str]:
    """The methods a plugin of role `base` must write."""
    return [n for n, v in vars(base).items() if getattr(v, "__isabstractmethod__", False)]


def _keyword_fields(cls: type) -> list[str]:
    """The packing fields a criterion's `slid` takes as keyword arguments, after `factor`."""
    if getattr(cls, "role", "") != "criterion":
        return []
    return [n for n in cls.reads if n in EDGE_STATE_FIELDS]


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
        want = list(inspect.signature(getattr(base, method)).parameters) + _keyword_fields(cls)
        got = list(inspect.signature(impl).parameters)
        if got != want:
            problems.append(f"{method}({', '.join(got)}): the role's signature is "
                            f"{method}({', '.join(want)})")
    return problems


_KIND_METHODS = ("params", "signed_distance", "frame", "sample", "arc_position")
"""What a surface kind must define (`geoslope.SlipSurface`); `from_params` is checked when
the class is made."""


def kind_problems(kind: type | SlipSurface) -> list[str]:
    """Everything a surface kind (a `geoslope.SlipSurface` subclass, or one surface of it)
    gets wrong against docs/plugin-authoring.md, "Surface kinds": a registered name and the
    methods it must define; given a surface, also its geometry (`_geometry_problems`)."""
    cls = kind if isinstance(kind, type) else type(kind)
    if not issubclass(cls, SlipSurface):
        return [f"{cls!r} is not a subclass of geoslope.SlipSurface"]
    problems = []
    if not (isinstance(cls.kind, str) and NAME_PATTERN.fullmatch(cls.kind)):
        problems.append(f"kind {cls.kind!r}: lower case letters, digits and dashes, starting "
                        "with a letter")
    elif surface_kinds().get(cls.kind) is not cls:
        problems.append(f"kind {cls.kind!r} is registered by "
                        f"{surface_kinds().get(cls.kind)!r}, not this class")
    for method in _KIND_METHODS:
        if getattr(cls, method) is getattr(SlipSurface, method) or (
                getattr(getattr(cls, method), "__wrapped__", None)
                is getattr(SlipSurface, method)):
            problems.append(f"does not define SlipSurface.{method}")
    if problems or isinstance(kind, type):
        return problems
    try:
        return _geometry_problems(kind)
    except Exception as exc:  # the kind's own code failed: that is the finding
        return [f"{type(exc).__name__}: {exc}"]


def _geometry_problems(surface: SlipSurface, n: int = 101) -> list[str]:
    """What is wrong with one surface's geometry: its `params` rebuild it; `sample(n)` runs
    from -x to +x; the samples lie on it (signed distance ~ 0); S′, N′ are orthogonal unit
    vectors, N′ points out of the mass (signed distance grows along it); the arm is > 0;
    the arc position grows along the samples."""
    problems = []
    back = type(surface).from_params(np.asarray(surface.params, float), surface.facing)
    if not np.allclose(back.params, surface.params, rtol=1e-12, atol=0.0):
        problems.append("from_params(params, facing).params differs from params")
    p = np.asarray(surface.sample(n), float)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 2 or not np.isfinite(p).all():
        return [*problems, f"sample({n}) returned shape {p.shape} or non-finite points, "
                "expected (n, 2) finite"]
    size = float(np.ptp(p, axis=0).max()) or 1.0
    if p[-1, 0] <= p[0, 0]:
        problems.append("sample(n) must run from the -x end to the +x end")
    if np.max(np.abs(surface.signed_distance(p))) > 1e-6 * size:
        problems.append("signed_distance(sample(n)) is not ~0: the samples are not on the "
                        "surface")
    s, out, arm = surface.frame(p)
    if not (np.allclose(np.hypot(*s.T), 1.0) and np.allclose(np.hypot(*out.T), 1.0)
            and np.allclose(np.einsum("ij,ij->i", s, out), 0.0, atol=1e-9)):
        problems.append("frame(p): S′ and N′ must be orthogonal unit vectors")
    step = 1e-3 * size
    if np.any(surface.signed_distance(p + step * out) <= 0):
        problems.append("frame(p): N′ must point out of the sliding mass (signed_distance > 0 "
                        "a step along it)")
    if np.any(np.asarray(arm) <= 0):
        problems.append("frame(p): the lever arm must be > 0")
    if np.any(np.diff(surface.arc_position(p)) <= 0):
        problems.append("arc_position(sample(n)) must increase from the -x end to the +x end")
    return problems


def check_plugin(cls: type | SlipSurface, run: ParticleState | str | Path | None = None,
                 scene: dict | None = None) -> None:
    """Raise `PluginContractError` if `cls` breaks its role's contract (`contract_problems`),
    or, for a surface kind or one surface of it, the kinds' (`kind_problems`).

    With `run` (a `geoslope.ParticleState` or the path of a state file: a small packing,
    such as geoslope's own tests/data/slope_small.h5) the plugin also runs in a study on
    that packing, end to end (`run_problems`); `scene` is that study's ``scene`` section,
    by default the packing's own (``provenance["scene"]``).
    """
    kind = isinstance(cls, SlipSurface) or (isinstance(cls, type)
                                            and issubclass(cls, SlipSurface))
    problems = kind_problems(cls) if kind else contract_problems(cls)
    if run is not None and not problems:
        problems = run_problems(cls, run, scene)
    if problems:
        raise PluginContractError(cls if isinstance(cls, type) else type(cls), problems)


def _study_text(cls: type[Plugin], state_path: Path | None, scene: dict) -> str:
    """A small study around plugin `cls` on the packing at `state_path`: a grid of circles
    through and behind the toe of `scene`, the plugin in its role's section."""
    from geoslope.study.config import SceneConfig

    sc = SceneConfig.model_validate(scene).build()
    h, (tx, ty), side = sc.height, sc.toe, -sc.facing
    xs = sorted((tx - side * 0.5 * h, tx + side * 0.75 * h))
    study: dict = {"seed": 1, "scene": scene, "surfaces": {
        "plugin": "circular", "radii": {"through_toe": True, "extra": 4, "step": 0.15 * h},
        "centers": {"x": [*xs, 0.25 * h], "y": [ty + h, ty + 2.25 * h, 0.25 * h]}}}
    if state_path is not None:
        study["source"] = {"plugin": "state-file", "path": str(state_path)}
    entry = {"plugin": cls.name}
    study[cls.role] = [entry] if cls.many else entry
    return json.dumps(study)


def run_problems(cls: type[Plugin], run: ParticleState | str | Path, scene: dict) -> list[str]:
    """What goes wrong when plugin `cls` runs in a small study (`_study_text`) on the packing
    `run` (a `geoslope.ParticleState` or a state file; a source makes its own), registered
    for the run alone: the error it raises, or a study that gives no FS at all."""
    from geoslope.roles import registry
    from geoslope.roles.hookspecs import hookimpl
    from geoslope.study.config import parse_study
    from geoslope.study.run import run_study

    reg = registry.PluginRegistry()
    module = types.ModuleType(f"check_plugin_{cls.name}")
    setattr(module, cls.hook, hookimpl(lambda: [cls]))
    reg.register(module, module.__name__)
    before = registry._REGISTRY
    with tempfile.TemporaryDirectory() as tmp:
        path = None
        if cls.role != "source":
            path = Path(run) if not isinstance(run, ParticleState) else Path(tmp) / "state.h5"
            if isinstance(run, ParticleState):
                run.save(path)
        registry._REGISTRY = reg
        try:
            res = run_study(parse_study(_study_text(cls, path, scene), registry=reg))
        except Exception as exc:  # what the author must see
            return [f"run on the packing: {type(exc).__name__}: {exc}"]
        finally:
            registry._REGISTRY = before
    if cls.role == "references":
        r = res.references[cls.name]
        ok = np.isfinite(r.fs_min) or np.isfinite(r.fs).any()
        return [] if ok else [f"run on the packing: no FS ({r.notes or 'no notes'})"]
    if cls.role in ("source", "surfaces") and not res.surfaces:
        return ["run on the packing: no trial surface"]
    fs = np.concatenate([v.fs for v in res.variants]) if res.variants else np.zeros(0)
    return [] if np.isfinite(fs).any() else [
        f"run on the packing: no surface slid of {len(res.surfaces)} "
        f"({res.counts.get('valid_sequences', 0)} with a valid edge sequence)"]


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
