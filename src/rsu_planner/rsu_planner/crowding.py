"""NSGA-II's crowding distance (Deb et al. 2002, §III-B), compiled: pymoo's, to the last bit.

pymoo 0.6.2's `calc_crowding_distance` (what `RankAndCrowding` uses, `get_crowding_function("cd")`)
sorts each objective (a stable sort), takes each point's gaps to its sorted neighbours over the
objective's range (infinite at either end; 0 where the range is 0 or the gap undefined) and
averages the two gaps' sums over the objectives. Only comparisons, subtractions, divisions
and sums, in numpy's order, so the compiled loop gives the same bits (tested against pymoo's on
fronts with ties, equal columns and infinite values); it spares the dozen numpy calls per front
that made this most of a plan's survival time.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def crowding_distance(F: np.ndarray) -> np.ndarray:
    """Crowding distance of each row of one front F (n, m); inf for all when n <= 2."""
    n, m = F.shape
    if n <= 2:
        return np.full(n, np.inf)
    total = np.zeros(n)
    for j in range(m):
        order = np.argsort(F[:, j], kind="mergesort")
        low, high = F[order[0], j], F[order[0], j]
        for i in range(n):
            low, high = min(low, F[order[i], j]), max(high, F[order[i], j])
        norm = high - low
        if norm == 0.0:
            norm = math.nan
        for rank in range(n):
            value = F[order[rank], j]
            below = F[order[rank - 1], j] if rank > 0 else -math.inf
            above = F[order[rank + 1], j] if rank < n - 1 else math.inf
            to_last, to_next = (value - below) / norm, (above - value) / norm
            to_last = 0.0 if math.isnan(to_last) else to_last
            to_next = 0.0 if math.isnan(to_next) else to_next
            total[order[rank]] += to_last + to_next
    return total / m
