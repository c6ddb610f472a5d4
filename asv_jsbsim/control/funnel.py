"""Prescribed performance function and error transformation (paper §2.2, eqs. 6–9, 13–15).

All functions accept Python floats or NumPy arrays (one value per Monte Carlo run) and
return the same kind, so the JSBSim loop can run on plain floats and the reduced model on
arrays with one implementation.
"""

from __future__ import annotations

import numpy as np

__all__ = ["DEFAULT_CLAMP_MARGIN", "clamp_normalised_error", "inverse_transform", "ppf",
           "transform"]

#: Default clamp margin δ: |λ| is kept ≤ 1 − δ before atanh, so ε is bounded by
#: atanh(1 − δ) ≈ ½·ln(2/δ) = 7.25 for δ = 1e-6 (never ±inf or NaN).
DEFAULT_CLAMP_MARGIN = 1e-6


def ppf(t, rho0: float, rho_inf: float, kappa: float):
    """Prescribed performance function ρ(t) = (ρ0 − ρ∞)·exp(−κt) + ρ∞ (eqs. 6, 14)."""
    if isinstance(t, float | int):
        # NumPy's exp, not math.exp: they differ in the last bit for some t, and a single run
        # (floats) must give exactly the numbers of the same run inside a vectorised batch.
        return (rho0 - rho_inf) * float(np.exp(-kappa * float(t))) + rho_inf
    return (rho0 - rho_inf) * np.exp(-kappa * np.asarray(t, dtype=float)) + rho_inf


def transform(eps):
    """Error transformation T(ε) = tanh(ε) (eq. 8): smooth, increasing, in (−1, 1)."""
    if isinstance(eps, float | int):
        return float(np.tanh(float(eps)))  # NumPy for floats too: bit-identical to arrays
    return np.tanh(eps)


def inverse_transform(lam):
    """ε = T⁻¹(λ) = ½[ln(1 + λ) − ln(1 − λ)] = atanh(λ) (eqs. 9, 15); needs |λ| < 1."""
    if isinstance(lam, float | int):
        return float(np.arctanh(float(lam)))  # NumPy for floats too: bit-identical to arrays
    return np.arctanh(lam)


def clamp_normalised_error(lam, margin: float = DEFAULT_CLAMP_MARGIN):
    """Clamp λ to [−(1 − margin), 1 − margin]; returns (clamped λ, whether it was clamped).

    This is the funnel-edge policy: the transformed error stays finite, and each sample that
    needed the clamp is counted by the controller as a funnel violation of the *estimated* error.
    """
    hi = 1.0 - margin
    if isinstance(lam, float | int):
        if lam > hi:
            return hi, True
        if lam < -hi:
            return -hi, True
        return float(lam), False
    clamped = np.abs(lam) > hi
    return (np.clip(lam, -hi, hi) if clamped.any() else lam), clamped
