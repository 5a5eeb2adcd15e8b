"""Numba kernels of the method of slices: slicing a surface, solving one method, bulk evaluation.

Every kernel works in the *canonical frame*: the mass slides toward -x (the slope faces -x),
slices run from the toe (small x) to the crest (large x). `geometry.pack_scene` mirrors a
+x-facing scene into it. Units: m, N/m (per metre of thickness), Pa.

Forces on slice i (toe side boundary i, crest side boundary i+1), base inclination
``alpha = atan(dy/dx)`` (> 0 where the base rises toward the crest):

- weight ``W`` down at the slice mid-x;
- base normal ``N = N' + U`` along the inward normal ``(-sin a, cos a)``, ``U = u l`` the
  pore-water force, ``N'`` effective, > 0 in compression;
- mobilised shear ``S = (c l + N' tan(phi)) / F`` along ``(cos a, sin a)`` (resisting sliding);
- interslice forces: ``(E_i, X_i)`` pushes on slice i from its toe side, ``-(E_{i+1}, X_{i+1})``
  from its crest side, ``X = lambda f(x) E`` (Morgenstern & Price 1965), ``E_0 = 0`` at the toe;
- the water in a tension crack: ``P_w = gamma_w z_w^2 / 2`` horizontal toward -x (driving) on
  the crest side of the crest-most slice, z_w / 3 above the crack's foot (``yq``). It is the
  known crest-end interslice force ``E_n = P_w``, ``X_n = 0``, applied as an external load
  of that slice, so that the interslice force left over at the crest is 0 at equilibrium.

Vertical and horizontal equilibrium of each slice give ``N'`` and ``E_{i+1}``; the methods differ
in which global equations they close (see `solve_surface`).

References
----------
Morgenstern, N.R. & Price, V.E. (1965) Géotechnique 15(1):79-93.
Fredlund, D.G. & Krahn, J. (1977) Can. Geotech. J. 14:429-439.
Spencer, E. (1967) Géotechnique 17(1):11-26. Bishop, A.W. (1955) Géotechnique 5(1):7-17.
Janbu, N. (1973) Slope stability computations, Embankment-Dam Engineering, Wiley.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

import geoslope
from geoslope_lem.flags import (  # noqa: F401  (re-exported for callers of the kernels)
    BISHOP,
    F_HALF_SINE,
    GEOMETRY,
    INTERSLICE_TENSION,
    JANBU,
    M_ALPHA,
    MORGENSTERN_PRICE,
    NEGATIVE_NORMAL,
    NO_CONVERGENCE,
    NO_SOLUTION,
    ORDINARY,
    SPENCER,
)

_NSAMPLE = 400          # samples of the domain width used to find ground crossings
_F_MAX = 100.0          # FS cap: above it the surface is reported NO_SOLUTION


@njit(cache=True)
def _interp(x, xp, yp, n):
    """Linear interpolation on the first n points of (xp, yp), clamped at the ends."""
    if x <= xp[0]:
        return yp[0]
    if x >= xp[n - 1]:
        return yp[n - 1]
    lo, hi = 0, n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if xp[mid] <= x:
            lo = mid
        else:
            hi = mid
    t = (x - xp[lo]) / (xp[hi] - xp[lo])
    return yp[lo] + t * (yp[hi] - yp[lo])


@njit(cache=True)
def _surface_y(kind, par, npar, x):
    """y of the slip surface at x (m); +inf where the surface is not defined.

    kind 0: circle, par = (cx, cy, r), lower arc. kind 1: polyline, par = x0, y0, x1, y1, ...
    """
    if kind == 0:
        dx = x - par[0]
        r = par[2]
        if abs(dx) >= r:
            return np.inf
        return par[1] - math.sqrt(r * r - dx * dx)
    nv = npar // 2
    if x < par[0] or x > par[2 * (nv - 1)]:
        return np.inf
    for k in range(nv - 1):
        x0, x1 = par[2 * k], par[2 * k + 2]
        if x <= x1:
            return par[2 * k + 1] + (x - x0) / (x1 - x0) * (par[2 * k + 3] - par[2 * k + 1])
    return par[npar - 1]


@njit(cache=True)
def _below(kind, par, npar, gx, gy, gn, depth, x):
    """Surface y minus (ground y - depth) at x: < 0 where the surface lies that far below ground."""
    return _surface_y(kind, par, npar, x) - (_interp(x, gx, gy, gn) - depth)


@njit(cache=True)
def _bisect_edge(kind, par, npar, gx, gy, gn, depth, a, b):
    """Root of `_below` between a (sign s) and b (opposite sign), by bisection to 1e-10 m."""
    fa = _below(kind, par, npar, gx, gy, gn, depth, a) < 0.0
    for _ in range(60):
        m = 0.5 * (a + b)
        if (_below(kind, par, npar, gx, gy, gn, depth, m) < 0.0) == fa:
            a = m
        else:
            b = m
        if b - a < 1e-10:
            break
    return 0.5 * (a + b)


@njit(cache=True)
def surface_ends(kind, par, npar, gx, gy, gn, base, crack):
    """Toe-side exit and crest-side entry x of the sliding mass; (nan, nan) if invalid.

    The mass is the crest-side run of the surface below the ground (a detached sliver
    toe-side of it, where a circle grazes the ground, is not part of it); with a tension
    crack of depth ``crack`` its crest-side end is where the surface is
    ``crack`` below the ground, or, on a surface nowhere that deep, its deepest sample
    below the ground (the crack cuts the surface there; `crack_depth_at`). Invalid: no
    such mass, a mass reaching the domain's sides, or a surface below the base.
    """
    xmin, xmax = gx[0], gx[gn - 1]
    dx = (xmax - xmin) / (_NSAMPLE - 1)
    first, last = -1, -1
    for i in range(_NSAMPLE):
        x = xmin + i * dx
        if _below(kind, par, npar, gx, gy, gn, 0.0, x) < 0.0:
            if first < 0 or last != i - 1:
                first = i  # a new run below ground: the crest-side run is the mass
            last = i
            if _surface_y(kind, par, npar, x) < base - 1e-9:
                return np.nan, np.nan
    if first <= 0 or last < 0 or last >= _NSAMPLE - 1:
        return np.nan, np.nan
    xa = _bisect_edge(kind, par, npar, gx, gy, gn, 0.0, xmin + (first - 1) * dx, xmin + first * dx)
    xb = _bisect_edge(kind, par, npar, gx, gy, gn, 0.0, xmin + last * dx, xmin + (last + 1) * dx)
    # a gap narrower than the sampling can only open at a vertex (between vertices the
    # surface minus the ground is convex for a circle, linear for a polyline); a vertex
    # touching the ground (within 1e-9 m) is no gap
    gap = -np.inf
    for j in range(gn):
        if xa < gx[j] < xb and _below(kind, par, npar, gx, gy, gn, 0.0, gx[j]) > 1e-9:
            gap = max(gap, gx[j])
    if kind == 1:
        for j in range(npar // 2):
            v = par[2 * j]
            if xa < v < xb and _below(kind, par, npar, gx, gy, gn, 0.0, v) > 1e-9:
                gap = max(gap, v)
    if gap > xa:
        right = min(gap + dx, xb)
        while right > gap + 1e-12 and _below(kind, par, npar, gx, gy, gn, 0.0, right) >= 0.0:
            right = 0.5 * (gap + right)
        xa = _bisect_edge(kind, par, npar, gx, gy, gn, 0.0, gap, right)
    if crack > 0.0:
        lastc, deepest, most = -1, -1, 0.0
        for i in range(first, last + 1):
            x = xmin + i * dx
            if _below(kind, par, npar, gx, gy, gn, crack, x) < 0.0:
                lastc = i
            if xa < x < xb and -_below(kind, par, npar, gx, gy, gn, 0.0, x) >= most:
                deepest, most = i, -_below(kind, par, npar, gx, gy, gn, 0.0, x)
        if lastc < 0:  # never that deep: the crack meets the surface where it is deepest
            if deepest < 0:
                return np.nan, np.nan
            xb = xmin + deepest * dx
            crack = most
        else:
            xb = _bisect_edge(kind, par, npar, gx, gy, gn, crack, xmin + lastc * dx,
                              min(xmin + (lastc + 1) * dx, xb))
    if kind == 1:  # a polyline ending on the ground: the bisection may stop 1e-10 m past it
        xa = max(xa, par[0])
        xb = min(xb, par[npar - 2])
    # the surface must meet the ground (or crack line) at both ends, not stop under it
    if abs(_below(kind, par, npar, gx, gy, gn, 0.0, xa)) > 1e-6:
        return np.nan, np.nan
    if abs(_below(kind, par, npar, gx, gy, gn, crack, xb)) > 1e-6:
        return np.nan, np.nan
    if xb - xa < 1e-6:
        return np.nan, np.nan
    return xa, xb


@njit(cache=True)
def crack_depth_at(kind, par, npar, gx, gy, gn, crack, xb):
    """The tension crack's depth (m) on a surface whose mass ends at xb (`surface_ends`):
    ``crack``, or the surface's depth below the ground at xb where it is shallower by more
    than the ends' tolerance (1e-6 m)."""
    depth = _interp(xb, gx, gy, gn) - _surface_y(kind, par, npar, xb)
    return crack if depth > crack - 1e-6 else depth


