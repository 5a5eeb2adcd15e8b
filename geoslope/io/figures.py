"""Figures of a study (matplotlib, Agg): packing, FS map in the paper's FS classes, FS over
centres."""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import EllipseCollection  # noqa: E402
from matplotlib.colors import BoundaryNorm, ListedColormap, LogNorm, to_rgba  # noqa: E402

from geoslope.method.fs_map import FS_CLASSES  # noqa: E402

__all__ = ["plot_packing", "plot_surface", "plot_layers", "plot_fs_map",
           "plot_reference_surfaces", "study_figures", "save_figure"]

_CLASS_COLOURS = ["#7f0000", "#e31a1c", "#ff7f00", "#ffd700", "#33a02c", "#00ced1", "#1f3fbf",
                 "#6a3d9a"]
_CLASS_LABELS = ["< 1.0", "1.0–1.25", "1.25–1.5", "1.5–1.75", "1.75–2.25", "2.25–2.5",
                "2.5–3.0", "> 3"]
FS_CMAP = ListedColormap(_CLASS_COLOURS)
FS_NORM = BoundaryNorm(FS_CLASSES, FS_CMAP.N)


def plot_packing(ax, state, highlight=None, face="#c8c8c8", edge="#8a8a8a",
                 highlight_face="#e8b27d", values=None, cmap="viridis", norm=None):
    """Disks of a packing; returns their collection (for a colour bar).

    `highlight` (N,) bool colours a subset (e.g. the sliding mass); `values` (N,)
    colours every disk through `cmap` and `norm` instead.
    """
    colours = np.tile(to_rgba(face), (state.n_particles, 1))
    if highlight is not None:
        colours[np.asarray(highlight, bool)] = to_rgba(highlight_face)
    d = 2 * state.radius
    # one artist for every disk, drawn as an image even in a vector file (200,000 disks)
    disks = EllipseCollection(d, d, np.zeros_like(d), units="xy", offsets=state.xy,
                              offset_transform=ax.transData, edgecolors=edge, linewidths=0.2,
                              rasterized=True)
    if values is None:
        disks.set_facecolors(colours)
    else:
        disks.set(array=np.asarray(values), cmap=cmap, norm=norm)
    ax.add_collection(disks)
    for seg in state.walls.segments:
        ax.plot(seg[:, 0], seg[:, 1], color="k", lw=1.5)
    ax.set_aspect("equal")
    ax.autoscale_view()
    return disks


def plot_surface(ax, surface, scene, **kw) -> None:
    """The part of a slip surface below the ground."""
    p = surface.sample(400)
    keep = scene.below_ground(p)
    p = np.where(keep[:, None], p, np.nan)
    ax.plot(p[:, 0], p[:, 1], **{"color": "k", "lw": 1.8, **kw})


def _ground(ax, scene) -> None:
    ax.plot(scene.ground[:, 0], scene.ground[:, 1], color="#555555", lw=0.8)
    plot_layers(ax, scene)


LAYER_GID = "layer boundary"
"""`Line2D.get_gid()` of the lines `plot_layers` draws."""


def plot_layers(ax, scene, samples: int = 400) -> list:
    """The boundaries between the scene's layers (each lower layer's top, which is the
    bottom of the layer above), where they lie below the ground; dashed, labelled "above /
    below" with the layers' names. Returns the lines drawn (none for a scene of one layer)."""
    x = np.linspace(scene.xmin, scene.xmax, samples)
    ground = scene.ground_y(x)
    lines = []
    for above, layer in zip(scene.layers[:-1], scene.layers[1:], strict=True):
        y = np.interp(x, layer.top[:, 0], layer.top[:, 1])
        y = np.where((y < ground) & (y > scene.base), y, np.nan)
        if np.isfinite(y).any():
            lines += ax.plot(x, y, color="#2f4f8f", lw=0.8, ls="--", gid=LAYER_GID,
                             label=f"{above.name} / {layer.name}")
    return lines


