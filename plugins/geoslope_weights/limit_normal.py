"""Normal forces of the surface's limit state (docs/method.md §5b, "Limit-state normal
forces"): the packing's normal forces changed as little as the sliding mass's equilibrium at
failure requires.

The packing's contact forces balance the sliding mass, but in the state the DEM settled to:
the shear they carry along the surface is not the Mohr–Coulomb strength mobilised by one
factor F (at rest the toe carries more normal force and the crest less shear than at
failure). At the limit state every crossing k carries T*_k = (C_k + tanφ_k N*_k) / F (C_k its
cohesive force c ℓ_k thickness), and the mass is in equilibrium under its loads (its weight
and any external thrust P, N) and those tractions:

    Σ_k (N*_k + U_k) N′_k + T*_k S′_k = P − Σ_k Fc_k                   (force, 2 equations)
    F = Σ_k max(C_k + tanφ_k N*_k, 0) arm_k / Σ_k E1_k                 (moment about O)

with Fc the bed's force on the mass (−ΣFc is the weight the packing carries, exactly, on a
complete cut), U the pore force, S′, N′ the surface frame. N*_k = N_k + ℓ_k g_k · λ,
g_k = N′_k + (tanφ_k / F) S′_k, is the least change of the normal stress (Σ δσ² ℓ smallest)
that satisfies the force equations at the F of the moment equation; F and λ are found by
fixed-point iteration from the packing's own F. No constant enters: the result depends on
the packing's forces, the surface and c, φ only.

With the packing's vertical forces V (``column`` = (V, m_min); `column_normal`), the least change
starts from each column's own limit state instead of the packing's normal force: the column
of the mass above a stretch of surface keeps the vertical force the bed exerts on it there
(V = Fc_y + U N′_y, up > 0: its weight less the interslice shear the packing carries across
its sides) and takes the limit traction −N* N′ − T* S′ with that vertical component:
m_α N*_col = V + C S′_y / F, m_α = −(N′_y + tanφ / F S′_y): Bishop's slice with the
packing's interslice shear instead of none. The at-rest horizontal stress (the packing's
lateral squeeze of the mass: horizontal tractions, balanced in themselves) then drops out
of N*, and the least change above restores the force equations. Where m_α < ``m_min``
(the column's vertical equation hardly fixes N, Bishop's m_α warning) the crossing starts
from the packing's normal force.
"""

from __future__ import annotations

import numpy as np


def limit_normal(normal: np.ndarray, cohesive: np.ndarray, tan_phi: np.ndarray,
                 force: np.ndarray, s_dir: np.ndarray, n_out: np.ndarray, arm: np.ndarray,
                 ell: np.ndarray, e1: np.ndarray, pore: np.ndarray, load: np.ndarray,
                 free: np.ndarray, column: tuple[np.ndarray, float] | None = None,
                 tol: float = 1e-6, max_iter: int = 200) -> tuple[np.ndarray, float]:
    """(N* (K,) N, F) of the limit state (module docstring).

    normal (K,) N effective normal force, compression > 0; cohesive (K,) N the cohesive
    force C_k; tan_phi (K,); force (K, 2) N the bed's force on the mass; s_dir, n_out (K, 2);
    arm (K,) m; ell (K,) m; e1 (K,) sliding moments (N m; N for a polyline); pore (K,) N;
    load (2,) N external load on the mass the packing does not carry; free (K,) bool the
    crossings that carry strength (False: an open crack, N* = T* = 0); column None or
    (vertical (K,) N, m_min -) of `column_normal`: start from the columns' limit states.
    ``ΣE1 <= 0`` or no free crossing returns (normal, NaN) unchanged.
    """
    drive = float(e1.sum())
    if drive <= 0.0 or not free.any():
        return normal.copy(), float("nan")
    base = np.where(free, normal, 0.0)
    cohesive = np.where(free, cohesive, 0.0)
    target = load - force.sum(axis=0) - (pore[:, None] * n_out).sum(axis=0)
    weight = np.where(free, ell, 0.0)
    fs = float((np.maximum(cohesive + tan_phi * base, 0.0) * arm).sum() / drive)
    out = base
    for _ in range(max_iter):
        if not fs > 0.0:
            break
        g = n_out + (tan_phi / fs)[:, None] * s_dir
        if column is not None:
            start = np.where(free, column_normal(column[0], cohesive, g, s_dir, fs, column[1]),
                             0.0)
            base = np.where(np.isnan(start), np.where(free, normal, 0.0), start)
        a = np.einsum("k,ki,kj->ij", weight, g, g)
        residual = target - ((base[:, None] * g).sum(axis=0)
                             + (cohesive[:, None] * s_dir).sum(axis=0) / fs)
        lam = np.linalg.lstsq(a, residual, rcond=None)[0]
        out = base + weight * (g @ lam)
        new = float((np.maximum(cohesive + tan_phi * out, 0.0) * arm).sum() / drive)
        converged = abs(new - fs) <= tol * fs
        fs = new
        if converged:
            break
    return out, fs


def column_normal(vertical: np.ndarray, cohesive: np.ndarray, g: np.ndarray,
                  s_dir: np.ndarray, fs: float, m_min: float) -> np.ndarray:
    """(K,) N normal force of each column's limit state (module docstring), NaN where
    m_α = −g_y < m_min; vertical (K,) N the bed's effective vertical force on the mass at the
    crossing, up > 0; cohesive (K,) N; g (K, 2) = N′ + (tanφ / F) S′; s_dir (K, 2)."""
    m_alpha = -g[:, 1]
    ok = m_alpha >= m_min
    return np.where(ok, (vertical + cohesive * s_dir[:, 1] / fs) / np.where(ok, m_alpha, 1.0),
                    np.nan)
