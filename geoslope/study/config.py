"""Study files: YAML in, a fully validated `Study` out, before any work starts.

Every error names the key path (``surfaces.centers.x``), the line of the study
file where that key is (or the ``--set`` override that set it), what was expected
and, for plugin names and unknown keys, the choices or the closest valid keys.
Duplicated keys and non-finite numbers are errors. All errors of a file are
reported together.
"""

from __future__ import annotations

import copy
import difflib
import itertools
import json
import re
import sys
import typing
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import yaml
from pydantic import (
    BaseModel,
    Field,
    ValidationError,
    create_model,
    field_validator,
    model_validator,
)

from geoslope.method.settings import ReductionConfig, SequencesConfig
from geoslope.model.paths import StudyPath
from geoslope.model.scene import Layer, Material, Scene, slope_scene
from geoslope.model.settings import Settings
from geoslope.roles.base import ROLES, Plugin
from geoslope.roles.presets import DEFAULT_METHOD, METHODS, with_method
from geoslope.roles.registry import PluginError, PluginRegistry, get_registry
from geoslope.study import yaml_limits
from geoslope.study.circle_search import SearchConfig

__all__ = ["StudyError", "Study", "StudyConfig", "load_study", "parse_study", "apply_overrides",
           "set_item"]

DEFAULT_PLUGINS: dict[str, str | None] = {role: cls.default for role, cls in ROLES.items()
                                           if not cls.many}
"""Single-plugin section -> the plugin used when it is left out (None: stage skipped), from
the role classes (`geoslope.roles.base`)."""
VARIANT_ROLES = ("weights", "softening", "criterion")
VARIANT_KEYS = (*VARIANT_ROLES, "method", "reduction")


class StudyError(ValueError):
    """A study file that cannot be run; ``errors`` lists (key path, message) pairs."""

    def __init__(self, source: str, errors: list[tuple[str, str]]) -> None:
        self.source = source
        self.errors = errors
        lines = [f"{source}: {len(errors)} error(s) in the study:"]
        lines += [f"  {where}: {msg}" if where else f"  {msg}" for where, msg in errors]
        super().__init__("\n".join(lines))


Point = tuple[float, float]


def _x_increasing(points: list[Point] | None) -> list[Point] | None:
    """A polyline whose x strictly increases; a ValueError saying which way it runs."""
    if points is None:
        return points
    dx = np.diff([p[0] for p in points])
    if np.all(dx < 0):
        raise ValueError("the points run right to left: x must increase; give them in the "
                         "reverse order")
    if not np.all(dx > 0):
        k = int(np.flatnonzero(dx <= 0)[0])
        raise ValueError(f"x must increase strictly: point {k + 1} (x = {points[k + 1][0]}) "
                         f"does not lie right of point {k} (x = {points[k][0]})")
    return points


class LayerConfig(Settings):
    name: str = "layer"
    top: list[Point] = Field(min_length=2, description="upper boundary polyline (m), x increasing")
    material: Material = Material()

    _top_order = field_validator("top")(_x_increasing)


class WeakLayerConfig(Settings):
    """A thin weak seam across the slope (docs/method.md §1, "Layers"): straight and
    spanning the domain, given by its top's depth below the crest edge (at the crest's x)
    or its top's elevation at the toe's x, its dip and its thickness. It makes two layers
    below the top soil: the seam (``name``, ``material``) and the soil under it
    (``below``, default the scene's ``material``)."""

    thickness: float = Field(gt=0, description="m, normal to the seam")
    depth: float | None = Field(None, gt=0, description="m: the seam's top lies this far "
                                "below the crest edge, at its x")
    elevation: float | None = Field(None, description="m: y of the seam's top at the toe's x")
    dip: float = Field(0.0, gt=-90, lt=90, description="degrees from horizontal; > 0 dips "
                       "toward the slope face (the seam descends in the direction the mass "
                       "slides, out of the slope), < 0 into the slope")
    material: Material = Field(description="the seam's soil")
    below: Material | None = Field(None, description="the soil under the seam; "
                                         "default: the scene's material")
    name: str = "seam"

    @model_validator(mode="after")
    def _one_reference(self) -> WeakLayerConfig:
        if (self.depth is None) == (self.elevation is None):
            raise ValueError("weak_layer: give exactly one of depth (m below the crest) and "
                             "elevation (m, at the toe)")
        return self

    def tops(self, scene: Scene) -> tuple[np.ndarray, np.ndarray]:
        """The seam's top and bottom polylines (2, 2) across the scene's domain (m)."""
        x0, y0 = ((scene.crest[0], scene.crest[1] - self.depth) if self.depth is not None
                  else (scene.toe[0], self.elevation))
        x = np.array([scene.xmin, scene.xmax])
        # dip > 0: y falls toward the face, i.e. in the direction -facing along x
        top = y0 - scene.facing * np.tan(np.radians(self.dip)) * (x - x0)
        bottom = top - self.thickness / np.cos(np.radians(self.dip))
        return np.column_stack([x, top]), np.column_stack([x, bottom])

    def problems(self, scene: Scene) -> list[tuple[str, str]]:
        """(key, message) of what keeps the seam out of the soil of `scene` (empty: it fits)."""
        top, bottom = self.tops(scene)
        ref = "depth" if self.depth is not None else "elevation"
        out = []
        low = int(np.argmin(bottom[:, 1]))
        if bottom[low, 1] <= scene.base:
            out.append((ref, f"the seam's bottom reaches y = {bottom[low, 1]:.3g} m at x = "
                        f"{bottom[low, 0]:g} m, not above the base (y = {scene.base:g} m); "
                        f"raise the seam ({ref}) or lessen its thickness or dip"))
        x = np.linspace(scene.xmin, scene.xmax, 401)
        if not np.any(np.interp(x, *top.T) < scene.ground_y(x)):
            out.append((ref, f"the seam's top lies above the ground everywhere; lower the "
                        f"seam ({ref})"))
        return out


