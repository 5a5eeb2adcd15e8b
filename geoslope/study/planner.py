"""The planner (``resolution: auto``, ``geoslope plan``): model no more than the scene needs.

From the study, before any DEM work (docs/planner.md has the why of each step):

1. **Pre-search.** The scene-only reference ``planner.reference`` (default Bishop) scores
   every trial surface of the study; the candidates are those within ``planner.fs_window``
   of its minimum FS_0: where the critical surfaces of the other methods can run.
2. **Domain.** The ground is cut to the candidates' reach in x plus a margin of
   ``planner.margin`` slope heights and the sequences' search band (``sequences.band``
   r_max); the base is kept. A study with a reference that runs the packing (a DEM
   reference) keeps its domain: that reference finds its own failure, and on the paper case
   it moved to the cut's wall (docs/planner.md has the measurement).
3. **Particle size.** The coarsest H / r̄ of the measurements (a ``speed_accuracy.csv`` of
   `geoslope chart` in ``planner.measurements``) at which every measured packing method
   (graph, DEM) is within its share of target_error of its finest size: |ΔFS| plus the
   standard error of the difference over the seeds. Without a measurement: the study's size.
   The chart's limit-equilibrium rows likewise give each such reference's coarsest search
   grid within the share of its finest.
4. **Surface search.** A farthest-point coarse subset of the candidate circles (in their
   z-scored parameters) is the starting set of the circle search
   (`geoslope.study.circle_search`, settings ``search``), which the run follows from its
   ``search.starts`` best. The coarse size is the cheapest whose replay of that search on
   the pre-search method's FS finds its minimum within the search's share, and no sparser
   than one coarse circle per compass neighbourhood (n / 27).
5. **DEM run length.** Each reference whose params have ``precision`` (the absolute bracket
   at which its FS bisection stops) stops at 2 · e · FS_0 (the midpoint is then within e),
   if that is coarser than the study's, e being what the particle size and the domain
   leave of target_error (all of it where both are the study's); one with
   ``surface_steps`` reads its failure surface off the slid trial as it ran (0: the FS
   does not depend on it).

Error budget: target_error is split evenly over the parts a method's FS depends on (graph:
particle size, search, domain; DEM: particle size, run length, domain), each against the
same method's converged result; the DEM run length, decided last, takes what the others
leave. A part is *measured* (particle size from the chart, search by
replay, the pre-search method's own FS on the planned domain), *bounded* (the DEM bracket), or
an *allowance* (a cut domain for the graph method: not measurable before the DEM runs).

Expected time: a ``results.h5`` of a full run in ``planner.measurements`` gives each stage's
measured time, scaled: the DEM's by particles × steps (steps ∝ H / r̄), the analysis by the
surfaces scored, a DEM reference also by its trials; references that run side by side
count by the longest (`wall_seconds`). Without one the plan gives those ratios.

Graded packing: for a source with ``grading`` in its params, the plan proposes a packing
fine within the domain margin of the candidates (`fine_region_polygon`) and
``planner.coarse_factor`` × coarser outside (`geoslope.RadiusField`), and chooses it when a
measured graded run of that fine region (a ``results.h5`` in ``planner.measurements``) is
within the particle-size share of a measured full run, method by method, and took less time;
otherwise the plan says why.
"""

from __future__ import annotations

import csv
import json
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from geoslope.model.grading import RadiusField
from geoslope.model.slip_surface import SlipSurface
from geoslope.roles.base import Plugin
from geoslope.roles.registry import PluginError, get_registry
from geoslope.runtime.progress import note
from geoslope.study.chart import radius_changes
from geoslope.study.checks import (
    MIN_HEIGHT_RMAX,
    estimate_particles,
    output_dir_problem,
    preflight,
)
from geoslope.study.circle_search import all_circles
from geoslope.study.config import Study, StudyError, set_item
from geoslope.study.surface_search import SurfaceSearch
from geoslope.study.workers import side_by_side

__all__ = ["Plan", "make_plan", "format_plan", "fine_region_polygon"]

GRADED_TRANSITION = 4.0
"""Width of a planned graded packing's rise from fine to coarse, in fine mean diameters."""


# -- the plan ---------------------------------------------------------------------------

