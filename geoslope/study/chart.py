"""Speed against accuracy: every method a study can run, timed and scored (`geoslope chart`).

Each method runs at several resolutions, stage by stage through the study runner, and is
scored against the study's reference, the converged value: the critical FS of the finest
search of one limit-equilibrium method (default Bishop; `ChartOptions.reference`). A row:

- a scene-only reference method (every installed one: the limit-equilibrium methods, the
  log-spiral bound) at its own critical-circle search, ``lem_grids`` centres per axis and
  radii per centre (methods without a search grid run once);
- the graph method (each variant of the study) at particle sizes H / r̄ (``sizes``; the
  radii keep the study's rmin : rmax) and, at the study's own size, on random fractions of
  the study's trial surfaces (``densities``); its time includes building the packing;
- each DEM reference of the study (those that need a packing) at ``dem_sizes``, on the
  packings of the graph method (the time includes building the packing; the failure
  surface is not read, ``surface_steps = 0``).

Graph and DEM rows are the mean over ``seeds`` (DEM seeds), with the standard deviation.
Times are wall-clock seconds with Numba caches warm (each scene-only method, and the
graph method at the coarsest size, runs once untimed first). The error is
``|FS − FS_ref| / FS_ref``. The Pareto front is the set of rows no other row beats in both
time and error (the reference row, scored against itself, is left out).
"""

from __future__ import annotations

import csv
import math
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from geoslope.io.tables import text_table
from geoslope.roles.registry import get_registry
from geoslope.runtime.progress import note
from geoslope.study.checks import preflight
from geoslope.study.config import Study, StudyError, load_study
from geoslope.study.run import analyse, run_study, search_circles

__all__ = ["ChartOptions", "QUICK", "ChartRow", "Chart", "pareto_front", "speed_accuracy",
           "write_chart", "format_table", "radius_changes"]

STUDY_SIZE = "study"
"""In `ChartOptions.sizes` / ``dem_sizes``: the study's own particle size."""

STAGES = ("source", "surfaces", "graph", "sequences", "reduction", "search", "method")
"""Per-stage time columns of the CSV (``time_<stage>``, s): the graph method's stages, and
``method`` for a reference method's own run."""


@dataclass(frozen=True)
class ChartOptions:
    """What `speed_accuracy` runs.

    seeds: DEM seeds of the graph and DEM rows. sizes, dem_sizes: H / r̄ (r̄ the mean radius)
    of the graph and the DEM rows, or ``"study"`` for the study's own radii. densities:
    fractions in (0, 1] of the study's trial surfaces scored at the study's own size.
    lem_grids: centres per axis and radii per centre of the scene-only methods' searches;
    reference_grid: the same for the reference. reference: the scene-only method whose
    finest search is the reference.
    """

    seeds: tuple[int, ...] = (1, 2, 3)
    sizes: tuple[float | str, ...] = (20.0, 30.0, 45.0, 60.0, 90.0, STUDY_SIZE)
    dem_sizes: tuple[float | str, ...] = (30.0, 45.0, STUDY_SIZE)
    densities: tuple[float, ...] = (1.0, 0.3, 0.1)
    lem_grids: tuple[int, ...] = (5, 10, 15, 25)
    reference_grid: int = 40
    reference: str = "bishop"

    def check(self) -> None:
        """Raise ValueError naming the option (``--seeds`` ...) of a bad value."""
        def fail(option: str, msg: str) -> None:
            raise ValueError(f"--{option}: {msg}")

        if not self.seeds or min(self.seeds) < 0 or len(set(self.seeds)) != len(self.seeds):
            fail("seeds", f"expected distinct seeds >= 0, got {list(self.seeds)}")
        for option, sizes in (("sizes", self.sizes), ("dem-sizes", self.dem_sizes)):
            for s in sizes:
                if s != STUDY_SIZE and not (isinstance(s, int | float) and math.isfinite(s)
                                            and s > 0):
                    fail(option, f"expected H / r̄ > 0 or {STUDY_SIZE!r}, got {s!r}")
            if len(set(sizes)) != len(sizes):
                fail(option, f"expected distinct sizes, got {list(sizes)}")
        if not self.sizes:
            fail("sizes", "expected at least one size")
        if not self.densities or not all(0 < d <= 1 for d in self.densities):
            fail("densities", f"expected fractions in (0, 1], got {list(self.densities)}")
        if not self.lem_grids or min(self.lem_grids) < 1:
            fail("lem-grids", f"expected grid sizes >= 1, got {list(self.lem_grids)}")
        if self.reference_grid < max(self.lem_grids):
            fail("reference-grid", f"the reference's search ({self.reference_grid}) must be "
                 f"at least the finest of --lem-grids ({max(self.lem_grids)})")