class SceneConfig(Settings):
    """The slope (m, degrees). ``ground`` overrides the parametric slope outline."""

    height: float = Field(6.0, gt=0)
    angle: float = Field(60.0, gt=0, le=90)
    toe: Point = (4.0, 3.0)
    width: float = Field(16.0, gt=0)
    base: float = 0.0
    facing: Literal[-1, 1] = -1
    ground: list[Point] | None = Field(None, min_length=2)
    material: Material = Material()
    layers: list[LayerConfig] = Field(default_factory=list,
                                      description="layers below the top soil, top to bottom")
    weak_layer: WeakLayerConfig | None = Field(None, description="a thin weak seam: makes "
                                               "the layers (instead of `layers`)")
    water_table: list[Point] | None = Field(None, min_length=2)
    tension_crack_depth: float = Field(0.0, ge=0)
    tension_crack_water: float = Field(0.0, ge=0, le=1, description="fraction of the "
                                       "tension crack's depth filled with water, 0-1")
    tension_crack_steps: int = Field(Scene.tension_crack_steps, ge=0, description="K: each "
                                     "surface takes its least FS over the crack depths k·H/K "
                                     "up to tension_crack_depth, and it; 0: that depth only")
    gamma_water: float = Field(9.81e3, gt=0)

    _order = field_validator("ground", "water_table")(_x_increasing)

    @model_validator(mode="after")
    def _fits(self) -> SceneConfig:
        if self.ground is None and not (0 <= self.toe[0] <= self.width):
            raise ValueError(f"toe x = {self.toe[0]} lies outside the domain [0, {self.width}]")
        if self.toe[1] <= self.base:
            raise ValueError(f"toe y = {self.toe[1]} must lie above base = {self.base}")
        if self.tension_crack_water > 0 and not self.tension_crack_depth > 0:
            raise ValueError("tension_crack_water: a crack of depth 0 holds no water; give "
                             "tension_crack_depth > 0 m or leave the water out")
        if self.weak_layer is not None and self.layers:
            raise ValueError("weak_layer and layers: both given; the weak layer makes the "
                             "layers itself, keep one")
        return self

    def _outline(self) -> Scene:
        """The scene of the ground alone (one layer)."""
        extra = dict(water_table=None if self.water_table is None else np.array(self.water_table),
                     tension_crack_depth=self.tension_crack_depth,
                     tension_crack_water=self.tension_crack_water,
                     tension_crack_steps=self.tension_crack_steps, gamma_water=self.gamma_water)
        scene = slope_scene(self.height, self.angle, self.toe, self.width, self.base,
                            self.facing, self.material, **extra)
        if self.ground is not None:
            g = np.array(self.ground, float)
            scene = Scene(ground=g, base=self.base,
                          layers=[Layer(self.material, g, "soil")], facing=self.facing,
                          toe=scene.toe, crest=scene.crest, **extra)
        return scene

    def build(self) -> Scene:
        scene = self._outline()
        scene.layers.extend(Layer(lay.material, np.array(lay.top, float), lay.name)
                            for lay in self.layers)
        if self.weak_layer is not None:
            w = self.weak_layer
            top, bottom = w.tops(scene)
            scene.layers += [Layer(w.material, top, w.name),
                             Layer(w.below or self.material, bottom, "below")]
        return scene


class OutputsConfig(Settings):
    dir: StudyPath = Field(Path("results"), description="output folder")
    figures: bool = True
    dpi: int = Field(150, ge=30, le=1200)
    vtk: bool = Field(False, description="also write VTK files for ParaView (docs/sweeps.md)")
    overlay: str | None = Field(None, description="the reference whose critical surface the "
                                "packing, FS map and centre figures draw dashed; default: the "
                                "first listed reference that has one")


class LimitsConfig(Settings):
    """Sizes above which a study is refused before any work; raise them to run bigger ones."""

    surfaces: int = Field(50_000, gt=0, description="largest number of trial surfaces")
    particles: int = Field(50_000, gt=0, description="largest estimated number of particles "
                           "a particle source may make")