@njit(cache=True)
def _layer_at(x, y, tx, ty, tn, nlayer):
    """Index of the lowest layer whose top lies at or above (x, y); 0 if none."""
    k = 0
    for j in range(nlayer):
        if y <= _interp(x, tx[j], ty[j], tn[j]):
            k = j
    return k


@njit(cache=True)
def _column_weight(x, yb, gx, gy, gn, tx, ty, tn, nlayer, gamma):
    """Weight per unit width of the soil column from yb up to the ground at x (N/m²)."""
    g = _interp(x, gx, gy, gn)
    w = 0.0
    for k in range(nlayer):
        hi = min(g, _interp(x, tx[k], ty[k], tn[k]))
        lo = yb
        for j in range(k + 1, nlayer):
            lo = max(lo, _interp(x, tx[j], ty[j], tn[j]))
        if hi > lo:
            w += gamma[k] * (hi - lo)
    return w


@njit(cache=True)
def _add_breaks(xs, m, xp, n, xa, xb):
    """Append the points of xp[:n] strictly inside (xa, xb) to xs[m:]; new count."""
    for i in range(n):
        if xa < xp[i] < xb and m < xs.size:
            xs[m] = xp[i]
            m += 1
    return m


@njit(cache=True)
def _add_crossings(xs, m, kind, par, npar, lx, ly, ln):
    """Append the x where the surface crosses the line (lx, ly)[:ln] between sorted xs[:m]."""
    out = m
    for i in range(m - 1):
        a, b = xs[i], xs[i + 1]
        da = _surface_y(kind, par, npar, a) - _interp(a, lx, ly, ln)
        db = _surface_y(kind, par, npar, b) - _interp(b, lx, ly, ln)
        if da * db < 0.0 and out < xs.size:
            for _ in range(60):
                c = 0.5 * (a + b)
                dc = _surface_y(kind, par, npar, c) - _interp(c, lx, ly, ln)
                if (dc < 0.0) == (da < 0.0):
                    a = c
                else:
                    b = c
            xs[out] = 0.5 * (a + b)
            out += 1
    return out


