"""Contact detection and the contact lists the kernels run on.

The kernels work on particles in *internal* order (Morton order of their cells, see
`cell_order`); ``ext[a]`` is the external id (the order the model's user sees) of
internal particle a. A pair (a, b) enters the Verlet list when the gap between the two
disks is below `skin` (m); it is oriented ``ext[a] < ext[b]`` whatever the internal
order, so that normal, shear and history are those of the external pair. The list is
grouped by a (internal order), and the per-pair history (shear force, rolling moment,
bond state and strengths) is carried from the previous list to the new one. The list
stays valid while no particle has moved more than ``skin / 2`` since the build, which
the integrator checks every step.

For the gather of the pair forces by particle, `build_lists` also returns a CSR of each
particle's contacts sorted by the other particle's external id (the order the serial
loop over the external pair list added them in, so sums are bit-identical for any
internal order and thread count), with the sign of each entry's force kept apart from its
pair index so that the gather has no data-dependent branch, and the rank of every pair
in the external list.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange


@njit(cache=True)
def _grid(x: np.ndarray, h: float):
    """Origin (x0, y0) and size (nx, ny) of a grid of square cells of side `h` (m)."""
    x0 = x[:, 0].min()
    y0 = x[:, 1].min()
    return x0, y0, int((x[:, 0].max() - x0) / h) + 1, int((x[:, 1].max() - y0) / h) + 1


@njit(cache=True)
def _spread(v: np.uint64) -> np.uint64:
    """Bits of v (< 2³²) moved to the even positions (Morton interleave)."""
    v &= np.uint64(0xFFFFFFFF)
    v = (v | (v << np.uint64(16))) & np.uint64(0x0000FFFF0000FFFF)
    v = (v | (v << np.uint64(8))) & np.uint64(0x00FF00FF00FF00FF)
    v = (v | (v << np.uint64(4))) & np.uint64(0x0F0F0F0F0F0F0F0F)
    v = (v | (v << np.uint64(2))) & np.uint64(0x3333333333333333)
    return (v | (v << np.uint64(1))) & np.uint64(0x5555555555555555)


@njit(cache=True)
def cell_order(x: np.ndarray, h: float) -> np.ndarray:
    """Permutation sorting the particles by the Morton code of their cell of side `h` (m)."""
    x0, y0, _, _ = _grid(x, h)
    code = np.empty(x.shape[0], np.uint64)
    for a in range(x.shape[0]):
        code[a] = (_spread(np.uint64(int((x[a, 0] - x0) / h)))
                   | (_spread(np.uint64(int((x[a, 1] - y0) / h))) << np.uint64(1)))
    return np.argsort(code, kind="mergesort")


@njit(cache=True)
def _cells(x: np.ndarray, h: float):
    """Counting sort of particles into square cells of side `h` (m).

    Returns (order, start, ix, iy, nx, ny): particles of cell c are
    ``order[start[c]:start[c+1]]``; ix, iy are each particle's cell indices.
    """
    n = x.shape[0]
    x0, y0, nx, ny = _grid(x, h)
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
def _sort_by(idx, key, lo, hi):
    """Sort ``idx[lo:hi]`` in place by ``key[idx]`` (short runs: a particle's neighbours)."""
    for p in range(lo + 1, hi):
        val = idx[p]
        q = p - 1
        while q >= lo and key[idx[q]] > key[val]:
            idx[q + 1] = idx[q]
            q -= 1
        idx[q + 1] = val


@njit(parallel=True, cache=True)
def _scan(x, rad, ext, skin, order, start, ix, iy, nx, ny, ptr, out_j):
    """Count (out_j empty) or write (out_j sized) the neighbours b, ext[b] > ext[a], of each a."""
    n = x.shape[0]
    write = out_j.shape[0] > 0
    for a in prange(n):
        k = ptr[a] if write else 0
        for cx in range(max(ix[a] - 1, 0), min(ix[a] + 2, nx)):
            for cy in range(max(iy[a] - 1, 0), min(iy[a] + 2, ny)):
                c = cx * ny + cy
                for q in range(start[c], start[c + 1]):
                    b = order[q]
                    if ext[b] <= ext[a]:
                        continue
                    dx = x[b, 0] - x[a, 0]
                    dy = x[b, 1] - x[a, 1]
                    reach = rad[a] + rad[b] + skin
                    if dx * dx + dy * dy < reach * reach:
                        if write:
                            out_j[k] = b
                        k += 1
        if write:
            _sort_by(out_j, ext, ptr[a], k)
        else:
            ptr[a + 1] = k


@njit(cache=True)
def neighbour_pairs(x: np.ndarray, rad: np.ndarray, ext: np.ndarray, skin: float):
    """Verlet list of pairs with gap < `skin`.

    Parameters
    ----------
    x : (N, 2) centres (m). rad : (N,) radii (m). ext : (N,) external ids.
    skin : gap tolerance (m), > 0.

    Returns
    -------
    pi, pj : (P,) int64, ext[pi] < ext[pj], grouped by pi (ascending), then by ext[pj].
    """
    n = x.shape[0]
    h = 2.0 * rad.max() + skin
    order, start, ix, iy, nx, ny = _cells(x, h)
    ptr = np.zeros(n + 1, np.int64)
    _scan(x, rad, ext, skin, order, start, ix, iy, nx, ny, ptr, np.empty(0, np.int64))
    ptr = np.cumsum(ptr)
    pj = np.empty(ptr[n], np.int64)
    _scan(x, rad, ext, skin, order, start, ix, iy, nx, ny, ptr, pj)
    pi = np.empty(ptr[n], np.int64)
    for a in range(n):
        pi[ptr[a]:ptr[a + 1]] = a
    return pi, pj


@njit(cache=True)
def _buckets(n: int, key: np.ndarray):
    """Stable counting sort of 0..len(key)-1 by key (< n): (ptr (n+1,), idx)."""
    ptr = np.zeros(n + 1, np.int64)
    for k in range(key.shape[0]):
        ptr[key[k] + 1] += 1
    ptr = np.cumsum(ptr)
    fill = ptr[:-1].copy()
    idx = np.empty(key.shape[0], np.int64)
    for k in range(key.shape[0]):
        idx[fill[key[k]]] = k
        fill[key[k]] += 1
    return ptr, idx


@njit(parallel=True, cache=True)
def carry_history(n: int, old, new_i, new_j):
    """Shear force, rolling moment and bond data of pairs present in both lists.

    `old` is (i, j, fs, mr, bonded, nbs, sbs) in any order, same orientation as the new
    pairs (new_i, new_j). Pairs missing from the new list lose their history (a bonded
    pair can only drop out once its gap exceeds the skin, far beyond any bond's stretch
    at NBS).

    Returns
    -------
    fs, mr, bonded, nbs, sbs : arrays over the new pairs.
    """
    old_i, old_j, old_fs, old_mr, old_bonded, old_nbs, old_sbs = (
        old[0], old[1], old[2], old[3], old[4], old[5], old[6])  # see integrate.run_steps
    ptr, idx = _buckets(n, old_i)
    p = new_i.shape[0]
    fs = np.zeros(p)
    mr = np.zeros(p)
    bonded = np.zeros(p, np.bool_)
    nbs = np.zeros(p)
    sbs = np.zeros(p)
    for k in prange(p):
        a = new_i[k]
        for q in range(ptr[a], ptr[a + 1]):
            o = idx[q]
            if old_j[o] == new_j[k]:
                fs[k] = old_fs[o]
                mr[k] = old_mr[o]
                bonded[k] = old_bonded[o]
                nbs[k] = old_nbs[o]
                sbs[k] = old_sbs[o]
                break
    return fs, mr, bonded, nbs, sbs


@njit(parallel=True, cache=True)
def contact_csr(n: int, pi, pj, ext):
    """Each particle's contacts, sorted by the other particle's external id.

    Returns (ptr (N+1,), idx (2P,), sign (2P,)): entry ``s`` of particle a is pair
    ``idx[s]``, with a = pj (``sign[s] = +1``: a receives +force) or a = pi (-1: a
    receives -force).
    """
    ptr = np.zeros(n + 1, np.int64)
    for k in range(pi.shape[0]):
        ptr[pi[k] + 1] += 1
        ptr[pj[k] + 1] += 1
    ptr = np.cumsum(ptr)
    fill = ptr[:-1].copy()
    idx = np.empty(ptr[n], np.int64)
    sign = np.empty(ptr[n])
    other = np.empty(ptr[n], np.int64)
    for k in range(pi.shape[0]):
        for a, b, s in ((pj[k], pi[k], 1.0), (pi[k], pj[k], -1.0)):
            idx[fill[a]] = k
            sign[fill[a]] = s
            other[fill[a]] = ext[b]
            fill[a] += 1
    for a in prange(n):  # insertion sort of idx, sign by `other`, all in step
        for p in range(ptr[a] + 1, ptr[a + 1]):
            val, sg, key = idx[p], sign[p], other[p]
            q = p - 1
            while q >= ptr[a] and other[q] > key:
                idx[q + 1], sign[q + 1], other[q + 1] = idx[q], sign[q], other[q]
                q -= 1
            idx[q + 1], sign[q + 1], other[q + 1] = val, sg, key
    return ptr, idx, sign


@njit(cache=True)
def external_rank(n: int, pi, pj, ext) -> np.ndarray:
    """(P,) position of each pair in the external list sorted by (ext[pi], ext[pj])."""
    ptr, idx = _buckets(n, ext[pi])
    erj = ext[pj]
    for a in range(n):
        _sort_by(idx, erj, ptr[a], ptr[a + 1])
    rank = np.empty(pi.shape[0], np.int64)
    for k in range(idx.shape[0]):  # not rank[idx] = arange: no broadcast shape error to compile
        rank[idx[k]] = k
    return rank


@njit(cache=True)
def to_segment(px: float, py: float, seg: np.ndarray) -> tuple[float, float]:
    """Vector (m) from the point (px, py) to its nearest point on the segment seg (2, 2)."""
    ex = seg[1, 0] - seg[0, 0]
    ey = seg[1, 1] - seg[0, 1]
    s = ((px - seg[0, 0]) * ex + (py - seg[0, 1]) * ey) / (ex * ex + ey * ey)
    s = min(max(s, 0.0), 1.0)
    return seg[0, 0] + s * ex - px, seg[0, 1] + s * ey - py


@njit(parallel=True, cache=True)
def wall_pairs(x: np.ndarray, rad: np.ndarray, seg: np.ndarray, skin: float):
    """Particle–wall pairs with gap < `skin`, sorted by (particle, wall).

    Returns (wp, wq, wptr): particle and wall indices (Q,) int64; the pairs of particle a
    are ``wptr[a]:wptr[a+1]``.
    """
    n = x.shape[0]
    hit = np.zeros((n, seg.shape[0]), np.bool_)
    for a in prange(n):
        for q in range(seg.shape[0]):
            dx, dy = to_segment(x[a, 0], x[a, 1], seg[q])
            hit[a, q] = dx * dx + dy * dy < (rad[a] + skin) ** 2
    wp, wq = np.nonzero(hit)
    wptr = np.zeros(n + 1, np.int64)
    for c in range(wp.shape[0]):
        wptr[wp[c] + 1] += 1
    return wp.astype(np.int64), wq.astype(np.int64), np.cumsum(wptr)


@njit(cache=True)
def build_lists(x, rad, ext, seg, skin, old):
    """All lists at the current positions, the pair history carried from `old`
    ((i, j, fs, mr, bonded, nbs, sbs), internal ids, any order).

    Returns
    -------
    pairs : (pi, pj, fn, fs, mr, bonded, nbs, sbs), fn zero.
    gather : (ptr, idx, sign, rank) from `contact_csr` and `external_rank`.
    walls : (wp, wq, wptr) from `wall_pairs`.
    """
    n = x.shape[0]
    pi, pj = neighbour_pairs(x, rad, ext, skin)
    fs, mr, bonded, nbs, sbs = carry_history(n, old, pi, pj)
    ptr, idx, sign = contact_csr(n, pi, pj, ext)
    pairs = (pi, pj, np.zeros(pi.shape[0]), fs, mr, bonded, nbs, sbs)
    return (pairs, (ptr, idx, sign, external_rank(n, pi, pj, ext)),
            wall_pairs(x, rad, seg, skin))
