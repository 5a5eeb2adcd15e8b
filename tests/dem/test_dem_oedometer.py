"""Virtual oedometer against the exact moduli of a triangular lattice of bonded disks."""

import numpy as np
import pytest
from geoslope_dem.engine.model import DemModel, Physics
from geoslope_dem.engine.packing import polygon_walls
from geoslope_dem.lab.oedometer import BOX_WALLS, box_moduli


def triangular_lattice(r: float, n: int, rows: int) -> tuple[np.ndarray, float, float]:
    """Equal disks of radius r in horizontal rows of n and n − 1 (alternating, offset by r),
    all neighbours touching; returns centres and the box (width, height) they fill."""
    pts = []
    for k in range(rows):
        xs = (2 * np.arange(n) + 1) * r if k % 2 == 0 else 2 * r * np.arange(1, n)
        pts += [(x, r + k * np.sqrt(3) * r) for x in xs]
    xy = np.array(pts)
    return xy, 2 * r * n, float(xy[:, 1].max() + r)


def test_triangular_lattice_moduli():
    r, n, rows = 0.05, 24, 25
    xy, width, height = triangular_lattice(r, n, rows)
    squeeze = 1.0 - 1e-4  # a slight side pressure keeps the in-row contacts closed
    xy[:, 0] *= squeeze
    width *= squeeze
    phys = Physics()
    box = np.array([[0, 0], [width, 0], [width, height], [0, height]], float)
    model = DemModel(xy, np.full(len(xy), r), phys, polygon_walls(box), BOX_WALLS, (0.0, 0.0))
    m = box_moduli(model, width, height, 50e3, nbs=1e9, sbs=1e9, tol=1e-6)
    kn, ks = 0.5 * phys.kn, 0.5 * phys.ks  # contact stiffnesses of equal disks in series
    # bulk lattice (one row of bonds every √3 r, bond axes at ±60°): M = √3 (3 kn + ks) / 4;
    # the box holds 2 (n − 1) diagonal bonds per row gap instead of width / r
    bulk = np.sqrt(3) * (3 * kn + ks) / 4
    expected = bulk * 2 * (n - 1) * r / width
    # the ends of the shorter rows are not held by the side walls: softer by ~1/n
    assert m.constrained == pytest.approx(expected, rel=0.04)
    assert m.constrained < expected
    assert m.lateral_ratio == pytest.approx((kn - ks) / (3 * kn + ks), abs=0.01)
    assert m.poisson == pytest.approx((kn - ks) / (4 * kn), abs=0.01)
    assert m.pressure >= 50e3


def test_bad_strain_or_pressure_is_refused():
    xy, width, height = triangular_lattice(0.05, 4, 3)
    box = np.array([[0, 0], [width, 0], [width, height], [0, height]], float)
    model = DemModel(xy, np.full(len(xy), 0.05), Physics(), polygon_walls(box), BOX_WALLS)
    with pytest.raises(ValueError, match="strain"):
        box_moduli(model, width, height, 1e3, 1.0, 1.0, strain=0.5)
    with pytest.raises(ValueError, match="pressure"):
        box_moduli(model, width, height, 0.0, 1.0, 1.0)