def plot_fs_map(ax, graph, vertex_fs, scene, surfaces=(), size=6.0):
    """Void vertices coloured by FS class; returns the scatter (for a colour bar)."""
    xy = graph.vertex_xy
    ok = np.isfinite(vertex_fs) & np.all(np.isfinite(xy), axis=1)
    ax.scatter(xy[~ok, 0], xy[~ok, 1], s=size * 0.4, c="#dddddd", lw=0, rasterized=True)
    sc = ax.scatter(xy[ok, 0], xy[ok, 1], s=size, c=vertex_fs[ok], cmap=FS_CMAP, norm=FS_NORM,
                    lw=0, rasterized=True)
    _ground(ax, scene)
    for surf, style in surfaces:
        plot_surface(ax, surf, scene, **style)
    ax.set_aspect("equal")
    return sc


def _colorbar(fig, sc, ax) -> None:
    cb = fig.colorbar(sc, ax=ax, ticks=0.5 * (FS_CLASSES[:-1] + FS_CLASSES[1:]), shrink=0.8)
    cb.ax.set_yticklabels(_CLASS_LABELS)
    cb.set_label("FS")


def _overlay_reference(res):
    """(name, result) of the reference drawn with the graph method's critical surface:
    ``outputs.overlay``, else the first listed one with a critical surface; (None, None)."""
    name = res.study.config.outputs.overlay
    if name is None:
        name = next((n for n, r in res.references.items() if r.critical is not None), None)
    ref = res.references.get(name)
    return (name, ref) if ref is not None and ref.critical is not None else (None, None)


def _overlays(res, variant):
    out = []
    c = variant.critical
    if c is not None:
        out.append((res.surfaces[c], {"color": "k", "lw": 2.0,
                                      "label": f"critical, graph FS {variant.fs_min:.2f}"}))
    name, ref = _overlay_reference(res)
    if ref is not None:
        out.append((ref.critical, {"color": "k", "lw": 1.5, "ls": "--",
                                   "label": f"{name} critical, FS {ref.fs_min:.2f}"}))
    return out


def plot_reference_surfaces(ax, res, scene, against=None) -> None:
    """Every reference's `critical` surface, one colour each, labelled with its FS.

    With `against` (a SlipSurface), each label also gives the surface's mean and
    maximum distance from it (`geoslope.surface_distance`).
    """
    from geoslope.analysis.surface_distance import surface_distance

    refs = [(n, r) for n, r in res.references.items() if r.critical is not None]
    for (name, r), colour in zip(refs, plt.cm.tab10(np.arange(len(refs)) % 10), strict=True):
        label = f"{name} critical ({r.critical.kind}), FS {r.fs_min:.2f}"
        if against is not None:
            try:
                d = surface_distance(r.critical, against, scene)
                label += f"; {d.mean:.2f} m mean, {d.max:.2f} m max from graph's"
            except ValueError:  # one of them has no part inside the slope
                pass
        plot_surface(ax, r.critical, scene, color=colour, lw=1.6, label=label)


PARTICLE_DISPLACEMENT = "particle_displacement"
"""A reference whose ``arrays`` hold this key, (N, 2) in m, colours the packing of the
critical-surfaces figure by its displacement magnitude (the DEM references do)."""


