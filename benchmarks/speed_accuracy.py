"""Speed against accuracy (issue 13): `geoslope chart` on the paper case and the suite slopes.

    python benchmarks/speed_accuracy.py [--suite | --studies PATH ...] [-o DIR]
        [any option of geoslope chart: --seeds, --sizes, --dem-sizes, --densities,
         --lem-grids, --reference-grid, --reference, --quick, --set]

Runs ``geoslope chart`` (geoslope/study/chart.py) on configs/paper-case.yaml, or with
``--suite`` on every study of configs/accuracy/ (the calibration and validation slopes of
docs/validation.md), writing ``DIR/<study>/speed_accuracy.{csv,png}`` (default DIR
results/speed-accuracy) and printing each chart's table. With more than one study, a last
table puts the slopes side by side: the reference FS, and time and error of Bishop's default
search (15 × 15 centres × 15 radii), of the graph method at the study's own particle size
on all its surfaces, and of the DEM strength reduction at the study's own size. Progress goes
to stderr. The paper case at the defaults takes 10–20 min on two cores.
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

from geoslope.cli import main as geoslope

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "configs" / "paper-case.yaml"
SUITE = ROOT / "configs" / "accuracy"
SIDE_BY_SIDE = [  # column, (method prefix, resolution prefix) of the row it comes from
    ("Bishop n=15", ("bishop", "search 15×15")),
    ("graph (study size)", ("graph method", "H/r̄ = ")),
    ("DEM-SRM (study size)", ("dem-strength-reduction", "H/r̄ = ")),
]


def _pick(rows: list[dict], method: str, resolution: str) -> dict | None:
    for r in rows:
        if (r["method"].startswith(method) and r["resolution"].startswith(resolution)
                and (resolution != "H/r̄ = " or r["resolution"].endswith("(study)"))):
            return r
    return None


def side_by_side(charts: dict[str, Path]) -> str:
    """Per study: reference FS, then seconds and error (%) of the `SIDE_BY_SIDE` rows."""
    lines = ["| study | reference FS | " + " | ".join(f"{c}: s, error %"
                                                    for c, _ in SIDE_BY_SIDE) + " |",
             "|---|---|" + "---|" * len(SIDE_BY_SIDE)]
    for name, path in charts.items():
        with path.open(encoding="utf-8") as fh:
            rows = list(csv.DictReader(fh))
        ref = next(r for r in rows if r["reference"] == "True")
        cells = [name, f"{float(ref['fs']):.3f}"]
        for _, (method, res) in SIDE_BY_SIDE:
            r = _pick(rows, method, res)
            cells.append("—" if r is None or not r["error"] or r["error"] == "nan" else
                         f"{float(r['seconds']):.1f} s, {100 * float(r['error']):.1f} %")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0], add_help=True)
    which = ap.add_mutually_exclusive_group()
    which.add_argument("--suite", action="store_true", help="every study of configs/accuracy/")
    which.add_argument("--studies", nargs="+", type=Path, help="these study files")
    ap.add_argument("-o", "--output", type=Path, default=ROOT / "results" / "speed-accuracy")
    args, chart_args = ap.parse_known_args(argv)
    studies = (sorted(SUITE.glob("*.yaml")) if args.suite else args.studies or [PAPER])
    charts = {}
    for study in studies:
        out = args.output / study.stem
        code = geoslope(["chart", str(study), "-o", str(out), *chart_args])
        if code:
            return code
        charts[study.stem] = out / "speed_accuracy.csv"
    if len(charts) > 1:
        print()
        print(side_by_side(charts))
    return 0


if __name__ == "__main__":
    sys.exit(main())
