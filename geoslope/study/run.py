"""The study runner: source → graph → surfaces → sequences → weights → reduction → map.

The packing, graph, surfaces and sequences are computed once; each variant of a
comparison study (weights, softening, criterion) reuses them.
"""

from __future__ import annotations

import logging
import os
import time
from pathlib import Path

import numpy as np

from geoslope.model.edge_sequence import EdgeSequence, EdgeWeights
from geoslope.model.outcome import StudyResult, VariantResult, invalid_reasons
from geoslope.model.polygon import polygon_area
from geoslope.model.slip_surface import SlipSurface
from geoslope.model.state import ParticleState
from geoslope.model.status import Status, slid
from geoslope.model.void_graph import VoidGraph
from geoslope.roles.base import ReferenceResult, SearchContext, SofteningLaw
from geoslope.runtime.progress import note, progress_bar, stage, stage_done
from geoslope.study.config import Study, Variant

__all__ = ["run_study", "analyse", "preflight", "scene_references", "output_dir_problem",
           "estimate_particles", "side_by_side"]

log = logging.getLogger("geoslope")

# pre-run checks: a slope must be this many largest radii high (5 diameters), and the
# foundation below the toe this many (2 diameters) deep
MIN_HEIGHT_RMAX = 10.0
MIN_FOUNDATION_RMAX = 4.0


def estimate_particles(scene, rmin: float, rmax: float, porosity: float = 0.18) -> int:
    """Disks of radii uniform in [rmin, rmax] that fill the soil polygon at `porosity`."""
    area = polygon_area(scene.polygon())
    mean_r2 = (rmin * rmin + rmin * rmax + rmax * rmax) / 3.0
    return int(round(area * (1.0 - porosity) / (np.pi * mean_r2)))


def output_dir_problem(path: Path) -> str | None:
    """Why results could not be written to folder `path` (None: they can); no side effects."""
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
    return None


def _section_path(section: str) -> tuple:
    return tuple(int(p) if p.isdigit() else p for p in section.split("."))


def contract_errors(study: Study) -> list[tuple[tuple, str]]:
    """What the study's plugins read that no earlier stage provides, and the plugins that
    need the packing in a study without a particle source (docs/plugin-authoring.md).

    Each stage may read the fields (`geoslope.FIELDS`) of the core's locations it comes
    after and those the plugins of earlier stages write. Returns (section, message) pairs.
    """
    from geoslope.model.fields import FIELDS, provided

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


def _check_writes(plugin, section: str, call: str, value) -> None:
    """Refuse what `plugin`'s `call` returned if it carries optional fields the plugin does
    not declare in ``writes`` (`geoslope.model.fields.undeclared_writes`: cheap, no copies)."""
    from geoslope.model.fields import undeclared_writes

    extra = undeclared_writes(plugin, value)
    if extra:
        raise ValueError(f"{plugin_label(plugin, section)}: {call}() returned field(s) "
                         f"{', '.join(extra)} that it does not declare; add them to "
                         f"{type(plugin).__name__}.writes (geoslope.FIELDS)")


