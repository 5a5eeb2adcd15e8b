"""The DEM references on slopes whose FS is known without a slice method (issue 29, item 3;
docs/validation.md, "Known cases").

    python benchmarks/known_cases.py [--cases NAME ...] [--sizes 20 30] [--seeds 1 2 3]
        [--variant LABEL[:key=value,...] ...] [--workers N] [--markdown PATH]
        [--json PATH [--render]] [--known-from PATH]

E.g. ``--variant macro-energy:reduce=macro,criterion=energy``; ``--known-from`` an earlier
``--json`` saves re-measuring the known FS (the cohesionless biaxial tests).

Each study of configs/known/ is built at each particle size H / r̄ (its radii scaled from
the study's own H / r̄ 20 and, where the bonds are given, NBS = SBS with them: in 2D a disk
packing scaled by λ with bonds ∝ λ has the same c, φ, E, docs/calibration.md "Graded
packings") and each seed; on each packing run the DEM strength reduction once per
`--variant` (LABEL, then `dem-strength-reduction` parameters over the study's own, e.g. its
``transit_times``; default `DEFAULT_VARIANTS`: ``macro`` and ``micro``) and the DEM gravity
increase once (the study's parameters). A macro variant
of a case whose given micro parameters are a calibration's (vertical-cut-90) runs that
calibration's strength map (`calibration_map`); of an unbonded case, the packing's friction
map (docs/calibration.md, "Friction map"). On a c = 0 case the tilt test too (gravity
rotated until the slope slides: F = tan(β + δ) / tan β, the slope's own φ). A slope of
c = 0 has an FS that does not depend on gravity (FS = tan φ / tan β): the gravity increase
runs only its trial at ``max_factor`` there.

The known FS of each case (`KNOWN`):
- ``cohesionless-25``: tan φ_m / tan β, φ_m the mean secant peak friction angle (c = 0)
  at full friction of the friction maps' specimens (`cohesionless_phi`: the macro
  variant's ``map_seeds`` at each size, σ3 = 0.1–1.5 × γH/2), pooled over the sizes (in 2D
  the specimen does not depend on the radii), beside the tilt test's tan(β + δ) / tan β
  (the slope tilted until it slides: its own φ);
- ``vertical-cut-90``: the log-spiral upper bound (Chen 1975; `geoslope_lem.logspiral`)
  for the c, φ its calibration reached (no φ = 0 calibration: docs/validation.md);
- ``griffiths-lane-1``: 1.40, the finite-element strength reduction of Griffiths & Lane
  (1999), example 1 (charts: 1.38; log-spiral 1.368);
- ``cohesive-cut-90`` (φ = 0: bonded disks made frictionless once bonded): Ns c / (γH),
  Ns = 3.83 (the log-spiral bound for φ = 0, the circle's; Taylor), c measured by biaxial
  tests of the same material at 0.05–1.5 × γH/2, three specimen seeds
  (`cohesive_strength`). Its strength reduction is ``--variant micro:reduce=micro`` (bonds
  / F: with μp = μ_r = 0 the only strength, c / F); for φ = 0 the gravity increase would
  give the same F (measured, it does not: docs/validation.md, "A purely cohesive cut").

One markdown table (stdout, and `--markdown`): per case, size, variant: FS per seed, mean,
error against the known FS, seed CV ± its standard error (CV / √(2 (n − 1)) for n seeds),
the size-to-size difference (size against the first
size's mean); then the gravity increase and the tilt test alike. A second: per case, size
and variant, the F of each failure criterion on the same trials (`criteria_table`).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import replace
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
KNOWN_DIR = ROOT / "configs" / "known"
CASES = ("cohesionless-25", "vertical-cut-90", "griffiths-lane-1", "cohesive-cut-90")
BASE_SIZE = 20.0
"""H / r̄ of the studies in configs/known/ as written."""
GRIFFITHS_LANE_FE = 1.40
"""Griffiths & Lane (1999), Géotechnique 49(3), example 1: FE strength reduction FS."""
PHI_SEEDS = (1, 2, 3)
COHESIVE_CONFINEMENT = (0.05, 0.25, 0.5, 1.0, 1.5)
"""σ3 of the biaxial tests of a φ = 0 case's material, × γH/2 of its scene (its own range)."""
COHESIVE_TOLERANCE = 5e-4
"""Unbalanced-force ratio of those tests' consolidation: loose specimens at a few kPa did
not come to 1e-4 (docs/validation.md, "Macro strength reduction on the known cases")."""
DEFAULT_VARIANTS = ("macro:reduce=macro", "micro:reduce=micro")
"""The strength reductions run by default: of the macro strength, and of the micro one."""
CALIBRATED_FROM = {"vertical-cut-90": "configs/paper-case.yaml"}
"""The study whose calibration a known case's given micro parameters are (scaled); a case
with ``calibrate: true`` (griffiths-lane-1) is calibrated at each size instead."""
CALIBRATION_KEYS = {"vertical-cut-90": "9baae09caf0c"}
"""The calibration cache key (prefix) of the calibration a case's given micro parameters
are: configs/known/vertical-cut-90.yaml holds the paper case's calibration at 8f9941d
(kn 9.99e7 N/m, μp 0.2029, S 11.8 kN), not the one shipped since (780afb3b…)."""
CALIBRATION_MAP_FACTORS = (1.0, 1.25, 1.5, 1.75)
"""The factors of the strength map of those calibrations (the paper case's is cached at
these: docs/calibration.md, "Strength map")."""


