"""Log-spiral upper bound (limit analysis) for a homogeneous simple slope, an independent check.

A rigid block bounded by a log-spiral ``r = r0 exp((θ - θ0) tan φ)`` through the toe rotates
about the spiral's pole; the rate of work of its weight equals the dissipation along the
spiral. This gives an upper bound on the critical height (Chen 1975, toe mechanism, horizontal
crest); with c and tan φ reduced by F, the F at which the bound equals the real height is an
upper bound on the factor of safety (Michalowski 2002).

References
----------
Chen, W.F. (1975) Limit Analysis and Soil Plasticity, Elsevier, §9.3.
Michalowski, R.L. (2002) Stability charts for uniform slopes, J. Geotech. Geoenviron. Eng.
128(4):351-355.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq, minimize

__all__ = ["critical_height_ratio", "log_spiral_fs"]


def _ns(theta0: np.ndarray, thetah: np.ndarray, beta: float, tphi: float) -> np.ndarray:
    """γ H_cr / c of the mechanism (θ0, θh) (rad); +inf where it is not kinematically valid."""
    e1 = np.exp((thetah - theta0) * tphi)
    h_r = e1 * np.sin(thetah) - np.sin(theta0)
    l_r = (np.sin(thetah - theta0) / np.sin(thetah)
           - np.sin(thetah + beta) / (np.sin(thetah) * np.sin(beta)) * h_r)
    f1 = ((3 * tphi * np.cos(thetah) + np.sin(thetah)) * e1 ** 3
          - 3 * tphi * np.cos(theta0) - np.sin(theta0)) / (3 * (1 + 9 * tphi ** 2))
    f2 = l_r * (2 * np.cos(theta0) - l_r) * np.sin(theta0) / 6
    f3 = e1 * (np.sin(thetah - theta0) - l_r * np.sin(thetah)) * (
        np.cos(theta0) - l_r + np.cos(thetah) * e1) / 6
    work = f1 - f2 - f3
    # φ = 0: the spiral is a circle and (e1² − 1) / (2 tanφ) tends to θh − θ0
    dissipation = thetah - theta0 if tphi == 0 else (e1 ** 2 - 1) / (2 * tphi)
    ok = (thetah > theta0) & (work > 0) & (l_r >= 0) & (h_r > 0) & (thetah < np.pi)
    with np.errstate(all="ignore"):
        return np.where(ok, dissipation / work * h_r, np.inf)


def critical_height_ratio(beta_deg: float, phi_deg: float, n: int = 200) -> float:
    """Upper bound on γ H_cr / c for a slope at ``beta_deg`` in soil with ``phi_deg`` >= 0
    (φ = 0: the toe circle of Chen 1975, 1 / 0.191 at 60° as Taylor's chart).

    Minimum over toe log-spirals (grid of n × n mechanisms, then Nelder–Mead).
    """
    if not 0 < beta_deg <= 90:
        raise ValueError(f"beta_deg: expected in (0, 90], got {beta_deg}")
    if not 0 <= phi_deg < beta_deg:
        raise ValueError(f"phi_deg: expected in [0, beta_deg), got {phi_deg}")
    beta, tphi = np.radians(beta_deg), np.tan(np.radians(phi_deg))
    t0, th = np.meshgrid(np.linspace(1e-3, np.pi / 2 + 0.5, n), np.linspace(1e-3, np.pi - 1e-3, n))
    ns = _ns(t0, th, beta, tphi)
    k = np.unravel_index(np.argmin(ns), ns.shape)
    res = minimize(lambda v: float(_ns(np.array(v[0]), np.array(v[1]), beta, tphi)),
                   [t0[k], th[k]], method="Nelder-Mead", options={"xatol": 1e-8, "fatol": 1e-10})
    return float(min(res.fun, ns[k]))


def log_spiral_fs(height: float, beta_deg: float, cohesion: float, phi_deg: float,
                  unit_weight: float) -> float:
    """Upper bound on the FS of a homogeneous dry slope (H m, β deg, c Pa >= 0, φ deg >= 0,
    γ N/m³).

    F solves ``γ H / (c / F) = N_s(φ_F)`` with ``tan φ_F = tan φ / F``. Without cohesion
    the critical mechanism shrinks to a slide along the face: F = tan φ / tan β, the
    infinite slope's.
    """
    if height <= 0 or cohesion < 0 or unit_weight <= 0:
        raise ValueError("log_spiral_fs: expected height and unit_weight > 0, cohesion >= 0")
    if cohesion == 0:
        if phi_deg <= 0:
            raise ValueError("log_spiral_fs: c = 0 and φ = 0 has no strength")
        return float(np.tan(np.radians(phi_deg)) / np.tan(np.radians(beta_deg)))

    def excess(f: float) -> float:
        phi_f = np.degrees(np.arctan(np.tan(np.radians(phi_deg)) / f))
        if phi_f >= beta_deg:
            return 1e12  # frictional strength alone holds the slope at this F
        return critical_height_ratio(beta_deg, phi_f) - unit_weight * height * f / cohesion

    return float(brentq(excess, 0.05, 20.0, xtol=1e-6))