def _critical_surfaces(res, outdir: Path, dpi: int) -> list[Path]:
    """Packing (coloured by a reference's displacement, if any) with every critical surface."""
    main = res.variants[0] if res.variants else None
    graph = None if main is None or main.critical is None else res.surfaces[main.critical]
    if not any(r.critical is not None for r in res.references.values()):
        return []
    fields = [(n, r.arrays[PARTICLE_DISPLACEMENT]) for n, r in res.references.items()
              if len(r.arrays.get(PARTICLE_DISPLACEMENT, ())) == res.state.n_particles]
    fig, ax = plt.subplots(figsize=(11, 5))
    if fields:
        name, u = fields[0]
        mag = np.hypot(u[:, 0], u[:, 1])
        top = max(float(mag.max()), 1e-9)
        disks = plot_packing(ax, res.state, values=np.clip(mag, top * 1e-3, None),
                             cmap="viridis", norm=LogNorm(top * 1e-3, top), edge="none")
        fig.colorbar(disks, ax=ax, shrink=0.8, label=f"displacement |u| (m), {name}")
    else:
        plot_packing(ax, res.state)
    _ground(ax, res.study.scene)
    if graph is not None:
        plot_surface(ax, graph, res.study.scene, color="k", lw=2.2,
                     label=f"graph critical ({main.name}), FS {main.fs_min:.2f}")
    plot_reference_surfaces(ax, res, res.study.scene, against=graph)
    ax.set_title("critical surfaces of the graph method and of each reference")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), fontsize=8)
    return [save_figure(fig, outdir / "critical_surfaces.png", dpi)]


def save_figure(fig, path: Path, dpi: int) -> Path:
    """Write to a temporary name, then rename: no truncated figure survives a crash."""
    tmp = path.with_name(path.stem + ".partial" + path.suffix)
    try:
        fig.savefig(tmp, dpi=dpi, bbox_inches="tight")
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
        plt.close(fig)
    return path


