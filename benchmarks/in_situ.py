"""In-situ specimens: the slope's own material sheared in the biaxial test (issue 29; docs/
validation.md, "The slope's own material: in-situ specimens").

    python benchmarks/in_situ.py --study configs/paper-case.yaml --states A/state.h5 ...
        [--blocks 3] [--size 2 4] [--depth 0.5] [--margin 0.4] [--cut X0,X1,Y0,Y1 ...]
        [--pressures 0.25 0.5 1.0 1.5] [--stress-matched [--at-rest]]
        [--control-seeds 1 2 3] [--cut-control-seeds 1 2 3 [--bonded-at M]] [--out DIR]

From each settled packing (`state.h5` of a `numba-dem` run of the study) `--blocks` blocks
of `--size` m are cut side by side behind the crest, their tops `--depth` m below it
(`geoslope_dem.lab.in_situ.crest_cuts`; `--cut` adds rectangles of its own), and each is
sheared at σ3 = the pressures × γH/2 with its own bonds and the micro parameters the DEM
references restart the packing with (`in_situ_biaxial`). `--stress-matched`: per such
column one block per σ3, from the depth whose in-situ mean stress is that σ3
(`stress_matched_cuts`); with `--at-rest` each sheared from the σxx, σyy it carried.
`--control-seeds`: fresh lab specimens of the same size and the packing's recorded
calibration, prepared as the slope (`geoslope_dem.lab.retest`), the lab's value at that
size. `--cut-control-seeds`: blocks cut the same way out of lab specimens (`lab_cut`),
what the cut itself costs. Every block's result is kept in
`--out` as JSON (a rerun reads it back), then one markdown table: per block its in-situ
σxx, σyy (× γH/2), c, φ, E, ν, q / q* (`strength_ratio`); the mean ± sd per packing and
over all; the controls; the calibration's own; and Bishop's critical FS (own circle
search) with each mean c, φ (tan φ averaged).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from geoslope_dem.calibrated_slope import recorded_calibration
from geoslope_dem.lab.biaxial import biaxial, specimens
from geoslope_dem.lab.box import box_size
from geoslope_dem.lab.calibration import with_micro
from geoslope_dem.lab.in_situ import (
    Cut,
    crest_cuts,
    cut_block,
    in_situ_biaxial,
    stress_matched_cuts,
)
from geoslope_dem.lab.retest import RetestSettings, retest
from geoslope_dem.params import ReductionParams
from geoslope_dem.slope import SlopeRun
from geoslope_lem.methods import Solver, circle_search

import geoslope
from geoslope.study.config import load_study

ROOT = Path(__file__).resolve().parents[1]


def block_row(state_path: Path, cuts: list[Cut], pressures: list[float], level: float,
              out: Path) -> dict:
    """One test series' result (cached as JSON in `out`): one cut's block at every σ3, or
    each cut's at its own (`in_situ_biaxial`); c (Pa), φ (deg), E (Pa), ν, the in-situ
    σxx, σyy (Pa), particles, bonds of each cut, seconds."""
    tag = "" if len(cuts) == 1 else "depth-" if pressures else "rest-"
    key = out / f"{tag}{state_path.parent.name}-{cuts[0].x0:.2f}-{cuts[0].y0:.2f}.json"
    if key.exists():
        return json.loads(key.read_text())
    state = geoslope.ParticleState.load(state_path)
    physics = ReductionParams().physics(state.provenance)
    t0, c0 = time.perf_counter(), time.process_time()
    res = in_situ_biaxial(state, physics, cuts,
                          [m * level for m in pressures] if pressures else None)
    b = res.biaxial
    row = {"packing": str(state_path), "seed": state.provenance.get("seed"),
           "cuts": [dataclasses.asdict(c) for c in cuts], "stress": res.stress,
           "particles": res.particles, "bonds": res.bonds, "c": b.peak.cohesion,
           "phi": b.peak.friction_angle, "E": b.young, "nu": b.poisson,
           "peaks": [t.peak for t in b.tests], "broken": [t.broken for t in b.tests],
           "wall": time.perf_counter() - t0, "cpu": time.process_time() - c0}
    key.write_text(json.dumps(row, default=float))
    print(f"{key.name}: c {row['c'] / 1e3:.2f} kPa, φ {row['phi']:.2f}°, E "
          f"{row['E'] / 1e6:.2f} MPa, {row['wall']:.0f} s wall, {row['cpu']:.0f} s CPU",
          file=sys.stderr, flush=True)
    return row


def control(state_path: Path, seeds: list[int], size: tuple[float, float],
            pressures: list[float], level: float, out: Path) -> list[dict]:
    """Fresh lab specimens of `size` (m) of the packing's recorded calibration, one per seed
    (`retest`, prepared as the slope), cached in `out`."""
    key = out / f"control-{size[0]:g}x{size[1]:g}-{'-'.join(map(str, seeds))}.json"
    if key.exists():
        return json.loads(key.read_text())
    run, _, cal, _ = recorded_calibration(geoslope.ParticleState.load(state_path))
    res = retest(run, cal, RetestSettings(width=size[0], height=size[1],
                                          pressures=tuple(pressures), seeds=tuple(seeds)),
                 level)
    rows = [{"seed": s.seed, "particles": s.n_particles, "c": s.cohesion,
             "phi": s.friction_angle, "E": s.young, "nu": s.poisson} for s in res.seeds]
    key.write_text(json.dumps(rows))
    return rows


def lab_cut(state_path: Path, seed: int, size: tuple[float, float], bonded_at: float | None,
            pressures: list[float], level: float, out: Path) -> dict:
    """The cut's control (cached in `out`): blocks of `size` (m) cut from the middle of lab
    specimens of the packing's recorded calibration (its size, prepared as the slope:
    consolidated with the calibrated kn and the consolidation μp at `bonded_at` × γH/2, or
    None: each at its test's σ3, then bonded with its NBS = SBS) and tested as in-situ
    blocks are (the slope's micro parameters): what cutting does to a lab material."""
    tag = "own" if bonded_at is None else f"{bonded_at:g}"
    key = out / f"labcut-{seed}-{size[0]:g}x{size[1]:g}-{tag}.json"
    if key.exists():
        return json.loads(key.read_text())
    state = geoslope.ParticleState.load(state_path)
    run, lab, cal, _ = recorded_calibration(state)
    packed = with_micro(run, cal.kn, cal.consolidated_friction, cal.bond)
    at = pressures if bonded_at is None else [bonded_at]
    physics = ReductionParams().physics(state.provenance)
    blocks = []
    for spec in specimens(packed, [m * level for m in at], lab.width, lab.height, seed):
        spec.bond_touching(cal.bond, cal.bond)
        (w, h), x0, y0 = box_size(spec), float(spec.seg[3, 0, 0]), float(spec.seg[0, 0, 1])
        cx, cy = x0 + 0.5 * w, y0 + 0.5 * h
        cut = Cut(cx - 0.5 * size[0], cx + 0.5 * size[0], cy - 0.5 * size[1],
                  cy + 0.5 * size[1])
        blocks.append(cut_block(spec.to_state({"source": "lab"}), physics, cut))
    blocks = blocks * len(pressures) if len(blocks) == 1 else blocks
    b = biaxial(SlopeRun(physics=physics), 0.0, 0.0, [m * level for m in pressures], 0.0,
                0.0, 0, consolidated=blocks)
    row = {"seed": seed, "particles": len(blocks[0].x), "bonded_at": tag,
           "c": b.peak.cohesion, "phi": b.peak.friction_angle, "E": b.young, "nu": b.poisson,
           "peaks": [t.peak for t in b.tests], "whole": len(spec.x)}
    key.write_text(json.dumps(row, default=float))
    return row


def strength_ratio(row: dict, scene: geoslope.Scene) -> float:
    """Mean over a row's tests of the peak deviator over the scene material's (its c, φ) at
    the σ3 the test held: q / q*(σ3) (NaN without the peaks)."""
    if "peaks" not in row:
        return float("nan")
    m = scene.material
    n = np.tan(np.radians(45.0 + 0.5 * m.friction_angle)) ** 2
    s3, s1 = np.array(row["peaks"], float).T
    return float(np.mean((s1 - s3) / (s3 * (n - 1.0) + 2.0 * m.cohesion * np.sqrt(n))))


def mean_sd(rows: list[dict], name: str) -> tuple[float, float]:
    v = np.array([r[name] for r in rows], float)
    return float(v.mean()), float(v.std(ddof=1)) if len(v) > 1 else float("nan")


def bishop(scene: geoslope.Scene, cohesion: float, phi: float) -> float:
    """Bishop's critical FS (own circle search) of `scene` with c (Pa), φ (deg) for all."""
    layers = [dataclasses.replace(lay, material=dataclasses.replace(
        lay.material, cohesion=cohesion, friction_angle=phi)) for lay in scene.layers]
    return float(circle_search(dataclasses.replace(scene, layers=layers),
                               Solver("bishop")).fs)


def summary(label: str, rows: list[dict], scene: geoslope.Scene) -> str:
    """A mean ± sd row (c, E: means; φ from the mean tan φ) with Bishop of the means."""
    c, c_sd = mean_sd(rows, "c")
    phi = float(np.degrees(np.arctan(np.mean(np.tan(np.radians([r["phi"] for r in rows]))))))
    _, phi_sd = mean_sd(rows, "phi")
    e, e_sd = mean_sd(rows, "E")
    q = np.array([strength_ratio(r, scene) for r in rows])
    ratio = "" if np.all(np.isnan(q)) else f"{q.mean():.2f} ± {q.std(ddof=1):.2f}"
    return (f"| {label} | {len(rows)} | | | {c / 1e3:.2f} ± {c_sd / 1e3:.2f} | {phi:.2f} ± "
            f"{phi_sd:.2f} | {e / 1e6:.2f} ± {e_sd / 1e6:.2f} | | {ratio} | "
            f"**{bishop(scene, c, phi):.3f}** |")


def table(rows: list[dict], controls: list[dict], lab_cuts: list[dict], scene: geoslope.Scene,
          level: float, own: dict) -> str:
    lines = ["| specimen | disks | σxx, σyy in situ (× γH/2) | cut (m) | c (kPa) | φ (°) | "
             "E (MPa) | ν | q / q\\* | Bishop |", "|---|---|---|---|---|---|---|---|---|---|"]
    m = scene.material
    lines.append(f"| scene (target) | | | | {m.cohesion / 1e3:.2f} | {m.friction_angle:.2f} | "
                 f"{m.young / 1e6:.2f} | | 1 | {bishop(scene, m.cohesion, m.friction_angle):.3f} |")
    lines.append(f"| calibration's own specimen | {own['n_particles']} | | | "
                 f"{own['c'] / 1e3:.2f} | {own['phi']:.2f} | {own['E'] / 1e6:.2f} | "
                 f"{own['nu']:.3f} | | {bishop(scene, own['c'], own['phi']):.3f} |")
    for r in rows:
        cuts = r["cuts"]
        where = (f"[{cuts[0]['x0']:.2f}, {cuts[0]['x1']:.2f}] × " + ", ".join(
            f"[{c['y0']:.2f}, {c['y1']:.2f}]" for c in cuts))
        stress = "; ".join(f"{sx / level:.2f}, {sy / level:.2f}" for sx, sy in r["stress"])
        lines.append(f"| in situ, seed {r['seed']} | {'/'.join(map(str, r['particles']))} | "
                     f"{stress} | {where} | {r['c'] / 1e3:.2f} | {r['phi']:.2f} | "
                     f"{r['E'] / 1e6:.2f} | {r['nu']:.3f} | "
                     f"{strength_ratio(r, scene):.2f} | |")
    for seed in sorted({r["seed"] for r in rows}):
        lines.append(summary(f"in situ, seed {seed}: mean ± sd", [r for r in rows
                                                                  if r["seed"] == seed], scene))
    lines.append(summary("**in situ, all blocks: mean ± sd**", rows, scene))
    for r in controls:
        lines.append(f"| lab specimen of the block's size, seed {r['seed']} | "
                     f"{r['particles']} | | | {r['c'] / 1e3:.2f} | {r['phi']:.2f} | "
                     f"{r['E'] / 1e6:.2f} | {r['nu']:.3f} | | |")
    if controls:
        lines.append(summary("**lab, block's size: mean ± sd**", controls, scene))
    for r in lab_cuts:
        lines.append(f"| blocks cut from lab specimens ({r['whole']} disks, bonded at "
                     f"{r['bonded_at']}), seed {r['seed']} "
                     f"| {r['particles']} | | | {r['c'] / 1e3:.2f} | {r['phi']:.2f} | "
                     f"{r['E'] / 1e6:.2f} | {r['nu']:.3f} | {strength_ratio(r, scene):.2f} | |")
    if lab_cuts:
        lines.append(summary("**blocks cut from lab specimens: mean ± sd**", lab_cuts,
                             scene))
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", type=Path, default=ROOT / "configs/paper-case.yaml")
    ap.add_argument("--states", type=Path, nargs="+", required=True)
    ap.add_argument("--blocks", type=int, default=3)
    ap.add_argument("--size", type=float, nargs=2, default=(2.0, 4.0), metavar=("W", "H"))
    ap.add_argument("--depth", type=float, default=0.5)
    ap.add_argument("--margin", type=float, default=0.4)
    ap.add_argument("--cut", nargs="*", default=[], metavar="X0,X1,Y0,Y1")
    ap.add_argument("--pressures", type=float, nargs="+", default=[0.25, 0.5, 1.0, 1.5])
    ap.add_argument("--control-seeds", type=int, nargs="*", default=[])
    ap.add_argument("--at-rest", action="store_true",
                    help="with --stress-matched: each block re-consolidated to its in-situ "
                         "σxx, σyy and sheared at σ3 = σxx (`in_situ_biaxial` at rest)")
    ap.add_argument("--cut-control-seeds", type=int, nargs="*", default=[],
                    help="lab specimens to cut a block out of (`lab_cut`)")
    ap.add_argument("--bonded-at", type=float, default=None,
                    help="the lab specimens' bonding pressure, × γH/2 (default: each "
                         "test's σ3)")
    ap.add_argument("--stress-matched", action="store_true",
                    help="per column one block per σ3, from the depth whose in-situ mean "
                         "stress is that σ3 (`stress_matched_cuts`), instead of one block "
                         "at every σ3")
    ap.add_argument("--out", type=Path, default=Path("in_situ"))
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    scene = load_study(args.study).scene
    level = 0.5 * scene.material.unit_weight * scene.height
    cuts = crest_cuts(scene, *args.size, args.blocks, args.depth, args.margin) + [
        Cut(*map(float, c.split(","))) for c in args.cut]
    t0, c0 = time.perf_counter(), time.process_time()
    rows = []
    for p in args.states:
        if args.stress_matched:
            state = geoslope.ParticleState.load(p)
            series = [stress_matched_cuts(state, scene, c.x0, *args.size,
                                          [m * level for m in args.pressures]) for c in cuts]
        else:
            series = [[c] for c in cuts]
        rows += [block_row(p, s, [] if args.at_rest else args.pressures, level, args.out)
                 for s in series]
    controls = control(args.states[0], args.control_seeds, tuple(args.size), args.pressures,
                       level, args.out) if args.control_seeds else []
    cut_rows = []
    for seed in args.cut_control_seeds:
        try:
            cut_rows.append(lab_cut(args.states[0], seed, tuple(args.size), args.bonded_at,
                                    args.pressures, level, args.out))
        except ValueError as err:  # a block that does not consolidate: said, not kept
            print(f"lab cut, seed {seed}: {err}", file=sys.stderr, flush=True)
    own = geoslope.ParticleState.load(args.states[0]).provenance["calibration"]
    commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
                            capture_output=True, text=True).stdout.strip()
    print(f"In-situ specimens of {args.study.name}, commit {commit}, σ3 "
          f"{', '.join(f'{p:g}' for p in args.pressures)} × γH/2 = {level / 1e3:.1f} kPa; "
          f"{time.perf_counter() - t0:.0f} s wall, {time.process_time() - c0:.0f} s CPU, "
          f"load {os.getloadavg()[0]:.1f}\n")
    print(table(rows, controls, cut_rows, scene, level, own))


if __name__ == "__main__":
    main()