QUICK = ChartOptions(seeds=(1, 2), sizes=(20.0, 30.0, STUDY_SIZE), dem_sizes=(20.0,),
                     densities=(1.0, 0.3), lem_grids=(5, 15), reference_grid=25)
"""``--quick``: fewer seeds, sizes, densities and searches, for trying the machinery."""


@dataclass
class ChartRow:
    """One marker of the chart: a method at one resolution (mean over seeds where it has them).

    times: median wall time (s) of each stage over the seeds with an FS (a median, so that a
    one-time cache fill, e.g. a particle source's calibration, does not count); seconds:
    their sum; seconds_sd: standard deviation of the seeds' total times.
    fs, fs_sd: mean and standard deviation of the FS over those seeds (sd NaN for one).
    error: ``|fs − reference| / reference``; error_sd: ``fs_sd / reference``.
    calibration: the one-time calibration time (s) the packing's provenance records
    (``provenance["calibration"]["seconds"]``, cached by the source), NaN without one.
    """

    method: str
    family: str  # "graph", "dem", "lem" (a scene-only method)
    resolution: str
    seeds: int = 0
    particles: float = float("nan")
    surfaces: int = 0
    seconds: float = float("nan")
    seconds_sd: float = float("nan")
    fs: float = float("nan")
    fs_sd: float = float("nan")
    error: float = float("nan")
    error_sd: float = float("nan")
    times: dict[str, float] = field(default_factory=dict)
    calibration: float = float("nan")
    is_reference: bool = False
    pareto: bool = False
    note: str = ""


@dataclass
class Chart:
    """The rows of a chart, and what they are scored against."""

    title: str
    reference: str  # e.g. "bishop, search 40 × 40 centres × 40 radii"
    reference_fs: float
    rows: list[ChartRow]
    wall_time: float


def pareto_front(seconds: Sequence[float], error: Sequence[float]) -> np.ndarray:
    """(n,) bool: the points no other point beats in both time and error (both minimised).

    A point is dominated when another is no worse in both and better in one; points with a
    NaN are never on the front. Equal points are all on it.
    """
    t, e = np.asarray(seconds, float), np.asarray(error, float)
    ok = np.isfinite(t) & np.isfinite(e)
    front = ok.copy()
    for i in np.flatnonzero(ok):
        better = ok & (t <= t[i]) & (e <= e[i]) & ((t < t[i]) | (e < e[i]))
        front[i] = not better.any()
    return front


def radius_changes(study: Study, size: float | str) -> dict[str, float]:
    """The changes (`Study.derive`) giving the source mean radius H / `size`, keeping
    rmin : rmax (none for the study's size)."""
    if size == STUDY_SIZE:
        return {}
    radii = study.source.radius_range()
    if radii is None:
        raise ValueError(f"--sizes: the source {study.source.name} has no particle radii to "
                         f"change; use --sizes {STUDY_SIZE} --dem-sizes {STUDY_SIZE}")
    rmin, rmax = radii
    mean = _height(study) / float(size)
    scale = mean / (0.5 * (rmin + rmax))
    return {"source.rmin": rmin * scale, "source.rmax": rmax * scale}


def _height(study: Study) -> float:
    """Slope height H (m): crest above toe."""
    return float(abs(study.scene.crest[1] - study.scene.toe[1]))