@dataclass(kw_only=True)
class Plan:
    """A planned study and what it was planned from (module docstring).

    fs_window: the candidates' pre-search FS within this fraction of its minimum.
    domain, study_domain: (x_min, x_max, base) m. radii, study_radii: (rmin, rmax) m or None.
    grading: the proposed ``source.grading`` (None: none), graded: whether it is planned,
    graded_ratio: its particles over the uniform packing's, grading_note: why.
    grids: scene-only method -> (its planned search n, its measured error).
    errors: method -> {part: (relative error, how: measured / bounded / allowance)}.
    times: stage -> expected seconds (None without a measured full run), ratios: stage ->
    planned / full. changes: key path -> value, what makes the planned study from the study
    (`Study.derive`).
    """

    path: str
    target_error: float
    share: float
    reference: str
    fs_presearch: float
    fs_reference: dict[str, float]
    fs_window: float
    surfaces_total: int
    candidates: int
    domain: tuple[float, float, float]
    study_domain: tuple[float, float, float]
    radii: tuple[float, float] | None
    study_radii: tuple[float, float] | None
    particles: int | None
    study_particles: int | None
    size_note: str
    grading: dict | None
    graded: bool
    graded_ratio: float | None
    grading_note: str
    coarse: int
    expected_scored: int
    search_note: str
    grids: dict[str, tuple[int, float]]
    dem: dict[str, dict]
    errors: dict[str, dict[str, tuple[float, str]]]
    times: dict[str, float | None]
    ratios: dict[str, float]
    time_basis: str
    notes: list[str]
    changes: dict[str, Any]
    seconds: float
    study: Study = field(repr=False)
    surfaces: list[SlipSurface] = field(repr=False)
    search: SurfaceSearch | None = field(repr=False)

    @property
    def overrides(self) -> list[str]:
        """`changes` as the ``--set`` items that make the planned study, for display."""
        return [set_item(key, value) for key, value in self.changes.items()]

    def expected_error(self, method: str) -> float:
        """Sum of `errors` [method] parts (relative)."""
        return float(sum(e for e, _ in self.errors[method].values()))

    @property
    def expected_seconds(self) -> float | None:
        """The expected wall time (`wall_seconds` of the stage times), None without a
        measured full run."""
        if any(t is None for t in self.times.values()):
            return None
        return wall_seconds(self.times, self.study,
                            overlapped=not self.study.surfaces.needs_analysis)

    def record(self) -> dict:
        """The plan as plain data, for the results file's ``/plan`` (docs/results-format.md)."""
        out = {k: getattr(self, k) for k in (
            "target_error", "share", "reference", "fs_presearch", "fs_reference", "fs_window",
            "surfaces_total", "candidates", "domain", "study_domain", "radii", "study_radii",
            "particles", "study_particles", "grading", "graded", "graded_ratio",
            "grading_note",
            "coarse", "expected_scored", "grids", "dem", "times",
            "ratios", "time_basis", "notes", "overrides", "seconds")}
        out["errors"] = {m: {p: {"error": e, "how": how} for p, (e, how) in parts.items()}
                         for m, parts in self.errors.items()}
        out["expected_error"] = {m: self.expected_error(m) for m in self.errors}
        out["expected_seconds"] = self.expected_seconds
        out["text"] = format_plan(self)
        return out


def make_plan(study: Study, outdir: Path | None = None,
              outdir_key: tuple | str = ("outputs", "dir")) -> Plan:
    """The plan of `study` at its ``target_error`` (module docstring); no DEM work.

    Raises `StudyError` naming the key when the study cannot run, when the pre-search finds
    no admissible surface, or when the planned study fails the pre-run checks (a scene too
    small for any plan).
    """
    t0 = time.perf_counter()
    target = study.config.target_error
    share = target / 3.0
    pre = _presearch(study)
    rows, full, graded = _measurements(study)
    size = _particle_size(study, rows, share)
    domain = _domain(study, pre.candidates, size.radii)
    grids, grid_changes = _reference_grids(study, rows, share)
    graph_name = f"graph method ({study.config.method})"
    grading = _grading(study, pre.candidates, domain.margin, domain.planned, graph_name,
                       size.size, full, graded, share)
    cut = (share, "allowance") if domain.cut else (0.0, "the study's")
    size_parts = _size_parts([graph_name, *(r.name for r in study.references)], size,
                             grading, share)
    dem, dem_changes = _run_lengths(study, target, pre.fs_min, cut[0], size_parts)
    changes = {**size.changes, **domain.changes, **grid_changes,
               **({"source.grading": grading.spec} if grading.chosen else {}), **dem_changes}
    planned, surfaces, surface_fs = _planned_study(study, changes, domain.cut, pre, outdir,
                                                   outdir_key)
    search = _surface_search(planned, surfaces, surface_fs, share, pre.method, size.radii)
    fs_ref, domain_error = _presearch_on_domains(pre.method, study, planned,
                                                 domain.cut or pre.method.name in grids, share)
    errors = _error_parts(graph_name, size_parts, search.error, cut, grids, pre.method.name,
                          bool(fs_ref), domain_error, dem)
    particles, study_particles = _particles(study, planned, size, grading)
    times, ratios, basis = _expected_times(
        study, graded if grading.chosen else full, grading.chosen, dem,
        time.perf_counter() - t0, (particles, study_particles), (size.study_radii, size.radii),
        (len(search.search.coarse) if search.search else search.scored) / len(pre.surfaces))
    return Plan(path=str(study.path or "<study>"), target_error=target, share=share,
                reference=pre.method.name, fs_presearch=pre.fs_min, fs_reference=fs_ref,
                fs_window=study.config.planner.fs_window, surfaces_total=len(pre.surfaces),
                candidates=len(pre.candidates), domain=domain.planned,
                study_domain=domain.study, radii=size.radii, study_radii=size.study_radii,
                particles=particles, study_particles=study_particles, size_note=size.note,
                grading=grading.spec, graded=grading.chosen, graded_ratio=grading.ratio,
                grading_note=grading.note,
                coarse=len(search.search.coarse) if search.search else search.scored,
                expected_scored=search.scored, search_note=search.note, grids=grids, dem=dem,
                errors=errors, times=times, ratios=ratios, time_basis=basis,
                notes=_notes(study, domain, size), changes=changes, seconds=times["plan"],
                study=planned, surfaces=surfaces, search=search.search)


# -- the pre-search ---------------------------------------------------------------------

class _Presearch(NamedTuple):
    """The pre-search: its method, every trial surface of the study, their minimum FS, and
    the candidates (pre-search FS within the FS window of it) with their (m,) FS."""

    method: Plugin
    surfaces: list[SlipSurface]
    fs_min: float
    candidates: list[SlipSurface]
    candidate_fs: np.ndarray


def _presearch(study: Study) -> _Presearch:
    """Score every trial surface of `study` by the pre-search method; `StudyError` naming
    the key if the study cannot be planned or no surface is admissible."""
    if study.source is None:
        raise study.error([(("resolution",), "the planner plans a packing: the study has no "
                            "particle source (section 'source')")])
    surfaces = preflight(study, planning=True)
    if surfaces is None:
        raise study.error([(("surfaces",), f"the planner needs trial surfaces made from the "
                            f"scene alone; {study.surfaces.name!r} needs the packing")])
    method = _presearch_method(study)
    note(f"plan: pre-search, {method.name} on {len(surfaces)} trial surfaces")
    fs = _with(method, search=False).evaluate(study.scene, surfaces, None,
                                              study.config.seed).fs
    if not np.isfinite(fs).any():
        raise study.error([(("surfaces",), f"too small for any plan: the pre-search "
                            f"({method.name}) finds no admissible trial surface")])
    fs_min = float(np.nanmin(fs))
    inside = fs <= fs_min * (1 + study.config.planner.fs_window)
    return _Presearch(method, surfaces, fs_min,
                      [s for s, ok in zip(surfaces, inside, strict=True) if ok], fs[inside])


