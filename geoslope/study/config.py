"""Study files: YAML in, a fully validated `Study` out, before any work starts.

Every error names the key path (``surfaces.centers.x``), the line of the study
file where that key is (or the ``--set`` override that set it), what was expected
and, for plugin names and unknown keys, the choices or the closest valid keys.
Duplicated keys and non-finite numbers are errors. All errors of a file are
reported together.
"""

from __future__ import annotations

import difflib
import re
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

__all__ = ["StudyError", "Study", "StudyConfig", "load_study", "parse_study", "apply_overrides"]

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


class LayerConfig(Settings):
    name: str = "layer"
    top: list[Point] = Field(min_length=2, description="upper boundary polyline (m), x increasing")
    material: Material = Material()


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
    gamma_water: float = Field(9.81e3, gt=0)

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
                     tension_crack_water=self.tension_crack_water, gamma_water=self.gamma_water)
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
    starts: int = Field(3, ge=1, description="surface search: the best coarse surfaces "
                        "refined by pattern search")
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

    seed: int = Field(1, ge=0)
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
    """A validated study: core config plus instantiated plugins."""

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

    @property
    def is_comparison(self) -> bool:
        return bool(self.config.variants)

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
        lines, _ = _compose(self.text)
        where = _Locator(lines, _override_paths(self.overrides))
        return StudyError(self.source_name, [(where(p), m) for p, m in errors])


def _compose(text: str) -> tuple[dict[tuple, int], list[tuple[tuple, int, int]]]:
    """Key path -> 1-based line of that key; and (path, first line, repeated line) of duplicates."""
    lines: dict[tuple, int] = {}
    duplicates: list[tuple[tuple, int, int]] = []
    try:
        root = yaml.compose(text)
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


def _override_paths(overrides: list[str]) -> dict[tuple, str]:
    """Key path -> the ``--set`` item that set it."""
    out: dict[tuple, str] = {}
    for item in overrides:
        key = item.split("=", 1)[0].strip()
        out[tuple(int(p) if p.isdigit() else p for p in key.split("."))] = item
    return out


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
                return f"line {self.lines[path[:n]]}: {dotted}"
        return dotted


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