def _size_label(study: Study, size: float | str) -> str:
    if size != STUDY_SIZE:
        return f"H/r̄ = {float(size):g}"
    rmin, rmax = study.source.radius_range() or (float("nan"), float("nan"))
    return f"H/r̄ = {_height(study) / (0.5 * (rmin + rmax)):.0f} (study)"


def _timed(fn, *args):
    t0 = time.perf_counter()
    out = fn(*args)
    return out, time.perf_counter() - t0


def _aggregate(row: ChartRow, runs: list[dict], failed: list[str]) -> ChartRow:
    """Fill `row` from per-seed runs (``seed``, ``fs``, ``times``, ``particles``,
    ``calibration``; ``why`` there is no FS)."""
    good = [r for r in runs if math.isfinite(r["fs"])]
    failed = failed + [f"seed {r['seed']}: {r['why']}" for r in runs
                       if not math.isfinite(r["fs"])]
    row.seeds = len(good)
    row.note = "; ".join(failed)
    if not good:
        return row
    fs = np.array([r["fs"] for r in good])
    sec = np.array([sum(r["times"].values()) for r in good])
    row.times = {k: float(np.median([r["times"].get(k, 0.0) for r in good]))
                 for k in STAGES if any(k in r["times"] for r in good)}
    row.fs, row.seconds = float(fs.mean()), float(sum(row.times.values()))
    row.fs_sd = float(fs.std(ddof=1)) if len(fs) > 1 else float("nan")
    row.seconds_sd = float(sec.std(ddof=1)) if len(sec) > 1 else float("nan")
    row.particles = float(np.mean([r.get("particles", np.nan) for r in good]))
    cal = [r["calibration"] for r in good if math.isfinite(r.get("calibration", np.nan))]
    row.calibration = max(cal, default=float("nan"))
    return row


def _source_seconds(res) -> float:
    """The source stage's wall time (s) of run result `res` less what its particle source
    spent calibrating in it (provenance ``calibration_seconds_here``): the chart's times
    leave calibrations out."""
    spent = res.state.provenance.get("calibration_seconds_here", 0.0)
    return float(res.timings["source"]) - float(spent)


def _calibration_seconds(state) -> float:
    """The calibration time (s) a packing's provenance records, NaN without one."""
    cal = state.provenance.get("calibration")
    return float(cal.get("seconds", np.nan)) if isinstance(cal, dict) else float("nan")


def _scene_only(study: Study) -> dict[str, object]:
    """Every installed reference method that needs no packing, with the study's params if it
    lists the method (else the defaults)."""
    reg = get_registry()
    given = {r.name: r for r in study.references}
    out = {}
    for name in sorted(reg.index["references"]):
        cls = reg.get("references", name)
        if not cls.needs_state:
            out[name] = given.get(name) or cls(cls.Params())
    return out


def _with_grid(plugin, n: int | None):
    """`plugin` with its critical-circle search at n centres per axis and n radii (None: as
    is); None if it has no search grid."""
    fields = type(plugin.params).model_fields
    if not {"grid_nx", "grid_ny", "n_radii", "search"} <= set(fields):
        return None
    if n is None:
        return plugin
    params = plugin.params.model_copy(update={"grid_nx": n, "grid_ny": n, "n_radii": n,
                                              "search": True})
    return type(plugin)(params)


def _grid_label(n: int) -> str:
    return f"search {n}×{n} centres × {n} radii"