def load(case: str, size: float, seed: int, sets: list[str] = ()):
    """The study of `case` at H / r̄ = `size`, seed `seed`, with `sets` (--set items)."""
    from geoslope.study.config import load_study

    path = KNOWN_DIR / f"{case}.yaml"
    src = yaml.safe_load(path.read_text())["source"]
    lam = BASE_SIZE / size
    items = [f"seed={seed}", f"source.rmin={src['rmin'] * lam:.6g}",
             f"source.rmax={src['rmax'] * lam:.6g}"]
    if src.get("bond_rule") == "given":
        items += [f"source.nbs={src['nbs'] * lam:.6g}", f"source.sbs={src['sbs'] * lam:.6g}"]
    return load_study(path, [*items, *sets])


def cohesionless_phi(case: str, sizes: list[float], keys: dict) -> dict:
    """{size: {s: [φ(s) deg per specimen seed]}}: the friction maps of the case's unbonded
    packing (seed 1) at each H / r̄ of `sizes`, with the `dem-strength-reduction`
    parameters `keys` of the macro variant (their ``map_seeds``, ``map_confinement``,
    ``friction_scales``); built here once per size and cached, so that the strength
    reductions run the maps of the very specimens the known FS comes from."""
    from geoslope_dem.lab.friction_map import packing_run, specimen_angles
    from geoslope_dem.params import ReductionParams

    out = {}
    for size in sizes:
        study = load(case, size, 1)
        params = ReductionParams(**{**study_params(study)["dem-strength-reduction"], **keys,
                                    "reduce": "macro"})
        scene, state = study.scene, study.source.load(study.scene, 1)
        level = 0.5 * scene.material.unit_weight * scene.height
        run = packing_run(state, params.reduction("strength", state, scene).physics)
        out[size] = specimen_angles(run, tuple(m * level for m in params.map_confinement),
                                    tuple(params.friction_scales), tuple(params.map_seeds))
    return out


