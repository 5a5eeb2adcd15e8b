"""Accuracy suite (issue 11): the graph method against LEM, limit analysis and DEM, per slope.

    python benchmarks/accuracy_suite.py [--slopes NAME|PATH ...] [--seeds 1 2 3]
        [--variants mohr-coulomb paper ...] [--quick] [--csv PATH] [--markdown] [--cache DIR]
    python benchmarks/accuracy_suite.py --write-configs

Every study of configs/accuracy/ (or the given ones) runs once per DEM seed through the study
runner (`geoslope.study.run.run_study`): one packing, graph and set of edge sequences per seed,
shared by every graph-method variant (a `geoslope.roles.presets` preset each, the study's
``variants:``), and the references of the study (Bishop and Spencer with their own circle
searches and per circle, the log-spiral upper bound of Chen 1975 / Michalowski 2002, the DEM
strength reduction on the same packing).

One table, per slope and variant: graph FS mean ± sd over the seeds and its CV; Bishop (own
search), Bishop's minimum over the study's circles, Spencer, log-spiral, DEM strength
reduction (mean over seeds); graph / Bishop and graph / DEM-SRM; Spearman ρ of graph and
Bishop FS over the circles where both are finite (mean over seeds); and how far the mean
minimum over random 30 % subsets of the scored circles lies above the full minimum (%, mean
over seeds; `geoslope.agreement`). Each study's title says whether it is in the calibration
or the validation part (docs/validation.md, "Accuracy suite").

Every study is written from one template, benchmarks/accuracy_template.yaml, with only its
title, scene, particle radii (H / r̄ = `H_OVER_R`) and output folder changed (`SLOPES`,
``--write-configs``).

``--quick`` doubles the particle radii (a quarter of the particles), the centre and radius
steps of the grid, and loosens the DEM strength reduction's bisection to 0.05: for trying
the machinery, not for numbers. Each (slope, seed) result is cached in ``--cache`` under a
hash of its resolved study (a rerun skips finished ones), and each packing under a hash of
its scene, source and seed, so a new variant reuses the DEM work; delete the folder after
changing the code. Stage lines and progress go to stderr, the table to stdout.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from geoslope.analysis.agreement import spearman, subsample_min_drift
from geoslope.io.tables import text_table
from geoslope.model.status import Status
from geoslope.roles.presets import METHODS
from geoslope.runtime.progress import note
from geoslope.study.config import StudyError, load_study
from geoslope.study.reduced_size import reduced_overrides
from geoslope.study.run import run_study, scene_references

ROOT = Path(__file__).resolve().parents[1]
SUITE = ROOT / "configs" / "accuracy"
CACHE = ROOT / "benchmarks" / ".cache" / "accuracy-suite"
PARTS = ("calibration", "validation")
QUICK = 2.0  # --quick: radii and grid steps multiplied by this
SUBSAMPLE = 0.3
REFERENCES = ("bishop", "spencer", "log-spiral", "dem-strength-reduction")
DEM_KEYS = ("bonds_installed", "bonds_broken", "p95_displacement_after_wall_removal_m")
TEMPLATE = ROOT / "benchmarks" / "accuracy_template.yaml"
H_OVER_R = 80.0  # slope height over mean radius; radii uniform in [2/3, 4/3] r̄
SCENE_KEYS = ("title", "scene", "source.rmin", "source.rmax", "outputs.dir")
"""The only keys in which a suite study differs from the template."""


@dataclass(frozen=True)
class SuiteSlope:
    """One slope of the suite: name, part, header notes (comment lines) and scene section
    (geoslope.study.config.SceneConfig)."""

    name: str
    part: str
    notes: tuple[str, ...]
    scene: dict

    @property
    def title(self) -> str:
        sc, m = self.scene, self.scene["material"]
        return (f"{self.part}: {self.name} (H {sc['height']:g} m, {sc['angle']:.4g}°, "
                f"c {m['cohesion'] / 1e3:g} kPa, φ {m['friction_angle']:g}°)")


def _material(gamma: float, c: float, phi: float) -> dict:
    return {"unit_weight": gamma, "cohesion": c, "friction_angle": phi, "young": 20.0e6,
            "poisson": 0.2}


def _scene(height: float, angle: float, toe: list[float], width: float, material: dict) -> dict:
    return {"height": height, "angle": angle, "toe": toe, "width": width, "base": 0.0,
            "material": material}


SLOPES = (
    SuiteSlope("paper-case", "calibration", (
        "the paper's case (docs/validation.md); scene and source as in",
        "configs/paper-case.yaml (a test checks it). Log-spiral upper bound 1.360; Bishop",
        "1.327 (centre (3.66, 9.00), r 6.01), rigorous ≈ 1.335; the paper: graph 1.55,",
        "FEM 1.47, DEM ≈ 1.39."),
        _scene(6.0, 60.0, [4.0, 3.0], 16.0, _material(18.5e3, 20.0e3, 15.0))),
    SuiteSlope("frictional-45", "calibration", (
        "a mid-range frictional-cohesive slope, c/(γH) = 0.08. Log-spiral upper bound 1.287;",
        "Bishop 1.285 (centre (5.56, 16.85), r 12.96); Spencer 1.281."),
        _scene(8, 45, [7.2, 4], 26.6, _material(19e3, 12.16e3, 25))),
    SuiteSlope("steep-cohesive-75", "validation", (
        "steep, strongly cohesive, almost frictionless, c/(γH) = 0.25. Log-spiral upper bound",
        "1.254; Bishop 1.248 (centre (3.50, 15.17), r 11.86); Spencer 1.262."),
        _scene(8, 75, [7.5, 4], 21, _material(19e3, 38e3, 5))),
    SuiteSlope("low-friction-40", "validation", (
        "moderate slope, low friction, cohesive, c/(γH) = 0.14. Log-spiral upper bound 1.278;",
        "Bishop 1.270 (centre (7.90, 15.35), r 11.62); Spencer 1.271."),
        _scene(8, 40, [5.4, 4], 26.3, _material(19e3, 21.28e3, 10))),
    SuiteSlope("griffiths-lane-1", "validation", (
        "Griffiths & Lane (1999) example 1 (2:1, c'/γH 0.05, φ' 20°): FS 1.38 from Bishop &",
        "Morgenstern's charts, FE 1.4 (docs/lem-verification.md, case 2); here on a foundation.",
        "Log-spiral upper bound 1.368; Bishop 1.369 (centre (10.13, 27.76), r 23.02);",
        "Spencer 1.366."),
        _scene(10, 26.5651, [6.7, 5], 40.9, _material(20e3, 10e3, 20))),
    SuiteSlope("steep-frictional-65", "validation", (
        "steep, frictional and cohesive, c/(γH) = 0.1. Log-spiral upper bound 1.164; Bishop",
        "1.146 (centre (4.92, 12.47), r 9.15); Spencer 1.192."),
        _scene(8, 65, [8.4, 4], 23.5, _material(19e3, 15.2e3, 30))),
    SuiteSlope("gentle-frictional-30", "validation", (
        "gentle, nearly cohesionless, high friction, c/(γH) = 0.02. Log-spiral upper bound",
        "1.609; Bishop 1.611 (centre (6.65, 25.14), r 21.24); Spencer 1.609."),
        _scene(8, 30, [8.7, 4], 33.9, _material(19e3, 3.04e3, 35))),
)


@dataclass
class Slope:
    """One study of the suite: its file, name, part and raw YAML mapping."""

    name: str
    path: Path
    part: str
    raw: dict


def load_slope(spec: str) -> Slope:
    """A suite study by name (configs/accuracy/NAME.yaml) or by path; its part from the title."""
    path = Path(spec) if spec.endswith((".yaml", ".yml")) else SUITE / f"{spec}.yaml"
    raw = yaml.safe_load(path.read_text(encoding="utf-8"))
    part = str(raw.get("title", "")).split(":", 1)[0].strip().lower()
    if part not in PARTS:
        raise SystemExit(f"{path}: the title must start with 'calibration:' or 'validation:'")
    return Slope(path.stem, path, part, raw)


def suite_study(slope: SuiteSlope, template: dict | None = None) -> dict:
    """The study of `slope`: the template with its title, scene, radii and output folder."""
    study = json.loads(json.dumps(template or yaml.safe_load(TEMPLATE.read_text("utf-8"))))
    mean = slope.scene["height"] / H_OVER_R
    study["source"].update(rmin=round(2 * mean / 3, 4), rmax=round(4 * mean / 3, 4))
    study["outputs"]["dir"] = f"results/accuracy/{slope.name}"
    return {"title": slope.title, "seed": study.pop("seed"), "scene": slope.scene, **study}


def write_configs() -> list[Path]:
    """Write configs/accuracy/NAME.yaml of every slope of `SLOPES` from the template."""
    out = []
    for slope in SLOPES:
        head = [f"Accuracy suite, {slope.part} part ({slope.part.upper()}):", *slope.notes,
                "Written by python benchmarks/accuracy_suite.py --write-configs from",
                "benchmarks/accuracy_template.yaml: edit those, not this file.",
                f"Alone:  geoslope run configs/accuracy/{slope.name}.yaml"]
        body = yaml.safe_dump(suite_study(slope), sort_keys=False, allow_unicode=True,
                              default_flow_style=None, width=100)
        path = SUITE / f"{slope.name}.yaml"
        path.write_text("".join(f"# {line}\n" for line in head) + body, encoding="utf-8")
        out.append(path)
    return out


def study_overrides(slope: Slope, seed: int, variants: list[str], quick: bool,
                    extra: list[str] = ()) -> list[str]:
    """The suite's ``--set`` items for one (slope, seed): seed, variants, no DEM surface rerun,
    then `extra` (the command's ``--set``)."""
    out = [f"seed={seed}",
           "variants=" + json.dumps([{"name": v, "method": v} for v in variants])]
    for k, ref in enumerate(slope.raw.get("references", [])):
        if ref.get("plugin") == "dem-strength-reduction":
            out.append(f"references.{k}.surface_steps=0")  # the suite needs FS only
    return out + (reduced_overrides(slope.raw, QUICK) if quick else []) + list(extra)


def digest(obj) -> str:
    """Short hash of a JSON-able object."""
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()[:16]


def run_one(slope: Slope, seed: int, variants: list[str], quick: bool, cache: Path,
            cached_only: bool = False, extra: list[str] = ()) -> dict | None:
    """Run (or read from `cache`) one slope at one DEM seed; returns its record.

    Record: ``slope, seed, part, key, error`` (None, or why there is no graph result, e.g. the
    DEM slope did not stand), ``fs_min`` per variant, ``refs`` (FS per reference), ``counts``,
    ``dem`` (bonds installed / broken and p95 displacement after wall removal, and any
    calibration entries of the packing's provenance), ``seconds``; and arrays ``fs`` /
    ``status`` per variant and ``bishop`` (per circle). None if `cached_only` and not cached.
    """
    overrides = study_overrides(slope, seed, variants, quick, extra)
    study = load_study(slope.path, overrides)
    cfg = study.config.model_dump(mode="json", exclude={"outputs"})
    key = digest(cfg)
    folder = cache / slope.name
    record_path = folder / f"seed{seed}-{key}.json"
    if record_path.exists():
        record = json.loads(record_path.read_text())
        with np.load(record_path.with_suffix(".npz")) as arrays:
            record["arrays"] = dict(arrays)
        note(f"{slope.name} seed {seed}: cached ({record_path.name})")
        return record
    if cached_only:
        return None
    folder.mkdir(parents=True, exist_ok=True)
    checkpoint = folder / f"state-{digest([cfg['scene'], cfg['source'], seed])}.h5"
    if checkpoint.exists():  # the packing of an earlier run: no DEM work
        study = load_study(slope.path, overrides + [
            "source=" + json.dumps({"plugin": "state-file", "path": str(checkpoint)})])
        note(f"{slope.name} seed {seed}: packing from {checkpoint.name}")
    record: dict = {"slope": slope.name, "seed": seed, "part": slope.part, "key": key,
                    "error": None, "fs_min": {}, "refs": {}, "counts": {}}
    arrays: dict[str, np.ndarray] = {}
    t0 = time.perf_counter()
    try:
        res = run_study(study, checkpoint=None if checkpoint.exists() else checkpoint)
    except ValueError as exc:  # the DEM slope does not stand, or no surface to score
        record["error"] = str(exc).splitlines()[0]
        note(f"{slope.name} seed {seed}: no result: {record['error']}")
        for name, out in scene_references(study).items():  # they still have an answer
            record["refs"][name] = out.fs_min
            if name == "bishop":
                arrays["bishop"] = out.fs
    else:
        for v in res.variants:
            record["fs_min"][v.name] = v.fs_min
            arrays[f"{v.name}.fs"], arrays[f"{v.name}.status"] = v.fs, v.status
        for name, ref in res.references.items():
            record["refs"][name] = ref.fs_min
        if "bishop" in res.references:
            arrays["bishop"] = res.references["bishop"].fs
        record["counts"] = res.counts
        prov = res.state.provenance
        record["dem"] = {k: prov[k] for k in DEM_KEYS if k in prov} | {
            k: v for k, v in prov.items() if k.startswith("calibrat")}
    record["seconds"] = time.perf_counter() - t0
    np.savez(folder / f"seed{seed}-{key}.partial.npz", **arrays)
    (folder / f"seed{seed}-{key}.partial.npz").replace(record_path.with_suffix(".npz"))
    tmp = record_path.with_suffix(".partial")
    tmp.write_text(json.dumps(record, indent=1, default=float))
    tmp.replace(record_path)  # the record last: it marks the pair finished
    record["arrays"] = arrays
    return record


def scored(fs: np.ndarray, status: np.ndarray) -> np.ndarray:
    """Per-surface FS for `subsample_min_drift`: NaN invalid, +inf > F_max."""
    return np.where(status == Status.NOT_SLID, np.inf,
                    np.where(status == Status.INVALID, np.nan, fs))


def _mean(values) -> float:
    x = np.array([v for v in values if v is not None], float)
    x = x[np.isfinite(x)]
    return float(x.mean()) if len(x) else float("nan")


def summarise(slope: Slope, records: list[dict], variants: list[str]) -> list[dict]:
    """One row per variant of `slope` from its per-seed records (module docstring)."""
    ok = [r for r in records if r["error"] is None]
    refs = {name: _mean(r["refs"].get(name) for r in records) for name in REFERENCES}
    bishop_grid = _mean(np.nanmin(r["arrays"]["bishop"]) if "bishop" in r["arrays"] and
                        np.isfinite(r["arrays"]["bishop"]).any() else None for r in records)
    srm = np.array([r["refs"].get("dem-strength-reduction", np.nan) for r in ok], float)
    no_sequence = [r["seed"] for r in ok if r["counts"].get("valid_sequences", 1) == 0]
    dem = "; ".join(
        f"seed {r['seed']}: {r['counts'].get('particles', '?')} particles, bonds broken "
        f"{r['dem'].get('bonds_broken', '?')} / {r['dem'].get('bonds_installed', '?')}, p95 "
        f"displacement {r['dem'].get('p95_displacement_after_wall_removal_m', np.nan):.3f} m"
        for r in ok if "dem" in r)
    calibrations = [r["dem"]["calibration"] for r in ok if "calibration" in r.get("dem", {})]
    calibration = "—"
    if calibrations:  # one calibration per slope: every seed's packing has the same
        cal = calibrations[0]
        calibration = (f"{cal['c'] / 1e3:.1f} kPa, {cal['phi']:.1f}°, {cal['E'] / 1e6:.1f} MPa"
                       + ("" if cal.get("met", True) else " (missed)"))
    rows = []
    for v in variants:
        fs = np.array([r["fs_min"].get(v, np.nan) for r in ok], float)
        rho, drift = [], []
        for r in ok:
            a = r["arrays"]
            if f"{v}.fs" not in a:
                continue
            if "bishop" in a:
                rho.append(spearman(a[f"{v}.fs"], a["bishop"]))
            drift.append(subsample_min_drift(scored(a[f"{v}.fs"], a[f"{v}.status"]),
                                             SUBSAMPLE, seed=r["seed"]))
        good = fs[np.isfinite(fs)]
        mean = float(good.mean()) if len(good) else float("nan")
        sd = float(good.std(ddof=1)) if len(good) > 1 else float("nan")
        rows.append({
            "part": slope.part, "slope": slope.name, "variant": v,
            "seeds": len(records), "seeds_ok": len(good),
            "no_slide": len(fs) - len(good) - len(no_sequence), "failed": len(records) - len(ok),
            "errors": "; ".join(f"seed {r['seed']}: {r['error']}" for r in records
                                if r["error"]),
            "no_sequence_seeds": " ".join(map(str, no_sequence)), "dem": dem,
            "calibration": calibration,
            "graph_mean": mean, "graph_sd": sd, "graph_cv": sd / mean,
            "graph_per_seed": ";".join(f"{x:.4f}" for x in fs),
            "bishop": refs["bishop"], "bishop_grid": bishop_grid, "spencer": refs["spencer"],
            "log_spiral": refs["log-spiral"], "dem_srm": _mean(srm),
            "dem_srm_sd": float(np.nanstd(srm, ddof=1)) if np.isfinite(srm).sum() > 1
            else float("nan"),
            "graph_bishop": mean / refs["bishop"], "graph_dem_srm": mean / _mean(srm),
            "spearman": _mean(rho), "drift30_pct": 100 * _mean(drift),
        })
    return rows


def _num(fmt: str, value: float) -> str:
    return fmt.format(value) if np.isfinite(value) else "—"


def _graph(row: dict) -> str:
    parts = []
    if row["seeds_ok"]:
        parts.append(f"{row['graph_mean']:.3f}" + (f" ± {row['graph_sd']:.3f}"
                                                     if np.isfinite(row["graph_sd"]) else ""))
    if row["no_slide"]:
        parts.append(f"> F_max: {row['no_slide']} seed(s)")
    if row["no_sequence_seeds"]:
        parts.append(f"no valid sequence: seed {row['no_sequence_seeds']}")
    if row["failed"]:
        parts.append(f"no result: {row['failed']} seed(s)")
    return "; ".join(parts) or "—"


COLUMNS = [  # header, cell of a row
    ("part", lambda r: r["part"]), ("slope", lambda r: r["slope"]),
    ("variant", lambda r: r["variant"]), ("calibrated c, φ, E", lambda r: r["calibration"]),
    ("graph FS (mean ± sd)", _graph),
    ("CV %", lambda r: _num("{:.1f}", 100 * r["graph_cv"])),
    ("Bishop", lambda r: _num("{:.3f}", r["bishop"])),
    ("Bishop, grid", lambda r: _num("{:.3f}", r["bishop_grid"])),
    ("Spencer", lambda r: _num("{:.3f}", r["spencer"])),
    ("log-spiral", lambda r: _num("{:.3f}", r["log_spiral"])),
    ("DEM-SRM", lambda r: _num("{:.3f}", r["dem_srm"])),
    ("graph / Bishop", lambda r: _num("{:.3f}", r["graph_bishop"])),
    ("graph / DEM-SRM", lambda r: _num("{:.3f}", r["graph_dem_srm"])),
    ("ρ Bishop", lambda r: _num("{:.2f}", r["spearman"])),
    ("30 % drift %", lambda r: _num("{:+.1f}", r["drift30_pct"])),
]


def part_summary(rows: list[dict], variants: list[str]) -> list[dict]:
    """Per part and variant, over its slopes with a graph FS: the acceptance measures."""
    out = []
    for part in PARTS:
        for v in variants:
            sel = [r for r in rows if r["part"] == part and r["variant"] == v]
            if not sel:
                continue
            ratio = np.array([r["graph_bishop"] for r in sel], float)
            has = np.isfinite(ratio)
            dev = np.abs(ratio[has] - 1)
            out.append({
                "part": part, "variant": v, "slopes": f"{has.sum()} / {len(sel)}",
                "within 5 % of Bishop": str(int((dev <= 0.05).sum())),
                "mean graph / Bishop": _num("{:.3f}", _mean(ratio)),
                "worst abs(graph / Bishop − 1) %": _num("{:.1f}", 100 * dev.max())
                if len(dev) else "—",
                "max CV %": _num("{:.1f}", 100 * _max(r["graph_cv"] for r in sel)),
                "mean ρ Bishop": _num("{:.2f}", _mean(r["spearman"] for r in sel)),
                "max 30 % drift %": _num("{:+.1f}", _max(r["drift30_pct"] for r in sel)),
            })
    return out


def _max(values) -> float:
    x = np.array(list(values), float)
    return float(np.nanmax(x)) if np.isfinite(x).any() else float("nan")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--slopes", nargs="+", help="names in configs/accuracy/ or study paths "
                    "(default: every study there)")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--variants", nargs="+", default=list(METHODS), choices=list(METHODS),
                    help="graph-method presets (geoslope.roles.presets)")
    ap.add_argument("--quick", action="store_true", help="reduced sizes (module docstring)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="study override for every slope, as geoslope run --set (repeatable)")
    ap.add_argument("--csv", type=Path, help="also write the rows to this CSV file")
    ap.add_argument("--markdown", action="store_true", help="print a markdown table")
    ap.add_argument("--cache", type=Path, default=CACHE, help=f"result cache (default {CACHE})")
    ap.add_argument("--cached-only", action="store_true",
                    help="run nothing: the table of the (slope, seed) pairs in the cache")
    ap.add_argument("--write-configs", action="store_true",
                    help="write configs/accuracy/*.yaml from the template and stop")
    args = ap.parse_args(argv)
    if args.write_configs:
        for path in write_configs():
            print(path.relative_to(ROOT))
        return 0
    specs = args.slopes or sorted(p.stem for p in SUITE.glob("*.yaml"))
    slopes = sorted((load_slope(s) for s in specs), key=lambda s: PARTS.index(s.part))
    for part in PARTS:
        names = [s.name for s in slopes if s.part == part]
        print(f"{part} part: {', '.join(names) or '(none)'}")
    rows, t0 = [], time.perf_counter()
    n, k = len(slopes) * len(args.seeds), 0
    for slope in slopes:
        records = []
        for seed in args.seeds:
            k += 1
            note(f"[{k}/{n}] {slope.name} ({slope.part}) seed {seed}")
            if records and str(records[0]["error"]).startswith("calibration:"):
                # the calibration's specimen has its own seed: every DEM seed fails alike
                records.append(records[0] | {"seed": seed})
                note(f"{slope.name} seed {seed}: skipped, {records[0]['error'][:60]}...")
                continue
            try:
                record = run_one(slope, seed, args.variants, args.quick, args.cache,
                                 args.cached_only, args.set)
            except StudyError as exc:
                print(exc, file=sys.stderr)
                return 2
            if record is not None:
                records.append(record)
        if not records:
            note(f"{slope.name}: not in the cache, left out")
            continue
        rows += summarise(slope, records, args.variants)
    if not rows:
        print("no (slope, seed) result to show")
        return 1
    print()
    cells = [[h for h, _ in COLUMNS]] + [[cell(r) for _, cell in COLUMNS] for r in rows]
    print(text_table(cells, args.markdown))
    summary = part_summary(rows, args.variants)
    print("\nBy part (graph / Bishop: Bishop's own search):")
    print(text_table([list(summary[0])] + [list(r.values()) for r in summary], args.markdown))
    print("\nDEM packings (p95 displacement after wall removal), and why a seed has no result:")
    for r in rows:
        if r["variant"] == args.variants[0]:
            print(f"- {r['slope']}: " + "; ".join(x for x in (r["dem"], r["errors"]) if x))
    print(f"\n{len(slopes)} slopes × {len(args.seeds)} seeds"
          + (" (--quick sizes)" if args.quick else "")
          + "".join(f", --set {item}" for item in args.set)
          + f", {time.perf_counter() - t0:.0f} s (cached pairs cost nothing)")
    if args.csv:
        args.csv.parent.mkdir(parents=True, exist_ok=True)
        with args.csv.open("w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