def _reference(study: Study, options: ChartOptions) -> tuple[str, float, ChartRow]:
    methods = _scene_only(study)
    plugin = methods.get(options.reference)
    if plugin is None or _with_grid(plugin, None) is None:
        choices = [n for n, p in methods.items() if _with_grid(p, None) is not None]
        raise ValueError(f"--reference: {options.reference!r} is not an installed "
                         f"limit-equilibrium method with a circle search; choices: "
                         f"{', '.join(choices)}")
    scene = study.scene
    _with_grid(plugin, 3).evaluate(scene, [], None, 0)  # warm the Numba caches
    res, sec = _timed(_with_grid(plugin, options.reference_grid).evaluate, scene, [], None, 0)
    if not math.isfinite(res.fs_min):
        raise ValueError(f"--reference: {options.reference} finds no critical FS on this "
                         f"scene ({res.notes})")
    label = f"{options.reference}, {_grid_label(options.reference_grid)}"
    row = ChartRow(options.reference, "lem", _grid_label(options.reference_grid), seeds=1,
                   seconds=sec, fs=res.fs_min, times={"method": sec}, is_reference=True)
    return label, res.fs_min, row


def _lem_rows(study: Study, options: ChartOptions) -> list[ChartRow]:
    rows = []
    for name, plugin in _scene_only(study).items():
        grids = list(options.lem_grids) if _with_grid(plugin, None) is not None else [None]
        warm = _with_grid(plugin, 3) or plugin
        warm.evaluate(study.scene, [], None, 0)
        for n in grids:
            note(f"chart: {name}" + (f", {_grid_label(n)}" if n else ""))
            res, sec = _timed((_with_grid(plugin, n) or plugin).evaluate, study.scene, [],
                              None, 0)
            ok = math.isfinite(res.fs_min)
            rows.append(ChartRow(name, "lem", _grid_label(n) if n else "closed form",
                                 seeds=int(ok), seconds=sec if ok else float("nan"),
                                 fs=res.fs_min, times={"method": sec},
                                 note="" if ok else res.notes))
    return rows


@dataclass
class _Packing:
    """A packing of the graph runs kept for the DEM rows."""

    study: Study
    state: object  # ParticleState
    source_seconds: float
    particles: int


def _plans(base: Study, options: ChartOptions) -> dict[tuple, tuple]:
    """(size, seed) -> (study, its trial surfaces, seconds to check and make them) of every
    graph run, derived from `base` and all checked before any work (`preflight`); a size
    the study cannot run at is a ValueError naming the option."""
    plans = {}
    for size in dict.fromkeys([*options.sizes, *options.dem_sizes]):
        for seed in options.seeds:
            changes = {**radius_changes(base, size), "seed": seed,
                       "references": [], "outputs.overlay": None}  # no references
            try:
                study = base.derive(changes)
                surfaces, seconds = _timed(preflight, study)
            except StudyError as exc:
                opt = "dem-sizes" if size not in options.sizes else "sizes"
                raise ValueError(f"--{opt} {size}: the study at this size cannot run:\n"
                                 f"{exc}") from None
            plans[size, seed] = (study, surfaces, seconds)
    return plans