class SweepConfig(Settings):
    """A study expanded into cases (docs/sweeps.md): every combination of the seeds, the
    value lists and the variants; each case is a full study run."""

    seeds: int | list[int] | None = Field(None, description="N: seeds seed .. seed+N-1; or "
                                          "a list of seeds")
    values: dict[str, list[Any]] = Field(default_factory=dict, description="key path (as for "
                                         "--set) -> the values it takes, one case each")
    variants: dict[str, dict[str, Any]] = Field(default_factory=dict, description="name -> "
                                                "{key path: value}, one case each")

    @model_validator(mode="after")
    def _cases(self) -> SweepConfig:
        if isinstance(self.seeds, int) and self.seeds < 1:
            raise ValueError(f"seeds: expected N >= 1 or a list of seeds, got {self.seeds}")
        if isinstance(self.seeds, list) and (not self.seeds or len(set(self.seeds)) !=
                                             len(self.seeds) or min(self.seeds) < 0):
            raise ValueError(f"seeds: expected distinct seeds >= 0, got {self.seeds}")
        keys = [*self.values, *(k for v in self.variants.values() for k in v)]
        for key in keys:
            if key.split(".")[0] in ("seed", "seeds", "sweep"):
                raise ValueError(f"{key}: sweep the seed with sweep.seeds, not as a key path")
        for key, values in self.values.items():
            if not values:
                raise ValueError(f"values.{key}: expected at least one value")
            if key in {k for v in self.variants.values() for k in v}:
                raise ValueError(f"values.{key}: also set by a variant; set it in one place")
        return self


class PlannerConfig(Settings):
    """How ``resolution: auto`` plans (docs/planner.md)."""

    reference: str = Field("bishop", description="the scene-only reference method of the "
                           "pre-search: it scores every trial surface of the study")
    fs_window: float = Field(0.1, gt=0, description="candidate surfaces: pre-search FS "
                             "within this fraction of its minimum; the planned domain holds "
                             "them")
    margin: float = Field(0.1, ge=0, description="domain margin beyond the candidates' "
                          "reach, in slope heights, added to the sequences' band")
    measurements: list[StudyPath] = Field(
        default_factory=list, description="measured runs of this study: speed_accuracy.csv "
        "(geoslope chart: error and time by particle size) and results.h5 of a full run "
        "(stage times) and of a graded run (the plan's source.grading: its FS and times); "
        "without them the particle size is the study's and times are ratios")
    coarse_factor: float = Field(
        2.0, ge=1.0, le=4.0, description="graded packing: far-field radii over the "
        "study's (a source with `grading` in its params); 1: never graded")

    @model_validator(mode="before")
    @classmethod
    def _band_renamed(cls, data: Any) -> Any:
        """``band``, the old name of ``fs_window``: still read, with a note naming the new key."""
        if not isinstance(data, dict) or "band" not in data:
            return data
        if "fs_window" in data:
            raise ValueError("band and fs_window: both given; band is the old name of "
                             "fs_window, keep fs_window")
        # FutureWarning, not DeprecationWarning: the note is for the study's author, and
        # Python shows DeprecationWarning only to code run as __main__
        warnings.warn("planner.band is now planner.fs_window (the same setting); write "
                      "fs_window", FutureWarning, stacklevel=2)
        return {("fs_window" if k == "band" else k): v for k, v in data.items()}


class _CoreSections(Settings):
    """The core sections of a study; `StudyConfig` adds one plugin section per role."""

    seed: int = Field(1, ge=0, lt=2 ** 32, description="the DEM's random seed, in [0, 2**32)")
    title: str = ""
    resolution: Literal["full", "auto"] = Field(
        "full", description="full: the study as written; auto: planned to target_error "
        "(domain, particle size, surface search, DEM run length; docs/planner.md)")
    target_error: float = Field(0.05, description="resolution auto: the relative error the "
                                "plan may add to each method's FS, in (0, 1)")
    planner: PlannerConfig = PlannerConfig()
    method: str = Field(DEFAULT_METHOD, description="graph-method preset filling weights / "
                        "softening / criterion / reduction.mode (geoslope.roles.presets); explicit "
                        "sections override it")
    scene: SceneConfig = SceneConfig()
    sequences: SequencesConfig = SequencesConfig()
    reduction: ReductionConfig = ReductionConfig()
    search: SearchConfig = SearchConfig()

    @field_validator("target_error")
    @classmethod
    def _target_error(cls, v: float) -> float:
        if not 0 < v < 1:
            raise ValueError("expected a relative error in (0, 1), e.g. 0.05 for 5 %")
        return v

    @model_validator(mode="after")
    def _known_method(self) -> _CoreSections:
        if self.method not in METHODS:
            raise ValueError(f"method: unknown method {self.method!r}; choices: "
                             f"{', '.join(METHODS)}")
        return self
    variants: list[dict[str, Any]] = Field(
        default_factory=list,
        description="comparison study: each variant names itself and overrides "
                    "method / weights / softening / criterion / reduction; or {key.path: "
                    "[values]} (the --set syntax), one variant per value; the packing and "
                    "graph are reused")
    outputs: OutputsConfig = OutputsConfig()
    limits: LimitsConfig = LimitsConfig()
    seeds: int | None = Field(None, ge=1, description="ensemble: run N DEM seeds (seed .. "
                              "seed+N-1) and report the FS as mean ± sd (docs/sweeps.md)")
    sweep: SweepConfig | None = None

    @field_validator("scene", mode="before")
    @classmethod
    def _scene_given(cls, v: Any) -> Any:
        if v is None or v == {}:
            raise ValueError("an empty scene: give the slope (height, angle, toe, width, or "
                             "ground); leave the section out only to mean the paper's 6 m "
                             "slope")
        return v

    @model_validator(mode="after")
    def _seeds_once(self) -> _CoreSections:
        if self.seeds is not None and self.sweep is not None and self.sweep.seeds is not None:
            raise ValueError("seeds: given twice (seeds and sweep.seeds); keep one")
        if self.resolution == "auto" and (self.seeds is not None or self.sweep is not None):
            raise ValueError("resolution: auto plans one run; a sweep or an ensemble runs "
                             "the study as written (resolution: full)")
        return self