def preflight(study: Study, outdir: Path | None = None,
              outdir_key: tuple | str = ("outputs", "dir")) -> list[SlipSurface] | None:
    """Everything that can be checked from the study alone, before any work.

    The files the particle source reads (`ParticleSource.check`), the sizes the study
    implies against ``limits`` (trial surfaces, estimated particles), the slope against
    the particle size, each variant's softening law (`_softening_law`), the output folder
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
            _call(study.source, "source", "check", scene, value_errors=False)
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
            _softening_law(v.softening, section, scene.material.tan_phi)
        except ValueError as exc:
            errors.append((tuple(int(p) if p.isdigit() else p for p in section.split(".")),
                           str(exc)))
    if outdir is not None and (problem := output_dir_problem(outdir)):
        errors.append((outdir_key, f"cannot write the results: {problem}"))
    errors += contract_errors(study)
    surfaces = None
    if not errors and not study.surfaces.needs_state:
        try:
            surfaces = _generate(study.surfaces, scene, None, value_errors=False)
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


def plugin_label(plugin, section: str | None = None) -> str:
    """How errors name a plugin: role, name, package and version, module, study section."""
    from geoslope.roles.registry import get_registry

    module = type(plugin).__module__
    info = get_registry().index.get(plugin.role, {}).get(plugin.name)
    package = (f"{info.package} {info.version}".removesuffix(" ?")
               if info is not None and info.cls is type(plugin) else module.split(".")[0])
    where = f", study section {section}" if section else ""
    return f"{plugin.role} plugin {plugin.name!r} (package {package}, module {module}{where})"


def _call(plugin, section: str | None, call: str, *args, value_errors: bool = True):
    """``plugin.<call>(*args)``; an exception becomes a ValueError naming the plugin (one
    that is a ValueError, the plugin's own message on bad input, only if `value_errors`)."""
    try:
        return getattr(plugin, call)(*args)
    except ValueError as exc:
        if not value_errors:
            raise
        raise ValueError(f"{plugin_label(plugin, section)}: {call}(): {exc}") from exc
    except Exception as exc:
        raise ValueError(f"{plugin_label(plugin, section)}: {call}() raised "
                         f"{type(exc).__name__}: {exc}") from exc


def _generate(plugin, scene, state, value_errors: bool = True,
              context: SearchContext | None = None) -> list[SlipSurface]:
    """``plugin.generate(scene, state)`` (``plugin.search(scene, context)`` for a generator
    with ``needs_analysis``), checked: a list of `SlipSurface`."""
    call, arg = ("search", context) if plugin.needs_analysis else ("generate", state)
    out = _call(plugin, "surfaces", call, scene, arg, value_errors=value_errors)
    bad = ([type(out).__name__] if not isinstance(out, list | tuple) else
           [type(x).__name__ for x in out if not isinstance(x, SlipSurface)])
    if bad:
        raise ValueError(f"{plugin_label(plugin, 'surfaces')}: {call}() returned "
                         f"{bad[0]}, expected a list of geoslope.SlipSurface")
    return list(out)


def _evaluate(ref, section: str, scene, surfaces: list[SlipSurface], state, seed: int
              ) -> ReferenceResult:
    """``ref.evaluate(...)``, checked: a `ReferenceResult` with fs, flags (S,), fs finite or
    NaN, fs_min not infinite."""
    r = _returned(ref, section, "evaluate()", _call(ref, section, "evaluate", scene, surfaces,
                                                  state, seed), ReferenceResult)
    n = len(surfaces)
    for name in ("fs", "flags"):
        shape = np.shape(getattr(r, name))
        if shape != (n,):
            raise ValueError(f"{plugin_label(ref, section)}: evaluate() returned {name} of "
                             f"shape {shape} for {n} surfaces, expected ({n},)")
    if np.any(np.isinf(np.asarray(r.fs, float))) or np.isinf(float(r.fs_min)):
        raise ValueError(f"{plugin_label(ref, section)}: evaluate() returned an infinite FS; "
                         "a surface without an answer is NaN (with a flag)")
    return r


def _returned(plugin, section: str | None, call: str, value, expected: type):
    """`value` if it is an `expected`, else a ValueError naming the plugin, the call (such as
    ``load()``) and the type."""
    if not isinstance(value, expected):
        raise ValueError(f"{plugin_label(plugin, section)}: {call} returned "
                         f"{type(value).__name__}, expected geoslope.{expected.__name__}")
    return value


def _weigh(model, section: str, state: ParticleState, sequence: EdgeSequence,
           surface: SlipSurface, scene, k: int) -> EdgeWeights:
    """``model.weights(...)`` for surface k, checked: an `EdgeWeights` of the sequence's
    length (K,), its E1 and E2 finite."""
    call = f"weights() on surface {k}"
    w = _returned(model, section, call,
                  _call(model, section, "weights", state, sequence, surface, scene), EdgeWeights)
    if len(w.e1) != len(sequence):
        raise ValueError(f"{plugin_label(model, section)}: {call} returned {len(w.e1)} edges "
                         f"for a sequence of {len(sequence)} (shape ({len(w.e1)},), expected "
                         f"({len(sequence)},))")
    for name in ("e1", "e2_pre", "e2_post", "e2_fixed"):
        bad = ~np.isfinite(getattr(w, name))
        if np.any(bad):
            raise ValueError(f"{plugin_label(model, section)}: {call} returned {name} with "
                             f"{int(bad.sum())} non-finite value(s) (first at edge "
                             f"{int(np.argmax(bad))})")
    return w


_PROBE_DAMAGE = np.unique(np.concatenate([np.linspace(0.0, 1.0, 1001),
                                          *(np.arange(n + 1) / n for n in range(1, 101))]))
"""Broken fractions a law is tried on before a run (the engine then tabulates every one)."""


def _softening_law(model, section: str, tan_phi: float) -> SofteningLaw:
    """``model.law(tan_phi)``, checked: a `SofteningLaw` whose ``ratio(D)`` the engine can
    tabulate (vectorised, finite, >= 0 on D in [0, 1])."""
    from geoslope.method.strength_reduction import law_ratio

    law = _returned(model, section, "law()", _call(model, section, "law", tan_phi), SofteningLaw)
    try:
        law_ratio(law, _PROBE_DAMAGE)
    except ValueError as exc:
        raise ValueError(f"{plugin_label(model, section)}: law() returned a law the engine "
                         f"cannot evaluate: {str(exc).removeprefix('laws: ')}") from exc
    return law


def analyse(variant: Variant, state: ParticleState, scene, surfaces: list[SlipSurface],
            sequences: list[EdgeSequence], n_vertices: int, reduction) -> VariantResult:
    """Weights, progressive strength reduction and FS map for one variant."""
    from geoslope.method.fs_map import vertex_fs
    from geoslope.method.strength_reduction import reduce_strength

    valid = [k for k, s in enumerate(sequences) if s.valid]
    section = {role: variant.sections.get(role, role) for role in ("weights", "softening",
                                                                     "criterion")}
    weights = [_weigh(variant.weights, section["weights"], state, sequences[k], surfaces[k],
                      scene, k) for k in valid]
    for w in weights:
        _check_writes(variant.weights, section["weights"], "weights", w)
    law = _softening_law(variant.softening, section["softening"], scene.material.tan_phi)
    fs = np.full(len(surfaces), np.nan)
    status = np.full(len(surfaces), Status.INVALID, np.int64)
    broken = np.full(len(surfaces), np.nan)
    if valid:
        red = reduce_strength(weights, variant.criterion, law, reduction,
                              impact_factor=variant.weights.impact_factor,
                              passing=variant.weights.load_passing,
                              criterion_label=plugin_label(variant.criterion,
                                                           section["criterion"]))
        idx = np.asarray(valid)
        fs[idx] = np.where(red.slid, red.fs, np.nan)
        status[idx] = np.where(red.below_start, Status.SLID_AT_START,
                               np.where(red.slid, Status.SLID, Status.NOT_SLID))
        ptr = red.ptr
        broken[idx] = np.add.reduceat(red.broken.astype(float), ptr[:-1]) / np.maximum(
            np.diff(ptr), 1) if len(red.broken) else 0.0
    vfs = vertex_fs(n_vertices, sequences, np.where(slid(status), fs, np.inf))
    settings = {
        "weights": variant.weights.name, "softening": variant.softening.name,
        "criterion": variant.criterion.name,
        "weights_params": variant.weights.params.model_dump(mode="json"),
        "softening_params": variant.softening.params.model_dump(mode="json"),
        "criterion_params": variant.criterion.params.model_dump(mode="json"),
        "reduction": reduction.model_dump(mode="json"),
        "load_passing": variant.weights.load_passing,
    }
    return VariantResult(variant.name, fs, status, vfs, broken, settings)


def scene_references(study: Study) -> dict[str, ReferenceResult]:
    """What a study still answers when its packing failed: the references that need no
    packing, on the trial surfaces made from the scene alone (none if the generator needs
    the packing)."""
    surfaces = [] if study.surfaces.needs_state else _generate(study.surfaces, study.scene,
                                                               None)
    return {ref.name: _evaluate(ref, f"references.{k}", study.scene, surfaces, None,
                                study.config.seed)
            for k, ref in enumerate(study.references) if not ref.needs_state}


def _scorer(study: Study, graph: VoidGraph, state: ParticleState,
            surfaces: list[SlipSurface], timings: dict):
    """``score(indices) -> (sequences, variant results)`` of those of `surfaces`, adding
    its time to ``timings["sequences"]`` and ``["reduction"]`` (a planned search)."""
    from geoslope.method.path_search import SequenceTracer

    tracer = SequenceTracer(graph, state, study.scene, study.config.sequences)
    timings.update(sequences=0.0, reduction=0.0)

    def score(indices):
        t0 = time.perf_counter()
        subset = [surfaces[k] for k in indices]
        seqs = [tracer.trace(s) for s in subset]
        t1 = time.perf_counter()
        variants = [analyse(v, state, study.scene, subset, seqs, graph.n_vertices,
                            v.reduction) for v in study.variants]
        timings["sequences"] += t1 - t0
        timings["reduction"] += time.perf_counter() - t1
        return seqs, variants

    return score


def _reference_done(timings: dict, name: str, result: ReferenceResult) -> None:
    fs = result.fs_min
    stage_done(timings, f"reference:{name}", f"FS {fs:.3f}" if np.isfinite(fs) else
          f"no FS ({result.notes or 'the method gave none'})")


def _evaluate_alone(answer, running, total: int, threads: int, progress: str, *args
                    ) -> None:
    """`_evaluate` in a worker process on `threads` Numba threads, its kernels' budget a
    share of `total` among the `running` workers (`geoslope.runtime.threads`); sends ("ok",
    result, seconds) or ("error", exception, traceback) through the connection `answer`."""
    import traceback

    import numba

    from geoslope.runtime import threads as budget
    from geoslope.runtime.progress import configure

    numba.set_num_threads(threads)
    budget.share(running, total)
    configure("lines" if progress == "bars" else progress)  # bars of two processes collide
    t0 = time.perf_counter()
    try:
        answer.send(("ok", _evaluate(*args), time.perf_counter() - t0))
    except BaseException as exc:  # the parent raises it
        text = traceback.format_exc()
        try:
            answer.send(("error", exc, text))
        except Exception:  # an exception that does not pickle
            answer.send(("error", RuntimeError(f"{type(exc).__name__}: {exc}"), text))


def side_by_side(study: Study) -> list[str]:
    """The references `run_study` runs side by side, one worker process each on an equal
    share of the Numba threads: those that run on the packing (``needs_state``: the DEM
    references, which take most of a study's time), when there are two or more of them and
    as many threads, and this is the main thread of a process that may start others (not
    a daemon, such as a Dask worker process of a sweep, nor one of its worker threads: the
    sweep's cases share the cores already); [] otherwise."""
    import multiprocessing
    import threading

    import numba

    names = [ref.name for ref in study.references if ref.needs_state]
    alone = len(names) < 2 or numba.get_num_threads() < 2
    shared = (multiprocessing.current_process().daemon
              or threading.current_thread() is not threading.main_thread())
    return [] if alone or shared else names


class _SideBySide:
    """The `side_by_side` references of a study, each in a spawned worker process on an
    equal share of the Numba threads (at most as many at once as threads). They start as
    soon as the packing and the surfaces are known; meanwhile this process goes on with
    the analysis on the threads left over (at least one); the last workers take up the
    threads the first free (`geoslope.runtime.threads`). `close` ends the workers,
    finished or not: a failure elsewhere does not wait for them, and a worker that dies
    (killed, out of memory) is reported, not waited for."""

    def __init__(self, study: Study, surfaces: list[SlipSurface], state: ParticleState):
        import multiprocessing

        import numba

        from geoslope.runtime.progress import mode

        together = side_by_side(study)
        self.indices = [k for k, ref in enumerate(study.references) if ref.name in together]
        self.threads = numba.get_num_threads()
        self.workers = min(len(self.indices), self.threads)
        each = max(1, self.threads // self.workers)
        note(f"references {', '.join(together)}: side by side in {self.workers} processes ...")
        # spawned, not forked: a threading layer (GNU OpenMP) may not survive a fork
        self.context = multiprocessing.get_context("spawn")
        self.jobs = {k: (each, mode(), study.references[k], f"references.{k}", study.scene,
                         surfaces, state, study.config.seed) for k in self.indices}
        self.labels = {k: plugin_label(study.references[k], f"references.{k}")
                       for k in self.indices}
        self.waiting = list(self.indices)
        self.running: dict[int, tuple] = {}
        self.count = self.context.Value("i", 0)  # workers running: their thread budget
        self._start()
        numba.set_num_threads(max(1, self.threads - self.workers * each))

    def _start(self) -> None:
        while self.waiting and len(self.running) < self.workers:
            k = self.waiting.pop(0)
            receive, send = self.context.Pipe(duplex=False)
            worker = self.context.Process(
                target=_evaluate_alone, args=(send, self.count, self.threads, *self.jobs[k]),
                daemon=True, name=f"geoslope {self.labels[k]}")
            with self.count.get_lock():
                self.count.value += 1
            worker.start()
            send.close()  # the worker's end: its exit then reads as EOF here
            self.running[k] = (worker, receive)

    def results(self, names: list[str], timings: dict) -> dict[int, ReferenceResult]:
        """Wait for every worker; each result as it comes (its line printed, its time in
        `timings`, keyed ``reference:<name>``), by reference index."""
        from multiprocessing.connection import wait

        out: dict[int, ReferenceResult] = {}
        while self.running:
            wait([conn for _, conn in self.running.values()], timeout=1.0)
            for k, (worker, conn) in list(self.running.items()):
                if not conn.poll():
                    continue
                try:
                    kind, value, extra = conn.recv()
                except EOFError:
                    worker.join()
                    raise RuntimeError(f"{self.labels[k]}: its worker process ended without "
                                       f"an answer (exit code {worker.exitcode})") from None
                del self.running[k]
                with self.count.get_lock():
                    self.count.value -= 1
                worker.join()
                if kind == "error":
                    value.add_note(f"in the worker process of {self.labels[k]}:\n{extra}")
                    raise value
                out[k], timings[f"reference:{names[k]}"] = value, extra
                _reference_done(timings, names[k], out[k])
            self._start()
        return out

    def close(self) -> None:
        import numba

        for worker, conn in self.running.values():
            worker.terminate()
            worker.join()
            conn.close()
        self.running.clear()
        self.waiting.clear()
        numba.set_num_threads(self.threads)


def _references(study: Study, surfaces: list[SlipSurface], state: ParticleState | None,
                timings: dict, apart: _SideBySide | None = None
                ) -> dict[str, ReferenceResult]:
    """Every reference's result, in the study's order; those of `side_by_side` in worker
    processes (`apart`, else started and ended here), the others in this one meanwhile."""
    seed = study.config.seed
    mine = apart is None and state is not None and bool(side_by_side(study))
    if mine:
        apart = _SideBySide(study, surfaces, state)
    out: dict[int, ReferenceResult] = {}
    try:
        for k, ref in enumerate(study.references):
            if apart is None or k not in apart.indices:
                with stage(timings, f"reference:{ref.name}"):
                    out[k] = _evaluate(ref, f"references.{k}", study.scene, surfaces, state,
                                       seed)
                _reference_done(timings, ref.name, out[k])
        if apart is not None:
            out.update(apart.results([ref.name for ref in study.references], timings))
    finally:
        if mine:
            apart.close()
    return {study.references[k].name: out[k] for k in sorted(out)}


def run_study(study: Study, checkpoint: Path | None = None,
              surfaces: list[SlipSurface] | None = None, search=None) -> StudyResult:
    """Run every stage of a validated study.

    `surfaces` are the trial surfaces `preflight` made; without them `preflight`
    runs first (so a study that cannot work fails before any work). With `search` (a
    `geoslope.study.planner.SurfaceSearch` over `surfaces`) only the surfaces it picks are traced
    and reduced, and the result holds those. With
    `checkpoint`, the packing is saved there (atomically) as soon as the source
    stage ends, so a failure in a later stage loses no DEM work: rerun with
    ``source: {plugin: state-file, path: <checkpoint>}``. Results files and figures
    are written by `geoslope.io.output`. Each stage prints a line (`geoslope.runtime.progress`).
    """
    cfg = study.config
    timings: dict[str, float] = {}
    state = graph = None
    sequences: list[EdgeSequence] = []
    variants: list[VariantResult] = []
    if surfaces is None:
        surfaces = preflight(study)
    if study.source is not None:
        with stage(timings, "source"):
            state = _returned(study.source, "source", "load()",
                              _call(study.source, "source", "load", study.scene, cfg.seed),
                              ParticleState)
        _check_writes(study.source, "source", "load", state)
        stage_done(timings, "source", f"{state.n_particles} particles, {state.n_contacts} "
                   f"contacts, {int(state.bonded.sum())} bonded")
        if checkpoint is not None:
            from geoslope.io.results import atomic_h5
            from geoslope.model.state import write_state

            checkpoint.parent.mkdir(parents=True, exist_ok=True)
            with atomic_h5(checkpoint) as h5:
                write_state(h5, state)
            log.info("packing saved to %s", checkpoint)
        if state.provenance.get("collapsed"):
            raise ValueError(f"source {study.source.name}: the slope does not stand: "
                             f"{state.provenance['collapsed']}; nothing to analyse"
                             + (f" (the packing is saved in {checkpoint})" if checkpoint else
                                ""))
    # the references on the packing start now if the surfaces are final (not generated
    # from the graph, not picked by a search), and run while the analysis does
    apart = (_SideBySide(study, surfaces, state) if state is not None and surfaces is not None
             and search is None and side_by_side(study) else None)
    try:
        if state is not None and study.graph is not None:
            with stage(timings, "graph"):
                graph = _returned(study.graph, "graph", "build()",
                                  _call(study.graph, "graph", "build", state), VoidGraph)
            _check_writes(study.graph, "graph", "build", graph)
            stage_done(timings, "graph", f"{graph.n_vertices} vertices, {graph.n_edges} edges")
        if surfaces is None:
            context = None
            if study.surfaces.needs_analysis:
                from geoslope.method.path_search import SequenceTracer

                context = SearchContext(state, graph, study.variants[0].weights, SequenceTracer(
                    graph, state, study.scene, cfg.sequences).trace)
            with stage(timings, "surfaces"):
                surfaces = _generate(study.surfaces, study.scene, state, context=context)
            stage_done(timings, "surfaces", f"{len(surfaces)} trial surfaces")
        if not surfaces:
            raise ValueError("surfaces: the generator produced no valid trial surface; widen the "
                             "centre grid or radii so that circles enter and leave the ground")
        if search is not None and graph is not None:
            note(f"surface search over {len(surfaces)} candidates ...")
            picked, sequences, variants = search.run(_scorer(study, graph, state, surfaces,
                                                             timings))
            surfaces = [surfaces[k] for k in picked]
            note(f"surface search done in {timings['sequences'] + timings['reduction']:.1f} s: "
                 f"{len(surfaces)} surfaces scored in {search.rounds} rounds; "
                 + "; ".join(f"{v.name}: {v.fs_label()}" for v in variants))
        elif graph is not None:
            from geoslope.method.path_search import rattlers, trace_sequences

            with stage(timings, "sequences"):
                sequences = trace_sequences(graph, state, study.scene, surfaces,
                                            cfg.sequences)
            why = invalid_reasons(sequences)
            loose = rattlers(state)
            stage_done(timings, "sequences", f"{sum(q.valid for q in sequences)} of "
                  f"{len(surfaces)} trial surfaces have a valid edge sequence" + "".join(
                      f"; {n} invalid: {reason}" for reason, n in list(why.items())[:3])
                  + (f"; the packing has {loose.sum()} rattlers (touching no particle or wall; "
                     f"{100 * state.mass[loose].sum() / state.mass.sum():.2f} % of its weight)"
                     if loose.any() else ""))
            with stage(timings, "reduction"):
                bar = progress_bar(len(study.variants), "variants", "variant")
                for variant in study.variants:
                    variants.append(analyse(variant, state, study.scene, surfaces, sequences,
                                            graph.n_vertices, variant.reduction))
                    bar.update()
                bar.close()
            stage_done(timings, "reduction", "; ".join(f"{v.name}: {v.fs_label()}"
                                                       for v in variants))
        refs = _references(study, surfaces, state, timings, apart)
    finally:
        if apart is not None:
            apart.close()
    counts = {"surfaces": len(surfaces),
              "valid_sequences": sum(s.valid for s in sequences)}
    if state is not None:
        counts.update(particles=state.n_particles, contacts=state.n_contacts,
                      bonded=int(state.bonded.sum()))
    if graph is not None:
        counts.update(vertices=graph.n_vertices, edges=graph.n_edges)
    return StudyResult(study, state, graph, surfaces, sequences, variants, refs, timings, counts)
