"""pymoo's NSGA-II on plain arrays: the same run, draw for draw, without its object machinery.

The algorithm is Deb et al. (2002) as pymoo 0.6.2 assembles it (`algorithms/moo/nsga2.py`) with
the planner's operators: integer random sampling; binary tournaments (constraint violation
first, then Pareto dominance, then crowding distance, a coin on ties); SBX (pymoo's `cross_sbx`,
each variable with probability 0.5) and polynomial mutation (`mut_pm`, each variable with
probability 1/n_var), both compiled to pymoo's bits (`variation`), each rounded to the integer
grid; duplicates removed (against the population and the offspring so far, matings repeated
until the offspring is full); rank-and-crowding survival (pymoo's `NonDominatedSorting` and
crowding distance, the last front cut by a randomised sort) with infeasible members after every
feasible one, by violation. Every random number is drawn from one `numpy.random.Generator` in
pymoo's order, so a run equals `pymoo.optimize.minimize(problem, NSGA2(...), seed=...)` bit for
bit (tested against it in `tests/rsu_planner/test_lean_nsga2.py`): pymoo stays the reference, this loop
leaves out its Individual and Population objects (most of a short run's time).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np
from numba import njit
from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

from rsu_planner.crowding import crowding_distance
from rsu_planner.variation import polynomial_mutation, simulated_binary_crossover

MAX_MATINGS = 100  # matings tried per generation before giving up on a full offspring (pymoo's Mating)
SBX_PROB_VAR = 0.5  # pymoo's SBX default: each variable crossed with this probability
SBX_PROB_BIN = 0.5  # pymoo's SBX default: the children swapped per variable with this probability


def violation(G: np.ndarray) -> np.ndarray:
    """Total constraint violation per row (0: feasible), as pymoo's CV."""
    return np.maximum(0.0, G).sum(axis=1)