def cohesive_strength(case: str) -> dict:
    """c (Pa) of a φ = 0 case's material: biaxial specimens of its micro parameters (radii,
    kn, bonds at the study's size) consolidated with the run's μp (as the slope settles),
    bonded, sheared with its layer's μp and μ_r (0), at `COHESIVE_CONFINEMENT` × γH/2, on
    `PHI_SEEDS`. ``cohesion``: the mean peak (σ1 − σ3) / 2 over every test (the φ = 0 fit);
    ``seeds``: per seed (that mean, the free fit's c Pa, φ deg and its standard error, disks)."""
    from geoslope_dem.lab.biaxial import biaxial, specimens

    study = load(case, BASE_SIZE, 1)
    scene, run = study.scene, study.source.params.run(study.scene)
    if len(run.layers) != 1 or run.layers[0].friction is None:
        raise ValueError(f"configs/known/{case}.yaml: a φ = 0 case needs source.layers with "
                         "its one layer's friction (and rolling_friction) once bonded")
    own = run.layers[0]
    rolling = run.physics.rolling_friction if own.rolling_friction is None \
        else own.rolling_friction
    shear = replace(run, physics=replace(run.physics, friction=own.friction,
                                         rolling_friction=rolling))
    level = 0.5 * scene.material.unit_weight * scene.height
    ps = [q * level for q in COHESIVE_CONFINEMENT]
    width = 30 * run.rmax
    half, seeds = [], []
    for seed in PHI_SEEDS:
        spec = specimens(run, ps, width, 2 * width, seed, tol=COHESIVE_TOLERANCE)
        res = biaxial(shear, run.nbs, run.sbs, ps, width, 2 * width, seed, consolidated=spec,
                      tol=COHESIVE_TOLERANCE)
        q = [0.5 * (s1 - s3) for s3, s1 in (t.peak for t in res.tests)]
        half += q
        seeds.append((float(np.mean(q)), res.peak.cohesion, res.peak.friction_angle,
                      res.peak.friction_se, res.n_particles))
    return {"cohesion": float(np.mean(half)), "seeds": seeds}


def known_fs(case: str, sizes: list[float], keys: dict) -> tuple[float, str]:
    """(known FS, where it comes from) of `case`; `sizes`, `keys`: `cohesionless_phi`'s."""
    study = load(case, BASE_SIZE, 1)
    scene = study.scene
    m = scene.material
    if case == "cohesionless-25":
        phi = {size: angles[1.0] for size, angles in cohesionless_phi(case, sizes, keys).items()}
        # distinct specimens: radii × 1/2 give the very same specimen (scale-free 2D packing)
        pooled = [a for size in sizes if phi[size] not in
                  [phi[other] for other in sizes[:sizes.index(size)]] for a in phi[size]]
        mean = float(np.mean(pooled))
        fs = np.tan(np.radians(mean)) / np.tan(np.radians(scene_angle(study)))
        each = "; ".join(f"H / r̄ {size:g}: {np.mean(phi[size]):.2f}° ± {sem(phi[size]):.2f}° "
                         f"({', '.join(f'{a:.2f}' for a in phi[size])})" for size in sizes)
        return fs, (f"tan φ_m / tan β, φ_m = {mean:.2f}° ± {sem(pooled):.2f}° (standard "
                    f"error), the mean φ(1) of the friction maps' {len(pooled)} distinct specimens "
                    f"(secant, c = 0; {each})")
    if case == "vertical-cut-90":
        from geoslope_lem.logspiral import log_spiral_fs

        c, phi = reached(study)
        beta, h, gamma = scene_angle(study), scene.height, m.unit_weight
        fs = log_spiral_fs(h, beta, c, phi, gamma)
        target = log_spiral_fs(h, beta, m.cohesion, m.friction_angle, gamma)
        return fs, (f"log-spiral upper bound (Chen 1975) for the calibration's c {c / 1e3:.2f} "
                    f"kPa, φ {phi:.2f}° (for the targets c {m.cohesion / 1e3:g} kPa, φ "
                    f"{m.friction_angle:g}°: {target:.3f})")
    if case == "cohesive-cut-90":
        from geoslope_lem.logspiral import log_spiral_fs

        got = cohesive_strength(case)
        c, h, gamma = got["cohesion"], scene.height, m.unit_weight
        fs = log_spiral_fs(h, scene_angle(study), c, 0.0, gamma)
        fits = "; ".join(f"seed {s}: c {c_ / 1e3:.2f} kPa, free fit c {cf / 1e3:.2f} kPa φ "
                         f"{p:.2f} ± {se:.2f}° ({n} disks)" for s, (c_, cf, p, se, n)
                         in zip(PHI_SEEDS, got["seeds"], strict=True))
        return fs, (f"Ns c / (γH), Ns = {fs * gamma * h / c:.3f} (φ = 0: the log-spiral bound "
                    f"is the circle's; Taylor 3.83), c = {c / 1e3:.2f} kPa the mean (σ1 − σ3) "
                    f"/ 2 at peak of biaxial tests at σ3 = "
                    f"{', '.join(f'{q:g}' for q in COHESIVE_CONFINEMENT)} × γH/2 ({fits})")
    if case == "griffiths-lane-1":
        return GRIFFITHS_LANE_FE, "Griffiths & Lane (1999) ex. 1, FE strength reduction"
    raise ValueError(f"--cases: unknown case {case!r}; expected one of {', '.join(CASES)}")


