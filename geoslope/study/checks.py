"""The pre-run checks: everything that can be checked from a study alone, before any work
(`preflight`), and the sizes and folders the planner and the command line check too."""

from __future__ import annotations

import logging
import os
from pathlib import Path

import numpy as np

from geoslope.io.folder import OutputFolder
from geoslope.model.fields import EDGE_STATE_FIELDS, FIELDS, provided
from geoslope.model.polygon import polygon_area
from geoslope.model.slip_surface import SlipSurface
from geoslope.runtime.progress import note
from geoslope.study.calls import call_plugin, generate, plugin_label, softening_law
from geoslope.study.config import Study, StudyError

__all__ = ["preflight", "contract_errors", "kind_warnings", "plausibility",
           "output_dir_problem", "estimate_particles", "critical_crack_depth",
           "MIN_HEIGHT_RMAX", "MIN_FOUNDATION_RMAX"]

log = logging.getLogger("geoslope")

# a slope must be this many largest radii high (5 diameters), and the foundation below the
# toe this many (2 diameters) deep
MIN_HEIGHT_RMAX = 10.0
MIN_FOUNDATION_RMAX = 4.0


def estimate_particles(scene, rmin: float, rmax: float, porosity: float = 0.18) -> int:
    """Disks of radii uniform in [rmin, rmax] that fill the soil polygon at `porosity`."""
    area = polygon_area(scene.polygon())
    mean_r2 = (rmin * rmin + rmin * rmax + rmax * rmax) / 3.0
    return int(round(area * (1.0 - porosity) / (np.pi * mean_r2)))


def critical_crack_depth(material) -> float:
    """Rankine's depth of the tension zone, 2c / γ · tan(45° + φ/2) (m): below it the active
    stress is compressive and a crack cannot stay open."""
    return float(2.0 * material.cohesion / material.unit_weight
                 * np.tan(np.radians(45.0 + material.friction_angle / 2.0)))


def _materials(cfg) -> list[tuple[tuple, object]]:
    """(key path, Material) of every material of the ``scene`` section."""
    out = [(("scene", "material"), cfg.material)]
    out += [(("scene", "layers", k, "material"), lay.material) for k, lay in enumerate(cfg.layers)]
    if cfg.weak_layer is not None:
        out.append((("scene", "weak_layer", "material"), cfg.weak_layer.material))
        if cfg.weak_layer.below is not None:
            out.append((("scene", "weak_layer", "below"), cfg.weak_layer.below))
    return out


def _unit_problems(cfg, height: float) -> tuple[list, list]:
    """(refusals, warnings), each (key path, message): units of the materials and angles
    against physical ranges and against each other (docs/validation.md, "Plausibility")."""
    refuse, warn = [], []
    if cfg.ground is None and cfg.angle < 1.6:
        refuse.append((("scene", "angle"), f"{cfg.angle:g}: degrees expected; an angle below "
                       f"1.6 reads as radians ({np.degrees(cfg.angle):.4g}°?)"))
    for path, m in _materials(cfg):
        if m.unit_weight < 100:
            refuse.append((path + ("unit_weight",), f"{m.unit_weight:g}: N/m³ expected; this "
                           f"reads as kN/m³ (write {m.unit_weight * 1e3:g})"))
        elif not 5e3 <= m.unit_weight <= 4e4:
            warn.append((path + ("unit_weight",), f"{m.unit_weight:g} N/m³ lies outside the "
                         "soils' and rocks' 5,000-40,000 N/m³"))
        ratio = m.cohesion / (m.unit_weight * height)
        if 0 < m.cohesion < 100 and ratio < 1e-3 and m.unit_weight >= 100:
            refuse.append((path + ("cohesion",), f"{m.cohesion:g}: Pa expected; c / (γH) = "
                           f"{ratio:.2g} reads as kPa (write {m.cohesion * 1e3:g})"))
        if 0 < m.friction_angle < 1.6:
            warn.append((path + ("friction_angle",), f"{m.friction_angle:g}°: degrees "
                         f"expected; radians would be {np.degrees(m.friction_angle):.4g}°"))
    return refuse, warn


