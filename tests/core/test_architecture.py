"""The code's shape, read from its source (docs/architecture.md): the layers and who may import
whom, no import cycle, no function over 80 lines outside Numba kernels, a public API that stays.

Every import counts: at module level, inside functions and under ``TYPE_CHECKING``.
"""

from __future__ import annotations

import ast
import re
import textwrap
from dataclasses import dataclass
from pathlib import Path

import geoslope
import geoslope.testing

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "architecture.md"

PLUGINS = "geoslope_*"
"""The `LAYERS` key of every plugin family under plugins/."""

LAYERS: dict[str, int] = {
    "geoslope.model": 0, "geoslope.runtime": 0,
    "geoslope.roles": 1,
    "geoslope.analysis": 2, "geoslope.method": 2,
    "geoslope.io": 3,
    "geoslope.study": 4,
    "geoslope": 5, "geoslope.cli": 5, "geoslope.testing": 5,
    PLUGINS: 6,
}
"""Package -> its layer, the table of docs/architecture.md: a core module imports from its own
layer and below; ``geoslope`` is the package's ``__init__`` (the public API) alone."""

PLUGIN_IMPORTS = ("geoslope", "geoslope.testing")
"""The core modules a plugin may import, besides the modules of its own family."""

UPWARD: dict[tuple[str, str], str] = {
    ("geoslope.model.outcome", "geoslope.roles.base"): "names ReferenceResult, TYPE_CHECKING",
    ("geoslope.model.outcome", "geoslope.study.config"): "names Study, TYPE_CHECKING",
    ("geoslope.io.output", "geoslope"): "reads geoslope.__version__, in a function",
}
"""(importer, imported) -> why: the imports that go up a layer, as docs/architecture.md lists
them. Any other is an error, and so is an entry the code no longer has."""

MAX_LINES = 80
KERNELS = {"numba.njit", "numba.jit"}
"""Decorators that make a function a Numba kernel, exempt from `MAX_LINES`."""

PUBLIC_API = [
    "Agreement", "CircularSurface", "EdgeSequence", "EdgeWeights", "ExtraGroup", "FIELDS",
    "FailureCriterion", "FieldInfo", "GraphBuilder", "InputFile", "StudyPath", "Layer",
    "Material", "OUTSIDE", "ParticleSource", "ParticleState", "Plugin", "PluginParams",
    "PolylineSurface", "RadiusField", "ReferenceMethod", "ReferenceResult", "Scene",
    "SearchContext", "SlipSurface", "SofteningLaw", "SofteningModel", "Status",
    "SurfaceDistance", "SurfaceGenerator", "surface_from_params", "surface_kinds", "VoidGraph",
    "Walls", "WeightModel", "agreement", "cohesion_bond_strength", "contact_force_vectors",
    "hookimpl", "inside_polygon", "load_results", "particles_touching_walls", "plugin_class",
    "polygon_area",
    "progress_bar", "slope_scene", "surface_distance", "thread_budget", "__version__",
]
TESTING_API = ["PluginContractError", "check_plugin", "contract_problems", "kind_problems",
               "run_problems", "private_imports", "PUBLIC_MODULES"]


@dataclass(frozen=True)
class Import:
    """`source` imports `target` (a module of the tree, or the top-level name of another)."""

    source: str
    target: str
    where: str  # file:line, from the root


