"""Re-test of calibrated micro parameters on fresh specimens (issue 29, item 4;
docs/calibration.md, "How far the calibration can be trusted").

    python benchmarks/calibration_retest.py [--configs STUDY.yaml ...] [--seeds 1 2 3]
        [--pressures 0.1 0.25 0.5 1.0 1.5] [--prepared slope|at-rest|calibration]
        [--unloaded-ratio 0.5] [--factor F] [--size S]
        [--calibration KEY=VALUE ...] [--workers N] [--markdown PATH]

For each study (default: the paper case and the suite materials frictional-45 and
griffiths-lane-1) its calibration (`geoslope_dem.calibrated_slope.material_calibration`:
shipped or cached, else it calibrates) is re-tested by `geoslope_dem.lab.retest`: one
specimen per seed, of the calibration's size, prepared as the slope's packing is
(consolidated with the calibrated kn and the consolidation μp, μ_r, bonded with the
calibrated NBS = SBS, switched to the calibrated μp, μ_r), sheared at σ3 = the pressures ×
the slope's γH/2; with ``--prepared at-rest`` along the slope's own stress path too
(bonded in an oedometer at σyy = σ3 / ``--unloaded-ratio``, as the slope settles between
its walls, then unloaded to σxx = σ3 with σyy held, as its face unloads; E not judged:
`geoslope_dem.lab.retest`). ``--factor F``: the material the macro strength reduction's
trial F runs instead (`geoslope_dem.lab.strength_map.trial_material` of the study's
strength map, its ``map_factors``; built if not cached), judged against c / F,
atan(tan φ / F), E. ``--size S``: specimens S × as wide and high as the calibration's.
One markdown table: per study and seed c, φ, E, ν; mean ± sd, and Bishop's FS of the scene
with the mean c and the mean tan φ (`geoslope_lem.methods.circle_search`); the
targets; the calibration's own values; the mean τ ± its standard error at the judged σ
against τ*; the calibration's verdict on the means.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ("configs/paper-case.yaml", "configs/accuracy/frictional-45.yaml",
           "configs/accuracy/griffiths-lane-1.yaml")
PREPARED_AS = {"slope": "as the slope", "at-rest": "as the slope, along its stress path",
               "calibration": "as the calibration's specimens"}


def one(config: str, seeds: list[int], pressures: list[float] | None,
        prepared: str, overrides: dict, unloaded_ratio: float = 0.5, factor: float = 1.0,
        size: float = 1.0) -> tuple:
    """(config, calibration, retest, the calibration specimens' seeds, Bishop's FS of the
    re-tested mean material) of one study, its calibration settings updated by `overrides`
    (CalibrationParams keys); `factor`, `size`: the module docstring's."""
    import dataclasses

    from geoslope_dem.calibrated_slope import lab_settings, material_calibration
    from geoslope_dem.lab.calibration_table import GIVEN, table_start
    from geoslope_dem.lab.retest import RetestSettings, retest
    from geoslope_dem.lab.strength_map import strength_map, trial_material
    from geoslope_dem.params import ReductionParams
    from geoslope_dem.plugin import DemStrengthReduction
    from geoslope_lem.methods import circle_search

    from geoslope.study.config import load_study

    study = load_study(ROOT / config)
    scene, p = study.scene, study.source.params
    run = dataclasses.replace(p.run(scene), layers=())
    given = frozenset(GIVEN) & p.model_fields_set
    params = p.calibration.model_validate({**p.calibration.model_dump(), **overrides})
    cal = material_calibration(scene, run, params, given)
    lab = lab_settings(scene, run, params)
    start = table_start(run, cal.targets, lab, given)
    extra = {} if pressures is None else {"pressures": tuple(pressures)}
    reduced = None
    if factor != 1.0:
        srm = [r.params for r in study.references if isinstance(r, DemStrengthReduction)]
        factors = srm[0].map_factors if srm else ReductionParams().map_factors
        cache = None if params.cache_dir is None else Path(params.cache_dir)
        smap = strength_map(start.run, lab, cal, tuple(factors), cache)
        reduced = trial_material(cal, smap, factor)
    settings = RetestSettings(width=lab.width * size, height=lab.height * size,
                              seeds=tuple(seeds),
                              strength_at=tuple(params.strength_at),
                              inertial_number=lab.inertial_number, max_strain=lab.max_strain,
                              tolerance=lab.tolerance, prepared=prepared,
                              unloaded_ratio=unloaded_ratio, **extra)
    level = 0.5 * scene.material.unit_weight * scene.height
    t0, c0 = time.perf_counter(), time.process_time()
    res = retest(start.run, cal, settings, level, reduced=reduced)
    print(f"{config}: re-test {time.perf_counter() - t0:.0f} s wall, "
          f"{time.process_time() - c0:.0f} s CPU", file=sys.stderr, flush=True)
    tan = np.mean(np.tan(np.radians(res.values("friction_angle"))))
    material = dataclasses.replace(scene.material, cohesion=res.mean("cohesion"),
                                   friction_angle=float(np.degrees(np.arctan(tan))))
    layers = [dataclasses.replace(scene.layers[0], material=material), *scene.layers[1:]]
    bishop = circle_search(dataclasses.replace(scene, layers=layers)).fs
    return config, cal, res, lab.seeds(), bishop