def _with(plugin, **update):
    """`plugin` with the params fields of `update` that its schema has changed."""
    fields = type(plugin.params).model_fields
    update = {k: v for k, v in update.items() if k in fields}
    return type(plugin)(plugin.params.model_copy(update=update)) if update else plugin


def _presearch_method(study: Study) -> Plugin:
    """The pre-search reference: the study's own entry for it, else its defaults."""
    name = study.config.planner.reference
    given = {r.name: r for r in study.references}
    try:
        cls = get_registry().get("references", name)
    except PluginError as exc:
        raise study.error([(("planner", "reference"), str(exc))]) from None
    if cls.needs_state:
        raise study.error([(("planner", "reference"), f"{name!r} needs the packing; the "
                            "pre-search needs a scene-only reference (a limit-equilibrium "
                            "method)")])
    return given.get(name) or cls(cls.Params())


# -- the measurements -------------------------------------------------------------------

def _measurements(study: Study) -> tuple[list[dict], dict | None, dict | None]:
    """(rows of the speed_accuracy.csv files, the last full run's results summary, the
    last graded run's: its packing's provenance has ``grading``)."""
    rows, full, graded = [], None, None
    for path in study.config.planner.measurements:
        path = Path(path)
        key = ("planner", "measurements")
        if not path.is_file():
            raise study.error([(key, f"{path}: no such file")])
        if path.suffix == ".csv":
            with path.open(encoding="utf-8") as fh:
                rows += list(csv.DictReader(fh))
        elif path.suffix == ".h5":
            import h5py

            with h5py.File(path, "r") as h5:
                refs = h5.get("references", {})
                prov = json.loads(h5["state"].attrs.get("provenance", "{}")) \
                    if "state" in h5 else {}
                run = {"path": str(path), "fs": float(h5.attrs.get("fs_min", np.nan)),
                       "seed": prov.get("seed"), "grading": prov.get("grading"),
                       "timings": {k: float(v) for k, v in h5["timings"].attrs.items()},
                       "counts": json.loads(h5.attrs["counts"]),
                       "references": {n: {"fs": float(g.attrs["fs_min"]),
                                          "trials": len(g["factor"]) if "factor" in g else 0,
                                          "trial_steps": int(g["trial_steps"][()])
                                          if "trial_steps" in g else None}
                                      for n, g in refs.items()}}
            if run["grading"] is None:
                full = run
            else:
                graded = run
        else:
            raise study.error([(key, f"{path}: expected a speed_accuracy.csv (geoslope "
                                "chart) or a results.h5 (geoslope run)")])
    return rows, full, graded


# -- particle size ----------------------------------------------------------------------

class _Size(NamedTuple):
    """The particle size: H / r̄ (None: the study's), {method: its measured error}, why, the
    study's and the planned radii (rmin, rmax) m (None: the source states none), and the
    changes that make it."""

    size: float | None
    errors: dict[str, float]
    note: str
    study_radii: tuple[float, float] | None
    radii: tuple[float, float] | None
    changes: dict[str, Any]


def _particle_size(study: Study, rows: list[dict], share: float) -> _Size:
    """The coarsest measured particle size within `share` that the slope allows (module
    docstring, 3.); the study's without measurements."""
    scene, study_radii = study.scene, study.source.radius_range()
    if study_radii is None:
        return _Size(None, {}, f"the source's ({study.source.name} states no radii: "
                     "ParticleSource.radius_range)", None, None, {})
    if not rows:
        return _Size(None, {}, "the study's: no measured convergence (planner.measurements: "
                     "a speed_accuracy.csv of geoslope chart on this study)", study_radii,
                     study_radii, {})

    def fits(s: float) -> bool:
        rmax = study_radii[1] * (scene.height / s) / (0.5 * sum(study_radii))
        return scene.height >= MIN_HEIGHT_RMAX * rmax

    size, errors, why = _size_from_chart(rows, study, share, fits)
    changes = radius_changes(study, size) if size is not None else {}
    radii = (changes["source.rmin"], changes["source.rmax"]) if changes else study_radii
    return _Size(size, errors, why, study_radii, radii, changes)


