"""Quintic polynomials of the lane change (paper eq. 9-11).

x(tau) = sum_k c_k tau^k on tau = t - t_start in [0, T], fixed by position, speed and
acceleration at both ends (six conditions per axis). Eq. 10 prints x''(t_end) = a_start;
it means x''(t_start) = a_start. Lateral: y goes 0 -> D0 with zero speed and
acceleration at both ends; its peak speed is 1.875 D0 / T at tau = T/2.
"""

from __future__ import annotations

import numpy as np


def quintic_coefficients(p0, v0, a0, p1, v1, a1, duration) -> np.ndarray:
    """Coefficients (..., 6), lowest order first, for arrays of boundary conditions."""
    p0, v0, a0, p1, v1, a1, T = (np.asarray(q, float) for q in (p0, v0, a0, p1, v1, a1, duration))
    # the three free coefficients in closed form (solution of the 3x3 end-condition system)
    dp = p1 - (p0 + v0 * T + 0.5 * a0 * T**2)
    dv = v1 - (v0 + a0 * T)
    da = a1 - a0
    c3 = (10 * dp - 4 * dv * T + 0.5 * da * T**2) / T**3
    c4 = (-15 * dp + 7 * dv * T - da * T**2) / T**4
    c5 = (6 * dp - 3 * dv * T + 0.5 * da * T**2) / T**5
    return np.stack(np.broadcast_arrays(p0, v0, 0.5 * a0, c3, c4, c5), axis=-1)


def _derivative_factors(derivative: int) -> np.ndarray:
    """p (p-1) ... (p-d+1) for p = 0..5: the factor tau^p gains in the d-th derivative (0 for p < d)."""
    powers = np.arange(6)
    factor = np.ones(6)
    for d in range(derivative):
        factor = factor * np.maximum(powers - d, 0)
    return factor


def evaluate(coefficients: np.ndarray, tau, derivative: int = 0) -> np.ndarray:
    """The polynomial's `derivative`-th derivative at tau; broadcasts coefficients (..., 6) with tau (..., k)."""
    c = np.asarray(coefficients, float)
    factor = _derivative_factors(derivative)
    exponents = np.maximum(np.arange(6) - derivative, 0)
    tau = np.asarray(tau, float)[..., None]
    return np.sum(c[..., None, :] * factor * tau**exponents, axis=-1)


def powers_of(tau: np.ndarray) -> np.ndarray:
    """tau^0..tau^5, (..., 6): formed once, shared by every polynomial and derivative."""
    return np.asarray(tau, float)[..., None] ** np.arange(6)


def derivative_coefficients(coefficients: np.ndarray, derivatives: int = 4) -> np.ndarray:
    """(..., derivatives, 6): row d holds the coefficient of tau^j in the d-th derivative."""
    c = np.asarray(coefficients, float)
    shifted = np.zeros((*c.shape[:-1], derivatives, 6))
    for d in range(derivatives):
        # coefficient of tau^(p - d) in the d-th derivative
        shifted[..., d, : 6 - d] = c[..., d:] * _derivative_factors(d)[d:]
    return shifted


def derivative_table(coefficients: np.ndarray, tau: np.ndarray, derivatives: int = 4) -> np.ndarray:
    """Values of derivatives 0..derivatives-1 of each polynomial at tau, in one product.

    coefficients (N, P, 6) for P polynomials per row, tau (N, K) -> (N, P, derivatives, K).
    """
    return np.einsum("npdj,nkj->npdk", derivative_coefficients(coefficients, derivatives), powers_of(tau))


def lateral_coefficients(lane_width, duration) -> np.ndarray:
    """y(tau): 0 -> D0 in T with zero lateral speed and acceleration at both ends (eq. 11)."""
    return quintic_coefficients(0.0, 0.0, 0.0, lane_width, 0.0, 0.0, duration)
