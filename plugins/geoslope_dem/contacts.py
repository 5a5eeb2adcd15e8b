"""Contact detection: a cell list builds a Verlet neighbour list of particle pairs.

A pair (a, b), a < b, enters the list when the gap between the two disks is below
`skin` (m). The list is sorted by (a, b), and the per-pair history (shear force, rolling
moment, bond state and strengths) is carried from the previous list to the new one.
The list stays valid while no particle has moved more than ``skin / 2`` since the
build, which the integrator checks every step.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _cells(x: np.ndarray, h: float):
    """Counting sort of particles into square cells of side `h` (m).

    Returns (order, start, ix, iy, nx, ny): particles of cell c are
    ``order[start[c]:start[c+1]]``; ix, iy are each particle's cell indices.
    """
    n = x.shape[0]
    x0 = x[:, 0].min()
    y0 = x[:, 1].min()
    nx = int((x[:, 0].max() - x0) / h) + 1
    ny = int((x[:, 1].max() - y0) / h) + 1
    ix = np.empty(n, np.int64)
    iy = np.empty(n, np.int64)
    count = np.zeros(nx * ny + 1, np.int64)
    for a in range(n):
        ix[a] = int((x[a, 0] - x0) / h)
        iy[a] = int((x[a, 1] - y0) / h)
        count[ix[a] * ny + iy[a] + 1] += 1
    start = np.cumsum(count)
    fill = start[:-1].copy()
    order = np.empty(n, np.int64)
    for a in range(n):
        c = ix[a] * ny + iy[a]
        order[fill[c]] = a
        fill[c] += 1
    return order, start, ix, iy, nx, ny


@njit(cache=True)
def _insertion_sort(arr, lo, hi):
    """Sort ``arr[lo:hi]`` in place (short runs: a particle's few neighbours)."""
    for p in range(lo + 1, hi):
        val = arr[p]
        q = p - 1
        while q >= lo and arr[q] > val:
            arr[q + 1] = arr[q]
            q -= 1
        arr[q + 1] = val


@njit(cache=True)
def _scan(x, rad, skin, order, start, ix, iy, nx, ny, ptr, out_j):
    """Count (out_j empty) or write (out_j sized) the neighbours b > a of each particle a."""
    n = x.shape[0]
    write = out_j.shape[0] > 0
    for a in range(n):
        k = ptr[a] if write else 0
        for cx in range(max(ix[a] - 1, 0), min(ix[a] + 2, nx)):
            for cy in range(max(iy[a] - 1, 0), min(iy[a] + 2, ny)):
                c = cx * ny + cy
                for q in range(start[c], start[c + 1]):
                    b = order[q]
                    if b <= a:
                        continue
                    dx = x[b, 0] - x[a, 0]
                    dy = x[b, 1] - x[a, 1]
                    reach = rad[a] + rad[b] + skin
                    if dx * dx + dy * dy < reach * reach:
                        if write:
                            out_j[k] = b
                        k += 1
        if write:
            _insertion_sort(out_j, ptr[a], k)
        else:
            ptr[a + 1] = k
    return ptr


@njit(cache=True)
def neighbour_pairs(x: np.ndarray, rad: np.ndarray, skin: float):
    """Verlet list of pairs with gap < `skin`.

    Parameters
    ----------
    x : (N, 2) centres (m). rad : (N,) radii (m). skin : gap tolerance (m), > 0.

    Returns
    -------
    pi, pj : (P,) int64, pi < pj, sorted by (pi, pj).
    """
    n = x.shape[0]
    h = 2.0 * rad.max() + skin
    order, start, ix, iy, nx, ny = _cells(x, h)
    ptr = np.zeros(n + 1, np.int64)
    _scan(x, rad, skin, order, start, ix, iy, nx, ny, ptr, np.empty(0, np.int64))
    ptr = np.cumsum(ptr)
    pj = np.empty(ptr[n], np.int64)
    _scan(x, rad, skin, order, start, ix, iy, nx, ny, ptr, pj)
    pi = np.empty(ptr[n], np.int64)
    for a in range(n):
        pi[ptr[a]:ptr[a + 1]] = a
    return pi, pj


@njit(cache=True)
def carry_history(n: int, old_i, old_j, old_fs, old_mr, old_bonded, old_nbs, old_sbs, new_i,
                  new_j):
    """Copy shear force, rolling moment and bond data of pairs present in both lists (both
    sorted by (i, j)).

    Pairs missing from the new list lose their history (a bonded pair can only
    drop out once its gap exceeds the skin, far beyond any bond's stretch at NBS).

    Returns
    -------
    fs, mr, bonded, nbs, sbs : arrays over the new pairs.
    """
    ptr = np.zeros(n + 1, np.int64)
    for k in range(old_i.shape[0]):
        ptr[old_i[k] + 1] += 1
    ptr = np.cumsum(ptr)
    p = new_i.shape[0]
    fs = np.zeros(p)
    mr = np.zeros(p)
    bonded = np.zeros(p, np.bool_)
    nbs = np.zeros(p)
    sbs = np.zeros(p)
    for k in range(p):
        a = new_i[k]
        for q in range(ptr[a], ptr[a + 1]):
            if old_j[q] == new_j[k]:
                fs[k] = old_fs[q]
                mr[k] = old_mr[q]
                bonded[k] = old_bonded[q]
                nbs[k] = old_nbs[q]
                sbs[k] = old_sbs[q]
                break
    return fs, mr, bonded, nbs, sbs


@njit(cache=True)
def to_segment(px: float, py: float, seg: np.ndarray) -> tuple[float, float]:
    """Vector (m) from the point (px, py) to its nearest point on the segment seg (2, 2)."""
    ex = seg[1, 0] - seg[0, 0]
    ey = seg[1, 1] - seg[0, 1]
    s = ((px - seg[0, 0]) * ex + (py - seg[0, 1]) * ey) / (ex * ex + ey * ey)
    s = min(max(s, 0.0), 1.0)
    return seg[0, 0] + s * ex - px, seg[0, 1] + s * ey - py


@njit(cache=True)
def wall_pairs(x: np.ndarray, rad: np.ndarray, seg: np.ndarray, skin: float):
    """Particle–wall pairs with gap < `skin`: (wp, wq) particle and wall indices, (Q,) int64."""
    n = x.shape[0]
    hit = np.zeros((n, seg.shape[0]), np.bool_)
    for a in range(n):
        for q in range(seg.shape[0]):
            dx, dy = to_segment(x[a, 0], x[a, 1], seg[q])
            hit[a, q] = dx * dx + dy * dy < (rad[a] + skin) ** 2
    wp, wq = np.nonzero(hit)
    return wp.astype(np.int64), wq.astype(np.int64)
