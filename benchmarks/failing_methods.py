"""Where methods fail (issue 15): every method's FS on hard cases, or its stated failure.

    python benchmarks/failing_methods.py [--cases NAME ...] [--quick] [--markdown] [--csv PATH]

Each study of configs/cases/ (or the given ones) runs once through the study runner: the
graph method (the study's default, `mohr-coulomb`) on its DEM packing, the slice methods
(Bishop, Janbu, Spencer, Morgenstern–Price: their own circle search, and per trial
circle), the log-spiral upper bound and the DEM strength reduction. One table: a row per
case, a column per method. A cell is an FS only where the method claims a solution; with
it go the surfaces it could not score, counted by reason (the slices' flags, the path
search's reasons), and for the graph method Bishop's minimum over the same circles (the
graph method cannot go below what its grid offers) and, where it could not score them
all, over the circles it scored. Otherwise the cell is the stated failure. ``✗`` marks
an FS outside the method's documented accuracy (`ACCURACY`, docs/validation.md "Where
methods fail") of the case's reference, or a bound the graph method states ("> F_max",
"<= F_0") that the reference breaks by more than that (`misses`). The reference is the
case's closed form where it has one (Taylor's chart, the infinite slope), else the
log-spiral upper bound where that applies, else Bishop's own search (said so).

``--quick`` doubles the particle radii (a quarter of the particles) and the grid steps and
loosens the DEM strength reduction: the sizes the test suite runs (tests/study/
test_failing_methods.py). Stage lines go to stderr, the table to stdout.
"""

from __future__ import annotations

import argparse
import csv
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from geoslope.io.tables import text_table
from geoslope.model.outcome import invalid_reasons
from geoslope.runtime.progress import note
from geoslope.study.config import StudyError, load_study
from geoslope.study.reduced_size import reduced_overrides
from geoslope.study.run import run_study, scene_references

ROOT = Path(__file__).resolve().parents[1]
CASES = ROOT / "configs" / "cases"
QUICK = 2.0
METHODS = ("graph", "bishop", "janbu", "spencer", "morgenstern-price", "log-spiral",
           "dem-strength-reduction")
ACCURACY = {"graph": 0.10, "bishop": 0.05, "janbu": 0.15, "spencer": 0.05,
            "morgenstern-price": 0.05, "log-spiral": 0.05, "dem-strength-reduction": 0.30}
"""Documented accuracy of each method against a case's reference (relative): what the
project's own validation measured (docs/validation.md, "Where methods fail")."""
SLICE_FLAGS = {1: "geometry", 2: "no_convergence", 4: "no_solution", 8: "m_alpha",
               16: "negative_normal", 32: "interslice_tension"}
"""The slice methods' per-surface flag bits (`geoslope_lem` plugin docstring)."""
TAYLOR = {60.0: 0.191, 90.0: 0.261}
"""Taylor's (1937) stability number c / (γ H F) of φ = 0 slopes, toe circles (β ≥ 53°)."""


@dataclass
class Reference:
    """A case's reference FS and where it comes from."""

    fs: float
    source: str


def reference(scene, bishop: float) -> Reference:
    """The case's reference: closed form, else the log-spiral bound, else Bishop's search."""
    from geoslope_lem.logspiral import log_spiral_fs

    m = scene.material
    h = scene.height
    dx, dy = np.abs(np.asarray(scene.crest) - np.asarray(scene.toe))
    beta = float(np.degrees(np.arctan2(dy, dx)))
    simple = (len(scene.layers) == 1 and scene.water_table is None
              and not scene.tension_crack_depth)
    if simple and m.friction_angle == 0 and round(beta) in TAYLOR:
        n = TAYLOR[round(beta)]
        return Reference(m.cohesion / (n * m.unit_weight * h), f"Taylor (1937), N = {n}")
    if simple and m.cohesion == 0:
        return Reference(m.tan_phi / np.tan(np.radians(beta)), "infinite slope tanφ / tanβ")
    if simple:
        return Reference(log_spiral_fs(h, beta, m.cohesion, m.friction_angle, m.unit_weight),
                         "log-spiral upper bound (Chen 1975)")
    return Reference(bishop, "Bishop, own search (no closed form)")


def misses(fs: float, bounds: tuple[float, float] | None, ref: float, accuracy: float
           ) -> bool:
    """A claimed FS further than `accuracy` (relative) from `ref`, or a claimed range
    ``bounds`` (lo, hi) — "> F_max" is (F_max, inf) — that `ref` lies outside of by more."""
    if np.isfinite(fs):
        return abs(fs / ref - 1) > accuracy
    if bounds is None:
        return False
    return ref < bounds[0] * (1 - accuracy) or ref > bounds[1] * (1 + accuracy)


def quick_overrides(path: Path) -> list[str]:
    """``--set`` overrides of the study at `path` for the reduced sizes (module docstring)."""
    import yaml

    raw = yaml.safe_load(path.read_text())
    return reduced_overrides(raw, QUICK) + [
        f"references.{k}.surface_steps=0" for k, ref in enumerate(raw.get("references") or [])
        if ref.get("plugin") == "dem-strength-reduction"]


def _counted(counts: dict[str, int], total: int) -> str:
    return f"{sum(counts.values())}/{total}: " + ", ".join(f"{why} {n}"
                                                          for why, n in counts.items())


def _on_scored(bishop, res) -> str:
    """", on the scored ones F": Bishop's minimum over the circles the graph method scored,
    where it could not score them all."""
    scored = np.array([q.valid for q in res.sequences])
    fs = np.asarray(bishop.fs, float)
    if scored.all() or len(fs) != len(scored) or not np.isfinite(fs[scored]).any():
        return ""
    return f", on the scored ones {np.nanmin(fs[scored]):.3f}"