def _size_from_chart(rows: list[dict], study: Study, share: float, fits) -> tuple:
    """(H / r̄ or None for the study's, {method: measured error}, note) from the chart's
    graph and DEM rows by particle size; `fits(size)` says whether the scene allows it."""
    by: dict[str, dict[float, dict]] = {}
    for r in rows:
        res = r.get("resolution", "")
        if r.get("family") not in ("graph", "dem") or "%" in res or not res.startswith("H/"):
            continue
        fs = float(r["fs"]) if r.get("fs") not in ("", None) else math.nan
        if not math.isfinite(fs):
            continue
        size = float(res.split("=")[1].split()[0])
        sd = float(r["fs_sd"]) if r.get("fs_sd") not in ("", "nan", None) else 0.0
        by.setdefault(r["method"], {})[size] = {"fs": fs, "sd": 0.0 if math.isnan(sd) else sd,
                                                "n": max(int(r.get("seeds") or 1), 1)}
    if not by:
        return None, {}, "no graph or DEM rows by particle size in the measurements"
    radii = study.source.radius_range()
    own = study.scene.height / (0.5 * sum(radii))
    sizes = sorted({s for m in by.values() for s in m if s <= own * 1.001})
    errors: dict[float, dict[str, float]] = {}
    for s in sizes:
        errs = {}
        for method, m in by.items():
            if s not in m:
                continue
            fine = m[max(m)]
            a = m[s]
            se = math.sqrt(a["sd"] ** 2 / a["n"] + (fine["sd"] ** 2 / fine["n"]
                                                   if s != max(m) else 0.0))
            errs[method] = (abs(a["fs"] - fine["fs"]) + se) / fine["fs"]
        errors[s] = errs
    ok = [s for s in sizes if fits(s) and errors[s] and max(errors[s].values()) <= share]
    def detail(s: float) -> str:
        return ", ".join(f"{m} {e:.1%}" for m, e in errors[s].items())

    if not ok:
        return None, {}, (f"the study's: no measured size within {share:.1%} of the finest "
                          "for every method (|ΔFS| + standard error: "
                          + "; ".join(f"H/r̄ {s:g}: {detail(s)}" for s in sizes) + ")")
    s = min(ok)
    return s, errors[s], (f"H/r̄ {s:g}, the coarsest measured size within {share:.1%} of "
                          f"the finest (|ΔFS| + standard error: {detail(s)})")


# -- domain -----------------------------------------------------------------------------

class _Domain(NamedTuple):
    """The planned domain and the study's, (x_min, x_max, base) m; the margin (m) beyond the
    candidates' reach; why the study's is kept (None: it is not); the changes that make it."""

    planned: tuple[float, float, float]
    study: tuple[float, float, float]
    margin: float
    note: str | None
    changes: dict[str, Any]

    @property
    def cut(self) -> bool:
        return self.planned != self.study


def _domain(study: Study, candidates: Sequence[SlipSurface],
            radii: tuple[float, float] | None) -> _Domain:
    """The ground cut in x to the candidates' reach plus the margin, the base kept; the
    study's whole domain with a reference that runs the packing (docs/planner.md)."""
    cfg, scene = study.config, study.scene
    rmax = radii[1] if radii else 0.0
    margin = cfg.planner.margin * scene.height + cfg.sequences.band * rmax
    lo, hi = _reach(candidates, scene)
    whole = (scene.xmin, scene.xmax, float(scene.base))
    walled = [r.name for r in study.references if r.needs_state]
    if walled:
        return _Domain(whole, whole, margin, f"domain: the study's, for {', '.join(walled)}: "
                       "a reference that runs the packing finds its own failure, which moves "
                       "to a wall brought near (docs/planner.md)", {})
    planned = (float(max(scene.xmin, lo - margin)), float(min(scene.xmax, hi + margin)),
               float(scene.base))
    changes = {"scene.ground": _ground(scene, *planned[:2])} if planned != whole else {}
    return _Domain(planned, whole, margin, None, changes)


def _reach(surfaces: Sequence[SlipSurface], scene) -> tuple[float, float]:
    """(x_min, x_max) m of the parts of `surfaces` below the ground and their crossings."""
    lo, hi = np.inf, -np.inf
    for s in surfaces:
        p = s.sample(400)
        cross = s.ground_crossings(scene)
        xs = np.r_[p[scene.below_ground(p), 0], [] if cross is None else cross[:, 0]]
        lo, hi = min(lo, xs.min()), max(hi, xs.max())
    return float(lo), float(hi)


def fine_region_polygon(surfaces: Sequence[SlipSurface], scene, half_width: float,
                 column: float) -> np.ndarray:
    """(P, 2) m: the graded packing's fine region, a polygon holding every point within
    `half_width` m (normal to the surface) of the parts of `surfaces` below the ground and
    the soil above them: by columns of `column` m in x, each from its lowest such point up
    to one slope height above the highest ground point (the packing is overfilled, then
    trimmed)."""
    pts = []
    for s in surfaces:
        p = s.sample(400)
        t = np.gradient(p, axis=0)
        n = np.c_[-t[:, 1], t[:, 0]] / np.maximum(np.hypot(*t.T), 1e-300)[:, None]
        p, n = p[scene.below_ground(p)], n[scene.below_ground(p)]
        pts += [p + half_width * n, p - half_width * n, p]
    pts = np.concatenate(pts)
    edges = np.arange(pts[:, 0].min(), pts[:, 0].max() + column, column)
    k = np.clip(np.digitize(pts[:, 0], edges) - 1, 0, len(edges) - 2)
    lo = np.full(len(edges) - 1, np.inf)
    np.minimum.at(lo, k, pts[:, 1])
    ok = np.isfinite(lo)
    x0, x1, lo = edges[:-1][ok], edges[1:][ok], lo[ok]
    top = [[x0[0], float(scene.ground[:, 1].max() + scene.height)],
           [x1[-1], float(scene.ground[:, 1].max() + scene.height)]]
    bottom = np.c_[np.ravel(np.c_[x0, x1]), np.repeat(lo, 2)][::-1]
    return np.round(np.vstack([top, bottom]), 4)


def _ground(scene, x0: float, x1: float) -> list[list[float]]:
    """The ground polyline cut to [x0, x1] (m)."""
    g = scene.ground
    inner = g[(g[:, 0] > x0) & (g[:, 0] < x1)]
    pts = [[x0, float(scene.ground_y(x0))], *inner.tolist(), [x1, float(scene.ground_y(x1))]]
    return [[round(float(x), 6), round(float(y), 6)] for x, y in pts]


# -- the limit-equilibrium searches -----------------------------------------------------

