"""The calibration's starting point, rolling resistance and bond friction, chosen from the
targets with a table of earlier calibrations shipped with the plugin (docs/calibration.md,
"Starting point").

Each row of `TABLE_FILE` is one earlier calibration: the micro parameters it found and the
macro values they gave, in dimensionless logarithms, with σ̄ the mean confining pressure of
its lab (Pa), d̄ the mean diameter and t the thickness (m):

    X = ln (kn / (σ̄ t), S / (σ̄ d̄ t), μp),   Y = ln (E / σ̄, t_ref / σ̄, tan φ),

t_ref = c cos φ + 1.5 σ̄ sin φ as in the calibration's Newton step. Disks scaled in size by λ
and loaded by stresses scaled by κ, with kn ∝ κ and S ∝ κ λ, run the same biaxial test (the
loading rate is set by the inertial number), so a row holds for any particle size and stress
level. For the targets Y* the row nearest in strength, (ln t_ref / σ̄, ln tan φ) — E is
governed by kn alone — gives μ_r / μp and the bond friction as they are, and the start
X = X_row + PRIOR⁻¹ (Y* − Y_row) (one Newton step with the calibration's prior Jacobian,
capped at a factor 4 per unknown), rounded to the calibration's grid (`on_grid`).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from geoslope_dem.lab.calibration import PRIOR, Calibration, LabSettings, _macro, on_grid
from geoslope_dem.slope import SlopeRun

__all__ = ["TABLE_FILE", "GIVEN", "Start", "table_start", "table_row", "load_table"]

TABLE_FILE = Path(__file__).resolve().parent.parent / "calibrations" / "table.json"
"""The shipped table: {"rows": [row, ...]} (`table_row`)."""
GIVEN = ("kn", "friction", "rolling_friction", "bond_friction")
"""Source keys that, given explicitly, win over the table's start."""


@dataclasses.dataclass(frozen=True)
class Start:
    """A calibration's start: `run` with kn (ks at its ks / kn), μp, μ_r, bond friction;
    `bond` the starting S (N); `row` the name of the table row it came from."""

    run: SlopeRun
    bond: float
    row: str


def _coordinates(sigma: float, diameter: float, thickness: float, kn: float, bond: float,
                 mu: float, young: float, cohesion: float, phi: float) -> tuple:
    """(X, Y) of a micro parameter set and its macro values (see the module docstring)."""
    x = np.log([kn / (sigma * thickness), bond / (sigma * diameter * thickness), mu])
    y = np.log(_macro(young, cohesion, phi, 1.5 * sigma) / np.array([sigma, sigma, 1.0]))
    return x, y


def table_row(cal: Calibration, lab: LabSettings, run: SlopeRun, name: str,
              part: str) -> dict:
    """The table row of calibration `cal` (lab `lab`, specimen radii of `run`); `part`
    says where it comes from (e.g. "calibration part of the accuracy suite")."""
    x, y = _coordinates(float(np.mean(lab.pressures)), run.rmin + run.rmax, run.thickness,
                        cal.kn, cal.bond, cal.friction, cal.young, cal.cohesion,
                        cal.friction_angle)
    ratio = cal.rolling_friction / cal.friction if cal.friction > 0 else 0.0
    return {"name": name, "part": part, "X": x.tolist(), "Y": y.tolist(),
            "rolling_ratio": ratio, "bond_friction": cal.bond_friction,
            "macro": {"cohesion": cal.cohesion, "friction_angle": cal.friction_angle,
                      "young": cal.young}, "met": cal.met, "key": cal.key}


def load_table(path: Path = TABLE_FILE) -> list[dict]:
    """The rows of the table at `path`."""
    return json.loads(Path(path).read_text())["rows"]


def table_start(run: SlopeRun, targets: dict, lab: LabSettings,
                given: frozenset[str] = frozenset(), rows: list[dict] | None = None) -> Start:
    """The start of the calibration of `run` for `targets` (c Pa, φ deg, E Pa) from the
    nearest row of `rows` (default the shipped table); the source keys in `given` (of
    `GIVEN`) keep the run's values: kn (ks follows at its ks / kn), friction, rolling_friction
    (kept as given; otherwise μ_r = the row's μ_r / μp × the start μp) and bond_friction."""
    rows = load_table() if rows is None else rows
    if not rows:
        raise ValueError("calibration table: no rows to start from")
    sigma = float(np.mean(lab.pressures))
    _, goal = _coordinates(sigma, 1.0, 1.0, 1.0, 1.0, 1.0, targets["young"],
                           targets["cohesion"], targets["friction_angle"])
    ys = np.array([r["Y"] for r in rows])
    row = rows[int(np.argmin(np.hypot(*(ys[:, 1:] - goal[1:]).T)))]
    step = np.linalg.solve(PRIOR, goal - np.asarray(row["Y"]))
    x = np.asarray(row["X"]) + np.clip(step, -np.log(4.0), np.log(4.0))
    p = run.physics
    kn = p.kn if "kn" in given else on_grid(np.exp(x[0]) * sigma * run.thickness)
    mu = p.friction if "friction" in given else on_grid(np.exp(x[2]))
    rolling = p.rolling_friction if "rolling_friction" in given \
        else on_grid(row["rolling_ratio"] * mu)
    bond_friction = p.bond_friction if "bond_friction" in given else row["bond_friction"]
    scale = kn / p.kn
    physics = dataclasses.replace(p, kn=kn, ks=on_grid(p.ks * scale),
                                  wall_kn=on_grid(p.wall_kn * scale),
                                  wall_ks=on_grid(p.wall_ks * scale), friction=mu,
                                  rolling_friction=rolling, bond_friction=bond_friction)
    bond = on_grid(np.exp(x[1]) * sigma * (run.rmin + run.rmax) * run.thickness)
    return Start(dataclasses.replace(run, physics=physics), bond, row["name"])