def sem(values: list[float]) -> float:
    """Standard error of the mean of `values` (NaN below two)."""
    v = np.asarray(values, float)
    return float(v.std(ddof=1) / np.sqrt(len(v))) if len(v) > 1 else float("nan")


def scene_angle(study) -> float:
    return float(study.config.scene.angle)


def calibration_of(case: str):
    """The calibration the micro parameters of `case` come from: the one of key
    `CALIBRATION_KEYS[case]` in the calibration cache (the paper case's as calibrated before
    its calibration was shipped), else the suite study `CALIBRATED_FROM[case]`'s (shipped or
    cached; else it runs, ~5 min on one core)."""
    from geoslope_dem.calibrated_slope import material_calibration
    from geoslope_dem.lab.calibration import Calibration, default_cache_dir

    from geoslope.study.config import load_study

    found = sorted(default_cache_dir().glob(f"{CALIBRATION_KEYS.get(case, '-')}*.json"))
    if found:
        return Calibration.from_json(json.loads(found[0].read_text()))
    study = load_study(ROOT / CALIBRATED_FROM[case])
    p = study.source.params
    return material_calibration(study.scene, p.run(study.scene), p.calibration)


def calibration_map(case: str, factors: list[float]):
    """The strength map (`geoslope_dem.lab.strength_map`) of the calibration `case`'s given
    micro parameters are (`calibration_of`), at `factors`: cached beside it, else each
    point is a calibration (~5 min on one core)."""
    from geoslope_dem.calibrated_slope import lab_settings
    from geoslope_dem.lab.calibration_table import table_start
    from geoslope_dem.lab.strength_map import strength_map

    from geoslope.study.config import load_study

    study = load_study(ROOT / CALIBRATED_FROM[case])
    p = study.source.params
    run = p.run(study.scene)
    lab = lab_settings(study.scene, run, p.calibration)
    start = table_start(run, calibration_of(case).targets, lab, frozenset())
    return strength_map(start.run, lab, calibration_of(case), tuple(factors))


def reached(study) -> tuple[float, float]:
    """(c Pa, φ deg) the calibration of the study's micro parameters reached; ValueError if
    the study's kn, μp or NBS / λ are not that calibration's (to 6 digits)."""
    cal = calibration_of(study.path.stem)
    src = study.source.params
    suite = yaml.safe_load((ROOT / CALIBRATED_FROM[study.path.stem]).read_text())["source"]
    lam = src.rmin / suite["rmin"]
    for name, mine, theirs in (("kn", src.kn, cal.kn), ("friction", src.friction, cal.friction),
                               ("nbs", src.nbs / lam, cal.bond)):
        if abs(mine / theirs - 1.0) > 1e-5:
            raise ValueError(f"configs/known/{study.path.name}: source.{name} {mine:.6g} is not "
                             f"the calibration's {theirs:.6g} (× λ = {lam:.6g} for bonds)")
    return cal.cohesion, cal.friction_angle