def modules(root: Path = ROOT) -> dict[str, Path]:
    """Dotted name -> file of every module of geoslope/ and of every family under plugins/."""
    found = {}
    for base, top in ((root, root / "geoslope"), (root / "plugins", root / "plugins")):
        for path in sorted(top.rglob("*.py")):
            parts = path.relative_to(base).with_suffix("").parts
            found[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return found


def _resolve(name: str, known: dict[str, Path]) -> str:
    """The longest leading part of dotted `name` that is a module of the tree, else its top."""
    parts = name.split(".")
    return next((m for k in range(len(parts), 0, -1) if (m := ".".join(parts[:k])) in known),
                parts[0])


def imports(module: str, known: dict[str, Path], root: Path = ROOT) -> list[Import]:
    """Every import `module` makes, wherever it stands, resolved against the tree's modules."""
    path = known[module]
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = []
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    for node in sorted(ast.walk(tree), key=lambda n: getattr(n, "lineno", 0)):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(up + ([node.module] if node.module else []))
            names = [f"{base}.{a.name}" if f"{base}.{a.name}" in known else base
                     for a in node.names]
        else:
            continue
        where = f"{path.relative_to(root)}:{node.lineno}"
        found += [Import(module, _resolve(name, known), where) for name in names]
    return found


def layer_of(module: str, families: set[str]) -> str | None:
    """The `LAYERS` key `module` belongs to: its longest listed package (``geoslope`` only for
    the package itself), `PLUGINS` for a plugin family's; None for a module outside both."""
    top = module.split(".")[0]
    if top in families:
        return PLUGINS
    if top != "geoslope":
        return None
    keys = [k for k in LAYERS if module == k or (k != "geoslope" and module.startswith(k + "."))]
    return max(keys, key=len, default=None)


def layer_problems(root: Path = ROOT) -> tuple[list[str], dict[tuple[str, str], str]]:
    """(what breaks the table, the upward imports of core modules: (importer, imported) -> where).

    Broken: a core module in no layer, a core module's import of a plugin, a plugin's import of
    a core module other than `PLUGIN_IMPORTS` or of another family."""
    known = modules(root)
    families = {m for m in known if "." not in m and m.startswith("geoslope_")}
    broken, upward = [], {}
    for module in known:
        own = layer_of(module, families)
        if own is None:
            broken.append(f"{module}: in no layer of the table")
            continue
        for imp in imports(module, known, root):
            target = layer_of(imp.target, families) if imp.target in known else None
            if target is None or imp.target == module:
                continue
            if own == PLUGINS:
                if imp.target.split(".")[0] != module.split(".")[0] and (
                        imp.target not in PLUGIN_IMPORTS):
                    broken.append(f"{imp.where}: {module} imports {imp.target}; a plugin "
                                  f"imports only {', '.join(PLUGIN_IMPORTS)} and its family")
            elif target == PLUGINS:
                broken.append(f"{imp.where}: {module} imports the plugin module {imp.target}; "
                              "the core imports no plugin")
            elif LAYERS[target] > LAYERS[own]:
                upward.setdefault((module, imp.target), imp.where)
    return broken, upward


def import_cycles(root: Path = ROOT) -> list[str]:
    """One line per import cycle among the tree's modules, the shortest through each module:
    the modules round it and where each import is."""
    known = modules(root)
    edges: dict[str, dict[str, Import]] = {m: {} for m in known}
    for module in known:
        for imp in imports(module, known, root):
            if imp.target in known and imp.target != module:
                edges[module].setdefault(imp.target, imp)
    cycles, seen = [], set()
    for start in sorted(known):
        paths = {target: [imp] for target, imp in edges[start].items()}
        queue = list(paths)
        while queue and start not in paths:  # breadth first: the shortest way back
            here = queue.pop(0)
            for target, imp in edges[here].items():
                if target not in paths:
                    paths[target] = [*paths[here], imp]
                    queue.append(target)
        ring = paths.get(start, [])
        members = frozenset(imp.source for imp in ring)
        if ring and members not in seen:
            seen.add(members)
            cycles.append(" -> ".join([start] + [imp.target for imp in ring])
                          + " (" + ", ".join(imp.where for imp in ring) + ")")
    return cycles


def _dotted(node: ast.expr) -> str:
    """``a.b.c`` of a Name/Attribute chain; '' for anything else."""
    if isinstance(node, ast.Attribute):
        head = _dotted(node.value)
        return head and f"{head}.{node.attr}"
    return node.id if isinstance(node, ast.Name) else ""


def _aliases(tree: ast.Module) -> dict[str, str]:
    """Name bound by an import -> the dotted name it stands for (``nb`` -> ``numba``,
    ``fast`` -> ``numba.njit``), over every import of the module."""
    aliases = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                top = a.name.split(".")[0]
                aliases[a.asname or top] = a.name if a.asname else top
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            aliases.update({a.asname or a.name: f"{node.module}.{a.name}" for a in node.names})
    return aliases


def _is_kernel(fn: ast.FunctionDef | ast.AsyncFunctionDef, aliases: dict[str, str]) -> bool:
    """Whether a decorator of `fn`, called or not, is one of `KERNELS`."""
    for deco in fn.decorator_list:
        head, _, rest = _dotted(deco.func if isinstance(deco, ast.Call) else deco).partition(".")
        if ".".join(filter(None, (aliases.get(head, head), rest))) in KERNELS:
            return True
    return False


def _functions(node: ast.AST, qualname: str):
    """(``module.Class.function`` name, node) of every function and method under `node`."""
    for child in ast.iter_child_nodes(node):
        if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef):
            yield f"{qualname}.{child.name}", child
            yield from _functions(child, f"{qualname}.{child.name}")
        elif isinstance(child, ast.ClassDef):
            yield from _functions(child, f"{qualname}.{child.name}")
        else:
            yield from _functions(child, qualname)