def study_figures(res, outdir: Path, dpi: int = 150) -> list[Path]:
    """Write the standard figures of a study result into `outdir`; returns their paths."""
    outdir = Path(outdir)
    written: list[Path] = []
    scene = res.study.scene
    if res.state is not None:
        fig, ax = plt.subplots(figsize=(10, 5))
        main = res.variants[0] if res.variants else None
        mass = None
        if main is not None and main.critical is not None:
            mass = res.sequences[main.critical].in_mass
        plot_packing(ax, res.state, mass)
        _ground(ax, scene)
        if main is not None:
            for surf, style in _overlays(res, main):
                plot_surface(ax, surf, scene, **style)
        ax.set_title(f"packing: {res.state.n_particles} particles"
                     + ("" if mass is None else ", sliding mass of the critical surface"))
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="lower right", fontsize=8)
        written.append(save_figure(fig, outdir / "packing.png", dpi))
        written += _critical_surfaces(res, outdir, dpi)
    if res.graph is not None and res.variants:
        n = len(res.variants)
        cols = min(n, 2)
        rows = -(-n // cols)
        fig, axes = plt.subplots(rows, cols, figsize=(10 if n == 1 else 16, 5 * rows),
                                 squeeze=False)
        for ax in axes.ravel()[n:]:
            ax.set_visible(False)
        sc = None
        for ax, v in zip(axes.ravel(), res.variants, strict=False):
            sc = plot_fs_map(ax, res.graph, v.vertex_fs, scene, _overlays(res, v))
            ax.set_title(f"FS map ({v.name}): FS = {v.fs_label()}")
            ax.set_xlabel("x (m)")
            ax.set_ylabel("y (m)")
            if ax.get_legend_handles_labels()[0]:
                ax.legend(loc="lower right", fontsize=8)
        _colorbar(fig, sc, axes.ravel()[:n].tolist())
        written.append(save_figure(
            fig, outdir / ("fs_map_comparison.png" if n > 1 else "fs_map.png"), dpi))
        written += _grid_figure(res, outdir, dpi)
        written += _versus_reference(res, outdir, dpi)
        if n > 1:
            written += _comparison_figures(res, outdir, dpi)
    return written


def _grid_figure(res, outdir: Path, dpi: int) -> list[Path]:
    """Minimum graph FS about each centre of the surfaces that have one (`SlipSurface.pivot`)."""
    pivoted = [k for k, s in enumerate(res.surfaces) if s.pivot is not None]
    v = res.variants[0]
    if len(pivoted) < 4:
        return []
    centres = np.array([res.surfaces[k].pivot for k in pivoted])
    fs = np.where(v.slid[pivoted], v.fs[pivoted], np.nan)
    keys, inv = np.unique(np.round(centres, 6), axis=0, return_inverse=True)
    best = np.full(len(keys), np.nan)
    for k in range(len(keys)):
        vals = fs[inv.ravel() == k]
        if np.any(np.isfinite(vals)):
            best[k] = np.nanmin(vals)
    ok = np.isfinite(best)
    if ok.sum() < 4 or len(np.unique(keys[ok, 0])) < 2 or len(np.unique(keys[ok, 1])) < 2:
        return []
    fig, ax = plt.subplots(figsize=(6, 5))
    t = ax.tricontourf(keys[ok, 0], keys[ok, 1], best[ok], levels=14, cmap="viridis")
    ax.plot(keys[ok, 0], keys[ok, 1], "k.", ms=2)
    fig.colorbar(t, ax=ax, label="min FS about the centre")
    k = int(np.nanargmin(best))
    ax.plot(*keys[k], "r*", ms=12, label=f"min {best[k]:.3f}")
    name, ref = _overlay_reference(res)
    if ref is not None and ref.critical.pivot is not None:
        ax.plot(*ref.critical.pivot, "wx", ms=10, mew=2, label=f"{name} critical centre")
    ax.legend(fontsize=8)
    ax.set_xlabel("centre x (m)")
    ax.set_ylabel("centre y (m)")
    ax.set_title(f"graph FS over surface centres, {_which_variant(res)}", fontsize=10)
    ax.set_aspect("equal")
    return [save_figure(fig, outdir / "fs_centres.png", dpi)]


def _which_variant(res) -> str:
    """``variant 'main'``, or with several, that it is the first (the baseline) of N."""
    name = res.variants[0].name
    n = len(res.variants)
    return f"variant {name!r}" + (f" (the first of {n} variants)" if n > 1 else "")


def _variant_colours(n: int) -> np.ndarray:
    return plt.cm.tab10(np.arange(n) % 10) if n <= 10 else plt.cm.tab20(np.arange(n) % 20)


def _comparison_bars(res, rows: list[dict], outdir: Path, dpi: int) -> Path:
    """Critical FS per variant (with its ties) and every variant's critical surfaces."""
    from geoslope.analysis.comparison import tied_critical

    n = len(res.variants)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(15, max(5.0, 2.0 + 0.45 * n)),
                                 gridspec_kw={"width_ratios": [1, 1.6]})
    colours = _variant_colours(n)
    fs = np.array([r["fs_min"] for r in rows])
    refs = {name: r.fs_min for name, r in res.references.items() if np.isfinite(r.fs_min)}
    known = np.r_[fs[np.isfinite(fs)], list(refs.values())]
    lo, hi = (known.min(), known.max()) if len(known) else (0.0, 1.0)
    pad = max(0.05 * (hi - lo), 0.02 * max(hi, 1e-9))
    x0 = lo - 2 * pad
    y = np.arange(n)
    a1.barh(y, np.where(np.isfinite(fs), fs - x0, 0.0), left=x0, color=colours, height=0.7)
    for k, r in enumerate(rows):
        label = ("> F_max" if not np.isfinite(r["fs_min"]) else f"{r['fs_min']:.3f}"
                 + (f" ({r['tied']} tied)" if r["tied"] > 1 else ""))
        a1.text(fs[k] if np.isfinite(fs[k]) else x0, k, " " + label, va="center", fontsize=8)
    styles = ["--", ":", "-.", (0, (5, 1, 1, 1))]
    for k, (name, value) in enumerate(refs.items()):
        a1.axvline(value, ls=styles[k % len(styles)], lw=1.2, color="k",
                   label=f"{name}: {value:.3f}")
    a1.set_yticks(y, [r["variant"] for r in rows], fontsize=8)
    a1.invert_yaxis()
    a1.set_xlim(x0, hi + 6 * pad)
    a1.set_xlabel("critical FS (the axis does not start at 0)")
    a1.set_title("critical FS by variant, in study order")
    if refs:
        a1.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), fontsize=8,
                  title="references", title_fontsize=8)
    plot_packing(a2, res.state)
    groups: dict[tuple, list[int]] = {}  # variants with the same tied critical surfaces
    for k, v in enumerate(res.variants):
        groups.setdefault(tuple(tied_critical(v).tolist()), []).append(k)
    for g, (surfs, members) in enumerate(groups.items()):
        if not surfs:
            continue
        names = (", ".join(res.variants[k].name for k in members) if len(members) <= 3 else
                 f"{res.variants[members[0]].name} … {res.variants[members[-1]].name} "
                 f"({len(members)} variants)")
        fs_g = sorted({rows[k]["fs_min"] for k in members})
        fs_text = f"{fs_g[0]:.3f}" if len(fs_g) == 1 else f"{fs_g[0]:.3f} to {fs_g[-1]:.3f}"
        label = (f"{names}: FS {fs_text}" + (f", {len(surfs)} tied surfaces" if len(surfs) > 1
                                              else f", surface {surfs[0]}"))
        for j, s in enumerate(surfs):
            plot_surface(a2, res.surfaces[s], res.study.scene, color=colours[members[0]],
                         lw=max(3.2 - 0.5 * g, 0.8), ls=styles[g % len(styles)] if g else "-",
                         label=label if j == 0 else None)
    a2.set_xlabel("x (m)")
    a2.set_ylabel("y (m)")
    a2.set_title("critical surfaces of every variant (all surfaces of a tie drawn)")
    if a2.get_legend_handles_labels()[0]:
        a2.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), fontsize=8, ncol=1)
    return save_figure(fig, outdir / "comparison.png", dpi)


