"""Time stepping: leapfrog (central differences) with PFC local non-viscous damping.

One step: positions ``x += v dt`` and wall end points ``+= wall velocity dt``; rebuild
the Verlet list if a particle's displacement plus the largest wall displacement since
the last build exceeds skin/2; forces at the new positions; velocities
``v += (F - damp |F| sign(v)) / m dt`` with F including gravity (same for spins).
Forces are therefore always those of the current positions.

Each step is two parallel sweeps: one over the contacts (`geoslope_dem.engine.forces`), one
over the particles that gathers their forces, accelerates them and drifts them for the
next step. The arrays are those of `geoslope_dem.engine.contacts` (internal order).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from geoslope_dem.engine.contacts import build_lists
from geoslope_dem.engine.forces import (
    DAMP,
    DT,
    GX,
    GY,
    KN,
    KN_WALL,
    KS,
    KS_WALL,
    gather,
    pair_forces,
    wall_forces,
)


def critical_dt(mass: np.ndarray, prm: np.ndarray) -> float:
    """``sqrt(m_min / k_max)`` (s), k_max the largest particle or wall stiffness (N/m)."""
    k = max(prm[KN], prm[KS], prm[KN_WALL], prm[KS_WALL])
    return float(np.sqrt(mass.min() / k))


@njit(cache=True, inline="always")
def _drift(a, x, v, free, dt, x_build):
    """Drift particle a; returns its squared displacement since the list build (m²)."""
    if free[a]:
        x[a, 0] += v[a, 0] * dt
        x[a, 1] += v[a, 1] * dt
    dx = x[a, 0] - x_build[a, 0]
    dy = x[a, 1] - x_build[a, 1]
    return dx * dx + dy * dy


@njit(parallel=True, cache=True)
def _move(x, v, free, dt, x_build):
    """Drift all positions; returns the largest squared displacement since the build (m²)."""
    dmax = 0.0
    for a in prange(x.shape[0]):
        dmax = max(dmax, _drift(a, x, v, free, dt, x_build))
    return dmax


@njit(cache=True, inline="always")
def _damped(force, vel, damp):
    """Local damping: ``F - damp |F| sign(v)``."""
    # sign(v) as a select, not a branch: the sign of v is random, a branch mispredicts; times
    # ±1 or 0 is exact, so the result is the branch's to the bit
    return force - damp * abs(force) * np.sign(vel)


@njit(parallel=True, cache=True)
def _advance(x, v, w, rad, mass, inertia, free, x_build, pairs, csr, walls, cf, fsw, fwall,
             prm, f, mom, drift, rolling):
    """Gather each particle's force into f, mom, accelerate it and, if `drift`, drift it;
    `rolling`: add the pairs' rolling moments.

    Returns the largest squared displacement since the list build (m², 0 without drift).
    """
    fs, mr = pairs[3], pairs[4]
    ptr, idx, sign = csr[0], csr[1], csr[2]
    wq, wptr = walls[1], walls[2]
    dt = prm[DT]
    damp = prm[DAMP]
    dmax = 0.0
    for a in prange(x.shape[0]):
        fx, fy, m = gather(a, rad, fs, mr, cf, ptr, idx, sign, wq, wptr, fsw, fwall, rolling)
        f[a, 0] = fx
        f[a, 1] = fy
        mom[a] = m
        if free[a]:
            fx = fx + mass[a] * prm[GX]
            fy = fy + mass[a] * prm[GY]
            v[a, 0] += _damped(fx, v[a, 0], damp) / mass[a] * dt
            v[a, 1] += _damped(fy, v[a, 1], damp) / mass[a] * dt
            w[a] += _damped(m, w[a], damp) / inertia[a] * dt
        else:
            v[a, 0] = 0.0
            v[a, 1] = 0.0
            w[a] = 0.0
        if drift:
            dmax = max(dmax, _drift(a, x, v, free, dt, x_build))
    return dmax


@njit(cache=True)
def _copy_into(dst, src):
    """``dst[...] = src`` for arrays of one shape, element by element: a slice assignment
    would compile its broadcast shape error (string formatting) into every first run."""
    for i in np.ndindex(dst.shape):
        dst[i] = src[i]


@njit(cache=True)
def run_steps(nsteps, x, v, w, rad, mass, inertia, free, mu, mur, ext, x_build, seg_build,
              skin, pairs, csr, walls, cf, seg, wvel, fsw, fwall, prm, f, mom):
    """Advance `nsteps` steps in place (internal order, `geoslope_dem.engine.contacts`).

    Parameters
    ----------
    nsteps : int. x, v (N, 2), w (N,): state, updated. rad, mass, inertia (N,).
    free : (N,) bool, particles that move. mu, mur : (N,) particle and rolling friction
        of each particle (`pair_forces`). ext : (N,) external ids. x_build : (N, 2)
        positions and seg_build : (W, 2, 2) wall end points at the last list build,
        updated. skin : Verlet skin (m).
    pairs, csr, walls : the lists and the pair history of `build_lists`. cf : (P, 2) work
        array, the pair forces.
    seg, wvel, fsw, fwall : walls, their velocities, shear history and forces (see
        `wall_forces`); seg is moved by wvel.
    prm : physics parameters.
    f, mom : (N, 2), (N,): on return the contact + wall forces (N) and moments (N m) of
        the last step.

    Returns
    -------
    pairs, csr, walls, cf : the (possibly rebuilt) lists. broken : int, bonds broken.
    rebuilds : int, list rebuilds.
    """
    broken = 0
    rebuilds = 0
    dt = prm[DT]
    rolling = mur.shape[0] > 0 and mur.max() > 0.0
    wspeed = 0.0
    for q in range(wvel.shape[0]):
        wspeed = max(wspeed, np.sqrt(wvel[q, 0] ** 2 + wvel[q, 1] ** 2))
    wshift = 0.0  # largest wall displacement since the list build (m); walls translate
    for q in range(seg.shape[0]):
        wshift = max(wshift, np.sqrt((seg[q, 0, 0] - seg_build[q, 0, 0]) ** 2
                                     + (seg[q, 0, 1] - seg_build[q, 0, 1]) ** 2))
    dmax = _move(x, v, free, dt, x_build) if nsteps > 0 else 0.0
    for step in range(nsteps):
        if wspeed > 0.0:
            for q in range(seg.shape[0]):
                for e in range(2):
                    seg[q, e, 0] += wvel[q, 0] * dt
                    seg[q, e, 1] += wvel[q, 1] * dt
            wshift += wspeed * dt
        if 4.0 * (np.sqrt(dmax) + wshift) ** 2 > skin * skin:
            pairs, csr, walls = build_lists(x, rad, ext, seg, skin, (
                pairs[0], pairs[1], pairs[3], pairs[4], pairs[5], pairs[6], pairs[7]))
            cf = np.empty((pairs[0].shape[0], 2))
            _copy_into(x_build, x)
            _copy_into(seg_build, seg)
            wshift = 0.0
            rebuilds += 1
        # arrays passed one by one: numba 0.68 can lose prange writes to tuple members
        broken += pair_forces(x, v, w, rad, mu, mur, rolling, pairs[0], pairs[1], pairs[2],
                              pairs[3], pairs[4], pairs[5], pairs[6], pairs[7], prm, cf)
        wall_forces(x, v, w, rad, seg, wvel, walls[0], walls[1], fsw, fwall, prm)
        dmax = _advance(x, v, w, rad, mass, inertia, free, x_build, pairs, csr, walls, cf,
                        fsw, fwall, prm, f, mom, step + 1 < nsteps, rolling)
    return pairs, csr, walls, cf, broken, rebuilds


@njit(cache=True)
def diagnostics(x, v, w, rad, mass, inertia, free, pi, pj, fn, fs, f, prm):
    """Equilibrium and stability measures of the current step.

    Returns
    -------
    ratio : mean |unbalanced force| over free particles / mean |contact force| over
        touching pairs (inf without contacts). ke : kinetic energy (J).
    max_overlap : largest pair overlap / smaller radius. max_speed : (m/s).
    """
    unbal = 0.0
    nfree = 0
    ke = 0.0
    vmax = 0.0
    for a in range(x.shape[0]):
        speed2 = v[a, 0] * v[a, 0] + v[a, 1] * v[a, 1]
        ke += 0.5 * mass[a] * speed2 + 0.5 * inertia[a] * w[a] * w[a]
        vmax = max(vmax, speed2)
        if free[a]:
            fx = f[a, 0] + mass[a] * prm[GX]
            fy = f[a, 1] + mass[a] * prm[GY]
            unbal += np.sqrt(fx * fx + fy * fy)
            nfree += 1
    fsum = 0.0
    nc = 0
    ovmax = 0.0
    for k in range(pi.shape[0]):
        if fn[k] != 0.0 or fs[k] != 0.0:
            fsum += np.sqrt(fn[k] * fn[k] + fs[k] * fs[k])
            nc += 1
        a = pi[k]
        b = pj[k]
        d = np.sqrt((x[b, 0] - x[a, 0]) ** 2 + (x[b, 1] - x[a, 1]) ** 2)
        ovmax = max(ovmax, (rad[a] + rad[b] - d) / min(rad[a], rad[b]))
    ratio = np.inf
    if nc > 0 and fsum > 0.0:
        ratio = (unbal / max(nfree, 1)) / (fsum / nc)
    return ratio, ke, ovmax, np.sqrt(vmax)