def one(case: str, size: float, seed: int, variants: list[tuple[str, dict]]) -> dict:
    """Build `case` at `size`, `seed`; run every variant's strength reduction and the gravity
    increase. Returns {"n": disks, "strength": {label: FS}, "gravity": FS, "seconds": ...,
    "bond_use": `bond_use`}."""
    from geoslope_dem.params import ReductionParams
    from geoslope_dem.reference.criteria import CRITERIA, bracket
    from geoslope_dem.reference.reduction import reduction_factor
    from geoslope_dem.reference.run import run_reference

    study = load(case, size, seed)
    scene = study.scene
    own = study_params(study)
    t0 = time.perf_counter()
    state = study.source.load(scene, seed)
    out = {"case": case, "size": size, "seed": seed, "n": state.n_particles,
           "build": time.perf_counter() - t0, "strength": {}, "seconds": {},
           "bond_use": bond_use(state)}
    if state.provenance.get("collapsed"):
        out["collapsed"] = str(state.provenance["collapsed"])
        return out
    for label, keys in variants:
        t = time.perf_counter()
        try:
            smap = (calibration_map(case, keys.get("map_factors", CALIBRATION_MAP_FACTORS))
                    if keys.get("reduce") == "macro" and case in CALIBRATED_FROM else None)
            res = run_reference("dem-strength-reduction", "strength",
                                ReductionParams(**{**own["dem-strength-reduction"], **keys}),
                                scene, state, 0, smap)
        except ValueError as err:  # a variant this packing cannot run: said in the table
            out.setdefault("errors", {})[label] = str(err)
            out["strength"][label] = float("nan")
            continue
        out["strength"][label] = res.fs_min
        out["seconds"][label] = time.perf_counter() - t
        out.setdefault("criteria", {})[label] = criteria_brackets(res.arrays)
        out.setdefault("trial_records", {})[label] = [
            [float(f), int(n)] for f, n in zip(res.arrays["factor"],
                                               np.bincount(res.arrays["series_trial"]),
                                               strict=True)]
    if scene.material.cohesion == 0.0:  # the slope's own φ: tilt it until it slides
        t = time.perf_counter()
        params = ReductionParams(**own["dem-strength-reduction"])
        red = params.reduction("tilt", state, scene)
        fs, trials = reduction_factor(state, red, params.start, params.step,
                                      params.max_factor, params.precision)
        out["tilt"] = fs
        out["tilt_criteria"] = {c: list(bracket([q.factor for q in trials],
                                                [q.verdict[c] for q in trials]))
                                for c in CRITERIA}
        out["seconds"]["tilt"] = time.perf_counter() - t
    t = time.perf_counter()
    params = ReductionParams(**own["dem-gravity-increase"])
    if scene.material.cohesion == 0.0:  # FS independent of γ: one trial at max_factor
        params = params.model_copy(update={"start": params.max_factor,
                                           "step": params.max_factor})
    res = run_reference("dem-gravity-increase", "gravity", params, scene, state, 0)
    out["gravity"] = res.fs_min
    out["gravity_trials"] = [[float(f), bool(d)] for f, d in
                             zip(res.arrays["factor"], res.arrays["slid"], strict=True)]
    out["gravity_note"] = res.notes
    out["seconds"]["gravity"] = time.perf_counter() - t
    return out


def bond_use(state) -> list[float]:
    """[largest bond tension / NBS, largest |shear| / SBS] of the settled packing's bonds
    (0, 0 without bonds): a bonded cut's F follows its most loaded bond (docs/validation.md,
    "A purely cohesive cut")."""
    b = state.bonded
    if not b.any():
        return [0.0, 0.0]
    return [float(np.max(-state.fn[b] / state.nbs[b])), float(np.max(np.abs(state.fs[b])
                                                                       / state.sbs[b]))]


def study_params(study) -> dict[str, dict]:
    """{"dem-strength-reduction": {...}, "dem-gravity-increase": {...}}: the parameters the
    study's own reference entries give (its `transit_times`, ...), which a variant's keys
    override; the tilt test takes the strength reduction's."""
    given = {r["plugin"]: {k: v for k, v in r.items() if k != "plugin"}
             for r in study.config.references}
    return {name: given.get(name, {}) for name in ("dem-strength-reduction",
                                                   "dem-gravity-increase")}


def criteria_brackets(arrays: dict) -> dict[str, list[float]]:
    """{criterion: [stood, slid]} of a strength reduction's trials (its result arrays)."""
    from geoslope_dem.reference.criteria import CRITERIA, bracket

    return {c: list(bracket(arrays["factor"], arrays[f"slid_{c.replace('-', '_')}"]))
            for c in CRITERIA}


def parse_variant(text: str) -> tuple[str, dict]:
    """``LABEL[:key=value,...]`` -> (label, dem-strength-reduction parameters)."""
    label, _, rest = text.partition(":")
    keys = {}
    for item in filter(None, rest.split(",")):
        k, sep, v = item.partition("=")
        if not sep:
            raise ValueError(f"--variant {text!r}: expected key=value items, got {item!r}")
        keys[k] = yaml.safe_load(v)
    return label, keys


def stats(values: list[float]) -> tuple[float, float]:
    """(mean, CV) of the finite values (NaN if none; CV NaN below two)."""
    v = np.array([x for x in values if np.isfinite(x)])
    if not len(v):
        return np.nan, np.nan
    return float(v.mean()), float(v.std(ddof=1) / v.mean()) if len(v) > 1 else np.nan