def _difference_maps(res, rows: list[dict], outdir: Path, dpi: int) -> Path:
    """ΔFS of every void vertex, each variant against the baseline (the first variant)."""
    from matplotlib.colors import Normalize

    base, others = res.variants[0], res.variants[1:]
    diffs = []
    for v in others:
        both = np.isfinite(v.vertex_fs) & np.isfinite(base.vertex_fs)
        diffs.append((both, np.subtract(v.vertex_fs, base.vertex_fs, where=both,
                                        out=np.full(len(both), np.nan))))
    top = max([float(np.nanmax(np.abs(d), initial=0.0)) for _, d in diffs] + [1e-3])
    norm = Normalize(-top, top)
    cols = min(len(others), 3)
    nrows = -(-len(others) // cols)
    xy = res.graph.vertex_xy
    span = np.nanmax(xy, axis=0) - np.nanmin(xy, axis=0)
    aspect = float(span[1] / span[0]) if span[0] > 0 else 1.0
    fig, axes = plt.subplots(nrows, cols, figsize=(6.0 * cols, (6.0 * aspect + 1.0) * nrows),
                             squeeze=False, layout="constrained")
    for ax in axes.ravel()[len(others):]:
        ax.set_visible(False)
    sc = None
    for ax, v, row, (both, d) in zip(axes.ravel(), others, rows[1:], diffs, strict=False):
        one = np.isfinite(v.vertex_fs) != np.isfinite(base.vertex_fs)
        ax.scatter(xy[~both & ~one, 0], xy[~both & ~one, 1], s=1.5, c="#dddddd", lw=0,
                   rasterized=True)
        ax.scatter(xy[one, 0], xy[one, 1], s=4, c="k", lw=0, rasterized=True)
        sc = ax.scatter(xy[both, 0], xy[both, 1], s=5, c=d[both], cmap="RdBu", norm=norm, lw=0,
                        rasterized=True)
        _ground(ax, res.study.scene)
        mean = "-" if not np.isfinite(row["dfs_mean"]) else f"{row['dfs_mean']:+.3f}"
        ax.set_title(f"{v.name} − {base.name}\nmean ΔFS {mean}, {row['fell']} fell, "
                     f"{row['rose']} rose, {row['newly_slid']} newly slid", fontsize=8)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    cb = fig.colorbar(sc, ax=axes.ravel()[:len(others)].tolist(), shrink=0.9)
    cb.set_label(f"ΔFS of the vertex against {base.name!r} (red: lower); black: an FS in "
                 "one only", fontsize=8)
    fig.suptitle(f"FS map of each variant minus the baseline's ({base.name}); counts over the "
                 "surfaces slid in both", fontsize=10)
    return save_figure(fig, outdir / "fs_difference.png", dpi)


def _fs_vs_parameter(res, rows: list[dict], outdir: Path, dpi: int) -> list[Path]:
    """Critical and median surface FS against each parameter that a series of variants sweeps."""
    from geoslope.analysis.comparison import swept_parameters

    series = swept_parameters(res.variants)
    if not series:
        return []
    fig, axes = plt.subplots(1, len(series), figsize=(5.5 * len(series), 4.2), squeeze=False)
    for ax, (key, members, values) in zip(axes.ravel(), series, strict=True):
        fs = np.array([rows[k]["fs_min"] for k in members])
        slid = np.all([res.variants[k].slid for k in members], axis=0)
        ax.plot(values, fs, "o-", color="C0", label="critical FS")
        for x, k in zip(values, members, strict=True):
            if rows[k]["tied"] > 1:
                ax.annotate(f"{rows[k]['tied']} tied", (x, rows[k]["fs_min"]), fontsize=7,
                            textcoords="offset points", xytext=(3, -10))
        if np.any(slid):
            med = [float(np.median(res.variants[k].fs[slid])) for k in members]
            ax.plot(values, med, "s--", color="C1",
                    label=f"median FS of the {int(slid.sum())} surfaces slid in all")
        ax.set_xlabel(key)
        ax.set_ylabel("FS")
        ax.set_title(f"FS against {key}\n({len(members)} variants, all else the same)",
                     fontsize=9)
        ax.legend(fontsize=8)
    return [save_figure(fig, outdir / "fs_vs_parameter.png", dpi)]


def _comparison_figures(res, outdir: Path, dpi: int) -> list[Path]:
    """The figures of a study with variants: comparison.png, fs_difference.png and, for a
    series of variants that sweeps one parameter, fs_vs_parameter.png."""
    from geoslope.analysis.comparison import compare

    rows = compare(res.variants)
    return [_comparison_bars(res, rows, outdir, dpi), _difference_maps(res, rows, outdir, dpi),
            *_fs_vs_parameter(res, rows, outdir, dpi)]


def _versus_reference(res, outdir: Path, dpi: int) -> list[Path]:
    """Graph FS against each limit-equilibrium FS, surface by surface."""
    v = res.variants[0]
    refs = {n: r for n, r in res.references.items()
            if len(r.fs) == len(res.surfaces) and np.any(np.isfinite(r.fs))}
    if not refs:
        return []
    fig, ax = plt.subplots(figsize=(5.5, 5))
    top = 0.0
    for name, r in refs.items():
        ok = v.slid & np.isfinite(r.fs)
        ax.plot(r.fs[ok], v.fs[ok], ".", ms=3, label=f"{name} ({ok.sum()} surfaces)")
        top = max(top, np.nanmax(r.fs[ok], initial=0), np.nanmax(v.fs[ok], initial=0))
    ax.plot([0, top], [0, top], "k-", lw=0.8, label="equal")
    ax.set_xlabel("limit-equilibrium FS of the surface")
    ax.set_ylabel(f"graph-method FS of the surface ({v.settings['weights']} weights)")
    ax.set_title(f"surface by surface, {_which_variant(res)}", fontsize=10)
    ax.legend(fontsize=8)
    return [save_figure(fig, outdir / "fs_vs_reference.png", dpi)]
