"""Mohr–Coulomb envelopes fitted to the failure states of the virtual laboratory's tests
(stresses Pa, compression positive; angles degrees)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class MohrCoulomb:
    """Mohr–Coulomb envelope τ = c + σ tan φ: `cohesion` c (Pa), `friction_angle` φ (deg),
    with the standard errors of the least-squares fit (`cohesion_se` Pa, `friction_se` deg;
    NaN with only two points)."""

    cohesion: float
    friction_angle: float
    cohesion_se: float
    friction_se: float


def _line_fit(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float, float]:
    """Least squares y = a + b x: (a, b, se(a), se(b))."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    if len(x) < 2 or np.ptp(x) == 0.0:
        raise ValueError("Mohr–Coulomb fit: needs at least two different stresses")
    b, a = np.polyfit(x, y, 1)
    dof = len(x) - 2
    if dof == 0:
        return float(a), float(b), np.nan, np.nan
    s2 = float(np.sum((y - a - b * x) ** 2)) / dof
    sxx = float(np.sum((x - x.mean()) ** 2))
    return float(a), float(b), float(np.sqrt(s2 * (1 / len(x) + x.mean() ** 2 / sxx))), \
        float(np.sqrt(s2 / sxx))


def fit_principal(sigma3: np.ndarray, sigma1: np.ndarray) -> MohrCoulomb:
    """Mohr–Coulomb envelope of failure states (σ3, σ1) (Pa, compression positive): the line
    t = c cos φ + s sin φ through s = (σ1 + σ3)/2, t = (σ1 − σ3)/2 (least squares)."""
    s3, s1 = np.asarray(sigma3, float), np.asarray(sigma1, float)
    a, b, sa, sb = _line_fit(0.5 * (s1 + s3), 0.5 * (s1 - s3))
    if not -1.0 < b < 1.0:
        raise ValueError(f"Mohr–Coulomb fit: slope sin φ = {b:.3g} outside (-1, 1)")
    cos = np.sqrt(1.0 - b * b)
    # first-order error propagation: φ = asin b, c = a / cos φ
    return MohrCoulomb(cohesion=a / cos, friction_angle=float(np.degrees(np.arcsin(b))),
                       cohesion_se=float(np.hypot(sa / cos, a * b * sb / cos**3)),
                       friction_se=float(np.degrees(sb / cos)))


def peak_strength(sigma3: np.ndarray, sigma1: np.ndarray,
                  sigma: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Shear strength τ = c + σ tan φ (Pa) of the `fit_principal` envelope of failure states
    (σ3, σ1) (Pa, compression positive) at normal stresses `sigma` (Pa, shape (k,)), and its
    standard error (Pa, (k,)): first-order propagation of the line fit's covariance of (a, b)
    in t = a + b s, with c = a / cos φ, tan φ = b / cos φ, b = sin φ (0 with two states:
    the line through them gives no estimate). Unlike those of c and φ separately, the error
    of τ is smallest inside the tested stresses (c and tan φ trade off against each other)."""
    s3, s1 = np.asarray(sigma3, float), np.asarray(sigma1, float)
    s, t = 0.5 * (s1 + s3), 0.5 * (s1 - s3)
    env = fit_principal(s3, s1)
    b = np.sin(np.radians(env.friction_angle))
    cos = np.sqrt(1.0 - b * b)
    a = env.cohesion * cos
    sig = np.asarray(sigma, float)
    if len(s) == 2:
        return env.cohesion + sig * b / cos, np.zeros_like(sig)
    s2 = float(np.sum((t - a - b * s) ** 2)) / (len(s) - 2)
    sxx = float(np.sum((s - s.mean()) ** 2))
    var_a, var_b, cov = s2 * (1 / len(s) + s.mean() ** 2 / sxx), s2 / sxx, -s.mean() * s2 / sxx
    da, db = 1.0 / cos, (a * b + sig) / cos**3  # dτ/da, dτ/db
    se = np.sqrt(np.maximum(da * da * var_a + db * db * var_b + 2 * da * db * cov, 0.0))
    return env.cohesion + sig * b / cos, se


def fit_shear(sigma: np.ndarray, tau: np.ndarray) -> MohrCoulomb:
    """Mohr–Coulomb envelope of (σ, τ) failure points (Pa) on a known plane (direct shear)."""
    a, b, sa, sb = _line_fit(sigma, tau)
    return MohrCoulomb(cohesion=a, friction_angle=float(np.degrees(np.arctan(b))),
                       cohesion_se=sa, friction_se=float(np.degrees(sb / (1 + b * b))))