def cv_cell(cv: float, values: list[float]) -> str:
    """'CV ± its standard error %' of the finite `values` (≈ CV / √(2 (n − 1)))."""
    n = int(np.isfinite(values).sum())
    return (f"{100 * cv:.1f} ± {100 * cv / np.sqrt(2 * (n - 1)):.1f} %" if n > 1
            else "nan %")


def _cell(row: dict, fs: float, method: str) -> str:
    """One seed's FS, or why there is none: collapsed, or stood at every F tried (gravity;
    a strength reduction whose every criterion says stood up to its largest F)."""
    if "collapsed" in row:
        return "collapsed"
    trials = row.get("gravity_trials", [])
    if method == "gravity" and not np.isfinite(fs) and trials and not any(s for _, s in trials):
        return f"> {max(f for f, _ in trials):g} (stands)"
    brackets = row.get("criteria", {}).get(method, {})
    if not np.isfinite(fs) and brackets and all(np.isnan(b[1]) for b in brackets.values()):
        return f"> {max(b[0] for b in brackets.values()):g} (stands)"
    return f"{fs:.3f}"


def table(rows: list[dict], known: dict, variants: list[str], sizes: list[float]) -> str:
    """The markdown table of the module docstring."""
    lines = ["| case | H / r̄ | disks | method | FS per seed | mean | known | error | seed CV | "
             "vs H / r̄ " + f"{sizes[0]:g} |", "|---|---|---|---|---|---|---|---|---|---|"]
    names = {"gravity": "gravity increase", "tilt": "tilt test tan(β + δ) / tan β"}
    for case in known:
        tilted = any("tilt" in r for r in rows if r["case"] == case)
        for method in [*variants, "gravity", *(["tilt"] if tilted else [])]:
            first = None
            for size in sizes:
                sel = [r for r in rows if r["case"] == case and r["size"] == size]
                if not sel:
                    continue
                fs = [r.get(method, np.nan) if method in names
                      else r["strength"].get(method, np.nan) for r in sel]
                mean, cv = stats(fs)
                first = mean if first is None else first
                name = names.get(method, f"SRM {method}")
                cells = ", ".join(_cell(r, f, method) for r, f in zip(sel, fs, strict=True))
                k = known[case][0]
                lines.append(
                    f"| {case} | {size:g} | {int(np.mean([r['n'] for r in sel]))} | {name} | "
                    f"{cells} | {mean:.3f} | {k:.3f} | {100 * (mean / k - 1):+.1f} % | "
                    f"{cv_cell(cv, fs)} | {100 * (mean / first - 1):+.1f} % |")
    lines += ["", criteria_table(rows, known, variants, sizes)]
    notes = [f"- {case}: known FS {v[0]:.3f} = {v[1]}" for case, v in known.items()]
    errors = {(label, msg) for r in rows for label, msg in r.get("errors", {}).items()}
    notes += [f"- SRM {label} could not run: {msg}" for label, msg in sorted(errors)]
    return "\n".join(lines + [""] + notes)