def _plugin_section(cls: type[Plugin]) -> tuple[Any, Any]:
    """The schema of a role's study section: a raw mapping (a list of them if ``many``)."""
    what = f"{cls.__name__} plugin{'s' if cls.many else ''}: plugin: NAME and its parameters"
    if cls.many:
        return list[dict[str, Any]], Field(default_factory=list, description=what)
    return dict[str, Any] | None, Field(None, description=what)


StudyConfig = create_model(
    "StudyConfig", __base__=_CoreSections, __module__=__name__,
    __doc__="The study: core sections, and one plugin section per role (`geoslope.roles.base`), "
            "kept raw here and checked by `parse_study`.",
    **{role: _plugin_section(cls) for role, cls in ROLES.items()})


@dataclass
class Variant:
    """One analysis setting of a study: weight model, softening model, criterion, reduction."""

    name: str
    weights: Plugin
    softening: Plugin
    criterion: Plugin
    reduction: ReductionConfig = field(default_factory=ReductionConfig)
    sections: dict[str, str] = field(default_factory=dict)
    """Role -> the study section that chose its plugin (``variants.2.softening``), for errors;
    a role not listed comes from the study's own section of that name."""


@dataclass
class Study:
    """A validated study: core config plus instantiated plugins.

    text, path: the study file; overrides: its ``--set`` items; changes: the (key path,
    value) pairs applied after them (`derive`); registry: the plugins it was checked against.
    """

    config: StudyConfig
    text: str
    path: Path | None
    scene: Scene
    source: Plugin | None
    graph: Plugin | None
    surfaces: Plugin
    variants: list[Variant]
    references: list[Plugin] = field(default_factory=list)
    overrides: list[str] = field(default_factory=list)
    changes: list[tuple[str, Any]] = field(default_factory=list)
    registry: PluginRegistry | None = field(default=None, repr=False, compare=False)

    @property
    def is_comparison(self) -> bool:
        return bool(self.config.variants)

    def derive(self, changes: dict[str, Any]) -> Study:
        """A new, fully validated study: this one with `changes` (key path -> Python value,
        e.g. ``{"scene.ground": [[0, 3], [4, 3]], "source.rmin": 0.04}``) applied after its
        own overrides and changes, as the equivalent ``--set`` items would be. Its path is
        this one's (relative paths resolve as before); this study is not modified. Raises
        `StudyError` naming the key path of a bad value."""
        return parse_study(self.text, self.path, self.overrides, self.registry,
                           [*self.changes, *copy.deepcopy(list(changes.items()))])

    def input_files(self) -> set[Path]:
        """Every file path in the plugins' parameters (files the study reads)."""
        found: set[Path] = set()

        def walk(value: Any) -> None:
            if isinstance(value, Path):
                found.add(value)
            elif isinstance(value, dict):
                for v in value.values():
                    walk(v)
            elif isinstance(value, list | tuple):
                for v in value:
                    walk(v)

        plugins = [self.source, self.graph, self.surfaces, *self.references]
        plugins += [p for v in self.variants for p in (v.weights, v.softening, v.criterion)]
        for plugin in plugins:
            if plugin is not None:
                walk(plugin.params.model_dump())
        return found

    @property
    def source_name(self) -> str:
        """How errors name the study: its file, or ``<study>``."""
        return str(self.path) if self.path else "<study>"

    def error(self, errors: list[tuple[tuple, str]]) -> StudyError:
        """A `StudyError` for (key path, message) pairs, each located by line or ``--set``."""
        where = _Locator(_compose(self.text)[0], _set_paths(self.overrides, self.changes))
        return StudyError(self.source_name, [(where(p), m) for p, m in errors])


