"""The pre-run checks: everything that can be checked from a study alone, before any work
(`preflight`), and the sizes and folders the planner and the command line check too."""

from __future__ import annotations

import logging
import os
from pathlib import Path

import numpy as np

from geoslope.io.folder import OutputFolder
from geoslope.model.fields import FIELDS, provided
from geoslope.model.polygon import polygon_area
from geoslope.model.slip_surface import SlipSurface
from geoslope.runtime.progress import note
from geoslope.study.calls import call_plugin, generate, plugin_label, softening_law
from geoslope.study.config import Study

__all__ = ["preflight", "contract_errors", "output_dir_problem", "estimate_particles",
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
        need(v.criterion, section["criterion"],
             provided("reduction", None) | provided("weights", v.weights), v.weights)
    return errors


def preflight(study: Study, outdir: Path | None = None,
              outdir_key: tuple | str = ("outputs", "dir")) -> list[SlipSurface] | None:
    """Everything that can be checked from the study alone, before any work.

    The files the particle source reads (`ParticleSource.check`), the sizes the study
    implies against ``limits`` (trial surfaces, estimated particles), the slope against
    the particle size, each variant's softening law (`softening_law`), the output folder
    (`outdir`, named `outdir_key` in errors) and,
    for generators that do not need the packing, the trial surfaces themselves (at
    least one must cut the slope). Raises `StudyError` listing every problem; returns
    those trial surfaces, or None.
    """
    cfg, scene = study.config, study.scene
    errors: list[tuple[tuple | str, str]] = []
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
    radii = study.source.radius_range() if study.source is not None else None
    if radii is not None:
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
    for v in study.variants:
        unread = [name for name, present in (
            ("layers", len(scene.layers) > 1), ("water_table", scene.water_table is not None),
            ("tension_crack_depth", scene.tension_crack_depth > 0),
            ("tension_crack_water", scene.tension_crack_water > 0))
            if present and name not in v.weights.reads]
        if unread:
            log.warning("%s does not read the scene's %s: its graph FS leaves %s out",
                        plugin_label(v.weights, v.sections.get("weights", "weights")),
                        ", ".join(unread), "them" if len(unread) > 1 else "it")
    facts = []
    if surfaces is not None:
        facts.append(f"{len(surfaces)} trial surfaces cut the slope"
                     + (f" (of {n_surf} tried)" if n_surf is not None else ""))
    if radii is not None:
        facts.append(f"about {n_part:,} particles")
    note("checks passed" + (": " + ", ".join(facts) if facts else ""))
    return surfaces
