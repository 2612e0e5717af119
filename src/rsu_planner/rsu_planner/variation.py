"""NSGA-II's variation operators on plain arrays: pymoo's SBX and polynomial mutation, to the last bit.

Simulated binary crossover (Deb & Agrawal 1995; pymoo 0.6.2's `cross_sbx`) and polynomial
mutation (Deb & Goyal 1996; pymoo's `mut_pm`) with the planner's settings. Their selections,
gathers and sums are compiled, one pass each instead of some forty small numpy calls per
mating; every power is still `numpy.power` on the very arrays pymoo hands it (numpy's SIMD
power differs from libm's `pow` in the last bit for about one value in twenty), and the random
numbers are drawn in pymoo's order, so children and generator state equal pymoo's (tested
against both functions in `tests/rsu_planner/test_lean_nsga2.py`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

SBX_EPS = 1.0e-14  # pymoo's: parents closer than this in a variable are not crossed in it


@njit(cache=True)
def _sbx_spread(X, xl, xu, draws, prob_var, eps):
    """The crossed variables (n_matings, n_var) of parents X (2, n_matings, n_var) and, over
    them in row-major order: the smaller and larger parent value y1, y2, whether parent 1 is
    the smaller, their difference and the spread factors beta from below and above."""
    n_matings, n_var = X.shape[1], X.shape[2]
    cross = np.empty((n_matings, n_var), np.bool_)
    count = 0
    for i in range(n_matings):
        for j in range(n_var):
            cross[i, j] = draws[i, j] < prob_var and not abs(X[0, i, j] - X[1, i, j]) <= eps and xl[j] != xu[j]
            count += cross[i, j]
    y1, y2, delta = np.empty(count), np.empty(count), np.empty(count)
    beta_low, beta_high, smaller = np.empty(count), np.empty(count), np.empty(count, np.bool_)
    k = 0
    for i in range(n_matings):
        for j in range(n_var):
            if cross[i, j]:
                p1, p2 = X[0, i, j], X[1, i, j]
                smaller[k] = p1 < p2
                y1[k], y2[k] = (p1, p2) if smaller[k] else (p2, p1)
                delta[k] = y2[k] - y1[k]
                beta_low[k] = 1.0 + (2.0 * (y1[k] - xl[j]) / delta[k])
                beta_high[k] = 1.0 + (2.0 * (xu[j] - y2[k]) / delta[k])
                k += 1
    return cross, y1, y2, delta, beta_low, beta_high, smaller


@njit(cache=True)
def _sbx_bases(power_of_beta, rand):
    """pymoo's `calc_betaq` up to its powers: alpha = 2 - beta^-(eta+1), which branch each
    value takes (1: rand <= 1/alpha, 0: rand > 1/alpha, -1: neither, a NaN) and both bases."""
    n = rand.size
    below, above, branch = np.empty(n), np.empty(n), np.empty(n, np.int64)
    for k in range(n):
        alpha = 2.0 - power_of_beta[k]
        branch[k] = 1 if rand[k] <= (1.0 / alpha) else 0 if rand[k] > (1.0 / alpha) else -1
        below[k] = rand[k] * alpha
        above[k] = 1.0 / (2.0 - rand[k] * alpha)
    return below, above, branch


@njit(cache=True)
def _betaq(branch, power_below, power_above):
    """beta_q: the power of the branch each value takes (`_sbx_bases`), 0 where neither."""
    n = branch.size
    out = np.zeros(n)
    for k in range(n):
        out[k] = power_below[k] if branch[k] == 1 else power_above[k] if branch[k] == 0 else 0.0
    return out


@njit(cache=True)
def _clamp(value, low, high):
    """pymoo's `repair_clamp` of one value (NaN stays)."""
    return low if value < low else high if value > high else value


@njit(cache=True)
def _sbx_children(X, xl, xu, cross, y1, y2, delta, smaller, betaq_low, betaq_high, exchange, prob_bin):
    """The children (2, n_matings, n_var): the parents, the crossed variables replaced by the
    spread values (each child on its parent's side, swapped where `exchange` < prob_bin), clamped."""
    Q = X.copy()
    k = 0
    for i in range(X.shape[1]):
        for j in range(X.shape[2]):
            if cross[i, j]:
                c1 = 0.5 * ((y1[k] + y2[k]) - betaq_low[k] * delta[k])
                c2 = 0.5 * ((y1[k] + y2[k]) + betaq_high[k] * delta[k])
                child1, child2 = (c1, c2) if smaller[k] else (c2, c1)
                if (exchange[k] < prob_bin) != (X[0, i, j] > X[1, i, j]):
                    child1, child2 = child2, child1
                Q[0, i, j], Q[1, i, j] = child1, child2
                k += 1
            for side in range(2):
                Q[side, i, j] = _clamp(Q[side, i, j], xl[j], xu[j])
    return Q