def _compose(text: str) -> tuple[dict[tuple, int], list[tuple[tuple, int, int]]]:
    """Key path -> 1-based line of that key; and (path, first line, repeated line) of duplicates."""
    lines: dict[tuple, int] = {}
    duplicates: list[tuple[tuple, int, int]] = []
    try:
        root = yaml_limits.compose(text)
    except yaml.YAMLError:
        return lines, duplicates

    def walk(node, path):
        if isinstance(node, yaml.MappingNode):
            for k, v in node.value:
                p = path + (k.value,)
                line = k.start_mark.line + 1
                if p in lines:
                    duplicates.append((p, lines[p], line))
                else:
                    lines[p] = line
                walk(v, p)
        elif isinstance(node, yaml.SequenceNode):
            for i, v in enumerate(node.value):
                lines[path + (i,)] = v.start_mark.line + 1
                walk(v, path + (i,))

    if root is not None:
        walk(root, ())
    return lines, duplicates


def _key_path(key: str) -> tuple:
    """``references.0.plugin`` as ``("references", 0, "plugin")``."""
    return tuple(int(p) if p.isdigit() else p for p in key.split("."))


class _Locator:
    """Turns a key path into ``line N: a.b.c`` or ``--set a.b=v: a.b.c``."""

    def __init__(self, lines: dict[tuple, int], overrides: dict[tuple, str]) -> None:
        self.lines = lines
        self.overrides = overrides

    def __call__(self, path: tuple | str) -> str:
        if isinstance(path, str):  # already located
            return path
        dotted = ".".join(str(p) for p in path)
        inside = [item for p, item in self.overrides.items() if p[:len(path)] == path]
        if path not in self.lines and len(inside) == 1:
            return f"--set {inside[0]}: {dotted}"
        for n in range(len(path), 0, -1):
            if path[:n] in self.overrides:
                return f"--set {self.overrides[path[:n]]}: {dotted}"
            if path[:n] in self.lines:
                return f"line {self.lines[path[:n]]}: {dotted}" + self._with(path)
        return dotted

    def _with(self, path: tuple) -> str:
        """`` (with --set ...)``: the overrides inside `path` or beside it in its section
        (a plugin name set on a list item the file's keys then fail), which the error may
        be about; empty if none."""
        near = [item for p, item in self.overrides.items()
                if p[:len(path)] == path or (len(p) > 1 and path[:len(p) - 1] == p[:-1])]
        return f" (with --set {', --set '.join(near)})" if near else ""


def _models_in(tp: Any) -> list[type[BaseModel]]:
    """The pydantic models a type annotation can hold (through Optional, list, tuple, ...)."""
    if isinstance(tp, type) and issubclass(tp, BaseModel):
        return [tp]
    return [m for arg in typing.get_args(tp) for m in _models_in(arg)]


def _valid_keys(model: type[BaseModel], loc: tuple) -> list[str]:
    """The keys allowed next to the unknown key ``loc[-1]`` of a section of `model`."""
    models = [model]
    for part in loc[:-1]:
        if isinstance(part, int):
            continue
        inner = [m for cur in models if part in cur.model_fields
                 for m in _models_in(cur.model_fields[part].annotation)]
        models = inner or models  # no model inside: a union tag in the location
    return sorted({k for m in models for k in m.model_fields})


def _pydantic_errors(exc: ValidationError, prefix: tuple,
                     model: type[BaseModel]) -> list[tuple[tuple, str]]:
    out = []
    for e in exc.errors():
        loc = tuple(x for x in e["loc"] if not (isinstance(x, str) and x.startswith("function-")))
        msg = e["msg"]
        if e["type"] == "extra_forbidden":
            keys = _valid_keys(model, loc)
            close = difflib.get_close_matches(str(loc[-1]), keys, n=3, cutoff=0.6)
            msg = "unknown key" + (f"; did you mean {' or '.join(map(repr, close))}?" if close
                                   else f"; valid keys here: {', '.join(keys)}" if keys else "")
        elif "input" in e and e["type"] not in ("missing",):
            msg = f"{msg} (got {e['input']!r})"
        out.append((prefix + loc, msg))
    return out


def set_item(key: str, value: Any) -> str:
    """The ``--set`` item ``key=value`` of a typed change, its value as JSON (a YAML flow
    value); for display only: plans, sweep cases, where an error is."""
    return f"{key}={json.dumps(value, default=str)}"


def _set_paths(overrides: list[str], changes: list[tuple[str, Any]]) -> dict[tuple, str]:
    """Key path -> the ``--set`` item that set it (a change's as `set_item` shows it)."""
    items = [(item, item.split("=", 1)[0].strip()) for item in overrides]
    items += [(set_item(key, value), key) for key, value in changes]
    return {_key_path(key): item for item, key in items}


def _parsed(item: str, source: str) -> tuple[str, str, Any]:
    """(item, key path, value parsed as YAML) of a ``--set`` item; StudyError naming a bad one."""
    def fail(msg: str) -> StudyError:
        return StudyError(source, [(f"--set {item}", msg)])

    if "=" not in item:
        raise fail("expected key.path=value")
    key, raw = (x.strip() for x in item.split("=", 1))
    try:
        return item, key, yaml_limits.safe_load(raw)
    except yaml.YAMLError as exc:
        raise fail(f"the value {raw!r} is not valid YAML: "
                   f"{getattr(exc, 'problem', None) or exc}") from None


