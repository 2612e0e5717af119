"""The full grid of decisions at a given step, and its non-dominated set: a check on NSGA-II."""

from __future__ import annotations

import itertools
from collections.abc import Callable

import numpy as np
from pymoo.indicators.hv import HV

from rsu_planner.evaluation import evaluate
from rsu_planner.planner import non_dominated
from rsu_planner.settings import DECISION_NAMES
from rsu_planner.state import PlanningState

CHUNK = 2000  # candidates per vectorised call (bounds memory: about 60 MB per chunk)


def grid(settings: dict, step: float) -> np.ndarray:
    """Every combination of the decision variables from low to high in `step` (inclusive)."""
    axes = []
    for name in DECISION_NAMES:
        low, high = settings["decisions"][name]
        axes.append(np.round(np.arange(low, high + 1e-9, step), 1))
    return np.array(list(itertools.product(*axes)))


def exhaustive_front(
    state: PlanningState, settings: dict, step: float, progress: Callable[[int, int], None] | None = None
) -> tuple[np.ndarray, np.ndarray, int]:
    """(front decisions, front objectives sorted by J_LC, candidates evaluated) of the feasible grid."""
    candidates = grid(settings, step)
    kept_x, kept_f = [], []
    for start in range(0, len(candidates), CHUNK):
        chunk = candidates[start : start + CHUNK]
        result = evaluate(state, chunk, settings)
        feasible = np.all(result.constraints <= 0, axis=1)
        if feasible.any():
            f = result.objectives[feasible]
            local = non_dominated(f)  # keep only this chunk's non-dominated members
            kept_x.append(chunk[feasible][local])
            kept_f.append(f[local])
        if progress:
            progress(min(start + CHUNK, len(candidates)), len(candidates))
    if not kept_f:
        return np.empty((0, 4)), np.empty((0, 2)), len(candidates)
    X, F = np.concatenate(kept_x), np.concatenate(kept_f)
    front = non_dominated(F)
    order = np.argsort(F[front, 0])
    return X[front][order], F[front][order], len(candidates)


def reference_point(*fronts: np.ndarray) -> np.ndarray:
    """Hypervolume reference: 10 % beyond the worst value of each objective over the fronts."""
    joined = np.concatenate([f for f in fronts if len(f)])
    low, high = joined.min(axis=0), joined.max(axis=0)
    return high + 0.1 * np.maximum(high - low, 1e-9)


def hypervolume(front: np.ndarray, reference: np.ndarray) -> float:
    return float(HV(ref_point=reference)(front)) if len(front) else 0.0
