"""Contact-bond strengths from the macro cohesion (docs/method.md §1).

The paper's bond strength ("6 kPa") has no consistent unit, so geoslope derives
it from the cohesion c: NBS = SBS = c · thickness · ℓ, with ℓ the mean length of
a trial surface per contact it crosses, measured on the packing itself. Then the
bond strength summed along a surface is about c times its length.

ℓ is measured with straight test lines across the packing in several
directions: ℓ = (total length of line inside the packed region) / (number of
centre-to-centre contact segments the lines cross). For an isotropic packing
this equals the per-contact length of any smooth curve.
"""

from __future__ import annotations

import numpy as np

from geoslope.model.state import ParticleState

__all__ = ["length_per_crossed_contact", "cohesion_bond_strength"]


def _segments_cross(p0, p1, q0, q1) -> np.ndarray:
    """(L, M) bool: segment p0[l]-p1[l] properly crosses q0[m]-q1[m]."""

    def orient(a, b, c):
        return ((b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1])
                - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0]))

    P0, P1 = p0[:, None, :], p1[:, None, :]
    Q0, Q1 = q0[None, :, :], q1[None, :, :]
    d1 = orient(P0, P1, Q0)
    d2 = orient(P0, P1, Q1)
    d3 = orient(Q0, Q1, P0)
    d4 = orient(Q0, Q1, P1)
    return (d1 * d2 < 0) & (d3 * d4 < 0)


def length_per_crossed_contact(state: ParticleState, n_lines: int = 60,
                               seed: int = 0, inset: float | None = None,
                               weights: np.ndarray | None = None) -> float:
    """Mean length of a test line per contact segment it crosses (m).

    Parameters
    ----------
    state : the packing; only its contacts' centre-to-centre segments are used.
    n_lines : number of random test lines (random directions and offsets).
    seed : seed for the test lines.
    inset : lines are clipped to the particles' bounding box shrunk by this much
        (m) to stay clear of boundary effects; default 3 × the mean radius.
    weights : (M,) per contact, or None (1 each): ℓ per unit weight crossed. A graded
        packing whose bonds are `weights` × the fine strength (its pairs' size factors,
        `geoslope.RadiusField`) gets the fine ℓ that makes their sum along a line c × its
        length in fine and coarse parts alike.

    Returns
    -------
    float
        ℓ in m. Raises ValueError if the packing has no contacts.
    """
    if state.n_contacts == 0:
        raise ValueError("cannot measure the length per contact: the packing has no contacts")
    rng = np.random.default_rng(seed)
    r_mean = float(state.radius.mean())
    inset = 3.0 * r_mean if inset is None else inset
    lo = state.xy.min(axis=0) + inset
    hi = state.xy.max(axis=0) - inset
    a = state.xy[state.i]
    b = state.xy[state.j]
    if weights is not None and np.shape(weights) != (state.n_contacts,):
        raise ValueError(f"weights: expected one per contact ({state.n_contacts}), got shape "
                         f"{np.shape(weights)}")
    total_len, total_cross = 0.0, 0
    # particle occupancy test along each line: a sample point counts as "inside the
    # packing" if it lies within 2 mean radii of some particle centre
    from scipy.spatial import cKDTree

    tree = cKDTree(state.xy)
    for _ in range(n_lines):
        theta = rng.uniform(0, np.pi)
        c = lo + rng.uniform(0, 1, 2) * (hi - lo)
        d = np.array([np.cos(theta), np.sin(theta)])
        span = float(np.hypot(*(hi - lo)))
        t = np.linspace(-span, span, int(4 * span / r_mean) + 2)
        pts = c + t[:, None] * d
        inbox = np.all((pts >= lo) & (pts <= hi), axis=1)
        dist, _ = tree.query(pts)
        inside = inbox & (dist < 2.0 * r_mean)
        if inside.sum() < 2:
            continue
        # longest run of inside samples = the line's chord through the packing
        idx = np.flatnonzero(inside)
        breaks = np.flatnonzero(np.diff(idx) > 1)
        starts = np.r_[idx[0], idx[breaks + 1]]
        ends = np.r_[idx[breaks], idx[-1]]
        for s, e in zip(starts, ends, strict=True):
            if e <= s:
                continue
            p0, p1 = pts[s][None], pts[e][None]
            total_len += float(t[e] - t[s])
            crossed = _segments_cross(p0, p1, a, b)[0]
            total_cross += (int(crossed.sum()) if weights is None
                            else float(np.sum(weights[crossed])))
    if total_cross == 0:
        raise ValueError("test lines crossed no contact; is the packing empty?")
    return total_len / total_cross


def cohesion_bond_strength(state: ParticleState, cohesion: float, seed: int = 0,
                           weights: np.ndarray | None = None) -> tuple[float, float]:
    """Bond strength from cohesion: returns (strength in N, ℓ in m), strength = c·thickness·ℓ
    (`weights`: see `length_per_crossed_contact`; a bond then gets weight × strength)."""
    if cohesion < 0:
        raise ValueError(f"cohesion must be >= 0 Pa, got {cohesion}")
    ell = length_per_crossed_contact(state, seed=seed, weights=weights)
    return cohesion * state.thickness * ell, ell