def _put(data: dict, key: str, value: Any) -> str | None:
    """Set the dotted `key` of the raw study dict `data` to `value` (in place), making the
    sections on the way: list items by index, the index one past the end appending one.
    Returns what keeps it from being set, None once it is."""
    parts = key.split(".")
    if not all(parts):
        return f"expected a dotted key path like scene.height, got {key!r}"
    node: Any = data
    for n, p in enumerate(parts):
        here = ".".join(parts[:n]) or "the study"
        last = n == len(parts) - 1
        if isinstance(node, list):
            if not re.fullmatch(r"\d+", p) or int(p) > len(node):
                return (f"{here} is a list of {len(node)} item(s): expected an index "
                        f"0..{len(node)} ({len(node)} appends), got {p!r}")
            k = int(p)
            if k == len(node):
                node.append(value if last else {})
            elif last:
                node[k] = value
            node = node[k]
        elif isinstance(node, dict):
            if last:
                node[p] = value
            elif not isinstance(node.get(p), dict | list):
                if node.get(p) is not None:
                    return f"{'.'.join(parts[:n + 1])} is {node[p]!r}, not a section"
                node[p] = [] if parts[n + 1].isdigit() else {}
            node = node[p]
        else:
            return f"{here} is {node!r}, not a section"
    return None


def _apply(data: dict, overrides: list[str], changes: list[tuple[str, Any]],
           source: str) -> dict:
    """`data` (changed in place) with the ``--set`` `overrides`, then the (key path, value)
    `changes`, set in order; the first that cannot be raises `StudyError` naming it."""
    items = itertools.chain((_parsed(item, source) for item in overrides),
                            ((set_item(k, v), k, copy.deepcopy(v)) for k, v in changes))
    for item, key, value in items:
        problem = _put(data, key, value)
        if problem:
            raise StudyError(source, [(f"--set {item}", problem)])
    return data


def apply_overrides(data: dict, overrides: list[str], source: str = "<study>") -> dict:
    """Apply ``key.path=value`` overrides (value parsed as YAML) to the raw study dict.

    List items are addressed by index (``references.0.plugin=bishop``); the index one
    past the end appends an item. Bad items raise `StudyError` naming the item.
    """
    return _apply(data, list(overrides), [], source)


def _load_yaml(text: str, source: str) -> dict:
    """The study text as a raw dict; StudyError for a YAML syntax error or a non-mapping."""
    try:
        data = yaml_limits.safe_load(text)
    except ValueError as exc:  # PyYAML's int() of a number past Python's digit limit
        if "digits" in str(exc):
            raise StudyError(source, [_long_number(text)]) from None
        raise
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc)
        kind = "" if isinstance(exc, yaml_limits.YAMLLimitError) else "YAML syntax error: "
        raise StudyError(source, [(where, kind + problem)]) from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise StudyError(source, [("", "expected a mapping of sections, "
                                       f"got {type(data).__name__}")])
    return data


def _long_number(text: str) -> tuple[str, str]:
    """(where, message) for the integer too long for Python to read in the study `text`."""
    limit = sys.get_int_max_str_digits()
    found: list[tuple[str, int]] = []

    def walk(node, path):
        if isinstance(node, yaml.MappingNode):
            for k, v in node.value:
                walk(v, path + (k.value,))
        elif isinstance(node, yaml.SequenceNode):
            for i, v in enumerate(node.value):
                walk(v, path + (str(i),))
        elif len(node.value.lstrip("+-")) > limit and node.value.lstrip("+-").isdigit():
            found.append((f"line {node.start_mark.line + 1}: {'.'.join(path)}",
                          len(node.value.lstrip("+-"))))

    walk(yaml_limits.compose(text), ())
    where, digits = found[0] if found else ("", limit + 1)
    return where, (f"a number of {digits:,} digits; expected a number of ordinary size "
                   "(a seed is an integer in [0, 2**32))")


@dataclass
class _Check:
    """The checking of one study: the registry, the folder its relative paths start from,
    how errors are located, and the (key path, message) errors found so far."""

    registry: PluginRegistry
    base_dir: Path | None
    source: str
    where: _Locator
    errors: list[tuple[tuple | str, str]]

    def failed(self) -> StudyError:
        """The errors found, each located."""
        return StudyError(self.source, [(self.where(p), m) for p, m in self.errors])

    def plugin(self, role: str, section: dict | None, path: tuple,
               default: str | None) -> Plugin | None:
        """The plugin of a role's `section` at `path` (None: the `default`, or no plugin);
        None with its errors noted if it has any."""
        if section is None:
            section = {"plugin": default} if default else None
        if section is None:
            return None
        section = dict(section)
        name = section.pop("plugin", default)
        if name is None:
            self.errors.append((path + ("plugin",), f"missing: which {role} plugin to use"))
            return None
        try:
            cls = self.registry.get(role, name)
        except PluginError as exc:
            self.errors.append((path + ("plugin",), str(exc)))
            return None
        try:
            params = cls.Params.model_validate(section, context={"base_dir": self.base_dir})
        except ValidationError as exc:
            self.errors.extend(_pydantic_errors(exc, path, cls.Params))
            return None
        return cls(params)


