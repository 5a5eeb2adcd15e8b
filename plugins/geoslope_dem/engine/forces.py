"""Contact forces: linear springs, Coulomb friction, PFC contact bonds, segment walls.

Conventions (geoslope's, docs/method.md §1): for pair k = (a, b), a < b, the unit
normal n points from a to b, t = (-n_y, n_x); ``fn[k] > 0`` is compression and
``fs[k]`` is the shear force on b along t, so the force on b is ``fn n + fs t``
(compression pushes b away from a) and the force on a its opposite.

Contact stiffnesses are the particle stiffnesses in series (the paper's Eq. 1–2):
``Kn = kn_a kn_b / (kn_a + kn_b)``, likewise Ks and the particle–wall pair.
The shear force is incremental: ``fs -= Ks * v_t * dt`` with v_t the sliding
velocity of b's contact point relative to a's along t.

A bond (PFC contact bond) carries tension up to ``nbs`` and shear up to
``sbs + bond_mu * max(fn, 0)`` (N; ``bond_mu = 0``, the default, is the plain PFC
contact bond, ``bond_mu > 0`` adds Coulomb friction to the bond's shear strength
as PFC's parallel bonds do); when ``-fn >= nbs`` or ``|fs|`` reaches the shear
strength it breaks for good and the pair becomes a frictional contact,
``|fs| <= mu fn`` and no tension. The friction coefficients are the particles' own
(``mu_p``, ``mur_p``, one per particle, e.g. per soil layer): a pair takes the smaller of
its two particles' (between layers, the weaker one's).

Rolling resistance (elastic–plastic, "type C" of Ai et al. 2011; Iwashita & Oda 1998),
at every touching or bonded particle pair: moments are counter-clockwise positive;
``mr[k]`` is the moment on b (N m), a receives ``-mr[k]``. With R̄ = r_a r_b / (r_a + r_b)
(m) and the contact's series shear stiffness Ks, the rolling stiffness is
``Kr = Ks R̄²`` (N m/rad) and ``mr -= Kr (w_b - w_a) dt`` (incremental relative
rotation), capped at ``|mr| <= mu_r R̄ max(fn, 0)``: it opposes the relative rolling and
vanishes in tension and once the disks part. It is damped like every moment, by the
local damping of the integrator; particle–wall contacts have none. ``mu_r = 0`` skips it.

Parallel and race-free: `pair_forces` updates each contact alone (``prange`` over
contacts) and stores its force, as `wall_forces` (serial: few pairs) does; `gather` then
sums a particle's contacts in the order of the lists (`geoslope_dem.engine.contacts`), the
order the serial loop used, so that results are bit-identical for any number of threads.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from geoslope_dem.engine.contacts import to_segment

# layout of the physics parameter vector `prm` shared by the kernels; the particle and
# rolling friction are per particle (`pair_forces`), not in it
KN, KS, KN_WALL, KS_WALL, MU_WALL, DAMP, DT, GX, GY, BOND_MU = range(10)
N_PRM = 10


@njit(cache=True, inline="always")
def _frame(dx, dy, d):
    """Unit normal n = (dx, dy) / d and tangent t = (-n_y, n_x)."""
    nx = dx / d
    ny = dy / d
    return nx, ny, -ny, nx


@njit(cache=True, inline="always")
def _clamp(value, cap):
    """`value` limited to [-cap, cap] (cap >= 0)."""
    if abs(value) > cap:
        return cap if value > 0.0 else -cap
    return value


@njit(parallel=True, cache=True)
def pair_forces(x, v, w, rad, mu_p, mur_p, rolling, pi, pj, fn, fs, mr, bonded, nbs, sbs, prm,
                cf):
    """Update the pair forces and store each pair's force on pj in `cf` (P, 2) (N).

    Parameters
    ----------
    x, v : (N, 2) positions (m) and velocities (m/s). w : (N,) spins (rad/s), CCW > 0.
    rad : (N,) radii (m). mu_p, mur_p : (N,) particle friction μp and rolling friction
    μ_r of each particle; a pair uses the smaller of its two. rolling : some μ_r > 0
    (else the rolling moments are skipped). pi, pj : (P,) pairs.
    fn, fs : (P,) forces (N), updated.
    mr : (P,) rolling moment on pj (N m, CCW > 0; -mr on pi), updated.
    bonded : (P,) bool, updated (bonds only break). nbs, sbs : (P,) strengths (N).
    prm : physics parameters (see `KN` ...).

    Returns
    -------
    int : number of bonds broken in this call.
    """
    kn = prm[KN] * prm[KN] / (2.0 * prm[KN])
    ks = prm[KS] * prm[KS] / (2.0 * prm[KS])
    bond_mu = prm[BOND_MU]
    dt = prm[DT]
    broken = 0
    for k in prange(pi.shape[0]):
        a = pi[k]
        b = pj[k]
        dx = x[b, 0] - x[a, 0]
        dy = x[b, 1] - x[a, 1]
        d = np.sqrt(dx * dx + dy * dy)
        ov = rad[a] + rad[b] - d
        if ov <= 0.0 and not bonded[k]:
            fn[k] = 0.0
            fs[k] = 0.0
            mr[k] = 0.0
            cf[k, 0] = 0.0
            cf[k, 1] = 0.0
            continue
        nx, ny, tx, ty = _frame(dx, dy, d)
        fnk = kn * ov
        vt = ((v[b, 0] - v[a, 0]) * tx + (v[b, 1] - v[a, 1]) * ty
              - w[b] * rad[b] - w[a] * rad[a])
        fsk = fs[k] - ks * vt * dt
        if bonded[k] and (-fnk >= nbs[k] or abs(fsk) >= sbs[k] + bond_mu * max(fnk, 0.0)):
            bonded[k] = False
            broken += 1
        if not bonded[k]:
            if ov <= 0.0:
                fnk = 0.0
                fsk = 0.0
            else:
                fsk = _clamp(fsk, min(mu_p[a], mu_p[b]) * fnk)
        fn[k] = fnk
        fs[k] = fsk
        cf[k, 0] = fnk * nx + fsk * tx
        cf[k, 1] = fnk * ny + fsk * ty
        mu_r = min(mur_p[a], mur_p[b]) if rolling else 0.0
        if mu_r > 0.0:
            rbar = rad[a] * rad[b] / (rad[a] + rad[b])
            mrk = mr[k] - ks * rbar * rbar * (w[b] - w[a]) * dt
            mr[k] = _clamp(mrk, mu_r * rbar * max(fnk, 0.0))
    return broken


@njit(cache=True)
def wall_forces(x, v, w, rad, seg, wvel, wp, wq, fsw, fwall, prm):
    """Update the particle–wall forces of the listed pairs; walls are rigid line segments.

    Parameters
    ----------
    seg : (W, 2, 2) wall end points (m). wvel : (W, 2) wall velocities (m/s), for the
        sliding velocity. wp, wq : (Q,) candidate particle–wall pairs
        (`geoslope_dem.engine.contacts.wall_pairs`). fsw : (N, W) shear force on each particle
        from each wall along t = (-n_y, n_x), n from the particle to the wall (N), updated.
    fwall : (N, W, 2) force each wall exerts on each particle (N), overwritten for the
        listed pairs. Other arrays as in `pair_forces`.
    """
    kn = prm[KN] * prm[KN_WALL] / (prm[KN] + prm[KN_WALL])
    ks = prm[KS] * prm[KS_WALL] / (prm[KS] + prm[KS_WALL])
    mu = prm[MU_WALL]
    dt = prm[DT]
    for c in range(wp.shape[0]):  # few pairs: serial, one barrier less per step
        a = wp[c]
        q = wq[c]
        dx, dy = to_segment(x[a, 0], x[a, 1], seg[q])
        d = np.sqrt(dx * dx + dy * dy)
        ov = rad[a] - d
        if ov <= 0.0:
            fsw[a, q] = 0.0
            fwall[a, q, 0] = 0.0
            fwall[a, q, 1] = 0.0
            continue
        nx, ny, tx, ty = _frame(dx, dy, d)
        fnk = kn * ov
        vt = (v[a, 0] - wvel[q, 0]) * tx + (v[a, 1] - wvel[q, 1]) * ty + w[a] * rad[a]
        fsk = _clamp(fsw[a, q] - ks * vt * dt, mu * fnk)
        fsw[a, q] = fsk
        fwall[a, q, 0] = -fnk * nx + fsk * tx
        fwall[a, q, 1] = -fnk * ny + fsk * ty


@njit(cache=True, inline="always")
def gather(a, rad, fs, mr, cf, ptr, idx, sign, wq, wptr, fsw, fwall, rolling):
    """Force (fx, fy) (N) and moment (N m) on particle a from its pairs and walls.

    ptr, idx, sign : its contacts (`geoslope_dem.engine.contacts.contact_csr`). rolling : add the
    rolling moments ``mr``. Other arrays as in `pair_forces` and `wall_forces`.
    """
    fx = 0.0
    fy = 0.0
    m = 0.0
    r = rad[a]
    for p in range(ptr[a], ptr[a + 1]):
        k = idx[p]
        s = sign[p]  # x + (-1 * y) is x - y exactly: sums as with a branch on the side
        fx += s * cf[k, 0]
        fy += s * cf[k, 1]
        m -= r * fs[k]
        if rolling:
            m += s * mr[k]
    for c in range(wptr[a], wptr[a + 1]):
        q = wq[c]
        fx += fwall[a, q, 0]
        fy += fwall[a, q, 1]
        m += r * fsw[a, q]
    return fx, fy, m