def long_functions(root: Path = ROOT) -> list[str]:
    """``module.function: N lines`` for every function or method over `MAX_LINES` lines (from
    ``def`` to its last line), Numba kernels (decorated by a `KERNELS` name, however imported)
    aside."""
    found = []
    for module, path in modules(root).items():
        tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
        aliases = _aliases(tree)
        for name, fn in _functions(tree, module):
            lines = fn.end_lineno - fn.lineno + 1
            if lines > MAX_LINES and not _is_kernel(fn, aliases):
                found.append(f"{name}: {lines} lines")
    return found


def _section(text: str, heading: str) -> str:
    """The body of the markdown section `heading` (up to the next heading of any level)."""
    body = text.split(f"\n{heading}\n", 1)[1]
    return re.split(r"\n#+ ", body, maxsplit=1)[0]


def doc_layers(text: str) -> dict[str, int]:
    """The layer table of docs/architecture.md: each backquoted package of a row -> its layer."""
    rows = re.findall(r"^\| *(\d+) *\|([^|\n]*)\|", _section(text, "## Layers"), re.M)
    return {name: int(layer) for layer, names in rows for name in re.findall(r"`([\w.*]+)`",
                                                                            names)}


def doc_tree(text: str) -> set[str]:
    """The paths the tree of geoslope/ in docs/architecture.md names (``geoslope/model/``,
    ``geoslope/model/scene.py``), from its ``├──`` / indentation nesting, 4 columns a level."""
    block = re.search(r"```\n(geoslope/\n.*?)```", text, re.S)
    assert block, "docs/architecture.md: no ``` block starting with geoslope/"
    stack, paths = [], set()
    for line in filter(str.strip, block.group(1).splitlines()):
        prefix, name = re.match(r"([│├└─ ]*)(\S+)", line).groups()
        stack[len(prefix) // 4:] = [name]
        paths.add("".join(stack))
    return paths


def _tree(tmp_path: Path, files: dict[str, str]) -> Path:
    """A throwaway project root under `tmp_path`: path -> source of each file."""
    for name, source in files.items():
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(source))
    for top in ("geoslope", "plugins"):
        (tmp_path / top).mkdir(exist_ok=True)
    return tmp_path


# --- the layers -----------------------------------------------------------------------------

def test_every_import_goes_to_its_own_layer_or_below():
    broken, upward = layer_problems()
    new = [f"{where}: {a} (layer {LAYERS[layer_of(a, set())]}) imports {b}, a layer above"
           for (a, b), where in sorted(upward.items()) if (a, b) not in UPWARD]
    assert not broken + new, "\n".join(broken + new)
    stale = sorted(set(UPWARD) - set(upward))
    assert not stale, f"UPWARD lists imports the code no longer makes: {stale}"


def test_the_page_shows_the_layer_table_and_its_exceptions():
    text = DOC.read_text(encoding="utf-8")
    assert doc_layers(text) == LAYERS
    listed = set(re.findall(r"`([\w.]+)` → `([\w.]+)`", _section(text, "### Imports that go up")))
    assert listed == set(UPWARD)


def test_the_layer_check_sees_lazy_and_type_checking_imports(tmp_path):
    root = _tree(tmp_path, {
        "geoslope/__init__.py": "",
        "geoslope/model/__init__.py": "",
        "geoslope/model/a.py": """
            from typing import TYPE_CHECKING
            if TYPE_CHECKING:
                from geoslope.study import run
            def f():
                import geoslope_x.plugin
            """,
        "geoslope/study/__init__.py": "",
        "geoslope/study/run.py": "from geoslope.model.a import f\n",
        "geoslope/extra.py": "",
        "plugins/geoslope_x/__init__.py": "",
        "plugins/geoslope_x/plugin.py": "import geoslope.model.a\nfrom . import other\n",
        "plugins/geoslope_x/other.py": "import geoslope\nfrom geoslope_y import z\n",
        "plugins/geoslope_y/__init__.py": "",
    })
    broken, upward = layer_problems(root)
    assert upward == {("geoslope.model.a", "geoslope.study.run"): "geoslope/model/a.py:4"}
    assert [b.split(": ", 1)[1].split(";")[0] for b in broken] == [
        "in no layer of the table",
        "geoslope.model.a imports the plugin module geoslope_x.plugin",
        "geoslope_x.other imports geoslope_y",
        "geoslope_x.plugin imports geoslope.model.a",
    ]