def parse_study(text: str, path: Path | None = None, overrides: list[str] = (),
                registry: PluginRegistry | None = None,
                changes: list[tuple[str, Any]] = ()) -> Study:
    """Validate a study given as YAML text, its ``--set`` `overrides` applied, then its
    (key path, value) `changes` (`Study.derive`); raise StudyError listing every problem."""
    source = str(path) if path else "<study>"
    overrides, changes = list(overrides), list(changes)
    data = _apply(_load_yaml(text, source), overrides, changes, source)
    lines, duplicates = _compose(text)
    check = _Check(registry or get_registry(), path.parent if path else None, source,
                   _Locator(lines, _set_paths(overrides, changes)),
                   [(f"line {again}: {'.'.join(map(str, p))}", f"duplicated key (first on "
                     f"line {first}); YAML would silently keep this value")
                    for p, first, again in duplicates])
    cfg = _study_config(_with_presets(data, check.errors), check)
    plugins = _role_plugins(cfg, check)
    references = _references(cfg, check)
    variants = _variants(cfg, plugins, check)
    scene = _scene(cfg, check.errors)
    if check.errors:
        raise check.failed()
    if not variants and cfg.source is not None:
        variants = [Variant("main", plugins["weights"], plugins["softening"],
                            plugins["criterion"], cfg.reduction)]
    check.errors += _load_passing_errors(cfg, variants)
    if check.errors:
        raise check.failed()
    return Study(config=cfg, text=text, path=path, scene=scene, source=plugins["source"],
                 graph=plugins["graph"], surfaces=plugins["surfaces"], variants=variants,
                 references=references, overrides=overrides, changes=changes,
                 registry=check.registry)


def _with_presets(data: dict, errors: list) -> dict:
    """`data` with its method preset filled in (if the graph method runs: it has a particle
    source) and key-path variants as a list of variants."""
    if data.get("source") is not None:
        data = _with_method(data, (), errors)
    if isinstance(data.get("variants"), dict):
        data = _variants_by_key_path(data, errors)
    return data


def _study_config(data: dict, check: _Check) -> StudyConfig:
    """The study's sections validated; if they are not valid, every error so far and the
    plugin sections' own are raised together."""
    try:
        return StudyConfig.model_validate(data, context={"base_dir": check.base_dir})
    except ValidationError as exc:
        check.errors.extend(_pydantic_errors(exc, (), StudyConfig))
    bad = {p[0] for p, _ in check.errors if isinstance(p, tuple) and p}
    for role, default in DEFAULT_PLUGINS.items():  # the plugin sections' errors as well
        if isinstance(data.get(role), dict) and role not in bad:
            check.plugin(role, data[role], (role,), default)
    raise check.failed() from None


def _role_plugins(cfg: StudyConfig, check: _Check) -> dict[str, Plugin | None]:
    """Single-plugin section -> its plugin; without a particle source the graph-method
    stages are skipped: no defaults for them."""
    graph_method = cfg.source is not None
    return {role: (None if role != "surfaces" and not graph_method and getattr(cfg, role) is None
                   else check.plugin(role, getattr(cfg, role), (role,), default))
            for role, default in DEFAULT_PLUGINS.items()}


def _references(cfg: StudyConfig, check: _Check) -> list[Plugin]:
    """The reference methods, and the check that ``outputs.overlay`` names one of them."""
    refs = [check.plugin("references", r, ("references", k), None)
            for k, r in enumerate(cfg.references)]
    listed = [r.get("plugin") for r in cfg.references]
    if cfg.outputs.overlay is not None and cfg.outputs.overlay not in listed:
        check.errors.append((("outputs", "overlay"), f"{cfg.outputs.overlay!r} is not a "
                             f"reference of the study; references: "
                             f"{', '.join(map(str, listed)) or '(none)'}"))
    return [r for r in refs if r is not None]


def _variants(cfg: StudyConfig, plugins: dict[str, Plugin | None],
              check: _Check) -> list[Variant]:
    """The ``variants`` section's variants (empty: none given); names must be unique."""
    if cfg.variants and cfg.source is None:
        check.errors.append((("variants",), "variants need a particle source (section "
                             "'source')"))
    variants = [_variant(k, dict(v), cfg, plugins, check) for k, v in enumerate(cfg.variants)]
    names = [v.name for v in variants]
    if len(set(names)) != len(names):
        check.errors.append((("variants",), f"variant names must be unique, got {names}"))
    return variants