def _reference_grids(study: Study, rows: list[dict],
                     share: float) -> tuple[dict[str, tuple[int, float]], dict[str, Any]]:
    """Each limit-equilibrium reference's coarsest measured search within `share`, where
    coarser than the study's: ({method: (n, its measured error)}, the changes)."""
    grids, changes = {}, {}
    for k, r in enumerate(study.references):
        n, err = _grids_from_chart(rows, share).get(r.name, (None, 0.0))
        fields = type(r.params).model_fields
        if n is None or r.needs_state or not {"grid_nx", "grid_ny", "n_radii"} <= set(fields):
            continue
        if n < max(r.params.grid_nx, r.params.grid_ny, r.params.n_radii):
            grids[r.name] = (n, err)
            changes |= {f"references.{k}.{key}": n for key in ("grid_nx", "grid_ny", "n_radii")}
    return grids, changes


def _grids_from_chart(rows: list[dict], share: float) -> dict[str, tuple[int, float]]:
    """Scene-only method -> (the coarsest measured search n (n × n centres × n radii) within
    `share` of its finest, that error), from the chart's limit-equilibrium rows."""
    by: dict[str, dict[int, float]] = {}
    for r in rows:
        res = r.get("resolution", "")
        if r.get("family") == "lem" and res.startswith("search ") and r.get("fs"):
            fs = float(r["fs"])
            if math.isfinite(fs):
                by.setdefault(r["method"], {})[int(res.split()[1].split("×")[0])] = fs
    out = {}
    for method, m in by.items():
        fine = m[max(m)]
        ok = [(n, abs(fs - fine) / fine) for n, fs in m.items() if abs(fs - fine) <= share * fine]
        out[method] = min(ok)
    return out


# -- graded packing ---------------------------------------------------------------------

class _Graded(NamedTuple):
    """The graded packing: its ``source.grading`` (None: none proposed), whether it is
    planned, its particles over the uniform packing's, why, {method: measured |ΔFS| / FS}."""

    spec: dict | None
    chosen: bool
    ratio: float | None
    note: str
    errors: dict[str, float]


def _grading(study: Study, cand: Sequence[SlipSurface], margin: float,
             domain: tuple[float, float, float], graph_name: str,
             planned_size: float | None, full: dict | None, graded: dict | None,
             share: float) -> _Graded:
    """The graded packing (module docstring) on the planned `domain` (x_min, x_max, base
    m): proposed from the candidates `cand`, planned on a measured graded run."""
    src, scene = study.source, study.scene
    factor = study.config.planner.coarse_factor
    radii = src.radius_range()
    why = None
    if "grading" not in type(src.params).model_fields or radii is None:
        why = f"{src.name} takes no `grading` (a radius field) in its params"
    elif getattr(src.params, "grading", None) is not None:
        return _Graded(None, False, None, "graded packing: the study's own (source.grading)", {})
    elif factor <= 1.0:
        why = "planner.coarse_factor is 1"
    elif planned_size is not None:
        why = "the particle size itself is planned coarser; one change at a time"
    if why:
        return _Graded(None, False, None, f"graded packing: not planned ({why})", {})
    fine = fine_region_polygon(cand, scene, margin, 0.5 * margin)
    spec = {"fine_region": fine.tolist(), "coarse_factor": factor,
            "transition": GRADED_TRANSITION}
    poly = np.array([[domain[0], domain[2]], [domain[1], domain[2]],
                     *_ground(scene, domain[0], domain[1])[::-1]])
    field = RadiusField(fine, factor, GRADED_TRANSITION * sum(radii))
    x, y = poly.T
    ratio = field.inverse_square_area(poly, radii[0]) / (
        0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))))
    what = (f"graded packing: fine within {margin:.2f} m of the candidates, radii × "
            f"{factor:g} beyond (a {GRADED_TRANSITION:g}-diameter transition): about "
            f"{ratio:.0%} of the particles")
    if graded is None or full is None:
        return _Graded(spec, False, ratio, f"{what}; not planned without a measured graded "
                       "run against a full one (planner.measurements: the results.h5 of "
                       "each, the graded one run with the --set below)", {})
    g = graded["grading"]
    measured = g.get("fine_region", g.get("band"))  # "band" in packings graded before
    if g.get("coarse_factor") != factor or not np.allclose(np.array(measured), fine):
        return _Graded(spec, False, ratio, f"{what}; not planned: the measured graded run "
                       f"({graded['path']}) has another fine region or coarse factor", {})
    chosen, verdict, errs = _graded_verdict(study, graph_name, full, graded, share)
    return _Graded(spec, chosen, ratio, f"{what}; {verdict}", errs)


def _graded_verdict(study: Study, graph_name: str, full: dict, graded: dict,
                    share: float) -> tuple[bool, str, dict[str, float]]:
    """Whether the measured `graded` run is within `share` of the `full` one, method by
    method (the graph method and every packing method), and took less time: (planned,
    why, {method: relative |ΔFS|})."""
    errs = {graph_name: abs(graded["fs"] / full["fs"] - 1.0)}
    unmeasured = []
    for r in study.references:  # the packing methods: each measured in both runs
        if r.needs_state:
            a, b = (run["references"].get(r.name, {}).get("fs", math.nan)
                    for run in (full, graded))
            if math.isfinite(a) and math.isfinite(b):
                errs[r.name] = abs(b / a - 1.0)
            else:
                unmeasured.append(r.name)
    t_full, t_graded = sum(full["timings"].values()), sum(graded["timings"].values())
    measured = (f"measured, seed {graded['seed']} against seed {full['seed']}: "
                + ", ".join(f"{m} {e:.2%}" for m, e in errs.items())
                + f" (share {share:.2%}); {graded['counts'].get('particles')} particles "
                f"against {full['counts'].get('particles')}, {t_graded:.1f} s against "
                f"{t_full:.1f} s")
    bad = [m for m, e in errs.items() if e > share]
    reasons = ([f"{', '.join(bad)} off by more than the share"] if bad else []) \
        + ([f"no FS of {', '.join(unmeasured)} in both runs"] if unmeasured else []) \
        + (["it took no less time"] if t_graded >= t_full else [])
    if reasons:
        return False, f"not planned: {'; '.join(reasons)} ({measured})", errs
    return True, f"planned ({measured})", errs


