"""The study runner: source → graph → surfaces → sequences → weights → reduction → map →
references, one function a stage.

The packing, graph, surfaces and sequences are computed once; each variant of a
comparison study (weights, softening, criterion) reuses them.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from pathlib import Path

import numpy as np

from geoslope.io.results import atomic_h5
from geoslope.method.fs_map import vertex_fs
from geoslope.model.edge_sequence import EdgeSequence
from geoslope.model.outcome import StudyResult, VariantResult, invalid_reasons
from geoslope.model.slip_surface import SlipSurface
from geoslope.model.state import ParticleState, write_state
from geoslope.model.status import Status, slid
from geoslope.model.void_graph import VoidGraph
from geoslope.roles.base import ReferenceResult, SearchContext
from geoslope.runtime.progress import progress_bar, stage, stage_done
from geoslope.study.calls import (
    call_plugin,
    check_writes,
    criterion_fields,
    evaluate,
    frozen,
    generate,
    plugin_label,
    returned,
    softening_law,
    weigh,
)
from geoslope.study.checks import preflight
from geoslope.study.config import Study, Variant
from geoslope.study.warm_up import WarmUp
from geoslope.study.workers import SideBySide, evaluate_references, side_by_side, threads_beside

__all__ = ["run_study", "analyse", "search_circles", "scene_references"]

log = logging.getLogger("geoslope")


def _source(study: Study, timings: dict, checkpoint: Path | None) -> ParticleState:
    """The source stage: the packing, saved to `checkpoint` (atomically) before anything
    else can fail; a packing whose slope collapsed is refused."""
    with stage(timings, "source"):
        state = returned(study.source, "source", "load()",
                         call_plugin(study.source, "source", "load", study.scene,
                                     study.config.seed), ParticleState)
    check_writes(study.source, "source", "load", state)
    bad = np.flatnonzero(~np.all(np.isfinite(state.xy), axis=1))
    if bad.size:  # caught here, the source is named, not the graph stage that meets it
        x, y = state.xy[bad[0]]
        src = state.provenance.get("loaded_from")
        raise ValueError(f"{plugin_label(study.source, 'source')}: load() returned "
                         f"{bad.size} particle(s) whose centre is not finite, the first "
                         f"particle {bad[0]} (of {state.n_particles}) at ({x:.4g}, {y:.4g}) m"
                         + (f" ({src})" if src else ""))
    stage_done(timings, "source", f"{state.n_particles} particles, {state.n_contacts} "
               f"contacts, {int(state.bonded.sum())} bonded")
    if checkpoint is not None:
        checkpoint.parent.mkdir(parents=True, exist_ok=True)
        with atomic_h5(checkpoint) as h5:
            write_state(h5, state)
        log.info("packing saved to %s", checkpoint)
    if state.provenance.get("collapsed"):
        raise ValueError(f"source {study.source.name}: the slope does not stand: "
                         f"{state.provenance['collapsed']}; nothing to analyse"
                         + (f" (the packing is saved in {checkpoint})" if checkpoint else ""))
    return state


def _graph(study: Study, state: ParticleState, timings: dict) -> VoidGraph:
    """The graph stage: the void graph of the packing."""
    with stage(timings, "graph"), frozen(state):
        graph = returned(study.graph, "graph", "build()",
                         call_plugin(study.graph, "graph", "build", state), VoidGraph)
    check_writes(study.graph, "graph", "build", graph)
    stage_done(timings, "graph", f"{graph.n_vertices} vertices, {graph.n_edges} edges")
    return graph


def _surfaces(study: Study, state: ParticleState | None, graph: VoidGraph | None,
              timings: dict) -> list[SlipSurface]:
    """The surfaces stage of a generator that needs the packing: its trial surfaces, searched
    with the first variant's weights on the graph if it ``needs_analysis``."""
    context = None
    if study.surfaces.needs_analysis:
        from geoslope.method.path_search import SequenceTracer  # imports Numba

        context = SearchContext(state, graph, study.variants[0].weights, SequenceTracer(
            graph, state, study.scene, study.config.sequences).trace)
    with stage(timings, "surfaces"):
        surfaces = generate(study.surfaces, study.scene, state, context=context)
    stage_done(timings, "surfaces", f"{len(surfaces)} trial surfaces")
    return surfaces


