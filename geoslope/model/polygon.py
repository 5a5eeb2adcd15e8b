"""Closed polygons (P, 2) m, either orientation: area and point inclusion."""

from __future__ import annotations

import numpy as np

__all__ = ["polygon_area", "inside_polygon"]


def polygon_area(poly: np.ndarray) -> float:
    """Area of a simple polygon `poly` (P, 2) m (m²), either orientation."""
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def inside_polygon(pts: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """(K,) bool: the points `pts` (K, 2) inside the closed polygon `poly` (P, 2), even-odd
    rule."""
    x, y = pts[:, 0][:, None], pts[:, 1][:, None]
    x0, y0 = poly[:, 0][None, :], poly[:, 1][None, :]
    x1, y1 = np.roll(poly[:, 0], -1)[None, :], np.roll(poly[:, 1], -1)[None, :]
    crosses = (y0 > y) != (y1 > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
    return (crosses & (x < xc)).sum(axis=1) % 2 == 1
