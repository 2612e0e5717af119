"""NSGA-II on plain arrays, driving pymoo's own operators: the replans' optimiser.

The same algorithm as pymoo's `NSGA2` with the planner's operators (Deb et al. 2002;
pymoo's `algorithms/moo/nsga2.py`): binary tournaments (constraint violation first, then
Pareto dominance, then crowding distance), SBX (pymoo's `cross_sbx`, every mating, each
variable with probability 0.5) and polynomial mutation (`mut_pm`, each variable with
probability 1/n_var) with rounding to the integer grid, duplicates removed, and
rank-and-crowding survival (pymoo's `NonDominatedSorting` and `calc_crowding_distance`) with
infeasible members ranked by their violation after every feasible one. What it leaves out is
pymoo's object machinery (Individual and Population objects, callbacks, termination objects):
most of a short run's time. Its random stream is its own (numpy's default generator): fronts
equal in quality to pymoo's, not equal bit for bit (docs/PLANNER.md, `paretolane bench replan`).
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
from pymoo.operators.crossover.sbx import cross_sbx
from pymoo.operators.mutation.pm import mut_pm
from pymoo.operators.survival.rank_and_crowding.metrics import calc_crowding_distance
from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

REFILL_ATTEMPTS = 20  # matings tried again when duplicates leave the offspring short (pymoo's loop)


def violation(G: np.ndarray) -> np.ndarray:
    """Total constraint violation per row (0: feasible), as pymoo's CV."""
    return np.maximum(G, 0.0).sum(axis=1)


def rank_and_crowding(F: np.ndarray, cv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each row's non-domination rank (infeasible: after every feasible front, by violation) and
    crowding distance (infeasible: 0)."""
    n = len(F)
    rank, crowding = np.full(n, n, dtype=np.int64), np.zeros(n)
    feasible = np.flatnonzero(cv <= 0)
    if feasible.size:
        for r, front in enumerate(NonDominatedSorting().do(F[feasible])):
            rank[feasible[front]] = r
            crowding[feasible[front]] = calc_crowding_distance(F[feasible[front]])
    return rank, crowding


def survivors(F: np.ndarray, cv: np.ndarray, size: int) -> tuple[np.ndarray, np.ndarray]:
    """Indices of the `size` members NSGA-II keeps (feasible by (rank, -crowding), then infeasible
    by violation) and their crowding distances, each taken over its whole front: what pymoo's
    rank-and-crowding survival leaves on its survivors for the next mating's tournaments."""
    rank, crowding = rank_and_crowding(F, cv)
    feasible = cv <= 0
    key_feasible = np.lexsort((-crowding, rank))
    infeasible = np.flatnonzero(~feasible)
    ordered = np.concatenate(
        [key_feasible[feasible[key_feasible]], infeasible[np.argsort(cv[infeasible], kind="stable")]]
    )
    keep = ordered[:size]
    return keep, crowding[keep]


def tournament(F, cv, crowding, n_select: int, rng: np.random.Generator) -> np.ndarray:
    """Winners of n_select binary tournaments among random permutations (pymoo's selection,
    its NSGA-II default `comp_by_dom_and_crowding`: violation, then dominance, then crowding)."""
    n = len(F)
    perms = np.concatenate([rng.permutation(n) for _ in range(int(np.ceil(2 * n_select / n)))])[: 2 * n_select]
    a, b = perms.reshape(n_select, 2).T
    coin = rng.random(n_select) < 0.5
    either_infeasible = (cv[a] > 0) | (cv[b] > 0)
    by_cv = np.where(cv[a] < cv[b], a, np.where(cv[b] < cv[a], b, np.where(coin, a, b)))
    a_dominates = np.all(F[a] <= F[b], axis=1) & np.any(F[a] < F[b], axis=1)
    b_dominates = np.all(F[b] <= F[a], axis=1) & np.any(F[b] < F[a], axis=1)
    by_crowding = np.where(crowding[a] > crowding[b], a, np.where(crowding[b] > crowding[a], b, np.where(coin, a, b)))
    by_dominance = np.where(a_dominates, a, np.where(b_dominates, b, by_crowding))
    return np.where(either_infeasible, by_cv, by_dominance)


def offspring(
    X, F, cv, crowding, xl, xu, eta_c: float, eta_m: float, count: int, rng: np.random.Generator
) -> np.ndarray:
    """`count` children by tournament, SBX and polynomial mutation, rounded to the integer grid
    (`crowding`: the population's crowding distances, `rank_and_crowding`)."""
    matings = int(np.ceil(count / 2))
    parents = tournament(F, cv, crowding, 2 * matings, rng).reshape(matings, 2).T
    Xp = X[parents].astype(float)  # (2, matings, n_var)
    n_var = X.shape[1]
    children = cross_sbx(
        Xp, xl.astype(float), xu.astype(float), np.full((matings, 1), eta_c), 0.5, np.full((matings, 1), 0.5),
        random_state=rng,
    )  # fmt: skip
    children = children.reshape(-1, n_var)[:count]
    children = mut_pm(
        children, xl.astype(float), xu.astype(float), np.full(len(children), eta_m),
        np.full(len(children), min(0.5, 1.0 / n_var)), False, random_state=rng,
    )  # fmt: skip
    return np.clip(np.rint(children), xl, xu).astype(np.int64)


def unique_new(children: np.ndarray, existing: np.ndarray) -> np.ndarray:
    """Children that repeat neither an existing member nor an earlier child."""
    _, first = np.unique(children, axis=0, return_index=True)
    children = children[np.sort(first)]
    seen = {row.tobytes() for row in existing}
    return children[[row.tobytes() not in seen for row in children]] if len(children) else children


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
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """The last population (X integer rows, F, G) and the generations run, at most `generations`
    (the first is the initial population, as pymoo counts); `evaluate(X) -> (F, G)` takes integer rows.

    `deadline` (a `time.perf_counter()` value, None: none) ends the run after the first generation
    that finishes past it: a wall-clock cap, so the result depends on the machine's speed.
    """
    rng = np.random.default_rng(seed)
    X = rng.integers(xl, xu + 1, size=(population, len(xl))) if initial is None else np.asarray(initial, np.int64)
    X = unique_new(X, np.empty((0, len(xl)), np.int64))
    F, G = evaluate(X)
    _, crowding = rank_and_crowding(F, violation(G))  # pymoo's survival of the initial population
    run = 1
    while run < generations and (deadline is None or time.perf_counter() < deadline):
        cv = violation(G)
        children = np.empty((0, len(xl)), np.int64)
        for _ in range(REFILL_ATTEMPTS):
            fresh = offspring(X, F, cv, crowding, xl, xu, eta_c, eta_m, population - len(children), rng)
            children = np.concatenate([children, unique_new(fresh, np.concatenate([X, children]))])
            if len(children) >= population:
                break
        if len(children) == 0:
            break  # nothing new can be made: the population has converged onto the grid
        Fc, Gc = evaluate(children)
        X, F, G = np.concatenate([X, children]), np.concatenate([F, Fc]), np.concatenate([G, Gc])
        keep, crowding = survivors(F, violation(G), population)
        X, F, G = X[keep], F[keep], G[keep]
        run += 1
    return X, F, G, run