def _sequences(study: Study, graph: VoidGraph, state: ParticleState,
               surfaces: list[SlipSurface], timings: dict) -> list[EdgeSequence]:
    """The sequences stage: each trial surface's edge sequence; its line counts the valid
    ones, the first reasons of the invalid and the packing's rattlers."""
    # looked up here, where tests replace it; imports Numba
    from geoslope.method.path_search import rattlers, trace_sequences

    with stage(timings, "sequences"):
        sequences = trace_sequences(graph, state, study.scene, surfaces, study.config.sequences)
    why = invalid_reasons(sequences)
    loose = rattlers(state)
    stage_done(timings, "sequences", f"{sum(q.valid for q in sequences)} of {len(surfaces)} "
               "trial surfaces have a valid edge sequence" + "".join(
                   f"; {n} invalid: {reason}" for reason, n in list(why.items())[:3])
               + (f"; the packing has {loose.sum()} rattlers (touching no particle or wall; "
                  f"{100 * state.mass[loose].sum() / state.mass.sum():.2f} % of its weight)"
                  if loose.any() else ""))
    return sequences


def _reduction(study: Study, graph: VoidGraph, state: ParticleState,
               surfaces: list[SlipSurface], sequences: list[EdgeSequence], timings: dict
               ) -> list[VariantResult]:
    """The reduction stage: weights, strength reduction and FS map of each variant
    (`analyse`)."""
    variants = []
    with stage(timings, "reduction"):
        bar = progress_bar(len(study.variants), "variants", "variant")
        for variant in study.variants:
            variants.append(analyse(variant, state, study.scene, surfaces, sequences,
                                    graph.n_vertices, variant.reduction))
            bar.update()
        bar.close()
    stage_done(timings, "reduction", "; ".join(f"{v.name}: {v.fs_label()}" for v in variants))
    return variants


def search_circles(study: Study, graph: VoidGraph, state: ParticleState,
                   surfaces: list[SlipSurface], sequences: list[EdgeSequence],
                   variants: list[VariantResult], timings: dict
                   ) -> tuple[list[SlipSurface], list[EdgeSequence], list[VariantResult],
                              np.ndarray]:
    """The search stage (`geoslope.study.circle_search`): circles searched on each
    variant's FS from its best of `surfaces`, appended to the surfaces, sequences and
    results; returns them and the (S,) flag of the searched ones."""
    from geoslope.study.circle_search import CircleSearch, search_start_step

    config = study.config.search
    score = _scorer(study, graph, state, {})
    parts: list[tuple[list, list[VariantResult]]] = []

    def evaluate(circles):
        parts.append(score(circles))
        return np.vstack([v.fs for v in parts[-1][1]])

    starts = np.array([s.params for s in surfaces])
    step = config.first_step or search_start_step(starts, study.scene)
    min_step = config.min_step or float(state.radius.mean())
    search = CircleSearch(evaluate, study.scene, config, step, min_step)
    with stage(timings, "search"):
        search.run(starts, np.vstack([v.fs for v in variants]))
    grid = [v.fs_label() for v in variants]
    if parts:
        surfaces = [*surfaces, *search.circles]
        sequences = [*sequences, *(q for seqs, _ in parts for q in seqs)]
        variants = [VariantResult.joined([v, *(vs[k] for _, vs in parts)])
                    for k, v in enumerate(variants)]
    flag = np.r_[np.zeros(len(surfaces) - search.evaluations, bool),
                 np.ones(search.evaluations, bool)]
    stage_done(timings, "search", f"{search.evaluations} circles scored from the "
               f"{config.starts} best, step {search.step:.3g} m down to {min_step:.3g} m"
               + ("" if not search.exhausted else " (max_evaluations reached)") + "; "
               + "; ".join(f"{v.name}: {g} on the starting set, {v.fs_label()} searched"
                           for v, g in zip(variants, grid, strict=True)))
    return surfaces, sequences, variants, flag