@njit(cache=True)
def _dedupe_sorted(xs, m, eps):
    """Sort xs[:m] in place and drop points closer than eps to their predecessor; new count.

    An insertion sort: m is a few dozen points, mostly in order, and np.sort would compile
    a general sort (and a slice assignment its shape error) into every first run."""
    for i in range(1, m):
        v = xs[i]
        j = i - 1
        while j >= 0 and xs[j] > v:
            xs[j + 1] = xs[j]
            j -= 1
        xs[j + 1] = v
    k = 1
    for i in range(1, m):
        if xs[i] - xs[k - 1] > eps:
            xs[k] = xs[i]
            k += 1
    return k


@njit(cache=True)
def build_slices(kind, par, npar, gx, gy, gn, tx, ty, tn, nlayer, gamma, coh, tphi,
                 wx, wy, wn, gw, base, crack, zw, nslice):
    """Slice a surface: boundaries, then per-slice W, alpha, l, c, tan(phi), U, base midpoint,
    and the thrust of the water ``zw`` (m) deep in the tension crack.

    Boundaries are ``nslice`` equal base arcs (circles) or widths (polylines) between the
    ends plus every ground, layer-top,
    water-table and polyline vertex inside, plus the surface's crossings of the layer tops and
    water table. Returns ``(nb, xs, w, alpha, length, c, tp, u, xm, ym, pw, yq)`` with nb
    boundaries (nb - 1 slices; nb = 0 if the geometry is invalid), arrays sized to the
    scratch capacity, ``pw = gw zw^2 / 2`` (N/m) and its height ``yq`` (m), zw / 3 above the
    crack's foot (module docstring). For a circle, w includes the circular segment between
    the arc and the chord base.
    """
    cap = nslice + 1 + 3 * (gn + tn.sum() + wn + npar) + 8
    xs = np.empty(cap)
    ns = cap - 1
    w, alpha, length = np.zeros(ns), np.zeros(ns), np.zeros(ns)
    c, tp, u = np.zeros(ns), np.zeros(ns), np.zeros(ns)
    xm, ym = np.zeros(ns), np.zeros(ns)
    xa, xb = surface_ends(kind, par, npar, gx, gy, gn, base, crack)
    if not xa == xa:
        return 0, xs, w, alpha, length, c, tp, u, xm, ym, 0.0, 0.0
    if crack > 0.0:  # the crack's depth on this surface: shallower where it is shallower
        zc = crack_depth_at(kind, par, npar, gx, gy, gn, crack, xb)
        zw, crack = zw * zc / crack, zc
    pw = 0.5 * gw * zw * zw
    yq = _interp(xb, gx, gy, gn) - crack + zw / 3.0
    if kind == 0:  # equal base arcs: finer in x where the base is steep
        ta = math.asin(max(-1.0, min(1.0, (xa - par[0]) / par[2])))
        tb = math.asin(max(-1.0, min(1.0, (xb - par[0]) / par[2])))
        for i in range(nslice + 1):
            xs[i] = par[0] + par[2] * math.sin(ta + (tb - ta) * i / nslice)
        xs[0], xs[nslice] = xa, xb
    else:
        for i in range(nslice + 1):
            xs[i] = xa + (xb - xa) * i / nslice
    m = nslice + 1
    m = _add_breaks(xs, m, gx, gn, xa, xb)
    for k in range(nlayer):
        m = _add_breaks(xs, m, tx[k], tn[k], xa, xb)
    m = _add_breaks(xs, m, wx, wn, xa, xb)
    if kind == 1:
        m = _add_breaks(xs, m, par[0:npar:2], npar // 2, xa, xb)
    eps = 1e-7 * (xb - xa)
    m = _dedupe_sorted(xs, m, eps)
    for k in range(1, nlayer):
        m = _add_crossings(xs, m, kind, par, npar, tx[k], ty[k], tn[k])
    if wn > 1:
        m = _add_crossings(xs, m, kind, par, npar, wx, wy, wn)
    m = _dedupe_sorted(xs, m, eps)
    for i in range(m - 1):
        xl, xr = xs[i], xs[i + 1]
        yl = _surface_y(kind, par, npar, xl)
        yr = _surface_y(kind, par, npar, xr)
        if i == 0:
            yl = _interp(xl, gx, gy, gn)
        if i == m - 2:
            yr = _interp(xr, gx, gy, gn) - crack
        b = xr - xl
        alpha[i] = math.atan2(yr - yl, b)
        length[i] = math.hypot(b, yr - yl)
        xm[i] = 0.5 * (xl + xr)
        ym[i] = 0.5 * (yl + yr)
        w[i] = 0.5 * b * (_column_weight(xl, yl, gx, gy, gn, tx, ty, tn, nlayer, gamma)
                          + _column_weight(xr, yr, gx, gy, gn, tx, ty, tn, nlayer, gamma))
        if ym[i] > _interp(xm[i], gx, gy, gn):
            continue  # base above the ground: no soil, no strength
        k = _layer_at(xm[i], ym[i] + 1e-9, tx, ty, tn, nlayer)
        if kind == 0:  # the circular segment between the arc and the chord
            half = min(0.5 * length[i] / par[2], 1.0)
            theta = 2.0 * math.asin(half)
            w[i] += gamma[k] * 0.5 * par[2] ** 2 * (theta - math.sin(theta))
        c[i] = coh[k]
        tp[i] = tphi[k]
        if wn > 1:
            u[i] = gw * max(_interp(xm[i], wx, wy, wn) - ym[i], 0.0) * length[i]
    return m, xs, w, alpha, length, c, tp, u, xm, ym, pw, yq


@njit(cache=True)
def _march(F, lam, fb, ordinary, n, w, alpha, length, c, tp, u, xm, ym, ox, oy, pw, yq):
    """One pass over the slices at trial (F, lambda), the crack's water thrust pw (N/m) at
    height yq (m) on the crest-most slice.

    Returns ``(e_n, a_mom, b_mom, h_res, h_drv, min_np, min_e, min_m)``: the crest-side
    interslice force left over (N/m, 0 at force equilibrium); the moment about (ox, oy) of
    weights and base normals (a_mom) and of the unit-F shear strengths (b_mom), so that moment
    equilibrium is ``a_mom + b_mom / F = 0``; the horizontal shear strength ``h_res`` and
    driving ``h_drv`` so that force equilibrium is ``h_res / F = h_drv``; and the smallest N',
    interslice E and m-value. ``ordinary`` uses N' = W cos(a) + qx sin(a) - U (Fellenius).
    The thrust enters the crest-most slice as an external horizontal force qx = -pw: in its
    horizontal balance (E_n), through X_n = lambda f E_n in its vertical one (in its normal
    one for ``ordinary``), in ``h_drv`` and, by its arm yq - oy, in ``a_mom``.
    """
    e = 0.0
    a_mom, b_mom, h_res, h_drv = 0.0, 0.0, 0.0, 0.0
    min_np, min_e, min_m = np.inf, np.inf, np.inf
    for i in range(n):
        sa, ca = math.sin(alpha[i]), math.cos(alpha[i])
        lr = lam * fb[i + 1]
        cl = c[i] * length[i]
        qx = -pw if i == n - 1 else 0.0
        if ordinary:
            npr = w[i] * ca - u[i] + qx * sa
            mval = ca
        else:
            d = (tp[i] * sa / F + ca) - lr * (tp[i] * ca / F - sa)
            mval = d / math.sqrt(1.0 + lr * lr)
            npr = (lr * e - lam * fb[i] * e + w[i] + cl * (lr * ca - sa) / F
                   - u[i] * (lr * sa + ca) + lr * qx) / d
        res = cl + npr * tp[i]
        nn = npr + u[i]
        e = e + res * ca / F - nn * sa + qx
        h_res += res * ca
        h_drv += nn * sa - qx
        rx, ry = xm[i] - ox, ym[i] - oy
        a_mom += rx * (nn * ca) - ry * (-nn * sa) - rx * w[i] - (yq - oy) * qx
        b_mom += rx * (res * sa) - ry * (res * ca)
        min_np = min(min_np, npr)
        min_m = min(min_m, mval)
        if i < n - 1:
            min_e = min(min_e, e)
    return e, a_mom, b_mom, h_res, h_drv, min_np, min_e, min_m


@njit(cache=True)
def _fixed_point(moment, F, n, w, alpha, length, c, tp, u, xm, ym, ox, oy, pw, yq, tol,
                 maxit):
    """Bishop (moment) or Janbu (force) iteration at lambda = 0: (F, converged)."""
    fb = np.zeros(n + 1)
    for _ in range(maxit):
        r = _march(F, 0.0, fb, False, n, w, alpha, length, c, tp, u, xm, ym, ox, oy, pw, yq)
        if moment:
            if r[1] >= 0.0:
                return np.nan, False
            fnew = -r[2] / r[1]
        else:
            if r[4] <= 0.0:
                return np.nan, False
            fnew = r[3] / r[4]
        if not (0.0 < fnew < _F_MAX):
            return np.nan, False
        if abs(fnew - F) <= tol * fnew:
            return fnew, True
        F = fnew
    return F, False


@njit(cache=True)
def _residuals(F, lam, fb, n, w, alpha, length, c, tp, u, xm, ym, ox, oy, pw, yq, wsum, lref):
    """Force residual E_n / sum(W) and moment residual M / (sum(W) * lref) at (F, lambda)."""
    r = _march(F, lam, fb, False, n, w, alpha, length, c, tp, u, xm, ym, ox, oy, pw, yq)
    return r[0] / wsum, (r[1] + r[2] / F) / (wsum * lref)


@njit(cache=True)
def _newton_fl(F, fb, n, w, alpha, length, c, tp, u, xm, ym, ox, oy, pw, yq, tol, maxit,
               lam_max):
    """Solve force and moment equilibrium for (F, lambda) by damped Newton: (F, lam, ok, conv)."""
    wsum = max(w[:n].sum(), 1e-12)
    lref = max(xm[n - 1] - xm[0], 1e-6)
    lam = 0.0
    h = 1e-7
    for _ in range(maxit):
        r1, r2 = _residuals(F, lam, fb, n, w, alpha, length, c, tp, u, xm, ym, ox, oy, pw, yq,
                            wsum, lref)
        a1, a2 = _residuals(F * (1 + h), lam, fb, n, w, alpha, length, c, tp, u, xm, ym, ox, oy,
                            pw, yq, wsum, lref)
        b1, b2 = _residuals(F, lam + h, fb, n, w, alpha, length, c, tp, u, xm, ym, ox, oy,
                            pw, yq, wsum, lref)
        j11, j21 = (a1 - r1) / (F * h), (a2 - r2) / (F * h)
        j12, j22 = (b1 - r1) / h, (b2 - r2) / h
        det = j11 * j22 - j12 * j21
        if det == 0.0 or not det == det:
            return F, lam, False, False
        df = -(j22 * r1 - j12 * r2) / det
        dl = -(-j21 * r1 + j11 * r2) / det
        scale = 1.0
        if abs(df) > 0.3 * F:
            scale = min(scale, 0.3 * F / abs(df))
        if abs(dl) > 0.25:
            scale = min(scale, 0.25 / abs(dl))
        F += scale * df
        lam += scale * dl
        if not (0.0 < F < _F_MAX) or abs(lam) > lam_max:
            return F, lam, False, False
        if scale == 1.0 and abs(df) <= tol * F and abs(dl) <= tol:
            return F, lam, True, True
    return F, lam, True, False


@njit(cache=True)
def _janbu_f0(n, xs, alpha, c, tp, ym, length):
    """Janbu's correction factor f0 = 1 + b1 (d/L - 1.4 (d/L)^2) (Janbu 1973)."""
    x0, x1 = xs[0], xs[n]
    y0 = ym[0] - 0.5 * length[0] * math.sin(alpha[0])
    y1 = ym[n - 1] + 0.5 * length[n - 1] * math.sin(alpha[n - 1])
    chord = math.hypot(x1 - x0, y1 - y0)
    d = 0.0
    for i in range(n):
        px, py = 0.5 * (xs[i] + xs[i + 1]), ym[i]
        dist = abs((x1 - x0) * (py - y0) - (y1 - y0) * (px - x0)) / chord
        d = max(d, dist)
    any_c, any_phi = False, False
    for i in range(n):
        any_c = any_c or c[i] > 0.0
        any_phi = any_phi or tp[i] > 0.0
    b1 = 0.5 if (any_c and any_phi) else (0.69 if any_c else 0.31)
    r = d / chord
    return 1.0 + b1 * (r - 1.4 * r * r)


@njit(cache=True)
def moment_centre(kind, par, n, xs, ym):
    """Point the moment methods take moments about: the circle's centre, or for a polyline
    the centre of the circle through its two ends and its mid-slice base point."""
    if kind == 0:
        return par[0], par[1]
    ax, ay = xs[0], ym[0]
    bx, by = xs[n], ym[n - 1]
    k = n // 2
    cx_, cy_ = 0.5 * (xs[k] + xs[k + 1]), ym[k]
    d = 2.0 * (ax * (by - cy_) + bx * (cy_ - ay) + cx_ * (ay - by))
    span = max(bx - ax, 1e-6)
    if abs(d) > 1e-6 * span * span:
        ux = ((ax * ax + ay * ay) * (by - cy_) + (bx * bx + by * by) * (cy_ - ay)
              + (cx_ * cx_ + cy_ * cy_) * (ay - by)) / d
        uy = ((ax * ax + ay * ay) * (cx_ - bx) + (bx * bx + by * by) * (ax - cx_)
              + (cx_ * cx_ + cy_ * cy_) * (bx - ax)) / d
        if uy > max(ay, by):
            return ux, uy
    return 0.5 * (ax + bx), max(ay, by) + 10.0 * span


@njit(cache=True)
def solve_surface(kind, par, npar, gx, gy, gn, tx, ty, tn, nlayer, gamma, coh, tphi,
                  wx, wy, wn, gw, base, crack, zw, nslice, method, ftype, tol, maxit, lam_max):
    """FS of one surface by one method: ``(fs, flags, lam)``; fs is the raw value (see flags).

    ORDINARY: N' = W cos(a) - U (the crack's water thrust resolved in the crest-most slice's
    N'), moment equilibrium about the centre (closed form).
    BISHOP: lambda = 0, vertical slice equilibrium, moment equilibrium (fixed point).
    JANBU: lambda = 0, vertical slice equilibrium, horizontal force equilibrium, times f0.
    SPENCER / MORGENSTERN_PRICE: force and moment equilibrium, X = lambda f(x) E, f = 1
    (Spencer, M-P constant) or sin(pi (x - x_toe) / (x_crest - x_toe)) (M-P half-sine).
    Every method takes the water ``zw`` (m) deep in the tension crack (module docstring).
    """
    nb, xs, w, alpha, length, c, tp, u, xm, ym, pw, yq = build_slices(
        kind, par, npar, gx, gy, gn, tx, ty, tn, nlayer, gamma, coh, tphi, wx, wy, wn, gw,
        base, crack, zw, nslice)
    if nb < 3:
        return np.nan, GEOMETRY, np.nan
    n = nb - 1
    ox, oy = moment_centre(kind, par, n, xs, ym)
    fb = np.ones(n + 1)
    if method == MORGENSTERN_PRICE and ftype == F_HALF_SINE:
        for i in range(n + 1):
            fb[i] = math.sin(math.pi * (xs[i] - xs[0]) / (xs[n] - xs[0]))
    lam = 0.0
    flags = 0
    r0 = _march(1.0, 0.0, fb, True, n, w, alpha, length, c, tp, u, xm, ym, ox, oy, pw, yq)
    if r0[1] >= 0.0:
        return np.nan, NO_SOLUTION, np.nan
    fs = -r0[2] / r0[1]
    if method == ORDINARY:
        conv = True
    elif method == BISHOP:
        fs, conv = _fixed_point(True, max(fs, 0.1), n, w, alpha, length, c, tp, u, xm, ym,
                                ox, oy, pw, yq, tol, maxit)
    elif method == JANBU:
        fs, conv = _fixed_point(False, max(fs, 0.1), n, w, alpha, length, c, tp, u, xm, ym,
                                ox, oy, pw, yq, tol, maxit)
    else:
        fs0, _ = _fixed_point(True, max(fs, 0.1), n, w, alpha, length, c, tp, u, xm, ym,
                              ox, oy, pw, yq, tol, maxit)
        if not fs0 == fs0:
            fs0 = max(fs, 0.1)
        fs, lam, ok, conv = _newton_fl(fs0, fb, n, w, alpha, length, c, tp, u, xm, ym, ox, oy,
                                       pw, yq, tol, maxit, lam_max)
        if not ok:
            return np.nan, NO_SOLUTION, lam
    if not fs == fs or not (0.0 < fs < _F_MAX):
        return np.nan, NO_SOLUTION, lam
    if not conv:
        flags |= NO_CONVERGENCE
    r = _march(fs, lam, fb, method == ORDINARY, n, w, alpha, length, c, tp, u, xm, ym, ox, oy,
               pw, yq)
    if method != ORDINARY and r[7] <= 0.2:
        flags |= M_ALPHA
    if r[5] < 0.0:
        flags |= NEGATIVE_NORMAL
    if method >= SPENCER and r[6] < 0.0:
        flags |= INTERSLICE_TENSION
    if method == JANBU:
        fs *= _janbu_f0(n, xs, alpha, c, tp, ym, length)
    return fs, flags, lam


@njit(cache=True, parallel=True)
def _solve_parallel(kind, par, npar, *scene):
    """`solve_surface` over S surfaces (kind (S,), par (S, P), npar (S,)) on the Numba
    threads, `scene` the rest of its arguments: fs, flags, lam (S,)."""
    s = kind.size
    fs, flags, lam = np.empty(s), np.empty(s, np.int64), np.empty(s)
    for i in prange(s):
        fs[i], flags[i], lam[i] = solve_surface(kind[i], par[i], npar[i], *scene)
    return fs, flags, lam


@njit(cache=True)
def _solve_serial(kind, par, npar, *scene):
    """`_solve_parallel` on one thread: the same bits (the surfaces are independent), a
    third less to compile. Its own function: Numba's cache keys a function by its name,
    not by its `parallel` flag."""
    s = kind.size
    fs, flags, lam = np.empty(s), np.empty(s, np.int64), np.empty(s)
    for i in range(s):
        fs[i], flags[i], lam[i] = solve_surface(kind[i], par[i], npar[i], *scene)
    return fs, flags, lam


def solve_many(*args):
    """`_solve_parallel`, or `_solve_serial` where this process may use one Numba thread now
    (`geoslope.thread_budget`): a first run compiles only the one it runs."""
    return (_solve_parallel if geoslope.thread_budget() > 1 else _solve_serial)(*args)