def _variant(k: int, v: dict, cfg: StudyConfig, plugins: dict[str, Plugin | None],
             check: _Check) -> Variant:
    """Variant `k` from its section `v` (a copy): what it leaves out is the study's."""
    path = ("variants", k)
    name = v.pop("name", None)
    if not isinstance(name, str) or not name:
        check.errors.append((path + ("name",), "missing: a name for this variant"))
    for key in v:
        if key not in VARIANT_KEYS:
            check.errors.append((path + (key,),
                                 f"unknown key; a variant may set {', '.join(VARIANT_KEYS)}"))
    given = set(v)
    if "method" in v:
        v = _with_method(v, path, check.errors)
    chosen = {role: (plugins[role] if role not in v else
                     check.plugin(role, v[role], path + (role,), DEFAULT_PLUGINS[role]))
              for role in VARIANT_ROLES}
    reduction = cfg.reduction
    if isinstance(v.get("reduction"), dict):
        try:
            reduction = ReductionConfig.model_validate({**cfg.reduction.model_dump(),
                                                        **v["reduction"]})
        except ValidationError as exc:
            check.errors.extend(_pydantic_errors(exc, path + ("reduction",), ReductionConfig))
    elif "reduction" in v:
        check.errors.append((path + ("reduction",), "expected a mapping of reduction settings"))
    sections = {role: f"variants.{k}.{role if role in given else 'method'}"
                for role in VARIANT_ROLES if role in given or "method" in given}
    return Variant(str(name), **chosen, reduction=reduction, sections=sections)


def _scene(cfg: StudyConfig, errors: list) -> Scene | None:
    """The scene of the ``scene`` section (None, its errors noted, if it cannot be built)."""
    seam = cfg.scene.weak_layer
    try:
        seam_problems = [] if seam is None else seam.problems(cfg.scene._outline())
        errors += [(("scene", "weak_layer", key), msg) for key, msg in seam_problems]
        return cfg.scene.build()
    except ValueError as exc:
        errors.append((("scene",), str(exc)))
        return None


def _load_passing_errors(cfg: StudyConfig, variants: list[Variant]) -> list[tuple[tuple, str]]:
    """Weights that pass load by yielded runs need the fixed-point reduction."""
    return [(("variants", k, "reduction", "mode") if cfg.variants else ("reduction", "mode"),
             f"weights {v.weights.name!r} pass load by yielded runs, which needs mode "
             "'fixed-point'")
            for k, v in enumerate(variants)
            if v.weights.load_passing == "run" and v.reduction.mode != "fixed-point"]


def _variants_by_key_path(data: dict, errors: list) -> dict:
    """``variants: {key.path: [values]}`` as a list of variants, one per combination of the
    values (in the order given, the first key slowest), each named ``key.path=value``.

    A key path (the ``--set`` syntax) starts with a section a variant may set (`VARIANT_KEYS`);
    it is applied to the study's own section (its method preset filled in).
    """
    axes = []
    for key, values in data["variants"].items():
        root = str(key).split(".")[0]
        if root not in VARIANT_KEYS:
            errors.append((("variants", key), f"a variant key path starts with one of "
                                              f"{', '.join(VARIANT_KEYS)}"))
        elif not isinstance(values, list) or not values:
            errors.append((("variants", key), "expected a non-empty list of values"))
        else:
            axes.append([(str(key), root, v) for v in values])
    variants = []
    for combo in itertools.product(*axes) if axes else ():
        name = ", ".join(f"{key}={v if isinstance(v, str) else json.dumps(v)}"
                         for key, _, v in combo)
        variant: dict[str, Any] = {"name": name}
        for _key, root, _ in combo:
            if root not in variant:
                section = data.get(root)
                variant[root] = copy.deepcopy(section) if isinstance(section, dict) else {}
        for key, _, v in combo:
            problem = _put(variant, key, copy.deepcopy(v))
            if problem:
                errors.append((("variants", key), problem))
                break
        else:
            variants.append(variant)
    return {**data, "variants": variants}


def _with_method(sections: dict, path: tuple, errors: list) -> dict:
    """``sections`` with its ``method`` preset (`geoslope.roles.presets`) filled in; a bad name is
    reported at ``path + ("method",)``. Variants drop the key (the study's is a field)."""
    sections = dict(sections)
    method = sections.pop("method", DEFAULT_METHOD) if path else sections.get("method",
                                                                              DEFAULT_METHOD)
    try:
        return with_method(sections, method)
    except (KeyError, TypeError):
        errors.append((path + ("method",), f"unknown method {method!r}; choices: "
                       f"{', '.join(METHODS)}"))
        return sections


def load_study(path: str | Path, overrides: list[str] = (),
               registry: PluginRegistry | None = None) -> Study:
    """Read and validate a study file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise StudyError(str(path), [("", f"cannot read the study file: {exc.strerror}")]) from None
    except UnicodeDecodeError as exc:
        byte = exc.object[exc.start]
        raise StudyError(str(path), [("", f"not a YAML text file: byte {byte:#04x} at offset "
                                          f"{exc.start} is not UTF-8")]) from None
    return parse_study(text, path, overrides, registry)