def _padded(refs: dict[str, ReferenceResult], n: int) -> dict[str, ReferenceResult]:
    """The references with (n,) answers: one that ran beside the analysis on the starting
    surfaces has none (NaN, flags 0) on the searched ones after them."""
    out = {}
    for name, r in refs.items():
        m = n - len(r.fs)
        out[name] = r if m <= 0 else dataclasses.replace(
            r, fs=np.r_[r.fs, np.full(m, np.nan)], flags=np.r_[r.flags, np.zeros(m, r.flags.dtype)])
    return out


def _counts(surfaces: list[SlipSurface], sequences: list[EdgeSequence],
            state: ParticleState | None, graph: VoidGraph | None) -> dict[str, int]:
    """The sizes a run records: surfaces, valid sequences, particles, contacts, graph."""
    counts = {"surfaces": len(surfaces),
              "valid_sequences": sum(s.valid for s in sequences)}
    if state is not None:
        counts.update(particles=state.n_particles, contacts=state.n_contacts,
                      bonded=int(state.bonded.sum()))
    if graph is not None:
        counts.update(vertices=graph.n_vertices, edges=graph.n_edges)
    return counts


def run_study(study: Study, checkpoint: Path | None = None,
              surfaces: list[SlipSurface] | None = None, search=None,
              warm_up: bool = False) -> StudyResult:
    """Run every stage of a validated study.

    `surfaces` are the trial surfaces `preflight` made; without them `preflight`
    runs first (so a study that cannot work fails before any work). With `search` (a
    planned `geoslope.study.surface_search.SurfaceSearch` over `surfaces`) only its starting
    set of them is traced and reduced. When every surface is a circle and ``search`` is
    enabled, the circle search (`geoslope.study.circle_search`) follows, and its circles are
    appended to the surfaces (``StudyResult.searched`` flags them). With `checkpoint`, the
    packing is saved there (atomically) as soon as the source stage ends, so a failure in
    a later stage loses no DEM work: rerun with ``source: {plugin: state-file, path:
    <checkpoint>}``. With `warm_up`, the references that need no packing are run once
    beside the source (`geoslope.study.warm_up`: a first run compiles their kernels on the
    core the DEM's compilation leaves idle). Results files and figures are written by
    `geoslope.io.output`. Each stage prints a line (`geoslope.runtime.progress`).
    """
    from geoslope.study.circle_search import all_circles

    timings: dict[str, float] = {}
    if surfaces is None:
        surfaces = preflight(study)
    if search is not None and surfaces is not None:
        surfaces = search.starting_set(surfaces)
    warm = WarmUp(study, surfaces if warm_up else None, threads_beside(study))
    try:
        state = _source(study, timings, checkpoint) if study.source is not None else None
    except BaseException:
        warm.close()
        raise
    # the references on the packing start now if the surfaces are known (not generated
    # from the graph), and run while the analysis does: on the starting surfaces
    apart = (SideBySide(study, surfaces, state) if state is not None and surfaces is not None
             and side_by_side(study) else None)
    graph = None
    sequences: list[EdgeSequence] = []
    variants: list[VariantResult] = []
    searched = None
    try:
        if state is not None and study.graph is not None:
            graph = _graph(study, state, timings)
        if surfaces is None:
            surfaces = _surfaces(study, state, graph, timings)
        if not surfaces:
            raise ValueError("surfaces: the generator produced no valid trial surface; widen the "
                             "centre grid or radii so that circles enter and leave the ground")
        if graph is not None:
            sequences = _sequences(study, graph, state, surfaces, timings)
            variants = _reduction(study, graph, state, surfaces, sequences, timings)
            if study.config.search.enabled and all_circles(surfaces):
                surfaces, sequences, variants, searched = search_circles(
                    study, graph, state, surfaces, sequences, variants, timings)
        warm.wait()
        refs = _padded(evaluate_references(study, surfaces, state, timings, apart),
                       len(surfaces))
    finally:
        warm.close()
        if apart is not None:
            apart.close()
    counts = _counts(surfaces, sequences, state, graph)
    if searched is not None:
        counts["searched"] = int(searched.sum())
    return StudyResult(study, state, graph, surfaces, sequences, variants, refs, timings,
                       counts, searched=searched)