def _graph_runs(plans: dict, base: Study, options: ChartOptions) -> tuple[dict, list[ChartRow]]:
    """Run the graph method at every size and seed; its rows, and the packings for the DEM."""
    packings: dict = {}
    runs: dict[tuple, list[dict]] = {}  # (variant, size, density) -> per-seed runs
    failed: dict[tuple, list[str]] = {}
    coarsest = max(plans, key=lambda k: (plans[k][0].source.radius_range() or (0, 0))[1])
    note("chart: warming the Numba caches (one untimed run at the coarsest size)")
    try:
        run_study(plans[coarsest][0], surfaces=plans[coarsest][1])
    except ValueError:
        pass  # a slope that does not stand has compiled its kernels all the same
    variants = [v.name for v in base.variants]
    label = {v: (f"graph method ({base.config.method})" if not base.is_comparison else
                 f"graph method ({v})") for v in variants}
    for (size, seed), (study, surfaces, surface_seconds) in plans.items():
        note(f"chart: graph method, {_size_label(base, size)}, seed {seed}")
        try:
            res = run_study(study, surfaces=surfaces)
        except ValueError as exc:
            for v in variants:
                failed.setdefault((v, size, 1.0), []).append(
                    f"seed {seed}: {str(exc).splitlines()[0]}")
            continue
        if size in options.dem_sizes:
            packings[size, seed] = _Packing(study, res.state, _source_seconds(res),
                                            res.counts["particles"])
        calibration = _calibration_seconds(res.state)
        if size not in options.sizes:
            continue
        densities = options.densities if size == STUDY_SIZE else (1.0,)
        for density in densities:
            times = {"source": _source_seconds(res),
                     "surfaces": surface_seconds + res.timings.get("surfaces", 0.0),
                     "graph": res.timings["graph"], "sequences": res.timings["sequences"],
                     **({"search": res.timings["search"]} if "search" in res.timings else {})}
            fs = {v.name: v.fs_min for v in res.variants}
            red = {v.name: res.timings["reduction"] / len(res.variants) for v in res.variants}
            n_surf = len(res.surfaces)
            if density < 1.0:
                fs, n_surf = _fraction(res, study, density, seed, times, red)
            elif len(res.variants) > 1:
                for v in study.variants:
                    out, red[v.name] = _timed(analyse, v, res.state, study.scene, res.surfaces,
                                              res.sequences, res.graph.n_vertices, v.reduction)
                    fs[v.name] = out.fs_min
            for v in variants:
                t = {**times, "reduction": red[v]}
                runs.setdefault((v, size, density), []).append(
                    {"seed": seed, "fs": fs[v], "times": t, "calibration": calibration,
                     "particles": res.counts.get("particles", np.nan), "surfaces": n_surf,
                     "why": "no surface slid up to F_max"})
    rows = []
    for v in variants:
        for size in options.sizes:
            for density in (options.densities if size == STUDY_SIZE else (1.0,)):
                got = runs.get((v, size, density), [])
                res_label = _size_label(base, size) + (
                    f", {density:.0%} of the surfaces" if density < 1.0 else "")
                row = ChartRow(label[v], "graph", res_label,
                               surfaces=got[0]["surfaces"] if got else 0)
                rows.append(_aggregate(row, got, failed.get((v, size, density), [])))
    return packings, rows


def _fraction(res, study: Study, density: float, seed: int, times: dict, red: dict
              ) -> tuple[dict[str, float], int]:
    """Each variant's graph FS on a random `density` fraction of the run's trial surfaces
    (of its starting set, when the circle search ran: the search then runs from the
    fraction, its time in ``times["search"]``); times in `times` and `red` (variant ->
    reduction s). Returns (variant -> FS, surfaces scored)."""
    from geoslope.method.path_search import trace_sequences

    pool = (np.arange(len(res.surfaces)) if res.searched is None
            else np.flatnonzero(~res.searched))
    rng = np.random.default_rng(seed)
    idx = np.sort(rng.choice(pool, max(1, round(density * len(pool))), replace=False))
    surf = [res.surfaces[i] for i in idx]
    seqs, times["sequences"] = _timed(trace_sequences, res.graph, res.state, study.scene, surf,
                                      study.config.sequences)
    outs = []
    for v in study.variants:
        out, red[v.name] = _timed(analyse, v, res.state, study.scene, surf, seqs,
                                  res.graph.n_vertices, v.reduction)
        outs.append(out)
    if res.searched is not None:
        searched = {}
        surf, _, outs, _ = search_circles(study, res.graph, res.state, surf, seqs, outs,
                                          searched)
        times["search"] = searched["search"]
    return {v.name: v.fs_min for v in outs}, len(surf)


def _dem_rows(base: Study, options: ChartOptions, packings: dict) -> list[ChartRow]:
    rows = []
    for ref in (r for r in base.references if r.needs_state):
        fields = type(ref.params).model_fields
        plugin = type(ref)(ref.params.model_copy(update={"surface_steps": 0})) \
            if "surface_steps" in fields else ref
        for size in options.dem_sizes:
            got, failed = [], []
            for seed in options.seeds:
                pk = packings.get((size, seed))
                if pk is None:
                    failed.append(f"seed {seed}: no packing")
                    continue
                note(f"chart: {ref.name}, {_size_label(base, size)}, seed {seed}")
                out, sec = _timed(plugin.evaluate, pk.study.scene, [], pk.state, seed)
                t = {"source": pk.source_seconds, "method": sec}
                got.append({"seed": seed, "fs": out.fs_min, "times": t,
                            "calibration": _calibration_seconds(pk.state),
                            "particles": pk.particles, "why": out.notes or "no FS"})
            rows.append(_aggregate(ChartRow(ref.name, "dem", _size_label(base, size)), got,
                                   failed))
    return rows