def table(results: list[tuple]) -> str:
    """The markdown table of the module docstring."""
    lines = ["| material | specimen | disks | c (kPa) | φ (°) | E (MPa) | ν |",
             "|---|---|---|---|---|---|---|"]
    for config, cal, res, own, bishop in results:
        name = Path(config).stem
        t = res.targets
        lines.append(f"| {name} | target | | {t['cohesion'] / 1e3:.2f} | "
                     f"{t['friction_angle']:.2f} | {t['young'] / 1e6:.2f} | |")
        lines.append(f"| {name} | calibration (its own specimens, seeds "
                     f"{', '.join(map(str, own))}) | {cal.n_particles} | "
                     f"{cal.cohesion / 1e3:.2f} | "
                     f"{cal.friction_angle:.2f} | {cal.young / 1e6:.2f} | {cal.poisson:.3f} |")
        for s in res.seeds:
            lines.append(f"| {name} | seed {s.seed} | {s.n_particles} | {s.cohesion / 1e3:.2f} "
                         f"| {s.friction_angle:.2f} | {s.young / 1e6:.2f} | {s.poisson:.3f} |")
        lines.append(
            f"| {name} | **mean ± sd** | | {res.mean('cohesion') / 1e3:.2f} ± "
            f"{res.sd('cohesion') / 1e3:.2f} | {res.mean('friction_angle'):.2f} ± "
            f"{res.sd('friction_angle'):.2f} | {res.mean('young') / 1e6:.2f} ± "
            f"{res.sd('young') / 1e6:.2f} | {res.mean('poisson'):.3f} |")
        lines.append(f"| {name} | Bishop's FS of the mean material | | {bishop:.3f} | | | |")
        st = res.strength()
        taus = "; ".join(f"{sg / 1e3:.3g}: {m / 1e3:.2f} ± {e / 1e3:.2f} vs {g / 1e3:.2f}"
                         for sg, m, e, g in zip(st["sigma"], st["mean"], st["se"],
                                                st["target"], strict=True))
        lines.append(f"| {name} | τ̄ ± se vs τ* (kPa) at σ (kPa) | | {taus} | | | |")
        m = res.misfits()
        verdict = (f"misfit E {m['E']:.2f}, τ {m['strength']:.2f} tolerances: "
                   + ("holds" if res.holds else "**miss**: " + "; ".join(res.misses())))
        lines.append(f"| {name} | verdict | | {verdict} | | | |")
    notes = []
    for config, cal, res, *_ in results:
        s = res.settings
        notes.append(f"- {Path(config).stem}: calibrated kn {cal.kn:.4g} N/m, μp "
                     f"{cal.friction:.4g}, μ_r {cal.rolling_friction:.4g}, NBS = SBS "
                     f"{cal.bond:.4g} N (met: {cal.met}); σ3 = "
                     f"{', '.join(f'{m:g}' for m in s.pressures)} × γH/2 = "
                     f"{res.level / 1e3:.1f} kPa; specimens {s.width:.2f} × {s.height:.2f} m; "
                     f"prepared {PREPARED_AS[s.prepared]} (consolidated with μp "
                     f"{cal.consolidated_friction:.4g}"
                     + (f", bonded in an oedometer at σyy = σ3 / {s.unloaded_ratio:g}, σxx "
                        "then unloaded to σ3: E not judged" if s.prepared == "at-rest"
                        else "") + f"); tolerance {s.tolerance:g}")
    return "\n".join(lines + [""] + notes)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--configs", nargs="+", default=list(CONFIGS))
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--pressures", type=float, nargs="+", default=None,
                    help="σ3 as multiples of γH/2 (default: RetestSettings')")
    ap.add_argument("--prepared", choices=tuple(PREPARED_AS), default="slope")
    ap.add_argument("--unloaded-ratio", type=float, default=0.5,
                    help="at-rest: σ3 / σyy once the face has unloaded")
    ap.add_argument("--factor", type=float, default=1.0,
                    help="re-test the material of the macro strength reduction's trial F")
    ap.add_argument("--size", type=float, default=1.0,
                    help="specimens this many times as wide and high as the calibration's")
    ap.add_argument("--calibration", nargs="*", default=[], metavar="KEY=VALUE",
                    help="calibration settings over the study's (YAML values), e.g. "
                         "specimens=3 reconsolidate=true cache_dir=/tmp/c")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--markdown", type=Path, default=None)
    args = ap.parse_args()
    t0 = time.perf_counter()
    commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
                            capture_output=True, text=True).stdout.strip()
    head = (f"Calibration re-test, commit {commit}, seeds {args.seeds}, calibration "
            f"{' '.join(args.calibration) or 'as the study'}, trial F {args.factor:g}, "
            f"specimens {args.size:g} × the calibration's")
    overrides = {k: yaml.safe_load(v) for k, v in (a.split("=", 1) for a in args.calibration)}
    n = len(args.configs)
    results = []
    with ProcessPoolExecutor(args.workers) as pool:
        # each study's table as soon as it is done: a long run keeps what it measured
        for res in pool.map(one, args.configs, [args.seeds] * n, [args.pressures] * n,
                            [args.prepared] * n, [overrides] * n,
                            [args.unloaded_ratio] * n, [args.factor] * n,
                            [args.size] * n):
            results.append(res)
            out = (f"{head}; {time.perf_counter() - t0:.0f} s wall, load "
                   f"{os.getloadavg()[0]:.1f}\n\n" + table(results))
            print(table([res]), flush=True)
            if args.markdown is not None:
                args.markdown.write_text(out + "\n")

if __name__ == "__main__":
    main()