def simulated_binary_crossover(
    X: np.ndarray, xl: np.ndarray, xu: np.ndarray, eta: float, prob_var: float, prob_bin: float, rng
) -> np.ndarray:
    """Children (2, n_matings, n_var) of parents X (2, n_matings, n_var), as pymoo's
    `cross_sbx(X, xl, xu, eta, prob_var, prob_bin)` with one eta, prob_var and prob_bin for
    every mating: each variable crossed with probability prob_var (unless the parents are within
    SBX_EPS or its bounds are equal), the spread factor beta_q (Deb & Agrawal 1995; bounded by
    the variable's range as in Deb's NSGA-II code) drawn towards either bound, the children
    exchanged with probability prob_bin, clamped."""
    X, xl, xu = np.ascontiguousarray(X, float), np.asarray(xl, float), np.asarray(xu, float)
    draws = rng.random(X.shape[1:])
    cross, y1, y2, delta, beta_low, beta_high, smaller = _sbx_spread(X, xl, xu, draws, prob_var, SBX_EPS)
    rand = rng.random(y1.size)
    exponent, root = np.full(y1.size, -(eta + 1.0)), np.full(y1.size, 1.0 / (eta + 1.0))
    betaq = []
    for beta in (beta_low, beta_high):  # pymoo's calc_betaq, its powers as numpy takes them
        below, above, branch = _sbx_bases(np.power(beta, exponent), rand)
        betaq.append(_betaq(branch, np.power(below, root), np.power(above, root)))
    exchange = rng.random(y1.size)
    return _sbx_children(X, xl, xu, cross, y1, y2, delta, smaller, betaq[0], betaq[1], exchange, prob_bin)


@njit(cache=True)
def _pm_gather(X, xl, xu, draws, prob):
    """The mutated variables (n, n_var) and, over them in row-major order, their values, bounds
    and the bases 1 - delta_1, 1 - delta_2 of the mutation's powers."""
    n, n_var = X.shape
    mutate = np.empty((n, n_var), np.bool_)
    count = 0
    for i in range(n):
        for j in range(n_var):
            mutate[i, j] = draws[i, j] < prob[i] and xl[j] != xu[j]
            count += mutate[i, j]
    value, low, high = np.empty(count), np.empty(count), np.empty(count)
    from_low, from_high = np.empty(count), np.empty(count)
    k = 0
    for i in range(n):
        for j in range(n_var):
            if mutate[i, j]:
                value[k], low[k], high[k] = X[i, j], xl[j], xu[j]
                from_low[k] = 1.0 - (value[k] - low[k]) / (high[k] - low[k])
                from_high[k] = 1.0 - (high[k] - value[k]) / (high[k] - low[k])
                k += 1
    return mutate, value, low, high, from_low, from_high


@njit(cache=True)
def _pm_bases(rand, power_low, power_high):
    """The values raised to 1/(eta+1): below (rand <= 0.5) and above."""
    n = rand.size
    below, above = np.empty(n), np.empty(n)
    for k in range(n):
        below[k] = 2.0 * rand[k] + (1.0 - 2.0 * rand[k]) * power_low[k]
        above[k] = 2.0 * (1.0 - rand[k]) + 2.0 * (rand[k] - 0.5) * power_high[k]
    return below, above


@njit(cache=True)
def _pm_mutated(X, xl, xu, mutate, value, low, high, rand, root_below, root_above):
    """X with each mutated variable moved by delta_q (xu - xl), kept in its bounds (pymoo's two
    repairs: the mutated values, then every value)."""
    Y = X.copy()
    k = 0
    for i in range(X.shape[0]):
        for j in range(X.shape[1]):
            if mutate[i, j]:
                delta_q = root_below[k] - 1.0 if rand[k] <= 0.5 else 1.0 - root_above[k]
                Y[i, j] = _clamp(value[k] + delta_q * (high[k] - low[k]), low[k], high[k])
                k += 1
            Y[i, j] = _clamp(Y[i, j], xl[j], xu[j])
    return Y


def polynomial_mutation(X: np.ndarray, xl: np.ndarray, xu: np.ndarray, eta: float, prob: float, rng) -> np.ndarray:
    """X (n, n_var) mutated as pymoo's `mut_pm(X, xl, xu, eta, prob, at_least_once=False)` with
    one eta and prob for every row: each variable with probability prob (unless its bounds are
    equal), by delta_q = (2u + (1 - 2u)(1 - delta_1)^(eta+1))^(1/(eta+1)) - 1 for u <= 0.5, else
    1 - (2(1 - u) + 2(u - 0.5)(1 - delta_2)^(eta+1))^(1/(eta+1)) (Deb & Goyal 1996)."""
    X, xl, xu = np.ascontiguousarray(X, float), np.asarray(xl, float), np.asarray(xu, float)
    draws = rng.random(X.shape)
    mutate, value, low, high, from_low, from_high = _pm_gather(X, xl, xu, draws, np.full(X.shape[0], float(prob)))
    rand = rng.random(value.shape)
    exponent, root = np.full(value.size, eta + 1.0), np.full(value.size, 1.0 / (eta + 1.0))
    with np.errstate(invalid="ignore"):  # as pymoo: the branch not taken may be NaN
        below, above = _pm_bases(rand, np.power(from_low, exponent), np.power(from_high, exponent))
        root_below, root_above = np.power(below, root), np.power(above, root)
    return _pm_mutated(X, xl, xu, mutate, value, low, high, rand, root_below, root_above)