def analyse(variant: Variant, state: ParticleState, scene, surfaces: list[SlipSurface],
            sequences: list[EdgeSequence], n_vertices: int, reduction) -> VariantResult:
    """Weights, progressive strength reduction and FS map for one variant: with a tension
    crack, each surface's least FS over the scene's crack depths (`Scene.crack_depths`;
    docs/validation.md, "Plausibility"), its status and broken fraction at that depth."""
    depths = scene.crack_depths()
    scored = [_reduced(variant, state, scene if len(depths) == 1 else scene.with_crack(z),
                       surfaces, sequences, reduction) for z in depths]
    fs, status, broken = (np.array(a) for a in zip(*scored, strict=True))
    k = scene.least_depth(np.where(slid(status), fs, np.nan))
    pick = (k, np.arange(len(surfaces)))
    fs, status, broken = fs[pick], status[pick], broken[pick]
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
    return VariantResult(variant.name, fs, status, vfs, broken, settings,
                         crack_depth=depths[k])


def _reduced(variant: Variant, state: ParticleState, scene, surfaces: list[SlipSurface],
             sequences: list[EdgeSequence], reduction
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(fs, status, broken fraction) (S,) of every surface, its crack at the scene's
    `tension_crack_depth`: the weights of the valid sequences, then the strength reduction."""
    from geoslope.method.strength_reduction import reduce_strength  # imports Numba

    valid = [k for k, s in enumerate(sequences) if s.valid]
    section = {role: variant.sections.get(role, role) for role in ("weights", "softening",
                                                                     "criterion")}
    with frozen(state, *(sequences[k] for k in valid)):
        weights = [weigh(variant.weights, section["weights"], state, sequences[k],
                         surfaces[k], scene, k) for k in valid]
    for w in weights:
        check_writes(variant.weights, section["weights"], "weights", w)
    law = softening_law(variant.softening, section["softening"], scene.material.tan_phi)
    fs = np.full(len(surfaces), np.nan)
    status = np.full(len(surfaces), Status.INVALID, np.int64)
    broken = np.full(len(surfaces), np.nan)
    if valid:
        red = reduce_strength(weights, variant.criterion, law, reduction,
                              impact_factor=variant.weights.impact_factor,
                              passing=variant.weights.load_passing,
                              criterion_label=plugin_label(variant.criterion,
                                                           section["criterion"]),
                              fields=criterion_fields(variant.criterion, state,
                                                      [sequences[k] for k in valid]))
        idx = np.asarray(valid)
        fs[idx] = np.where(red.slid, red.fs, np.nan)
        status[idx] = np.where(red.below_start, Status.SLID_AT_START,
                               np.where(red.slid, Status.SLID, Status.NOT_SLID))
        ptr = red.ptr
        broken[idx] = np.add.reduceat(red.broken.astype(float), ptr[:-1]) / np.maximum(
            np.diff(ptr), 1) if len(red.broken) else 0.0
    return fs, status, broken


def scene_references(study: Study) -> dict[str, ReferenceResult]:
    """What a study still answers when its packing failed: the references that need no
    packing, on the trial surfaces made from the scene alone (none if the generator needs
    the packing)."""
    surfaces = [] if study.surfaces.needs_state else generate(study.surfaces, study.scene,
                                                              None)
    return {ref.name: evaluate(ref, f"references.{k}", study.scene, surfaces, None,
                               study.config.seed)
            for k, ref in enumerate(study.references) if not ref.needs_state}


def _scorer(study: Study, graph: VoidGraph, state: ParticleState, timings: dict):
    """``score(surfaces) -> (sequences, variant results)`` of those surfaces, as the
    sequences and reduction stages score them, adding its time to ``timings["sequences"]``
    and ``["reduction"]``."""
    from geoslope.method.path_search import SequenceTracer  # imports Numba

    tracer = SequenceTracer(graph, state, study.scene, study.config.sequences)
    timings.setdefault("sequences", 0.0)
    timings.setdefault("reduction", 0.0)

    def score(surfaces: list[SlipSurface]):
        t0 = time.perf_counter()
        seqs = [tracer.trace(s) for s in surfaces]
        t1 = time.perf_counter()
        variants = [analyse(v, state, study.scene, surfaces, seqs, graph.n_vertices,
                            v.reduction) for v in study.variants]
        timings["sequences"] += t1 - t0
        timings["reduction"] += time.perf_counter() - t1
        return seqs, variants

    return score