def speed_accuracy(path: str | Path, overrides: Sequence[str] = (),
                   options: ChartOptions = ChartOptions()) -> Chart:
    """Time and score every method of the study at `path` (module docstring).

    `overrides` are ``--set`` items applied to every run. Raises ValueError naming the
    option for bad options, and `StudyError` for a bad study.
    """
    options.check()
    path, overrides = Path(path), list(overrides)
    t0 = time.perf_counter()
    base = load_study(path, overrides)
    if base.source is None:
        raise ValueError(f"{path}: the chart needs a study with a particle source (the graph "
                         "method); this one has none")
    plans = _plans(base, options)
    label, ref_fs, ref_row = _reference(base, options)
    note(f"chart: reference {label}: FS {ref_fs:.4f}")
    rows = [ref_row, *_lem_rows(base, options)]
    packings, graph_rows = _graph_runs(plans, base, options)
    rows += graph_rows + _dem_rows(base, options, packings)
    for r in rows:
        r.error = abs(r.fs - ref_fs) / ref_fs
        r.error_sd = r.fs_sd / ref_fs
    front = pareto_front([np.nan if r.is_reference else r.seconds for r in rows],
                         [r.error for r in rows])
    for r, f in zip(rows, front, strict=True):
        r.pareto = bool(f)
    return Chart(base.config.title or path.stem, label, ref_fs, rows,
                 time.perf_counter() - t0)


CSV_COLUMNS = ["method", "family", "resolution", "seeds", "particles", "surfaces", "seconds",
               "seconds_sd", "fs", "fs_sd", "error", "error_sd",
               *(f"time_{s}" for s in STAGES), "calibration", "reference", "pareto", "note"]


def _csv_row(r: ChartRow) -> dict:
    out = {k: getattr(r, k) for k in CSV_COLUMNS if hasattr(r, k)}
    out |= {f"time_{s}": r.times.get(s, "") for s in STAGES}
    out |= {"reference": r.is_reference, "pareto": r.pareto}
    return out


def _fmt(fmt: str, x: float) -> str:
    return fmt.format(x) if math.isfinite(x) else "—"


def format_table(chart: Chart) -> str:
    """The rows as an aligned text table, best time first within each method."""
    head = ["method", "resolution", "seeds", "particles", "seconds", "of which packing", "FS",
            "± sd", "error %", "Pareto"]
    cells = [head]
    for r in chart.rows:
        cells.append([r.method + (" (reference)" if r.is_reference else ""), r.resolution,
                      str(r.seeds), _fmt("{:.0f}", r.particles), _fmt("{:.2f}", r.seconds),
                      _fmt("{:.2f}", r.times.get("source", float("nan"))),
                      _fmt("{:.3f}", r.fs), _fmt("{:.3f}", r.fs_sd),
                      _fmt("{:.2f}", 100 * r.error), "*" if r.pareto else ""])
    lines = text_table(cells, rule=True).splitlines()
    lines.append(f"reference: {chart.reference}, FS {chart.reference_fs:.4f}; error = "
                 f"|FS - reference| / reference; * on the Pareto front; "
                 f"{chart.wall_time:.0f} s in all")
    cal = [r for r in chart.rows if math.isfinite(r.calibration)]
    if cal:
        lines.append("one-time calibration of the particle source (cached, not in the times): "
                     + ", ".join(f"{r.resolution} {r.calibration:.0f} s" for r in cal
                                 if r.family == "graph" and "%" not in r.resolution))
    lines += [f"note: {r.method}, {r.resolution}: {r.note}" for r in chart.rows if r.note]
    return "\n".join(lines)