def _ground_problems(cfg, scene) -> tuple[list, list]:
    """(refusals, warnings): water table, layer tops and the tension crack against the
    ground."""
    out, warn = [], []
    x = np.unique(np.concatenate([np.linspace(scene.xmin, scene.xmax, 401), scene.ground[:, 0]]))
    ground, tol = scene.ground_y(x), 1e-3 * scene.height
    if scene.water_table is not None:
        table = np.interp(x, *scene.water_table.T)
        over, k = table - ground, int(np.argmax(table - ground))
        where = f"lies {over[k]:.3g} m above the ground at x = {x[k]:.4g} m"
        if table.max() > ground.max() + tol:
            out.append((("scene", "water_table"), f"{where}, above the crest (y = "
                        f"{ground.max():g} m): the slope would stand in a lake, and the pore "
                        "pressures hold no free water above the ground; lower the table"))
        elif over[k] > tol:
            warn.append((("scene", "water_table"), f"{where}: the pore pressures below it "
                         "count, but the free water's weight on the ground is not modelled"))
    for k, lay in enumerate(cfg.layers):
        top = np.interp(x, *np.array(lay.top, float).T)
        if np.all(top >= ground - tol):
            out.append((("scene", "layers", k, "top"), "lies at or above the ground "
                        "everywhere: the layer would replace the soil above it; lower it"))
        elif np.all(top <= scene.base):
            out.append((("scene", "layers", k, "top"), f"lies at or below the base (y = "
                        f"{scene.base:g} m) everywhere: the layer is not in the domain"))
    z, zc = scene.tension_crack_depth, critical_crack_depth(scene.material)
    if z > 0 and (z >= scene.height or z > zc):
        out.append((("scene", "tension_crack_depth"), f"{z:g} m: deeper than the slope can "
                    f"hold a crack open: Rankine's tension zone 2c/γ·tan(45°+φ/2) is "
                    f"{zc:.3g} m and the slope {scene.height:g} m high; give at most "
                    f"{min(zc, scene.height):.3g} m"))
    return out, warn


def plausibility(study: Study) -> tuple[list[tuple[tuple, str]], list[tuple[tuple, str]]]:
    """(refusals, warnings) of the study's scene: units, and what lies against the ground
    (docs/validation.md, "Plausibility"), each (key path, message)."""
    refuse, warn = _unit_problems(study.config.scene, study.scene.height)
    ground_refuse, ground_warn = _ground_problems(study.config.scene, study.scene)
    return refuse + ground_refuse, warn + ground_warn