def slice_cell(fs_min: float, fs: np.ndarray, flags: np.ndarray, notes: str) -> str:
    """A slice method's cell: its own-search FS; then, over the trial circles (S,), how many
    have no FS and why, and how many have one with a warning flag (counted by flag)."""
    def top(mask: np.ndarray) -> str:
        counts = {name: int(np.count_nonzero(flags[mask] & bit))
                  for bit, name in SLICE_FLAGS.items()}
        return ", ".join(f"{k} {v}" for k, v in sorted(counts.items(), key=lambda kv: -kv[1])
                         if v)
    n = len(fs)
    none, warned = ~np.isfinite(fs), np.isfinite(fs) & (flags != 0)
    parts = [f"{fs_min:.3f}" if np.isfinite(fs_min) else f"no FS: {notes.split(';')[0]}"]
    if none.any():
        parts.append(f"no FS on {none.sum()}/{n}: {top(none)}")
    if warned.any():
        parts.append(f"warned on {warned.sum()}/{n}: {top(warned)}")
    return "; ".join(parts)


def run_case(path: Path, quick: bool) -> dict:
    """Run one case; returns ``case, reference, source, cells`` (method -> text) and
    ``fs`` (method -> the claimed FS or NaN)."""
    overrides = quick_overrides(path) if quick else []
    study = load_study(path, overrides)
    row: dict = {"case": path.stem, "cells": {}, "fs": {}, "bounds": {}}
    try:
        res = run_study(study)
    except ValueError as exc:  # the DEM slope does not stand, the source failed, ...
        why = str(exc).splitlines()[0]
        note(f"{path.stem}: no graph result: {why}")
        row["cells"]["graph"] = f"no result: {why}"
        row["fs"]["graph"] = float("nan")
        refs = scene_references(study)
        for ref in study.references:
            if ref.needs_state:
                row["cells"][ref.name] = "no packing to run on"
                row["fs"][ref.name] = float("nan")
    else:
        v = res.variants[0]
        label = v.fs_label()
        why = invalid_reasons(res.sequences)
        invalid = f"; not scored: {_counted(why, len(res.sequences))}" if why else ""
        bishop = res.references.get("bishop")
        same = "" if bishop is None or not np.isfinite(bishop.fs).any() else \
            f" (Bishop on its circles {np.nanmin(bishop.fs):.3f}{_on_scored(bishop, res)})"
        row["cells"]["graph"] = label + same + invalid
        status, red = v.fs_status(), v.settings["reduction"]
        row["fs"]["graph"] = v.fs_min if status == "slid" else float("nan")
        if status.startswith(">"):       # nothing slid by F_max: the claim FS > F_max
            row["bounds"]["graph"] = (float(red["stop"]), np.inf)
        elif status.startswith("<="):    # slid at the first trial: the claim FS <= F_0
            row["bounds"]["graph"] = (0.0, float(red["start"]))
        refs = res.references
    for name, out in refs.items():
        row["fs"][name] = out.fs_min
        if name in ("bishop", "janbu", "spencer", "morgenstern-price", "ordinary"):
            row["cells"][name] = slice_cell(out.fs_min, np.asarray(out.fs, float),
                                            np.asarray(out.flags), out.notes)
        elif np.isfinite(out.fs_min):
            row["cells"][name] = f"{out.fs_min:.3f}"
        else:
            row["cells"][name] = out.notes.split(": ", 1)[-1].split(";")[0]
    ref = reference(study.scene, row["fs"].get("bishop", float("nan")))
    row["reference"], row["source"] = ref.fs, ref.source
    for name in row["cells"]:
        if name in ACCURACY and np.isfinite(ref.fs) and misses(
                row["fs"].get(name, float("nan")), row["bounds"].get(name), ref.fs,
                ACCURACY[name]):
            row["cells"][name] = "✗ " + row["cells"][name]
    return row


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", nargs="+", help="names in configs/cases/ or study paths")
    ap.add_argument("--quick", action="store_true", help="reduced sizes (module docstring)")
    ap.add_argument("--markdown", action="store_true", help="print a markdown table")
    ap.add_argument("--csv", type=Path, help="also write the cells to this CSV file")
    args = ap.parse_args(argv)
    paths = [Path(c) if c.endswith(".yaml") else CASES / f"{c}.yaml"
             for c in (args.cases or sorted(p.stem for p in CASES.glob("*.yaml")))]
    rows = []
    for k, path in enumerate(paths, 1):
        note(f"[{k}/{len(paths)}] {path.stem}")
        try:
            rows.append(run_case(path, args.quick))
        except StudyError as exc:
            print(exc, file=sys.stderr)
            return 2
    header = ["case", "reference", *METHODS]
    cells = [header] + [[r["case"], f"{r['reference']:.3f} ({r['source']})",
                         *(r["cells"].get(m, "not run") for m in METHODS)] for r in rows]
    print(text_table(cells, args.markdown))
    print("\n✗: outside the method's documented accuracy of the reference, or a stated bound "
          "(> F_max) the reference breaks by more ("
          + ", ".join(f"{m} {100 * a:.0f} %" for m, a in ACCURACY.items()) + ")")
    if args.csv:
        tmp = args.csv.with_suffix(".partial")
        with tmp.open("w", newline="") as f:
            csv.writer(f).writerows(cells)
        tmp.replace(args.csv)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