def _size_parts(names: list[str], size: _Size, grading: _Graded,
                share: float) -> dict[str, tuple[float, str]]:
    """Method -> the particle-size part of its error, (relative error, how): a planned
    graded packing's measured |ΔFS| (unmeasured: the whole share), else the chart's at the
    planned size (none at the study's size)."""
    if grading.chosen:
        return {n: (grading.errors.get(n, share), "measured (graded run)"
                    if n in grading.errors else "allowance") for n in names}
    return {n: (size.errors.get(n, 0.0), "measured") if size.size else (0.0, "the study's")
            for n in names}


# -- DEM run length ---------------------------------------------------------------------

def _run_lengths(study: Study, target: float, fs_min: float, cut_error: float,
                 size_parts: dict[str, tuple[float, str]]) -> tuple[dict[str, dict],
                                                                     dict[str, Any]]:
    """Each DEM reference's FS bisection stopped at 2 · e · FS_0, e what its particle size
    and the domain (`cut_error`) leave of `target` (module docstring, 5.): ({method: its
    planned and study's precision, trials saved, error, surface_steps}, the changes)."""
    dem: dict[str, dict] = {}
    changes: dict[str, Any] = {}
    for k, r in enumerate(study.references):
        p = r.params
        if not r.needs_state or "precision" not in type(p).model_fields:
            continue
        want = 2.0 * (target - size_parts[r.name][0] - cut_error) * fs_min
        plan_p = max(float(p.precision), want)
        step = float(getattr(p, "step", plan_p))  # bracket width before the bisection
        saved = (_halvings(step, float(p.precision)) - _halvings(step, plan_p)) if step > 0 \
            else 0
        dem[r.name] = {"precision": plan_p, "study_precision": float(p.precision),
                       "trials_saved": int(saved), "error": plan_p / 2.0 / fs_min,
                       "surface_steps": int(getattr(p, "surface_steps", 0))}
        if plan_p > p.precision:
            changes[f"references.{k}.precision"] = plan_p
        if getattr(p, "surface_steps", 0):  # the FS does not depend on it
            changes[f"references.{k}.surface_steps"] = 0
    return dem, changes


def _halvings(width: float, precision: float) -> int:
    """Bisection steps that take a bracket of `width` to at most `precision`."""
    return max(0, math.ceil(math.log2(width / precision)))


# -- the planned study ------------------------------------------------------------------

def _planned_study(study: Study, changes: dict[str, Any], cut: bool, pre: _Presearch,
                   outdir: Path | None,
                   outdir_key: tuple | str) -> tuple[Study, list[SlipSurface], np.ndarray]:
    """The planned study, the candidates that cut its scene and their (m,) pre-search FS;
    `StudyError` if it fails the pre-run checks (a scene too small for any plan)."""
    try:
        planned = study.derive(changes)
        if cut:  # the surfaces that cut the planned scene
            kept = preflight(planned, outdir, outdir_key, planning=True)
        else:
            kept = pre.surfaces
            problem = outdir is not None and output_dir_problem(outdir, planned.path)
            if problem:
                raise planned.error([(outdir_key, f"cannot write the results: {problem}")])
    except StudyError as exc:
        target = study.config.target_error
        raise StudyError(exc.source, [(w, f"too small for any plan at target_error "
                                          f"{target:g}: {m}") for w, m in exc.errors]) from None
    keep = {(s.kind, tuple(np.round(s.params, 9))) for s in kept}
    inside = np.array([(s.kind, tuple(np.round(s.params, 9))) in keep for s in pre.candidates])
    surfaces = [s for s, ok in zip(pre.candidates, inside, strict=True) if ok]
    if not surfaces:
        raise study.error([(("scene",), "too small for any plan: no candidate surface cuts "
                            "the planned domain")])
    return planned, surfaces, pre.candidate_fs[inside]


# -- surface search ---------------------------------------------------------------------

class _Search(NamedTuple):
    """The surface search (None: every candidate is scored), the relative error of its
    replay on the pre-search FS, the surfaces it scores, and what it is."""

    search: SurfaceSearch | None
    error: float
    scored: int
    note: str


def _surface_search(study: Study, surfaces: list[SlipSurface], fs: np.ndarray, share: float,
                    method: Plugin, radii: tuple[float, float] | None) -> _Search:
    """The starting set of the circle search over `surfaces`: the cheapest coarse subset
    whose replay of the search on the pre-search FS (`fs` (n,) on them, `method` on the
    circles it tries) finds a minimum within `share` of the lowest any replay or candidate
    knows (module docstring, 4.; every candidate where none is). The replay
    stops at the planned mean particle radius (`radii` (rmin, rmax) m; H / 40 where the
    source states none) unless ``search.min_step`` is set."""
    config = study.config.search
    if not config.enabled or not all_circles(surfaces) or len(surfaces) <= 1:
        why = ("search: false" if not config.enabled else "the circle search needs circles")
        return _Search(None, 0.0, len(surfaces), f"all {len(surfaces)} candidates ({why})")
    scene = study.scene
    min_step = config.min_step or (0.5 * sum(radii) if radii else scene.height / 40)
    search = SurfaceSearch(surfaces, scene, config, min_step)
    plain = _with(method, search=False)

    def fs_of(circles):
        return plain.evaluate(scene, circles, None, study.config.seed).fs

    first = int(np.nanargmin(fs))
    tried = []  # (coarse, lowest FS its replay found, circles scored), coarse sizes doubling
    m = search.min_coarse
    while True:
        coarse = search.farthest(m, first)
        tried.append((coarse, *search.replay(fs_of, fs, coarse)))
        if m >= search.n:
            break
        m = min(2 * m, search.n)
    known = min(float(np.nanmin(fs)), *(f for _, f, _ in tried))  # the lowest of all
    within = [(n, c, f / known - 1.0) for c, f, n in tried if f / known - 1.0 <= share]
    scored, search.coarse, err = min(within or [(tried[-1][2], tried[-1][0],
                                                 tried[-1][1] / known - 1.0)],
                                     key=lambda t: t[0])
    return _Search(search, err, scored, (
        f"{len(search.coarse)} coarse of {len(surfaces)} candidates (farthest points), the "
        f"starting set of the circle search (the {config.starts} best, down to a "
        f"{min_step:.3g} m step); its replay on the pre-search FS scores {scored} and finds "
        f"its minimum within {err:.2%}"))