def survivors(F: np.ndarray, cv: np.ndarray, size: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Indices of the `size` rows NSGA-II keeps, in pymoo's order, and each kept row's crowding
    distance over its whole front (infeasible rows: 0; tournaments compare them by violation).

    pymoo's `Survival.do` with `RankAndCrowding`: feasible rows front by front, the front that
    does not fit whole cut by its crowding distance (pymoo's, compiled: `crowding`; a random
    permutation breaks ties), then infeasible rows by violation."""
    feasible = np.flatnonzero(cv <= 0.0)
    infeasible = np.flatnonzero(cv > 0.0)
    infeasible = infeasible[np.argsort(cv[infeasible])]
    keep, crowding = [], []
    if feasible.size:
        n_survive = min(feasible.size, size)
        Ff = F[feasible]
        for front in NonDominatedSorting().do(Ff, n_stop_if_ranked=n_survive):
            n_remove = len(keep) + len(front) - n_survive
            distances = crowding_distance(np.ascontiguousarray(Ff[front], dtype=float))
            order = np.arange(len(front))
            if n_remove > 0:  # pymoo's randomized_argsort, descending, less the last n_remove
                permutation = rng.permutation(len(front))
                order = np.flip(permutation[np.argsort(distances[permutation], kind="quicksort")])[:-n_remove]
            keep.extend(feasible[front[order]])
            crowding.extend(distances[order])
    n_left = size - len(keep)
    if n_left > 0:
        keep.extend(infeasible[:n_left])
        crowding.extend([0.0] * len(infeasible[:n_left]))
    return np.asarray(keep, dtype=np.int64), np.asarray(crowding, dtype=float)


@njit(cache=True, inline="always")
def _dominance(fa: np.ndarray, fb: np.ndarray) -> int:
    """1: fa dominates fb, -1: fb dominates fa, 0: neither (pymoo's `Dominator.get_relation`)."""
    a_better, b_better = False, False
    for k in range(fa.size):
        a_better, b_better = a_better or fa[k] < fb[k], b_better or fb[k] < fa[k]
    return 1 if a_better and not b_better else -1 if b_better and not a_better else 0


@njit(cache=True)
def _binary_tournaments(F, cv, crowding, pairs) -> np.ndarray:
    """The winner of each pair (a, b) of `pairs` (P, 2) by NSGA-II's `binary_tournament`, or -1
    where a coin must decide: a violated constraint loses to a smaller violation, else
    dominance decides, else the larger crowding distance."""
    winners = np.empty(pairs.shape[0], np.int64)
    for i in range(pairs.shape[0]):
        a, b = pairs[i, 0], pairs[i, 1]
        if cv[a] > 0.0 or cv[b] > 0.0:
            winners[i] = a if cv[a] < cv[b] else b if cv[b] < cv[a] else -1
            continue
        relation = _dominance(F[a], F[b])
        if relation != 0:
            winners[i] = a if relation == 1 else b
        else:
            winners[i] = a if crowding[a] > crowding[b] else b if crowding[a] < crowding[b] else -1
    return winners


def tournament(F, cv, crowding, n_matings: int, rng: np.random.Generator) -> np.ndarray:
    """(n_matings, 2) parent indices from binary tournaments among random permutations
    (pymoo's `TournamentSelection` with NSGA-II's `binary_tournament`): a violated constraint
    loses to a smaller violation, else dominance decides, else the larger crowding distance;
    what is left (equal, or both infinite at a front's ends) a coin decides, drawn pair by pair
    in pymoo's order."""
    n = len(F)
    n_random = n_matings * 2 * 2
    pairs = np.concatenate([rng.permutation(n) for _ in range(math.ceil(n_random / n))])[:n_random]
    pairs = pairs.reshape(-1, 2)
    winners = _binary_tournaments(np.ascontiguousarray(F, dtype=float), cv, crowding, pairs)
    ties = np.flatnonzero(winners < 0)
    # pymoo's rng.choice([a, b]) per tie is rng.integers(0, 2) per tie: drawn at once, the same draws
    winners[ties] = pairs[ties, rng.integers(0, 2, size=ties.size)]
    return winners.reshape(n_matings, 2)


def mate(X, F, cv, crowding, xl, xu, eta_c: float, eta_m: float, count: int, rng: np.random.Generator) -> np.ndarray:
    """2 * ceil(count / 2) children by tournament, SBX and polynomial mutation, each rounded to the
    integer grid (pymoo's `Mating` with `SBX(prob=1)`, `PM(prob=1)` and `RoundingRepair`)."""
    n_matings = math.ceil(count / 2)
    parents = tournament(F, cv, crowding, n_matings, rng)
    n_var = X.shape[1]
    rng.random(n_matings)  # Crossover.do: whether each mating crosses (prob 1: all)
    rng.random((n_matings, 1))  # SBX: whether children may exchange (prob_exch 1: all may)
    children = simulated_binary_crossover(
        np.swapaxes(X[parents], 0, 1), xl, xu, float(eta_c), SBX_PROB_VAR, SBX_PROB_BIN, rng
    ).reshape(-1, n_var)
    children = np.around(children).astype(int)
    mutated = polynomial_mutation(children, xl, xu, float(eta_m), min(0.5, 1.0 / n_var), rng)
    rng.random(len(children))  # Mutation.do: whether each child mutates (prob 1: all)
    return np.around(mutated).astype(int)


def _row_keys(rows: np.ndarray) -> list[bytes]:
    """Each integer row's bytes, read at once (a bytes view of every row, not a view per row)."""
    rows = np.ascontiguousarray(rows, dtype=np.int64)
    return rows.view(np.dtype((np.void, rows.dtype.itemsize * rows.shape[1]))).ravel().tolist()


def first_unique(rows: np.ndarray, existing: np.ndarray) -> np.ndarray:
    """Rows that repeat neither an existing row nor an earlier one of `rows`, in order."""
    seen = set(_row_keys(existing))
    keep = []
    for i, key in enumerate(_row_keys(rows)):
        if key not in seen:
            seen.add(key)
            keep.append(i)
    return rows[keep]


def offspring(X, F, cv, crowding, xl, xu, eta_c: float, eta_m: float, count: int, rng) -> np.ndarray:
    """Up to `count` new children (pymoo's `InfillCriterion.do`: matings repeated until the
    offspring is full or MAX_MATINGS have been tried)."""
    children = np.empty((0, X.shape[1]), dtype=np.int64)
    for _ in range(MAX_MATINGS):
        fresh = mate(X, F, cv, crowding, xl, xu, eta_c, eta_m, count - len(children), rng)
        fresh = first_unique(fresh.astype(np.int64), np.concatenate([X, children]))[: count - len(children)]
        children = np.concatenate([children, fresh])
        if len(children) >= count:
            break
    return children


def minimize(
    evaluate: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
    xl: np.ndarray,
    xu: np.ndarray,
    population: int,
    generations: int,
    seed: int,
    initial: np.ndarray | None = None,
    eta_c: float = 3.0,
    eta_m: float = 3.0,
    deadline: float | None = None,
    on_generation: Callable[[np.ndarray, np.ndarray, np.ndarray], None] | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """The last population (X integer rows, F, G) and the generations run, at most `generations`
    (the first is the initial population, as pymoo counts); `evaluate(X) -> (F, G)` takes integer rows.

    `initial` (integer rows) replaces the random first population: pymoo's `sampling=` array.
    `deadline` (a `time.perf_counter()` value, None: none) ends the run after the first generation
    that finishes past it: a wall-clock cap, so the result depends on the machine's speed.
    `on_generation(X, F, G)` sees each generation's population (pymoo's callback).
    """
    rng = np.random.default_rng(seed)
    xl, xu = np.asarray(xl), np.asarray(xu)
    if initial is None:  # pymoo's IntegerRandomSampling: one column at a time
        X = np.column_stack([rng.integers(xl[k], xu[k] + 1, size=population) for k in range(len(xl))])
    else:
        X = np.atleast_2d(np.asarray(initial))
    X = first_unique(X.astype(np.int64), np.empty((0, len(xl)), np.int64))
    F, G = evaluate(X)
    keep, crowding = survivors(F, violation(G), len(X), rng)  # pymoo's survival of the initial population
    X, F, G = X[keep], F[keep], G[keep]
    if on_generation is not None:
        on_generation(X, F, G)
    run = 1
    while run < generations and (deadline is None or time.perf_counter() < deadline):
        children = offspring(X, F, violation(G), crowding, xl, xu, eta_c, eta_m, population, rng)
        if len(children) == 0:
            break  # nothing new can be made: the population has converged onto the grid
        Fc, Gc = evaluate(children)
        X, F, G = np.concatenate([X, children]), np.concatenate([F, Fc]), np.concatenate([G, Gc])
        keep, crowding = survivors(F, violation(G), population, rng)
        X, F, G = X[keep], F[keep], G[keep]
        run += 1
        if on_generation is not None:
            on_generation(X, F, G)
    return X, F, G, run