def apply_overrides(data: dict, overrides: list[str], source: str = "<study>") -> dict:
    """Apply ``key.path=value`` overrides (value parsed as YAML) to the raw study dict.

    List items are addressed by index (``references.0.plugin=bishop``); the index one
    past the end appends an item. Bad items raise `StudyError` naming the item.
    """
    for item in overrides:
        def fail(msg: str, item: str = item) -> StudyError:
            return StudyError(source, [(f"--set {item}", msg)])

        if "=" not in item:
            raise fail("expected key.path=value")
        key, raw = (x.strip() for x in item.split("=", 1))
        try:
            value = yaml.safe_load(raw)
        except yaml.YAMLError as exc:
            raise fail(f"the value {raw!r} is not valid YAML: "
                       f"{getattr(exc, 'problem', None) or exc}") from None
        parts = key.split(".")
        if not all(parts):
            raise fail(f"expected a dotted key path like scene.height, got {key!r}")
        node: Any = data
        for n, p in enumerate(parts):
            here = ".".join(parts[:n]) or "the study"
            last = n == len(parts) - 1
            if isinstance(node, list):
                if not re.fullmatch(r"\d+", p) or int(p) > len(node):
                    raise fail(f"{here} is a list of {len(node)} item(s): expected an index "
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
                        raise fail(f"{'.'.join(parts[:n + 1])} is {node[p]!r}, not a section")
                    node[p] = [] if parts[n + 1].isdigit() else {}
                node = node[p]
            else:
                raise fail(f"{here} is {node!r}, not a section")
    return data


def _plugin(registry: PluginRegistry, role: str, section: dict | None, path: tuple,
            errors: list, base_dir: Path | None, default: str | None) -> Plugin | None:
    if section is None:
        section = {"plugin": default} if default else None
    if section is None:
        return None
    section = dict(section)
    name = section.pop("plugin", default)
    if name is None:
        errors.append((path + ("plugin",), f"missing: which {role} plugin to use"))
        return None
    try:
        cls = registry.get(role, name)
    except PluginError as exc:
        errors.append((path + ("plugin",), str(exc)))
        return None
    try:
        params = cls.Params.model_validate(section, context={"base_dir": base_dir})
    except ValidationError as exc:
        errors.extend(_pydantic_errors(exc, path, cls.Params))
        return None
    return cls(params)


def parse_study(text: str, path: Path | None = None, overrides: list[str] = (),
                registry: PluginRegistry | None = None) -> Study:
    """Validate a study given as YAML text; raise StudyError listing every problem."""
    source = str(path) if path else "<study>"
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise StudyError(source, [(where, f"YAML syntax error: {problem}")]) from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise StudyError(source, [("", "expected a mapping of sections, "
                                       f"got {type(data).__name__}")])
    data = apply_overrides(data, list(overrides), source)
    method_errors: list[tuple[tuple, str]] = []
    if data.get("source") is not None:  # the graph method runs: fill in its preset
        data = _with_method(data, (), method_errors)
    if isinstance(data.get("variants"), dict):
        data = _variants_by_key_path(data, source, method_errors)
    lines, duplicates = _compose(text)
    where = _Locator(lines, _override_paths(list(overrides)))
    base_dir = path.parent if path else None
    registry = registry or get_registry()
    errors: list[tuple[tuple | str, str]] = [
        (f"line {again}: {'.'.join(map(str, p))}",
         f"duplicated key (first on line {first}); YAML would silently keep this value")
        for p, first, again in duplicates] + method_errors
    try:
        cfg = StudyConfig.model_validate(data, context={"base_dir": base_dir})
    except ValidationError as exc:
        errors.extend(_pydantic_errors(exc, (), StudyConfig))
        bad = {p[0] for p, _ in errors if isinstance(p, tuple) and p}
        for role, default in DEFAULT_PLUGINS.items():  # the plugin sections' errors as well
            if isinstance(data.get(role), dict) and role not in bad:
                _plugin(registry, role, data[role], (role,), errors, base_dir, default)
        raise StudyError(source, [(where(p), m) for p, m in errors]) from None

    plugins: dict[str, Plugin | None] = {}
    # without a particle source the graph-method stages are skipped: no defaults for them
    graph_method = cfg.source is not None
    for role, default in DEFAULT_PLUGINS.items():
        if role != "surfaces" and not graph_method and getattr(cfg, role) is None:
            plugins[role] = None
            continue
        plugins[role] = _plugin(registry, role, getattr(cfg, role), (role,), errors, base_dir,
                                default)
    refs = [_plugin(registry, "references", r, ("references", k), errors, base_dir, None)
            for k, r in enumerate(cfg.references)]
    listed = [r.get("plugin") for r in cfg.references]
    if cfg.outputs.overlay is not None and cfg.outputs.overlay not in listed:
        errors.append((("outputs", "overlay"), f"{cfg.outputs.overlay!r} is not a reference of "
                       f"the study; references: {', '.join(map(str, listed)) or '(none)'}"))
    variants: list[Variant] = []
    if cfg.variants and not graph_method:
        errors.append((("variants",), "variants need a particle source (section 'source')"))
    for k, v in enumerate(cfg.variants):
        v = dict(v)
        name = v.pop("name", None)
        if not isinstance(name, str) or not name:
            errors.append((("variants", k, "name"), "missing: a name for this variant"))
        for key in v:
            if key not in VARIANT_KEYS:
                errors.append((("variants", k, key),
                               f"unknown key; a variant may set {', '.join(VARIANT_KEYS)}"))
        given = set(v)
        if "method" in v:
            v = _with_method(v, ("variants", k), errors)
        chosen = {role: (plugins[role] if role not in v else
                         _plugin(registry, role, v[role], ("variants", k, role), errors,
                                 base_dir, DEFAULT_PLUGINS[role]))
                  for role in VARIANT_ROLES}
        reduction = cfg.reduction
        if isinstance(v.get("reduction"), dict):
            try:
                reduction = ReductionConfig.model_validate(
                    {**cfg.reduction.model_dump(), **v["reduction"]})
            except ValidationError as exc:
                errors.extend(_pydantic_errors(exc, ("variants", k, "reduction"),
                                               ReductionConfig))
        elif "reduction" in v:
            errors.append((("variants", k, "reduction"), "expected a mapping of reduction "
                           "settings"))
        sections = {role: f"variants.{k}.{role if role in given else 'method'}"
                    for role in VARIANT_ROLES if role in given or "method" in given}
        variants.append(Variant(str(name), **chosen, reduction=reduction, sections=sections))
    names = [v.name for v in variants]
    if len(set(names)) != len(names):
        errors.append((("variants",), f"variant names must be unique, got {names}"))
    seam = cfg.scene.weak_layer
    try:
        seam_problems = [] if seam is None else seam.problems(cfg.scene._outline())
        errors += [(("scene", "weak_layer", key), msg) for key, msg in seam_problems]
        scene = cfg.scene.build()
    except ValueError as exc:
        errors.append((("scene",), str(exc)))
    if errors:
        raise StudyError(source, [(where(p), m) for p, m in errors])
    if not variants and graph_method:
        variants = [Variant("main", plugins["weights"], plugins["softening"],
                            plugins["criterion"], cfg.reduction)]
    for k, v in enumerate(variants):
        if v.weights.load_passing == "run" and v.reduction.mode != "fixed-point":
            key = ("variants", k, "reduction", "mode") if cfg.variants else ("reduction", "mode")
            errors.append((key, f"weights {v.weights.name!r} pass load by yielded runs, which "
                                "needs mode 'fixed-point'"))
    if errors:
        raise StudyError(source, [(where(p), m) for p, m in errors])
    return Study(config=cfg, text=text, path=path, scene=scene, source=plugins["source"],
                 graph=plugins["graph"], surfaces=plugins["surfaces"], variants=variants,
                 references=[r for r in refs if r is not None], overrides=list(overrides))


def _variants_by_key_path(data: dict, source: str, errors: list) -> dict:
    """``variants: {key.path: [values]}`` as a list of variants, one per combination of the
    values (in the order given, the first key slowest), each named ``key.path=value``.

    A key path (the ``--set`` syntax) starts with a section a variant may set (`VARIANT_KEYS`);
    it is applied to the study's own section (its method preset filled in).
    """
    import copy
    import itertools
    import json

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
        try:
            variant = apply_overrides(variant, [f"{key}={json.dumps(v)}" for key, _, v in combo],
                                      source)
        except StudyError as exc:
            errors.extend((("variants", key), msg) for key, msg in exc.errors)
            continue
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