# -- expected error ---------------------------------------------------------------------

def _presearch_on_domains(method: Plugin, study: Study, planned: Study, replanned: bool,
                          share: float) -> tuple[dict[str, float], float]:
    """The pre-search method's own critical FS on the study's and the planned scene
    (empty without a search of its own; `replanned`: its search or domain is planned, else
    the planned FS is the study's) and the domain part of its error: their relative
    difference (the whole `share` where unmeasured)."""
    fs_ref = {}
    if "search" in type(method.params).model_fields:
        seed = study.config.seed
        planned_method = next((r for r in planned.references if r.name == method.name), method)
        fs_ref = {"study": float(_with(method, search=True).evaluate(
                      study.scene, [], None, seed).fs_min)}
        fs_ref["planned"] = (float(_with(planned_method, search=True).evaluate(
            planned.scene, [], None, seed).fs_min) if replanned else fs_ref["study"])
    error = (abs(fs_ref["planned"] - fs_ref["study"]) / fs_ref["study"]
             if fs_ref and all(map(math.isfinite, fs_ref.values())) else share)
    return fs_ref, error


def _error_parts(graph_name: str, size_parts: dict[str, tuple[float, str]],
                 search_error: float, cut: tuple[float, str],
                 grids: dict[str, tuple[int, float]], presearch: str, measured: bool,
                 domain_error: float, dem: dict[str, dict]) -> dict:
    """Method -> {part: (relative error, how)} (module docstring, "Error budget"): `cut`
    the domain part of a method that runs the packing, `presearch` the pre-search method
    (its own search `measured` on both domains, or not)."""
    errors = {graph_name: {"particle size": size_parts[graph_name],
                           "search": (search_error, "measured (replay)"), "domain": cut}}
    for name, (_, err) in grids.items():
        errors[name] = {"search": (err, "measured (chart)"), "domain": cut}
    errors[presearch] = {("domain and search" if presearch in grids else "domain"):
                         (domain_error, "measured" if measured else "allowance")}
    for name, d in dem.items():
        errors[name] = {"particle size": size_parts[name],
                        "run length": (d["error"], "bounded"), "domain": cut}
    return errors


# -- expected particles and time --------------------------------------------------------

def _particles(study: Study, planned: Study, size: _Size,
               grading: _Graded) -> tuple[int | None, int | None]:
    """The expected particles of the planned packing and of the study's (None: no radii)."""
    def estimate(s: Study, radii: tuple[float, float] | None) -> int | None:
        porosity = float(getattr(s.source.params, "porosity", 0.18))
        return estimate_particles(s.scene, *radii, porosity) if radii else None

    particles = estimate(planned, size.radii)
    if particles is not None and grading.chosen:
        particles = int(round(particles * grading.ratio))
    return particles, estimate(study, size.study_radii)


def _expected_times(study: Study, run: dict | None, graded: bool, dem: dict,
                    plan_seconds: float, particles: tuple[int | None, int | None],
                    radii: tuple[tuple[float, float] | None, tuple[float, float] | None],
                    s_ratio: float) -> tuple[dict, dict, str]:
    """(stage -> expected s or None, stage -> planned / full, basis): each stage of the
    measured run `run` scaled by particles × steps (steps ∝ H / r̄), the analysis by the
    surfaces scored (`s_ratio`, the starting set over the study's surfaces, × the steps'
    ratio), the circle search by the steps' ratio (it scores about as many circles from
    any starting set: its budget and stopping step), a DEM reference also by its trials, in
    slid-trial units (its trials and the `surface_steps` its slid trial runs on for the
    failure surface). particles: (planned, the study's); radii: (the study's, planned)
    (rmin, rmax) m. A planned `graded` packing's `run` is its measured graded run, taken
    as is (its settling is not particles × steps of the uniform one: docs/planner.md,
    "Graded packings")."""
    planned_particles, study_particles = particles
    p_ratio = 1.0 if graded else (planned_particles / study_particles
                                  if planned_particles and study_particles else 1.0)
    r_ratio = (sum(radii[0]) / sum(radii[1])) if radii[1] else 1.0
    dem_ratio = p_ratio * r_ratio
    ratios = {"source": dem_ratio, "graph": p_ratio, "sequences": s_ratio * r_ratio,
              "reduction": s_ratio * r_ratio, "search": r_ratio}
    for r in study.references:
        key = f"reference:{r.name}"
        ratios[key] = dem_ratio if r.needs_state else 1.0
        if r.name in dem and run and run["references"].get(r.name, {}).get("trials"):
            trials, d = run["references"][r.name]["trials"], dem[r.name]
            steps = float(run["references"][r.name].get("trial_steps")  # older files: 20,000
                          or getattr(r.params, "steps", None) or 20_000)
            run_on = d["surface_steps"] / steps  # the slid trial runs on for its surface
            ratios[key] *= max(trials - d["trials_saved"], 1) / (trials + run_on)
    times: dict[str, float | None] = {"plan": plan_seconds}
    if run:
        measured = run["timings"]
        times |= {stage: measured.get(stage, 0.0) * ratio for stage, ratio in ratios.items()}
        overlapped = not study.surfaces.needs_analysis  # its surfaces known after the source
        basis = (f"measured full run: {wall_seconds(measured, study, overlapped):.1f} s "
                 f"({', '.join(f'{k} {v:.1f}' for k, v in measured.items())})")
        if graded:
            basis = f"the measured graded run ({run['path']}): " + basis.split(": ", 1)[1]
    else:
        times |= dict.fromkeys(ratios)
        basis = ("no measured full run (planner.measurements: its results.h5); planned / "
                 "full by stage: " + ", ".join(f"{k} ×{v:.2f}" for k, v in ratios.items()))
    return times, ratios, basis