# --- import cycles --------------------------------------------------------------------------

def test_no_import_cycle():
    cycles = import_cycles()
    assert not cycles, "import cycles:\n" + "\n".join(cycles)


def test_the_cycle_check_names_the_cycle(tmp_path):
    root = _tree(tmp_path, {
        "geoslope/__init__.py": "from geoslope.model import a\n",
        "geoslope/model/__init__.py": "",
        "geoslope/model/a.py": "def f():\n    from geoslope.model.b import g\n",
        "geoslope/model/b.py": "from typing import TYPE_CHECKING\n"
                               "if TYPE_CHECKING:\n    from geoslope.model import a\n",
        "plugins/geoslope_x/__init__.py": "",
        "plugins/geoslope_x/p.py": "from .q import y\n",
        "plugins/geoslope_x/q.py": "import geoslope_x.p\n",
    })
    assert import_cycles(root) == [
        "geoslope.model.a -> geoslope.model.b -> geoslope.model.a "
        "(geoslope/model/a.py:2, geoslope/model/b.py:3)",
        "geoslope_x.p -> geoslope_x.q -> geoslope_x.p "
        "(plugins/geoslope_x/p.py:1, plugins/geoslope_x/q.py:1)",
    ]


# --- function length ------------------------------------------------------------------------

def test_no_function_over_80_lines_outside_numba_kernels():
    found = long_functions()
    assert not found, f"functions over {MAX_LINES} lines:\n" + "\n".join(found)


def _function(name: str, decorator: str = "", lines: int = MAX_LINES + 1, indent: str = "") -> str:
    """A function of `lines` lines (its ``def`` and a body), under `decorator`."""
    head = f"{indent}@{decorator}\n" * bool(decorator) + f"{indent}def {name}(*args):\n"
    return head + f"{indent}    x = 1\n" * (lines - 1)


def test_kernels_are_exempt_by_their_decorator_however_imported(tmp_path):
    root = _tree(tmp_path, {
        "geoslope/__init__.py": "",
        "geoslope/k.py": "\n".join([
            "import numba as nb\nfrom numba import njit as fast\n"
            "from functools import cache as njit\n",
            _function("a", "nb.njit(cache=True)"), _function("b", "fast"), _function("c", "njit"),
            "class C:\n" + _function("d", indent="    "), _function("e", lines=MAX_LINES)]),
    })
    assert long_functions(root) == [f"geoslope.k.c: {MAX_LINES + 1} lines",
                                    f"geoslope.k.C.d: {MAX_LINES + 1} lines"]


# --- the public API -------------------------------------------------------------------------

def test_the_public_api_does_not_move():
    assert geoslope.__all__ == PUBLIC_API
    assert geoslope.testing.__all__ == TESTING_API
    for module, names in ((geoslope, PUBLIC_API), (geoslope.testing, TESTING_API)):
        missing = [n for n in names if not hasattr(module, n)]
        assert not missing, f"{module.__name__} lacks {missing}"
    namespace: dict = {}
    exec("from geoslope import *\nfrom geoslope.testing import *", namespace)
    assert set(PUBLIC_API + TESTING_API) <= set(namespace)


# --- the page -------------------------------------------------------------------------------

def test_every_subpackage_says_its_job_in_one_line_and_is_on_the_page():
    text = DOC.read_text(encoding="utf-8")
    subpackages = sorted((ROOT / "geoslope").glob("*/__init__.py"))
    assert len(subpackages) >= 7
    for init in subpackages:
        doc = ast.get_docstring(ast.parse(init.read_text(encoding="utf-8")))
        name = init.parent.name
        assert doc and "\n" not in doc.strip(), f"geoslope/{name}/__init__.py: one-line docstring"
        assert f"`geoslope.{name}`" in _section(text, "## Layers"), name


def test_the_page_names_every_module_of_the_core_and_every_plugin_family():
    text = DOC.read_text(encoding="utf-8")
    core = {str(p.relative_to(ROOT)) for p in (ROOT / "geoslope").rglob("*.py")
            if not (p.name == "__init__.py" and p.parent.name != "geoslope")}
    core |= {f"geoslope/{p.parent.name}/" for p in (ROOT / "geoslope").glob("*/__init__.py")}
    assert doc_tree(text) == core | {"geoslope/"}
    families = [p.parent.name for p in sorted((ROOT / "plugins").glob("*/__init__.py"))]
    assert families
    assert [f for f in families if f"`{f}`" not in _section(text, "## Plugin families")] == []
