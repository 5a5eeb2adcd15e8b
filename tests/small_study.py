"""The small committed slope (tests/data/slope_small.h5) as a study, for tests that need a
real packing but no DEM run."""

from pathlib import Path

SMALL = Path(__file__).resolve().parent / "data" / "slope_small.h5"
"""1,063 bonded disks, 2 m at 60° (tests/data/slope_small.yaml says how it was made)."""


def small_study(rest: str = "", title: str = "") -> str:
    """Study text on `SMALL`: its scene, a state-file source, a small circle grid, then `rest`."""
    head = f"title: {title}\n" if title else ""
    return head + f"""\
seed: 10037
scene: {{height: 2.0, angle: 60.0, toe: [1.5, 1.0], width: 9.0}}
source: {{plugin: state-file, path: {SMALL}}}
surfaces:
  plugin: circular
  centers: {{x: [0.5, 3.0, 0.5], y: [3.0, 5.5, 0.5]}}
  radii: {{through_toe: true, extra: 4, step: 0.3}}
""" + rest