def _notes(study: Study, domain: _Domain, size: _Size) -> list[str]:
    """What the plan keeps of the study, and why."""
    notes = [domain.note] if domain.note else []
    if size.size is not None and study.source.params.model_dump().get("calibrate"):
        notes.append("a new particle size is calibrated once (cached), not in the times")
    notes.append("the source's equilibrium ratio is the study's (not planned: on the paper "
                 "case the graph FS moved by up to 1.6 %, not monotonically, between 1e-4 and "
                 "3e-3, for under 10 % of the source's steps; docs/planner.md item 6)")
    return notes


def wall_seconds(times: dict[str, float], study: Study, overlapped: bool = False) -> float:
    """Wall time (s) of stage times {stage: s}: their sum, the references that run side by
    side (`geoslope.study.workers.side_by_side`) counted by the longest; `overlapped`: those
    started right after the source (a run whose surfaces are made before the packing: its
    starting set, when the circle search follows), so the stages after the source count
    only if longer."""
    together = {f"reference:{name}" for name in side_by_side(study)}
    longest = max((t for k, t in times.items() if k in together), default=0.0)
    rest = {k: t for k, t in times.items() if k not in together}
    before = sum(t for k, t in rest.items() if k in ("plan", "source"))
    after = sum(rest.values()) - before
    return float(before + (max(after, longest) if overlapped and together else
                           after + longest))


def _area(d: tuple[float, float, float], scene) -> float:
    x = np.linspace(d[0], d[1], 400)
    return float(np.trapezoid(scene.ground_y(x) - d[2], x))


def format_plan(plan: Plan) -> str:
    """The plan as printed by ``geoslope plan`` and before a ``resolution: auto`` run."""
    scene = plan.study.scene
    x0, x1, b = plan.domain
    sx0, sx1, sb = plan.study_domain
    lines = [f"plan for {plan.path}: target_error {plan.target_error:.1%} (each method "
             f"against its own converged result; {plan.share:.2%} per part)"]
    ref = (f"; its own search {plan.fs_reference['study']:.4f} on the study's domain, "
           f"{plan.fs_reference['planned']:.4f} on the planned one" if plan.fs_reference
           else "")
    lines.append(f"  pre-search: {plan.reference} on the study's {plan.surfaces_total:,} trial "
                 f"surfaces: minimum FS {plan.fs_presearch:.4f}{ref}")
    lines.append(f"  candidates: {plan.candidates} surfaces within {plan.fs_window:.0%} of it")
    lines.append(f"  domain: x {x0:.2f}–{x1:.2f} m, base y {b:.2f} m (the study's: x "
                 f"{sx0:g}–{sx1:g} m, base {sb:g} m); ground area {_area(plan.domain, scene):.1f}"
                 f" of {_area(plan.study_domain, scene):.1f} m²")
    if plan.radii:
        h = scene.height / (0.5 * sum(plan.radii))
        lines.append(f"  particle size: r {plan.radii[0]:.4g}–{plan.radii[1]:.4g} m "
                     f"(H/r̄ {h:.0f}): {plan.size_note}")
    else:
        lines.append(f"  particle size: {plan.size_note}")
    lines.append(f"  {plan.grading_note}")
    if plan.grading and not plan.graded:
        lines.append(f"    measure it: --set '{set_item('source.grading', plan.grading)}'")
    if plan.particles is not None:
        lines.append(f"  expected particles: {plan.particles:,} (the study's: "
                     f"{plan.study_particles:,})")
    lines.append(f"  surface search: {plan.search_note}; the study scores "
                 f"{plan.surfaces_total:,}")
    for name, (n, err) in plan.grids.items():
        lines.append(f"  {name}'s own search: {n} × {n} centres × {n} radii, then its "
                     f"refinement (measured within {err:.2%} of its finest search)")
    for name, d in plan.dem.items():
        lines.append(f"  DEM run length, {name}: FS bisection to a {d['precision']:.3g} "
                     f"bracket (the study's {d['study_precision']:.3g}, {d['trials_saved']} "
                     f"trials fewer; within {d['error']:.2%} of FS {plan.fs_presearch:.2f})"
                     + (f"; its failure surface read off the slid trial as it ran, not after "
                        f"{d['surface_steps']:,} more steps (no FS change)"
                        if d["surface_steps"] else ""))
    for method, parts in plan.errors.items():
        detail = ", ".join(f"{p} {e:.2%} ({how})" for p, (e, how) in parts.items())
        lines.append(f"  expected error, {method}: ≤ {plan.expected_error(method):.2%} "
                     f"({detail})")
    total = plan.expected_seconds
    if total is not None:
        lines.append(f"  expected time: {total:.1f} s (" + ", ".join(
            f"{k} {v:.1f}" for k, v in plan.times.items()) + f"); basis: {plan.time_basis}")
    else:
        lines.append(f"  expected time: plan {plan.seconds:.1f} s, the rest: "
                     f"{plan.time_basis}")
    lines += [f"  note: {n}" for n in plan.notes]
    lines.append("  overrides: " + (" ".join(f"--set '{o}'" for o in plan.overrides)
                                    or "(none: the study as written)"))
    return "\n".join(lines)