def criteria_table(rows: list[dict], known: dict, variants: list[str], sizes: list[float]
                   ) -> str:
    """Per case, size and variant (and the tilt test): the mean over seeds of each
    criterion's F (its bracket's midpoint) on the same trials, and its error."""
    from geoslope_dem.reference.criteria import CRITERIA

    lines = ["| case | H / r̄ | trials of | " + " | ".join(f"F by {c}" for c in CRITERIA) + " |",
             "|---|---|---|" + "---|" * len(CRITERIA)]
    for case in known:
        for size in sizes:
            sel = [r for r in rows if r["case"] == case and r["size"] == size]
            for label in [*variants, "tilt"]:
                got = [r.get("tilt_criteria") if label == "tilt" else r.get("criteria", {})
                       .get(label) for r in sel]
                got = [g for g in got if g]
                if not got:
                    continue
                cells = []
                for c in CRITERIA:
                    mean, cv = stats([float(np.mean(g[c])) for g in got])
                    cells.append(f"{mean:.3f} ({100 * (mean / known[case][0] - 1):+.0f} %, "
                                 f"CV {100 * cv:.0f} %)")
                lines.append(f"| {case} | {size:g} | {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", nargs="+", default=list(CASES))
    ap.add_argument("--sizes", type=float, nargs="+", default=[20.0, 30.0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--variant", action="append", default=None,
                    help="LABEL[:key=value,...] of dem-strength-reduction (default: "
                    f"{' and '.join(DEFAULT_VARIANTS)})")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--markdown", type=Path, default=None)
    ap.add_argument("--json", type=Path, default=None,
                    help="rows so far, rewritten after each scene; with --render, read")
    ap.add_argument("--known-from", type=Path, default=None,
                    help="take the known FS from this --json file of an earlier run")
    ap.add_argument("--render", action="store_true",
                    help="no DEM: print the table of the --json rows")
    args = ap.parse_args()
    for case in args.cases:
        if case not in CASES:
            ap.error(f"--cases: unknown case {case!r}; expected one of {', '.join(CASES)}")
    variants = [parse_variant(v) for v in (args.variant or list(DEFAULT_VARIANTS))]
    t0 = time.perf_counter()
    if args.render:
        saved = json.loads(args.json.read_text())
        rows = [r for r in saved["rows"] if r["case"] in args.cases]
        known = {c: tuple(saved["known"][c]) for c in args.cases}
    else:
        rows, known = run_all(args, variants)
    out = table(rows, known, [v[0] for v in variants], args.sizes)
    when = (f"rendered from {args.json}" if args.render else
            f"{time.perf_counter() - t0:.0f} s wall, load {os.getloadavg()[0]:.1f}")
    head = (f"DEM references on the known cases; commit {commit()}; variants "
            f"{', '.join(f'{lab} {keys}' for lab, keys in variants)}; {when}\n\n")
    print(head + out)
    if args.markdown is not None:
        args.markdown.write_text(head + out + "\n")


def run_all(args: argparse.Namespace, variants: list[tuple[str, dict]]
            ) -> tuple[list[dict], dict]:
    """(rows, known FS per case): `one` for every case, size and seed and `known_fs` of
    every case on `args.workers` processes; what is done so far goes to `args.json` after
    each (``{"rows": [...], "known": {case: [FS, source]}}``). A known FS whose lab tests
    fail (ValueError) is NaN with the error as its source; the rows are kept."""
    jobs = [(c, s, k, variants) for c in args.cases for s in args.sizes for k in args.seeds]
    rows = []
    with ProcessPoolExecutor(args.workers) as pool:
        given = {} if args.known_from is None else json.loads(args.known_from.read_text())["known"]
        known = {c: tuple(given[c]) for c in args.cases if c in given}
        macro = next((k for _, k in variants if k.get("reduce") == "macro"), {})
        pending = {pool.submit(known_fs, c, args.sizes, macro): c for c in args.cases
                   if c not in known}
        pending.update({pool.submit(one, *j): None for j in jobs})
        for f in as_completed(pending):
            if pending[f] is not None:
                try:
                    known[pending[f]] = f.result()
                except ValueError as err:  # the strength reductions' rows are kept
                    print(f"{pending[f]}: known FS not measured: {err}", file=sys.stderr,
                          flush=True)
                    known[pending[f]] = (float("nan"), f"not measured: {err}")
                _save(args.json, rows, known)
                continue
            rows.append(f.result())
            r = rows[-1]
            print(f"{r['case']} H/r̄ {r['size']:g} seed {r['seed']}: {r['n']} disks, "
                  f"{ {k: round(v, 3) for k, v in r['strength'].items()} }, gravity "
                  f"{r.get('gravity', float('nan')):.3f} {r.get('collapsed', '')} "
                  f"{ {k: round(v) for k, v in r['seconds'].items()} } s",
                  file=sys.stderr, flush=True)
            _save(args.json, rows, known)
    return sorted(rows, key=lambda r: (r["case"], r["size"], r["seed"])), known


def _save(path: Path | None, rows: list[dict], known: dict) -> None:
    if path is not None:
        path.write_text(json.dumps({"rows": rows, "known": known}, default=float, indent=1))


def commit() -> str:
    import subprocess

    try:
        return subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
                              capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "?"


if __name__ == "__main__":
    main()