def output_dir_problem(path: Path, study_path: Path | None = None) -> str | None:
    """Why results of the study file `study_path` could not be written to folder `path`
    (None: they can): not a folder, no permission, or what `OutputFolder` refuses (files
    geoslope did not write, another study's folder, another run's lock); no side effects."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        return f"{path} exists and is not a folder"
    probe = path
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        return f"{path}: {probe} is a file, not a folder"
    if not os.access(probe, os.W_OK | os.X_OK):
        return f"{path}: no permission to write in {probe}"
    return OutputFolder(path, study_path).problem()


def _section_path(section: str) -> tuple:
    return tuple(int(p) if p.isdigit() else p for p in section.split("."))


def contract_errors(study: Study) -> list[tuple[tuple, str]]:
    """What the study's plugins read that no earlier stage provides, and the plugins that
    need the packing in a study without a particle source (docs/plugin-authoring.md).

    Each stage may read the fields (`geoslope.FIELDS`) of the core's locations it comes
    after and those the plugins of earlier stages write. Returns (section, message) pairs.
    """
    errors: list[tuple[tuple, str]] = []
    has_state = study.source is not None
    makers = {"state": study.source, "graph": study.graph if has_state else None,
              "surfaces": study.surfaces}
    have = {loc: provided(loc, maker) for loc, maker in makers.items()}
    scene = provided("scene", None)

    def why(name: str, reader, weights) -> str:
        loc = FIELDS[name].location
        maker = weights if loc == "weights" and reader.role == "criterion" else makers.get(loc)
        if maker is not None:
            return f"{name}: {maker.role} plugin {maker.name!r} does not write it"
        if loc in makers:
            return f"{name}: the study has no {loc} stage"
        return f"{name} ({loc}) is not available to a {reader.role} plugin"

    def need(plugin, section: str, available: set[str], weights=None) -> None:
        missing = [n for n in plugin.reads if n not in available]
        if missing:
            errors.append((_section_path(section), f"{plugin_label(plugin, section)} reads "
                           "fields no earlier stage provides: "
                           + "; ".join(why(n, plugin, weights) for n in missing)))

    for section, plugin in [("surfaces", study.surfaces),
                            *((f"references.{k}", r) for k, r in enumerate(study.references))]:
        if plugin.needs_state and not has_state:
            errors.append((_section_path(section), f"{plugin_label(plugin, section)} needs "
                           "the packing (needs_state = True), but the study has no particle "
                           "source (section 'source')"))
    if study.source is not None:
        need(study.source, "source", scene)
    need(study.surfaces, "surfaces",
         scene | (have["state"] if study.surfaces.needs_state else set())
         | (have["graph"] if study.surfaces.needs_analysis else set()))
    if study.graph is not None and has_state:
        need(study.graph, "graph", scene | have["state"])
    for k, ref in enumerate(study.references):
        need(ref, f"references.{k}", scene | have["surfaces"] | have["state"])
    upstream = scene | have["state"] | have["graph"] | have["surfaces"] | provided(
        "sequence", None)
    for v in study.variants:
        section = {role: v.sections.get(role, role) for role in ("weights", "softening",
                                                                   "criterion")}
        need(v.weights, section["weights"], upstream, v.weights)
        need(v.softening, section["softening"], scene, v.weights)
        need(v.criterion, section["criterion"], provided("reduction", None)
             | provided("weights", v.weights) | (have["state"] & set(EDGE_STATE_FIELDS)),
             v.weights)
    return errors


def _unread_scene(study: Study) -> list[str]:
    """One sentence for each weight model that does not read a scene field the scene uses."""
    scene, out = study.scene, []
    for v in study.variants:
        unread = [name for name, present in (
            ("layers", len(scene.layers) > 1), ("water_table", scene.water_table is not None),
            ("tension_crack_depth", scene.tension_crack_depth > 0),
            ("tension_crack_water", scene.tension_crack_water > 0))
            if present and name not in v.weights.reads]
        if unread:
            out.append(f"{plugin_label(v.weights, v.sections.get('weights', 'weights'))} "
                       f"does not read the scene's {', '.join(unread)}: its graph FS leaves "
                       f"{'them' if len(unread) > 1 else 'it'} out")
    return out


def kind_warnings(study: Study, surfaces: list[SlipSurface] | None) -> list[str]:
    """One sentence for each reference that cannot take a kind of the study's surfaces
    (`ReferenceMethod.kinds`): those of `surfaces` if made, else those the generator
    declares (`SurfaceGenerator.kinds`; none if it does not)."""
    kinds = ({s.kind for s in surfaces} if surfaces is not None
             else set(study.surfaces.kinds or ()))
    out = []
    for k, ref in enumerate(study.references):
        refused = sorted(kinds - set(ref.kinds)) if ref.kinds is not None else []
        if refused:
            out.append(f"{plugin_label(ref, f'references.{k}')} cannot take surface kind "
                       f"{', '.join(refused)} (it takes {', '.join(ref.kinds)}), which "
                       f"{plugin_label(study.surfaces, 'surfaces')} makes: the run marks it "
                       "not evaluated on those surfaces")
    return out


def _idle_keys(study: Study, planning: bool) -> list[tuple[tuple, str]]:
    """Keys given that have no effect without another (refusals)."""
    cfg = study.config
    if planning or cfg.resolution == "auto":
        return []
    return [((key,), f"has no effect without resolution: auto (resolution is "
             f"{cfg.resolution!r}); set resolution: auto or leave {key} out")
            for key in ("target_error", "planner") if key in cfg.model_fields_set]


def _sweep_key_errors(study: Study) -> list[tuple[tuple, str]]:
    """Each swept key path applied with its first value: a key the study has not refused."""
    sweep = study.config.sweep
    if sweep is None:
        return []
    trials = [(("sweep", "values", key), {key: values[0]}) for key, values in sweep.values.items()]
    trials += [(("sweep", "variants", name), sets) for name, sets in sweep.variants.items()]
    errors = []
    for path, changes in trials:
        try:
            study.derive({**changes, "sweep": None, "seeds": None})
        except StudyError as exc:
            errors += [(path, f"{where.split(': ', 1)[-1]}: {msg}" if where else msg)
                       for where, msg in exc.errors]
    return errors


def _particle_errors(study: Study) -> tuple[int | None, list[tuple[tuple, str]]]:
    """The estimated particle count (None without a particle size) and the sizes the
    particles imply against ``limits`` and the slope."""
    cfg, scene = study.config, study.scene
    radii = study.source.radius_range() if study.source is not None else None
    if radii is None:
        return None, []
    errors = []
    rmin, rmax = radii
    porosity = float(getattr(study.source.params, "porosity", 0.18))
    n_part = estimate_particles(scene, rmin, rmax, porosity)
    if n_part > cfg.limits.particles:
        errors.append((("source",), f"about {n_part:,} particles (soil area, radii "
                       f"{rmin}-{rmax} m, porosity {porosity}), more than limits.particles "
                       f"= {cfg.limits.particles:,}; use larger particles or a smaller "
                       f"slope, or raise the limit (limits: {{particles: {n_part}}})"))
    if scene.height < MIN_HEIGHT_RMAX * rmax:
        errors.append((("scene", "height"), f"a {scene.height:g} m slope is too small for "
                       f"particles of radius up to {rmax} m: it must be at least "
                       f"{MIN_HEIGHT_RMAX / 2:g} diameters ({MIN_HEIGHT_RMAX * rmax:g} m) "
                       "high; use smaller particles (source.rmax) or a higher slope"))
    foundation = float(scene.toe[1] - scene.base)
    if foundation < MIN_FOUNDATION_RMAX * rmax:
        errors.append((("scene", "toe"), f"the soil below the toe ({foundation:g} m, toe y "
                       f"- base) must be at least {MIN_FOUNDATION_RMAX / 2:g} particle "
                       f"diameters ({MIN_FOUNDATION_RMAX * rmax:g} m) deep"))
    return n_part, errors


def preflight(study: Study, outdir: Path | None = None,
              outdir_key: tuple | str = ("outputs", "dir"),
              planning: bool = False) -> list[SlipSurface] | None:
    """Everything that can be checked from the study alone, before any work.

    The files the particle source reads (`ParticleSource.check`), the sizes the study
    implies against ``limits`` (trial surfaces, estimated particles), the slope against
    the particle size, each variant's softening law (`softening_law`), the output folder
    (`outdir`, named `outdir_key` in errors), the scene's `plausibility`, the swept keys,
    keys with no effect without another (`planning`: the planner checks, target_error
    counts) and,
    for generators that do not need the packing, the trial surfaces themselves (at
    least one must cut the slope). Raises `StudyError` listing every problem; returns
    those trial surfaces, or None.
    """
    cfg, scene = study.config, study.scene
    errors, warnings = plausibility(study)
    errors += _idle_keys(study, planning) + _sweep_key_errors(study)
    for path, msg in warnings:
        log.warning("%s: %s: %s", study.source_name, ".".join(map(str, path)), msg)
    n_surf = study.surfaces.count(scene)
    if n_surf is not None and n_surf > cfg.limits.surfaces:
        errors.append((("surfaces",), f"the study implies {n_surf:,} trial surfaces, more than "
                       f"limits.surfaces = {cfg.limits.surfaces:,}; coarsen the grid, or raise "
                       f"the limit (limits: {{surfaces: {n_surf}}})"))
    if study.source is not None:
        try:
            call_plugin(study.source, "source", "check", scene, value_errors=False)
        except ValueError as exc:
            errors.append((("source",), str(exc)))
    n_part, size_errors = _particle_errors(study)
    errors += size_errors
    for v in study.variants:  # each softening law, on the broken fractions the engine meets
        section = v.sections.get("softening", "softening")
        try:
            softening_law(v.softening, section, scene.material.tan_phi)
        except ValueError as exc:
            errors.append((_section_path(section), str(exc)))
    if outdir is not None and (problem := output_dir_problem(outdir, study.path)):
        errors.append((outdir_key, f"cannot write the results: {problem}"))
    errors += contract_errors(study)
    surfaces = None
    if not errors and not study.surfaces.needs_state:
        try:
            surfaces = generate(study.surfaces, scene, None, value_errors=False)
        except ValueError as exc:
            errors.append((("surfaces",), str(exc).removeprefix("surfaces: ")))
    if errors:
        raise study.error(errors)
    for warning in _unread_scene(study) + kind_warnings(study, surfaces):
        log.warning("%s", warning)
    facts = []
    if surfaces is not None:
        facts.append(f"{len(surfaces)} trial surfaces cut the slope"
                     + (f" (of {n_surf} tried)" if n_surf is not None else ""))
    if n_part is not None:
        facts.append(f"about {n_part:,} particles")
    note("checks passed" + (": " + ", ".join(facts) if facts else ""))
    return surfaces