ERROR_FLOOR = 1e-4
"""Errors below this are drawn at it (the log axis has no zero)."""


def _short(r: ChartRow) -> str:
    """A marker's label: the resolution in a few characters."""
    text = r.resolution.replace(" (study)", "").replace(" of the surfaces", "")
    if r.family == "lem" and text.startswith("search "):
        text = "n=" + text.split()[1].split("×")[0]
    return ("reference " if r.is_reference else "") + text.replace(" = ", "=")


LEM_MARKERS = "^v<>Dph"


def plot_chart(chart: Chart, path: Path, dpi: int = 150) -> Path:
    """Wall time (log) against relative error (log), one marker per row, the Pareto front.

    Graph-method sizes are joined by a line, its surface subsets drawn hollow; error bars
    are ± one standard deviation over the seeds.
    """
    import matplotlib.pyplot as plt

    from geoslope.io.figures import save_figure

    fig, ax = plt.subplots(figsize=(10, 6.5))
    methods = list(dict.fromkeys(r.method for r in chart.rows))
    colours = plt.cm.tab10(np.arange(len(methods)) % 10)
    lem = iter(LEM_MARKERS * len(methods))
    for method, colour in zip(methods, colours, strict=True):
        sel = [r for r in chart.rows if r.method == method and math.isfinite(r.error)]
        if not sel:
            continue
        fam = sel[0].family
        marker = {"graph": "o", "dem": "s"}.get(fam) or ("*" if len(sel) == 1 else next(lem))
        for r in sel:
            e = max(r.error, ERROR_FLOOR)
            sd = r.error_sd if math.isfinite(r.error_sd) else 0.0
            hollow = "%" in r.resolution
            ax.errorbar([r.seconds], [e], yerr=[[min(sd, e - ERROR_FLOOR * 0.999)], [sd]],
                        fmt=marker, color=colour, ms=9 if marker == "*" else 7, lw=0.8,
                        capsize=3, mfc="none" if hollow else colour,
                        label=method if r is sel[0] else None)
            ax.annotate(_short(r), (r.seconds, e), textcoords="offset points", xytext=(5, 3),
                        fontsize=6, color=colour)
        line = sorted((r.seconds, max(r.error, ERROR_FLOOR)) for r in sel
                      if fam != "lem" and "%" not in r.resolution)
        if len(line) > 1:
            ax.plot(*zip(*line, strict=True), color=colour, lw=0.8, alpha=0.6)
    front = sorted((r.seconds, max(r.error, ERROR_FLOOR)) for r in chart.rows if r.pareto)
    if front:
        ft, fe = zip(*front, strict=True)
        ax.step(ft, fe, where="post", color="k", ls="--", lw=1, label="Pareto front", zorder=0)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.axhline(ERROR_FLOOR, color="#bbbbbb", lw=0.5)
    ax.set_xlabel("wall time (s); the graph method and the DEM include building the packing")
    ax.set_ylabel(f"|FS − FS_ref| / FS_ref  (below {ERROR_FLOOR:g}: drawn at it)")
    ax.set_title(f"{chart.title}\nreference: {chart.reference}, FS {chart.reference_fs:.3f}; "
                 "error bars ± 1 sd over DEM seeds; hollow: a fraction of the trial surfaces",
                 fontsize=9)
    ax.grid(True, which="both", lw=0.3, alpha=0.5)
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    return save_figure(fig, path, dpi)


def write_chart(chart: Chart, outdir: str | Path, dpi: int = 150) -> list[Path]:
    """``outdir/speed_accuracy.csv`` and ``.png``, each written to a temporary name first."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    csv_path = outdir / "speed_accuracy.csv"
    tmp = csv_path.with_suffix(".partial.csv")
    with tmp.open("w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=CSV_COLUMNS)
        w.writeheader()
        w.writerows(_csv_row(r) for r in chart.rows)
    os.replace(tmp, csv_path)
    return [csv_path, plot_chart(chart, outdir / "speed_accuracy.png", dpi)]
